//! The episode loop shared by experts, data collection and policy evaluation: a controller
//! reads the state at the control rate and writes a joint command; the simulator steps.

use nalgebra::{DVector, Vector3};
use serde::{Deserialize, Serialize};

use super::simulator::Simulator;
use super::state::RobotState;
use super::termination::{TerminationLimits, TerminationReason};
use super::SimError;

/// Anything that maps the measured state to a joint command at the control rate.
pub trait Controller: Send {
    /// Called once before the first step with the initial state.
    fn reset(&mut self, _state: &RobotState) {}
    /// Writes one command per joint: torques or PD targets, per the simulator's actuation.
    /// Returning `Err` ends the episode as `controller_failed` with the message.
    fn act(&mut self, state: &RobotState, command: &mut [f64]) -> Result<(), String>;
}

/// How long to run and what to record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EpisodeOptions {
    /// Episode length T_max, seconds.
    pub seconds: f64,
    /// Control period, seconds (a multiple of the physics step).
    pub control_dt: f64,
    /// Termination limits.
    pub limits: TerminationLimits,
    /// Record the state every this many control ticks (0 = no trace).
    pub record_every: usize,
    /// Ignore height/attitude limits (not NaN/blow-up) before this time, seconds: lets a
    /// dropped robot land.
    pub grace_s: f64,
}

impl EpisodeOptions {
    /// `seconds` of control at the robot's own rate, judged by its own termination limits
    /// (robot.toml): what every episode of a stage, the CLI and the expert grids runs.
    pub fn for_robot(desc: &crate::robot::RobotDescription, seconds: f64) -> Self {
        Self {
            seconds,
            control_dt: desc.control_dt,
            limits: TerminationLimits::from_description(desc),
            ..Self::default()
        }
    }
}

impl Default for EpisodeOptions {
    fn default() -> Self {
        Self {
            seconds: 10.0,
            control_dt: 0.001,
            limits: TerminationLimits::default(),
            record_every: 0,
            grace_s: 0.0,
        }
    }
}

/// One recorded instant of an episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TraceSample {
    /// Time, seconds.
    pub t: f64,
    /// Configuration.
    pub q: Vec<f64>,
    /// Foot positions, world.
    pub feet: Vec<[f64; 3]>,
    /// Foot contact flags.
    pub contact: Vec<bool>,
}

/// What happened in an episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeOutcome {
    /// Time survived, seconds (T_max when not terminated).
    pub survived_s: f64,
    /// Requested length, seconds.
    pub seconds: f64,
    /// Why it ended early, if it did.
    pub termination: Option<TerminationReason>,
    /// Detail for controller failures.
    pub message: Option<String>,
    /// Mean base velocity over the episode (world x, y), m/s.
    pub mean_velocity: [f64; 2],
    /// Base height at the first and last control tick, m.
    pub base_height: [f64; 2],
    /// Largest |z(t) − z(t_settle)| after the grace period, m.
    pub base_height_drift: f64,
    /// Largest horizontal displacement of a foot while it stayed in contact, m.
    pub max_foot_slip: f64,
    /// Recorded trace (if asked for).
    pub trace: Vec<TraceSample>,
}

impl EpisodeOutcome {
    /// Whether the episode ran to its end.
    pub fn survived(&self) -> bool {
        self.termination.is_none()
    }

    /// ‖v̄ − v_cmd‖ over world (x, y): the one velocity-tracking error of an episode (the eval
    /// stage's ε compares against the expert's v̄ instead, `eval::metrics::scaled_error`).
    pub fn velocity_error(&self, command: [f64; 2]) -> f64 {
        let [mx, my] = self.mean_velocity;
        (mx - command[0]).hypot(my - command[1])
    }
}

