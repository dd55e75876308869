//! `BipedDcmExpert`: Bolt's walking/running expert as a torque-actuated `sim::Controller`.
//!
//! Every tick: measure COM and DCM with our model, solve the stepper QP for the next step and
//! the stance duration (walking) or stance plus flight (running), advance the swing foot towards
//! the moving step, and map the stance force (centroidal controller) and the swing impedance to
//! joint torques through the foot Jacobians. The stance switches when the planned time is up
//! (walking) or when the landing foot touches down after the flight (running); a stance foot
//! that is not on the ground reaches down instead of pushing. Walking steps are planned in the
//! trunk's yaw frame, running steps in the reference heading frame; the command keeps its
//! direction in the reference heading frame. Gait changes (schedule or `request_gait`) take
//! effect at the next touchdown; commands are followed through an acceleration ramp.

use crate::expert::solve_times::{SolveStats, SolveTimes};
use std::sync::Arc;

use nalgebra::{DMatrix, UnitQuaternion, Vector2, Vector3};

use super::centroidal::{CentroidalController, CentroidalGains, CentroidalTarget};
use super::dcm_stepper::{nominal_offset, DcmStepper, StepSolution, StepperInput, StepperWeights};
use super::error::BipedError;
use super::gait::{BipedGait, GaitParams};
use super::impedance::ImpedanceGains;
use super::step_state::{StepState, Swing};
use crate::goal::FootSwitch;
use crate::robot::{
    center_of_mass_velocity, com_from_placements, frame_jacobian_into, gravity_torques, FrameId,
    RobotData, RobotDescription, RobotModel,
};
use crate::sim::{Controller, RobotState};

/// A command segment: from time `t` on, this gait and velocity.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GaitCommand {
    /// Start time of the segment, s (episode time).
    pub t: f64,
    /// Gait of the segment.
    pub gait: BipedGait,
    /// Commanded forward velocity (heading frame), m/s.
    pub vx: f64,
    /// Commanded lateral velocity (heading frame), m/s.
    pub vy: f64,
}

/// Settings of the biped expert.
#[derive(Debug, Clone, PartialEq)]
pub struct BipedExpertOptions {
    /// Walking timing and bounds.
    pub walk: GaitParams,
    /// Running timing and bounds.
    pub run: GaitParams,
    /// Stepper QP weights.
    pub weights: StepperWeights,
    /// Centroidal controller gains while walking. The yaw hold keeps the trunk near the
    /// reference heading: without it fast walks yawed 90° in 6 s (stance forces at the hip's
    /// lateral offset twist the trunk), the walk became a side-step and the next switch to
    /// running, planned in the reference heading, fell; kb 3, db 0.1 took the switching grid's
    /// 100 expert episodes 93 → 100 % (`cargo bench --bench dcm -- replay`). Walking backwards
    /// on a diagonal still turned the trunk past 130° on the native backend and fell (three of
    /// the 36 polar directions); kb 5, db 0.15 walks all 36 on both backends and keeps the
    /// switching grid at 100 (rapier) and 99 (native). kb 8, db 0.2 holds the heading within
    /// 20° but loses two fast run → walk switches on both (`-- polar|replay ... backend=native`).
    pub centroidal: CentroidalGains,
    /// Centroidal gains while running: a yaw hold (the short stances and flights let the trunk
    /// spin, which a heading-frame stepper cannot follow: at yaw gain 1 the trunk drifted 24° in
    /// 4 s at 1.15 m/s; 3 keeps it within 10° and lifted walk/run switching from 81 to 87 %)
    /// and a softer moment weight.
    pub centroidal_run: CentroidalGains,
    /// Swing-foot impedance.
    pub swing: ImpedanceGains,
    /// Torque limit per joint, Nm (applied on top of the URDF effort limits).
    pub torque_limit: f64,
    /// How many future switches per foot the plan publishes.
    pub horizon: usize,
    /// Touchdown target height of the foot frame below its contact height, m (firm landings).
    pub touchdown_depth: f64,
    /// Per-step integral gain on the velocity error (stepper command = command + bias): removes
    /// the steady drift the LIPM leaves on the real robot.
    pub velocity_integral: f64,
    /// Bound of the integrated velocity bias, m/s. The running LIPM under-predicts how far a
    /// stance carries the robot, so fast running needs a large bias: at 0.2 the run grid's
    /// mean error was 0.172 m/s (1.2 reached 0.75), at 0.8 with running's ±0.4 m step-length
    /// bounds it is 0.083, walking's 0.075 → 0.043, and the seeded switching sequences survive
    /// 19/20 against 18/20 (`cargo bench --bench dcm -- grid run vbl=0.2 rlb=0.2`).
    pub velocity_bias_limit: f64,
    /// The stepper follows a command changing at most this fast, m/s².
    pub command_acceleration: f64,
    /// Joint damping of unloaded legs, N·m·s/rad (the light shank needs it at 1 kHz).
    pub joint_damping: f64,
    /// Largest horizontal distance of a swing target from its hip, m.
    pub max_reach: f64,
    /// Plan walking steps in the trunk's yaw frame (command rotated into it) rather than in
    /// the reference heading frame (running always uses the reference heading: its short
    /// stances cannot follow a yawing trunk; grid 70 % vs 96 %).
    pub walk_in_trunk_frame: bool,
}

