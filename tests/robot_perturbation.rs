//! Contact-consistent perturbations: stance feet stay put to first order, swing feet move,
//! feet never end below the ground, and draws are reproducible from a seed.

use std::path::PathBuf;

use gaitlab::robot::{
    forward_kinematics, frame_jacobian, integrate, ContactPerturbation, GroupValues,
    PerturbationError, PerturbationOptions, RobotDescription, VelocityRows,
};
use nalgebra::{DVector, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn desc(name: &str) -> RobotDescription {
    RobotDescription::load(
        &PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("robots")
            .join(name),
    )
    .unwrap()
}

/// Larger than the upstream init noise so that swing motion is clearly visible.
fn sigma() -> GroupValues {
    GroupValues {
        base_position: 0.02,
        base_orientation: 0.05,
        joint_position: 0.1,
        base_linear_velocity: 0.2,
        base_angular_velocity: 0.2,
        joint_velocity: 0.2,
    }
}

fn feet_positions(d: &RobotDescription, q: &DVector<f64>) -> Vec<Vector3<f64>> {
    let mut data = d.model.new_data();
    forward_kinematics(&d.model, &mut data, q);
    d.foot_frames
        .iter()
        .map(|&f| data.frame_position(f))
        .collect()
}

fn moving_state(d: &RobotDescription) -> (DVector<f64>, DVector<f64>) {
    let q = d.q0.clone();
    let v = DVector::from_fn(d.model.nv(), |i, _| 0.3 * ((i as f64) * 0.7).sin());
    (q, v)
}

#[test]
fn stance_feet_hold_to_first_order_and_swing_feet_move() {
    for (name, contact) in [
        ("go2", vec![true, true, true, false]),
        ("go2", vec![true, false, false, true]),
        ("bolt", vec![true, false]),
    ] {
        let d = desc(name);
        let options = PerturbationOptions {
            sigma: sigma(),
            ..Default::default()
        };
        let mut sampler = ContactPerturbation::new(&d, options);
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let (q, v) = moving_state(&d);
        let before = feet_positions(&d, &q);
        let mut swing_moved = 0.0f64;
        for _ in 0..10 {
            let p = sampler.sample(&q, &v, &contact, &mut rng).unwrap();
            let mut data = d.model.new_data();
            for (k, &f) in d.foot_frames.iter().enumerate() {
                let j = frame_jacobian(&d.model, &mut data, &q, f)
                    .rows(0, 3)
                    .into_owned();
                let first_order = &j * &p.dq;
                if contact[k] {
                    assert!(
                        first_order.norm() < 1e-9,
                        "{name}: J_c δq_c = {}",
                        first_order.norm()
                    );
                }
            }
            // A small scaled step (|s δq_c| = 1e-3) moves stance feet by O(s^2) only.
            let s = 1e-3 / p.dq.norm();
            let q_small = integrate(&d.model, &q, &(&p.dq * s));
            let after_small = feet_positions(&d, &q_small);
            for (k, (a, b)) in after_small.iter().zip(&before).enumerate() {
                if contact[k] {
                    assert!(
                        (a - b).norm() <= 1e-6,
                        "{name}: stance foot {k} moved {:e} m",
                        (a - b).norm()
                    );
                }
            }
            let after = feet_positions(&d, &p.q);
            for (k, (a, b)) in after.iter().zip(&before).enumerate() {
                if !contact[k] {
                    swing_moved = swing_moved.max((a - b).norm());
                }
                assert!(
                    a.z >= d.foot_radius - sampler.options().ground_tolerance,
                    "{name}: foot {k} below ground"
                );
            }
        }
        assert!(
            swing_moved > 5e-3,
            "{name}: swing feet moved only {swing_moved} m"
        );
    }
}

#[test]
fn stance_foot_displacement_is_second_order_in_the_perturbation_size() {
    let d = desc("go2");
    let contact = [true, true, true, true];
    let (q, v) = moving_state(&d);
    let before = feet_positions(&d, &q);
    let mut displacement = Vec::new();
    for k in [1.0, 0.1] {
        let options = PerturbationOptions {
            sigma: sigma().scaled(k),
            ground_tolerance: 1.0,
            ..Default::default()
        };
        let mut sampler = ContactPerturbation::new(&d, options);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let p = sampler.sample(&q, &v, &contact, &mut rng).unwrap();
        let after = feet_positions(&d, &p.q);
        displacement.push(
            after
                .iter()
                .zip(&before)
                .map(|(a, b)| (a - b).norm())
                .fold(0.0, f64::max),
        );
    }
    // Same draws scaled by 0.1: a first-order error would shrink 10x, a second-order one 100x.
    let ratio = displacement[1] / displacement[0];
    assert!(
        displacement[0] > 0.0 && ratio < 0.02,
        "displacements {displacement:?}"
    );
    assert!(displacement[1] < 1e-4, "{displacement:?}");
}

#[test]
fn linearized_velocity_rows_keep_stance_foot_velocity_to_first_order() {
    let d = desc("go2");
    let contact = [true, false, true, true];
    let (q, v) = moving_state(&d);
    let mut data = d.model.new_data();
    let foot_vel =
        |data: &mut gaitlab::robot::RobotData, q: &DVector<f64>, v: &DVector<f64>, k: usize| {
            frame_jacobian(&d.model, data, q, d.foot_frames[k])
                .rows(0, 3)
                .into_owned()
                * v
        };
    let mut change = Vec::new();
    for k in [1.0, 0.1] {
        let options = PerturbationOptions {
            sigma: sigma().scaled(k),
            ground_tolerance: 1.0,
            velocity_rows: VelocityRows::Linearized,
            ..Default::default()
        };
        let mut sampler = ContactPerturbation::new(&d, options);
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let p = sampler.sample(&q, &v, &contact, &mut rng).unwrap();
        let mut worst = 0.0f64;
        for (foot, &c) in contact.iter().enumerate() {
            if c {
                let diff =
                    foot_vel(&mut data, &p.q, &p.v, foot) - foot_vel(&mut data, &q, &v, foot);
                worst = worst.max(diff.norm());
            }
        }
        change.push(worst);
    }
    assert!(
        change[0] > 0.0 && change[1] / change[0] < 0.02,
        "stance foot velocity changes {change:?}"
    );
}

#[test]
fn no_contact_means_no_projection_and_the_paper_rows_are_in_a_c() {
    let d = desc("go2");
    let (q, v) = moving_state(&d);
    let mut sampler = ContactPerturbation::new(
        &d,
        PerturbationOptions {
            sigma: sigma(),
            ..Default::default()
        },
    );
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let (dq, dv) = sampler.draw(&mut rng);
    let (pq, pv) = sampler.project(&q, &v, &[false; 4], &dq, &dv).unwrap();
    assert_eq!((pq, pv), (dq.clone(), dv.clone()));
    // With contacts, A_c [δq_c; δv_c] = 0 and projecting twice changes nothing.
    let contact = [true, true, false, true];
    let a = sampler.constraint_matrix(&q, &v, &contact).unwrap();
    assert_eq!((a.nrows(), a.ncols()), (18, 36));
    let (pq, pv) = sampler.project(&q, &v, &contact, &dq, &dv).unwrap();
    let mut x = DVector::zeros(36);
    x.rows_mut(0, 18).copy_from(&pq);
    x.rows_mut(18, 18).copy_from(&pv);
    assert!((&a * &x).norm() < 1e-9 * a.norm() * x.norm());
    let (qq, vv) = sampler.project(&q, &v, &contact, &pq, &pv).unwrap();
    assert!((qq - &pq).norm() < 1e-12 && (vv - &pv).norm() < 1e-12);
    // Upper-right block is zero, lower-right equals upper-left (J_c).
    assert!(a.view((0, 18), (9, 18)).amax() == 0.0);
    assert!((a.view((9, 18), (9, 18)) - a.view((0, 0), (9, 18))).amax() == 0.0);
}

#[test]
fn samples_are_reproducible_and_bad_requests_are_errors() {
    let d = desc("bolt");
    let (q, v) = moving_state(&d);
    let options = PerturbationOptions {
        sigma: sigma(),
        ..Default::default()
    };
    let mut sampler = ContactPerturbation::new(&d, options);
    let a = sampler
        .sample(&q, &v, &[true, false], &mut ChaCha8Rng::seed_from_u64(42))
        .unwrap();
    let b = sampler
        .sample(&q, &v, &[true, false], &mut ChaCha8Rng::seed_from_u64(42))
        .unwrap();
    assert_eq!(a, b);
    assert!(matches!(
        sampler.sample(&q, &v, &[true], &mut ChaCha8Rng::seed_from_u64(1)),
        Err(PerturbationError::ContactMask {
            expected: 2,
            got: 1
        })
    ));
    assert!(matches!(
        sampler.sample(
            &DVector::zeros(3),
            &v,
            &[true, true],
            &mut ChaCha8Rng::seed_from_u64(1)
        ),
        Err(PerturbationError::StateSize { .. })
    ));
    // Base pushed 5 cm into the ground with both feet in contact: every draw keeps the feet there.
    let mut sunk = q.clone();
    sunk[2] -= 0.05;
    let mut strict = ContactPerturbation::new(
        &d,
        PerturbationOptions {
            sigma: sigma(),
            max_attempts: 5,
            ..Default::default()
        },
    );
    assert!(matches!(
        strict.sample(&sunk, &v, &[true, true], &mut ChaCha8Rng::seed_from_u64(1)),
        Err(PerturbationError::Rejected { attempts: 5, .. })
    ));
}

#[test]
fn large_perturbations_are_redrawn_until_no_foot_is_below_ground() {
    let d = desc("go2");
    let q = d.q0.clone();
    let v = DVector::zeros(d.model.nv());
    let big = GroupValues {
        joint_position: 0.4,
        base_position: 0.05,
        base_orientation: 0.2,
        ..sigma()
    };
    let mut sampler = ContactPerturbation::new(
        &d,
        PerturbationOptions {
            sigma: big,
            max_attempts: 1000,
            ..Default::default()
        },
    );
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut redraws = 0;
    for _ in 0..20 {
        let p = sampler
            .sample(&q, &v, &[false, true, true, false], &mut rng)
            .unwrap();
        redraws += p.attempts - 1;
        assert!(sampler.lowest_foot_clearance(&p.q) >= -sampler.options().ground_tolerance);
    }
    assert!(redraws > 0, "expected some draws to be rejected");
}
