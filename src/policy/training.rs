//! Behaviour cloning: fit an MLP to expert actions with Adam, split by rollout.

use indicatif::{ProgressBar, ProgressStyle};
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::time::Instant;

use super::checkpoint::PolicyCheckpoint;
use super::error::PolicyError;
use super::layout::{InputLayout, OutputLayout};
use super::mlp::{AdamSettings, DfdxMlp};
use super::normaliser::Normaliser;
use super::weights::MlpWeights;

/// Regression loss between network output and (normalised) expert action.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LossKind {
    /// Mean absolute error.
    L1,
    /// Mean squared error.
    Mse,
    /// PyTorch's `SmoothL1Loss` with `beta = TrainConfig::smooth_l1_beta`.
    SmoothL1,
}

impl LossKind {
    /// Elementwise loss of an error `e = prediction - target`.
    pub fn value(self, e: f64, beta: f64) -> f64 {
        match self {
            LossKind::L1 => e.abs(),
            LossKind::Mse => e * e,
            LossKind::SmoothL1 => {
                if e.abs() < beta {
                    0.5 * e * e / beta
                } else {
                    e.abs() - 0.5 * beta
                }
            }
        }
    }
}

/// Network architecture (`[network]` in an experiment).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NetworkConfig {
    /// Hidden layer widths, input side first; ReLU after each.
    pub hidden: Vec<usize>,
}

impl Default for NetworkConfig {
    fn default() -> Self {
        Self {
            hidden: vec![256, 256, 256],
        }
    }
}

/// Which weights a trained policy keeps (`[train] keep_weights`).
///
/// Closed-loop survival can move by tens of points between two epochs whose validation losses
/// differ by 1 % (Bolt), so the choice is explicit rather than implied by early stopping.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum KeepWeights {
    /// The weights after the last optimiser step.
    #[default]
    Last,
    /// The weights of the epoch with the lowest validation loss.
    BestValidation,
    /// An exponential moving average of the weights over optimiser steps with this decay per
    /// step, in (0, 1) (Polyak averaging; the average starts at the initial weights).
    Ema(f64),
}

/// Hand-written so a near miss gets a hint: `"ema"` without a decay, an unknown choice, or a
/// table with keys other than `ema` each name the accepted forms.
impl<'de> Deserialize<'de> for KeepWeights {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_any(KeepWeightsVisitor)
    }
}

const KEEP_WEIGHTS_FORMS: &str = r#""last", "best_validation" or { ema = <decay in (0, 1)> }"#;

struct KeepWeightsVisitor;

impl<'de> serde::de::Visitor<'de> for KeepWeightsVisitor {
    type Value = KeepWeights;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "{KEEP_WEIGHTS_FORMS}")
    }

    fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<KeepWeights, E> {
        match v {
            "last" => Ok(KeepWeights::Last),
            "best_validation" => Ok(KeepWeights::BestValidation),
            "ema" => Err(E::custom(
                "ema needs its decay per step: keep_weights = { ema = 0.999 }",
            )),
            other => Err(E::custom(format!(
                "unknown choice `{other}`, expected {KEEP_WEIGHTS_FORMS}"
            ))),
        }
    }

    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<KeepWeights, A::Error> {
        use serde::de::Error;
        let mut decay = None;
        while let Some(key) = map.next_key::<String>()? {
            if key != "ema" || decay.is_some() {
                return Err(A::Error::custom(format!(
                    "unexpected key `{key}`, expected {KEEP_WEIGHTS_FORMS}"
                )));
            }
            decay = Some(map.next_value::<f64>()?);
        }
        decay.map(KeepWeights::Ema).ok_or_else(|| {
            A::Error::custom(format!("an empty table, expected {KEEP_WEIGHTS_FORMS}"))
        })
    }
}

