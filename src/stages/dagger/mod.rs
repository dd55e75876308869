//! DAgger rounds (`[dagger]`): `dagger/<goal>/seed<s>/round<k>` runs round k − 1's policy in
//! closed loop with the expert alongside and records the expert's actions on the visited
//! states; `train/<goal>/seed<s>/round<k>` trains on collect and rounds 1..k. Round 0 is the
//! behaviour-cloning policy `train/<goal>/seed<s>`, whose key does not see `[dagger]`.
//!
//! Output of a round: `dataset/` (collect's schema plus the columns `round` and
//! `expert_share`, see docs/dagger.md) and `dagger.json` (episodes, falls by reason, rows).

mod driver;

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;
use serde_json::json;

use crate::config::schema::{DaggerInit, ExpertSection, RobotSection, RolloutSection, SimSection};
use crate::config::Resolved;
use crate::dataset::{ConstantColumn, DatasetSchema, DatasetSidecar, DatasetWriter, SIDECAR_FILE};
use crate::engine::stage::{params_json, Stage, StageContext, StageError, StageInstance, Summary};
use crate::eval::{policy_controller, PolicyStart};
use crate::expert::build_expert;
use crate::goal::GoalSpec;
use crate::policy::ActionKind;
use crate::policy::Policy;
use crate::robot::RobotDescription;
use crate::sim::{run_episode, EpisodeOptions, Simulator};
use crate::stages::code_not_run::code_not_run;
use crate::stages::sim_options::sim_options;

use super::collect::more::CollectMoreStage;
use super::collect::recorder::Recorder;
use super::collect::segments::{sample_segments, Segment};
use super::collect::{DATASET_DIR, STORED_CONTACT_HORIZON};
use super::robot_inputs::{load_robot, RobotSource};
use super::rounds::{bc_baseline_train_id, has_bc_baseline, rounds_of, train_id, ROUND_ID_BASE};
use super::train::{TrainStage, POLICY_DIR};

use driver::DaggerDriver;

/// File of a round's episode statistics inside its output.
pub const DAGGER_INFO_FILE: &str = "dagger.json";

/// Everything a DAgger round reads from the experiment and the robot folder: serialised, it
/// is the stage key's params. Only what this round does: more rounds later leave rounds 1..k
/// cached.
#[derive(Debug, Clone, Serialize)]
pub struct DaggerParams {
    robot: RobotSection,
    expert: ExpertSection,
    sim: SimSection,
    /// `{file: blake3}` of every file the robot loader read.
    robot_files: serde_json::Value,
    /// The rollout distribution the round's episodes are drawn from.
    distribution: RolloutSection,
    round: RoundParams,
}

/// What makes one round: whose policy, which round, its expert share and episodes.
#[derive(Debug, Clone, Serialize)]
pub struct RoundParams {
    policy: String,
    round: u32,
    /// β, the expert's share of the executed torque.
    beta: f64,
    episodes: u32,
    episode_s: f64,
    pushes: bool,
    action: ActionKind,
}

/// One DAgger round for one goal and seed.
pub struct DaggerStage {
    params: DaggerParams,
    robot: RobotSource,
    /// The policy's goal: its training (upstream) keys on it.
    goal: GoalSpec,
    seed: u64,
}

impl DaggerStage {
    fn new(resolved: &Resolved, policy: &str, seed: u64, round: u32) -> Result<Self, StageError> {
        let cfg = &resolved.config;
        let d = cfg
            .dagger
            .as_ref()
            .ok_or("dagger stages need a [dagger] section")?;
        let goal = cfg
            .goals
            .get(policy)
            .cloned()
            .ok_or_else(|| format!("no goal `{policy}` in [goals]"))?;
        let distribution = d.episode_distribution(&cfg.rollout);
        let beta = d.beta_of(round);
        let (_, robot_files) = load_robot(resolved)?;
        Ok(Self {
            params: DaggerParams {
                robot: cfg.robot.clone(),
                expert: cfg.expert.clone(),
                sim: cfg.sim.clone(),
                robot_files,
                distribution,
                round: RoundParams {
                    policy: policy.to_string(),
                    round,
                    beta,
                    episodes: d.episodes_per_round,
                    episode_s: d.episode_s,
                    pushes: d.pushes,
                    action: cfg.network.action,
                },
            },
            robot: RobotSource::of(resolved),
            goal,
            seed,
        })
    }
}

/// What one round episode produced.
struct RoundEpisode {
    writer: DatasetWriter,
    survived_s: f64,
    termination: Option<String>,
    segments: Vec<Segment>,
}

