//! `gaitlab episode --controller policy --policy DIR`: a trained policy from a train stage's
//! output (or its copy under `results/<experiment>/policies/`), optionally shadowed by the
//! expert, which computes its own action on every state the policy visits. The gap between the
//! two is the on-policy imitation error: what behaviour cloning never trained on.

use std::path::Path;
use std::sync::Arc;

use serde_json::json;

use super::episode_controller::{default_expert_section, EpisodeController};
use super::CliError;
use crate::config::schema::ExpertSection;
use crate::eval::{policy_controller, EpisodeSpec, PolicyController, PolicyStart};
use crate::expert::{build_expert, Expert};
use crate::goal::GoalBlock;
use crate::policy::ActionKind;
use crate::policy::Policy;
use crate::robot::{RobotDescription, StateLayout};
use crate::sim::{Actuation, Controller, RobotState};
use crate::stages::collect::dataset_schema;
use crate::stages::train::POLICY_DIR;
use crate::stages::train_record::{TrainRecord, TRAIN_RECORD_FILE};

/// A published policy: weights plus what its inputs and outputs mean.
pub struct TrainedPolicy {
    policy: Policy,
    blocks: Vec<GoalBlock>,
    gaits: Vec<String>,
    action: ActionKind,
    observation: StateLayout,
}

impl TrainedPolicy {
    /// Reads `dir/policy/` and `dir/train.json`.
    pub fn load(dir: &Path) -> Result<Self, CliError> {
        let info = TrainRecord::read(dir).map_err(|e| {
            CliError::Input(format!(
                "--policy {}: {e}; expected a train stage output or \
                 results/<experiment>/policies/<goal>_seed<s>",
                dir.display()
            ))
        })?;
        let observation = StateLayout::parse(&info.observation).ok_or_else(|| {
            CliError::Input(format!(
                "{}: unknown observation layout `{}` (expected one of {})",
                dir.join(TRAIN_RECORD_FILE).display(),
                info.observation,
                StateLayout::NAMES.join(", ")
            ))
        })?;
        let policy = Policy::load(&dir.join(POLICY_DIR))
            .map_err(|e| CliError::Input(format!("--policy {}: {e}", dir.display())))?;
        Ok(Self {
            policy,
            blocks: info.goal.blocks,
            gaits: info.gaits,
            action: info.action,
            observation,
        })
    }

    /// The closed-loop controller for one command, and the actuation its actions need.
    pub fn controller(
        &self,
        desc: &Arc<RobotDescription>,
        expert: &ExpertSection,
        spec: &EpisodeSpec,
    ) -> Result<(PolicyController, Actuation), CliError> {
        // The policy's own layout wins over robot.toml's default: an experiment may have
        // trained it on another (`[robot] observation`), and every layout is computed from
        // the simulated state alone.
        let observed;
        let desc = if self.observation == desc.observation {
            desc
        } else {
            let mut d = (**desc).clone();
            d.observation = self.observation;
            observed = Arc::new(d);
            &observed
        };
        let schema = dataset_schema(desc, &self.gaits, &self.blocks)
            .map_err(|e| CliError::Input(e.to_string()))?;
        policy_controller(
            desc,
            expert,
            self.policy.clone(),
            &self.blocks,
            self.action,
            &schema,
            &PolicyStart::of(spec),
        )
        .map_err(|e| CliError::Input(e.to_string()))
    }
}

/// Width of the time bins the shadow error is reported in, s.
const SHADOW_BIN_S: f64 = 0.25;

/// Gait-phase bins the shadow error is also reported in (per gait cycle).
const SHADOW_PHASE_BINS: usize = 10;

/// The policy drives; the expert (when shadowing) computes its torque on the same state.
pub struct ShadowedPolicy {
    policy: PolicyController,
    actuation: Actuation,
    shadow: Option<Box<dyn Expert>>,
    limits: Vec<f64>,
    tau_policy: Vec<f64>,
    tau_expert: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    /// Per bin: (sum of mean |Δτ| over ticks, ticks, sum of mean |τ_expert|).
    bins: Vec<(f64, usize, f64)>,
    /// The same per (gait, phase bin) of the shadow expert's schedule.
    phase_bins: std::collections::BTreeMap<(String, usize), (f64, usize, f64)>,
    /// The expert's action is applied instead of the policy's (the off-policy gap: BC's own
    /// validation error, measured in closed loop).
    expert_drives: bool,
}

impl ShadowedPolicy {
    /// Wraps `policy`; `shadow` is an expert built for the same command and switches.
    pub fn new(
        policy: PolicyController,
        actuation: Actuation,
        shadow: Option<Box<dyn Expert>>,
        limits: Vec<f64>,
    ) -> Self {
        let nj = limits.len();
        Self {
            policy,
            actuation,
            shadow,
            limits,
            tau_policy: vec![0.0; nj],
            tau_expert: vec![0.0; nj],
            q: vec![0.0; nj],
            qd: vec![0.0; nj],
            bins: Vec::new(),
            phase_bins: std::collections::BTreeMap::new(),
            expert_drives: false,
        }
    }

