//! Where a policy in closed loop gets its contact goal: the expert's own planner without its
//! controller. Go2: the gait scheduler + foothold planner (no MPC). Bolt: the DCM stepper is
//! the planner (one small QP per tick), so the biped expert runs with its torques discarded —
//! it reads the robot's state and contacts, as in collection.

use std::sync::Arc;

use crate::config::schema::{ExpertKind, ExpertSection};
use crate::expert::biped::{BipedDcmExpert, BipedGait};
use crate::expert::quadruped::foothold::VelocityCommand;
use crate::expert::quadruped::planner::{quadruped_gait, switches_from_plan, ContactPlanner};
use crate::expert::{biped_expert, build_planner, BuildError};
use crate::goal::FootSwitch;
use crate::robot::RobotDescription;
use crate::sim::{Controller, RobotState};

/// The contact planner of either expert kind.
pub enum GoalPlanner {
    /// Go2: scheduler + footholds.
    Quadruped(Box<ContactPlanner>),
    /// Bolt: the DCM expert, its torques unused.
    Biped {
        /// The expert.
        expert: Box<BipedDcmExpert>,
        /// Scratch torques.
        scratch: Vec<f64>,
        /// Whether `reset` has run.
        started: bool,
    },
}

impl From<ContactPlanner> for GoalPlanner {
    fn from(p: ContactPlanner) -> Self {
        GoalPlanner::Quadruped(Box::new(p))
    }
}

impl GoalPlanner {
    /// The planner of `section`'s expert for `desc`, starting in `gait` at `command`.
    pub fn build(
        desc: &Arc<RobotDescription>,
        section: &ExpertSection,
        gait: &str,
        command: [f64; 3],
        plan_switches: usize,
    ) -> Result<Self, BuildError> {
        match section.kind {
            ExpertKind::QuadrupedMpc => {
                build_planner(desc, section, gait, command, plan_switches).map(Into::into)
            }
            ExpertKind::BipedDcm => Ok(GoalPlanner::Biped {
                expert: Box::new(biped_expert(desc, gait, command, plan_switches)?),
                scratch: vec![0.0; desc.model.n_joints()],
                started: false,
            }),
        }
    }

    /// Requests a gait switch at `t`; `n_feet` picks the quadruped gait variant.
    pub fn request_switch(&mut self, t: f64, gait: &str, n_feet: usize) -> Result<(), String> {
        match self {
            GoalPlanner::Quadruped(p) => {
                let g = quadruped_gait(gait, n_feet).ok_or_else(|| gait.to_string())?;
                p.request_switch(t, g);
            }
            GoalPlanner::Biped { expert, .. } => {
                let g = BipedGait::parse(gait).ok_or_else(|| gait.to_string())?;
                expert.request_gait(t, g);
            }
        }
        Ok(())
    }

    /// Sets the commanded velocity the plan follows from the next update.
    pub fn set_command(&mut self, command: [f64; 3]) {
        match self {
            GoalPlanner::Quadruped(p) => p.set_command(VelocityCommand {
                vx: command[0],
                vy: command[1],
                yaw_rate: command[2],
            }),
            GoalPlanner::Biped { expert, .. } => {
                crate::expert::Expert::set_command(expert.as_mut(), command)
            }
        }
    }

    /// Advances the plan to `state`.
    pub fn update(&mut self, state: &RobotState) -> Result<(), String> {
        match self {
            GoalPlanner::Quadruped(p) => p.update(state).map(|_| ()).map_err(|e| e.to_string()),
            GoalPlanner::Biped {
                expert,
                scratch,
                started,
            } => {
                if !*started {
                    expert.reset(state);
                    *started = true;
                }
                expert.act(state, scratch)
            }
        }
    }

    /// The next `k` switches per foot as seen from `state`.
    pub fn switches(&self, state: &RobotState, k: usize, out: &mut Vec<Vec<FootSwitch>>) {
        match self {
            GoalPlanner::Quadruped(p) => switches_from_plan(p.plan(), p.scheduler(), state, k, out),
            GoalPlanner::Biped { expert, .. } => expert.switches_at(state, k, out),
        }
    }

    /// Gait name and phase at `t`.
    pub fn gait_phase(&self, t: f64) -> (&str, f64) {
        match self {
            GoalPlanner::Quadruped(p) => p.gait_phase(t),
            GoalPlanner::Biped { expert, .. } => (expert.gait().as_str(), expert.phase()),
        }
    }
}