impl DaggerStage {
    fn run_round_episode(
        &self,
        desc: &Arc<RobotDescription>,
        schema: &Arc<DatasetSchema>,
        policy: &Policy,
        index: u32,
        seed: u64,
    ) -> Result<RoundEpisode, String> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let segments = sample_segments(&self.params.distribution, &mut rng);
        let first = segments
            .first()
            .ok_or("[rollout] segments_per_rollout is 0")?
            .clone();
        let command = [first.vx, first.vy, 0.0];
        let expert = build_expert(
            desc,
            &self.params.expert,
            &first.gait,
            command,
            STORED_CONTACT_HORIZON,
        )
        .map_err(|e| e.to_string())?;
        let id = self.params.round.round * ROUND_ID_BASE + index;
        let recorder = Recorder::new(
            expert,
            &segments,
            schema.clone(),
            desc.torque_limits.clone(),
            id,
            false,
            self.params.distribution.sample_every_ticks as usize,
            STORED_CONTACT_HORIZON,
            None,
        );
        let start = PolicyStart {
            gait: &first.gait,
            command,
            switches: &[],
        };
        let blocks = &self.goal.blocks;
        let (controller, _) = policy_controller(
            desc,
            &self.params.expert,
            policy.clone(),
            blocks,
            self.params.round.action,
            schema,
            &start,
        )
        .map_err(|e| e.to_string())?;
        let mut driver = DaggerDriver::new(
            recorder,
            controller,
            &segments,
            self.params.round.beta,
            self.params.round.action,
            (&desc.policy_kp, &desc.policy_kd),
            desc.torque_limits.clone(),
        );
        // Torques are mixed by the driver; the simulator applies them as they are.
        let mut sim = Simulator::new(desc.clone(), sim_options(&self.params.sim))
            .map_err(|e| e.to_string())?;
        if self.params.round.pushes {
            let pushes = crate::eval::grid::push_schedule(
                &self.params.distribution.pushes,
                &desc.base_link(),
                0.0,
                self.params.round.episode_s,
                &mut rng,
            );
            sim.set_pushes(pushes).map_err(|e| e.to_string())?;
        }
        let opts = EpisodeOptions::for_robot(desc, self.params.round.episode_s);
        let out = run_episode(&mut sim, &mut driver, &opts).map_err(|e| e.to_string())?;
        if let Some(e) = driver.recorder.error.take() {
            return Err(e);
        }
        Ok(RoundEpisode {
            writer: driver.into_rows(),
            survived_s: out.survived_s,
            termination: out.termination.map(|r| r.to_string()),
            segments,
        })
    }
}

