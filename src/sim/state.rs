//! The robot state the simulator reports and controllers read, in the model's (Pinocchio) layout.

use nalgebra::{DVector, UnitQuaternion, Vector3};

/// The state of the robot at one instant, as the simulator measured it.
///
/// `q` and `v` follow the Pinocchio free-flyer layout of [`crate::robot`]: base position of the
/// body frame origin in world, base quaternion `[x, y, z, w]`, joint angles; base linear and
/// angular velocity in the base frame, joint rates. Fixed-base robots hold joints only.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotState {
    /// Simulated time since the episode start, in seconds.
    pub t: f64,
    /// Whether `q`/`v` start with a floating base.
    pub floating_base: bool,
    /// Generalised configuration.
    pub q: DVector<f64>,
    /// Generalised velocity.
    pub v: DVector<f64>,
    /// World position of each foot frame, in the description's foot order.
    pub foot_pos: Vec<Vector3<f64>>,
    /// Whether each foot pushes on the ground (solver impulse > 0 in the last step).
    pub contact: Vec<bool>,
    /// Normal ground force on each foot in the last step, in newtons.
    pub contact_force: Vec<f64>,
}

impl RobotState {
    /// A zero state with the right dimensions.
    pub fn zeros(nq: usize, nv: usize, n_feet: usize, floating_base: bool) -> Self {
        Self {
            t: 0.0,
            floating_base,
            q: DVector::zeros(nq),
            v: DVector::zeros(nv),
            foot_pos: vec![Vector3::zeros(); n_feet],
            contact: vec![false; n_feet],
            contact_force: vec![0.0; n_feet],
        }
    }

    fn base_dofs(&self) -> (usize, usize) {
        if self.floating_base {
            (7, 6)
        } else {
            (0, 0)
        }
    }

    /// Joint angles in model order.
    pub fn joint_positions(&self) -> &[f64] {
        &self.q.as_slice()[self.base_dofs().0..]
    }

    /// Joint rates in model order.
    pub fn joint_velocities(&self) -> &[f64] {
        &self.v.as_slice()[self.base_dofs().1..]
    }

    /// World position of the base frame origin (zero for a fixed base).
    pub fn base_position(&self) -> Vector3<f64> {
        if self.floating_base {
            Vector3::new(self.q[0], self.q[1], self.q[2])
        } else {
            Vector3::zeros()
        }
    }

    /// Base orientation, base to world.
    pub fn base_orientation(&self) -> UnitQuaternion<f64> {
        if self.floating_base {
            UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                self.q[6], self.q[3], self.q[4], self.q[5],
            ))
        } else {
            UnitQuaternion::identity()
        }
    }

    /// Base roll, pitch, yaw (ZYX convention), radians.
    pub fn base_rpy(&self) -> Vector3<f64> {
        let (r, p, y) = self.base_orientation().euler_angles();
        Vector3::new(r, p, y)
    }

    /// Base linear velocity of the frame origin in the base frame.
    pub fn base_linear_velocity_local(&self) -> Vector3<f64> {
        if self.floating_base {
            Vector3::new(self.v[0], self.v[1], self.v[2])
        } else {
            Vector3::zeros()
        }
    }

    /// Base angular velocity in the base frame.
    pub fn base_angular_velocity_local(&self) -> Vector3<f64> {
        if self.floating_base {
            Vector3::new(self.v[3], self.v[4], self.v[5])
        } else {
            Vector3::zeros()
        }
    }

    /// Base linear velocity of the frame origin in world axes.
    pub fn base_linear_velocity_world(&self) -> Vector3<f64> {
        self.base_orientation() * self.base_linear_velocity_local()
    }

    /// Base angular velocity in world axes.
    pub fn base_angular_velocity_world(&self) -> Vector3<f64> {
        self.base_orientation() * self.base_angular_velocity_local()
    }

    /// World −z (unit, pointing down) expressed in the base frame: the gravity direction the
    /// experts and the policies' features assume. A tilted `SimOptions::gravity` (the incline
    /// tests) is not seen here.
    pub fn gravity_in_base(&self) -> Vector3<f64> {
        self.base_orientation().inverse() * Vector3::new(0.0, 0.0, -1.0)
    }

    /// Whether every entry of q and v is finite.
    pub fn is_finite(&self) -> bool {
        self.q.iter().chain(self.v.iter()).all(|x| x.is_finite())
    }
}