/// Optimisation settings (`[train]` in an experiment).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    /// Adam learning rate.
    pub learning_rate: f64,
    /// L2 weight decay added to the gradient (PyTorch `Adam(weight_decay=..)`).
    pub weight_decay: f64,
    /// Probability of zeroing each hidden activation during training (inverted dropout after
    /// every hidden ReLU; upstream ILPD uses 0.3). Inference never drops.
    pub dropout: f64,
    /// Rows per mini-batch (the last batch of an epoch may be smaller).
    pub batch_size: usize,
    /// Maximum number of passes over the training split.
    pub epochs: usize,
    /// Regression loss.
    pub loss: LossKind,
    /// Transition point of the smooth L1 loss (in normalised action units).
    pub smooth_l1_beta: f64,
    /// Z-score the actions with training-split statistics (stored; undone at inference).
    pub normalise_targets: bool,
    /// Fraction of rollouts held out for validation (0 disables validation).
    pub validation_fraction: f64,
    /// Stop after this many epochs without a better validation loss.
    pub patience: Option<usize>,
    /// Which weights the policy keeps when training ends.
    pub keep_weights: KeepWeights,
    /// Standard deviations below this are raised to it (constant features).
    pub std_floor: f64,
    /// Seed of the split, the initial weights and the batch order.
    pub seed: u64,
    /// Threads for the matrix products; results do not depend on it.
    pub threads: usize,
    /// Draw an indicatif progress bar (epoch, train and validation loss).
    pub show_progress: bool,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            learning_rate: 1e-3,
            weight_decay: 0.0,
            dropout: 0.0,
            batch_size: 256,
            epochs: 100,
            loss: LossKind::L1,
            smooth_l1_beta: 1.0,
            normalise_targets: true,
            validation_fraction: 0.1,
            patience: None,
            keep_weights: KeepWeights::Last,
            std_floor: 1e-3,
            seed: 0,
            threads: 1,
            show_progress: true,
        }
    }
}

impl TrainConfig {
    fn validate(&self) -> Result<(), PolicyError> {
        let bad = |key: &str, reason: String| {
            Err(PolicyError::InvalidConfig {
                key: format!("train.{key}"),
                reason,
            })
        };
        if !(self.learning_rate.is_finite() && self.learning_rate > 0.0) {
            return bad(
                "learning_rate",
                format!("must be positive, got {}", self.learning_rate),
            );
        }
        if !(self.weight_decay.is_finite() && self.weight_decay >= 0.0) {
            return bad(
                "weight_decay",
                format!("must be >= 0, got {}", self.weight_decay),
            );
        }
        if !(0.0..1.0).contains(&self.dropout) {
            return bad(
                "dropout",
                format!("must be in [0, 1), got {}", self.dropout),
            );
        }
        if self.batch_size == 0 {
            return bad("batch_size", "must be at least 1".into());
        }
        if self.epochs == 0 {
            return bad("epochs", "must be at least 1".into());
        }
        if !(self.smooth_l1_beta.is_finite() && self.smooth_l1_beta > 0.0) {
            return bad(
                "smooth_l1_beta",
                format!("must be positive, got {}", self.smooth_l1_beta),
            );
        }
        if !(0.0..1.0).contains(&self.validation_fraction) {
            return bad(
                "validation_fraction",
                format!("must be in [0, 1), got {}", self.validation_fraction),
            );
        }
        if self.patience == Some(0) {
            return bad("patience", "must be at least 1 when set".into());
        }
        if self.patience.is_some() && self.validation_fraction == 0.0 {
            return bad(
                "patience",
                "early stopping needs validation_fraction > 0".into(),
            );
        }
        match self.keep_weights {
            KeepWeights::Ema(d) if !(d > 0.0 && d < 1.0) => {
                return bad(
                    "keep_weights",
                    format!("the ema decay must be in (0, 1), got {d}"),
                );
            }
            KeepWeights::BestValidation if self.validation_fraction == 0.0 => {
                return bad(
                    "keep_weights",
                    "best_validation needs validation_fraction > 0".into(),
                );
            }
            _ => {}
        }
        if !(self.std_floor.is_finite() && self.std_floor > 0.0) {
            return bad(
                "std_floor",
                format!("must be positive, got {}", self.std_floor),
            );
        }
        if self.threads == 0 {
            return bad("threads", "must be at least 1".into());
        }
        Ok(())
    }
}