impl Default for BipedExpertOptions {
    fn default() -> Self {
        Self {
            walk: GaitParams::walking(),
            run: GaitParams::running(),
            weights: StepperWeights::default(),
            centroidal: CentroidalGains {
                kb: [30.0, 5.0, 5.0],
                db: [1.5, 1.2, 0.15],
                ..CentroidalGains::default()
            },
            centroidal_run: CentroidalGains {
                kb: [30.0, 5.0, 3.0],
                db: [1.5, 1.2, 0.1],
                moment_weight: 30.0,
                ..CentroidalGains::default()
            },
            swing: ImpedanceGains::swing(),
            torque_limit: 1000.0,
            horizon: 2,
            touchdown_depth: 0.005,
            velocity_integral: 0.15,
            velocity_bias_limit: 0.8,
            command_acceleration: 1.0,
            joint_damping: 0.08,
            max_reach: 0.3,
            walk_in_trunk_frame: true,
        }
    }
}

/// A contact flag counts for this long after it was last seen, s.
const CONTACT_MEMORY: f64 = 0.004;
/// A flight lasts at most this much longer than planned before the stance switches anyway, s.
const LANDING_TIMEOUT: f64 = 0.08;
/// An unloaded stance foot reaches this far below its contact height, m.
const REACH_DEPTH: f64 = 0.02;

/// The DCM stepping expert for Bolt.
pub struct BipedDcmExpert {
    options: BipedExpertOptions,
    model: Arc<RobotModel>,
    data: RobotData,
    feet: [FrameId; 2],
    leg_joints: [[usize; 3]; 2],
    foot_radius: f64,
    torque_limits: Vec<f64>,
    stepper: DcmStepper,
    centroidal: CentroidalController,
    /// The phase machine: all that a restart hands over.
    st: StepState,
    /// Set by `restore`: the next `reset` keeps the handed-over state.
    resume: bool,
    schedule: Vec<GaitCommand>,
    jacobian: DMatrix<f64>,
    gravity: Vec<f64>,
    /// Stepper solve times and failures (a failed solve keeps the step's previous plan).
    solve_times: SolveTimes,
}

impl std::fmt::Debug for BipedDcmExpert {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BipedDcmExpert")
            .field("gait", &self.st.gait)
            .field("command", &self.st.command)
            .field("stance", &self.st.stance)
            .finish_non_exhaustive()
    }
}

