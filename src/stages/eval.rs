//! The eval stage: every `[[eval]]` grid in closed loop, once with the expert (the reference
//! v̄_expert) and once per trained policy × seed, with the paper's metrics per episode.
//!
//! Output: `episodes.parquet`/`.csv` (columns in docs/report.md) and `eval.json`.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use rayon::prelude::*;
use serde::Serialize;

use crate::config::schema::{EvalGrid, ExpertSection, RobotSection, SimSection};
use crate::config::Resolved;
use crate::dataset::DatasetSchema;
use crate::engine::stage::{params_json, Stage, StageContext, StageError, StageInstance, Summary};
use crate::eval::{
    expand_grid, in_range, policy_controller, scaled_error, EpisodeSpec, PolicyStart,
};
use crate::expert::build_expert;
use crate::goal::GoalSpec;
use crate::policy::ActionKind;
use crate::policy::Policy;
use crate::robot::RobotDescription;
use crate::sim::{run_episode, Controller, EpisodeOptions, Simulator};
use crate::stages::code_not_run::code_not_run;
use crate::stages::sim_options::sim_options;

// A group of its own: sorted in, it would reorder the file's tokens and so rekey every stage
// that reads this file; merge it into the group below with the next change that rekeys anyway.
use super::named::Named;

use super::collect::dataset_schema;
use super::eval_outputs::{pushes_arg, switches_arg, write_eval_outputs, EPISODES_STEM};
use super::eval_shards::{EvalMerge, Shard};
use super::robot_inputs::{load_robot, RobotSource};
use super::rounds::{bc_baseline_train_id, has_bc_baseline, rounds_of, train_id};
use super::table::{episodes_table, load_episodes, Episode};
use super::train::POLICY_DIR;

/// Who drives the robot in an eval instance.
#[derive(Clone)]
enum Driver {
    Expert,
    Policy {
        name: String,
        goal: GoalSpec,
        seed: u64,
        action: ActionKind,
        /// DAgger round of the policy (0: behaviour cloning; for the baseline, the round whose
        /// label count it matches).
        round: u32,
        /// The DAgger baseline (`[dagger] bc_baseline`).
        bc_baseline: bool,
    },
}

/// Everything an eval reads from the experiment and the robot folder: serialised, it is the
/// stage key's params (config sections under their config paths).
#[derive(Debug, Clone, Serialize)]
pub struct EvalParams {
    /// The robot section; the expert's reference leaves `observation` out: the expert does not
    /// observe through the policy's features, so an observation ablation shares it.
    robot: RobotSection,
    expert: ExpertSection,
    sim: SimSection,
    /// The grid, under its config path `eval.<name>`.
    eval: Named<EvalGrid>,
    /// What of `[rollout]` an eval reads: the training range (in-distribution flags) and the
    /// gait one-hot's names.
    rollout: TrainingRange,
    /// `{file: blake3}` of every file the robot loader read (the URDF included): v̄_expert
    /// and every policy episode depend on them as much as the data does.
    robot_files: serde_json::Value,
    #[serde(skip_serializing_if = "Option::is_none")]
    policy: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    network: Option<PolicyAction>,
    /// DAgger round of the policy; round 0 keeps the key of an experiment without [dagger].
    #[serde(skip_serializing_if = "is_zero")]
    round: u32,
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    bc_baseline: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    shard: Option<Shard>,
}

/// `[rollout]`'s velocity ranges and gaits.
#[derive(Debug, Clone, Serialize)]
pub struct TrainingRange {
    vx: [f64; 2],
    vy: [f64; 2],
    gaits: BTreeMap<String, f64>,
}

/// `[network] action` of an evaluated policy.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct PolicyAction {
    action: ActionKind,
}

fn is_zero(x: &u32) -> bool {
    *x == 0
}

/// One grid evaluated with one controller (or one shard of its episodes).
pub struct EvalStage {
    params: EvalParams,
    robot: RobotSource,
    driver: Driver,
}

