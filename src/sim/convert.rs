//! Conversions at the simulation boundary: our f64 nalgebra math to rapier's f32 glam types.

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use rapier3d::math::{Matrix, Pose, Rotation, Vector};

/// nalgebra vector to rapier vector.
pub fn vec_to_rapier(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x as f32, v.y as f32, v.z as f32)
}

/// rapier vector to nalgebra vector.
pub fn vec_from_rapier(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x as f64, v.y as f64, v.z as f64)
}

/// nalgebra rotation to rapier rotation.
pub fn rot_to_rapier(r: &UnitQuaternion<f64>) -> Rotation {
    let q = r.quaternion();
    Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize()
}

/// rapier rotation to nalgebra rotation.
pub fn rot_from_rapier(r: Rotation) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        r.w as f64, r.x as f64, r.y as f64, r.z as f64,
    ))
}

/// nalgebra isometry to rapier pose.
pub fn pose_to_rapier(p: &Isometry3<f64>) -> Pose {
    Pose::from_parts(
        vec_to_rapier(&p.translation.vector),
        rot_to_rapier(&p.rotation),
    )
}

/// rapier pose to nalgebra isometry.
pub fn pose_from_rapier(p: &Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(vec_from_rapier(p.translation)),
        rot_from_rapier(p.rotation),
    )
}

/// nalgebra 3x3 to rapier matrix (column-major both sides).
pub fn mat_to_rapier(m: &Matrix3<f64>) -> Matrix {
    Matrix::from_cols(
        vec_to_rapier(&m.column(0).into_owned()),
        vec_to_rapier(&m.column(1).into_owned()),
        vec_to_rapier(&m.column(2).into_owned()),
    )
}

/// A rotation taking the x axis onto `axis` (revolute joints in rapier turn about local x).
pub fn rotation_x_to(axis: &Vector3<f64>) -> UnitQuaternion<f64> {
    let a = axis.normalize();
    UnitQuaternion::rotation_between(&Vector3::x(), &a).unwrap_or_else(|| {
        // Antiparallel: half a turn about any axis orthogonal to x.
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
    })
}
