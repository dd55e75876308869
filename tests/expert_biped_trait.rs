//! Bolt's DCM expert through the collection-facing `Expert` trait: built from an `[expert]`
//! section, steered by command and gait requests, and its published contact switches checked
//! against where and when the feet actually land.

use std::path::Path;
use std::sync::Arc;

use gaitlab::config::schema::{ExpertKind, ExpertSection};
use gaitlab::expert::build_expert;
use gaitlab::goal::FootSwitch;
use gaitlab::robot::RobotDescription;
use gaitlab::sim::{run_episode, EpisodeOptions, SimOptions, Simulator, TerminationLimits};
use nalgebra::{Isometry3, Translation3, Vector3};

fn bolt() -> Arc<RobotDescription> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/bolt");
    Arc::new(RobotDescription::load(&dir).expect("robots/bolt loads"))
}

fn section() -> ExpertSection {
    ExpertSection {
        kind: ExpertKind::BipedDcm,
        ..ExpertSection::default()
    }
}

fn sim(desc: &Arc<RobotDescription>) -> Simulator {
    let mut sim = Simulator::new(desc.clone(), SimOptions::default()).unwrap();
    sim.set_state(
        &desc.nominal_q(),
        &nalgebra::DVector::zeros(desc.model.nv()),
    )
    .unwrap();
    sim
}

#[test]
fn walking_through_the_trait_moves_forward_and_reports_stepper_stats() {
    let desc = bolt();
    let mut expert = build_expert(&desc, &section(), "walk", [0.4, 0.0, 0.0], 1).unwrap();
    let mut sim = sim(&desc);
    let opts = EpisodeOptions {
        seconds: 3.0,
        control_dt: desc.control_dt,
        limits: TerminationLimits::from_description(&desc),
        ..EpisodeOptions::default()
    };
    let out = run_episode(&mut sim, expert.as_mut(), &opts).unwrap();
    assert!(
        out.survived(),
        "fell: {:?} {:?}",
        out.termination,
        out.message
    );
    assert!(
        out.mean_velocity[0] > 0.25 && out.mean_velocity[0] < 0.55,
        "mean vx {}",
        out.mean_velocity[0]
    );
    assert!(
        out.mean_velocity[1].abs() < 0.1,
        "drift {:?}",
        out.mean_velocity
    );
    let stats = expert.stats();
    assert!(stats["stepper_solves"].as_u64().unwrap() > 2000, "{stats}");
    assert!(stats["steps"].as_u64().unwrap() >= 10, "{stats}");
    assert_eq!(expert.gait_phase(3.0).0, "walk");
    assert!(build_expert(&desc, &section(), "trot", [0.0; 3], 1).is_err());
}

#[test]
fn a_gait_request_at_any_time_takes_over_at_the_next_touchdown() {
    let desc = bolt();
    let mut expert = build_expert(&desc, &section(), "walk", [0.2, 0.0, 0.0], 1).unwrap();
    assert!(expert.request_gait(1.0, "hop").is_err());
    // Mid-step times on purpose: the switch waits for the next touchdown.
    expert.request_gait(1.013, "run").unwrap();
    expert.request_gait(2.537, "walk").unwrap();
    let mut sim = sim(&desc);
    expert.reset(sim.state());
    let limits = TerminationLimits::from_description(&desc);
    let mut cmd = vec![0.0; 6];
    let mut first_run = None;
    let mut back_to_walk = None;
    let mut last_phase = (String::new(), 0.0);
    for _ in 0..3500 {
        let s = sim.state().clone();
        expert.act(&s, &mut cmd).unwrap();
        let (gait, phase) = expert.gait_phase(s.t);
        assert!((0.0..1.0).contains(&phase), "phase {phase}");
        if gait == "run" && first_run.is_none() {
            first_run = Some(s.t);
        }
        if gait == "walk" && first_run.is_some() && back_to_walk.is_none() {
            back_to_walk = Some(s.t);
        }
        last_phase = (gait.to_string(), phase);
        sim.step(&cmd).unwrap();
        assert!(limits.check(sim.state()).is_none(), "fell at {}", s.t);
    }
    let run_at = first_run.expect("never ran");
    assert!(run_at > 1.013 && run_at < 1.013 + 0.3, "run from {run_at}");
    let walk_at = back_to_walk.expect("never walked again");
    assert!(
        walk_at > 2.537 && walk_at < 2.537 + 0.35,
        "walk from {walk_at}"
    );
    assert_eq!(last_phase.0, "walk");
}