/// Behaviour-cloning data: row-major inputs (n × d), expert actions (n × a), rollout id per row.
#[derive(Debug, Clone)]
pub struct BcDataset {
    inputs: Vec<f64>,
    targets: Vec<f64>,
    rollout: Vec<u64>,
    input_width: usize,
    action_width: usize,
}

impl BcDataset {
    /// Validates shapes and finiteness.
    pub fn new(
        inputs: Vec<f64>,
        input_width: usize,
        targets: Vec<f64>,
        action_width: usize,
        rollout: Vec<u64>,
    ) -> Result<Self, PolicyError> {
        let n = rollout.len();
        if n == 0 {
            return Err(PolicyError::Dataset("no rows".into()));
        }
        if input_width == 0 || action_width == 0 {
            return Err(PolicyError::Dataset(
                "input and action widths must be positive".into(),
            ));
        }
        if inputs.len() != n * input_width {
            return Err(PolicyError::Dimension {
                what: format!("inputs ({n} rows x {input_width})"),
                expected: n * input_width,
                got: inputs.len(),
            });
        }
        if targets.len() != n * action_width {
            return Err(PolicyError::Dimension {
                what: format!("targets ({n} rows x {action_width})"),
                expected: n * action_width,
                got: targets.len(),
            });
        }
        if let Some(i) = inputs.iter().position(|v| !v.is_finite()) {
            return Err(PolicyError::Dataset(format!(
                "input row {} column {} is {}",
                i / input_width,
                i % input_width,
                inputs[i]
            )));
        }
        if let Some(i) = targets.iter().position(|v| !v.is_finite()) {
            return Err(PolicyError::Dataset(format!(
                "target row {} column {} is {}",
                i / action_width,
                i % action_width,
                targets[i]
            )));
        }
        Ok(Self {
            inputs,
            targets,
            rollout,
            input_width,
            action_width,
        })
    }

    /// [`BcDataset::new`] from f32 matrices (widened to f64; values are kept exactly).
    pub fn from_f32(
        inputs: &[f32],
        input_width: usize,
        targets: &[f32],
        action_width: usize,
        rollout: Vec<u64>,
    ) -> Result<Self, PolicyError> {
        Self::new(
            inputs.iter().map(|&v| v as f64).collect(),
            input_width,
            targets.iter().map(|&v| v as f64).collect(),
            action_width,
            rollout,
        )
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.rollout.len()
    }

    /// Always false (a dataset has at least one row).
    pub fn is_empty(&self) -> bool {
        self.rollout.is_empty()
    }

    /// Input features per row.
    pub fn input_width(&self) -> usize {
        self.input_width
    }

    /// Actions per row.
    pub fn action_width(&self) -> usize {
        self.action_width
    }

    /// Row-major inputs.
    pub fn inputs(&self) -> &[f64] {
        &self.inputs
    }

    /// Row-major expert actions.
    pub fn targets(&self) -> &[f64] {
        &self.targets
    }

    /// Rollout id of each row.
    pub fn rollout_ids(&self) -> &[u64] {
        &self.rollout
    }

    /// Inputs of one row.
    pub fn input_row(&self, r: usize) -> &[f64] {
        &self.inputs[r * self.input_width..(r + 1) * self.input_width]
    }

    /// Expert action of one row.
    pub fn target_row(&self, r: usize) -> &[f64] {
        &self.targets[r * self.action_width..(r + 1) * self.action_width]
    }
}

