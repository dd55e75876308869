//! Configuration-space operations: q ⊕ v on SE(3) x R^n and its inverse (Pinocchio's
//! integrate / difference for a free-flyer: M1 = M0 exp6(v), v = log6(M0^-1 M1)).

use nalgebra::{DVector, Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

use super::kinematics::base_pose;
use super::model::{BaseKind, RobotModel};

/// Left Jacobian of SO(3) at rotation vector `w`: maps the linear part of a twist to translation.
fn so3_left_jacobian(w: &Vector3<f64>) -> Matrix3<f64> {
    let theta2 = w.norm_squared();
    let wx = w.cross_matrix();
    let (a, b) = if theta2 < 1e-8 {
        (0.5 - theta2 / 24.0, 1.0 / 6.0 - theta2 / 120.0)
    } else {
        let theta = theta2.sqrt();
        (
            (1.0 - theta.cos()) / theta2,
            (theta - theta.sin()) / (theta2 * theta),
        )
    };
    Matrix3::identity() + a * wx + b * wx * wx
}

/// Inverse of [`so3_left_jacobian`].
fn so3_left_jacobian_inverse(w: &Vector3<f64>) -> Matrix3<f64> {
    let theta2 = w.norm_squared();
    let wx = w.cross_matrix();
    let c = if theta2 < 1e-8 {
        1.0 / 12.0 + theta2 / 720.0
    } else {
        let theta = theta2.sqrt();
        (1.0 - theta * theta.sin() / (2.0 * (1.0 - theta.cos()))) / theta2
    };
    Matrix3::identity() - 0.5 * wx + c * wx * wx
}

/// Rotation vector of a unit quaternion, angle in [0, pi].
fn log3(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let (w, v) = if q.w < 0.0 {
        (-q.w, -q.imag())
    } else {
        (q.w, q.imag())
    };
    let s = v.norm();
    if s < 1e-12 {
        // 2 atan2(s, w) / s -> 2 / w for small s
        return v * (2.0 / w);
    }
    v * (2.0 * s.atan2(w) / s)
}

/// Writes q ⊕ v_dt into `out` without allocating (`out` must have length nq).
pub fn integrate_into(
    model: &RobotModel,
    q: &DVector<f64>,
    v_dt: &DVector<f64>,
    out: &mut DVector<f64>,
) {
    assert!(
        q.len() == model.nq && v_dt.len() == model.nv && out.len() == model.nq,
        "integrate: wrong vector lengths"
    );
    let (qo, vo) = (model.joint_q_offset(), model.joint_v_offset());
    if model.base == BaseKind::Floating {
        let m0 = base_pose(model, q);
        let lin = Vector3::new(v_dt[0], v_dt[1], v_dt[2]);
        let ang = Vector3::new(v_dt[3], v_dt[4], v_dt[5]);
        let step = Isometry3::from_parts(
            Translation3::from(so3_left_jacobian(&ang) * lin),
            UnitQuaternion::from_scaled_axis(ang),
        );
        let m1 = m0 * step;
        let t = m1.translation.vector;
        let r = m1.rotation.into_inner();
        let r = r / r.norm();
        out[0] = t.x;
        out[1] = t.y;
        out[2] = t.z;
        out[3] = r.i;
        out[4] = r.j;
        out[5] = r.k;
        out[6] = r.w;
    }
    for j in 0..model.n_joints() {
        out[qo + j] = q[qo + j] + v_dt[vo + j];
    }
}

/// q ⊕ v_dt (Pinocchio `integrate`).
pub fn integrate(model: &RobotModel, q: &DVector<f64>, v_dt: &DVector<f64>) -> DVector<f64> {
    let mut out = DVector::zeros(model.nq);
    integrate_into(model, q, v_dt, &mut out);
    out
}

/// The tangent vector v with q0 ⊕ v = q1 (Pinocchio `difference`).
pub fn difference(model: &RobotModel, q0: &DVector<f64>, q1: &DVector<f64>) -> DVector<f64> {
    assert!(
        q0.len() == model.nq && q1.len() == model.nq,
        "difference: wrong vector lengths"
    );
    let mut out = DVector::zeros(model.nv);
    let (qo, vo) = (model.joint_q_offset(), model.joint_v_offset());
    if model.base == BaseKind::Floating {
        let rel = base_pose(model, q0).inverse() * base_pose(model, q1);
        let w = log3(&rel.rotation);
        let lin = so3_left_jacobian_inverse(&w) * rel.translation.vector;
        out.fixed_rows_mut::<3>(0).copy_from(&lin);
        out.fixed_rows_mut::<3>(3).copy_from(&w);
    }
    for j in 0..model.n_joints() {
        out[vo + j] = q1[qo + j] - q0[qo + j];
    }
    out
}

/// Normalises the base quaternion of q in place (no-op for a fixed base).
pub fn normalize_configuration(model: &RobotModel, q: &mut DVector<f64>) {
    if model.base == BaseKind::Floating {
        let n = (q[3] * q[3] + q[4] * q[4] + q[5] * q[5] + q[6] * q[6]).sqrt();
        if n > 0.0 {
            q.rows_mut(3, 4).unscale_mut(n);
        }
    }
}
