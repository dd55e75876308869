//! Centroidal force control through a point foot: a desired wrench on the COM (height PD with
//! gravity and a vertical feed-forward, trunk attitude PD) realised as well as one foot force
//! can, inside the friction cone.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use crate::robot::GRAVITY;

/// Gains of the centroidal controller. UPSTREAM.md lists μ 1, kc [0,0,200], dc [0,0,20],
/// kb [30,5,0], db [40,20,0]; kc/dc/μ/kb are kept, but db acts here on our trunk inertia
/// (0.006/0.019 kg·m²) at 1 kHz, where db = 40 is unstable, so near-critical db [1.5,1.2,0].
/// (Stiffer pitch, kb 20, made running pitch over above 0.6 m/s.) Yaw has no gain here, as
/// upstream: a point foot has no torsional friction, so yaw moments come only through r × f and
/// compete with the pitch moment. The expert's walking and running gains add a weak yaw hold
/// (`BipedExpertOptions::centroidal`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CentroidalGains {
    /// COM position stiffness per world axis, 1/s² (times mass).
    pub kc: [f64; 3],
    /// COM velocity damping per world axis, 1/s (times mass).
    pub dc: [f64; 3],
    /// Trunk attitude stiffness (roll, pitch, yaw), Nm/rad.
    pub kb: [f64; 3],
    /// Trunk angular-rate damping (roll, pitch, yaw), Nm·s/rad.
    pub db: [f64; 3],
    /// Friction coefficient the controller assumes.
    pub mu: f64,
    /// Weight of the horizontal force tracking relative to the vertical (1).
    pub horizontal_weight: f64,
    /// Weight of the moment tracking relative to the vertical force (1/m²).
    pub moment_weight: f64,
}

impl Default for CentroidalGains {
    fn default() -> Self {
        Self {
            kc: [0.0, 0.0, 200.0],
            dc: [0.0, 0.0, 20.0],
            kb: [30.0, 5.0, 0.0],
            db: [1.5, 1.2, 0.0],
            mu: 1.0,
            horizontal_weight: 0.05,
            moment_weight: 100.0,
        }
    }
}

/// Computes the ground reaction force a single stance foot should produce.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CentroidalController {
    /// The gains.
    pub gains: CentroidalGains,
    /// Robot mass, kg.
    pub mass: f64,
}

/// What the centroidal controller tracks at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CentroidalTarget {
    /// Desired COM position (world; only axes with gains matter).
    pub com: Vector3<f64>,
    /// Desired COM velocity (world).
    pub com_velocity: Vector3<f64>,
    /// Feed-forward COM acceleration (world), m/s².
    pub com_acceleration: Vector3<f64>,
    /// Desired trunk orientation (base to world).
    pub orientation: UnitQuaternion<f64>,
}

impl CentroidalController {
    /// A controller for a robot of `mass` kg.
    pub fn new(gains: CentroidalGains, mass: f64) -> Self {
        Self { gains, mass }
    }

    /// Desired force and moment about the COM (world).
    pub fn desired_wrench(
        &self,
        target: &CentroidalTarget,
        com: Vector3<f64>,
        com_velocity: Vector3<f64>,
        orientation: UnitQuaternion<f64>,
        omega_world: Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let g = &self.gains;
        let mut force = Vector3::zeros();
        for i in 0..3 {
            force[i] = self.mass
                * (target.com_acceleration[i]
                    + g.kc[i] * (target.com[i] - com[i])
                    + g.dc[i] * (target.com_velocity[i] - com_velocity[i]));
        }
        force.z += self.mass * GRAVITY;
        // Attitude error and rate in the trunk's heading frame, where the roll/pitch gains apply.
        let err_world = (target.orientation * orientation.inverse()).scaled_axis();
        let yaw = UnitQuaternion::from_euler_angles(0.0, 0.0, orientation.euler_angles().2);
        let err = yaw.inverse() * err_world;
        let rate = yaw.inverse() * omega_world;
        let mut moment = Vector3::zeros();
        for i in 0..3 {
            moment[i] = g.kb[i] * err[i] - g.db[i] * rate[i];
        }
        (force, yaw * moment)
    }

    /// The foot force (ground on robot, world) at `foot − com = r` that best realises
    /// (force, moment): weighted least squares over [f; r × f], then clipped to the friction
    /// cone with a non-negative normal force.
    pub fn distribute(
        &self,
        force: Vector3<f64>,
        moment: Vector3<f64>,
        r: Vector3<f64>,
    ) -> Vector3<f64> {
        let g = &self.gains;
        let wf =
            Matrix3::from_diagonal(&Vector3::new(g.horizontal_weight, g.horizontal_weight, 1.0));
        let rx = r.cross_matrix();
        let h = wf + g.moment_weight * rx.transpose() * rx;
        let rhs = wf * force + g.moment_weight * rx.transpose() * moment;
        let mut f = h.try_inverse().map(|hi| hi * rhs).unwrap_or(force);
        f.z = f.z.max(0.0);
        let horizontal = (f.x * f.x + f.y * f.y).sqrt();
        let limit = g.mu * f.z;
        if horizontal > limit && horizontal > 0.0 {
            let k = limit / horizontal;
            f.x *= k;
            f.y *= k;
        }
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn foot_under_the_com_carries_the_weight_and_stays_in_the_cone() {
        let c = CentroidalController::new(CentroidalGains::default(), 1.254);
        let target = CentroidalTarget {
            com: Vector3::new(0.0, 0.0, 0.3),
            com_velocity: Vector3::zeros(),
            com_acceleration: Vector3::zeros(),
            orientation: UnitQuaternion::identity(),
        };
        let (f, m) = c.desired_wrench(
            &target,
            Vector3::new(0.0, 0.0, 0.3),
            Vector3::zeros(),
            UnitQuaternion::identity(),
            Vector3::zeros(),
        );
        let foot = c.distribute(f, m, Vector3::new(0.0, 0.0, -0.3));
        assert!((foot.z - 1.254 * GRAVITY).abs() < 1e-6);
        assert!(foot.xy().norm() < 1e-9);
        // A foot off to the side: the force leans towards the COM, inside the cone.
        let side = c.distribute(f, m, Vector3::new(0.0, 0.1, -0.3));
        assert!(
            side.y < 0.0 && side.xy().norm() <= side.z + 1e-12,
            "{side:?}"
        );
    }
}