impl BipedDcmExpert {
    /// An expert for a two-footed robot (feet in description order: left, right) with a
    /// command schedule; the first segment applies from the start.
    pub fn new(
        desc: &RobotDescription,
        options: BipedExpertOptions,
        schedule: Vec<GaitCommand>,
    ) -> Result<Self, BipedError> {
        let robot_err = |what: String| BipedError::Robot {
            robot: desc.name.clone(),
            what,
        };
        if desc.foot_frames.len() != 2 {
            return Err(robot_err(format!(
                "expected 2 feet, got {}",
                desc.foot_frames.len()
            )));
        }
        let model = desc.model.clone();
        let joint_offset = model.joint_v_offset();
        let mut leg_joints = [[0usize; 3]; 2];
        for (f, name) in desc.feet.iter().enumerate() {
            let prefix: String = name.chars().take(2).collect();
            let idx: Vec<usize> = model
                .joint_names()
                .iter()
                .enumerate()
                .filter(|(_, j)| j.starts_with(&prefix))
                .map(|(i, _)| i)
                .collect();
            if idx.len() != 3 {
                return Err(robot_err(format!(
                    "foot `{name}`: expected 3 joints named {prefix}_*, got {}",
                    idx.len()
                )));
            }
            leg_joints[f] = [
                idx[0] + joint_offset,
                idx[1] + joint_offset,
                idx[2] + joint_offset,
            ];
        }
        let mut schedule = schedule;
        schedule.sort_by(|a, b| a.t.total_cmp(&b.t));
        let first = schedule.first().copied().unwrap_or(GaitCommand {
            t: 0.0,
            gait: BipedGait::Walk,
            vx: 0.0,
            vy: 0.0,
        });
        let stepper = DcmStepper::new(options.weights)?;
        let centroidal = CentroidalController::new(options.centroidal, model.total_mass());
        let torque_limits = desc
            .torque_limits
            .iter()
            .map(|l| l.min(options.torque_limit))
            .collect();
        let nv = model.nv();
        let data = model.new_data();
        Ok(Self {
            options,
            feet: [desc.foot_frames[0], desc.foot_frames[1]],
            leg_joints,
            foot_radius: desc.foot_radius,
            torque_limits,
            stepper,
            st: StepState::new(first),
            resume: false,
            centroidal,
            schedule,
            jacobian: DMatrix::zeros(6, nv),
            gravity: vec![0.0; nv],
            solve_times: SolveTimes::default(),
            data,
            model,
        })
    }
}

impl BipedDcmExpert {
    /// A copy of the phase machine as of the last tick: what a restart from the state that
    /// tick led to hands over.
    pub fn snapshot(&self) -> StepState {
        self.st.clone()
    }

    /// Continues from a [`snapshot`](Self::snapshot) of an expert with the same options and
    /// schedule: the next `reset` keeps it, so the episode resumes mid-step.
    pub fn restore(&mut self, state: &StepState) {
        self.st = state.clone();
        self.resume = true;
    }

    /// The feet holding the robot as of the last tick: the landed stance foot, none in flight.
    pub fn active_contacts(&self) -> [bool; 2] {
        self.st.active_contacts()
    }

    /// The active gait.
    pub fn gait(&self) -> BipedGait {
        self.st.gait
    }

    /// Sets the commanded velocity (vx, vy in the reference heading frame, m/s) and yaw rate
    /// (rad/s); the stepper follows it at `command_acceleration`.
    pub fn set_command(&mut self, vx: f64, vy: f64, yaw_rate: f64) {
        self.st.command = [vx, vy];
        self.st.yaw_rate = yaw_rate;
    }

    /// Requests `gait` from time `t` on; it takes over at the first touchdown after `t`.
    pub fn request_gait(&mut self, t: f64, gait: BipedGait) {
        self.st.requests.push((t, gait));
        self.st.requests.sort_by(|a, b| a.0.total_cmp(&b.0));
    }

    /// The gait that runs after the pending switch, if one is pending.
    pub fn pending_gait(&self) -> Option<BipedGait> {
        self.st.pending_gait
    }

