//! The train stage's outputs the report reads: `train.json` (policy, seed) and `curve.parquet`
//! (loss per epoch).

use std::path::{Path, PathBuf};

use super::columns::Table;
use super::error::ReportError;

/// File name of the loss curve inside a train output folder.
pub const CURVE_FILE: &str = "curve.parquet";
/// File name of the run description inside a train output folder.
pub const TRAIN_JSON: &str = "train.json";

/// One epoch of a training run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpochLoss {
    /// Epoch index.
    pub epoch: f64,
    /// Training loss.
    pub train_loss: f64,
    /// Validation loss.
    pub val_loss: f64,
}

/// One trained policy: its goal name, seed and loss curve.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainingRun {
    /// Goal name.
    pub policy: String,
    /// Training seed.
    pub seed: u64,
    /// DAgger round (0: behaviour cloning).
    pub round: u32,
    /// Expert-labelled rows it was trained on (`train.json` `rows`; absent in old outputs).
    pub rows: Option<u64>,
    /// One entry per epoch, in file order.
    pub epochs: Vec<EpochLoss>,
}

impl TrainingRun {
    /// The last epoch, if any.
    pub fn last(&self) -> Option<&EpochLoss> {
        self.epochs.last()
    }
}

/// Reads one train output folder.
pub fn load_training_run(dir: &Path) -> Result<TrainingRun, ReportError> {
    let json = dir.join(TRAIN_JSON);
    let text = std::fs::read_to_string(&json).map_err(|source| ReportError::Io {
        path: json.clone(),
        source,
    })?;
    let bad = |message: String| ReportError::Json {
        path: json.clone(),
        message,
    };
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad(format!("not valid JSON: {e}")))?;
    let policy = v
        .get("policy")
        .and_then(|p| p.as_str())
        .ok_or_else(|| bad("expected a string key `policy`".to_string()))?
        .to_string();
    let seed = v
        .get("seed")
        .and_then(|s| s.as_u64())
        .ok_or_else(|| bad("expected an unsigned integer key `seed`".to_string()))?;
    let round = match v.get("round") {
        None => 0,
        Some(r) => r
            .as_u64()
            .and_then(|r| u32::try_from(r).ok())
            .ok_or_else(|| {
                bad(format!(
                    "expected `round` to be a small unsigned integer, got {r}"
                ))
            })?,
    };
    let rows = v.get("rows").and_then(|r| r.as_u64());
    let path = dir.join(CURVE_FILE);
    let t = Table::read_parquet(&path)?;
    let epoch = t.floats("epoch")?;
    let train_loss = t.floats("train_loss")?;
    let val_loss = t.floats("val_loss")?;
    let epochs = (0..t.height())
        .map(|i| EpochLoss {
            epoch: epoch[i],
            train_loss: train_loss[i],
            val_loss: val_loss[i],
        })
        .collect();
    Ok(TrainingRun {
        policy,
        seed,
        round,
        rows,
        epochs,
    })
}

/// Every training run, sorted by (policy, seed, round).
pub fn load_training_runs(dirs: &[PathBuf]) -> Result<Vec<TrainingRun>, ReportError> {
    let mut runs = dirs
        .iter()
        .map(|d| load_training_run(d.as_path()))
        .collect::<Result<Vec<_>, _>>()?;
    runs.sort_by(|a, b| {
        a.policy
            .cmp(&b.policy)
            .then(a.seed.cmp(&b.seed))
            .then(a.round.cmp(&b.round))
    });
    Ok(runs)
}
