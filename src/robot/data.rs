//! Per-episode mutable workspace: every cache the algorithms write, sized once per model.

use nalgebra::{DMatrix, DVector, Isometry3, Matrix6, Vector3, Vector6};

use super::model::{FrameId, RobotModel};

/// Mutable workspace for one model. Create with [`RobotModel::new_data`]; reuse it so that the
/// hot path (FK, Jacobians, CRBA, RNEA) does not allocate.
#[derive(Debug, Clone)]
pub struct RobotData {
    /// World pose of every body frame (after forward kinematics).
    pub(crate) body_pose: Vec<Isometry3<f64>>,
    /// World pose of every frame (after forward kinematics).
    pub(crate) frame_pose: Vec<Isometry3<f64>>,
    /// Joint axis of every body in world axes (zero for the root).
    pub(crate) world_axis: Vec<Vector3<f64>>,
    /// Angular velocity of every body, world axes.
    pub(crate) omega: Vec<Vector3<f64>>,
    /// Velocity of every body frame origin, world axes.
    pub(crate) lin_vel: Vec<Vector3<f64>>,
    /// Angular acceleration of every body, world axes.
    pub(crate) omega_dot: Vec<Vector3<f64>>,
    /// Classical acceleration of every body frame origin, world axes.
    pub(crate) lin_acc: Vec<Vector3<f64>>,
    /// Subtree force of every body (RNEA), world axes.
    pub(crate) force: Vec<Vector3<f64>>,
    /// Subtree moment about the body origin (RNEA), world axes.
    pub(crate) moment: Vec<Vector3<f64>>,
    /// Composite spatial inertia of every subtree about the world origin ([angular; linear]).
    pub(crate) composite: Vec<Matrix6<f64>>,
    /// Motion subspace column of every velocity coordinate, world origin ([angular; linear]).
    pub(crate) motion: Vec<Vector6<f64>>,
    /// Joint-space mass matrix (CRBA output).
    pub(crate) mass_matrix: DMatrix<f64>,
    /// Generalised forces (RNEA, nle, gravity output).
    pub(crate) tau: DVector<f64>,
    /// Scratch frame Jacobian (6 x nv).
    pub(crate) jacobian: DMatrix<f64>,
}

impl RobotData {
    /// Workspace sized for `model`.
    pub fn new(model: &RobotModel) -> Self {
        let nb = model.links.len();
        let nf = model.frames.len();
        let nv = model.nv;
        Self {
            body_pose: vec![Isometry3::identity(); nb],
            frame_pose: vec![Isometry3::identity(); nf],
            world_axis: vec![Vector3::zeros(); nb],
            omega: vec![Vector3::zeros(); nb],
            lin_vel: vec![Vector3::zeros(); nb],
            omega_dot: vec![Vector3::zeros(); nb],
            lin_acc: vec![Vector3::zeros(); nb],
            force: vec![Vector3::zeros(); nb],
            moment: vec![Vector3::zeros(); nb],
            composite: vec![Matrix6::zeros(); nb],
            motion: vec![Vector6::zeros(); nv],
            mass_matrix: DMatrix::zeros(nv, nv),
            tau: DVector::zeros(nv),
            jacobian: DMatrix::zeros(6, nv),
        }
    }

    /// World pose of a frame as of the last forward kinematics.
    pub fn frame_placement(&self, frame: FrameId) -> Isometry3<f64> {
        self.frame_pose[frame.0]
    }

    /// World position of a frame origin as of the last forward kinematics.
    pub fn frame_position(&self, frame: FrameId) -> Vector3<f64> {
        self.frame_pose[frame.0].translation.vector
    }

    /// World pose of a body frame as of the last forward kinematics.
    pub fn body_placement(&self, body: usize) -> Isometry3<f64> {
        self.body_pose[body]
    }

    /// World poses of all bodies as of the last forward kinematics (indexed like `model.links()`).
    pub fn body_placements(&self) -> &[Isometry3<f64>] {
        &self.body_pose
    }

    /// Angular velocity (world) and frame-origin velocity (world) of a body after a velocity pass.
    pub fn body_velocity(&self, body: usize) -> (Vector3<f64>, Vector3<f64>) {
        (self.omega[body], self.lin_vel[body])
    }

    /// The mass matrix as of the last CRBA.
    pub fn mass_matrix(&self) -> &DMatrix<f64> {
        &self.mass_matrix
    }

    /// The generalised forces as of the last RNEA / nle / gravity call.
    pub fn tau(&self) -> &DVector<f64> {
        &self.tau
    }
}
