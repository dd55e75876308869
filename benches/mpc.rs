//! MPC solve time over a trotting replanning sequence (median, p99), at 20 Hz and 50 Hz
//! replanning. The SRB is rolled forward with the MPC's own prediction plus a small
//! deterministic disturbance, so every solve sees a fresh state.
//!
//! Also: the real-time factor of a 10 s expert episode on one core, and with the argument
//! `grid` the issue-4 velocity grids (7 × 7 over vx ∈ [-0.1, 0.5], vy ∈ [-0.3, 0.3], 10 s, trot
//! and jump) as markdown tables; `grid-ood` runs the wider range (vx up to 1.2, |vy| up to 0.6).
//! `switch` runs the 20 seeded trot → jump → trot trials of issue 4 (base seed 7;
//! `switch SEED N` for others) and prints their table and survival count; `switch-trace SEED`
//! prints one trial's base attitude, height and contact flags every 10 ms.
//!
//! `MPC_TOL=1e-3` overrides the expert's clarabel tolerance in the closed-loop modes, and
//! `backend=rapier` runs them on rapier instead of the native physics (Go2's default, the
//! backend of `experiments/quadruped_base.toml`). The real-time rows time both backends.
//!
//! Run: `cargo bench --bench mpc [-- grid|grid-ood|switch|switch-trace SEED] [backend=rapier]`
//! or, sharing the release build, `cargo test --release --bench mpc [-- ...]`.

#[path = "common/sim_arg.rs"]
mod sim_arg;
use sim_arg::{sim_arg, without_sim_arg};

use std::time::Duration;

use gaitlab::expert::quadruped::foothold::{
    plan_touchdowns, BaseMotion, FootholdConfig, VelocityCommand,
};
use gaitlab::expert::quadruped::reference::reference_trajectory;
use gaitlab::expert::quadruped::srb_mpc::{MpcInput, SrbMpc, SrbMpcConfig, SrbState};
use gaitlab::gait::{horizon_schedule, AnchoredGait, Gait};
use nalgebra::Vector3;

struct Stats {
    times: Vec<Duration>,
    builds: Vec<Duration>,
    iterations: Vec<u32>,
    failures: usize,
}

fn run(cfg: SrbMpcConfig, replan_dt: f64, n_replans: usize, gait: Gait) -> Stats {
    let mut mpc = SrbMpc::new(cfg.clone()).expect("config");
    let fh = FootholdConfig::go2();
    let tl = AnchoredGait::new(gait, 0.0, 0.0);
    let cmd = VelocityCommand {
        vx: 0.4,
        vy: 0.1,
        yaw_rate: 0.2,
    };
    let mut x = SrbState {
        pos: Vector3::new(0.0, 0.0, 0.3),
        ..Default::default()
    };
    let mut stance_pos: Vec<Vector3<f64>> = fh
        .hip_offsets
        .iter()
        .map(|h| Vector3::new(h.x, h.y, fh.ground_z))
        .collect();
    let mut reference = Vec::new();
    let mut feet = vec![Vector3::zeros(); cfg.horizon * 4];
    let mut st = Stats {
        times: Vec::new(),
        builds: Vec::new(),
        iterations: Vec::new(),
        failures: 0,
    };
    for r in 0..n_replans {
        let t = r as f64 * replan_dt;
        let sched = horizon_schedule(&tl, t, cfg.horizon, cfg.dt);
        let base = BaseMotion {
            pos: x.pos,
            yaw: x.rpy.z,
            vel: x.vel,
        };
        let tds = plan_touchdowns(&fh, &tl, &base, &cmd, t, cfg.horizon as f64 * cfg.dt, 0.3);
        for k in 0..cfg.horizon {
            let tk = t + (k as f64 + 0.5) * cfg.dt;
            for i in 0..4 {
                feet[k * 4 + i] = tds[i]
                    .iter()
                    .rfind(|td| td.time <= tk)
                    .map(|td| td.pos)
                    .unwrap_or(stance_pos[i]);
            }
        }
        // feet touching down before the next replan land on their planned foothold
        for i in 0..4 {
            if let Some(td) = tds[i].iter().find(|td| td.time <= t + replan_dt) {
                stance_pos[i] = td.pos;
            }
        }
        reference_trajectory(&x, &cmd, 0.3, x.rpy.z, cfg.horizon, cfg.dt, &mut reference);
        let input = MpcInput {
            x0: x,
            reference: &reference,
            schedule: &sched,
            foot_pos: &feet,
        };
        match mpc.solve(&input) {
            Ok(sol) => {
                if sol.built_solver {
                    st.builds.push(sol.solve_time);
                } else {
                    st.times.push(sol.solve_time);
                    st.iterations.push(sol.iterations);
                }
                // advance by the fraction of a knot that a replan period covers
                let a = (replan_dt / cfg.dt).min(1.0);
                let p = sol.predicted[0];
                let lerp = |u: Vector3<f64>, v: Vector3<f64>| u + (v - u) * a;
                let wobble = 0.02 * ((r as f64) * 0.7).sin();
                x = SrbState {
                    rpy: lerp(x.rpy, p.rpy) + Vector3::new(0.3 * wobble, -0.2 * wobble, 0.0),
                    pos: lerp(x.pos, p.pos),
                    omega: lerp(x.omega, p.omega) + Vector3::new(wobble, wobble, 0.0),
                    vel: lerp(x.vel, p.vel) + Vector3::new(wobble, -wobble, 0.5 * wobble),
                };
            }
            Err(_) => st.failures += 1,
        }
    }
    st
}