struct EpisodeResult {
    t_surv: f64,
    termination: String,
    v: [f64; 2],
}

impl EvalStage {
    fn new(
        resolved: &Resolved,
        grid: &EvalGrid,
        driver: Driver,
        shard: Option<Shard>,
    ) -> Result<Self, StageError> {
        let cfg = &resolved.config;
        let (_, robot_files) = load_robot(resolved)?;
        let mut robot = cfg.robot.clone();
        let (policy, network, round, bc_baseline) = match &driver {
            Driver::Expert => {
                robot.observation = None;
                (None, None, 0, false)
            }
            Driver::Policy {
                name,
                action,
                round,
                bc_baseline,
                ..
            } => (
                Some(name.clone()),
                Some(PolicyAction { action: *action }),
                *round,
                *bc_baseline,
            ),
        };
        Ok(Self {
            params: EvalParams {
                robot,
                expert: cfg.expert.clone(),
                sim: cfg.sim.clone(),
                eval: Named::new(grid.name.clone(), grid.clone()),
                rollout: TrainingRange {
                    vx: cfg.rollout.vx,
                    vy: cfg.rollout.vy,
                    gaits: cfg.rollout.gaits.clone(),
                },
                robot_files,
                policy,
                network,
                round,
                bc_baseline,
                shard,
            },
            robot: RobotSource::of(resolved),
            driver,
        })
    }

    /// The grid evaluated.
    fn grid(&self) -> &EvalGrid {
        &self.params.eval.value
    }

    /// The gait one-hot's names (the dataset's gaits).
    fn gaits(&self) -> Vec<String> {
        self.params.rollout.gaits.keys().cloned().collect()
    }

    fn run_episode_with(
        &self,
        desc: &Arc<RobotDescription>,
        spec: &EpisodeSpec,
        policy: Option<(&Policy, &DatasetSchema)>,
    ) -> Result<EpisodeResult, String> {
        let cmd = [spec.vx, spec.vy, 0.0];
        let mut options = sim_options(&self.params.sim);
        let mut controller: Box<dyn Controller> = match (&self.driver, policy) {
            (Driver::Policy { goal, action, .. }, Some((p, schema))) => {
                let (controller, actuation) = policy_controller(
                    desc,
                    &self.params.expert,
                    p.clone(),
                    &goal.blocks,
                    *action,
                    schema,
                    &PolicyStart::of(spec),
                )
                .map_err(|e| e.to_string())?;
                options.actuation = actuation;
                Box::new(controller)
            }
            _ => {
                let mut e = build_expert(desc, &self.params.expert, &spec.gait, cmd, 1)
                    .map_err(|e| e.to_string())?;
                for (t, g) in &spec.switches {
                    e.request_gait(*t, g)?;
                }
                Box::new(ExpertAsController(e))
            }
        };
        let mut sim = Simulator::new(desc.clone(), options).map_err(|e| e.to_string())?;
        sim.set_pushes(spec.pushes.clone())
            .map_err(|e| e.to_string())?;
        let opts = EpisodeOptions::for_robot(desc, spec.seconds);
        let out = run_episode(&mut sim, controller.as_mut(), &opts).map_err(|e| e.to_string())?;
        Ok(EpisodeResult {
            t_surv: out.survived_s,
            termination: out.termination.map(|r| r.to_string()).unwrap_or_default(),
            v: out.mean_velocity,
        })
    }
}

/// `Box<dyn Expert>` as a plain controller.
struct ExpertAsController(Box<dyn crate::expert::Expert>);

impl Controller for ExpertAsController {
    fn reset(&mut self, state: &crate::sim::RobotState) {
        self.0.reset(state)
    }
    fn act(&mut self, state: &crate::sim::RobotState, command: &mut [f64]) -> Result<(), String> {
        self.0.act(state, command)
    }
}

