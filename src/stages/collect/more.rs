//! More behaviour-cloning data for the DAgger baseline (`[dagger] bc_baseline = true`):
//! `collect_more/<goal>/seed<s>` runs further nominal rollouts of the `[rollout]` distribution,
//! numbered after collect's so no rollout id repeats, until collect's rows plus its own equal
//! the expert labels the last DAgger round's policy was trained on, cut to that count exactly.
//! The baseline policy then trains on collect and this dataset: as many labels as DAgger, all
//! from the expert's own rollouts.

use std::path::Path;

use serde::Serialize;
use serde_json::json;

use crate::config::Resolved;
use crate::dataset::DatasetWriter;
use crate::engine::stage::{params_json, Stage, StageContext, StageError, Summary};
use crate::stages::train_record::TrainRecord;

use super::rollout::run_rollout;
use super::{rollouts_towards, CollectParams, CollectStage, DATASET_DIR};

/// Stage name of the extra data.
pub const COLLECT_MORE_STAGE: &str = "collect_more";

/// Nominal rollouts one extension may run, as a multiple of collect's: a bound that only a
/// distribution losing nearly every rollout reaches.
const MAX_ROLLOUT_FACTOR: u32 = 50;

/// The extension's key params: collect's, and whose labels it matches.
#[derive(Debug, Clone, Serialize)]
pub struct CollectMoreParams {
    #[serde(flatten)]
    collect: CollectParams,
    labels_of: LabelsOf,
}

/// The training whose label count the extension matches.
#[derive(Debug, Clone, Serialize)]
pub struct LabelsOf {
    policy: String,
    round: u32,
}

/// The extra rollouts of one goal and seed's baseline.
pub struct CollectMoreStage {
    base: CollectStage,
    params: CollectMoreParams,
}

impl CollectMoreStage {
    /// The extension for goal `policy`, sized by its training after round `round`.
    pub fn new(resolved: &Resolved, policy: &str, round: u32) -> Result<Self, StageError> {
        let base = CollectStage::from_resolved(resolved)?;
        let params = CollectMoreParams {
            collect: base.key_params().clone(),
            labels_of: LabelsOf {
                policy: policy.to_string(),
                round,
            },
        };
        Ok(Self { base, params })
    }
}

/// `collect.json`'s row and nominal rollout counts.
fn collect_counts(dir: &Path) -> Result<(u64, u32), StageError> {
    let path = dir.join("collect.json");
    let info: serde_json::Value = serde_json::from_slice(&std::fs::read(&path)?)?;
    let rows = info["rows"].as_u64();
    let nominal = info["nominal_rollouts"]
        .as_u64()
        .and_then(|n| u32::try_from(n).ok());
    match (rows, nominal) {
        (Some(r), Some(n)) => Ok((r, n)),
        _ => Err(format!(
            "{}: expected `rows` and `nominal_rollouts`; rerun its collect stage",
            path.display()
        )
        .into()),
    }
}

impl Stage for CollectMoreStage {
    fn name(&self) -> &str {
        COLLECT_MORE_STAGE
    }

    fn version(&self) -> u32 {
        1
    }

    fn params(&self) -> serde_json::Value {
        params_json(&self.params)
    }

    fn modules(&self) -> Vec<String> {
        // The engine derives every file this one reaches (engine::source_graph).
        vec![file!().to_string()]
    }

    fn modules_not_run(&self) -> Vec<String> {
        self.base.modules_not_run()
    }

    fn run(&self, ctx: &StageContext<'_>, out: &Path) -> Result<Summary, StageError> {
        let collect = ctx
            .upstream_of("collect")
            .next()
            .ok_or("collect_more needs collect upstream")?;
        let train = ctx
            .upstream_of("train")
            .next()
            .ok_or("collect_more needs the last DAgger round's train upstream")?;
        let (collect_rows, first) = collect_counts(&collect.dir)?;
        let labels = TrainRecord::read(&train.dir)?.rows;
        let target = labels.saturating_sub(collect_rows) as usize;
        if target == 0 {
            return Err(format!(
                "collect_more: the last round's policy saw {labels} labels, collect alone has \
                 {collect_rows}: there is nothing to add for the baseline"
            )
            .into());
        }
        let rctx = self.base.rollout_context()?;
        let schema = rctx.schema.clone();
        let last = first.saturating_add(first.max(1).saturating_mul(MAX_ROLLOUT_FACTOR));
        let bar = ctx.progress(u64::from(last - first), "rollouts at most");
        let run = |i: u32| {
            let r = run_rollout(&rctx, i, super::super::item_seed(ctx.draw_key, i as u64));
            bar.inc(1);
            r
        };
        let results = rollouts_towards(&run, first..last, target as u64);
        bar.finish_and_clear();
        let ran = results.len() as u32;
        let parts = results
            .into_iter()
            .map(|r| r.map(|r| r.writer))
            .collect::<Result<Vec<_>, _>>()?;
        let rows: usize = parts.iter().map(DatasetWriter::len).sum();
        if rows < target {
            return Err(format!(
                "collect_more: {ran} nominal rollouts gave {rows} of the {target} rows needed"
            )
            .into());
        }
        let mut writer = DatasetWriter::merge_all(schema, parts)?;
        writer.truncate(target);
        let written = writer.finish(&out.join(DATASET_DIR))?;
        std::fs::write(
            out.join("collect_more.json"),
            serde_json::to_vec_pretty(&json!({
                "rows": written.rows,
                "collect_rows": collect_rows,
                "labels_matched": labels,
                "first_rollout": first,
                "nominal_rollouts": ran,
            }))?,
        )?;
        Ok(Summary::default().metric("rows", written.rows as f64))
    }
}