/// Runs `controller` on `sim` from its current state for `options.seconds`.
pub fn run_episode(
    sim: &mut Simulator,
    controller: &mut dyn Controller,
    options: &EpisodeOptions,
) -> Result<EpisodeOutcome, SimError> {
    let dt = sim.options().dt;
    let decimation = (options.control_dt / dt).round().max(1.0) as usize;
    if ((decimation as f64) * dt - options.control_dt).abs() > 1e-9 {
        return Err(SimError::Option {
            key: "control_dt",
            expected: "a whole multiple of the physics step",
            got: format!("{} s with a {} s step", options.control_dt, dt),
        });
    }
    let n_joints = sim.description().model.n_joints();
    let n_feet = sim.state().foot_pos.len();
    let mut command = vec![0.0; n_joints];
    let t0 = sim.time();
    let start = sim.state().clone();
    controller.reset(&start);
    let steps = (options.seconds / dt).round() as usize;
    let mut trace = Vec::new();
    let mut termination = None;
    let mut message = None;
    let mut settle_z: Option<f64> = None;
    let mut drift: f64 = 0.0;
    let mut touchdown: Vec<Option<Vector3<f64>>> = vec![None; n_feet];
    let mut slip: f64 = 0.0;
    let mut survived = options.seconds;
    let p_start = start.base_position();
    let mut p_end = p_start;
    let mut tick = 0usize;
    for k in 0..steps {
        if k % decimation == 0 {
            let state = sim.state();
            if options.record_every > 0 && tick.is_multiple_of(options.record_every) {
                trace.push(sample(state));
            }
            tick += 1;
            if let Err(e) = controller.act(state, &mut command) {
                termination = Some(TerminationReason::ControllerFailed);
                message = Some(e);
                survived = sim.time() - t0;
                break;
            }
        }
        sim.step(&command)?;
        let state = sim.state();
        let elapsed = sim.time() - t0;
        let in_grace = elapsed < options.grace_s;
        let reason = match options.limits.check(state) {
            Some(r @ (TerminationReason::NonFinite | TerminationReason::BlowUp)) => Some(r),
            Some(r) if !in_grace => Some(r),
            _ => None,
        };
        if let Some(r) = reason {
            termination = Some(r);
            if r == TerminationReason::BlowUp {
                message = Some(blow_up_detail(sim, options.limits.max_speed));
            }
            survived = elapsed;
            break;
        }
        p_end = state.base_position();
        if !in_grace && state.floating_base {
            let z = state.q[2];
            let z0 = *settle_z.get_or_insert(z);
            drift = drift.max((z - z0).abs());
        }
        if !in_grace {
            for (f, td) in touchdown.iter_mut().enumerate() {
                if state.contact[f] {
                    let p = state.foot_pos[f];
                    let p0 = *td.get_or_insert(p);
                    slip = slip.max(((p - p0).xy()).norm());
                } else {
                    *td = None;
                }
            }
        }
    }
    if options.record_every > 0 {
        trace.push(sample(sim.state()));
    }
    let span = survived.max(dt);
    Ok(EpisodeOutcome {
        survived_s: survived,
        seconds: options.seconds,
        termination,
        message,
        mean_velocity: [(p_end.x - p_start.x) / span, (p_end.y - p_start.y) / span],
        base_height: [p_start.z, p_end.z],
        base_height_drift: drift,
        max_foot_slip: slip,
        trace,
    })
}

/// Which velocity entry passed the blow-up guard, and for a joint where it stood against its
/// URDF range and what torque drove it: tells a bounded action that ran a joint through its
/// (unmodelled) stop from a simulator that diverged.
fn blow_up_detail(sim: &Simulator, max_speed: f64) -> String {
    let state = sim.state();
    let Some((i, v)) = state
        .v
        .iter()
        .copied()
        .enumerate()
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
    else {
        return "empty velocity vector".to_string();
    };
    let nvb = if state.floating_base { 6 } else { 0 };
    if i < nvb {
        return format!("base velocity v[{i}] = {v:.1} (guard {max_speed})");
    }
    let j = i - nvb;
    let model = &sim.description().model;
    let name = model.joint_names().get(j).cloned().unwrap_or_default();
    let q = state.joint_positions().get(j).copied().unwrap_or(f64::NAN);
    let (lo, hi) = model
        .joint_limits()
        .get(j)
        .map_or((f64::NAN, f64::NAN), |l| (l.lower, l.upper));
    let tau = sim.applied_torques().get(j).copied().unwrap_or(f64::NAN);
    format!(
        "joint {name} at {v:.1} rad/s (guard {max_speed}), q = {q:.2} rad (URDF range \
         [{lo:.2}, {hi:.2}]), applied torque {tau:.1} N·m"
    )
}

fn sample(state: &RobotState) -> TraceSample {
    TraceSample {
        t: state.t,
        q: state.q.iter().copied().collect(),
        feet: state.foot_pos.iter().map(|p| [p.x, p.y, p.z]).collect(),
        contact: state.contact.clone(),
    }
}

/// Convenience for tests and tools: the state vectors as plain `DVector`s.
pub fn state_vectors(state: &RobotState) -> (DVector<f64>, DVector<f64>) {
    (state.q.clone(), state.v.clone())
}
