//! Forward kinematics, frame velocities, LOCAL_WORLD_ALIGNED frame Jacobians and classical J̇v.
//!
//! All quantities are in world axes; linear quantities refer to a frame origin. The floating base
//! velocity is Pinocchio's LOCAL free-flyer twist [v_base_in_base; omega_in_base].

use nalgebra::{
    DMatrix, DVector, Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3, Vector6,
};

use super::data::RobotData;
use super::model::{BaseKind, FrameId, JointType, RobotModel};

fn check_len(what: &str, got: usize, expected: usize) {
    assert!(
        got == expected,
        "{what} has length {got}, the model expects {expected}"
    );
}

/// Root pose from q (floating: position + quaternion [qx qy qz qw], normalised; fixed: identity).
pub(crate) fn base_pose(model: &RobotModel, q: &DVector<f64>) -> Isometry3<f64> {
    match model.base {
        BaseKind::Fixed => Isometry3::identity(),
        BaseKind::Floating => Isometry3::from_parts(
            Translation3::new(q[0], q[1], q[2]),
            UnitQuaternion::from_quaternion(Quaternion::new(q[6], q[3], q[4], q[5])),
        ),
    }
}

/// World placement of every body and frame at configuration `q` (panics if `q.len() != nq`).
pub fn forward_kinematics(model: &RobotModel, data: &mut RobotData, q: &DVector<f64>) {
    check_len("q", q.len(), model.nq);
    for (i, link) in model.links.iter().enumerate() {
        match (&link.joint, link.parent) {
            (Some(joint), Some(parent)) => {
                let pose = data.body_pose[parent]
                    * joint.origin
                    * RobotModel::joint_motion(joint, q[joint.q_index]);
                data.body_pose[i] = pose;
                data.world_axis[i] = pose.rotation * joint.axis;
            }
            _ => {
                data.body_pose[i] = base_pose(model, q);
                data.world_axis[i] = Vector3::zeros();
            }
        }
    }
    for (f, frame) in model.frames.iter().enumerate() {
        data.frame_pose[f] = data.body_pose[frame.body] * frame.placement;
    }
}

/// Velocities and classical accelerations of every body from `v` and `a` (None = zero); needs
/// the positions of the last [`forward_kinematics`].
pub(crate) fn motion_pass(
    model: &RobotModel,
    data: &mut RobotData,
    v: Option<&DVector<f64>>,
    a: Option<&DVector<f64>>,
) {
    if let Some(v) = v {
        check_len("v", v.len(), model.nv);
    }
    if let Some(a) = a {
        check_len("a", a.len(), model.nv);
    }
    let vel = |i: usize| v.map_or(0.0, |v| v[i]);
    let acc = |i: usize| a.map_or(0.0, |a| a[i]);
    for (i, link) in model.links.iter().enumerate() {
        match (&link.joint, link.parent) {
            (Some(joint), Some(p)) => {
                let axis = data.world_axis[i];
                let r = data.body_pose[i].translation.vector - data.body_pose[p].translation.vector;
                let (wp, vp, dwp, ap) = (
                    data.omega[p],
                    data.lin_vel[p],
                    data.omega_dot[p],
                    data.lin_acc[p],
                );
                let qd = vel(joint.v_index);
                let qdd = acc(joint.v_index);
                let transport = ap + dwp.cross(&r) + wp.cross(&wp.cross(&r));
                match joint.kind {
                    JointType::Revolute => {
                        data.omega[i] = wp + axis * qd;
                        data.lin_vel[i] = vp + wp.cross(&r);
                        data.omega_dot[i] = dwp + wp.cross(&axis) * qd + axis * qdd;
                        data.lin_acc[i] = transport;
                    }
                    JointType::Prismatic => {
                        data.omega[i] = wp;
                        data.lin_vel[i] = vp + wp.cross(&r) + axis * qd;
                        data.omega_dot[i] = dwp;
                        data.lin_acc[i] = transport + 2.0 * wp.cross(&axis) * qd + axis * qdd;
                    }
                }
            }
            _ => match model.base {
                BaseKind::Fixed => {
                    data.omega[i] = Vector3::zeros();
                    data.lin_vel[i] = Vector3::zeros();
                    data.omega_dot[i] = Vector3::zeros();
                    data.lin_acc[i] = Vector3::zeros();
                }
                BaseKind::Floating => {
                    let rot = data.body_pose[i].rotation;
                    let v_local = Vector3::new(vel(0), vel(1), vel(2));
                    let w_local = Vector3::new(vel(3), vel(4), vel(5));
                    let dv_local = Vector3::new(acc(0), acc(1), acc(2));
                    let dw_local = Vector3::new(acc(3), acc(4), acc(5));
                    data.omega[i] = rot * w_local;
                    data.lin_vel[i] = rot * v_local;
                    data.omega_dot[i] = rot * dw_local;
                    // d/dt (R v_local) = R (dv_local + w_local x v_local)
                    data.lin_acc[i] = rot * (dv_local + w_local.cross(&v_local));
                }
            },
        }
    }
}