    /// The published plan as seen from `state`: the next `k` switches of each foot, targets
    /// in `state`'s base frame and times from `state.t` (the last published switch repeats
    /// when the plan is shorter than `k`).
    pub fn switches_at(&self, state: &RobotState, k: usize, out: &mut Vec<Vec<FootSwitch>>) {
        out.resize(2, Vec::new());
        let base = state.base_position();
        let rot = state.base_orientation();
        for (foot, dst) in out.iter_mut().enumerate() {
            dst.clear();
            let plan = &self.st.published[foot];
            for j in 0..k {
                let Some(&(contact, target, at)) = plan.get(j).or(plan.last()) else {
                    dst.push(FootSwitch::default());
                    continue;
                };
                let b = if contact {
                    let b = rot.inverse() * (target - base);
                    [b.x, b.y, b.z]
                } else {
                    [0.0; 3]
                };
                dst.push(FootSwitch {
                    in_contact_after: contact,
                    target_base: b,
                    time_to_switch: (at - state.t).max(0.0),
                });
            }
        }
    }

    /// Stepper QP statistics so far.
    pub fn solve_stats(&self) -> SolveStats {
        self.solve_times.stats()
    }

    /// The commanded velocity (vx, vy), heading frame.
    pub fn command(&self) -> [f64; 2] {
        self.st.command
    }

    /// Index of the stance foot (0 = left, 1 = right in description order).
    pub fn stance(&self) -> usize {
        self.st.stance
    }

    /// Whether the robot is in a planned flight phase.
    pub fn in_flight(&self) -> bool {
        self.st.flight_start.is_some()
    }

    /// The last stepper solution.
    pub fn plan(&self) -> Option<&StepSolution> {
        self.st.plan.as_ref()
    }

    /// Steps completed so far.
    pub fn steps_taken(&self) -> usize {
        self.st.steps_taken
    }

    /// The published plan: `switches()[foot][k]`, the k-th next contact switch of each foot
    /// (touchdown targets in the base frame), `options.horizon` per foot.
    pub fn switches(&self) -> &[Vec<FootSwitch>] {
        &self.st.switches
    }

    /// Phase of the current gait cycle (two steps) in [0, 1).
    pub fn phase(&self) -> f64 {
        self.st.phase
    }

    fn params(&self) -> GaitParams {
        match self.st.gait {
            BipedGait::Walk => self.options.walk,
            BipedGait::Run => self.options.run,
        }
    }

    fn apply_schedule(&mut self, t: f64) {
        while let Some(&(tr, g)) = self.st.requests.first() {
            if tr > t + 1e-9 {
                break;
            }
            self.st.requests.remove(0);
            self.st.pending_gait = (g != self.st.gait).then_some(g);
        }
        while self.st.next_segment < self.schedule.len()
            && self.schedule[self.st.next_segment].t <= t
        {
            let seg = self.schedule[self.st.next_segment];
            self.st.command = [seg.vx, seg.vy];
            if seg.gait != self.st.gait {
                self.st.pending_gait = Some(seg.gait);
            }
            self.st.next_segment += 1;
        }
    }

    /// Ends the current step: the other foot becomes the stance foot at its measured position.
    fn switch_stance(&mut self, state: &RobotState, t: f64) {
        let span = t - self.st.step_start;
        let old = self.st.stance;
        self.st.stance = 1 - old;
        self.st.stance_foot = state.foot_pos[self.st.stance];
        self.st.stance_landed = self.grounded(self.st.stance, t);
        self.st.step_start = t;
        if self.st.flight_start.take().is_none() {
            // Walking: the old stance foot lifts off now; when running it left at take-off.
            self.st.swings[old] = Swing::start(state.foot_pos[old], self.params().swing_apex, t);
        }
        if span > 0.05 {
            let yaw = self.st.heading;
            let avg = nalgebra::Rotation2::new(-yaw)
                * ((self.st.com - self.st.step_start_com).xy() / span);
            let lim = self.options.velocity_bias_limit;
            for i in 0..2 {
                let e = self.st.ramped[i] - avg[i];
                self.st.velocity_bias[i] = (self.st.velocity_bias[i]
                    + self.options.velocity_integral * e)
                    .clamp(-lim, lim);
            }
        }
        self.st.step_start_com = self.st.com;
        if let Some(g) = self.st.pending_gait.take() {
            self.st.gait = g;
        }
        self.st.plan = None;
        self.st.steps_taken += 1;
    }

