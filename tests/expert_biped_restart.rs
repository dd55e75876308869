//! Algorithm 1 on Bolt: an expert restarted from a snapshot of the nominal rollout's state
//! continues that rollout tick for tick, mid-step and mid-flight, where a freshly reset
//! expert would not.

use std::path::Path;
use std::sync::Arc;

use gaitlab::config::schema::{ExpertKind, ExpertSection};
use gaitlab::expert::{build_expert, Expert, ExpertSnapshot};
use gaitlab::robot::RobotDescription;
use gaitlab::sim::{RobotState, SimOptions, Simulator};

fn bolt() -> Arc<RobotDescription> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/bolt");
    Arc::new(RobotDescription::load(&dir).expect("robots/bolt loads"))
}

fn expert(desc: &Arc<RobotDescription>, gait: &str) -> Box<dyn Expert> {
    let section = ExpertSection {
        kind: ExpertKind::BipedDcm,
        ..ExpertSection::default()
    };
    build_expert(desc, &section, gait, [0.5, 0.0, 0.0], 1).unwrap()
}

/// The nominal rollout: every tick's state and torques, with the expert's snapshot and the
/// perturbation contacts taken just before tick `at` acts (as the recorder takes them).
struct Nominal {
    states: Vec<RobotState>,
    torques: Vec<Vec<f64>>,
    snapshot: ExpertSnapshot,
    contacts: Vec<bool>,
}

fn nominal(desc: &Arc<RobotDescription>, gait: &str, ticks: usize, at: usize) -> Nominal {
    let mut e = expert(desc, gait);
    e.request_gait(0.9, if gait == "walk" { "run" } else { "walk" })
        .unwrap();
    let mut sim = Simulator::new(desc.clone(), SimOptions::default()).unwrap();
    sim.set_state(
        &desc.nominal_q(),
        &nalgebra::DVector::zeros(desc.model.nv()),
    )
    .unwrap();
    e.reset(sim.state());
    let mut out = Nominal {
        states: Vec::new(),
        torques: Vec::new(),
        snapshot: ExpertSnapshot::CycleStart,
        contacts: Vec::new(),
    };
    let mut tau = vec![0.0; desc.model.n_joints()];
    for k in 0..ticks {
        let state = sim.state().clone();
        if k == at {
            out.snapshot = e.snapshot();
            out.contacts = e.restart_contacts(&state);
        }
        e.act(&state, &mut tau).unwrap();
        out.states.push(state);
        out.torques.push(tau.clone());
        sim.step(&tau).unwrap();
    }
    out
}

/// Largest torque difference of `e` fed the nominal states from `at` on.
fn replay_gap(e: &mut dyn Expert, run: &Nominal, at: usize) -> f64 {
    let mut tau = vec![0.0; run.torques[0].len()];
    e.reset(&run.states[at]);
    let mut gap: f64 = 0.0;
    for (state, want) in run.states[at..].iter().zip(&run.torques[at..]) {
        e.act(state, &mut tau).unwrap();
        for (a, b) in tau.iter().zip(want) {
            gap = gap.max((a - b).abs());
        }
    }
    gap
}

#[test]
fn a_restart_from_an_unperturbed_snapshot_reproduces_the_nominal_torques() {
    let desc = bolt();
    // Walking: tick 1130 is mid-step, past a requested walk -> run switch at 0.9 s, so the
    // snapshot carries a non-default stance, step time, ramp, velocity integral and gait.
    // Running: tick 640 (with flights).
    for (gait, at) in [("walk", 1130), ("run", 640)] {
        let run = nominal(&desc, gait, at + 400, at);
        assert!(run.snapshot.restarts_anywhere(), "{gait}");
        assert_eq!(run.contacts.len(), 2);
        assert!(
            run.contacts.iter().filter(|c| **c).count() <= 1,
            "{gait}: one stance foot at most: {:?}",
            run.contacts
        );

        let mut restarted = expert(&desc, gait);
        restarted.restore(&run.snapshot).unwrap();
        let gap = replay_gap(restarted.as_mut(), &run, at);
        assert!(gap < 1e-6, "{gait}: restarted torques differ by {gap} N m");

        // Without the handover a fresh expert starts a new step on foot 0 from a zero ramp:
        // the comparison above is not trivially satisfied.
        let mut fresh = expert(&desc, gait);
        let gap = replay_gap(fresh.as_mut(), &run, at);
        assert!(gap > 1e-2, "{gait}: a fresh expert matched ({gap} N m)");
    }
}

#[test]
fn experts_refuse_snapshots_of_another_kind() {
    let desc = bolt();
    let mut e = expert(&desc, "walk");
    assert!(e.restore(&ExpertSnapshot::CycleStart).is_err());
}
