//! Bolt DCM expert speed: stepper QP solve time (median, p99) and the real-time factor of a
//! walking episode (expert + simulator). `cargo bench --bench dcm` prints a markdown table;
//! `cargo bench --bench dcm -- grid` runs the 23-command walk/run grid (10 s each).

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use gaitlab::expert::biped::{
    grid_commands, nominal_offset, run_expert_episode, run_grid, BipedExpertOptions, BipedGait,
    DcmStepper, GaitCommand, GaitParams, StepperInput, StepperWeights,
};
use gaitlab::robot::RobotDescription;
use nalgebra::Vector2;

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

/// The 23 commands over vx ∈ [−1.0, 1.2], walk and run, 10 s each: survival and velocity error.
fn grid() {
    let desc = Arc::new(RobotDescription::load(Path::new("robots/bolt")).unwrap());
    let commands = grid_commands(-1.0, 1.2, 23);
    let rows = run_grid(
        &desc,
        &BipedExpertOptions::default(),
        &[BipedGait::Walk, BipedGait::Run],
        &commands,
        10.0,
    )
    .unwrap();
    println!("| gait | vx | survived s | mean vx | |error| | end |");
    println!("|---|---|---|---|---|---|");
    for r in &rows {
        println!(
            "| {} | {:+.1} | {:.2} | {:+.3} | {:.3} | {} |",
            r.gait.as_str(),
            r.vx,
            r.survived_s,
            r.mean_vx,
            r.velocity_error,
            r.termination.as_deref().unwrap_or("-")
        );
    }
    for gait in [BipedGait::Walk, BipedGait::Run] {
        let g: Vec<_> = rows.iter().filter(|r| r.gait == gait).collect();
        let rate = g.iter().filter(|r| r.survived).count() as f64 / g.len() as f64;
        let err = g.iter().map(|r| r.velocity_error).sum::<f64>() / g.len() as f64;
        println!(
            "{}: survival {:.0} %, mean |velocity error| {:.3} m/s",
            gait.as_str(),
            100.0 * rate,
            err
        );
    }
}

fn main() {
    if std::env::args().any(|a| a == "grid") {
        grid();
        return;
    }
    println!("| measurement | gait | median | p99 |");
    println!("|---|---|---|---|");
    for gait in [GaitParams::walking(), GaitParams::running()] {
        let mut qp = DcmStepper::new(StepperWeights::default()).expect("stepper");
        let flight = if gait.has_flight() { gait.flight } else { 0.0 };
        let (_, start) = nominal_offset(&gait, false, [0.3, 0.0], gait.tau_nominal(), flight);
        let mut times = Vec::new();
        for k in 0..5000 {
            let t = (k % 100) as f64 * 0.001;
            // A disturbed DCM that changes every call.
            let dcm =
                start * (gait.omega * t).exp() + Vector2::new(0.02 * (k as f64 * 0.01).sin(), 0.01);
            let input = StepperInput {
                t,
                dcm,
                stance_foot: Vector2::zeros(),
                com_velocity: Vector2::new(0.3, 0.0),
                yaw: 0.0,
                stance_is_left: true,
                command: [0.3, 0.0],
                gait,
            };
            let t0 = Instant::now();
            let s = qp.solve(&input).expect("solve");
            times.push(t0.elapsed().as_secs_f64() * 1e6);
            std::hint::black_box(s);
        }
        times.sort_by(f64::total_cmp);
        let name = if gait.has_flight() { "run" } else { "walk" };
        println!(
            "| stepper QP solve (µs) | {name} | {:.1} | {:.1} |",
            percentile(&times, 0.5),
            percentile(&times, 0.99)
        );
    }
    let desc = Arc::new(RobotDescription::load(Path::new("robots/bolt")).expect("bolt"));
    for gait in [BipedGait::Walk, BipedGait::Run] {
        let sched = vec![GaitCommand {
            t: 0.0,
            gait,
            vx: 0.3,
            vy: 0.0,
        }];
        let t0 = Instant::now();
        let out = run_expert_episode(&desc, &BipedExpertOptions::default(), sched, 10.0)
            .expect("episode");
        let wall = t0.elapsed().as_secs_f64();
        println!(
            "| episode real-time factor (10 s, vx 0.3, survived {:.1} s) | {} | {:.1} | - |",
            out.survived_s,
            gait.as_str(),
            out.survived_s / wall
        );
    }
}