impl Stage for EvalStage {
    fn name(&self) -> &str {
        // A shard is not an eval to its consumers: only the merge of the shards is.
        match self.params.shard {
            None => "eval",
            Some(_) => super::eval_shards::SHARD_STAGE,
        }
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
        let desc = Arc::new(self.robot.load()?);
        let all = expand_grid(self.grid(), &desc.base_link());
        let total = all.len();
        let range = match self.params.shard {
            Some(shard) => shard.range(total),
            None => 0..total,
        };
        let specs = &all[range.clone()];
        let (round, bc_baseline) = match &self.driver {
            Driver::Policy {
                round, bc_baseline, ..
            } => (*round, *bc_baseline),
            Driver::Expert => (0, false),
        };
        let (policy, name, seed) = match &self.driver {
            Driver::Expert => (None, "expert".to_string(), 0u64),
            Driver::Policy { name, seed, .. } => {
                let train = ctx
                    .upstream_of("train")
                    .next()
                    .ok_or("policy eval needs its train stage upstream")?;
                (
                    Some(Policy::load(&train.dir.join(POLICY_DIR))?),
                    name.clone(),
                    *seed,
                )
            }
        };
        // The policy's feature layout, built once for every episode of the stage.
        let schema = match &self.driver {
            Driver::Policy { goal, .. } => Some(
                dataset_schema(&desc, &self.gaits(), &goal.blocks).map_err(|e| e.to_string())?,
            ),
            Driver::Expert => None,
        };
        let with_schema = policy.as_ref().zip(schema.as_ref());
        let bar = ctx.progress(specs.len() as u64, "episodes");
        let results: Vec<Result<EpisodeResult, String>> = specs
            .par_iter()
            .map(|s| {
                let r = self.run_episode_with(&desc, s, with_schema);
                bar.inc(1);
                r
            })
            .collect();
        bar.finish_and_clear();
        let results: Vec<EpisodeResult> = results.into_iter().collect::<Result<_, _>>()?;
        let v_expert: Vec<[f64; 2]> = match &self.driver {
            Driver::Expert => results.iter().map(|r| r.v).collect(),
            Driver::Policy { .. } => {
                let up = ctx
                    .upstream_of("eval")
                    .next()
                    .ok_or("policy eval needs the expert eval of its grid upstream")?;
                let expert = load_episodes(&up.dir)?;
                if expert.len() != total {
                    return Err(format!(
                        "expert eval has {} episodes, this grid {total}",
                        expert.len(),
                    )
                    .into());
                }
                expert[range]
                    .iter()
                    .map(|e| [e.v_policy_x, e.v_policy_y])
                    .collect()
            }
        };
        let episodes: Vec<Episode> = specs
            .iter()
            .zip(&results)
            .zip(&v_expert)
            .map(|((spec, r), ve)| Episode {
                grid: self.grid().name.clone(),
                policy: name.clone(),
                seed,
                round,
                gait: spec.gait.clone(),
                vx: spec.vx,
                vy: spec.vy,
                episode: spec.episode,
                in_distribution: in_range(
                    spec.vx,
                    spec.vy,
                    self.params.rollout.vx,
                    self.params.rollout.vy,
                ),
                switching: !spec.switches.is_empty(),
                t_surv: r.t_surv,
                t_max: spec.seconds,
                termination: r.termination.clone(),
                v_policy_x: r.v[0],
                v_policy_y: r.v[1],
                v_expert_x: ve[0],
                v_expert_y: ve[1],
                scaled_error: scaled_error(*ve, r.v, r.t_surv, spec.seconds),
                cmd_speed: spec.speed,
                cmd_direction_deg: spec.direction_deg,
                switches: switches_arg(&spec.switches),
                pushes: pushes_arg(&spec.pushes),
                bc_baseline,
            })
            .collect();
        match self.params.shard {
            None => write_eval_outputs(out, &self.grid().name, &name, seed, &episodes),
            Some(_) => {
                // A shard's table is the merge's input; the merge writes what consumers read.
                episodes_table(&episodes).write(&out.join(EPISODES_STEM))?;
                Ok(Summary::default().metric("episodes", episodes.len() as f64))
            }
        }
    }
}

