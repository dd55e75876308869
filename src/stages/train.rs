//! The train stage: one goal-conditioned MLP per `[goals]` entry and seed, fitted to the
//! expert's actions by behaviour cloning.
//!
//! Output: `policy/` (safetensors weights + layouts, see src/policy), `curve.parquet`/`.csv`
//! (epoch, train_loss, val_loss) and `train.json` (the [`TrainRecord`]: goal, gaits, action
//! kind, losses).

use std::path::Path;

use serde::Serialize;

use crate::config::schema::{DaggerInit, Loss, NetworkSection, TrainSection};
use crate::config::Resolved;
use crate::dataset::{Dataset, DatasetSidecar, SIDECAR_FILE};
use crate::engine::stage::{params_json, Stage, StageContext, StageError, StageInstance, Summary};
use crate::goal::GoalSpec;
use crate::policy::{
    fine_tune_with_progress, train_with_progress, BcDataset, LossKind, NetworkConfig,
    PolicyCheckpoint, TrainConfig, DESCRIPTION_FILE, WEIGHTS_FILE,
};

// A group of its own: sorted in, it would reorder the file's tokens and so rekey every stage
// that reads this file; merge it into the group below with the next change that rekeys anyway.
use super::named::Named;

use super::code_not_run::no_expert_no_physics;
use super::collect::more::COLLECT_MORE_STAGE;
use super::collect::DATASET_DIR;
use super::policy_io::{input_columns, input_layout, output_columns};
use super::rounds::ROUND_ID_BASE;
use super::table::{Table, Values};
use super::train_record::{TrainRecord, TRAIN_RECORD_FILE};

/// Folder of the trained policy inside the stage output.
pub const POLICY_DIR: &str = "policy";

/// Everything a training reads from the experiment, and nothing else: serialised, it is the
/// stage key's params (the config sections under their config paths, so `why` names a change
/// by its key and line).
#[derive(Debug, Clone, Serialize)]
pub struct TrainParams {
    network: NetworkSection,
    train: TrainSection,
    /// The one goal trained, under its config path `goals.<policy>`.
    goals: Named<GoalSpec>,
    policy: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    bc_baseline: Option<BcBaselineParams>,
    #[serde(skip_serializing_if = "Option::is_none")]
    dagger: Option<DaggerRoundParams>,
}

/// The DAgger baseline's training: as many labels as round `labels_of_round`'s policy saw.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct BcBaselineParams {
    labels_of_round: u32,
}

/// A DAgger round's training.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct DaggerRoundParams {
    round: u32,
    init: DaggerInit,
    /// `[dagger] fine_tune_epochs`, when a fine-tuning round has it.
    #[serde(skip_serializing_if = "Option::is_none")]
    epochs: Option<u32>,
}

/// Training of one policy for one seed.
pub struct TrainStage {
    params: TrainParams,
    seed: u64,
}

impl TrainStage {
    /// The stage for goal `policy` and `seed` of a resolved experiment.
    pub fn new(resolved: &Resolved, policy: &str, seed: u64) -> Result<Self, StageError> {
        let cfg = &resolved.config;
        let goal = cfg
            .goals
            .get(policy)
            .cloned()
            .ok_or_else(|| format!("no goal `{policy}` in [goals]"))?;
        Ok(Self {
            params: TrainParams {
                network: cfg.network.clone(),
                train: cfg.train.clone(),
                goals: Named::new(policy, goal),
                policy: policy.to_string(),
                bc_baseline: None,
                dagger: None,
            },
            seed,
        })
    }

    /// The DAgger baseline for `policy` and `seed`: trained from scratch on collect and the
    /// `collect_more` dataset upstream, as many labels as round `round`'s policy saw.
    pub fn bc_baseline(
        resolved: &Resolved,
        policy: &str,
        seed: u64,
        round: u32,
    ) -> Result<Self, StageError> {
        let mut stage = Self::new(resolved, policy, seed)?;
        stage.params.bc_baseline = Some(BcBaselineParams {
            labels_of_round: round,
        });
        Ok(stage)
    }

    /// The training after DAgger round `round` (≥ 1): on collect and the rounds' data
    /// upstream, from scratch or fine-tuning the previous round's policy (also upstream).
    pub fn round(
        resolved: &Resolved,
        policy: &str,
        seed: u64,
        round: u32,
        init: DaggerInit,
    ) -> Result<Self, StageError> {
        let mut stage = Self::new(resolved, policy, seed)?;
        let epochs = match init {
            DaggerInit::FineTune => resolved
                .config
                .dagger
                .as_ref()
                .and_then(|d| d.fine_tune_epochs),
            DaggerInit::Scratch => None,
        };
        stage.params.dagger = Some(DaggerRoundParams {
            round,
            init,
            epochs,
        });
        Ok(stage)
    }

