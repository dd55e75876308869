//! Closed-loop Go2 expert episodes in the simulator: stand, trot forward, jump, switch, pushes,
//! on both physics backends (the Go2 experiments run on native), and a CI-sized velocity grid.

use std::path::Path;
use std::sync::Arc;

use gaitlab::expert::quadruped::foothold::VelocityCommand;
use gaitlab::expert::quadruped::grid::{run_expert_episode, ExpertEpisode, ExpertEpisodeResult};
use gaitlab::expert::quadruped::ExpertConfig;
use gaitlab::gait::Gait;
use gaitlab::robot::RobotDescription;
use gaitlab::sim::{Backend, SimOptions};

fn go2() -> Arc<RobotDescription> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/go2");
    Arc::new(RobotDescription::load(&dir).expect("robots/go2 loads"))
}

fn on(backend: Backend) -> SimOptions {
    SimOptions {
        backend,
        ..SimOptions::default()
    }
}

fn episode(
    backend: Backend,
    gait: Gait,
    vx: f64,
    vy: f64,
    seconds: f64,
    switches: Vec<(f64, Gait)>,
) -> ExpertEpisodeResult {
    let desc = go2();
    let cfg = ExpertConfig::for_robot(&desc).unwrap();
    let ep = ExpertEpisode {
        gait,
        cmd: VelocityCommand {
            vx,
            vy,
            yaw_rate: 0.0,
        },
        seconds,
        switches,
        pushes: Vec::new(),
    };
    run_expert_episode(&desc, &cfg, &on(backend), &ep).unwrap()
}

#[test]
fn stand_holds() {
    for backend in Backend::ALL {
        let r = episode(backend, Gait::stand(4), 0.0, 0.0, 1.0, Vec::new());
        assert!(r.survived, "{backend:?}: {r:?}");
        assert!(r.velocity_error < 0.05, "{backend:?}: {r:?}");
    }
}

#[test]
fn trot_walks_forward() {
    for backend in Backend::ALL {
        let r = episode(backend, Gait::trot(), 0.3, 0.0, 2.0, Vec::new());
        assert!(r.survived, "{backend:?}: {r:?}");
        assert!((r.mean_velocity[0] - 0.3).abs() < 0.1, "{backend:?}: {r:?}");
    }
}

#[test]
fn jump_survives() {
    for backend in Backend::ALL {
        let r = episode(backend, Gait::jump(), 0.0, 0.0, 2.0, Vec::new());
        assert!(r.survived, "{backend:?}: {r:?}");
        assert!(r.velocity_error < 0.1, "{backend:?}: {r:?}");
    }
}

#[test]
fn trot_jump_trot_switches_survive() {
    for backend in Backend::ALL {
        let r = episode(
            backend,
            Gait::trot(),
            0.2,
            0.0,
            3.0,
            vec![(0.93, Gait::jump()), (2.07, Gait::trot())],
        );
        assert!(r.survived, "{backend:?}: {r:?}");
        assert!(r.mean_velocity[0] > 0.05, "{backend:?}: {r:?}");
    }
}

#[test]
fn a_ci_sized_grid_tracks_every_command_on_the_native_backend() {
    // The corners and centre of the issue-4 7x7 grid (vx in [-0.1, 0.5], vy in [-0.3, 0.3]),
    // 4 s each: the cells where a regression of the physics or the MPC shows first. The bars
    // are the 10 s grid's (mean error <= 0.05 / 0.10 m/s trot / jump) with the 4 s episodes'
    // start-up transient allowed for in the per-cell bound.
    let cells = [
        (-0.1, -0.3),
        (-0.1, 0.3),
        (0.2, 0.0),
        (0.5, -0.3),
        (0.5, 0.3),
    ];
    for (gait, mean_bar, cell_bar) in [(Gait::trot(), 0.05, 0.1), (Gait::jump(), 0.10, 0.15)] {
        let mut errors = Vec::new();
        for &(vx, vy) in &cells {
            let r = episode(Backend::Native, gait.clone(), vx, vy, 4.0, Vec::new());
            assert!(r.survived, "{} ({vx}, {vy}): {r:?}", gait.name);
            assert!(
                r.velocity_error < cell_bar,
                "{} ({vx}, {vy}): {r:?}",
                gait.name
            );
            errors.push(r.velocity_error);
        }
        let mean = errors.iter().sum::<f64>() / errors.len() as f64;
        assert!(
            mean <= mean_bar,
            "{}: mean error {mean} over {errors:?}",
            gait.name
        );
    }
}

#[test]
fn published_plan_matches_the_contact_goal_layout() {
    use gaitlab::expert::quadruped::plan::feature_len;
    use gaitlab::expert::quadruped::QuadrupedMpcExpert;
    use gaitlab::sim::{Controller, Simulator};
    let desc = go2();
    let cfg = ExpertConfig::for_robot(&desc).unwrap();
    let mut sim = Simulator::new(desc.clone(), SimOptions::default()).unwrap();
    let mut ex = QuadrupedMpcExpert::new(
        desc.clone(),
        cfg,
        Gait::trot(),
        VelocityCommand {
            vx: 0.3,
            vy: 0.0,
            yaw_rate: 0.0,
        },
    )
    .unwrap();
    let mut cmd = vec![0.0; desc.model.n_joints()];
    ex.reset(sim.state());
    for _ in 0..120 {
        ex.act(sim.state(), &mut cmd).unwrap();
        sim.step(&cmd).unwrap();
    }
    let plan = ex.plan().expect("plan after the first tick");
    let f = plan.to_features(1);
    assert_eq!(f.len(), feature_len(4, 1));
    // at t ≈ 0.1 s of a trot FL/RR are in stance (next: lift-off), FR/RL in swing (touchdown)
    assert_eq!(&f[12..16], &[0.0, 1.0, 1.0, 0.0]);
    // FR touchdown target in base frame: front right, on the ground below the base
    assert!(f[3] > 0.1 && f[4] < -0.05 && f[5] < -0.2, "{:?}", &f[3..6]);
    assert!(f[16..20].iter().all(|&t| (0.0..=0.5).contains(&t)));
    let stats = ex.mpc_stats();
    assert!(stats.solves >= 2 && stats.failures == 0, "{stats:?}");
}

#[test]
fn trot_survives_a_lateral_push() {
    // issue 4: trot at 0.5 m/s survives a 30 N lateral push of 0.1 s on the base
    use gaitlab::sim::Push;
    let desc = go2();
    let cfg = ExpertConfig::for_robot(&desc).unwrap();
    for fy in [30.0, -30.0] {
        let ep = ExpertEpisode {
            gait: Gait::trot(),
            cmd: VelocityCommand {
                vx: 0.5,
                vy: 0.0,
                yaw_rate: 0.0,
            },
            seconds: 3.0,
            switches: Vec::new(),
            pushes: vec![Push {
                link: "base".into(),
                start: 1.5,
                duration: 0.1,
                force: [0.0, fy, 0.0],
            }],
        };
        for backend in Backend::ALL {
            let r = run_expert_episode(&desc, &cfg, &on(backend), &ep).unwrap();
            assert!(r.survived, "{backend:?}, push {fy} N: {r:?}");
            assert!(
                (r.mean_velocity[0] - 0.5).abs() < 0.1,
                "{backend:?}, push {fy} N: {r:?}"
            );
        }
    }
}