/// Predicted touchdowns (from `goal_switches` ~50 ms ahead) against the measured ones.
fn touchdown_errors(gait: &str, vx: f64, seconds: f64) -> Vec<(f64, f64)> {
    let desc = bolt();
    let mut expert = build_expert(&desc, &section(), gait, [vx, 0.0, 0.0], 1).unwrap();
    let mut sim = sim(&desc);
    expert.reset(sim.state());
    let limits = TerminationLimits::from_description(&desc);
    let mut cmd = vec![0.0; 6];
    let mut goals: Vec<Vec<FootSwitch>> = Vec::new();
    let mut predicted: [Option<(f64, Vector3<f64>)>; 2] = [None, None];
    let mut airborne_since = [f64::NAN; 2];
    let mut errors = Vec::new();
    for _ in 0..(seconds / 0.001) as usize {
        let s = sim.state().clone();
        expert.act(&s, &mut cmd).unwrap();
        expert.goal_switches(&s, 1, &mut goals);
        assert_eq!(goals.len(), 2);
        let base =
            Isometry3::from_parts(Translation3::from(s.base_position()), s.base_orientation());
        for (pred, foot_goals) in predicted.iter_mut().zip(&goals) {
            let g = foot_goals[0];
            if g.in_contact_after && (0.045..0.055).contains(&g.time_to_switch) {
                let world = base.transform_point(&g.target_base.into()).coords;
                *pred = Some((s.t + g.time_to_switch, world));
            }
        }
        sim.step(&cmd).unwrap();
        let st = sim.state();
        assert!(limits.check(st).is_none(), "fell at {}", st.t);
        for (foot, since) in airborne_since.iter_mut().enumerate() {
            if !st.contact[foot] {
                if since.is_nan() {
                    *since = st.t;
                }
                continue;
            }
            let was_airborne = !since.is_nan() && st.t - *since > 0.04;
            *since = f64::NAN;
            if was_airborne && st.t > 0.5 {
                if let Some((t_pred, p_pred)) = predicted[foot].take() {
                    let dp = (st.foot_pos[foot] - p_pred).xy().norm();
                    errors.push(((st.t - t_pred).abs(), dp));
                }
            }
        }
    }
    errors
}

#[test]
fn published_touchdowns_match_where_and_when_the_feet_land_walking() {
    let errors = touchdown_errors("walk", 0.3, 3.0);
    assert!(
        errors.len() >= 8,
        "only {} touchdowns matched",
        errors.len()
    );
    for (dt, dp) in &errors {
        assert!(*dt < 0.03, "touchdown {dt:.3} s off the plan ({errors:?})");
        assert!(*dp < 0.03, "touchdown {dp:.3} m off the plan ({errors:?})");
    }
}

#[test]
fn published_touchdowns_match_where_and_when_the_feet_land_running() {
    let errors = touchdown_errors("run", 0.3, 3.0);
    assert!(
        errors.len() >= 6,
        "only {} touchdowns matched",
        errors.len()
    );
    let mean_dt = errors.iter().map(|e| e.0).sum::<f64>() / errors.len() as f64;
    let mean_dp = errors.iter().map(|e| e.1).sum::<f64>() / errors.len() as f64;
    eprintln!("running touchdowns: mean |dt| {mean_dt:.4} s, mean |dp| {mean_dp:.4} m");
    // A flight lands on contact, not on the clock: looser than walking.
    assert!(
        mean_dt < 0.04,
        "mean timing error {mean_dt:.3} s ({errors:?})"
    );
    assert!(
        mean_dp < 0.05,
        "mean position error {mean_dp:.3} m ({errors:?})"
    );
}
