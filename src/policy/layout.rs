//! Input and output layouts: which named feature occupies which slot of the network's vectors.
//!
//! The layout travels with the weights so that evaluation builds exactly the vector the network
//! was trained on, and so that the normaliser knows which features stay raw.

use serde::{Deserialize, Serialize};
use std::ops::Range;

use super::error::PolicyError;

/// One named, contiguous group of input features (e.g. `joint_pos` of width 12).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeatureGroup {
    /// Unique name of the group.
    pub name: String,
    /// Number of consecutive features.
    pub width: usize,
    /// True for features that must not be z-scored (binary flags, one-hots, phase).
    pub raw: bool,
}

impl FeatureGroup {
    /// A group that is z-scored with statistics of the training split.
    pub fn normalised(name: impl Into<String>, width: usize) -> Self {
        Self {
            name: name.into(),
            width,
            raw: false,
        }
    }

    /// A group that passes through unchanged (flags, one-hots, phase).
    pub fn raw(name: impl Into<String>, width: usize) -> Self {
        Self {
            name: name.into(),
            width,
            raw: true,
        }
    }
}

/// Ordered feature groups that make up the network input.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "Vec<FeatureGroup>", into = "Vec<FeatureGroup>")]
pub struct InputLayout {
    groups: Vec<FeatureGroup>,
}

impl InputLayout {
    /// Builds a layout; group names must be unique and widths positive.
    pub fn new(groups: Vec<FeatureGroup>) -> Result<Self, PolicyError> {
        if groups.is_empty() {
            return Err(PolicyError::Layout(
                "input layout has no feature groups".into(),
            ));
        }
        for (i, g) in groups.iter().enumerate() {
            if g.width == 0 {
                return Err(PolicyError::Layout(format!(
                    "feature group `{}` has width 0",
                    g.name
                )));
            }
            if groups[..i].iter().any(|h| h.name == g.name) {
                return Err(PolicyError::Layout(format!(
                    "feature group `{}` appears twice",
                    g.name
                )));
            }
        }
        Ok(Self { groups })
    }

    /// The groups in input order.
    pub fn groups(&self) -> &[FeatureGroup] {
        &self.groups
    }

    /// Total number of input features.
    pub fn width(&self) -> usize {
        self.groups.iter().map(|g| g.width).sum()
    }

    /// Slot range of a named group, if present.
    pub fn range(&self, name: &str) -> Option<Range<usize>> {
        let mut start = 0;
        for g in &self.groups {
            if g.name == name {
                return Some(start..start + g.width);
            }
            start += g.width;
        }
        None
    }

    /// Per-feature flag: true where the feature passes through un-normalised.
    pub fn raw_mask(&self) -> Vec<bool> {
        self.groups
            .iter()
            .flat_map(|g| std::iter::repeat_n(g.raw, g.width))
            .collect()
    }
}

impl TryFrom<Vec<FeatureGroup>> for InputLayout {
    type Error = PolicyError;
    fn try_from(groups: Vec<FeatureGroup>) -> Result<Self, Self::Error> {
        Self::new(groups)
    }
}

impl From<InputLayout> for Vec<FeatureGroup> {
    fn from(layout: InputLayout) -> Self {
        layout.groups
    }
}

/// What the network's outputs command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ActionKind {
    /// Joint torques (N·m).
    Torque,
    /// PD position targets (rad).
    Pd,
}

/// Named network outputs (one per joint) and what they mean.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputLayout {
    /// One name per output, in output order (usually the joint names).
    pub names: Vec<String>,
    /// Torque or PD-target actions.
    pub kind: ActionKind,
}

impl OutputLayout {
    /// Builds an output layout; names must be unique and non-empty.
    pub fn new(names: Vec<String>, kind: ActionKind) -> Result<Self, PolicyError> {
        if names.is_empty() {
            return Err(PolicyError::Layout("output layout has no actions".into()));
        }
        for (i, n) in names.iter().enumerate() {
            if names[..i].contains(n) {
                return Err(PolicyError::Layout(format!("action `{n}` appears twice")));
            }
        }
        Ok(Self { names, kind })
    }

    /// Number of outputs.
    pub fn width(&self) -> usize {
        self.names.len()
    }
}