    /// Builds the controller for `args`' command from a published policy.
    pub fn build(
        desc: &Arc<RobotDescription>,
        dir: &Path,
        spec: &EpisodeSpec,
        shadow: bool,
        expert_drives: bool,
    ) -> Result<(Self, Actuation), CliError> {
        let shadow = shadow || expert_drives;
        let trained = TrainedPolicy::load(dir)?;
        let section = default_expert_section(desc);
        let (controller, actuation) = trained.controller(desc, &section, spec)?;
        let expert = if shadow {
            let mut e = build_expert(desc, &section, &spec.gait, [spec.vx, spec.vy, 0.0], 1)
                .map_err(|e| CliError::Input(e.to_string()))?;
            for (t, g) in &spec.switches {
                e.request_gait(*t, g)
                    .map_err(|m| CliError::Input(format!("--switch {t}:{g}: {m}")))?;
            }
            Some(e)
        } else {
            None
        };
        let mut c = Self::new(
            controller,
            actuation.clone(),
            expert,
            desc.torque_limits.clone(),
        );
        c.expert_drives = expert_drives;
        Ok((c, actuation))
    }
}

impl Controller for ShadowedPolicy {
    fn reset(&mut self, state: &RobotState) {
        self.policy.reset(state);
        if let Some(e) = self.shadow.as_mut() {
            e.reset(state);
        }
    }

    fn act(&mut self, state: &RobotState, command: &mut [f64]) -> Result<(), String> {
        self.policy.act(state, command)?;
        let Some(expert) = self.shadow.as_mut() else {
            return Ok(());
        };
        expert.act(state, &mut self.tau_expert)?;
        let nj = self.limits.len();
        let joints = state.q.len() - nj;
        for i in 0..nj {
            self.q[i] = state.q[joints + i];
            self.qd[i] = state.v[state.v.len() - nj + i];
            self.tau_expert[i] = self.tau_expert[i].clamp(-self.limits[i], self.limits[i]);
        }
        self.actuation.torques(
            command,
            &self.q,
            &self.qd,
            &self.limits,
            &mut self.tau_policy,
        );
        let err = self
            .tau_policy
            .iter()
            .zip(&self.tau_expert)
            .map(|(a, b)| (a - b).abs())
            .sum::<f64>()
            / nj as f64;
        let scale = self.tau_expert.iter().map(|t| t.abs()).sum::<f64>() / nj as f64;
        let bin = (state.t / SHADOW_BIN_S).floor().max(0.0) as usize;
        if self.bins.len() <= bin {
            self.bins.resize(bin + 1, (0.0, 0, 0.0));
        }
        let b = &mut self.bins[bin];
        b.0 += err;
        b.1 += 1;
        b.2 += scale;
        let (gait, phase) = expert.gait_phase(state.t);
        let pb = ((phase * SHADOW_PHASE_BINS as f64).floor() as usize).min(SHADOW_PHASE_BINS - 1);
        let b = self.phase_bins.entry((gait.to_string(), pb)).or_default();
        b.0 += err;
        b.1 += 1;
        b.2 += scale;
        if self.expert_drives {
            self.actuation
                .command_for(&self.tau_expert, &self.q, &self.qd, command);
        }
        Ok(())
    }
}

impl EpisodeController for ShadowedPolicy {
    fn as_controller(&mut self) -> &mut dyn Controller {
        self
    }

    fn stats(&self) -> Option<serde_json::Value> {
        self.shadow.as_ref()?;
        let (sum, n, scale) = self
            .bins
            .iter()
            .fold((0.0, 0usize, 0.0), |a, b| (a.0 + b.0, a.1 + b.1, a.2 + b.2));
        let per_bin: Vec<serde_json::Value> = self
            .bins
            .iter()
            .enumerate()
            .filter(|(_, b)| b.1 > 0)
            .map(|(i, b)| {
                json!({
                    "t": i as f64 * SHADOW_BIN_S,
                    "torque_error_nm": b.0 / b.1 as f64,
                    "expert_torque_nm": b.2 / b.1 as f64,
                })
            })
            .collect();
        let per_phase: Vec<serde_json::Value> = self
            .phase_bins
            .iter()
            .map(|((gait, i), b)| {
                json!({
                    "gait": gait,
                    "phase": *i as f64 / SHADOW_PHASE_BINS as f64,
                    "ticks": b.1,
                    "torque_error_nm": b.0 / b.1.max(1) as f64,
                    "expert_torque_nm": b.2 / b.1.max(1) as f64,
                })
            })
            .collect();
        Some(json!({
            "shadow_expert": {
                "what": if self.expert_drives {
                    "mean over joints of |tau_policy - tau_expert| on the states the expert visits"
                } else {
                    "mean over joints of |tau_policy - tau_expert| on the states the policy visits"
                },
                "torque_error_nm": sum / n.max(1) as f64,
                "expert_torque_nm": scale / n.max(1) as f64,
                "bin_s": SHADOW_BIN_S,
                "bins": per_bin,
                "phase_bins": per_phase,
            }
        }))
    }
}
