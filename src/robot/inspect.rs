//! A JSON picture of a robot at a configuration (masses, bodies, frames, feet, Jacobians), for
//! `gaitlab robot inspect` and external cross-checks.

use nalgebra::{DMatrix, DVector};
use serde_json::{json, Value};

use super::com::com_from_placements;
use super::description::RobotDescription;
use super::dynamics::{crba, gravity_torques};
use super::error::RobotError;
use super::kinematics::{forward_kinematics, frame_jacobian_into};
use super::model::{BaseKind, JointType};

fn matrix_rows(m: &DMatrix<f64>) -> Value {
    Value::from(
        (0..m.nrows())
            .map(|r| (0..m.ncols()).map(|c| m[(r, c)]).collect::<Vec<f64>>())
            .collect::<Vec<_>>(),
    )
}

/// A configuration from user values: either a full q (nq values, Pinocchio layout) or the joint
/// angles only (the base then sits at the nominal pose).
pub fn configuration_from_values(
    desc: &RobotDescription,
    values: &[f64],
) -> Result<DVector<f64>, RobotError> {
    let model = &desc.model;
    if let Some(bad) = values.iter().find(|x| !x.is_finite()) {
        return Err(RobotError::Configuration {
            expected: "finite numbers".into(),
            got: bad.to_string(),
        });
    }
    if values.len() == model.nq() {
        let mut q = DVector::from_column_slice(values);
        if model.base_kind() == BaseKind::Floating {
            let norm = q.rows(3, 4).norm();
            if norm < 1e-9 {
                return Err(RobotError::Configuration {
                    expected: "a non-zero base quaternion".into(),
                    got: "zero".into(),
                });
            }
            q.rows_mut(3, 4).unscale_mut(norm);
        }
        return Ok(q);
    }
    if values.len() == model.n_joints() {
        let mut q = desc.q0.clone();
        q.rows_mut(model.joint_q_offset(), model.n_joints())
            .copy_from_slice(values);
        return Ok(q);
    }
    Err(RobotError::Configuration {
        expected: format!(
            "{} values (full q) or {} (joints)",
            model.nq(),
            model.n_joints()
        ),
        got: format!("{} values", values.len()),
    })
}

/// Masses, joints, bodies, frame placements, foot positions and Jacobians, COM, mass matrix and
/// gravity torques of `desc` at `q` (length nq).
pub fn inspect(desc: &RobotDescription, q: &DVector<f64>) -> Result<Value, RobotError> {
    let model = &desc.model;
    if q.len() != model.nq() || !q.iter().all(|x| x.is_finite()) {
        return Err(RobotError::Configuration {
            expected: format!("{} finite values", model.nq()),
            got: format!("{} values", q.len()),
        });
    }
    let mut data = model.new_data();
    forward_kinematics(model, &mut data, q);
    let joints: Vec<Value> = model
        .links()
        .iter()
        .filter_map(|l| l.joint.as_ref())
        .map(|j| {
            json!({
                "name": j.name, "index": j.index, "q_index": j.q_index, "v_index": j.v_index,
                "type": match j.kind { JointType::Revolute => "revolute", JointType::Prismatic => "prismatic" },
                "axis": j.axis.as_slice(), "lower": j.limits.lower, "upper": j.limits.upper,
                "effort": j.limits.effort, "velocity": j.limits.velocity,
            })
        })
        .collect();
    let bodies: Vec<Value> = model
        .links()
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let pose = data.body_placement(i);
            let inertia: Vec<Vec<f64>> = (0..3).map(|r| (0..3).map(|c| l.inertia[(r, c)]).collect()).collect();
            json!({
                "name": l.name, "parent": l.parent, "joint": l.joint.as_ref().map(|j| j.name.clone()),
                "mass": l.mass, "com": l.com.as_slice(), "inertia": inertia, "merged_links": l.merged_links,
                "collision_shapes": l.collisions.len(),
                "position": pose.translation.vector.as_slice(),
                "quaternion_xyzw": [pose.rotation.i, pose.rotation.j, pose.rotation.k, pose.rotation.w],
            })
        })
        .collect();
    let frames: Vec<Value> = model
        .frames()
        .iter()
        .enumerate()
        .map(|(f, frame)| {
            let pose = data.frame_pose[f];
            json!({
                "name": frame.name, "body": frame.body,
                "position": pose.translation.vector.as_slice(),
                "quaternion_xyzw": [pose.rotation.i, pose.rotation.j, pose.rotation.k, pose.rotation.w],
            })
        })
        .collect();
    let mut jac = DMatrix::zeros(6, model.nv());
    let feet: Vec<Value> = desc
        .feet
        .iter()
        .zip(&desc.foot_frames)
        .map(|(name, &f)| {
            frame_jacobian_into(model, &data, f, &mut jac);
            let p = data.frame_position(f);
            json!({
                "name": name, "position": p.as_slice(), "clearance": p.z - desc.foot_radius,
                "jacobian_local_world_aligned": matrix_rows(&jac),
            })
        })
        .collect();
    let com = com_from_placements(model, &data);
    let mass_matrix = crba(model, &mut data, q).clone();
    let gravity = gravity_torques(model, &mut data, q).clone();
    Ok(json!({
        "name": desc.name,
        "urdf": desc.urdf_path.display().to_string(),
        "base": if model.base_kind() == BaseKind::Floating { "floating" } else { "fixed" },
        "nq": model.nq(), "nv": model.nv(), "n_joints": model.n_joints(),
        "total_mass": model.total_mass(),
        "q": q.as_slice(),
        "foot_radius": desc.foot_radius,
        "joints": joints,
        "bodies": bodies,
        "frames": frames,
        "feet": feet,
        "com": com.as_slice(),
        "mass_matrix": matrix_rows(&mass_matrix),
        "gravity_torques": gravity.as_slice(),
    }))
}
