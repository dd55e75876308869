//! The collect stage: behaviour-cloning data from the expert (paper Algorithm 1) over the
//! `[rollout]` distribution, with every goal block's features, as one parquet dataset.
//!
//! Output: `dataset/` (parquet + `dataset.json` sidecar, see docs/dataset.md) and
//! `collect.json` (kept/discarded rollout counts by reason, sampled segments).

mod action_noise;
pub mod more;
pub(crate) mod recorder;
mod rollout;
pub mod segments;

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use rayon::prelude::*;
use serde::Serialize;
use serde_json::json;

use crate::config::schema::{ExpertSection, RobotSection, RolloutSection, SimSection};
use crate::config::Resolved;
use crate::dataset::{foot_labels, DatasetSchema, DatasetWriter, PdGains, SchemaSpec};
use crate::engine::stage::{params_json, Stage, StageContext, StageError, StageInstance, Summary};
use crate::goal::GoalBlock;
use crate::robot::RobotDescription;
use crate::stages::code_not_run::code_not_run;
use crate::stages::robot_inputs::{load_robot, RobotSource};

use rollout::{run_rollout, RolloutContext};

pub use rollout::ROLLOUT_ID_STRIDE;

/// Contact switches stored per foot in every dataset, so that goal ablations up to this K
/// reuse one dataset (a policy with K ≤ this reads the first K).
pub const STORED_CONTACT_HORIZON: usize = 2;

/// Rollouts per batch when collecting towards `target_samples`.
const TARGET_BATCH: u32 = 16;

/// Folder of the dataset inside the stage output.
pub const DATASET_DIR: &str = "dataset";

/// Everything collect reads from the experiment and the robot folder: serialised, it is the
/// stage key's params (config sections under their config paths).
#[derive(Debug, Clone, Serialize)]
pub struct CollectParams {
    robot: RobotSection,
    expert: ExpertSection,
    rollout: RolloutSection,
    sim: SimSection,
    /// `{file: blake3}` of every file the robot loader read: they live outside src/.
    robot_files: serde_json::Value,
    stored_contact_horizon: usize,
    /// Only experiments that declare an optional block store it (and key on it).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    stored_optional_goal_blocks: Vec<GoalBlock>,
}

/// The collect stage of one experiment.
pub struct CollectStage {
    params: CollectParams,
    robot: RobotSource,
}

/// Gaits of the dataset: the rollout's gait names in sorted order (the one-hot layout).
pub fn dataset_gaits(rollout: &RolloutSection) -> Vec<String> {
    rollout.gaits.keys().cloned().collect()
}

impl CollectStage {
    /// The stage for a resolved experiment.
    pub fn from_resolved(resolved: &Resolved) -> Result<Self, StageError> {
        let (_, robot_files) = load_robot(resolved)?;
        let cfg = &resolved.config;
        let declared: Vec<GoalBlock> = cfg
            .goals
            .values()
            .flat_map(|g| g.blocks.iter().copied())
            .collect();
        Ok(Self {
            params: CollectParams {
                robot: cfg.robot.clone(),
                expert: cfg.expert.clone(),
                rollout: cfg.rollout.clone(),
                sim: cfg.sim.clone(),
                robot_files,
                stored_contact_horizon: STORED_CONTACT_HORIZON,
                stored_optional_goal_blocks: optional_blocks(&declared),
            },
            robot: RobotSource::of(resolved),
        })
    }

    /// The params of the key (collect_more extends them).
    pub fn key_params(&self) -> &CollectParams {
        &self.params
    }
}

/// Goal blocks a dataset stores only when the experiment's `[goals]` declares them, in
/// storage order; every other block is stored by every dataset.
const OPTIONAL_BLOCKS: [GoalBlock; 2] = [GoalBlock::NextTouchdown, GoalBlock::NextTouchdownHeading];

/// The optional blocks among `blocks`, in storage order.
pub fn optional_blocks(blocks: &[GoalBlock]) -> Vec<GoalBlock> {
    OPTIONAL_BLOCKS
        .iter()
        .copied()
        .filter(|b| blocks.contains(b))
        .collect()
}

/// The dataset layout for a robot (its state layout) and gait list: the contact block with
/// the stored horizon, velocity, gait and phase (both encodings), then the optional blocks
/// among `declared`.
pub fn dataset_schema(
    desc: &RobotDescription,
    gaits: &[String],
    declared: &[GoalBlock],
) -> Result<DatasetSchema, StageError> {
    let mut goal_blocks = vec![
        GoalBlock::Contact {
            horizon: STORED_CONTACT_HORIZON,
        },
        GoalBlock::Velocity,
        GoalBlock::Gait,
        GoalBlock::Phase,
        GoalBlock::PhaseCycle,
    ];
    goal_blocks.extend(optional_blocks(declared));
    Ok(DatasetSchema::new(SchemaSpec {
        robot: desc.name.clone(),
        joints: desc.model.joint_names().to_vec(),
        feet: foot_labels(&desc.feet),
        gaits: gaits.to_vec(),
        goal_blocks,
        gains: PdGains {
            kp: desc.policy_kp.clone(),
            kd: desc.policy_kd.clone(),
        },
        state_layout: desc.observation,
    })?)
}

