//! Bolt's expert switching walk ↔ run at the fast end of Table II's range, and running fast on
//! the native backend: episodes of `biped_in_distribution`'s switching grid that the expert lost
//! with a weak running yaw hold, without a walking yaw hold or with a tightly bounded velocity
//! bias, and fast running tracking its command (issue 13, item 6).

use std::path::Path;
use std::sync::Arc;

use gaitlab::expert::biped::{BipedDcmExpert, BipedExpertOptions, BipedGait, GaitCommand};
use gaitlab::expert::Expert;
use gaitlab::robot::RobotDescription;
use gaitlab::sim::{
    run_episode, Backend, EpisodeOptions, EpisodeOutcome, SimOptions, Simulator, TerminationLimits,
};

fn bolt() -> Arc<RobotDescription> {
    Arc::new(RobotDescription::load(Path::new("robots/bolt")).expect("bolt description"))
}

/// One 10 s episode as the eval stage runs it: start in `gait` at `vx`, gait requests at the
/// given times (each takes over at the next touchdown).
fn episode(gait: BipedGait, vx: f64, switches: &[(f64, &str)], backend: Backend) -> EpisodeOutcome {
    let desc = bolt();
    let options = BipedExpertOptions {
        horizon: 2,
        ..BipedExpertOptions::default()
    };
    let first = GaitCommand {
        t: 0.0,
        gait,
        vx,
        vy: 0.0,
    };
    let mut expert = BipedDcmExpert::new(&desc, options, vec![first]).expect("expert");
    expert.set_command(vx, 0.0, 0.0);
    for (t, g) in switches {
        Expert::request_gait(&mut expert, *t, g).expect("walk and run are Bolt gaits");
    }
    let mut sim = Simulator::new(
        desc.clone(),
        SimOptions {
            backend,
            ..SimOptions::default()
        },
    )
    .expect("simulator");
    let opts = EpisodeOptions {
        seconds: 10.0,
        control_dt: desc.control_dt,
        limits: TerminationLimits::from_description(&desc),
        ..EpisodeOptions::default()
    };
    run_episode(&mut sim, &mut expert, &opts).expect("episode")
}

fn assert_survives(what: &str, out: &EpisodeOutcome) {
    assert!(
        out.survived(),
        "{what}: fell at {:.2} s ({:?})",
        out.survived_s,
        out.termination
    );
}