    /// The goal trained.
    fn goal(&self) -> &GoalSpec {
        &self.params.goals.value
    }

    /// The DAgger round (0: behaviour cloning on collect, or the baseline).
    fn round_index(&self) -> u32 {
        match (&self.params.dagger, &self.params.bc_baseline) {
            (Some(d), _) => d.round,
            (None, Some(b)) => b.labels_of_round,
            (None, None) => 0,
        }
    }

    /// How the policy starts: fine-tuning only in a fine-tuning round, never for the baseline.
    fn init(&self) -> DaggerInit {
        self.params.dagger.map(|d| d.init).unwrap_or_default()
    }

    /// Epochs to train: `[dagger] fine_tune_epochs` in a fine-tuning round, else `[train]`'s.
    fn epochs(&self) -> u32 {
        self.params
            .dagger
            .and_then(|d| d.epochs)
            .unwrap_or(self.params.train.epochs)
    }

    /// The training rows: collect's, then each upstream DAgger round's (or the baseline's
    /// extra collect) in upstream order.
    fn training_data(
        &self,
        ctx: &StageContext<'_>,
        names: &[&str],
        action_cols: &[String],
    ) -> Result<(BcDataset, usize), StageError> {
        let collect = ctx
            .upstream_of("collect")
            .next()
            .ok_or("train needs a collect stage upstream")?;
        let mut dirs = vec![collect.dir.join(DATASET_DIR)];
        dirs.extend(ctx.upstream_of("dagger").map(|u| u.dir.join(DATASET_DIR)));
        dirs.extend(
            ctx.upstream_of(COLLECT_MORE_STAGE)
                .map(|u| u.dir.join(DATASET_DIR)),
        );
        let (mut x, mut y, mut rollout) = (Vec::new(), Vec::new(), Vec::new());
        let (mut n_rows, mut d, mut a) = (0, 0, 0);
        for (i, dir) in dirs.iter().enumerate() {
            let ds = Dataset::open(dir)?;
            let (xi, ni, di) = ds.matrix::<f64, _>(names)?;
            let (yi, _, ai) = ds.matrix::<f64, _>(action_cols)?;
            let ids = ds.rollout_column()?;
            // Round ids start at ROUND_ID_BASE; a collect reaching it would merge rollouts.
            if i == 0 && ids.iter().any(|&r| r >= ROUND_ID_BASE) && dirs.len() > 1 {
                return Err(format!(
                    "collect rollout ids reach {ROUND_ID_BASE}, where DAgger round ids start; \
                     use fewer than 100 000 nominal rollouts with [dagger]"
                )
                .into());
            }
            x.extend(xi);
            y.extend(yi);
            rollout.extend(ids.into_iter().map(u64::from));
            n_rows += ni;
            (d, a) = (di, ai);
        }
        Ok((BcDataset::new(x, d, y, a, rollout)?, n_rows))
    }
}

impl Stage for TrainStage {
    fn name(&self) -> &str {
        "train"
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
        // Training reads datasets; it never steps a robot or asks an expert.
        no_expert_no_physics()
    }