/// Forward kinematics plus body velocities at `v` (zero acceleration), for
/// [`frame_velocity`] and [`frame_classical_acceleration`].
pub fn forward_kinematics_velocity(
    model: &RobotModel,
    data: &mut RobotData,
    q: &DVector<f64>,
    v: &DVector<f64>,
) {
    forward_kinematics(model, data, q);
    motion_pass(model, data, Some(v), None);
}

/// Forward kinematics plus velocities and accelerations at (`v`, `a`).
pub fn forward_kinematics_acceleration(
    model: &RobotModel,
    data: &mut RobotData,
    q: &DVector<f64>,
    v: &DVector<f64>,
    a: &DVector<f64>,
) {
    forward_kinematics(model, data, q);
    motion_pass(model, data, Some(v), Some(a));
}

/// [linear; angular] velocity of a frame origin in world axes, after [`forward_kinematics_velocity`].
pub fn frame_velocity(model: &RobotModel, data: &RobotData, frame: FrameId) -> Vector6<f64> {
    let body = model.frames[frame.0].body;
    let r = data.frame_pose[frame.0].translation.vector - data.body_pose[body].translation.vector;
    let w = data.omega[body];
    let lin = data.lin_vel[body] + w.cross(&r);
    Vector6::new(lin.x, lin.y, lin.z, w.x, w.y, w.z)
}

/// Classical [linear; angular] acceleration of a frame origin in world axes, after a velocity or
/// acceleration pass (with zero `a` this is J̇v).
pub fn frame_classical_acceleration(
    model: &RobotModel,
    data: &RobotData,
    frame: FrameId,
) -> Vector6<f64> {
    let body = model.frames[frame.0].body;
    let r = data.frame_pose[frame.0].translation.vector - data.body_pose[body].translation.vector;
    let w = data.omega[body];
    let dw = data.omega_dot[body];
    let lin = data.lin_acc[body] + dw.cross(&r) + w.cross(&w.cross(&r));
    Vector6::new(lin.x, lin.y, lin.z, dw.x, dw.y, dw.z)
}

/// J̇v of a frame: classical acceleration of its origin at (q, v) with zero joint acceleration,
/// [linear; angular], world axes (Pinocchio LOCAL_WORLD_ALIGNED classical acceleration).
pub fn frame_jdot_v(
    model: &RobotModel,
    data: &mut RobotData,
    q: &DVector<f64>,
    v: &DVector<f64>,
    frame: FrameId,
) -> Vector6<f64> {
    forward_kinematics_velocity(model, data, q, v);
    frame_classical_acceleration(model, data, frame)
}

/// Writes the 6 x nv LOCAL_WORLD_ALIGNED Jacobian of a frame into `out` using the placements of
/// the last [`forward_kinematics`]; `out` is resized only if its shape is wrong.
pub fn frame_jacobian_into(
    model: &RobotModel,
    data: &RobotData,
    frame: FrameId,
    out: &mut DMatrix<f64>,
) {
    if out.nrows() != 6 || out.ncols() != model.nv {
        *out = DMatrix::zeros(6, model.nv);
    } else {
        out.fill(0.0);
    }
    let point = data.frame_pose[frame.0].translation.vector;
    let mut body = Some(model.frames[frame.0].body);
    while let Some(b) = body {
        let link = &model.links[b];
        match &link.joint {
            Some(joint) => {
                let axis = data.world_axis[b];
                let c = joint.v_index;
                match joint.kind {
                    JointType::Revolute => {
                        let lin = axis.cross(&(point - data.body_pose[b].translation.vector));
                        out.fixed_view_mut::<3, 1>(0, c).copy_from(&lin);
                        out.fixed_view_mut::<3, 1>(3, c).copy_from(&axis);
                    }
                    JointType::Prismatic => {
                        out.fixed_view_mut::<3, 1>(0, c).copy_from(&axis);
                    }
                }
            }
            None => {
                if model.base == BaseKind::Floating {
                    let rot = data.body_pose[b].rotation.to_rotation_matrix();
                    let r = point - data.body_pose[b].translation.vector;
                    // v_point = R v_local + (R w_local) x r = R v_local - [r]x R w_local
                    out.fixed_view_mut::<3, 3>(0, 0).copy_from(rot.matrix());
                    out.fixed_view_mut::<3, 3>(0, 3)
                        .copy_from(&(-r.cross_matrix() * rot.matrix()));
                    out.fixed_view_mut::<3, 3>(3, 3).copy_from(rot.matrix());
                }
            }
        }
        body = link.parent;
    }
}

/// Forward kinematics at `q`, then the 6 x nv LOCAL_WORLD_ALIGNED Jacobian of `frame`
/// (rows [linear; angular]), kept in the workspace.
pub fn frame_jacobian<'d>(
    model: &RobotModel,
    data: &'d mut RobotData,
    q: &DVector<f64>,
    frame: FrameId,
) -> &'d DMatrix<f64> {
    forward_kinematics(model, data, q);
    let mut jac = std::mem::replace(&mut data.jacobian, DMatrix::zeros(0, 0));
    frame_jacobian_into(model, data, frame, &mut jac);
    data.jacobian = jac;
    &data.jacobian
}
