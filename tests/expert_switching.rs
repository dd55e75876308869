//! trot → jump → trot switching regression: two of the seeded issue-4 trials that rolled over
//! about 0.5–0.8 s after the switch to jump (seeds 12 and 25 of `cargo bench --bench mpc --
//! switch`), shortened so the return to trot comes 1.3–1.6 s after the first jump stance; on
//! both physics backends.

use std::path::Path;
use std::sync::Arc;

use gaitlab::expert::quadruped::grid::run_expert_episode;
use gaitlab::expert::quadruped::switch_trials::SwitchTrial;
use gaitlab::expert::quadruped::ExpertConfig;
use gaitlab::robot::RobotDescription;
use gaitlab::sim::{Backend, SimOptions};

fn go2() -> Arc<RobotDescription> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/go2");
    Arc::new(RobotDescription::load(&dir).expect("robots/go2 loads"))
}

fn check(seed: u64, jump_s: f64, seconds: f64) {
    let desc = go2();
    let cfg = ExpertConfig::for_robot(&desc).unwrap();
    let mut trial = SwitchTrial::draw(seed);
    trial.t2 = trial.t1 + jump_s;
    let ep = trial.episode(seconds);
    for backend in Backend::ALL {
        let sim = SimOptions {
            backend,
            ..SimOptions::default()
        };
        let r = run_expert_episode(&desc, &cfg, &sim, &ep).unwrap();
        assert!(r.survived, "{backend:?}, trial {trial:?}: {r:?}");
        // tracks the command through both switches
        let (ex, ey) = (
            r.mean_velocity[0] - trial.cmd.vx,
            r.mean_velocity[1] - trial.cmd.vy,
        );
        assert!(
            ex.abs() < 0.1 && ey.abs() < 0.1,
            "{backend:?}, trial {trial:?}: {r:?}"
        );
        assert_eq!(r.mpc.failures, 0, "{backend:?}: {r:?}");
    }
}

#[test]
fn switch_to_jump_right_after_four_foot_support_survives() {
    // seed 12: t1 = 1.50 s, vx 0.31, vy −0.15 (rolled over at 2.05 s before the fix)
    check(12, 1.6, 4.0);
}

#[test]
fn switch_to_jump_with_lateral_speed_survives() {
    // seed 25: t1 = 2.02 s, vx 0.16, vy −0.17 (rolled over at 2.79 s before the fix)
    check(25, 1.3, 4.5);
}