    /// Whether `foot` touched the ground within the last few ticks.
    fn grounded(&self, foot: usize, t: f64) -> bool {
        t - self.st.last_contact[foot] < CONTACT_MEMORY
    }

    /// Where the swing foot `foot` is sent: the planned step, but never beyond the leg's reach
    /// (a stretched leg is singular and the Cartesian impedance would spin its light links up).
    fn swing_target(
        &self,
        plan: &StepSolution,
        base: Vector3<f64>,
        yaw: f64,
        p: &GaitParams,
        foot: usize,
    ) -> Vector2<f64> {
        let side = if foot == 0 { 1.0 } else { -1.0 };
        let hip =
            base.xy() + nalgebra::Rotation2::new(yaw) * Vector2::new(0.0, side * p.lateral_offset);
        let d = plan.step - hip;
        let reach = self.options.max_reach;
        if d.norm() > reach {
            hip + d * (reach / d.norm())
        } else {
            plan.step
        }
    }

    /// Gravity compensation and joint damping of a leg that carries no load.
    fn add_free_leg_terms(&self, foot: usize, v: &nalgebra::DVector<f64>, tau: &mut [f64]) {
        let off = self.model.joint_v_offset();
        for &c in &self.leg_joints[foot] {
            tau[c - off] += self.gravity[c] - self.options.joint_damping * v[c];
        }
    }

    fn ground_height(&self) -> f64 {
        self.foot_radius - self.options.touchdown_depth
    }

    fn leg_torques(&self, foot: usize, force: Vector3<f64>, tau: &mut [f64]) {
        for (k, &c) in self.leg_joints[foot].iter().enumerate() {
            let mut s = 0.0;
            for r in 0..3 {
                s += self.jacobian[(r, c)] * force[r];
            }
            tau[self.leg_joints[foot][k] - self.model.joint_v_offset()] += s;
        }
    }

    /// Relative velocity of a foot with respect to the base origin due to the leg joints.
    fn leg_velocity(&self, foot: usize, v: &nalgebra::DVector<f64>) -> Vector3<f64> {
        let mut out = Vector3::zeros();
        for &c in &self.leg_joints[foot] {
            for r in 0..3 {
                out[r] += self.jacobian[(r, c)] * v[c];
            }
        }
        out
    }

    fn publish(&mut self, state: &RobotState, t: f64, yaw: f64) {
        let p = self.params();
        let horizon = self.options.horizon;
        let base = state.base_position();
        let rot = state.base_orientation();
        let to_base = |w: Vector2<f64>, z: f64| {
            let b = rot.inverse() * (Vector3::new(w.x, w.y, z) - base);
            [b.x, b.y, b.z]
        };
        for s in self.st.switches.iter_mut() {
            s.clear();
        }
        for s in self.st.published.iter_mut() {
            s.clear();
        }
        let Some(plan) = self.st.plan else { return };
        let first_target = self.swing_target(&plan, base, yaw, &p, 1 - self.st.stance);
        let t_step = t - self.st.step_start;
        let (mut liftoff, mut landing) = match self.st.flight_start {
            Some(_) => (-1.0, self.st.landing_estimate - t),
            None => (plan.duration - t_step, plan.duration - t_step + plan.flight),
        };
        let mut stance = self.st.stance;
        let mut target = first_target;
        let heading = nalgebra::Rotation2::new(yaw);
        let flight_nom = if p.has_flight() { p.flight } else { 0.0 };
        let z = self.foot_radius;
        while self.st.switches.iter().any(|s| s.len() < horizon) {
            if liftoff >= 0.0 && self.st.switches[stance].len() < horizon {
                self.st.switches[stance].push(FootSwitch {
                    in_contact_after: false,
                    target_base: [0.0; 3],
                    time_to_switch: liftoff,
                });
                self.st.published[stance].push((false, Vector3::zeros(), t + liftoff));
            }
            let other = 1 - stance;
            if self.st.switches[other].len() < horizon {
                self.st.switches[other].push(FootSwitch {
                    in_contact_after: true,
                    target_base: to_base(target, z),
                    time_to_switch: landing.max(0.0),
                });
                self.st.published[other].push((
                    true,
                    Vector3::new(target.x, target.y, z),
                    t + landing.max(0.0),
                ));
            }
            // The following step is taken as nominal.
            let (step, _) = nominal_offset(
                &p,
                other == 0,
                self.st.step_command,
                p.tau_nominal(),
                flight_nom,
            );
            target += heading * step;
            liftoff = landing.max(0.0) + p.stance;
            landing = liftoff + flight_nom;
            stance = other;
        }
        let period = plan.duration + plan.flight;
        let within = match self.st.flight_start {
            Some(f0) => (plan.duration + (t - f0)) / period.max(1e-6),
            None => t_step / period.max(1e-6),
        };
        self.st.phase =
            (0.5 * self.st.stance as f64 + 0.5 * within.clamp(0.0, 0.999)).rem_euclid(1.0);
    }

