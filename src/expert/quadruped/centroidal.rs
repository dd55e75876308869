//! Centroidal angular momentum and the locked (composite-body) angular velocity.
//!
//! `L = Σ_i R_i I_i R_iᵀ ω_i + m_i (c_i − c) × ċ_i` about the robot's centre of mass `c`, and
//! `I_c = Σ_i R_i I_i R_iᵀ + m_i (‖r_i‖² 1 − r_i r_iᵀ)` with `r_i = c_i − c`, the composite inertia
//! of the robot frozen in its current pose. `ω_locked = I_c⁻¹ L` is the angular velocity the
//! whole robot turns at once its legs stop moving relative to the trunk — in a flight phase,
//! where `L` is conserved, that is the trunk's rate after the swing legs settle.

use nalgebra::{DVector, Matrix3, Vector3};

use crate::robot::{forward_kinematics_velocity, RobotData, RobotModel};

/// Centre of mass, its velocity, the centroidal angular momentum and the locked angular
/// velocity (all world axes) at (q, v); runs the velocity pass of forward kinematics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Centroidal {
    /// Centre of mass (m).
    pub com: Vector3<f64>,
    /// Centre-of-mass velocity (m/s).
    pub com_vel: Vector3<f64>,
    /// Angular momentum about the centre of mass (kg m²/s).
    pub momentum: Vector3<f64>,
    /// `I_c⁻¹ L` (rad/s).
    pub locked_omega: Vector3<f64>,
}

impl Centroidal {
    /// Evaluates the quantities at (q, v).
    pub fn compute(
        model: &RobotModel,
        data: &mut RobotData,
        q: &DVector<f64>,
        v: &DVector<f64>,
    ) -> Self {
        forward_kinematics_velocity(model, data, q, v);
        let links = model.links();
        let mut m = 0.0;
        let mut c = Vector3::zeros();
        let mut p = Vector3::zeros();
        for (i, link) in links.iter().enumerate() {
            let pose = data.body_placement(i);
            let (w, lin) = data.body_velocity(i);
            let rc = pose.rotation * link.com;
            m += link.mass;
            c += link.mass * (pose.translation.vector + rc);
            p += link.mass * (lin + w.cross(&rc));
        }
        let (c, cdot) = (c / m, p / m);
        let mut l = Vector3::zeros();
        let mut ic = Matrix3::zeros();
        for (i, link) in links.iter().enumerate() {
            let pose = data.body_placement(i);
            let (w, lin) = data.body_velocity(i);
            let rot = pose.rotation.to_rotation_matrix();
            let rc = pose.rotation * link.com;
            let r = pose.translation.vector + rc - c;
            let iw = rot.matrix() * link.inertia * rot.matrix().transpose();
            l += iw * w + link.mass * r.cross(&(lin + w.cross(&rc) - cdot));
            ic += iw + link.mass * (Matrix3::identity() * r.norm_squared() - r * r.transpose());
        }
        let locked_omega = ic.try_inverse().map(|inv| inv * l).unwrap_or_default();
        Self {
            com: c,
            com_vel: cdot,
            momentum: l,
            locked_omega,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::{center_of_mass_velocity, RobotDescription};
    use nalgebra::UnitQuaternion;

    #[test]
    fn a_rigidly_turning_robot_has_the_trunk_rate_as_locked_rate() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/go2");
        let desc = RobotDescription::load(&dir).unwrap();
        let model = &desc.model;
        let mut data = model.new_data();
        let mut q = desc.nominal_q();
        let rot = UnitQuaternion::from_euler_angles(0.1, -0.2, 0.7);
        q.fixed_rows_mut::<4>(3).copy_from(&rot.as_ref().coords);
        let mut v = DVector::zeros(model.nv());
        let w_local = Vector3::new(0.3, -0.5, 0.2);
        v.fixed_rows_mut::<3>(0)
            .copy_from(&Vector3::new(0.4, 0.1, -0.2));
        v.fixed_rows_mut::<3>(3).copy_from(&w_local);
        let c = Centroidal::compute(model, &mut data, &q, &v);
        assert!(
            (c.locked_omega - rot * w_local).norm() < 1e-9,
            "{}",
            c.locked_omega
        );
        let cv = center_of_mass_velocity(model, &mut data, &q, &v);
        assert!((c.com_vel - cv).norm() < 1e-12);
        // joints moving with the trunk at rest: momentum, and a locked rate, appear
        v.fill(0.0);
        v[model.joint_v_offset() + 1] = 2.0; // FL thigh
        let c = Centroidal::compute(model, &mut data, &q, &v);
        assert!(c.momentum.norm() > 1e-3 && c.locked_omega.norm() > 1e-3);
    }
}
