//! Momentum projection for steps without ground contact.
//!
//! Semi-implicit Euler moves the configuration with the new velocity, so the momentum read at
//! the new state differs from the one the impulses produced by O(dt²) per step: a robot in
//! flight gains or loses momentum that nothing applied (about 1e-3 kg m/s per second on Go2).
//! Without ground contact only gravity and pushes act from outside (joint torques and joint
//! stops are internal), so the new momentum is known exactly; the step corrects the floating
//! base's velocity, the one coordinate that moves every body alike, to match it. With ground
//! contact the solver's impulses define the momentum change and no projection is made: moving
//! the base would undo the contact rows' velocity constraints.

use nalgebra::{Matrix3, Vector3};

use crate::robot::{RobotData, RobotModel};

/// Total momentum of the robot, about its centre of mass, with what the projection needs.
#[derive(Debug, Clone, Copy)]
pub(super) struct Momentum {
    /// Linear momentum, world (kg m/s).
    pub linear: Vector3<f64>,
    /// Angular momentum about the centre of mass, world axes (kg m²/s).
    pub angular: Vector3<f64>,
    /// Centre of mass, world.
    pub com: Vector3<f64>,
    /// Rotational inertia of the whole robot about its centre of mass, world axes.
    pub inertia: Matrix3<f64>,
    /// Total mass (kg).
    pub mass: f64,
}

impl Momentum {
    /// The momentum of the state whose positions and body velocities `data` holds (after a
    /// velocity pass at the same configuration).
    pub fn of(model: &RobotModel, data: &RobotData) -> Self {
        let (mut linear, mut first_moment, mut mass) = (Vector3::zeros(), Vector3::zeros(), 0.0);
        for (b, link) in model.links().iter().enumerate() {
            let pose = data.body_placement(b);
            let (w, v_origin) = data.body_velocity(b);
            let r = pose.rotation * link.com;
            linear += link.mass * (v_origin + w.cross(&r));
            first_moment += link.mass * (pose.translation.vector + r);
            mass += link.mass;
        }
        let com = first_moment / mass;
        let (mut angular, mut inertia) = (Vector3::zeros(), Matrix3::zeros());
        for (b, link) in model.links().iter().enumerate() {
            let pose = data.body_placement(b);
            let (w, v_origin) = data.body_velocity(b);
            let rot = pose.rotation.to_rotation_matrix();
            let r = rot * link.com;
            let own = rot.matrix() * link.inertia * rot.matrix().transpose();
            let arm = pose.translation.vector + r - com;
            angular += own * w + arm.cross(&(link.mass * (v_origin + w.cross(&r))));
            // Parallel axes: m ([arm]ₓᵀ[arm]ₓ) = m (|arm|² I − arm armᵀ).
            inertia += own
                + link.mass * (arm.norm_squared() * Matrix3::identity() - arm * arm.transpose());
        }
        Self {
            linear,
            angular,
            com,
            inertia,
            mass,
        }
    }

    /// The momentum one step of `dt` later under gravity and forces at body centres of mass,
    /// with the arms of those forces taken at this state.
    pub fn after(
        &self,
        model: &RobotModel,
        data: &RobotData,
        gravity: Vector3<f64>,
        forces: &[(usize, Vector3<f64>)],
        dt: f64,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let mut linear = self.linear + dt * self.mass * gravity;
        let mut angular = self.angular;
        for (body, f) in forces {
            let pose = data.body_placement(*body);
            let c = pose * nalgebra::Point3::from(model.links()[*body].com);
            linear += dt * f;
            angular += dt * (c.coords - self.com).cross(f);
        }
        (linear, angular)
    }

    /// The change of the floating base's velocity coordinates (local linear, local angular:
    /// the free joint's layout) that brings this momentum to (`linear`, `angular`), with the
    /// base's pose `base` at this state; `None` if the inertia is singular.
    pub fn base_correction(
        &self,
        base: &nalgebra::Isometry3<f64>,
        linear: Vector3<f64>,
        angular: Vector3<f64>,
    ) -> Option<[f64; 6]> {
        // A rigid motion of the whole robot (ω, v at the centre of mass) changes the momentum
        // by (m v, I_c ω); the base's own velocity coordinates produce exactly such a motion.
        let d_omega = self.inertia.cholesky()?.solve(&(angular - self.angular));
        let d_com = (linear - self.linear) / self.mass;
        let d_origin = d_com + d_omega.cross(&(base.translation.vector - self.com));
        let inv = base.rotation.inverse();
        let (lin, ang) = (inv * d_origin, inv * d_omega);
        Some([lin.x, lin.y, lin.z, ang.x, ang.y, ang.z])
    }
}
