//! The Go2 MPC expert seen through the collection-facing [`Expert`] trait.

use serde_json::json;

use crate::expert::{Expert, ExpertSnapshot};
use crate::goal::FootSwitch;
use crate::sim::RobotState;

use super::controller::QuadrupedMpcExpert;
use super::foothold::VelocityCommand;
use super::planner::{quadruped_gait, switches_from_plan};

impl Expert for QuadrupedMpcExpert {
    fn set_command(&mut self, command: [f64; 3]) {
        QuadrupedMpcExpert::set_command(
            self,
            VelocityCommand {
                vx: command[0],
                vy: command[1],
                yaw_rate: command[2],
            },
        );
    }

    fn request_gait(&mut self, t: f64, gait: &str) -> Result<(), String> {
        let g = quadruped_gait(gait, 4)
            .ok_or_else(|| format!("unknown quadruped gait `{gait}` (known: trot, jump, stand)"))?;
        self.schedule_switch(t, g).map_err(|e| e.to_string())
    }

    fn goal_switches(&self, state: &RobotState, k: usize, out: &mut Vec<Vec<FootSwitch>>) {
        switches_from_plan(self.plan(), self.scheduler(), state, k, out);
    }

    fn gait_phase(&self, t: f64) -> (&str, f64) {
        let a = self.scheduler().active(t);
        (a.gait.name.as_str(), a.phase(t))
    }

    fn followed_command(&self) -> Option<[f64; 3]> {
        let c = self.command_now();
        Some([c.vx, c.vy, c.yaw_rate])
    }

    fn resume_followed_command(&mut self, followed: [f64; 3]) {
        self.resume_command_now(VelocityCommand {
            vx: followed[0],
            vy: followed[1],
            yaw_rate: followed[2],
        });
    }

    fn stats(&self) -> serde_json::Value {
        let s = self.mpc_stats();
        json!({"mpc_solves": s.solves, "mpc_failures": s.failures, "mpc_median_ms": s.median_ms, "mpc_p99_ms": s.p99_ms, "mpc_max_ms": s.max_ms})
    }

    fn snapshot(&self) -> ExpertSnapshot {
        ExpertSnapshot::CycleStart
    }

    fn restore(&mut self, snapshot: &ExpertSnapshot) -> Result<(), String> {
        match snapshot {
            ExpertSnapshot::CycleStart => Ok(()),
            other => Err(format!(
                "the quadruped expert restarts only at a gait-cycle start, not from a {}",
                other.kind()
            )),
        }
    }
}
