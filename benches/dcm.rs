//! Bolt DCM expert speed: stepper QP solve time (median, p99) and the real-time factor of a
//! walking episode (expert + simulator). `cargo bench --bench dcm` prints a markdown table;
//! `cargo bench --bench dcm -- grid [walk|run]` runs the 23-command walk/run grid (10 s
//! each), `-- switch` 20 seeded 5-segment walk/run sequences, `-- polar` walking at 0.5 m/s in
//! 36 directions, `-- trace <gait> <vx> [s] [sw=t:gait,...] [vy=..]` one episode step by step,
//! `-- replay <eval>/episodes.parquet` an eval's expert episodes again; `name=value` arguments
//! override expert options (tuning), and `backend=rapier` runs any of them on rapier instead of
//! the project's own dynamics (the native backend, Bolt's default).

#[path = "common/sim_arg.rs"]
#[allow(dead_code)] // `without_sim_arg`: this bench finds its arguments by prefix
mod sim_arg;
use sim_arg::sim_arg;

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use gaitlab::expert::biped::{
    grid_commands, nominal_offset, polar_walk, run_expert_episode, run_grid, sample_sequence,
    switch_sequences, BipedDcmExpert, BipedExpertOptions, BipedGait, DcmStepper, GaitCommand,
    GaitParams, StepperInput, StepperWeights,
};
use gaitlab::robot::RobotDescription;
use gaitlab::sim::{Backend, Controller, SimOptions, Simulator, TerminationLimits};
use gaitlab::stages::table::read_episode_table;
use nalgebra::{DVector, Vector2};

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

