//! Bolt's DCM expert in the simulator: walking forward, the published plan, and running.

use std::path::Path;
use std::sync::Arc;

use gaitlab::expert::biped::{
    run_expert_episode, BipedDcmExpert, BipedExpertOptions, BipedGait, GaitCommand,
};
use gaitlab::robot::RobotDescription;
use gaitlab::sim::{Backend, Controller, SimOptions, Simulator, TerminationLimits};

fn bolt() -> Arc<RobotDescription> {
    Arc::new(RobotDescription::load(Path::new("robots/bolt")).expect("bolt description"))
}

#[test]
fn walking_at_0_3_survives_and_moves_forward_on_both_backends() {
    let desc = bolt();
    for backend in [Backend::Native, Backend::Rapier] {
        let sched = vec![GaitCommand {
            t: 0.0,
            gait: BipedGait::Walk,
            vx: 0.3,
            vy: 0.0,
        }];
        let sim = SimOptions {
            backend,
            ..SimOptions::default()
        };
        let out =
            run_expert_episode(&desc, &BipedExpertOptions::default(), &sim, sched, 3.0).unwrap();
        assert!(
            out.survived(),
            "{backend:?}: fell at {} s: {:?} {:?}",
            out.survived_s,
            out.termination,
            out.message
        );
        assert!(
            (out.mean_velocity[0] - 0.3).abs() < 0.15,
            "{backend:?}: mean vx {}",
            out.mean_velocity[0]
        );
        assert!(
            out.base_height[1] > 0.25,
            "{backend:?}: final base height {}",
            out.base_height[1]
        );
    }
}

/// Steps the expert by hand, checking the published plan and counting flight ticks.
fn drive(gait: BipedGait, vx: f64, seconds: f64) -> (f64, usize, usize) {
    let desc = bolt();
    let mut sim = Simulator::new(desc.clone(), SimOptions::default()).unwrap();
    sim.set_state(
        &desc.nominal_q(),
        &nalgebra::DVector::zeros(desc.model.nv()),
    )
    .unwrap();
    let sched = vec![GaitCommand {
        t: 0.0,
        gait,
        vx,
        vy: 0.0,
    }];
    let mut ex = BipedDcmExpert::new(&desc, BipedExpertOptions::default(), sched).unwrap();
    ex.reset(sim.state());
    let limits = TerminationLimits::from_description(&desc);
    let mut cmd = vec![0.0; 6];
    let mut flight_ticks = 0;
    let n = (seconds / 0.001) as usize;
    for k in 0..n {
        let s = sim.state().clone();
        ex.act(&s, &mut cmd).unwrap();
        let sw = ex.switches();
        assert_eq!(sw.len(), 2);
        for foot in sw {
            assert_eq!(foot.len(), 2, "two switches per foot");
            assert!(foot
                .iter()
                .all(|f| f.time_to_switch >= 0.0 && f.time_to_switch < 1.0));
            assert!(foot
                .windows(2)
                .all(|w| w[0].time_to_switch <= w[1].time_to_switch));
            // Touchdown targets lie below the base, lift-offs carry zeros.
            for f in foot {
                if f.in_contact_after {
                    assert!(f.target_base[2] < -0.15, "target {:?}", f.target_base);
                } else {
                    assert_eq!(f.target_base, [0.0; 3]);
                }
            }
        }
        assert!((0.0..1.0).contains(&ex.phase()));
        assert!(cmd.iter().all(|t| t.is_finite() && t.abs() <= 1000.0));
        sim.step(&cmd).unwrap();
        let st = sim.state();
        if k > 200 && !st.contact[0] && !st.contact[1] {
            flight_ticks += 1;
        }
        if limits.check(st).is_some() {
            return (st.t, ex.steps_taken(), flight_ticks);
        }
    }
    (seconds, ex.steps_taken(), flight_ticks)
}

