//! A joint-space PD controller holding a fixed posture: the robot's stand, and the simplest
//! controller the episode loop serves.

use nalgebra::{DMatrix, DVector, Vector3};

use super::episode::Controller;
use super::state::RobotState;
use crate::robot::{self, BaseKind, RobotDescription};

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

impl PdHoldController {
    /// The robot's stand: PD at the nominal pose with the description's gains, plus the
    /// static torques that carry its weight on all feet (without them a PD stand sags by
    /// the weight over kp, centimetres for Go2).
    pub fn stand(desc: &RobotDescription) -> Self {
        let mut c = Self::new(
            desc.nominal_joints.clone(),
            desc.kp.clone(),
            desc.kd.clone(),
        );
        c.feed_forward = standing_feedforward(desc);
        c
    }
}

/// Joint torques holding the nominal pose with the weight shared equally by the feet:
/// τ = g_joints(q0) − Σ_f J_f,jointsᵀ (0, 0, m g / n_feet), for the model's gravity (9.81 m/s²
/// along world −z, whatever `SimOptions::gravity` simulates). Zero for fixed-base robots.
pub fn standing_feedforward(desc: &RobotDescription) -> Vec<f64> {
    let model = &desc.model;
    let nj = model.n_joints();
    if !matches!(model.base_kind(), BaseKind::Floating) || desc.foot_frames.is_empty() {
        return vec![0.0; nj];
    }
    let q0: DVector<f64> = desc.nominal_q();
    let mut data = model.new_data();
    let g = robot::gravity_torques(model, &mut data, &q0).clone();
    let joints = model.joint_v_offset();
    let share = model.total_mass() * robot::GRAVITY / desc.foot_frames.len() as f64;
    let f = Vector3::new(0.0, 0.0, share);
    let mut tau: Vec<f64> = (0..nj).map(|j| g[joints + j]).collect();
    let mut jac = DMatrix::zeros(6, model.nv());
    robot::forward_kinematics(model, &mut data, &q0);
    for frame in &desc.foot_frames {
        robot::frame_jacobian_into(model, &data, *frame, &mut jac);
        for (j, t) in tau.iter_mut().enumerate() {
            let col = jac.column(joints + j);
            *t -= col[0] * f.x + col[1] * f.y + col[2] * f.z;
        }
    }
    tau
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
