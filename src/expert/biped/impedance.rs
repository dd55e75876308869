//! Cartesian impedance of a foot relative to the base, per gait phase.

use nalgebra::Vector3;

/// Foot impedance gains (world-aligned axes, foot relative to the base).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpedanceGains {
    /// Stiffness per axis, N/m (UPSTREAM walking swing: [30, 30, 75]).
    pub kp: [f64; 3],
    /// Damping per axis, N·s/m.
    pub kd: [f64; 3],
}

impl ImpedanceGains {
    /// The walking swing gains.
    pub fn swing() -> Self {
        Self {
            kp: [150.0, 150.0, 200.0],
            kd: [3.0, 3.0, 3.0],
        }
    }

    /// The force on the foot for a position and velocity error.
    pub fn force(
        &self,
        position_error: Vector3<f64>,
        velocity_error: Vector3<f64>,
    ) -> Vector3<f64> {
        Vector3::new(
            self.kp[0] * position_error.x + self.kd[0] * velocity_error.x,
            self.kp[1] * position_error.y + self.kd[1] * velocity_error.y,
            self.kp[2] * position_error.z + self.kd[2] * velocity_error.z,
        )
    }
}