#[test]
fn walking_publishes_a_consistent_plan_and_keeps_a_foot_down() {
    let (survived, steps, flight) = drive(BipedGait::Walk, 0.2, 2.0);
    assert!(survived >= 2.0, "fell at {survived}");
    assert!(steps >= 6, "{steps} steps in 2 s");
    assert!(flight < 100, "walking with {flight} ms airborne");
}

#[test]
fn running_in_place_survives_two_seconds_with_flight_phases() {
    let (survived, steps, flight) = drive(BipedGait::Run, 0.0, 2.0);
    assert!(survived >= 2.0, "fell at {survived}");
    assert!(steps >= 5, "{steps} steps in 2 s");
    eprintln!("running: {steps} steps, {flight} ms airborne");
    assert!(flight > 200, "only {flight} ms airborne in 2 s");
}

#[test]
fn walk_run_walk_switches_take_effect_and_survive() {
    let desc = bolt();
    let sched = vec![
        GaitCommand {
            t: 0.0,
            gait: BipedGait::Walk,
            vx: 0.2,
            vy: 0.0,
        },
        GaitCommand {
            t: 1.0,
            gait: BipedGait::Run,
            vx: 0.0,
            vy: 0.0,
        },
        GaitCommand {
            t: 2.0,
            gait: BipedGait::Walk,
            vx: 0.2,
            vy: 0.0,
        },
    ];
    let mut sim = Simulator::new(desc.clone(), SimOptions::default()).unwrap();
    sim.set_state(
        &desc.nominal_q(),
        &nalgebra::DVector::zeros(desc.model.nv()),
    )
    .unwrap();
    let mut ex = BipedDcmExpert::new(&desc, BipedExpertOptions::default(), sched).unwrap();
    ex.reset(sim.state());
    let limits = TerminationLimits::from_description(&desc);
    let mut cmd = vec![0.0; 6];
    let mut seen_run = false;
    for _ in 0..3000 {
        let s = sim.state().clone();
        ex.act(&s, &mut cmd).unwrap();
        if s.t > 1.0 && s.t < 2.0 && ex.gait() == BipedGait::Run {
            seen_run = true;
        }
        if s.t < 1.0 {
            assert_eq!(ex.gait(), BipedGait::Walk);
        }
        sim.step(&cmd).unwrap();
        assert!(
            limits.check(sim.state()).is_none(),
            "fell at {} in {:?}",
            sim.state().t,
            ex.gait()
        );
    }
    assert!(seen_run, "the run segment never started");
    assert_eq!(ex.gait(), BipedGait::Walk, "back to walking after 2 s");
}

#[test]
fn walking_backwards_on_a_diagonal_holds_heading_on_the_native_backend() {
    // The three polar directions (of 36, 0.5 m/s) that the native backend lost with the
    // walking yaw hold at kb 3, db 0.1: the trunk kept turning past 130° and rolled over
    // after 9 s. kb 5, db 0.15 holds the heading and reaches the command.
    let desc = bolt();
    let native = SimOptions {
        backend: gaitlab::sim::Backend::Native,
        ..SimOptions::default()
    };
    for deg in [130.0_f64, 140.0, 230.0] {
        let (s, c) = deg.to_radians().sin_cos();
        let command = [0.5 * c, 0.5 * s];
        let sched = vec![GaitCommand {
            t: 0.0,
            gait: BipedGait::Walk,
            vx: command[0],
            vy: command[1],
        }];
        let out = run_expert_episode(&desc, &BipedExpertOptions::default(), &native, sched, 10.0)
            .unwrap();
        assert!(
            out.survived(),
            "{deg}°: fell at {} s: {:?}",
            out.survived_s,
            out.termination
        );
        let error = ((out.mean_velocity[0] - command[0]).powi(2)
            + (out.mean_velocity[1] - command[1]).powi(2))
        .sqrt();
        assert!(
            error < 0.1,
            "{deg}°: mean velocity {:?} against {command:?}",
            out.mean_velocity
        );
    }
}
