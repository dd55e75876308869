//! Bolt in the rapier simulator: fixed-base joint tracking and a clean fall.

use std::path::Path;
use std::sync::Arc;

use gaitlab::robot::{BaseKind, RobotDescription};
use gaitlab::sim::{
    run_episode, EpisodeOptions, PdHoldController, PdTrajectoryController, SimOptions, Simulator,
    TerminationLimits,
};

#[test]
fn bolt_fixed_base_tracks_a_joint_trajectory() {
    let desc = Arc::new(
        RobotDescription::load_with_base(Path::new("robots/bolt"), BaseKind::Fixed).unwrap(),
    );
    let nominal = desc.nominal_joints.clone();
    let mut sim = Simulator::new(
        desc.clone(),
        SimOptions {
            ground: false,
            ..Default::default()
        },
    )
    .unwrap();
    let target = move |t: f64, out: &mut [f64]| {
        for (i, o) in out.iter_mut().enumerate() {
            *o = nominal[i] + 0.3 * (2.0 * std::f64::consts::PI * 1.0 * t + i as f64).sin();
        }
    };
    let target_copy = target.clone();
    let mut ctrl = PdTrajectoryController::new(target, desc.kp.clone(), desc.kd.clone());
    let opts = EpisodeOptions {
        seconds: 2.0,
        record_every: 1,
        ..Default::default()
    };
    let out = run_episode(&mut sim, &mut ctrl, &opts).unwrap();
    assert!(out.survived(), "{:?}", out.termination);
    // After the first half second the tracking error stays small.
    let mut worst: f64 = 0.0;
    let mut buf = vec![0.0; 6];
    for s in out.trace.iter().filter(|s| s.t > 0.5) {
        target_copy(s.t, &mut buf);
        for (q, target) in s.q.iter().zip(&buf) {
            worst = worst.max((q - target).abs());
        }
    }
    assert!(worst < 0.1, "worst tracking error {worst} rad");
}

#[test]
fn bolt_dropped_with_a_pd_hold_falls_cleanly_with_a_reason() {
    let desc = Arc::new(RobotDescription::load(Path::new("robots/bolt")).unwrap());
    let mut sim = Simulator::new(desc.clone(), SimOptions::default()).unwrap();
    let mut q = desc.nominal_q();
    q[2] += 0.05;
    sim.set_state(&q, &nalgebra::DVector::zeros(desc.model.nv()))
        .unwrap();
    let mut ctrl = PdHoldController::new(
        desc.nominal_joints.clone(),
        desc.kp.clone(),
        desc.kd.clone(),
    );
    let opts = EpisodeOptions {
        seconds: 10.0,
        limits: TerminationLimits::from_description(&desc),
        ..Default::default()
    };
    let out = run_episode(&mut sim, &mut ctrl, &opts).unwrap();
    // Point feet cannot stand still: a PD hold tips over, and the episode says why.
    assert!(
        !out.survived(),
        "a point-footed biped cannot balance on a PD hold"
    );
    assert!(out.survived_s > 0.05 && out.survived_s < 10.0);
    assert!(sim.state().is_finite(), "no NaN after the fall");
    let reason = out.termination.unwrap();
    assert!(
        matches!(reason.as_str(), "pitch" | "roll" | "base_too_low"),
        "reason {reason}"
    );
}