fn pct(sorted: &[Duration], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[i].as_secs_f64() * 1e3
}

fn report(name: &str, mut st: Stats) {
    st.times.sort();
    st.builds.sort();
    let it =
        st.iterations.iter().map(|&i| i as f64).sum::<f64>() / st.iterations.len().max(1) as f64;
    println!(
        "{name:<34} solves {:>5}  median {:.3} ms  p99 {:.3} ms  max {:.3} ms  iters {:.1}  | {} new patterns (median setup+solve {:.3} ms)  failures {}",
        st.times.len(),
        pct(&st.times, 0.5),
        pct(&st.times, 0.99),
        pct(&st.times, 1.0),
        it,
        st.builds.len(),
        pct(&st.builds, 0.5),
        st.failures
    );
}

fn go2() -> std::sync::Arc<gaitlab::robot::RobotDescription> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/go2");
    std::sync::Arc::new(gaitlab::robot::RobotDescription::load(&dir).expect("robots/go2 loads"))
}

/// The expert's default configuration; `MPC_TOL=x` in the environment overrides the clarabel
/// tolerance (to compare tolerances in closed loop).
fn expert_config(
    desc: &gaitlab::robot::RobotDescription,
) -> gaitlab::expert::quadruped::ExpertConfig {
    let mut cfg = gaitlab::expert::quadruped::ExpertConfig::for_robot(desc).expect("config");
    if let Some(t) = std::env::var("MPC_TOL").ok().and_then(|v| v.parse().ok()) {
        cfg.mpc.tolerance = t;
    }
    cfg
}

fn real_time_factor() {
    use gaitlab::expert::quadruped::grid::{run_expert_episode, ExpertEpisode};
    use gaitlab::sim::Backend;
    let desc = go2();
    let cfg = expert_config(&desc);
    let backends = [Backend::Native, Backend::Rapier];
    for (backend, gait) in backends
        .iter()
        .flat_map(|&b| [(b, Gait::trot()), (b, Gait::jump())])
    {
        let sim = gaitlab::sim::SimOptions {
            backend,
            ..gaitlab::sim::SimOptions::default()
        };
        let ep = ExpertEpisode {
            gait: gait.clone(),
            cmd: VelocityCommand {
                vx: 0.3,
                vy: 0.0,
                yaw_rate: 0.0,
            },
            seconds: 10.0,
            switches: Vec::new(),
            pushes: Vec::new(),
        };
        let r = run_expert_episode(&desc, &cfg, &sim, &ep).expect("episode");
        println!(
            "expert episode {backend:?} {:<5} 10 s: wall {:.2} s, real-time factor {:.1}x, survived {:.1} s, MPC median {:.3} ms p99 {:.3} ms",
            gait.name,
            r.wall_s,
            r.survived_s / r.wall_s,
            r.survived_s,
            r.mpc.median_ms,
            r.mpc.p99_ms
        );
    }
}

fn grids(ood: bool, sim: &gaitlab::sim::SimOptions) {
    use gaitlab::expert::quadruped::grid::{linspace, run_grid};
    let desc = go2();
    let cfg = expert_config(&desc);
    let (vx, vy) = if ood {
        (linspace(-0.1, 1.2, 14), linspace(-0.6, 0.6, 7))
    } else {
        (linspace(-0.1, 0.5, 7), linspace(-0.3, 0.3, 7))
    };
    for gait in [Gait::trot(), Gait::jump()] {
        let g = run_grid(&desc, &cfg, sim, &gait, &vx, &vy, 10.0).expect("grid");
        println!("{:?}\n{}", sim.backend, g.to_markdown());
    }
}

fn switch_trials(args: &[String]) {
    use gaitlab::expert::quadruped::switch_trials::{draw_trials, run_switch_trials};
    let sim = sim_arg(args);
    let args = without_sim_arg(args);
    let seed = args.first().and_then(|a| a.parse().ok()).unwrap_or(7);
    let n = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(20);
    let desc = go2();
    let cfg = expert_config(&desc);
    let trials = draw_trials(seed, n);
    let s = run_switch_trials(&desc, &cfg, &sim, &trials, 10.0).expect("trials");
    println!(
        "trot -> jump -> trot, base seed {seed}, 10 s, {:?}\n",
        sim.backend
    );
    println!("{}", s.to_markdown());
}

