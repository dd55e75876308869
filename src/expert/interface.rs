//! What data collection needs from any expert, quadruped or biped: a controller that takes a
//! velocity command and gait switches and publishes the contact plan the goal blocks read.

use super::ExpertSnapshot;
use crate::goal::FootSwitch;
use crate::sim::{Controller, RobotState};

/// An expert demonstrator: a [`Controller`] steered by velocity and gait that publishes its plan.
pub trait Expert: Controller {
    /// Sets the commanded (vx, vy, yaw rate) in the heading frame.
    fn set_command(&mut self, command: [f64; 3]);
    /// Requests a switch to the named gait at time `t` (applied by the expert's switching rule).
    fn request_gait(&mut self, t: f64, gait: &str) -> Result<(), String>;
    /// The next `k` contact switches of every foot as planned at the last control tick, with
    /// targets in the *current* base frame and times relative to `state.t`.
    fn goal_switches(&self, state: &RobotState, k: usize, out: &mut Vec<Vec<FootSwitch>>);
    /// The gait running at time `t` and its phase in [0, 1).
    fn gait_phase(&self, t: f64) -> (&str, f64);
    /// Solver statistics for reports.
    fn stats(&self) -> serde_json::Value;
    /// The internal state a restart from the state the last tick led to hands over.
    fn snapshot(&self) -> ExpertSnapshot;
    /// Takes over `snapshot` (from an expert built with the same settings); the next `reset`
    /// then keeps it rather than starting afresh. Errors on a snapshot of another expert kind.
    fn restore(&mut self, snapshot: &ExpertSnapshot) -> Result<(), String>;
    /// The feet a perturbation at a restart must keep fixed (paper eqs. 2-3), one flag per
    /// foot: by default those the simulator reports in contact.
    fn restart_contacts(&self, state: &RobotState) -> Vec<bool> {
        state.contact.clone()
    }
    /// The command the expert follows right now, where it ramps towards the commanded one
    /// (`None`: it follows the command as given).
    fn followed_command(&self) -> Option<[f64; 3]> {
        None
    }
    /// Continues a ramp from `followed` after [`Controller::reset`] (which restarts it from
    /// rest): an expert restarted mid-rollout then follows what the interrupted one followed.
    fn resume_followed_command(&mut self, followed: [f64; 3]) {
        let _ = followed;
    }
}