    fn run(&self, ctx: &StageContext<'_>, out: &Path) -> Result<Summary, StageError> {
        let collect = ctx
            .upstream_of("collect")
            .next()
            .ok_or("train needs a collect stage upstream")?;
        let (_, schema) = DatasetSidecar::read(&collect.dir.join(DATASET_DIR).join(SIDECAR_FILE))?;
        let schema = &schema;
        let inputs = input_columns(schema, &self.goal().blocks)?;
        let layout = input_layout(&inputs)?;
        let (action_cols, out_layout) = output_columns(schema, self.params.network.action)?;
        let names: Vec<&str> = inputs.iter().map(|(n, _)| n.as_str()).collect();
        let (data, n_rows) = self.training_data(ctx, &names, &action_cols)?;
        let a = data.action_width();
        let network = NetworkConfig {
            hidden: self
                .params
                .network
                .hidden
                .iter()
                .map(|h| *h as usize)
                .collect(),
        };
        let config = TrainConfig {
            learning_rate: self.params.train.lr,
            weight_decay: self.params.train.weight_decay,
            dropout: self.params.train.dropout,
            batch_size: self.params.train.batch_size as usize,
            epochs: self.epochs() as usize,
            loss: match self.params.train.loss {
                Loss::L1 => LossKind::L1,
                Loss::Mse => LossKind::Mse,
                Loss::SmoothL1 => LossKind::SmoothL1,
            },
            validation_fraction: self.params.train.val_fraction,
            patience: self
                .params
                .train
                .early_stopping_patience
                .map(|p| p as usize),
            keep_weights: self.params.train.keep_weights,
            seed: self.seed,
            threads: 1,
            show_progress: false,
            ..TrainConfig::default()
        };
        let bar = ctx.progress(config.epochs as u64, &format!("epochs ({n_rows} rows)"));
        let init = self.init();
        let outcome = match (init, ctx.upstream_of("train").next()) {
            (DaggerInit::FineTune, Some(previous)) => {
                let from = PolicyCheckpoint::load(&previous.dir.join(POLICY_DIR))?;
                fine_tune_with_progress(&from, &data, &config, &bar)?
            }
            (DaggerInit::FineTune, None) if self.params.dagger.is_some() => {
                return Err("a fine-tuning round needs the previous round's train upstream".into())
            }
            _ => train_with_progress(&data, &layout, &out_layout, &network, &config, &bar)?,
        };
        bar.finish_and_clear();
        outcome.checkpoint.save(&out.join(POLICY_DIR))?;
        let curve = &outcome.curve;
        Table::new()
            .column(
                "epoch",
                Values::U32(curve.iter().map(|e| e.epoch as u32).collect()),
            )
            .column(
                "train_loss",
                Values::F64(curve.iter().map(|e| e.train_loss).collect()),
            )
            .column(
                "val_loss",
                Values::F64(
                    curve
                        .iter()
                        .map(|e| e.val_loss.unwrap_or(f64::NAN))
                        .collect(),
                ),
            )
            .write(&out.join("curve"))?;
        let last = curve.last();
        let best_val = curve
            .iter()
            .filter_map(|e| e.val_loss)
            .fold(f64::INFINITY, f64::min);
        TrainRecord {
            policy: self.params.policy.clone(),
            seed: self.seed,
            round: self.round_index(),
            goal: self.goal().clone(),
            gaits: schema.gaits().to_vec(),
            observation: schema.state_layout().name().to_string(),
            action: self.params.network.action,
            inputs: inputs.len(),
            outputs: a,
            rows: n_rows as u64,
            final_train_loss: last.map(|e| e.train_loss),
            final_val_loss: last.and_then(|e| e.val_loss),
            best_val_loss: best_val.is_finite().then_some(best_val),
            keep_weights: self.params.train.keep_weights,
            kept_val_loss: outcome.checkpoint.metadata.kept_val_loss,
            bc_baseline: self.params.bc_baseline.is_some(),
        }
        .write(out)?;
        // The view gets a runnable copy: `gaitlab episode --controller policy --policy <dir>`.
        let view = match (self.round_index(), self.params.bc_baseline.is_some()) {
            (_, true) => format!(
                "policies/{}_seed{}_bc_baseline",
                self.params.policy, self.seed
            ),
            (0, false) => format!("policies/{}_seed{}", self.params.policy, self.seed),
            (r, false) => format!("policies/{}_seed{}_round{r}", self.params.policy, self.seed),
        };
        // Wall time goes to the manifest (via `show`): outputs are a function of the key alone.
        let mut s = Summary::default()
            .metric("rows", n_rows as f64)
            .metric("train_seconds", last.map_or(0.0, |e| e.seconds))
            .publish(
                format!("{POLICY_DIR}/{WEIGHTS_FILE}"),
                format!("{view}/{POLICY_DIR}/{WEIGHTS_FILE}"),
            )
            .publish(
                format!("{POLICY_DIR}/{DESCRIPTION_FILE}"),
                format!("{view}/{POLICY_DIR}/{DESCRIPTION_FILE}"),
            )
            .publish(TRAIN_RECORD_FILE, format!("{view}/{TRAIN_RECORD_FILE}"));
        if let Some(e) = last {
            s = s.metric("final_train_loss", e.train_loss);
        }
        if best_val.is_finite() {
            s = s.metric("best_val_loss", best_val);
        }
        if let Some(v) = outcome.checkpoint.metadata.kept_val_loss {
            s = s.metric("kept_val_loss", v);
        }
        Ok(s)
    }
}

/// The pipeline factory: one train instance per goal × seed, after collect.
pub fn instances(
    resolved: &Resolved,
    made: &[StageInstance],
) -> Result<Vec<StageInstance>, StageError> {
    let collect = made
        .iter()
        .find(|i| i.stage.name() == "collect")
        .ok_or("train needs collect")?;
    let mut out = Vec::new();
    for policy in resolved.config.goals.keys() {
        for &seed in &resolved.config.experiment.seeds {
            let stage = TrainStage::new(resolved, policy, seed)?;
            out.push(
                StageInstance::new(format!("train/{policy}/seed{seed}"), stage)
                    .after(collect.id.clone())
                    .seed(seed),
            );
        }
    }
    Ok(out)
}
