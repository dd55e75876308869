//! A joint-space PD controller holding a fixed posture: the robot's stand, and the simplest
//! controller the episode loop serves.

use super::episode::Controller;
use super::state::RobotState;

/// Holds joint targets with PD gains, plus an optional feed-forward torque per joint.
#[derive(Debug, Clone)]
pub struct PdHoldController {
    /// Joint targets, rad.
    pub target: Vec<f64>,
    /// Proportional gains.
    pub kp: Vec<f64>,
    /// Derivative gains.
    pub kd: Vec<f64>,
    /// Feed-forward torques.
    pub feed_forward: Vec<f64>,
}

impl PdHoldController {
    /// A PD hold at `target` with no feed-forward.
    pub fn new(target: Vec<f64>, kp: Vec<f64>, kd: Vec<f64>) -> Self {
        let n = target.len();
        Self {
            target,
            kp,
            kd,
            feed_forward: vec![0.0; n],
        }
    }
}

impl Controller for PdHoldController {
    fn act(&mut self, state: &RobotState, command: &mut [f64]) -> Result<(), String> {
        let q = state.joint_positions();
        let v = state.joint_velocities();
        for i in 0..command.len() {
            command[i] =
                self.feed_forward[i] + self.kp[i] * (self.target[i] - q[i]) - self.kd[i] * v[i];
        }
        Ok(())
    }
}

/// Plays back a joint trajectory `target(t)` with PD gains (fixed-base tracking tests).
pub struct PdTrajectoryController<F: Fn(f64, &mut [f64]) + Send> {
    /// The trajectory: writes joint targets for time t.
    pub trajectory: F,
    /// Proportional gains.
    pub kp: Vec<f64>,
    /// Derivative gains.
    pub kd: Vec<f64>,
    buffer: Vec<f64>,
}

impl<F: Fn(f64, &mut [f64]) + Send> PdTrajectoryController<F> {
    /// A tracker for `trajectory` with the given gains.
    pub fn new(trajectory: F, kp: Vec<f64>, kd: Vec<f64>) -> Self {
        let n = kp.len();
        Self {
            trajectory,
            kp,
            kd,
            buffer: vec![0.0; n],
        }
    }
}

impl<F: Fn(f64, &mut [f64]) + Send> Controller for PdTrajectoryController<F> {
    fn act(&mut self, state: &RobotState, command: &mut [f64]) -> Result<(), String> {
        (self.trajectory)(state.t, &mut self.buffer);
        let q = state.joint_positions();
        let v = state.joint_velocities();
        for i in 0..command.len() {
            command[i] = self.kp[i] * (self.buffer[i] - q[i]) - self.kd[i] * v[i];
        }
        Ok(())
    }
}