    fn step(&mut self, state: &RobotState, tau: &mut [f64]) -> Result<(), BipedError> {
        let t = state.t;
        let dt = (t - self.st.last_t).clamp(1e-4, 0.01);
        self.st.last_t = t;
        for (last, &c) in self.st.last_contact.iter_mut().zip(&state.contact) {
            if c {
                *last = t;
            }
        }
        if !self.st.stance_landed && self.grounded(self.st.stance, t) {
            // The step was planned from where the foot was at the switch; re-anchor the
            // stepper at the actual touchdown point.
            self.st.stance_landed = true;
            self.st.stance_foot = state.foot_pos[self.st.stance];
        }
        self.apply_schedule(t);
        let dv = self.options.command_acceleration * dt;
        for i in 0..2 {
            self.st.ramped[i] += (self.st.command[i] - self.st.ramped[i]).clamp(-dv, dv);
        }
        let q = &state.q;
        let v = &state.v;
        let g = gravity_torques(&self.model, &mut self.data, q);
        self.gravity.copy_from_slice(g.as_slice());
        let com_vel = center_of_mass_velocity(&self.model, &mut self.data, q, v);
        let com = com_from_placements(&self.model, &self.data);
        self.st.com = com;
        let rot: UnitQuaternion<f64> = state.base_orientation();
        self.st.heading += self.st.yaw_rate * dt;
        // Steps are planned in the trunk's heading frame, so that the nominal stance width
        // stays under the hips whatever the trunk yaw; the command keeps its direction in the
        // reference heading frame (the trunk may yaw, the walk does not turn).
        let yaw = if self.options.walk_in_trunk_frame && self.st.gait == BipedGait::Walk {
            rot.euler_angles().2
        } else {
            self.st.heading
        };
        let to_step_frame = nalgebra::Rotation2::new(self.st.heading - yaw);
        let cmd = to_step_frame
            * Vector2::new(
                self.st.ramped[0] + self.st.velocity_bias[0],
                self.st.ramped[1] + self.st.velocity_bias[1],
            );
        let nominal_cmd = to_step_frame * Vector2::new(self.st.ramped[0], self.st.ramped[1]);
        self.st.step_command = [nominal_cmd.x, nominal_cmd.y];
        let base = state.base_position();
        let base_vel = state.base_linear_velocity_world();
        let omega_world = state.base_angular_velocity_world();

        let mut p = self.params();
        let t_step = t - self.st.step_start;
        if self.st.flight_start.is_none() {
            let input = StepperInput {
                t: t_step,
                dcm: com.xy() + com_vel.xy() / p.omega,
                stance_foot: self.st.stance_foot.xy(),
                com_velocity: com_vel.xy(),
                yaw,
                stance_is_left: self.st.stance == 0,
                command: [cmd.x, cmd.y],
                gait: p,
            };
            let started = std::time::Instant::now();
            let solved = self.stepper.solve(&input);
            self.solve_times.record(started.elapsed(), solved.is_ok());
            // A failed solve (rare: iteration limit on a far-off state) keeps the last plan of
            // this step rather than ending the episode.
            let sol = match (solved, self.st.plan) {
                (Ok(sol), _) => sol,
                (Err(_), Some(prev)) => prev,
                (Err(e), None) => return Err(e),
            };
            self.st.plan = Some(sol);
            if t_step + 0.5 * dt >= sol.duration {
                if p.has_flight() && sol.flight > 0.02 {
                    self.st.flight_start = Some(t);
                    self.st.takeoff_com_z = com.z;
                    self.st.landing_estimate = t + sol.flight;
                    let old = self.st.stance;
                    self.st.swings[old] = Swing::start(state.foot_pos[old], p.swing_apex, t);
                } else {
                    self.switch_stance(state, t);
                    return self.step(state, tau);
                }
            }
        } else if let (Some(f0), Some(plan)) = (self.st.flight_start, self.st.plan) {
            let other = 1 - self.st.stance;
            let elapsed = t - f0;
            // Land on contact, not on the clock: a take-off off its planned speed lands early
            // or late, and a stance started in the air pushes the leg against nothing.
            if (state.contact[other] && elapsed > 0.3 * plan.flight)
                || elapsed + 0.5 * dt >= plan.flight + LANDING_TIMEOUT
            {
                self.switch_stance(state, t);
                return self.step(state, tau);
            }
        }
        p = self.params();
        self.centroidal.gains = match self.st.gait {
            BipedGait::Walk => self.options.centroidal,
            BipedGait::Run => self.options.centroidal_run,
        };
        let plan = self.st.plan.ok_or_else(|| BipedError::Solve {
            t,
            status: "no plan".into(),
        })?;

        for x in tau.iter_mut() {
            *x = 0.0;
        }
        let ground = self.ground_height();
        let upright = UnitQuaternion::from_euler_angles(0.0, 0.0, self.st.heading);
        let swing_foot = 1 - self.st.stance;
        let step_end = self.st.step_start + plan.duration;
        if self.st.flight_start.is_some() {
            // Ballistic COM: the foot lands when the COM is back at its take-off height. The
            // take-off speed rarely matches the plan exactly; the clock would mislead the
            // published switch time.
            let g = crate::robot::GRAVITY;
            let dz = com.z - self.st.takeoff_com_z;
            let disc = com_vel.z * com_vel.z + 2.0 * g * dz;
            let left = if disc > 0.0 {
                ((com_vel.z + disc.sqrt()) / g).max(0.0)
            } else {
                0.0
            };
            self.st.landing_estimate = t + left;
        }
        // The swing keeps the planned flight (landing on the estimate instead made running
        // collapse: grid 96 % -> 43 %); only the published switch time uses the estimate.
        let landing_t = match self.st.flight_start {
            Some(f0) => f0 + plan.flight,
            None => step_end + plan.flight,
        };
        for foot in 0..2 {
            frame_jacobian_into(&self.model, &self.data, self.feet[foot], &mut self.jacobian);
            let foot_pos = self.data.frame_position(self.feet[foot]);
            let airborne_stance = foot == self.st.stance && self.st.flight_start.is_some();
            let unloaded_stance =
                foot == self.st.stance && !airborne_stance && !self.grounded(foot, t);
            if unloaded_stance {
                // Stance foot off the ground (not yet landed, or bounced): a stance force would
                // spin the light leg up; reach down to the stance point instead.
                let target = Vector3::new(
                    self.st.stance_foot.x,
                    self.st.stance_foot.y,
                    ground - REACH_DEPTH,
                );
                let rel = foot_pos - base;
                let rel_vel = self.leg_velocity(foot, v);
                let force = self
                    .options
                    .swing
                    .force(target - base - rel, -base_vel - rel_vel);
                self.leg_torques(foot, force, tau);
                self.add_free_leg_terms(foot, v, tau);
            } else if foot == self.st.stance && !airborne_stance {
                let (z_d, vz_d, az_d) = if p.has_flight() {
                    // Compress and extend so that take-off reaches the vertical speed of the
                    // planned flight: z = z0 − δ sin(πs), δπ/T = g t_f / 2.
                    let period = plan.duration.max(0.02);
                    let delta =
                        crate::robot::GRAVITY * plan.flight * period / (2.0 * std::f64::consts::PI);
                    let w = std::f64::consts::PI / period;
                    let s = (w * t_step).min(std::f64::consts::PI);
                    (
                        p.com_height - delta * s.sin(),
                        -delta * w * s.cos(),
                        delta * w * w * s.sin(),
                    )
                } else {
                    (p.com_height, 0.0, 0.0)
                };
                let target = CentroidalTarget {
                    com: Vector3::new(com.x, com.y, z_d),
                    com_velocity: Vector3::new(com_vel.x, com_vel.y, vz_d),
                    com_acceleration: Vector3::new(0.0, 0.0, az_d),
                    orientation: upright,
                };
                let (mut f, m) =
                    self.centroidal
                        .desired_wrench(&target, com, com_vel, rot, omega_world);
                // The stepper assumes the LIPM: the stance force points from the foot to the COM.
                let lever = com - foot_pos;
                if lever.z > 0.05 {
                    f.x += f.z * lever.x / lever.z;
                    f.y += f.z * lever.y / lever.z;
                }
                let grf = self.centroidal.distribute(f, m, foot_pos - com);
                self.leg_torques(foot, -grf, tau);
            } else {
                let (target, end_t) = if foot == swing_foot {
                    let step = self.swing_target(&plan, base, yaw, &p, foot);
                    (Vector3::new(step.x, step.y, ground), landing_t)
                } else {
                    // Airborne former stance foot: tuck under its hip until it gets a step.
                    let side = if foot == 0 { 1.0 } else { -1.0 };
                    let hip = base.xy()
                        + nalgebra::Rotation2::new(yaw)
                            * Vector2::new(0.0, side * 0.5 * p.lateral_offset);
                    let end = landing_t + p.stance + p.flight;
                    (Vector3::new(hip.x, hip.y, ground), end)
                };
                let sw = &mut self.st.swings[foot];
                let elapsed = t - sw.start_t;
                sw.trajectory.apex = p.swing_apex;
                sw.trajectory
                    .advance(dt, target, elapsed, (end_t - sw.start_t).max(elapsed + dt));
                let desired_rel = sw.trajectory.position - base;
                let desired_vel = sw.trajectory.velocity - base_vel;
                let rel = foot_pos - base;
                let rel_vel = self.leg_velocity(foot, v);
                let force = self
                    .options
                    .swing
                    .force(desired_rel - rel, desired_vel - rel_vel);
                self.leg_torques(foot, force, tau);
                self.add_free_leg_terms(foot, v, tau);
            }
        }
        for (x, lim) in tau.iter_mut().zip(&self.torque_limits) {
            *x = x.clamp(-lim, *lim);
        }
        self.publish(state, t, yaw);
        Ok(())
    }
}

