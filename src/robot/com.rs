//! Centre of mass, its velocity and its Jacobian.

use nalgebra::{DMatrix, DVector, Vector3};

use super::data::RobotData;
use super::kinematics::{forward_kinematics, forward_kinematics_velocity};
use super::model::{BaseKind, JointType, RobotModel};

/// Whole-body centre of mass in the world at q (runs forward kinematics).
pub fn center_of_mass(model: &RobotModel, data: &mut RobotData, q: &DVector<f64>) -> Vector3<f64> {
    forward_kinematics(model, data, q);
    com_from_placements(model, data)
}

/// Centre of mass from the placements of the last forward kinematics.
pub fn com_from_placements(model: &RobotModel, data: &RobotData) -> Vector3<f64> {
    let mut sum = Vector3::zeros();
    for (link, pose) in model.links.iter().zip(&data.body_pose) {
        sum += link.mass * (pose * nalgebra::Point3::from(link.com)).coords;
    }
    sum / model.total_mass
}

/// Velocity of the centre of mass in the world at (q, v) (runs forward kinematics).
pub fn center_of_mass_velocity(
    model: &RobotModel,
    data: &mut RobotData,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> Vector3<f64> {
    forward_kinematics_velocity(model, data, q, v);
    let mut sum = Vector3::zeros();
    for (i, link) in model.links.iter().enumerate() {
        let c = data.body_pose[i].rotation * link.com;
        sum += link.mass * (data.lin_vel[i] + data.omega[i].cross(&c));
    }
    sum / model.total_mass
}

/// Writes the 3 x nv Jacobian of the centre of mass (world axes, d com/dt = J v) into `out` using
/// the placements of the last forward kinematics; `out` is resized only if its shape is wrong.
pub fn center_of_mass_jacobian_into(model: &RobotModel, data: &RobotData, out: &mut DMatrix<f64>) {
    if out.nrows() != 3 || out.ncols() != model.nv {
        *out = DMatrix::zeros(3, model.nv);
    } else {
        out.fill(0.0);
    }
    let total = model.total_mass;
    // Column of joint j: a_j x (c_subtree - p_j) m_subtree / M, accumulated body by body up the chain.
    for (i, link) in model.links.iter().enumerate() {
        if link.mass == 0.0 {
            continue;
        }
        let w = link.mass / total;
        let c = (data.body_pose[i] * nalgebra::Point3::from(link.com)).coords;
        let mut body = Some(i);
        while let Some(b) = body {
            let l = &model.links[b];
            match &l.joint {
                Some(joint) => {
                    let axis = data.world_axis[b];
                    let col = match joint.kind {
                        JointType::Revolute => {
                            axis.cross(&(c - data.body_pose[b].translation.vector))
                        }
                        JointType::Prismatic => axis,
                    };
                    let mut dst = out.fixed_view_mut::<3, 1>(0, joint.v_index);
                    dst += w * col;
                }
                None => {
                    if model.base == BaseKind::Floating {
                        let rot = data.body_pose[b].rotation.to_rotation_matrix();
                        let r = c - data.body_pose[b].translation.vector;
                        let mut lin = out.fixed_view_mut::<3, 3>(0, 0);
                        lin += w * rot.matrix();
                        let mut ang = out.fixed_view_mut::<3, 3>(0, 3);
                        ang -= w * r.cross_matrix() * rot.matrix();
                    }
                }
            }
            body = l.parent;
        }
    }
}

/// Forward kinematics at q, then the 3 x nv centre-of-mass Jacobian (allocates the result).
pub fn center_of_mass_jacobian(
    model: &RobotModel,
    data: &mut RobotData,
    q: &DVector<f64>,
) -> DMatrix<f64> {
    forward_kinematics(model, data, q);
    let mut out = DMatrix::zeros(3, model.nv);
    center_of_mass_jacobian_into(model, data, &mut out);
    out
}
