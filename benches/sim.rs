//! Simulation speed: steps/s on one core for Go2 standing and Bolt fixed-base tracking, at
//! several solver iteration counts, with the contact quality each setting gives.
//!
//! `cargo bench --bench sim` prints a markdown table (copy it into BENCHMARKS.md).

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use gaitlab::robot::{BaseKind, RobotDescription};
use gaitlab::sim::{
    run_episode, EpisodeOptions, PdHoldController, PdTrajectoryController, SimOptions, Simulator,
    TerminationLimits,
};

fn main() {
    let go2 = Arc::new(RobotDescription::load(Path::new("robots/go2")).expect("go2"));
    let bolt = Arc::new(
        RobotDescription::load_with_base(Path::new("robots/bolt"), BaseKind::Fixed).expect("bolt"),
    );
    println!("| robot | scenario | solver iterations | steps/s | real-time factor | height drift (mm) | foot slip (mm) | penetration (mm) |");
    println!("|---|---|---|---|---|---|---|---|");
    for iters in [1usize, 2, 4] {
        let opts = SimOptions {
            solver_iterations: iters,
            ..Default::default()
        };
        let mut sim = Simulator::new(go2.clone(), opts).expect("sim");
        let mut ctrl =
            PdHoldController::new(go2.nominal_joints.clone(), vec![60.0; 12], vec![2.0; 12]);
        let ep = EpisodeOptions {
            seconds: 10.0,
            limits: TerminationLimits::from_description(&go2),
            grace_s: 1.0,
            ..Default::default()
        };
        let t = Instant::now();
        let out = run_episode(&mut sim, &mut ctrl, &ep).expect("episode");
        let secs = t.elapsed().as_secs_f64();
        let steps = out.survived_s / 0.001;
        let pen = sim
            .state()
            .foot_pos
            .iter()
            .map(|p| (go2.foot_radius - p.z).max(0.0))
            .fold(0.0, f64::max);
        println!(
            "| go2 | PD stand 10 s | {iters} | {:.0} | {:.1} | {:.2} | {:.2} | {:.2} |",
            steps / secs,
            out.survived_s / secs,
            out.base_height_drift * 1e3,
            out.max_foot_slip * 1e3,
            pen * 1e3
        );
    }
    for iters in [1usize, 4] {
        let opts = SimOptions {
            solver_iterations: iters,
            ground: false,
            ..Default::default()
        };
        let mut sim = Simulator::new(bolt.clone(), opts).expect("sim");
        let nominal = bolt.nominal_joints.clone();
        let traj = move |t: f64, out: &mut [f64]| {
            for (i, o) in out.iter_mut().enumerate() {
                *o = nominal[i] + 0.3 * (2.0 * std::f64::consts::PI * t + i as f64).sin();
            }
        };
        let mut ctrl = PdTrajectoryController::new(traj, bolt.kp.clone(), bolt.kd.clone());
        let ep = EpisodeOptions {
            seconds: 10.0,
            ..Default::default()
        };
        let t = Instant::now();
        let out = run_episode(&mut sim, &mut ctrl, &ep).expect("episode");
        let secs = t.elapsed().as_secs_f64();
        println!(
            "| bolt | fixed-base tracking 10 s | {iters} | {:.0} | {:.1} | – | – | – |",
            out.survived_s / 0.001 / secs,
            out.survived_s / secs
        );
    }
}
