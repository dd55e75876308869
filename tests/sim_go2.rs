//! Go2 in the rapier simulator: standing, landing, agreement with our own model, exact torques.

use std::path::Path;
use std::sync::Arc;

use gaitlab::robot::{self, BaseKind, RobotDescription};
use gaitlab::sim::{
    run_episode, Actuation, Controller, EpisodeOptions, PdHoldController, RobotState, SimOptions,
    Simulator, TerminationLimits,
};
use nalgebra::DVector;
use rand::{Rng, SeedableRng};

fn go2() -> Arc<RobotDescription> {
    Arc::new(RobotDescription::load(Path::new("robots/go2")).expect("robots/go2 loads"))
}

fn stand_controller(desc: &RobotDescription) -> PdHoldController {
    PdHoldController::stand(desc)
}

#[test]
fn go2_stands_for_ten_seconds_without_drift_or_slip() {
    let desc = go2();
    let mut sim = Simulator::new(desc.clone(), SimOptions::default()).unwrap();
    let mut ctrl = stand_controller(&desc);
    let opts = EpisodeOptions {
        seconds: 10.0,
        limits: TerminationLimits::from_description(&desc),
        grace_s: 1.0,
        ..Default::default()
    };
    let out = run_episode(&mut sim, &mut ctrl, &opts).unwrap();
    assert!(
        out.survived(),
        "fell: {:?} at {} s",
        out.termination,
        out.survived_s
    );
    assert!(
        out.base_height_drift <= 0.005,
        "height drift {} m",
        out.base_height_drift
    );
    assert!(
        out.max_foot_slip <= 0.005,
        "foot slip {} m",
        out.max_foot_slip
    );
    let s = sim.state();
    assert!(
        s.contact.iter().all(|c| *c),
        "all four feet in contact: {:?}",
        s.contact
    );
    let total: f64 = s.contact_force.iter().sum();
    let weight = desc.model.total_mass() * 9.81;
    assert!(
        (total - weight).abs() < 0.05 * weight,
        "contact forces {total} N vs weight {weight} N"
    );
}

#[test]
fn go2_dropped_from_ten_centimetres_lands_and_settles() {
    let desc = go2();
    let mut sim = Simulator::new(desc.clone(), SimOptions::default()).unwrap();
    let mut q = desc.nominal_q();
    q[2] += 0.10;
    sim.set_state(&q, &DVector::zeros(desc.model.nv())).unwrap();
    let mut ctrl = stand_controller(&desc);
    let opts = EpisodeOptions {
        seconds: 3.0,
        limits: TerminationLimits::from_description(&desc),
        grace_s: 1.5,
        ..Default::default()
    };
    let out = run_episode(&mut sim, &mut ctrl, &opts).unwrap();
    assert!(out.survived(), "fell: {:?}", out.termination);
    let s = sim.state();
    assert!(s.v.norm() < 0.05, "settled: |v| = {}", s.v.norm());
    assert!(s.contact.iter().all(|c| *c));
    assert!(
        (s.q[2] - desc.nominal_q()[2]).abs() < 0.05,
        "base height {}",
        s.q[2]
    );
}

#[test]
fn set_state_round_trips_through_rapier() {
    let desc = go2();
    let mut sim = Simulator::new(desc.clone(), SimOptions::default()).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let mut q = desc.nominal_q();
    q[0] = 0.3;
    q[2] = 0.5;
    let rot = nalgebra::UnitQuaternion::from_euler_angles(0.1, -0.2, 0.7);
    let c = rot.quaternion();
    q[3] = c.i;
    q[4] = c.j;
    q[5] = c.k;
    q[6] = c.w;
    for j in 7..19 {
        q[j] += rng.gen_range(-0.3..0.3);
    }
    let v = DVector::from_fn(18, |_, _| rng.gen_range(-1.0..1.0));
    sim.set_state(&q, &v).unwrap();
    let s = sim.state();
    assert!((&s.q - &q).amax() < 1e-5, "q: {} vs {}", s.q, q);
    assert!((&s.v - &v).amax() < 1e-5, "v: {} vs {}", s.v, v);
}

