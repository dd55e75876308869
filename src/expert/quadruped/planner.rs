//! The contact planner — gait scheduler, command ramp and foothold heuristic, no MPC. The
//! expert owns one and solves its MPC on the planner's replans, and a policy running in closed
//! loop gets its contact goal from a planner of its own: the same code, so the same plan.

use nalgebra::{Isometry3, Translation3};

use crate::gait::{ContactTimeline, Gait, GaitError, GaitScheduler};
use crate::goal::FootSwitch;
use crate::sim::RobotState;

use super::controller::ExpertConfig;
use super::foothold::{plan_touchdowns, BaseMotion, PlannedTouchdown, VelocityCommand};
use super::plan::ContactPlan;

/// Gaits the quadruped expert knows, by name.
pub fn quadruped_gait(name: &str, n_feet: usize) -> Option<Gait> {
    match name {
        "trot" => Some(Gait::trot()),
        "jump" => Some(Gait::jump()),
        "stand" => Some(Gait::stand(n_feet)),
        _ => None,
    }
}

/// Scheduler + footholds, replanned at the expert's rate.
#[derive(Debug, Clone)]
pub struct ContactPlanner {
    cfg: ExpertConfig,
    initial: Gait,
    scheduler: GaitScheduler,
    pending: Vec<(f64, Gait)>,
    cmd: VelocityCommand,
    /// The command as the expert follows it: ramped from rest at its acceleration limits.
    cmd_now: VelocityCommand,
    t_last: f64,
    next_replan: f64,
    started: bool,
    touchdowns: Vec<Vec<PlannedTouchdown>>,
    plan: Option<ContactPlan>,
    switches: usize,
}

impl ContactPlanner {
    /// A planner running `gait` at `cmd`, publishing `switches` switches per foot.
    pub fn new(cfg: ExpertConfig, gait: Gait, cmd: VelocityCommand, switches: usize) -> Self {
        Self {
            scheduler: GaitScheduler::new(gait.clone(), 0.0, 0.0),
            initial: gait,
            pending: Vec::new(),
            cmd,
            cmd_now: VelocityCommand::default(),
            t_last: 0.0,
            next_replan: 0.0,
            started: false,
            touchdowns: Vec::new(),
            plan: None,
            switches: switches.max(1),
            cfg,
        }
    }

    /// Sets the commanded velocity.
    pub fn set_command(&mut self, cmd: VelocityCommand) {
        self.cmd = cmd;
    }

    /// Requests a gait switch at time `t`.
    pub fn request_switch(&mut self, t: f64, gait: Gait) {
        self.pending.push((t, gait));
        self.pending.sort_by(|a, b| a.0.total_cmp(&b.0));
    }

    /// The scheduler.
    pub fn scheduler(&self) -> &GaitScheduler {
        &self.scheduler
    }

    /// The latest plan.
    pub fn plan(&self) -> Option<&ContactPlan> {
        self.plan.as_ref()
    }

    /// The commanded velocity.
    pub fn command(&self) -> VelocityCommand {
        self.cmd
    }

    /// The command as followed now (ramped at the acceleration limits).
    pub fn command_now(&self) -> VelocityCommand {
        self.cmd_now
    }

    /// Planned touchdowns per foot of the latest replan (in time order).
    pub fn touchdowns(&self) -> &[Vec<PlannedTouchdown>] {
        &self.touchdowns
    }

    /// The configuration.
    pub fn config(&self) -> &ExpertConfig {
        &self.cfg
    }

    /// Restarts the initial gait at time `t` from a command at rest (pending switches stay).
    pub fn reset(&mut self, t: f64) {
        self.scheduler = GaitScheduler::new(self.initial.clone(), t, 0.0);
        self.next_replan = t;
        self.cmd_now = VelocityCommand::default();
        self.t_last = t;
        self.started = true;
    }

    /// Continues the command ramp from `now` instead of from rest; call after [`Self::reset`]
    /// when the robot is restarted mid-rollout, already moving at the followed command.
    pub fn resume_command_now(&mut self, now: VelocityCommand) {
        self.cmd_now = now;
    }

