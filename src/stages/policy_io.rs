//! The policy's input and output columns for a goal representation: the one definition the
//! train stage (reading dataset columns) and the eval stage (building observations online)
//! share.

use crate::dataset::DatasetSchema;
use crate::goal::{FeatureScaling, GoalBlock};
use crate::policy::{ActionKind, FeatureGroup, InputLayout, OutputLayout};

use super::StageError;

/// Input columns (state features, then goal features) with their scaling, for `blocks`.
pub fn input_columns(
    schema: &DatasetSchema,
    blocks: &[GoalBlock],
) -> Result<Vec<(String, FeatureScaling)>, StageError> {
    let mut out: Vec<(String, FeatureScaling)> = schema
        .policy_state_features()
        .into_iter()
        .map(|f| (f.name, f.scaling))
        .collect();
    for f in schema.goal_features(blocks)? {
        out.push((f.name, f.scaling));
    }
    Ok(out)
}

/// The stored input layout: one group per feature, named after its dataset column.
pub fn input_layout(columns: &[(String, FeatureScaling)]) -> Result<InputLayout, StageError> {
    let groups = columns
        .iter()
        .map(|(name, s)| match s {
            FeatureScaling::Normalised => FeatureGroup::normalised(name.clone(), 1),
            FeatureScaling::Raw => FeatureGroup::raw(name.clone(), 1),
        })
        .collect();
    Ok(InputLayout::new(groups)?)
}

/// Action columns and output layout for the `[network] action` kind.
pub fn output_columns(
    schema: &DatasetSchema,
    action: ActionKind,
) -> Result<(Vec<String>, OutputLayout), StageError> {
    let cols = schema.action_columns(action);
    let layout = OutputLayout::new(cols.clone(), action)?;
    Ok((cols, layout))
}