/// Which rows and rollouts train and which validate; no rollout is on both sides.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RolloutSplit {
    /// Training rows, ascending.
    pub train_rows: Vec<usize>,
    /// Validation rows, ascending.
    pub val_rows: Vec<usize>,
    /// Training rollout ids, ascending.
    pub train_rollouts: Vec<u64>,
    /// Validation rollout ids, ascending.
    pub val_rollouts: Vec<u64>,
}

/// Seeded split of whole rollouts: `round(fraction · rollouts)` of them (at least one when
/// `fraction > 0`, never all) go to validation.
pub fn split_by_rollout(
    rollout: &[u64],
    validation_fraction: f64,
    seed: u64,
) -> Result<RolloutSplit, PolicyError> {
    let ids: Vec<u64> = rollout
        .iter()
        .copied()
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect();
    if ids.is_empty() {
        return Err(PolicyError::Dataset("no rows to split".into()));
    }
    let n_val = if validation_fraction > 0.0 {
        if ids.len() < 2 {
            return Err(PolicyError::Dataset(format!(
                "a validation split needs at least 2 rollouts, got {}",
                ids.len()
            )));
        }
        ((validation_fraction * ids.len() as f64).round() as usize).clamp(1, ids.len() - 1)
    } else {
        0
    };
    let mut shuffled = ids.clone();
    // Offset the seed so the split does not reuse the weight-initialisation stream.
    shuffled.shuffle(&mut ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_5b17));
    let val: BTreeSet<u64> = shuffled[..n_val].iter().copied().collect();
    let (mut train_rows, mut val_rows) = (Vec::new(), Vec::new());
    for (r, id) in rollout.iter().enumerate() {
        if val.contains(id) {
            val_rows.push(r);
        } else {
            train_rows.push(r);
        }
    }
    Ok(RolloutSplit {
        train_rows,
        val_rows,
        train_rollouts: ids.iter().copied().filter(|id| !val.contains(id)).collect(),
        val_rollouts: val.into_iter().collect(),
    })
}

/// One row of the training curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EpochRecord {
    /// Epoch number, from 1.
    pub epoch: usize,
    /// Mean training loss over the epoch's batches (normalised action units).
    pub train_loss: f64,
    /// Validation loss after the epoch, if there is a validation split.
    pub val_loss: Option<f64>,
    /// Wall-clock seconds since training started, at the end of this epoch.
    pub seconds: f64,
}

/// What training did, stored in the checkpoint (`Default`: an untrained policy's record).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainingMetadata {
    /// Architecture used.
    pub network: NetworkConfig,
    /// Optimisation settings used.
    pub train: TrainConfig,
    /// Epochs actually run.
    pub epochs_run: usize,
    /// True when early stopping ended training before `train.epochs`.
    pub stopped_early: bool,
    /// Epoch with the lowest validation loss.
    pub best_epoch: Option<usize>,
    /// Lowest validation loss.
    pub best_val_loss: Option<f64>,
    /// Training loss of the last epoch.
    pub final_train_loss: f64,
    /// Validation loss of the weights the policy keeps (see [`TrainConfig::keep_weights`]).
    #[serde(default)]
    pub kept_val_loss: Option<f64>,
    /// Training rows.
    pub train_rows: usize,
    /// Validation rows.
    pub val_rows: usize,
    /// Rollouts used for training.
    pub train_rollouts: Vec<u64>,
    /// Rollouts held out for validation.
    pub val_rollouts: Vec<u64>,
    /// Wall-clock training time. Not written to the checkpoint (whose bytes must be a function
    /// of the training inputs alone); read as 0 from checkpoints that have it.
    #[serde(default, skip_serializing)]
    pub seconds: f64,
}

/// Result of [`train`]: the policy to save and run, its curve and the split it used.
#[derive(Debug, Clone)]
pub struct TrainingOutcome {
    /// Weights, normalisers, layouts and metadata.
    pub checkpoint: PolicyCheckpoint,
    /// One record per epoch run.
    pub curve: Vec<EpochRecord>,
    /// Train/validation rows and rollouts.
    pub split: RolloutSplit,
}

