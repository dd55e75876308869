//! Model checks that need no oracle: finite differences of J and J̇v, identities between CRBA,
//! RNEA, nle and gravity, energy, integrate/difference, and the structure of the merged tree.

use std::path::PathBuf;

use gaitlab::robot::{
    center_of_mass, center_of_mass_jacobian, center_of_mass_velocity, crba, difference,
    forward_dynamics, forward_kinematics, forward_kinematics_velocity, frame_jacobian,
    frame_jdot_v, frame_velocity, gravity_torques, integrate, nonlinear_effects, rnea, BaseKind,
    CollisionGeometry, RobotData, RobotModel, GRAVITY,
};
use nalgebra::{DMatrix, DVector, Rotation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn urdf(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("robots")
        .join(name)
        .join(format!("{name}.urdf"))
}

fn load(name: &str, base: BaseKind) -> RobotModel {
    RobotModel::from_urdf_file(&urdf(name), base).expect("our URDF loads")
}

fn random_q(model: &RobotModel, rng: &mut ChaCha8Rng) -> DVector<f64> {
    let mut q = model.neutral();
    let qo = model.joint_q_offset();
    if model.base_kind() == BaseKind::Floating {
        for k in 0..3 {
            q[k] = rng.gen_range(-1.0..1.0);
        }
        let quat = UnitQuaternion::from_euler_angles(
            rng.gen_range(-3.0..3.0),
            rng.gen_range(-1.5..1.5),
            rng.gen_range(-3.0..3.0),
        );
        q[3] = quat.i;
        q[4] = quat.j;
        q[5] = quat.k;
        q[6] = quat.w;
    }
    for j in 0..model.n_joints() {
        q[qo + j] = rng.gen_range(-2.0..2.0);
    }
    q
}

fn random_v(n: usize, rng: &mut ChaCha8Rng) -> DVector<f64> {
    DVector::from_fn(n, |_, _| rng.gen_range(-2.0..2.0))
}

fn models() -> Vec<(RobotModel, Vec<&'static str>)> {
    vec![
        (
            load("go2", BaseKind::Floating),
            vec![
                "FL_foot", "FR_foot", "RL_foot", "RR_foot", "FL_thigh", "imu", "base",
            ],
        ),
        (
            load("bolt", BaseKind::Floating),
            vec!["FL_FOOT", "FR_FOOT", "FR_UPPER_LEG", "base_link"],
        ),
        (load("bolt", BaseKind::Fixed), vec!["FL_FOOT", "FR_FOOT"]),
        (load("go2", BaseKind::Fixed), vec!["RL_foot", "FR_calf"]),
    ]
}

#[test]
fn go2_and_bolt_structure_matches_the_reference_facts() {
    let go2 = load("go2", BaseKind::Floating);
    assert_eq!((go2.nq(), go2.nv(), go2.n_joints()), (19, 18, 12));
    let expected: Vec<String> = ["FL", "FR", "RL", "RR"]
        .iter()
        .flat_map(|l| ["hip", "thigh", "calf"].map(|j| format!("{l}_{j}_joint")))
        .collect();
    assert_eq!(go2.joint_names(), expected.as_slice());
    assert!(
        (go2.total_mass() - 15.017).abs() < 1e-12,
        "Go2 mass {}",
        go2.total_mass()
    );
    assert_eq!(go2.links().len(), 13);
    assert_eq!(go2.links()[0].name, "base");
    let foot = go2.frame(go2.frame_id("FL_foot").unwrap());
    let calf_body = go2.body_index("FL_calf").unwrap();
    assert_eq!(foot.body, calf_body);
    assert!((foot.placement.translation.vector - Vector3::new(0.0, 0.0, -0.213)).norm() < 1e-15);
    let calf = &go2.links()[calf_body];
    assert!((calf.mass - 0.194).abs() < 1e-12);
    // Combined COM of calf (0.154 at z -0.115) and foot (0.04 at z -0.213).
    let com_z = (0.154 * -0.115 + 0.04 * -0.213) / 0.194;
    assert!((calf.com.z - com_z).abs() < 1e-12);
    assert_eq!(calf.merged_links, vec!["FL_foot".to_string()]);
    let sphere = calf
        .collisions
        .iter()
        .find(|c| c.link == "FL_foot")
        .expect("foot sphere");
    assert_eq!(sphere.geometry, CollisionGeometry::Sphere { radius: 0.022 });
    assert!((sphere.pose.translation.vector.z + 0.213).abs() < 1e-15);
    let calf_joint = calf.joint.as_ref().unwrap();
    assert_eq!(calf_joint.name, "FL_calf_joint");
    assert_eq!(
        (calf_joint.limits.lower, calf_joint.limits.upper),
        (-2.7227, -0.83776)
    );
    assert_eq!(
        (calf_joint.limits.effort, calf_joint.limits.velocity),
        (45.43, 15.70)
    );
    assert_eq!(calf_joint.axis, Vector3::y());
    assert_eq!(go2.links()[calf_body].parent, go2.body_index("FL_thigh"));
    let limits = go2.joint_limits();
    #[allow(clippy::approx_constant)] // the URDF's own rounded limit, not π/6
    let rear_thigh = (-0.5236, 4.5379);
    assert_eq!(
        (limits[7].lower, limits[7].upper),
        rear_thigh,
        "rear thigh limits"
    );

    let bolt = load("bolt", BaseKind::Floating);
    assert_eq!((bolt.nq(), bolt.nv()), (13, 12));
    assert_eq!(
        bolt.joint_names(),
        ["FL_HAA", "FL_HFE", "FL_KFE", "FR_HAA", "FR_HFE", "FR_KFE"].map(String::from)
    );
    assert!(
        (bolt.total_mass() - 1.25387789).abs() < 1e-9,
        "Bolt mass {}",
        bolt.total_mass()
    );
    assert_eq!(bolt.links().len(), 7);
    for name in [
        "base_link",
        "FL_SHOULDER",
        "FL_UPPER_LEG",
        "FL_LOWER_LEG",
        "FL_FOOT",
        "FR_FOOT",
    ] {
        assert!(bolt.frame_id(name).is_some(), "frame {name}");
    }
    let fixed = load("bolt", BaseKind::Fixed);
    assert_eq!((fixed.nq(), fixed.nv()), (6, 6));
}

#[test]
fn jacobian_matches_finite_differences_along_integrate() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for (model, frames) in models() {
        let mut data = model.new_data();
        let mut plus = model.new_data();
        let mut minus = model.new_data();
        for _ in 0..4 {
            let q = random_q(&model, &mut rng);
            for name in &frames {
                let id = model.frame_id(name).unwrap();
                let jac = frame_jacobian(&model, &mut data, &q, id).clone();
                let eps = 1e-6;
                for k in 0..model.nv() {
                    let mut dv = DVector::zeros(model.nv());
                    dv[k] = eps;
                    forward_kinematics(&model, &mut plus, &integrate(&model, &q, &dv));
                    forward_kinematics(&model, &mut minus, &integrate(&model, &q, &(-&dv)));
                    let (mp, mm) = (plus.frame_placement(id), minus.frame_placement(id));
                    let lin = (mp.translation.vector - mm.translation.vector) / (2.0 * eps);
                    let ang = (mp.rotation * mm.rotation.inverse()).scaled_axis() / (2.0 * eps);
                    for r in 0..3 {
                        assert!(
                            (jac[(r, k)] - lin[r]).abs() < 1e-7,
                            "{name} lin J[{r},{k}] {} vs fd {}",
                            jac[(r, k)],
                            lin[r]
                        );
                        assert!(
                            (jac[(3 + r, k)] - ang[r]).abs() < 1e-7,
                            "{name} ang J[{r},{k}] {} vs fd {}",
                            jac[(3 + r, k)],
                            ang[r]
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn jdot_v_matches_finite_differences_of_jv_along_the_motion() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for (model, frames) in models() {
        let mut data = model.new_data();
        for _ in 0..4 {
            let q = random_q(&model, &mut rng);
            let v = random_v(model.nv(), &mut rng);
            for name in &frames {
                let id = model.frame_id(name).unwrap();
                let jdv = frame_jdot_v(&model, &mut data, &q, &v, id);
                // With a = 0 the twist v is constant: q(t) = q ⊕ t v exactly.
                let eps = 1e-5;
                let jv = |data: &mut RobotData, t: f64| {
                    frame_jacobian(&model, data, &integrate(&model, &q, &(&v * t)), id) * &v
                };
                let fd = (jv(&mut data, eps) - jv(&mut data, -eps)) / (2.0 * eps);
                for r in 0..6 {
                    assert!(
                        (jdv[r] - fd[r]).abs() < 1e-6 * (1.0 + fd[r].abs()),
                        "{name} J̇v[{r}] {} vs fd {}",
                        jdv[r],
                        fd[r]
                    );
                }
                // The velocity pass agrees with J v.
                forward_kinematics_velocity(&model, &mut data, &q, &v);
                let vel = frame_velocity(&model, &data, id);
                let jac_v = frame_jacobian(&model, &mut data, &q, id) * &v;
                assert!((vel - jac_v).norm() < 1e-12);
            }
        }
    }
}

#[test]
fn mass_matrix_is_symmetric_positive_definite_and_matches_rnea_columns() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for (model, _) in models() {
        let mut data = model.new_data();
        for _ in 0..5 {
            let q = random_q(&model, &mut rng);
            let m = crba(&model, &mut data, &q).clone();
            assert!((&m - m.transpose()).amax() < 1e-14);
            let eig = m.clone().symmetric_eigen();
            assert!(
                eig.eigenvalues.min() > 0.0,
                "M not PD: {}",
                eig.eigenvalues.min()
            );
            let zero = DVector::zeros(model.nv());
            let g = gravity_torques(&model, &mut data, &q).clone();
            for k in 0..model.nv() {
                let mut e = DVector::zeros(model.nv());
                e[k] = 1.0;
                let col = rnea(&model, &mut data, &q, &zero, &e) - &g;
                assert!((col - m.column(k)).amax() < 1e-12, "column {k}");
            }
        }
    }
}

#[test]
fn rnea_nle_gravity_and_crba_are_consistent() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for (model, _) in models() {
        let mut data = model.new_data();
        for _ in 0..5 {
            let q = random_q(&model, &mut rng);
            let v = random_v(model.nv(), &mut rng);
            let a = random_v(model.nv(), &mut rng);
            let zero = DVector::zeros(model.nv());
            let tau = rnea(&model, &mut data, &q, &v, &a).clone();
            let h = nonlinear_effects(&model, &mut data, &q, &v).clone();
            let h_rnea = rnea(&model, &mut data, &q, &v, &zero).clone();
            assert!((&h - &h_rnea).amax() < 1e-12);
            let g = gravity_torques(&model, &mut data, &q).clone();
            let g_rnea = rnea(&model, &mut data, &q, &zero, &zero).clone();
            assert!((&g - &g_rnea).amax() < 1e-12);
            let m = crba(&model, &mut data, &q).clone();
            assert!((&m * &a + &h - &tau).amax() < 1e-10);
            let acc = forward_dynamics(&model, &mut data, &q, &v, &tau);
            assert!((acc - &a).amax() < 1e-8);
        }
    }
}

#[test]
fn kinetic_energy_from_the_mass_matrix_equals_the_sum_over_bodies() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for (model, _) in models() {
        let mut data = model.new_data();
        let q = random_q(&model, &mut rng);
        let v = random_v(model.nv(), &mut rng);
        let m = crba(&model, &mut data, &q).clone();
        let from_m = 0.5 * v.dot(&(&m * &v));
        forward_kinematics_velocity(&model, &mut data, &q, &v);
        let mut from_bodies = 0.0;
        for (i, link) in model.links().iter().enumerate() {
            let rot = data.body_placement(i).rotation;
            let (w, vo) = data.body_velocity(i);
            let vc = vo + w.cross(&(rot * link.com));
            let iw = rot.to_rotation_matrix().matrix()
                * link.inertia
                * rot.to_rotation_matrix().matrix().transpose();
            from_bodies += 0.5 * link.mass * vc.norm_squared() + 0.5 * w.dot(&(iw * w));
        }
        assert!(
            (from_m - from_bodies).abs() < 1e-12 * (1.0 + from_m),
            "{from_m} vs {from_bodies}"
        );
    }
}

#[test]
fn gravity_on_the_floating_base_is_the_weight_acting_at_the_com() {
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    for name in ["go2", "bolt"] {
        let model = load(name, BaseKind::Floating);
        let mut data = model.new_data();
        let q = random_q(&model, &mut rng);
        let com = center_of_mass(&model, &mut data, &q);
        let g = gravity_torques(&model, &mut data, &q).clone();
        let rot =
            UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[6], q[3], q[4], q[5]));
        let lift = Vector3::new(0.0, 0.0, model.total_mass() * GRAVITY);
        let base = Vector3::new(q[0], q[1], q[2]);
        let f = rot.inverse() * lift;
        let n = rot.inverse() * (com - base).cross(&lift);
        for k in 0..3 {
            assert!((g[k] - f[k]).abs() < 1e-10);
            assert!((g[3 + k] - n[k]).abs() < 1e-10);
        }
        // COM velocity equals the linear momentum rows of M v over the mass.
        let v = random_v(model.nv(), &mut rng);
        let vc = center_of_mass_velocity(&model, &mut data, &q, &v);
        let m = crba(&model, &mut data, &q).clone();
        let p_local = (&m * &v).rows(0, 3).into_owned();
        let p_world = rot * Vector3::new(p_local[0], p_local[1], p_local[2]);
        assert!((p_world / model.total_mass() - vc).norm() < 1e-12);
        let jcom = center_of_mass_jacobian(&model, &mut data, &q);
        assert!((&jcom * &v - vc).norm() < 1e-12);
    }
}

#[test]
fn integrate_and_difference_are_inverse_and_follow_se3() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let model = load("go2", BaseKind::Floating);
    for _ in 0..20 {
        let q = random_q(&model, &mut rng);
        let v = random_v(model.nv(), &mut rng);
        let q1 = integrate(&model, &q, &v);
        let quat_norm = (q1[3] * q1[3] + q1[4] * q1[4] + q1[5] * q1[5] + q1[6] * q1[6]).sqrt();
        assert!((quat_norm - 1.0).abs() < 1e-14);
        let back = difference(&model, &q, &q1);
        assert!((back - &v).amax() < 1e-10);
        assert!(difference(&model, &q, &q).amax() < 1e-14);
    }
    // A pure base-frame x velocity with a yaw rate traces a circular arc: exp on SE(3), not R3 x SO3.
    let mut v = DVector::zeros(model.nv());
    v[0] = 1.0;
    v[5] = std::f64::consts::PI;
    let q1 = integrate(&model, &model.neutral(), &v);
    assert!(
        (q1[0] - 0.0).abs() < 1e-12 && (q1[1] - 2.0 / std::f64::consts::PI).abs() < 1e-12,
        "{q1}"
    );
    let rot =
        UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q1[6], q1[3], q1[4], q1[5]));
    assert!(
        (rot.to_rotation_matrix().matrix()
            - Rotation3::from_euler_angles(0.0, 0.0, std::f64::consts::PI).matrix())
        .amax()
            < 1e-12
    );
}

