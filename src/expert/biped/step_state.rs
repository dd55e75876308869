//! The stepping phase machine's state: everything the Bolt expert carries from one tick to the
//! next. It is the whole of what a restart from a recorded state hands over (Algorithm 1):
//! a copy of it, put into a fresh expert at the same robot state, continues the nominal
//! rollout tick for tick.

use nalgebra::Vector3;

use super::controller::GaitCommand;
use super::dcm_stepper::StepSolution;
use super::gait::BipedGait;
use super::swing::SwingTrajectory;
use crate::goal::FootSwitch;

/// Per-foot swing bookkeeping.
#[derive(Debug, Clone, Copy)]
pub(super) struct Swing {
    pub(super) trajectory: SwingTrajectory,
    pub(super) start_t: f64,
}

impl Swing {
    /// A swing starting at `foot` at time `t` with apex height `apex`.
    pub(super) fn start(foot: Vector3<f64>, apex: f64, t: f64) -> Self {
        Self {
            trajectory: SwingTrajectory::start(foot, apex),
            start_t: t,
        }
    }
}

/// The Bolt expert's internal state between ticks (see the module doc).
#[derive(Debug, Clone)]
pub struct StepState {
    pub(super) next_segment: usize,
    pub(super) gait: BipedGait,
    pub(super) pending_gait: Option<BipedGait>,
    pub(super) command: [f64; 2],
    pub(super) stance: usize,
    pub(super) step_start: f64,
    pub(super) stance_foot: Vector3<f64>,
    pub(super) plan: Option<StepSolution>,
    pub(super) flight_start: Option<f64>,
    pub(super) swings: [Swing; 2],
    pub(super) switches: Vec<Vec<FootSwitch>>,
    pub(super) phase: f64,
    pub(super) steps_taken: usize,
    pub(super) last_t: f64,
    pub(super) com: Vector3<f64>,
    pub(super) step_start_com: Vector3<f64>,
    pub(super) velocity_bias: [f64; 2],
    pub(super) ramped: [f64; 2],
    /// Last time each foot reported contact (contact flags flicker for a tick or two).
    pub(super) last_contact: [f64; 2],
    /// Reference heading, rad: the stepper's frame and the trunk's yaw target (the measured yaw
    /// drifts with the swing-leg reaction; steering by it would turn the walk).
    pub(super) heading: f64,
    /// Commanded yaw rate, rad/s.
    pub(super) yaw_rate: f64,
    /// The command (without bias) in the stepper's frame at the last tick.
    pub(super) step_command: [f64; 2],
    /// COM height at the last take-off, m.
    pub(super) takeoff_com_z: f64,
    /// Expected landing time of the current flight, s.
    pub(super) landing_estimate: f64,
    /// Gait requests (time, gait) not yet due, in time order.
    pub(super) requests: Vec<(f64, BipedGait)>,
    /// The published plan in world terms: per foot, (in contact after, target, absolute time).
    pub(super) published: Vec<Vec<(bool, Vector3<f64>, f64)>>,
    /// Whether the current stance foot has touched down since the stance began.
    pub(super) stance_landed: bool,
}

impl StepState {
    /// The state before the first tick: stance on foot 0, the schedule's first segment.
    pub(super) fn new(first: GaitCommand) -> Self {
        let swing = Swing::start(Vector3::zeros(), 0.05, 0.0);
        Self {
            next_segment: 1,
            gait: first.gait,
            pending_gait: None,
            command: [first.vx, first.vy],
            stance: 0,
            step_start: 0.0,
            stance_foot: Vector3::zeros(),
            plan: None,
            flight_start: None,
            swings: [swing, swing],
            switches: vec![Vec::new(), Vec::new()],
            phase: 0.0,
            steps_taken: 0,
            last_t: 0.0,
            com: Vector3::zeros(),
            step_start_com: Vector3::zeros(),
            velocity_bias: [0.0; 2],
            ramped: [0.0; 2],
            last_contact: [f64::NEG_INFINITY; 2],
            heading: 0.0,
            yaw_rate: 0.0,
            step_command: [0.0; 2],
            takeoff_com_z: 0.0,
            landing_estimate: 0.0,
            requests: Vec::new(),
            published: vec![Vec::new(), Vec::new()],
            stance_landed: false,
        }
    }

    /// Which feet hold the robot: the stance foot once it has landed, none in flight. This is
    /// the contact a restart's perturbation keeps fixed (paper eqs. 2-3).
    pub fn active_contacts(&self) -> [bool; 2] {
        let mut out = [false; 2];
        if self.flight_start.is_none() && self.stance_landed {
            out[self.stance] = true;
        }
        out
    }
}
