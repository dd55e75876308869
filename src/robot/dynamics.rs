//! Joint-space dynamics: CRBA mass matrix, RNEA inverse dynamics, nonlinear effects, gravity,
//! and forward dynamics. Gravity is 9.81 m/s^2 along -z; conventions are Pinocchio's.

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Vector3, Vector6};

use super::data::RobotData;
use super::kinematics::{forward_kinematics, motion_pass};
use super::model::{BaseKind, JointType, RobotModel};

/// Inverse dynamics into `data.tau` after positions and the (v, a) motion pass are current.
fn rnea_from_motion(model: &RobotModel, data: &mut RobotData) {
    let g = model.gravity;
    for (i, link) in model.links.iter().enumerate() {
        let rot = data.body_pose[i].rotation.to_rotation_matrix();
        let c = rot * link.com;
        let w = data.omega[i];
        let dw = data.omega_dot[i];
        let a_com = data.lin_acc[i] + dw.cross(&c) + w.cross(&w.cross(&c));
        let f = link.mass * (a_com - g);
        let inertia_world: Matrix3<f64> = rot.matrix() * link.inertia * rot.matrix().transpose();
        let n = inertia_world * dw + w.cross(&(inertia_world * w)) + c.cross(&f);
        data.force[i] = f;
        data.moment[i] = n;
    }
    // Children come after parents, so a reverse sweep accumulates complete subtrees.
    for i in (0..model.links.len()).rev() {
        let Some(p) = model.links[i].parent else {
            continue;
        };
        let r = data.body_pose[i].translation.vector - data.body_pose[p].translation.vector;
        let (f, n) = (data.force[i], data.moment[i]);
        data.force[p] += f;
        data.moment[p] += n + r.cross(&f);
    }
    for (i, link) in model.links.iter().enumerate() {
        match &link.joint {
            Some(joint) => {
                let axis = data.world_axis[i];
                data.tau[joint.v_index] = match joint.kind {
                    JointType::Revolute => axis.dot(&data.moment[i]),
                    JointType::Prismatic => axis.dot(&data.force[i]),
                };
            }
            None => {
                if model.base == BaseKind::Floating {
                    let rot_t = data.body_pose[i].rotation.inverse();
                    let f_local = rot_t * data.force[i];
                    let n_local = rot_t * data.moment[i];
                    data.tau.fixed_rows_mut::<3>(0).copy_from(&f_local);
                    data.tau.fixed_rows_mut::<3>(3).copy_from(&n_local);
                }
            }
        }
    }
}

/// Inverse dynamics tau = M(q) a + h(q, v) (RNEA); kept in the workspace.
pub fn rnea<'d>(
    model: &RobotModel,
    data: &'d mut RobotData,
    q: &DVector<f64>,
    v: &DVector<f64>,
    a: &DVector<f64>,
) -> &'d DVector<f64> {
    forward_kinematics(model, data, q);
    motion_pass(model, data, Some(v), Some(a));
    rnea_from_motion(model, data);
    &data.tau
}

/// Nonlinear effects h(q, v) = C(q, v) v + g(q) (RNEA with a = 0).
pub fn nonlinear_effects<'d>(
    model: &RobotModel,
    data: &'d mut RobotData,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> &'d DVector<f64> {
    forward_kinematics(model, data, q);
    motion_pass(model, data, Some(v), None);
    rnea_from_motion(model, data);
    &data.tau
}

/// Generalised gravity g(q) (RNEA with v = a = 0).
pub fn gravity_torques<'d>(
    model: &RobotModel,
    data: &'d mut RobotData,
    q: &DVector<f64>,
) -> &'d DVector<f64> {
    forward_kinematics(model, data, q);
    motion_pass(model, data, None, None);
    rnea_from_motion(model, data);
    &data.tau
}

/// Spatial inertia about the world origin, [angular; linear] ordering, of mass `m` with world
/// COM `c` and world rotational inertia `ic` about the COM.
fn spatial_inertia_at_origin(m: f64, c: Vector3<f64>, ic: Matrix3<f64>) -> Matrix6<f64> {
    let cx = c.cross_matrix();
    let mut out = Matrix6::zeros();
    out.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(ic - m * cx * cx));
    out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(m * cx));
    out.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-m * cx));
    out.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(m * Matrix3::identity()));
    out
}

