//! `QuadrupedMpcExpert`: the Go2 expert as a `sim::Controller`.
//!
//! Every control tick (1 kHz) the expert's [`ContactPlanner`] ramps the command and applies due
//! gait switches; at the replanning rate it replans the footholds of the upcoming touchdowns
//! and publishes the contact plan, and the expert solves the MPC on that plan; then each foot
//! gets a stance force (the MPC force of the current knot) or a swing-spline target, and the
//! whole-body layer turns those into joint torques.

use crate::expert::solve_times::{SolveStats, SolveTimes};
use std::sync::Arc;

use nalgebra::{Vector2, Vector3};
use thiserror::Error;

use crate::gait::{horizon_schedule, ContactTimeline, Gait, GaitError, GaitScheduler};
use crate::robot::{
    center_of_mass, center_of_mass_velocity, forward_kinematics, RobotData, RobotDescription,
    RobotModel,
};
use crate::sim::{Controller, RobotState};

use super::centroidal::Centroidal;
use super::foothold::{FootholdConfig, PlannedTouchdown, VelocityCommand};
use super::plan::ContactPlan;
use super::planner::ContactPlanner;
use super::reference::{add_flight_arcs, reference_trajectory};
use super::srb_mpc::{MpcError, MpcInput, SrbMpc, SrbMpcConfig, SrbState};
use super::swing::{SwingSample, SwingTrajectory};
use super::whole_body::{FootTask, WholeBody, WholeBodyGains};

