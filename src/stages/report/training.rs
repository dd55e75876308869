//! The train stage's outputs the report reads: `train.json` (its [`TrainRecord`]) and `curve.parquet`
//! (loss per epoch).

use std::path::{Path, PathBuf};

use super::error::ReportError;
use crate::stages::table::Table;
use crate::stages::train_record::TrainRecord;

/// File name of the loss curve inside a train output folder.
pub const CURVE_FILE: &str = "curve.parquet";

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
    /// Expert-labelled rows it was trained on.
    pub rows: u64,
    /// One entry per epoch, in file order.
    pub epochs: Vec<EpochLoss>,
    /// Validation loss of the weights the policy kept (an average's is no epoch's).
    pub kept_val_loss: Option<f64>,
    /// The DAgger baseline (`[dagger] bc_baseline`): BC on as many labels as round `round`.
    pub bc_baseline: bool,
}

impl TrainingRun {
    /// The last epoch, if any.
    pub fn last(&self) -> Option<&EpochLoss> {
        self.epochs.last()
    }
}

/// Reads one train output folder.
pub fn load_training_run(dir: &Path) -> Result<TrainingRun, ReportError> {
    let record = TrainRecord::read(dir)?;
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
        policy: record.policy,
        seed: record.seed,
        round: record.round,
        rows: record.rows,
        epochs,
        kept_val_loss: record.kept_val_loss,
        bc_baseline: record.bc_baseline,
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
            .then(a.bc_baseline.cmp(&b.bc_baseline))
    });
    Ok(runs)
}
