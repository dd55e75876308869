//! `train.json`: what a trained policy was fitted on and how it ended, written by the train
//! stage beside the weights and read by `gaitlab episode --policy` and the report, one type for
//! all three so a field cannot mean one thing to the writer and another to a reader.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::goal::GoalSpec;
use crate::policy::{ActionKind, KeepWeights};

/// File name of the record inside a train output folder (and its published copy).
pub const TRAIN_RECORD_FILE: &str = "train.json";

/// One trained policy's record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainRecord {
    /// Goal name in `[goals]`.
    pub policy: String,
    /// Training seed.
    pub seed: u64,
    /// DAgger round (0: behaviour cloning on collect alone).
    pub round: u32,
    /// The goal representation the policy is conditioned on.
    pub goal: GoalSpec,
    /// Gait names in one-hot order.
    pub gaits: Vec<String>,
    /// State layout the policy observes (`robot::StateLayout::name`).
    pub observation: String,
    /// What the outputs command.
    pub action: ActionKind,
    /// Input width.
    pub inputs: usize,
    /// Output width.
    pub outputs: usize,
    /// Expert-labelled rows trained on (both splits).
    pub rows: u64,
    /// Training loss of the last epoch.
    pub final_train_loss: Option<f64>,
    /// Validation loss of the last epoch (none without a validation split).
    pub final_val_loss: Option<f64>,
    /// Lowest validation loss over the epochs.
    pub best_val_loss: Option<f64>,
    /// Which weights the policy kept (`[train] keep_weights`).
    pub keep_weights: KeepWeights,
    /// Validation loss of the kept weights (for an average, scored after training).
    pub kept_val_loss: Option<f64>,
    /// The DAgger baseline (`[dagger] bc_baseline`): behaviour cloning on as many labels as
    /// round `round`'s policy saw, all from the expert's rollouts.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub bc_baseline: bool,
}

/// Why a record could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum TrainRecordError {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The record's path.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not a record of this gaitlab's format.
    #[error("{path}: {message} (written by another gaitlab version? rerun its train stage)")]
    Format {
        /// The record's path.
        path: PathBuf,
        /// What serde found wrong, with the line and column.
        message: String,
    },
}

impl TrainRecord {
    /// Reads `dir/train.json`.
    pub fn read(dir: &Path) -> Result<Self, TrainRecordError> {
        let path = dir.join(TRAIN_RECORD_FILE);
        let text = std::fs::read_to_string(&path).map_err(|source| TrainRecordError::Io {
            path: path.clone(),
            source,
        })?;
        serde_json::from_str(&text).map_err(|e| TrainRecordError::Format {
            path,
            message: e.to_string(),
        })
    }

    /// Writes `dir/train.json` (pretty, fields in declaration order, so equal records are equal
    /// bytes).
    pub fn write(&self, dir: &Path) -> Result<(), TrainRecordError> {
        let path = dir.join(TRAIN_RECORD_FILE);
        let bytes = serde_json::to_vec_pretty(self).map_err(|e| TrainRecordError::Format {
            path: path.clone(),
            message: e.to_string(),
        })?;
        std::fs::write(&path, bytes).map_err(|source| TrainRecordError::Io { path, source })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::goal::GoalPreset;

    fn record() -> TrainRecord {
        TrainRecord {
            policy: "con".into(),
            seed: 2,
            round: 1,
            goal: GoalPreset::VelGaitCon.spec(),
            gaits: vec!["jump".into(), "trot".into()],
            observation: "generic".into(),
            action: ActionKind::Pd,
            inputs: 70,
            outputs: 12,
            rows: 1234,
            final_train_loss: Some(0.1),
            final_val_loss: None,
            best_val_loss: None,
            keep_weights: KeepWeights::Ema(0.999),
            bc_baseline: false,
            kept_val_loss: Some(0.2),
        }
    }

    #[test]
    fn a_record_round_trips_and_bad_files_name_their_path() {
        let dir = tempfile::tempdir().unwrap();
        let r = record();
        r.write(dir.path()).unwrap();
        assert_eq!(TrainRecord::read(dir.path()).unwrap(), r);

        // The pre-record layout (blocks at the top level) is refused with the path and a hint.
        let old = r#"{"policy": "con", "seed": 0, "blocks": ["contact"], "contact_horizon": 1}"#;
        std::fs::write(dir.path().join(TRAIN_RECORD_FILE), old).unwrap();
        let e = TrainRecord::read(dir.path()).unwrap_err().to_string();
        assert!(
            e.contains("train.json") && e.contains("rerun its train stage"),
            "{e}"
        );

        let missing = dir.path().join("nothing");
        let e = TrainRecord::read(&missing).unwrap_err().to_string();
        assert!(e.contains("nothing"), "{e}");
    }
}