/// Errors building the expert.
#[derive(Debug, Error)]
pub enum ExpertError {
    /// The MPC configuration is invalid.
    #[error(transparent)]
    Mpc(#[from] MpcError),
    /// A gait is invalid or does not fit the robot.
    #[error(transparent)]
    Gait(#[from] GaitError),
    /// The robot does not fit the expert.
    #[error("robot `{robot}`: {msg}")]
    Robot { robot: String, msg: String },
    /// A setting is out of range.
    #[error("expert config `{key}`: {msg}")]
    Config { key: &'static str, msg: String },
}

/// Fraction of the nominal-pose composite inertia the MPC uses. The legs are torque-controlled,
/// not welded to the trunk, so the trunk answers a ground-force torque like a body of much less
/// than the composite inertia; with the full composite inertia the 20 Hz loop over-corrects
/// roll and diverges within 1 s standing; 0.4–0.5 keeps stand, trot and jump stable (measured
/// on the issue-4 grid).
pub const TRUNK_INERTIA_SCALE: f64 = 0.4;

/// Inertia scale used instead of [`TRUNK_INERTIA_SCALE`] while the active gait has a flight
/// phase (jump): 0.5 made jumps robust on the grid, 0.4 gave the best trot velocity tracking.
pub const FLIGHT_GAIT_INERTIA_SCALE: f64 = 0.5;

/// Expert parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct ExpertConfig {
    /// MPC parameters (mass and inertia filled from the robot by [`ExpertConfig::for_robot`]).
    pub mpc: SrbMpcConfig,
    /// Foothold heuristic parameters.
    pub foothold: FootholdConfig,
    /// Whole-body gains.
    pub gains: WholeBodyGains,
    /// Replanning rate (Hz), 20–50.
    pub replan_hz: f64,
    /// Base height reference (m, base frame origin above flat ground).
    pub base_height: f64,
    /// Contact switches per foot in the published plan.
    pub plan_switches: usize,
    /// Time reported for switches beyond the plan (s).
    pub time_cap: f64,
    /// Largest rate of change of the commanded linear velocity the expert follows (m/s²);
    /// commands are ramped from rest at this rate.
    pub accel_limit: f64,
    /// Largest rate of change of the commanded yaw rate (rad/s²).
    pub yaw_accel_limit: f64,
}

impl ExpertConfig {
    /// Defaults for a robot: SRB mass and inertia (scaled by [`TRUNK_INERTIA_SCALE`]) from the
    /// model at its nominal pose, hip
    /// projections from the nominal foot positions, ground height = foot radius.
    pub fn for_robot(desc: &RobotDescription) -> Result<Self, ExpertError> {
        let model = &desc.model;
        let mut data = model.new_data();
        let q = desc.nominal_q();
        forward_kinematics(model, &mut data, &q);
        let com = center_of_mass(model, &mut data, &q);
        let mut inertia = nalgebra::Matrix3::zeros();
        for (i, link) in model.links().iter().enumerate() {
            let pose = data.body_placement(i);
            let r = pose.rotation.to_rotation_matrix();
            let c = pose.transform_point(&link.com.into()).coords - com;
            inertia += r.matrix() * link.inertia * r.matrix().transpose()
                + link.mass
                    * (nalgebra::Matrix3::identity() * c.norm_squared() - c * c.transpose());
        }
        let base = Vector3::new(q[0], q[1], q[2]);
        let hip_offsets = desc
            .foot_frames
            .iter()
            .map(|&f| {
                let p = data.frame_position(f) - base;
                Vector2::new(p.x, p.y)
            })
            .collect();
        let mut mpc = SrbMpcConfig::go2();
        mpc.mass = model.total_mass();
        mpc.inertia = inertia * TRUNK_INERTIA_SCALE;
        mpc.mu = (desc.friction * 0.85).min(mpc.mu);
        let mut foothold = FootholdConfig::go2();
        foothold.hip_offsets = hip_offsets;
        foothold.ground_z = desc.foot_radius;
        Ok(Self {
            mpc,
            foothold,
            gains: WholeBodyGains::default(),
            replan_hz: 20.0,
            base_height: 0.30,
            plan_switches: 1,
            time_cap: 0.5,
            accel_limit: 1.0,
            yaw_accel_limit: 2.0,
        })
    }
}

/// Whether some phase of `gait` has every foot in the air.
fn has_flight_phase(gait: &Gait) -> bool {
    (0..200).any(|k| (0..gait.n_feet()).all(|i| !gait.in_stance(i, k as f64 / 200.0)))
}

/// The Go2 convex-MPC expert.
pub struct QuadrupedMpcExpert {
    desc: Arc<RobotDescription>,
    model: Arc<RobotModel>,
    data: RobotData,
    cfg: ExpertConfig,
    /// Gait schedule, command ramp, footholds and the published plan: the same planner a
    /// policy uses in closed loop.
    planner: ContactPlanner,
    /// Desired heading: integral of the followed yaw rate from the initial yaw.
    heading: f64,
    t_last: f64,
    mpc: SrbMpc,
    whole_body: WholeBody,
    com_offset_z: f64,
    t_plan: f64,
    forces: Vec<Vector3<f64>>,
    swing: Vec<Option<SwingTrajectory>>,
    /// Whether each swing trajectory is planned in the base frame (flight phases).
    swing_in_base: Vec<bool>,
    /// Whole-body gains of the running gait (as of the last replan).
    gains: WholeBodyGains,
    tasks: Vec<FootTask>,
    reference: Vec<SrbState>,
    knot_feet: Vec<Vector3<f64>>,
    solve_times: SolveTimes,
    /// Inertia updates the solver refused (added to the failed solves in [`Self::mpc_stats`]).
    failures: usize,
    started: bool,
}

impl QuadrupedMpcExpert {
    /// An expert for `desc` running `gait` at command `cmd`.
    pub fn new(
        desc: Arc<RobotDescription>,
        cfg: ExpertConfig,
        gait: Gait,
        cmd: VelocityCommand,
    ) -> Result<Self, ExpertError> {
        let nf = desc.foot_frames.len();
        if gait.n_feet() != nf {
            return Err(ExpertError::Gait(GaitError::FootCountMismatch {
                name: gait.name.clone(),
                expected: nf,
                got: gait.n_feet(),
            }));
        }
        if cfg.foothold.hip_offsets.len() != nf {
            return Err(ExpertError::Robot {
                robot: desc.name.clone(),
                msg: format!(
                    "{} hip offsets for {nf} feet",
                    cfg.foothold.hip_offsets.len()
                ),
            });
        }
        if !(cfg.replan_hz > 0.0 && cfg.replan_hz <= 1000.0) {
            return Err(ExpertError::Config {
                key: "replan_hz",
                msg: format!("must be in (0, 1000], got {}", cfg.replan_hz),
            });
        }
        let model = desc.model.clone();
        let mut data = model.new_data();
        let q = desc.nominal_q();
        let com = center_of_mass(&model, &mut data, &q);
        let whole_body = WholeBody::new(&model, &desc.foot_frames, &desc.torque_limits);
        let mpc = SrbMpc::new(cfg.mpc.clone())?;
        let n = cfg.mpc.horizon;
        Ok(Self {
            com_offset_z: com.z - q[2],
            planner: ContactPlanner::new(cfg.clone(), gait, cmd, cfg.plan_switches),
            heading: 0.0,
            t_last: 0.0,
            mpc,
            whole_body,
            t_plan: 0.0,
            forces: vec![Vector3::zeros(); n * nf],
            swing: vec![None; nf],
            swing_in_base: vec![false; nf],
            gains: cfg.gains.clone(),
            tasks: Vec::with_capacity(nf),
            reference: Vec::with_capacity(n),
            knot_feet: vec![Vector3::zeros(); n * nf],
            solve_times: SolveTimes::default(),
            failures: 0,
            started: false,
            desc,
            model,
            data,
            cfg,
        })
    }

    /// Sets the commanded velocity (heading frame).
    pub fn set_command(&mut self, cmd: VelocityCommand) {
        self.planner.set_command(cmd);
    }

    /// The commanded velocity.
    pub fn command(&self) -> VelocityCommand {
        self.planner.command()
    }

    /// The command as followed now (ramped from rest at the acceleration limits).
    pub fn command_now(&self) -> VelocityCommand {
        self.planner.command_now()
    }

    /// Continues the command ramp from `now` (see [`ContactPlanner::resume_command_now`]).
    pub fn resume_command_now(&mut self, now: VelocityCommand) {
        self.planner.resume_command_now(now);
    }

    /// Requests a gait switch at episode time `t` (applied by the scheduler's rule).
    pub fn schedule_switch(&mut self, t: f64, gait: Gait) -> Result<(), ExpertError> {
        if gait.n_feet() != self.desc.foot_frames.len() {
            return Err(ExpertError::Gait(GaitError::FootCountMismatch {
                name: gait.name.clone(),
                expected: self.desc.foot_frames.len(),
                got: gait.n_feet(),
            }));
        }
        self.planner.request_switch(t, gait);
        Ok(())
    }

    /// The latest published contact plan (after the first tick).
    pub fn plan(&self) -> Option<&ContactPlan> {
        self.planner.plan()
    }

    /// The gait scheduler.
    pub fn scheduler(&self) -> &GaitScheduler {
        self.planner.scheduler()
    }

    /// The contact planner.
    pub fn planner(&self) -> &ContactPlanner {
        &self.planner
    }

    /// The configuration.
    pub fn config(&self) -> &ExpertConfig {
        &self.cfg
    }

    /// MPC solve-time statistics so far.
    pub fn mpc_stats(&self) -> SolveStats {
        let mut s = self.solve_times.stats();
        s.failures += self.failures;
        s
    }

    /// Solves the MPC for the planner's fresh plan and retargets the swing feet.
    fn replan(&mut self, state: &RobotState) {
        let t = state.t;
        let flight_gait = has_flight_phase(self.planner.scheduler().gait_at(t));
        self.gains = self.cfg.gains.clone();
        if flight_gait {
            self.gains.stance_joint_damping = self.cfg.gains.joint_damping;
        }
        let scale = if flight_gait {
            FLIGHT_GAIT_INERTIA_SCALE
        } else {
            TRUNK_INERTIA_SCALE
        };
        if self
            .mpc
            .set_inertia(self.cfg.mpc.inertia * (scale / TRUNK_INERTIA_SCALE))
            .is_err()
        {
            self.failures += 1;
        }
        let cfg = &self.cfg;
        let n = cfg.mpc.horizon;
        let dt = cfg.mpc.dt;
        let nf = self.desc.foot_frames.len();
        let com = center_of_mass(&self.model, &mut self.data, &state.q);
        let com_vel = center_of_mass_velocity(&self.model, &mut self.data, &state.q, &state.v);
        let mut rpy = state.base_rpy();
        // measured yaw unwrapped next to the desired heading
        let dyaw = (rpy.z - self.heading + std::f64::consts::PI)
            .rem_euclid(2.0 * std::f64::consts::PI)
            - std::f64::consts::PI;
        rpy.z = self.heading + dyaw;
        // In a gait with flight phases the MPC's angular velocity is the locked one, I_c⁻¹ L:
        // at lift-off the legs still move fast relative to the trunk, and their momentum turns
        // the trunk in the air; the trunk's own rate hid that from the MPC. With it the jump's
        // mean roll at vy = 0.3 m/s halved (−0.20 → −0.09 rad) and the seeded switch trials
        // went from 15/20 to 20/20.
        let omega = if flight_gait {
            Centroidal::compute(&self.model, &mut self.data, &state.q, &state.v).locked_omega
        } else {
            state.base_angular_velocity_world()
        };
        let x0 = SrbState {
            rpy,
            pos: com,
            omega,
            vel: com_vel,
        };
        let scheduler = self.planner.scheduler();
        let touchdowns = self.planner.touchdowns();
        let sched = horizon_schedule(scheduler, t, n, dt);
        for k in 0..n {
            let tk = t + (k as f64 + 0.5) * dt;
            for (i, tds) in touchdowns.iter().enumerate().take(nf) {
                let p = tds
                    .iter()
                    .rfind(|td| td.time <= tk)
                    .map(|td| td.pos)
                    .unwrap_or(state.foot_pos[i]);
                self.knot_feet[k * nf + i] = p;
            }
        }
        reference_trajectory(
            &x0,
            &self.planner.command_now(),
            cfg.base_height + self.com_offset_z,
            self.heading,
            n,
            dt,
            &mut self.reference,
        );
        add_flight_arcs(scheduler, t, dt, &mut self.reference);
        let input = MpcInput {
            x0,
            reference: &self.reference,
            schedule: &sched,
            foot_pos: &self.knot_feet,
        };
        let started = std::time::Instant::now();
        match self.mpc.solve(&input) {
            Ok(sol) => {
                self.forces.copy_from_slice(&sol.forces);
                self.t_plan = t;
                self.solve_times.record(started.elapsed(), true);
            }
            Err(_) => self.solve_times.record(started.elapsed(), false),
        }
        // retarget swing feet to the new footholds
        for i in 0..nf {
            let Some(td) = self.planner.touchdowns()[i].first().copied() else {
                continue;
            };
            let end = if self.swing_in_base[i] {
                self.flight_target(state, &td)
            } else {
                td.pos
            };
            if let Some(tr) = self.swing[i].as_mut() {
                tr.end = end;
            }
        }
    }

    /// Touchdown target of a flight-phase swing in the base frame: the planned foothold seen
    /// from the base position predicted at touchdown (ballistic: the measured horizontal
    /// velocity holds in flight), in the heading frame, at the nominal leg length below the base.
    /// The MPC plans the landing stance on the same foothold, so its lever arms are where the
    /// feet land (keeping the lift-off lateral position instead put the feet up to 6 cm from
    /// the MPC's footholds at 0.3 m/s and drove lateral speed up jump after jump).
    fn flight_target(&self, state: &RobotState, td: &PlannedTouchdown) -> Vector3<f64> {
        let dt = (td.time - state.t).max(0.0);
        let base = state.base_position();
        let pred = base.xy() + state.base_linear_velocity_world().xy() * dt;
        let d = td.pos.xy() - pred;
        let (sn, cs) = state.base_rpy().z.sin_cos();
        Vector3::new(
            cs * d.x + sn * d.y,
            -sn * d.x + cs * d.y,
            -(self.cfg.base_height - self.cfg.foothold.ground_z),
        )
    }
}

impl Controller for QuadrupedMpcExpert {
    fn reset(&mut self, state: &RobotState) {
        self.planner.reset(state.t);
        self.swing.iter_mut().for_each(|s| *s = None);
        self.heading = state.base_rpy().z;
        self.t_last = state.t;
        self.started = true;
    }

    fn act(&mut self, state: &RobotState, command: &mut [f64]) -> Result<(), String> {
        if !self.started {
            self.reset(state);
        }
        let t = state.t;
        let dt_tick = (t - self.t_last).max(0.0);
        self.t_last = t;
        let replanned = self.planner.update(state).map_err(|e| e.to_string())?;
        self.heading += self.planner.command_now().yaw_rate * dt_tick;
        if replanned {
            self.replan(state);
        }
        let nf = self.desc.foot_frames.len();
        let n = self.cfg.mpc.horizon;
        let k = (((t - self.t_plan) / self.cfg.mpc.dt).floor().max(0.0) as usize).min(n - 1);
        self.tasks.clear();
        let scheduler = self.planner.scheduler();
        for i in 0..nf {
            if scheduler.in_stance(i, t) {
                self.swing[i] = None;
                self.tasks.push(FootTask::Stance(self.forces[k * nf + i]));
            } else {
                if self.swing[i].is_none() {
                    let td = scheduler
                        .next_switch(i, t)
                        .map(|s| s.time)
                        .unwrap_or(t + self.cfg.time_cap);
                    let next_td = self.planner.touchdowns()[i]
                        .iter()
                        .find(|p| p.time > t)
                        .copied();
                    let end = next_td.map(|p| p.pos).unwrap_or(state.foot_pos[i]);
                    let h = scheduler.swing_height(t);
                    // In a flight phase (no foot on the ground) the feet are moved relative to
                    // the trunk: flight swings are planned in the base frame, which holds the
                    // legs' pose against the trunk's rotation.
                    let flight = (0..nf).all(|j| !scheduler.in_stance(j, t));
                    self.swing_in_base[i] = flight;
                    let tr = if flight {
                        let rot = state.base_orientation();
                        let start_b = rot.inverse() * (state.foot_pos[i] - state.base_position());
                        let end_b = match next_td {
                            Some(p) => self.flight_target(state, &p),
                            None => start_b,
                        };
                        SwingTrajectory::new(start_b, end_b, t, td - t, h)
                    } else {
                        SwingTrajectory::new(state.foot_pos[i], end, t, td - t, h)
                    };
                    self.swing[i] = Some(tr);
                }
                let mut s = self.swing[i]
                    .map(|tr| tr.sample(t))
                    .ok_or("swing trajectory")?;
                if self.swing_in_base[i] {
                    let rot = state.base_orientation();
                    let r = rot * s.pos;
                    s = SwingSample {
                        pos: state.base_position() + r,
                        vel: state.base_linear_velocity_world()
                            + state.base_angular_velocity_world().cross(&r)
                            + rot * s.vel,
                        acc: rot * s.acc,
                    };
                }
                self.tasks.push(if self.swing_in_base[i] {
                    FootTask::FlightSwing(s)
                } else {
                    FootTask::Swing(s)
                });
            }
        }
        self.whole_body.torques(
            &self.model,
            &mut self.data,
            &state.q,
            &state.v,
            &self.tasks,
            &self.gains,
            command,
        );
        Ok(())
    }
}