impl Stage for DaggerStage {
    fn name(&self) -> &str {
        "dagger"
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
        if (desc.sim_dt - desc.control_dt).abs() > 1e-12 {
            return Err(format!(
                "dagger mixes torques once per control tick, which needs sim_dt = control_dt \
                 (robot `{}`: sim_dt {} s, control_dt {} s)",
                desc.name, desc.sim_dt, desc.control_dt
            )
            .into());
        }
        let collect = ctx
            .upstream_of("collect")
            .next()
            .ok_or("dagger needs the collect stage upstream")?;
        // The round's rows have collect's exact layout, so training can stack them.
        let (_, schema) = DatasetSidecar::read(&collect.dir.join(DATASET_DIR).join(SIDECAR_FILE))?;
        let schema = Arc::new(schema);
        let train = ctx
            .upstream_of("train")
            .next()
            .ok_or("dagger needs the previous round's train stage upstream")?;
        let policy = Policy::load(&train.dir.join(POLICY_DIR))?;
        let bar = ctx.progress(self.params.round.episodes as u64, "episodes");
        let start = std::time::Instant::now();
        let episodes: Vec<Result<RoundEpisode, String>> = (0..self.params.round.episodes)
            .into_par_iter()
            .map(|i| {
                let seed = super::seeds::item_seed(ctx.draw_key, i as u64);
                let r = self.run_round_episode(&desc, &schema, &policy, i, seed);
                bar.inc(1);
                r
            })
            .collect();
        bar.finish_and_clear();
        let episodes: Vec<RoundEpisode> = episodes.into_iter().collect::<Result<_, _>>()?;
        let mut by_reason: BTreeMap<String, usize> = BTreeMap::new();
        for e in &episodes {
            if let Some(r) = &e.termination {
                *by_reason.entry(r.clone()).or_default() += 1;
            }
        }
        let fallen: usize = by_reason.values().sum();
        let mean_survival =
            episodes.iter().map(|e| e.survived_s).sum::<f64>() / episodes.len().max(1) as f64;
        let survival: Vec<f64> = episodes.iter().map(|e| e.survived_s).collect();
        let segments: Vec<Vec<Segment>> = episodes.iter().map(|e| e.segments.clone()).collect();
        let mut writer =
            DatasetWriter::merge_all(schema.clone(), episodes.into_iter().map(|e| e.writer))?;
        if writer.is_empty() {
            return Err(format!(
                "dagger round {}: no rows (every episode ended before its first sample)",
                self.params.round.round
            )
            .into());
        }
        writer.set_attribute("dagger_round", json!(self.params.round.round));
        writer.set_attribute("expert_share", json!(self.params.round.beta));
        let written = writer.finish_with(
            &out.join(DATASET_DIR),
            &[
                ("round", ConstantColumn::U32(self.params.round.round)),
                ("expert_share", ConstantColumn::F64(self.params.round.beta)),
            ],
        )?;
        let info = json!({
            "policy": self.params.round.policy,
            "seed": self.seed,
            "round": self.params.round.round,
            "expert_share": self.params.round.beta,
            "episodes": self.params.round.episodes,
            "episodes_fallen": fallen,
            "fallen_by_reason": by_reason,
            "mean_survival_s": mean_survival,
            "survival_s": survival,
            "rows": written.rows,
            "segments": segments,
        });
        std::fs::write(
            out.join(DAGGER_INFO_FILE),
            serde_json::to_vec_pretty(&info)?,
        )?;
        Ok(Summary::default()
            .metric("rows", written.rows as f64)
            .metric("episodes_fallen", fallen as f64)
            .metric("mean_survival_s", mean_survival)
            .metric("wall_s", start.elapsed().as_secs_f64())
            .publish(
                DAGGER_INFO_FILE,
                format!(
                    "dagger/{}_seed{}_round{}.json",
                    self.params.round.policy, self.seed, self.params.round.round
                ),
            ))
    }
}

/// The pipeline factory: per DAgger goal × seed × round, the round's data after the previous
/// round's policy, then that round's training on collect and every round so far.
pub fn instances(
    resolved: &Resolved,
    made: &[StageInstance],
) -> Result<Vec<StageInstance>, StageError> {
    let Some(d) = &resolved.config.dagger else {
        return Ok(Vec::new());
    };
    let collect = made
        .iter()
        .find(|i| i.stage.name() == "collect")
        .ok_or("dagger needs collect")?;
    let mut out = Vec::new();
    for policy in resolved.config.goals.keys() {
        let rounds = rounds_of(resolved, policy);
        for &seed in &resolved.config.experiment.seeds {
            let mut data_ids = Vec::new();
            for round in 1..=rounds {
                let previous = train_id(policy, seed, round - 1);
                if !made.iter().chain(&out).any(|i| i.id == previous) {
                    return Err(format!("dagger round {round} needs {previous}").into());
                }
                let data_id = format!("dagger/{policy}/seed{seed}/round{round}");
                out.push(
                    StageInstance::new(
                        data_id.clone(),
                        DaggerStage::new(resolved, policy, seed, round)?,
                    )
                    .after(collect.id.clone())
                    .after(previous.clone())
                    .seed(seed),
                );
                data_ids.push(data_id);
                let stage = TrainStage::round(resolved, policy, seed, round, d.init)?;
                let mut inst = StageInstance::new(train_id(policy, seed, round), stage)
                    .after(collect.id.clone());
                for id in &data_ids {
                    inst = inst.after(id.clone());
                }
                if d.init == DaggerInit::FineTune {
                    inst = inst.after(previous);
                }
                out.push(inst.seed(seed));
            }
            if has_bc_baseline(resolved, policy) {
                // The baseline: as many labels as the last round's policy saw, from collect alone.
                let last = train_id(policy, seed, rounds);
                let more_id = format!("collect_more/{policy}/seed{seed}");
                out.push(
                    StageInstance::new(
                        more_id.clone(),
                        CollectMoreStage::new(resolved, policy, rounds)?,
                    )
                    .after(collect.id.clone())
                    .after(last)
                    .seed(seed),
                );
                out.push(
                    StageInstance::new(
                        bc_baseline_train_id(policy, seed),
                        TrainStage::bc_baseline(resolved, policy, seed, rounds)?,
                    )
                    .after(collect.id.clone())
                    .after(more_id)
                    .seed(seed),
                );
            }
        }
    }
    Ok(out)
}