/// The pipeline factory: per grid, the expert reference, then every policy × seed after its
/// train instance and the grid's expert reference. A grid with `shards = N` gets, per
/// controller, N shard instances `<id>/shard<i>` and the merge under the unsharded id.
pub fn instances(
    resolved: &Resolved,
    made: &[StageInstance],
) -> Result<Vec<StageInstance>, StageError> {
    let cfg = &resolved.config;
    let mut out = Vec::new();
    for grid in &cfg.eval {
        let expert_id = format!("eval/{}/expert", grid.name);
        push_eval(
            resolved,
            grid,
            Driver::Expert,
            &expert_id,
            &[],
            None,
            &mut out,
        )?;
        for (policy, goal) in &cfg.goals {
            let last = rounds_of(resolved, policy);
            let every = cfg.dagger.as_ref().is_none_or(|d| d.eval_every_round);
            // Round 0 (behaviour cloning) always; with [dagger], each round or the last.
            let rounds: Vec<u32> = (0..=last)
                .filter(|r| *r == 0 || *r == last || every)
                .collect();
            for &seed in &cfg.experiment.seeds {
                // (train instance, eval id, round, baseline) of every policy this seed evaluates.
                let mut policies: Vec<(String, String, u32, bool)> = rounds
                    .iter()
                    .map(|&round| {
                        let id = match round {
                            0 => format!("eval/{}/{policy}/seed{seed}", grid.name),
                            r => format!("eval/{}/{policy}/seed{seed}/round{r}", grid.name),
                        };
                        (train_id(policy, seed, round), id, round, false)
                    })
                    .collect();
                if has_bc_baseline(resolved, policy) {
                    let id = format!("eval/{}/{policy}/seed{seed}/bc_baseline", grid.name);
                    policies.push((bc_baseline_train_id(policy, seed), id, last, true));
                }
                for (train, id, round, bc_baseline) in policies {
                    if !made.iter().any(|i| i.id == train) {
                        return Err(format!("eval needs {train}").into());
                    }
                    let driver = Driver::Policy {
                        name: policy.clone(),
                        goal: goal.clone(),
                        seed,
                        action: cfg.network.action,
                        round,
                        bc_baseline,
                    };
                    let after = [train, expert_id.clone()];
                    push_eval(resolved, grid, driver, &id, &after, Some(seed), &mut out)?;
                }
            }
        }
    }
    Ok(out)
}

/// Adds the instances of one controller on one grid under `id`: the eval itself, or its
/// shards and their merge. `after` are the upstream ids every shard needs.
fn push_eval(
    resolved: &Resolved,
    grid: &EvalGrid,
    driver: Driver,
    id: &str,
    after: &[String],
    seed: Option<u64>,
    out: &mut Vec<StageInstance>,
) -> Result<(), StageError> {
    let with_deps = |mut inst: StageInstance| {
        for a in after {
            inst = inst.after(a.clone());
        }
        match seed {
            Some(s) => inst.seed(s),
            None => inst,
        }
    };
    if grid.shards <= 1 {
        let stage = EvalStage::new(resolved, grid, driver, None)?;
        out.push(with_deps(StageInstance::new(id, stage)));
        return Ok(());
    }
    let shards = Shard::all(grid.shards);
    let unsharded = EvalStage::new(resolved, grid, driver.clone(), None)?;
    let mut merge = StageInstance::new(id, EvalMerge::new(unsharded.params, grid, &shards));
    for shard in shards {
        let shard_id = shard.id(id);
        let stage = EvalStage::new(resolved, grid, driver.clone(), Some(shard))?;
        out.push(with_deps(StageInstance::new(shard_id.clone(), stage)));
        merge = merge.after(shard_id);
    }
    out.push(match seed {
        Some(s) => merge.seed(s),
        None => merge,
    });
    Ok(())
}