/// Random torques on top of a stand; our FK of the simulated q must put the feet where rapier's
/// link poses are.
#[test]
fn our_forward_kinematics_matches_rapier_after_random_torques() {
    struct Noisy {
        inner: PdHoldController,
        rng: rand_chacha::ChaCha8Rng,
    }
    impl Controller for Noisy {
        fn act(&mut self, s: &RobotState, cmd: &mut [f64]) -> Result<(), String> {
            self.inner.act(s, cmd)?;
            for c in cmd.iter_mut() {
                *c += self.rng.gen_range(-6.0..6.0);
            }
            Ok(())
        }
    }
    let desc = go2();
    let mut sim = Simulator::new(desc.clone(), SimOptions::default()).unwrap();
    let mut ctrl = Noisy {
        inner: stand_controller(&desc),
        rng: rand_chacha::ChaCha8Rng::seed_from_u64(7),
    };
    let opts = EpisodeOptions {
        seconds: 1.0,
        limits: TerminationLimits::from_description(&desc),
        ..Default::default()
    };
    let out = run_episode(&mut sim, &mut ctrl, &opts).unwrap();
    assert!(out.survived(), "{:?}", out.termination);
    let s = sim.state();
    let mut data = desc.model.new_data();
    robot::forward_kinematics(&desc.model, &mut data, &s.q);
    for (i, f) in desc.foot_frames.iter().enumerate() {
        let ours = data.frame_position(*f);
        let err = (ours - s.foot_pos[i]).norm();
        assert!(
            err <= 1e-3,
            "foot {i}: model {ours} vs rapier {} ({err} m)",
            s.foot_pos[i]
        );
    }
}

/// Known torques on a fixed-base Go2 from rest: the accelerations rapier produces must be our
/// model's forward dynamics (torques are exact link-torque pairs, not motors).
#[test]
fn explicit_joint_torques_are_exact_on_a_fixed_base() {
    let desc = Arc::new(
        RobotDescription::load_with_base(Path::new("robots/go2"), BaseKind::Fixed).unwrap(),
    );
    let opts = SimOptions {
        dt: 1e-4,
        ground: false,
        ..Default::default()
    };
    let mut sim = Simulator::new(desc.clone(), opts).unwrap();
    let mut q = DVector::from_vec(desc.nominal_joints.clone());
    q[1] = 0.3; // lift the legs off the ground plane (base fixed at the origin)
    q[4] = -0.4;
    q[7] = 1.2;
    q[10] = 0.5;
    let n = desc.model.n_joints();
    sim.set_state(&q, &DVector::zeros(n)).unwrap();
    // Lift the fixed base well above the ground so no foot touches it.
    let tau = DVector::from_fn(n, |i, _| [1.5, -2.0, 0.8][i % 3] * (1.0 + i as f64 / 10.0));
    let mut data = desc.model.new_data();
    let a_model = robot::forward_dynamics(&desc.model, &mut data, &q, &DVector::zeros(n), &tau);
    sim.step(tau.as_slice()).unwrap();
    let a_sim = &sim.state().v / 1e-4;
    let err = (&a_sim - &a_model).amax();
    let scale = a_model.amax();
    assert!(
        err <= 0.02 * scale,
        "accelerations: sim {a_sim} vs model {a_model}"
    );
    let _ = Actuation::Torque;
}

/// A bounded torque must not drive a joint through its hard stop: a calf pushed open at 10 N·m
/// for 0.3 s (fixed base, legs in the air) stops at its URDF bound; without the stops it spins
/// on (the "blow-up" a policy's finite action produced in flight, issue 16).
#[test]
fn joints_stop_at_their_urdf_range() {
    let desc = Arc::new(
        RobotDescription::load_with_base(Path::new("robots/go2"), BaseKind::Fixed).unwrap(),
    );
    let n = desc.model.n_joints();
    let calf = 2; // FL_calf_joint
    let upper = desc.model.joint_limits()[calf].upper;
    let run = |joint_limits: bool| -> (f64, f64) {
        let opts = SimOptions {
            ground: false,
            joint_limits,
            ..Default::default()
        };
        let mut sim = Simulator::new(desc.clone(), opts).unwrap();
        let q = DVector::from_vec(desc.nominal_joints.clone());
        sim.set_state(&q, &DVector::zeros(n)).unwrap();
        let mut tau = vec![0.0; n];
        tau[calf] = 10.0;
        let mut q_max = f64::NEG_INFINITY;
        for _ in 0..300 {
            sim.step(&tau).unwrap();
            q_max = q_max.max(sim.state().joint_positions()[calf]);
        }
        (q_max, sim.state().joint_positions()[calf])
    };
    let (stopped_max, stopped_end) = run(true);
    assert!(
        stopped_max < upper + 0.05 && (stopped_end - upper).abs() < 0.05,
        "with stops: max {stopped_max}, end {stopped_end}, bound {upper}"
    );
    let (free_max, _) = run(false);
    assert!(
        free_max > upper + 1.0,
        "without stops the calf passes {upper}: {free_max}"
    );
}