/// Joint-space mass matrix M(q), full symmetric nv x nv (composite rigid body algorithm).
pub fn crba<'d>(model: &RobotModel, data: &'d mut RobotData, q: &DVector<f64>) -> &'d DMatrix<f64> {
    forward_kinematics(model, data, q);
    crba_at_current_kinematics(model, data)
}

/// h(q, v) at the positions of the last forward kinematics, so a simulator step shares one
/// kinematics pass between this and [`crba_at_current_kinematics`].
pub(crate) fn nonlinear_effects_at_current_kinematics<'d>(
    model: &RobotModel,
    data: &'d mut RobotData,
    v: &DVector<f64>,
) -> &'d DVector<f64> {
    motion_pass(model, data, Some(v), None);
    rnea_from_motion(model, data);
    &data.tau
}

/// M(q) at the positions of the last forward kinematics; also leaves every velocity
/// coordinate's motion column (world origin, [angular; linear]) in the workspace.
pub(crate) fn crba_at_current_kinematics<'d>(
    model: &RobotModel,
    data: &'d mut RobotData,
) -> &'d DMatrix<f64> {
    // Everything about the world origin, so composites are plain sums and no transforms are needed.
    for (i, link) in model.links.iter().enumerate() {
        let pose = data.body_pose[i];
        let rot = pose.rotation.to_rotation_matrix();
        let c = pose.translation.vector + rot * link.com;
        let ic = rot.matrix() * link.inertia * rot.matrix().transpose();
        data.composite[i] = spatial_inertia_at_origin(link.mass, c, ic);
        let p = pose.translation.vector;
        match &link.joint {
            Some(joint) => {
                let axis = data.world_axis[i];
                data.motion[joint.v_index] = match joint.kind {
                    JointType::Revolute => {
                        let lin = p.cross(&axis);
                        Vector6::new(axis.x, axis.y, axis.z, lin.x, lin.y, lin.z)
                    }
                    JointType::Prismatic => Vector6::new(0.0, 0.0, 0.0, axis.x, axis.y, axis.z),
                };
            }
            None => {
                if model.base == BaseKind::Floating {
                    for k in 0..3 {
                        let e = rot.matrix().column(k).into_owned();
                        data.motion[k] = Vector6::new(0.0, 0.0, 0.0, e.x, e.y, e.z);
                        let lin = p.cross(&e);
                        data.motion[3 + k] = Vector6::new(e.x, e.y, e.z, lin.x, lin.y, lin.z);
                    }
                }
            }
        }
    }
    for i in (0..model.links.len()).rev() {
        if let Some(p) = model.links[i].parent {
            let child = data.composite[i];
            data.composite[p] += child;
        }
    }
    let base_dofs = if model.base == BaseKind::Floating {
        6
    } else {
        0
    };
    for (i, link) in model.links.iter().enumerate() {
        let own: std::ops::Range<usize> = match &link.joint {
            Some(joint) => joint.v_index..joint.v_index + 1,
            None => 0..base_dofs,
        };
        for r in own {
            let f = data.composite[i] * data.motion[r];
            // Entries against this body's own dofs and every ancestor's dofs.
            let mut body = Some(i);
            while let Some(b) = body {
                let cols = match &model.links[b].joint {
                    Some(joint) => joint.v_index..joint.v_index + 1,
                    None => 0..base_dofs,
                };
                for c in cols {
                    let value = data.motion[c].dot(&f);
                    data.mass_matrix[(r, c)] = value;
                    data.mass_matrix[(c, r)] = value;
                }
                body = model.links[b].parent;
            }
        }
    }
    &data.mass_matrix
}

/// Forward dynamics a = M(q)^-1 (tau - h(q, v)); allocates (meant for tests and tools).
/// Returns NaNs if the mass matrix is singular (a model without inertia).
pub fn forward_dynamics(
    model: &RobotModel,
    data: &mut RobotData,
    q: &DVector<f64>,
    v: &DVector<f64>,
    tau: &DVector<f64>,
) -> DVector<f64> {
    let rhs = tau - nonlinear_effects(model, data, q, v);
    let m = crba(model, data, q).clone();
    match m.cholesky() {
        Some(chol) => chol.solve(&rhs),
        None => DVector::from_element(model.nv, f64::NAN),
    }
}