/// A starting gait, the commanded vx, and four (time, gait) switch requests.
type SwitchCase = (BipedGait, f64, [(f64, &'static str); 4]);

#[test]
fn fast_walk_run_switches_survive_ten_seconds() {
    // Episodes of the switching grid that fell (roll or pitch, 1.3-5 s after a switch) with
    // the earlier gains: the first three with a weak yaw hold, the last two with the velocity
    // bias bounded at 0.2 m/s. (The grid's walk at -0.867, which the yaw hold saved, falls
    // again at 9.81 s with the larger bias: 93 of the 100 survive against 92.)
    let cases: [SwitchCase; 5] = [
        (
            BipedGait::Walk,
            0.911,
            [(1.58, "run"), (5.52, "walk"), (6.30, "run"), (8.78, "walk")],
        ),
        (
            BipedGait::Run,
            -0.778,
            [(2.65, "walk"), (2.87, "run"), (4.64, "walk"), (6.84, "run")],
        ),
        (
            BipedGait::Run,
            1.0,
            [(1.44, "walk"), (2.07, "run"), (6.09, "walk"), (7.32, "run")],
        ),
        (
            BipedGait::Walk,
            1.178,
            [(3.73, "run"), (3.86, "walk"), (4.49, "run"), (6.96, "walk")],
        ),
        (
            BipedGait::Run,
            -0.956,
            [(1.90, "walk"), (4.62, "run"), (8.15, "walk"), (9.00, "run")],
        ),
    ];
    for (gait, vx, switches) in cases {
        let out = episode(gait, vx, &switches, Backend::Rapier);
        assert_survives(&format!("{gait:?} at {vx} with {switches:?}"), &out);
        assert!(
            out.mean_velocity[0] * vx > 0.0 && out.mean_velocity[0].abs() > 0.4,
            "{gait:?} at {vx}: mean vx {:.2}",
            out.mean_velocity[0]
        );
    }
}

#[test]
fn the_walking_yaw_hold_keeps_fast_switching_walks_on_heading() {
    // The seven episodes of the switching grid (100 at 54b9df7's keys) that the expert lost
    // without a walking yaw hold: the trunk yawed up to 90° in a fast walk, the walk turned
    // into a side-step (mean vy 0.13 at -0.733) and the next switch to running fell by roll.
    let cases: [SwitchCase; 7] = [
        (
            BipedGait::Walk,
            -1.0,
            [
                (1.6430696714382558, "run"),
                (2.754596643870401, "walk"),
                (4.2198853093187845, "run"),
                (5.772481447478839, "walk"),
            ],
        ),
        (
            BipedGait::Walk,
            -0.8666668,
            [
                (1.4817665825793043, "run"),
                (3.047840736079662, "walk"),
                (3.4300920107109434, "run"),
                (8.607513045726662, "walk"),
            ],
        ),
        (
            BipedGait::Walk,
            -0.7333336,
            [
                (3.6104139872255265, "run"),
                (4.778875108290227, "walk"),
                (5.9922810002151055, "run"),
                (8.778897291641798, "walk"),
            ],
        ),
        (
            BipedGait::Run,
            -1.0,
            [
                (1.4385106890258026, "walk"),
                (1.948120094803178, "run"),
                (5.135793094905038, "walk"),
                (7.735315355226512, "run"),
            ],
        ),
        (
            BipedGait::Run,
            -0.4666672,
            [
                (2.6771769566562904, "walk"),
                (3.502997120953821, "run"),
                (4.209447836176735, "walk"),
                (8.40225965317124, "run"),
            ],
        ),
        (
            BipedGait::Run,
            1.0888868,
            [
                (1.3279268809986773, "walk"),
                (2.545918792091639, "run"),
                (5.221006138173937, "walk"),
                (8.874406580200496, "run"),
            ],
        ),
        (
            BipedGait::Run,
            1.1777756,
            [
                (3.2807135879045726, "walk"),
                (4.00709981789797, "run"),
                (6.013846290074604, "walk"),
                (7.1886795474277685, "run"),
            ],
        ),
    ];
    for (gait, vx, switches) in cases {
        let out = episode(gait, vx, &switches, Backend::Rapier);
        assert_survives(&format!("{gait:?} at {vx} with {switches:?}"), &out);
        assert!(
            out.mean_velocity[1].abs() < 0.1,
            "{gait:?} at {vx}: drifted sideways {:.3} (the trunk turned)",
            out.mean_velocity[1]
        );
    }
}

#[test]
fn running_at_the_top_of_the_range_survives_on_the_native_backend() {
    // With a 0.3 m/s bias the stepper was driven at 1.5 m/s and rolled over at 2.3 s.
    let out = episode(BipedGait::Run, 1.2, &[], Backend::Native);
    assert_survives("run at 1.2 on native", &out);
    assert!(
        out.mean_velocity[0] > 0.6,
        "mean vx {:.2}",
        out.mean_velocity[0]
    );
}

#[test]
fn running_at_both_ends_of_the_range_reaches_the_command() {
    // With the velocity bias bounded at 0.2 m/s and ±0.2 m step-length bounds the run reached
    // a mean of 0.75 m/s at 1.2 and -0.66 at -1.0 (the ramp from rest costs about 0.07).
    for (vx, reached) in [(1.2, 1.0), (-1.0, -0.85)] {
        let out = episode(BipedGait::Run, vx, &[], Backend::Rapier);
        assert_survives(&format!("run at {vx}"), &out);
        let mean = out.mean_velocity[0];
        assert!(mean / vx >= reached / vx, "run at {vx}: mean vx {mean:.3}");
        assert!(
            out.mean_velocity[1].abs() < 0.1,
            "run at {vx}: drifted sideways {:.3}",
            out.mean_velocity[1]
        );
    }
}