impl Stage for CollectStage {
    fn name(&self) -> &str {
        "collect"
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
        code_not_run(&self.params.expert, &self.params.sim)
    }

    fn run(&self, ctx: &StageContext<'_>, out: &Path) -> Result<Summary, StageError> {
        let rctx = self.rollout_context()?;
        let schema = rctx.schema.clone();
        let n = self.params.rollout.n_rollouts;
        let bar = ctx.progress(n as u64, "rollouts");
        let start = std::time::Instant::now();
        let run = |i: u32| {
            let r = run_rollout(&rctx, i, super::seeds::item_seed(ctx.draw_key, i as u64));
            bar.inc(1);
            r
        };
        let results: Vec<Result<rollout::RolloutResult, String>> =
            match self.params.rollout.target_samples {
                None => (0..n).into_par_iter().map(run).collect(),
                Some(target) => rollouts_towards(&run, 0..n, target),
            };
        bar.finish_and_clear();
        let mut kept = 0usize;
        let mut discarded: BTreeMap<String, usize> = BTreeMap::new();
        let mut parts: Vec<DatasetWriter> = Vec::new();
        let mut segments = Vec::new();
        for r in results {
            let r = r?;
            kept += r.kept;
            for (k, v) in r.discarded {
                *discarded.entry(k).or_default() += v;
            }
            segments.push(r.segments);
            parts.push(r.writer);
        }
        let writer = DatasetWriter::merge_all(schema, parts)?;
        if writer.is_empty() {
            return Err(format!(
                "collect: every rollout failed ({discarded:?}); nothing to learn from"
            )
            .into());
        }
        let written = writer.finish(&out.join(DATASET_DIR))?;
        let n_discarded: usize = discarded.values().sum();
        let report = json!({
            "rows": written.rows,
            "rollouts_kept": kept,
            "rollouts_discarded": n_discarded,
            "discarded_by_reason": discarded,
            "nominal_rollouts": n,
            "segments": segments,
        });
        std::fs::write(
            out.join("collect.json"),
            serde_json::to_vec_pretty(&report)?,
        )?;
        Ok(Summary::default()
            .metric("rows", written.rows as f64)
            .metric("rollouts_kept", kept as f64)
            .metric("rollouts_discarded", n_discarded as f64)
            // Wall time goes to the manifest: outputs are a function of the key alone.
            .metric("wall_s", start.elapsed().as_secs_f64())
            .publish("collect.json", "collect.json"))
    }
}

impl CollectStage {
    /// What every rollout of this stage runs with: the robot, expert, distribution and schema.
    fn rollout_context(&self) -> Result<RolloutContext, StageError> {
        let desc = Arc::new(self.robot.load()?);
        let p = &self.params;
        let gaits = dataset_gaits(&p.rollout);
        let schema = Arc::new(dataset_schema(
            &desc,
            &gaits,
            &p.stored_optional_goal_blocks,
        )?);
        Ok(RolloutContext {
            desc,
            expert: p.expert.clone(),
            rollout: p.rollout.clone(),
            sim: p.sim.clone(),
            schema,
            contact_horizon: STORED_CONTACT_HORIZON,
        })
    }
}

/// Runs the rollouts of `indices` in fixed batches of [`TARGET_BATCH`], in index order, until
/// the kept rows reach `target`: where collection stops does not depend on threads.
fn rollouts_towards(
    run: &(dyn Fn(u32) -> Result<rollout::RolloutResult, String> + Sync),
    indices: std::ops::Range<u32>,
    target: u64,
) -> Vec<Result<rollout::RolloutResult, String>> {
    let mut all = Vec::new();
    let mut rows = 0u64;
    let mut next = indices.start;
    while next < indices.end && rows < target {
        let end = next.saturating_add(TARGET_BATCH).min(indices.end);
        let batch: Vec<_> = (next..end).into_par_iter().map(run).collect();
        rows += batch
            .iter()
            .filter_map(|r| r.as_ref().ok())
            .map(|r| r.writer.len() as u64)
            .sum::<u64>();
        all.extend(batch);
        next = end;
    }
    all
}

/// The pipeline factory: one collect instance per experiment.
pub fn instances(
    resolved: &Resolved,
    _made: &[StageInstance],
) -> Result<Vec<StageInstance>, StageError> {
    Ok(vec![StageInstance::new(
        "collect",
        CollectStage::from_resolved(resolved)?,
    )])
}