fn switch_trace(args: &[String]) {
    use gaitlab::expert::quadruped::switch_trials::SwitchTrial;
    use gaitlab::expert::quadruped::QuadrupedMpcExpert;
    use gaitlab::gait::ContactTimeline;
    use gaitlab::sim::{Controller, Simulator, TerminationLimits};
    let sim_options = sim_arg(args);
    let args = without_sim_arg(args);
    let seed = args.first().and_then(|a| a.parse().ok()).unwrap_or(7);
    let trial = SwitchTrial::draw(seed);
    let mut ep = trial.episode(10.0);
    // `switch-trace SEED VX VY [t:gait ...]` overrides the command and the switches
    if let (Some(vx), Some(vy)) = (
        args.get(1).and_then(|a| a.parse().ok()),
        args.get(2).and_then(|a| a.parse().ok()),
    ) {
        ep.cmd.vx = vx;
        ep.cmd.vy = vy;
        ep.switches = args[3..]
            .iter()
            .filter_map(|a| a.split_once(':'))
            .filter_map(|(t, g)| {
                Some((
                    t.parse().ok()?,
                    gaitlab::expert::quadruped::planner::quadruped_gait(g, 4)?,
                ))
            })
            .collect();
        if let Some(g) = ep
            .switches
            .first()
            .filter(|s| s.0 <= 0.0)
            .map(|s| s.1.clone())
        {
            ep.gait = g;
            ep.switches.remove(0);
        }
    }
    let desc = go2();
    let cfg = expert_config(&desc);
    let mut sim = Simulator::new(desc.clone(), sim_options).expect("sim");
    let mut ex =
        QuadrupedMpcExpert::new(desc.clone(), cfg, ep.gait.clone(), ep.cmd).expect("expert");
    for (t, g) in &ep.switches {
        ex.schedule_switch(*t, g.clone()).expect("switch");
    }
    let limits = TerminationLimits::from_description(&desc);
    println!(
        "{:?} {:?}",
        ep.cmd,
        ep.switches
            .iter()
            .map(|s| (s.0, s.1.name.clone()))
            .collect::<Vec<_>>()
    );
    println!("t gait sched contact roll pitch z vx vy wx wy");
    let mut cmd = vec![0.0; desc.model.n_joints()];
    ex.reset(sim.state());
    let steps = (ep.seconds / desc.control_dt).round() as usize;
    for k in 0..steps {
        let st = sim.state();
        let t = st.t;
        if k % 10 == 0 {
            let rpy = st.base_rpy();
            let v = st.base_linear_velocity_world();
            let w = st.base_angular_velocity_world();
            let flags = |f: &dyn Fn(usize) -> bool| {
                (0..4)
                    .map(|i| if f(i) { '1' } else { '0' })
                    .collect::<String>()
            };
            println!(
                "{t:.3} {} {} {} {:+.3} {:+.3} {:.3} {:+.3} {:+.3} {:+.2} {:+.2}",
                ex.scheduler().gait_at(t).name,
                flags(&|i| ex.scheduler().in_stance(i, t)),
                flags(&|i| st.contact[i]),
                rpy.x,
                rpy.y,
                st.q[2],
                v.x,
                v.y,
                w.x,
                w.y
            );
        }
        ex.act(sim.state(), &mut cmd).expect("act");
        sim.step(&cmd).expect("step");
        if let Some(r) = limits.check(sim.state()) {
            println!("terminated at {:.3}: {}", sim.state().t, r.as_str());
            break;
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "switch") {
        return switch_trials(&args[i + 1..]);
    }
    if let Some(i) = args.iter().position(|a| a == "switch-trace") {
        return switch_trace(&args[i + 1..]);
    }
    if args.iter().any(|a| a == "grid") {
        return grids(false, &sim_arg(&args));
    }
    if args.iter().any(|a| a == "grid-ood") {
        return grids(true, &sim_arg(&args));
    }
    let n = 2000;
    // the settings of the previous session, for before/after ratios from one run
    let mut before = SrbMpcConfig::go2();
    before.tolerance = 1e-4;
    before.equilibrate = true;
    before.iterative_refinement = true;
    report(
        "trot 20 Hz, before (1e-4, eq + ref)",
        run(before.clone(), 0.05, n, Gait::trot()),
    );
    report(
        "jump 20 Hz, before (1e-4, eq + ref)",
        run(before, 0.05, n, Gait::jump()),
    );
    report(
        "trot 20 Hz, default (tol 1e-3)",
        run(SrbMpcConfig::go2(), 0.05, n, Gait::trot()),
    );
    report(
        "trot 50 Hz, default (tol 1e-3)",
        run(SrbMpcConfig::go2(), 0.02, n, Gait::trot()),
    );
    report(
        "jump 20 Hz, default (tol 1e-3)",
        run(SrbMpcConfig::go2(), 0.05, n, Gait::jump()),
    );
    let mut mid = SrbMpcConfig::go2();
    mid.tolerance = 1e-4;
    report("trot 20 Hz, tol 1e-4", run(mid, 0.05, n, Gait::trot()));
    let mut tight = SrbMpcConfig::go2();
    tight.tolerance = 1e-8;
    tight.max_iter = 200;
    report(
        "trot 20 Hz, tol 1e-8 (clarabel)",
        run(tight, 0.05, n, Gait::trot()),
    );
    real_time_factor();
}
