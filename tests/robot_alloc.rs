//! The hot path (FK, frame Jacobian, J̇v, CRBA, RNEA, nle, gravity) allocates nothing once the
//! workspace exists. A counting global allocator watches this test binary (one test only).

use std::path::PathBuf;

use gaitlab::robot::{
    crba, forward_kinematics, forward_kinematics_velocity, frame_classical_acceleration,
    frame_jacobian_into, gravity_torques, integrate_into, nonlinear_effects, rnea, BaseKind,
    RobotModel,
};
use nalgebra::{DMatrix, DVector};

#[path = "common/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::{allocations, Counting};

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn hot_path_does_not_allocate() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("robots/go2/go2.urdf");
    let model = RobotModel::from_urdf_file(&path, BaseKind::Floating).unwrap();
    let mut data = model.new_data();
    let mut q = model.neutral();
    q[2] = 0.3;
    for j in 0..12 {
        q[7 + j] = 0.1 * j as f64;
    }
    let v = DVector::from_fn(model.nv(), |i, _| 0.05 * i as f64);
    let a = DVector::from_fn(model.nv(), |i, _| -0.03 * i as f64);
    let mut jac = DMatrix::zeros(6, model.nv());
    let mut q_next = DVector::zeros(model.nq());
    let feet: Vec<_> = ["FL_foot", "FR_foot", "RL_foot", "RR_foot"]
        .iter()
        .map(|n| model.frame_id(n).unwrap())
        .collect();
    let before = allocations();
    let mut checksum = 0.0;
    for _ in 0..10 {
        forward_kinematics(&model, &mut data, &q);
        for &f in &feet {
            frame_jacobian_into(&model, &data, f, &mut jac);
            checksum += jac[(0, 0)];
        }
        forward_kinematics_velocity(&model, &mut data, &q, &v);
        for &f in &feet {
            checksum += frame_classical_acceleration(&model, &data, f)[2];
        }
        checksum += crba(&model, &mut data, &q)[(0, 0)];
        checksum += rnea(&model, &mut data, &q, &v, &a)[0];
        checksum += nonlinear_effects(&model, &mut data, &q, &v)[0];
        checksum += gravity_torques(&model, &mut data, &q)[0];
        integrate_into(&model, &q, &v, &mut q_next);
        checksum += q_next[0];
    }
    let after = allocations();
    assert!(checksum.is_finite());
    assert_eq!(
        after - before,
        0,
        "hot path allocated {} times",
        after - before
    );
}