#[test]
fn frame_jacobian_rows_linear_then_angular_in_world_axes() {
    // Go2 at neutral, base yawed by 90 degrees: a base-frame x velocity moves every frame along world y.
    let model = load("go2", BaseKind::Floating);
    let mut data = model.new_data();
    let mut q = model.neutral();
    let quat = UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_2);
    (q[3], q[4], q[5], q[6]) = (quat.i, quat.j, quat.k, quat.w);
    let id = model.frame_id("FL_foot").unwrap();
    let jac: DMatrix<f64> = frame_jacobian(&model, &mut data, &q, id).clone();
    assert!(
        (jac.column(0).into_owned() - DVector::from_vec(vec![0.0, 1.0, 0.0, 0.0, 0.0, 0.0])).amax()
            < 1e-12
    );
    // The calf joint (index 2, v index 8) turns about the world direction of the base y axis (= -x world).
    let calf = jac.column(8).into_owned();
    assert!((calf[3] + 1.0).abs() < 1e-12 && calf[4].abs() < 1e-12 && calf[5].abs() < 1e-12);
}

#[test]
fn model_and_description_are_shareable_across_threads() {
    fn assert_send_sync<T: Send + Sync>() {}
    assert_send_sync::<RobotModel>();
    assert_send_sync::<RobotData>();
    assert_send_sync::<gaitlab::robot::RobotDescription>();
}