    /// Advances to the state's time: ramps the command, applies due switches and replans when
    /// due. Returns whether it replanned (the expert solves its MPC exactly then).
    pub fn update(&mut self, state: &RobotState) -> Result<bool, GaitError> {
        let t = state.t;
        if !self.started {
            self.reset(t);
        }
        let dt_tick = (t - self.t_last).max(0.0);
        self.t_last = t;
        self.cmd_now = self.cmd_now.ramp_towards(
            &self.cmd,
            self.cfg.accel_limit,
            self.cfg.yaw_accel_limit,
            dt_tick,
        );
        while self.pending.first().is_some_and(|(tr, _)| *tr <= t + 1e-9) {
            let (tr, g) = self.pending.remove(0);
            self.scheduler.request_switch(tr.max(t), g)?;
        }
        if t + 1e-9 >= self.next_replan {
            let base_pos = state.base_position();
            let rpy = state.base_rpy();
            let base = BaseMotion {
                pos: base_pos,
                yaw: rpy.z,
                vel: state.base_linear_velocity_world(),
            };
            let horizon = self.cfg.mpc.horizon as f64 * self.cfg.mpc.dt;
            self.touchdowns = plan_touchdowns(
                &self.cfg.foothold,
                &self.scheduler,
                &base,
                &self.cmd_now,
                t,
                horizon,
                self.cfg.time_cap,
            );
            let iso = Isometry3::from_parts(Translation3::from(base_pos), state.base_orientation());
            self.plan = Some(ContactPlan::build(
                &self.scheduler,
                t,
                self.switches,
                iso,
                &state.foot_pos,
                &self.touchdowns,
                self.cfg.time_cap,
            ));
            let period = 1.0 / self.cfg.replan_hz;
            self.next_replan += period;
            if self.next_replan <= t {
                self.next_replan = t + period;
            }
            return Ok(true);
        }
        Ok(false)
    }

    /// Gait name and phase at `t`.
    pub fn gait_phase(&self, t: f64) -> (&str, f64) {
        let a = self.scheduler.active(t);
        (a.gait.name.as_str(), a.phase(t))
    }
}

/// Writes the goal view of a plan: the next `k` switches per foot, targets in the current base
/// frame, times from `state.t` (clipped at 0). Switches beyond the plan repeat its last mode
/// with the plan's time cap.
pub fn switches_from_plan(
    plan: Option<&ContactPlan>,
    timeline: &dyn ContactTimeline,
    state: &RobotState,
    k: usize,
    out: &mut Vec<Vec<FootSwitch>>,
) {
    let nf = state.foot_pos.len();
    out.resize(nf, Vec::new());
    let base = Isometry3::from_parts(
        Translation3::from(state.base_position()),
        state.base_orientation(),
    );
    for (foot, dst) in out.iter_mut().enumerate() {
        dst.clear();
        for j in 0..k {
            // Switches that already happened since the last replan are skipped.
            let upcoming = plan
                .and_then(|p| p.switches.get(foot))
                .and_then(|v| v.iter().filter(|s| s.time > state.t + 1e-9).nth(j));
            let s = match upcoming {
                Some(s) => {
                    let target = if s.mode.is_stance() {
                        base.inverse_transform_point(&s.target_world.into()).coords
                    } else {
                        nalgebra::Vector3::zeros()
                    };
                    FootSwitch {
                        in_contact_after: s.mode.is_stance(),
                        target_base: [target.x, target.y, target.z],
                        time_to_switch: (s.time - state.t).max(0.0),
                    }
                }
                None => {
                    let stance = timeline.in_stance(foot, state.t);
                    let p = if stance {
                        base.inverse_transform_point(&state.foot_pos[foot].into())
                            .coords
                    } else {
                        nalgebra::Vector3::zeros()
                    };
                    FootSwitch {
                        in_contact_after: stance,
                        target_base: [p.x, p.y, p.z],
                        time_to_switch: plan.map(|p| p.time_cap).unwrap_or(0.5),
                    }
                }
            };
            dst.push(s);
        }
    }
}