impl Controller for BipedDcmExpert {
    fn reset(&mut self, state: &RobotState) {
        if std::mem::take(&mut self.resume) {
            // A restart (Algorithm 1): the handed-over phase machine already describes `state`.
            return;
        }
        self.st.stance = 0;
        self.st.step_start = state.t;
        self.st.last_t = state.t - 0.001;
        self.st.stance_foot = state.foot_pos[0];
        self.st.plan = None;
        self.st.flight_start = None;
        self.st.pending_gait = None;
        self.st.next_segment = 1;
        if let Some(first) = self.schedule.first() {
            self.st.gait = first.gait;
            self.st.command = [first.vx, first.vy];
        }
        self.st.steps_taken = 0;
        self.st.last_contact = [f64::NEG_INFINITY; 2];
        self.st.heading = state.base_rpy().z;
        self.st.stance_landed = false;
        self.st.velocity_bias = [0.0; 2];
        self.st.ramped = [0.0; 2];
        self.st.com = crate::robot::center_of_mass(&self.model, &mut self.data, &state.q);
        self.st.step_start_com = self.st.com;
        let apex = self.params().swing_apex;
        for f in 0..2 {
            self.st.swings[f] = Swing::start(state.foot_pos[f], apex, state.t);
        }
    }

    fn act(&mut self, state: &RobotState, command: &mut [f64]) -> Result<(), String> {
        self.step(state, command).map_err(|e| e.to_string())
    }
}