/// The 23 commands over vx ∈ [−1.0, 1.2], walk and run, 10 s each: survival and velocity error.
fn grid(args: &[String]) {
    let desc = Arc::new(RobotDescription::load(Path::new("robots/bolt")).unwrap());
    let commands = grid_commands(-1.0, 1.2, 23);
    let gaits: Vec<BipedGait> = match args.first().and_then(|g| BipedGait::parse(g)) {
        Some(g) => vec![g],
        None => vec![BipedGait::Walk, BipedGait::Run],
    };
    let rows = run_grid(
        &desc,
        &overrides(args),
        &sim_arg(args),
        &gaits,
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
    for &gait in &gaits {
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

/// Expert options with `name=value` overrides (tuning aid for `trace` and `grid`).
fn overrides(args: &[String]) -> BipedExpertOptions {
    let mut o = BipedExpertOptions::default();
    for a in args {
        let Some((k, v)) = a.split_once('=') else {
            continue;
        };
        let Ok(x) = v.parse::<f64>() else { continue };
        match k {
            "vy" | "sw" | "backend" => {}
            "minw" => {
                o.walk.min_width = x;
                o.run.min_width = x;
            }
            "tfs" => o.walk_in_trunk_frame = x > 0.5,
            "rkb2" => o.centroidal_run.kb[2] = x,
            "rdb2" => o.centroidal_run.db[2] = x,
            "rmw" => o.centroidal_run.moment_weight = x,
            "kb0" => o.centroidal.kb[0] = x,
            "kb1" => o.centroidal.kb[1] = x,
            "rkb0" => o.centroidal_run.kb[0] = x,
            "rkb1" => o.centroidal_run.kb[1] = x,
            "kb2" => o.centroidal.kb[2] = x,
            "db0" => o.centroidal.db[0] = x,
            "db1" => o.centroidal.db[1] = x,
            "db2" => o.centroidal.db[2] = x,
            "kcz" => o.centroidal.kc[2] = x,
            "dcz" => o.centroidal.dc[2] = x,
            "hw" => o.centroidal.horizontal_weight = x,
            "mw" => o.centroidal.moment_weight = x,
            "swkp" => o.swing.kp = [x, x, o.swing.kp[2]],
            "swkz" => o.swing.kp[2] = x,
            "swkd" => o.swing.kd = [x; 3],
            "vi" => o.velocity_integral = x,
            "acc" => o.command_acceleration = x,
            "tq" => o.torque_limit = x,
            "jd" => o.joint_damping = x,
            "reach" => o.max_reach = x,
            "vbl" => o.velocity_bias_limit = x,
            "rfh0" => o.run.flight_height_bounds[0] = x,
            "rfh1" => o.run.flight_height_bounds[1] = x,
            "rsb0" => o.run.stance_bounds[0] = x,
            "rsb1" => o.run.stance_bounds[1] = x,
            "rlb" => o.run.length_bounds = [-x, x],
            "wlb" => o.walk.length_bounds = [-x, x],
            "wsb0" => o.walk.stance_bounds[0] = x,
            "wsb1" => o.walk.stance_bounds[1] = x,
            "rapex" => o.run.swing_apex = x,
            "wapex" => o.walk.swing_apex = x,
            _ => eprintln!("unknown override {k}"),
        }
    }
    o
}

/// `-- trace <walk|run> <vx> [seconds]`: one episode stepped by hand, one line per step
/// (stance switch) and the last 30 ticks before a fall, for diagnosing failures.
fn trace(args: &[String]) {
    let gait = args
        .first()
        .and_then(|g| BipedGait::parse(g))
        .unwrap_or(BipedGait::Walk);
    let vx: f64 = args.get(1).and_then(|v| v.parse().ok()).unwrap_or(0.5);
    let seconds: f64 = args.get(2).and_then(|v| v.parse().ok()).unwrap_or(10.0);
    let desc = Arc::new(RobotDescription::load(Path::new("robots/bolt")).unwrap());
    // `backend=rapier`: the same episode on rapier (default native, Bolt's experiments' physics).
    let mut sim = Simulator::new(desc.clone(), sim_arg(args)).unwrap();
    sim.set_state(&desc.nominal_q(), &DVector::zeros(desc.model.nv()))
        .unwrap();
    // `trace seq <seed> <seconds>`: a Table II sequence instead of one command.
    let sched = if args.first().map(String::as_str) == Some("seq") {
        sample_sequence(vx as u64, 5, [-1.0, 1.2], [1.0, 3.0])
    } else {
        let vy = args
            .iter()
            .find_map(|a| a.strip_prefix("vy=").and_then(|v| v.parse().ok()))
            .unwrap_or(0.0);
        let mut sched = vec![GaitCommand {
            t: 0.0,
            gait,
            vx,
            vy,
        }];
        // `sw=t:gait,t:gait`: gait switches at a held command (an eval episode's `switches`).
        if let Some(sw) = args.iter().find_map(|a| a.strip_prefix("sw=")) {
            for item in sw.split(',') {
                let (t, g) = item.split_once(':').expect("sw=t:gait,...");
                sched.push(GaitCommand {
                    t: t.parse().expect("switch time"),
                    gait: BipedGait::parse(g).expect("switch gait"),
                    vx,
                    vy,
                });
            }
        }
        sched
    };
    println!("schedule {sched:?}");
    let mut ex = BipedDcmExpert::new(&desc, overrides(&args[3..]), sched).unwrap();
    ex.reset(sim.state());
    let limits = TerminationLimits::from_description(&desc);
    let mut cmd = vec![0.0; 6];
    let mut last_steps = 0;
    let mut recent: Vec<String> = Vec::new();
    let mut max_tau: f64 = 0.0;
    println!(
        "t stance dur flight step_local(x,y) nominal slack z roll pitch vx_base max|tau| max|qd|"
    );
    for _ in 0..(seconds / 0.001) as usize {
        let s = sim.state().clone();
        if let Err(e) = ex.act(&s, &mut cmd) {
            println!("controller failed at {:.3}: {e}", s.t);
            return;
        }
        max_tau = cmd.iter().fold(max_tau, |m, t| m.max(t.abs()));
        let rpy = s.base_rpy();
        let vb = s.base_linear_velocity_world();
        let qd = s.v.rows(6, 6).amax();
        let line = |ex: &BipedDcmExpert, max_tau: f64| {
            let (step, nom, slack, dur, fl) = match ex.plan() {
                Some(p) => {
                    let u0 = s.foot_pos[ex.stance()].xy();
                    (
                        p.step - u0,
                        p.nominal_step - u0,
                        p.slack,
                        p.duration,
                        p.flight,
                    )
                }
                None => (Vector2::zeros(), Vector2::zeros(), [0.0; 4], 0.0, 0.0),
            };
            format!(
                "{:.3} {} {} {:.3} {:.3} ({:+.3},{:+.3}) ({:+.3},{:+.3}) [{:.2},{:.2},{:.2},{:.2}] {:.3} {:+.1} {:+.1} y{:+.0} {:+.2} {:.1} {:.1} c{}{} fl{}",
                s.t, ex.gait().as_str(), ex.stance(), dur, fl, step.x, step.y, nom.x, nom.y,
                slack[0], slack[1], slack[2], slack[3], s.q[2],
                rpy.x.to_degrees(), rpy.y.to_degrees(), rpy.z.to_degrees(), vb.x, max_tau, qd,
                s.contact[0] as u8, s.contact[1] as u8, ex.in_flight() as u8
            )
        };
        if ex.steps_taken() != last_steps {
            last_steps = ex.steps_taken();
            println!("{}", line(&ex, max_tau));
            max_tau = 0.0;
        }
        recent.push(line(&ex, max_tau));
        if recent.len() > 30 {
            recent.remove(0);
        }
        sim.step(&cmd).unwrap();
        if let Some(r) = limits.check(sim.state()) {
            println!("--- terminated ({r}) at {:.3}; last ticks:", sim.state().t);
            for l in &recent {
                println!("{l}");
            }
            return;
        }
    }
    println!("survived {seconds} s");
}

/// `-- switch`: 20 seeded Table II sequences (5 segments, vx ~ U(-1.0, 1.2), T ~ U(1, 3),
/// gait ~ {walk, run}).
fn switch(args: &[String]) {
    let desc = Arc::new(RobotDescription::load(Path::new("robots/bolt")).unwrap());
    let seeds: Vec<u64> = (0..20).collect();
    let rows = switch_sequences(
        &desc,
        &overrides(args),
        &sim_arg(args),
        &seeds,
        5,
        [-1.0, 1.2],
        [1.0, 3.0],
    )
    .unwrap();
    println!("| seed | segments (gait vx @ t) | switches | length s | survived s | end |");
    println!("|---|---|---|---|---|---|");
    for r in &rows {
        let segs: Vec<String> = r
            .schedule
            .iter()
            .map(|c| format!("{} {:+.2}@{:.1}", c.gait.as_str(), c.vx, c.t))
            .collect();
        println!(
            "| {} | {} | {} | {:.1} | {:.2} | {} |",
            r.seed,
            segs.join(", "),
            r.switches,
            r.seconds,
            r.survived_s,
            r.termination.as_deref().unwrap_or("-")
        );
    }
    let ok = rows.iter().filter(|r| r.survived).count();
    println!(
        "switch sequences: {ok}/{} survived ({:.0} %)",
        rows.len(),
        100.0 * ok as f64 / rows.len() as f64
    );
}

/// `-- polar`: walking at 0.5 m/s in 36 directions (every 10°), 10 s each.
fn polar(args: &[String]) {
    let desc = Arc::new(RobotDescription::load(Path::new("robots/bolt")).unwrap());
    let rows = polar_walk(&desc, &overrides(args), &sim_arg(args), 0.5, 36, 10.0).unwrap();
    println!("| direction deg | cmd vx | cmd vy | mean vx | mean vy | survived s | end |");
    println!("|---|---|---|---|---|---|---|");
    for r in &rows {
        println!(
            "| {:.0} | {:+.3} | {:+.3} | {:+.3} | {:+.3} | {:.2} | {} |",
            r.direction_deg,
            r.command[0],
            r.command[1],
            r.achieved[0],
            r.achieved[1],
            r.survived_s,
            r.termination.as_deref().unwrap_or("-")
        );
    }
    let ok = rows.iter().filter(|r| r.survived).count();
    let err = rows
        .iter()
        .map(|r| {
            ((r.achieved[0] - r.command[0]).powi(2) + (r.achieved[1] - r.command[1]).powi(2)).sqrt()
        })
        .sum::<f64>()
        / rows.len() as f64;
    println!(
        "polar walk: {ok}/{} directions survived, mean |velocity error| {err:.3} m/s",
        rows.len()
    );
}

/// `-- replay <episodes.parquet>`: reruns an eval table's expert episodes (gait, held vx and
/// its `switches` column) with the given overrides, and counts survivors: a switching grid's
/// failures become a tuning set.
fn replay(args: &[String]) {
    use rayon::prelude::*;
    let desc = Arc::new(RobotDescription::load(Path::new("robots/bolt")).unwrap());
    let Some(path) = args.first() else {
        eprintln!("usage: replay <eval>/episodes.parquet [name=value ...]");
        return;
    };
    let rows = read_episode_table(Path::new(path)).expect("an eval's episodes.parquet");
    let options = overrides(&args[1..]);
    let sim_options = sim_arg(&args[1..]);
    let parse_gait = |g: &str| BipedGait::parse(g).unwrap_or_else(|| panic!("gait `{g}`"));
    let cases: Vec<Vec<GaitCommand>> = rows
        .iter()
        .filter(|r| r.policy == "expert")
        .map(|r| {
            let at = |t: f64, gait: BipedGait| GaitCommand {
                t,
                gait,
                vx: r.vx,
                vy: r.vy,
            };
            let mut sched = vec![at(0.0, parse_gait(&r.gait))];
            for item in r.switches.split(',').filter(|s| !s.is_empty()) {
                let (t, g) = item.split_once(':').expect("switches `t:gait,...`");
                sched.push(at(t.parse().expect("switch time"), parse_gait(g)));
            }
            sched
        })
        .collect();
    let outs: Vec<_> = cases
        .par_iter()
        .map(|c| run_expert_episode(&desc, &options, &sim_options, c.clone(), 10.0).unwrap())
        .collect();
    let mut survived = 0;
    let mut error = 0.0;
    for (c, o) in cases.iter().zip(&outs) {
        error += (o.mean_velocity[0] - c[0].vx).abs();
        if o.survived() {
            survived += 1;
        } else {
            let sw: Vec<String> = c[1..]
                .iter()
                .map(|s| format!("{}:{}", s.t, s.gait.as_str()))
                .collect();
            println!(
                "fell: {} vx {:+.3} at {:.2} s ({}), sw={}",
                c[0].gait.as_str(),
                c[0].vx,
                o.survived_s,
                o.termination.map(|t| t.to_string()).unwrap_or_default(),
                sw.join(",")
            );
        }
    }
    println!(
        "replay: {survived}/{} survived, mean |v̄x − vx| {:.3} m/s",
        cases.len(),
        error / cases.len().max(1) as f64
    );
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    if args.first().map(String::as_str) == Some("trace") {
        trace(&args[1..]);
        return;
    }
    if args.first().map(String::as_str) == Some("switch") {
        switch(&args[1..]);
        return;
    }
    if args.first().map(String::as_str) == Some("polar") {
        polar(&args[1..]);
        return;
    }
    if args.first().map(String::as_str) == Some("replay") {
        replay(&args[1..]);
        return;
    }
    if args.first().map(String::as_str) == Some("grid") {
        grid(&args[1..]);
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
    for backend in [Backend::Native, Backend::Rapier] {
        let sim = SimOptions {
            backend,
            ..SimOptions::default()
        };
        for gait in [BipedGait::Walk, BipedGait::Run] {
            let sched = vec![GaitCommand {
                t: 0.0,
                gait,
                vx: 0.3,
                vy: 0.0,
            }];
            let t0 = Instant::now();
            let out = run_expert_episode(&desc, &BipedExpertOptions::default(), &sim, sched, 10.0)
                .expect("episode");
            let wall = t0.elapsed().as_secs_f64();
            println!(
                "| episode real-time factor on {backend:?} (10 s, vx 0.3, survived {:.1} s) | {} | {:.1} | - |",
                out.survived_s,
                gait.as_str(),
                out.survived_s / wall
            );
        }
    }
}