/// Trains a policy by behaviour cloning.
///
/// Deterministic for a given seed: the split, initial weights and batch order come from seeded
/// ChaCha streams and the matrix products accumulate in the same order at any thread count.
/// Draws its own progress bar when `config.show_progress` is set.
pub fn train(
    data: &BcDataset,
    input_layout: &InputLayout,
    output_layout: &OutputLayout,
    network: &NetworkConfig,
    config: &TrainConfig,
) -> Result<TrainingOutcome, PolicyError> {
    let progress = if config.show_progress {
        let bar = ProgressBar::new(config.epochs as u64);
        if let Ok(style) = ProgressStyle::with_template(
            "train {bar:30} epoch {pos}/{len} {msg} [{elapsed_precise}<{eta_precise}]",
        ) {
            bar.set_style(style);
        }
        bar
    } else {
        ProgressBar::hidden()
    };
    let outcome = train_with_progress(
        data,
        input_layout,
        output_layout,
        network,
        config,
        &progress,
    );
    progress.finish_and_clear();
    outcome
}

/// [`train`] reporting into a caller's bar (e.g. one line of an `indicatif::MultiProgress`
/// when several policies train at once): sets its length to `epochs`, advances it once per
/// epoch and sets the message to the train and validation losses. Ignores `show_progress`.
pub fn train_with_progress(
    data: &BcDataset,
    input_layout: &InputLayout,
    output_layout: &OutputLayout,
    network: &NetworkConfig,
    config: &TrainConfig,
    progress: &ProgressBar,
) -> Result<TrainingOutcome, PolicyError> {
    config.validate()?;
    if input_layout.width() != data.input_width() {
        return Err(PolicyError::Layout(format!(
            "input layout is {} wide, dataset inputs are {} wide",
            input_layout.width(),
            data.input_width()
        )));
    }
    if output_layout.width() != data.action_width() {
        return Err(PolicyError::Layout(format!(
            "output layout has {} actions, dataset targets have {}",
            output_layout.width(),
            data.action_width()
        )));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(config.threads)
        .build()
        .map_err(|e| PolicyError::ThreadPool(e.to_string()))?;
    progress.set_length(config.epochs as u64);
    let start = Start::Fresh {
        input_layout,
        output_layout,
        network,
    };
    pool.install(|| train_in_pool(data, start, config, progress))
}

/// Continues training `from` (its weights and its normalisers, so its inputs keep their
/// meaning) on `data` for `config.epochs` epochs: a DAgger round that fine-tunes. The split,
/// batch order and dropout follow `config.seed` as in [`train_with_progress`].
pub fn fine_tune_with_progress(
    from: &PolicyCheckpoint,
    data: &BcDataset,
    config: &TrainConfig,
    progress: &ProgressBar,
) -> Result<TrainingOutcome, PolicyError> {
    config.validate()?;
    for (what, got, expected) in [
        ("inputs", data.input_width(), from.input_layout.width()),
        ("targets", data.action_width(), from.output_layout.width()),
    ] {
        if got != expected {
            return Err(PolicyError::Layout(format!(
                "dataset {what} are {got} wide, the policy being fine-tuned has {expected}"
            )));
        }
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(config.threads)
        .build()
        .map_err(|e| PolicyError::ThreadPool(e.to_string()))?;
    progress.set_length(config.epochs as u64);
    pool.install(|| train_in_pool(data, Start::From(from), config, progress))
}

/// Where training starts: fresh weights and normalisers fitted to the data, or a checkpoint.
#[derive(Clone, Copy)]
enum Start<'a> {
    Fresh {
        input_layout: &'a InputLayout,
        output_layout: &'a OutputLayout,
        network: &'a NetworkConfig,
    },
    From(&'a PolicyCheckpoint),
}

fn train_in_pool(
    data: &BcDataset,
    from: Start<'_>,
    config: &TrainConfig,
    progress: &ProgressBar,
) -> Result<TrainingOutcome, PolicyError> {
    let start = Instant::now();
    let (d, a) = (data.input_width(), data.action_width());
    let split = split_by_rollout(data.rollout_ids(), config.validation_fraction, config.seed)?;
    let (input_layout, output_layout, network, input_norm, target_norm, init) = match from {
        Start::Fresh {
            input_layout,
            output_layout,
            network,
        } => {
            let input_norm = Normaliser::fit(
                data.inputs(),
                &input_layout.raw_mask(),
                &split.train_rows,
                config.std_floor,
            )?;
            let target_norm = if config.normalise_targets {
                Normaliser::fit(
                    data.targets(),
                    &vec![false; a],
                    &split.train_rows,
                    config.std_floor,
                )?
            } else {
                Normaliser::identity(a)
            };
            let init = MlpWeights::init(d, &network.hidden, a, config.seed)?;
            (
                input_layout,
                output_layout,
                network.clone(),
                input_norm,
                target_norm,
                init,
            )
        }
        Start::From(c) => (
            &c.input_layout,
            &c.output_layout,
            c.metadata.network.clone(),
            c.input_normaliser.clone(),
            c.target_normaliser.clone(),
            c.weights.clone(),
        ),
    };
    // Rows are normalised per batch rather than copied up front: no second copy of the data.
    let xs = Normalised {
        data: data.inputs(),
        width: d,
        norm: &input_norm,
    };
    let ys = Normalised {
        data: data.targets(),
        width: a,
        norm: &target_norm,
    };

    let mut net = DfdxMlp::new(
        &init,
        AdamSettings {
            learning_rate: config.learning_rate,
            weight_decay: config.weight_decay,
            dropout: config.dropout,
            seed: config.seed,
        },
    );

    let mut order_rng = ChaCha8Rng::seed_from_u64(config.seed.wrapping_add(1));
    let mut order = split.train_rows.clone();
    let (mut xb, mut yb) = (Vec::new(), Vec::new());
    let mut curve = Vec::with_capacity(config.epochs);
    // (validation loss, epoch) of the best epoch; its weights are copied out only when kept.
    let mut best: Option<(f64, usize)> = None;
    let mut best_weights: Option<MlpWeights> = None;
    let mut since_best = 0;
    let mut stopped_early = false;
    if let KeepWeights::Ema(decay) = config.keep_weights {
        net.keep_average(decay);
    }
    for epoch in 1..=config.epochs {
        order.shuffle(&mut order_rng);
        let mut loss_sum = 0.0;
        for batch in order.chunks(config.batch_size) {
            xs.gather(batch, &mut xb);
            ys.gather(batch, &mut yb);
            let loss = net.train_step(&xb, &yb, batch.len(), config.loss, config.smooth_l1_beta)?;
            loss_sum += loss as f64 * batch.len() as f64;
        }
        let train_loss = loss_sum / order.len() as f64;
        if !train_loss.is_finite() {
            return Err(PolicyError::Dataset(format!(
                "training diverged at epoch {epoch} (loss {train_loss}); lower train.learning_rate"
            )));
        }
        let val_loss = if split.val_rows.is_empty() {
            None
        } else {
            Some(evaluate(&net, &xs, &ys, &split.val_rows, config)?)
        };
        curve.push(EpochRecord {
            epoch,
            train_loss,
            val_loss,
            seconds: start.elapsed().as_secs_f64(),
        });
        progress.set_message(match val_loss {
            Some(v) => format!("train {train_loss:.4} val {v:.4}"),
            None => format!("train {train_loss:.4}"),
        });
        progress.inc(1);
        if let Some(v) = val_loss {
            if best.is_none_or(|(b, _)| v < b) {
                best = Some((v, epoch));
                if config.keep_weights == KeepWeights::BestValidation {
                    best_weights = Some(net.weights()?);
                }
                since_best = 0;
            } else {
                since_best += 1;
            }
            if config.patience.is_some_and(|p| since_best >= p) {
                stopped_early = true;
                break;
            }
        }
    }
    let final_train_loss = curve.last().map_or(f64::NAN, |r| r.train_loss);
    let (best_val_loss, best_epoch) = (best.map(|b| b.0), best.map(|b| b.1));
    let final_val_loss = curve.last().and_then(|r| r.val_loss);
    let (weights, kept_val_loss) = match config.keep_weights {
        KeepWeights::Last => (net.weights()?, final_val_loss),
        KeepWeights::BestValidation => {
            // validate() demands a validation split, so every epoch was scored.
            let w = best_weights.ok_or_else(|| {
                PolicyError::Internal("best_validation kept no weights: no epoch was scored".into())
            })?;
            (w, best_val_loss)
        }
        KeepWeights::Ema(_) => {
            let average = net
                .average_weights()?
                .ok_or_else(|| PolicyError::Internal("the weight average was not kept".into()))?;
            // The average is a network no epoch evaluated: score it on the same split.
            let kept_val_loss = if split.val_rows.is_empty() {
                None
            } else {
                let scorer = DfdxMlp::new(&average, AdamSettings::inference());
                Some(evaluate(&scorer, &xs, &ys, &split.val_rows, config)?)
            };
            (average, kept_val_loss)
        }
    };
    let metadata = TrainingMetadata {
        network,
        train: config.clone(),
        epochs_run: curve.len(),
        stopped_early,
        best_epoch,
        best_val_loss,
        final_train_loss,
        kept_val_loss,
        train_rows: split.train_rows.len(),
        val_rows: split.val_rows.len(),
        train_rollouts: split.train_rollouts.clone(),
        val_rollouts: split.val_rollouts.clone(),
        seconds: start.elapsed().as_secs_f64(),
    };
    let checkpoint = PolicyCheckpoint::new(
        weights,
        input_layout.clone(),
        output_layout.clone(),
        input_norm,
        target_norm,
        metadata,
    )?;
    Ok(TrainingOutcome {
        checkpoint,
        curve,
        split,
    })
}

/// A row-major f64 matrix seen through a normaliser.
struct Normalised<'a> {
    data: &'a [f64],
    width: usize,
    norm: &'a Normaliser,
}

impl Normalised<'_> {
    /// Writes the normalised `rows` into `out` as f32, row after row.
    fn gather(&self, rows: &[usize], out: &mut Vec<f32>) {
        out.clear();
        for &r in rows {
            let row = &self.data[r * self.width..(r + 1) * self.width];
            out.extend(
                row.iter()
                    .enumerate()
                    .map(|(j, &x)| self.norm.normalise_one(j, x) as f32),
            );
        }
    }
}

/// Mean loss over `rows` in normalised action units, evaluated in fixed-size chunks.
fn evaluate(
    net: &DfdxMlp,
    xs: &Normalised,
    ys: &Normalised,
    rows: &[usize],
    config: &TrainConfig,
) -> Result<f64, PolicyError> {
    const CHUNK: usize = 4096;
    let (mut xb, mut yb) = (Vec::new(), Vec::new());
    let mut sum = 0.0;
    for chunk in rows.chunks(CHUNK) {
        xs.gather(chunk, &mut xb);
        ys.gather(chunk, &mut yb);
        let pred = net.predict(&xb, chunk.len())?;
        sum += pred
            .iter()
            .zip(&yb)
            .map(|(p, y)| config.loss.value((*p - *y) as f64, config.smooth_l1_beta))
            .sum::<f64>();
    }
    Ok(sum / (rows.len() * ys.width) as f64)
}
