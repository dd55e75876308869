//! Simulation speed: steps/s on one core for Go2 standing and Bolt fixed-base tracking under
//! each physics backend (rapier at several solver iteration counts), with the contact quality
//! each gives, Go2 in free flight (on the native backend every step is a momentum-projected
//! one), and the Go2 expert's real-time factor on each backend.
//!
//! `cargo bench --bench sim` prints a markdown table (copy it into BENCHMARKS.md); the MuJoCo
//! side of the comparison is `scripts/mujoco_bench.py`, run right after on the same machine.

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use gaitlab::expert::quadruped::foothold::VelocityCommand;
use gaitlab::expert::quadruped::grid::{run_expert_episode, ExpertEpisode};
use gaitlab::expert::quadruped::ExpertConfig;
use gaitlab::gait::Gait;
use gaitlab::robot::{BaseKind, RobotDescription};
use gaitlab::sim::{
    run_episode, Backend, EpisodeOptions, PdHoldController, PdTrajectoryController, SimOptions,
    Simulator, TerminationLimits,
};

/// The settings compared: rapier at 1, 2 and 4 iterations, then the native backend.
fn settings(rapier_iterations: &[usize]) -> Vec<(Backend, usize)> {
    let mut out: Vec<(Backend, usize)> = rapier_iterations
        .iter()
        .map(|&i| (Backend::Rapier, i))
        .collect();
    out.push((Backend::Native, 1));
    out
}

fn iterations_label(backend: Backend, iters: usize) -> String {
    match backend {
        Backend::Rapier => iters.to_string(),
        Backend::Native => "–".into(),
    }
}

fn main() {
    let go2 = Arc::new(RobotDescription::load(Path::new("robots/go2")).expect("go2"));
    let bolt = Arc::new(
        RobotDescription::load_with_base(Path::new("robots/bolt"), BaseKind::Fixed).expect("bolt"),
    );
    println!("| robot | scenario | backend | solver iterations | steps/s | real-time factor | height drift (mm) | foot slip (mm) | penetration (mm) |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for (backend, iters) in settings(&[1, 2, 4]) {
        let opts = SimOptions {
            backend,
            solver_iterations: iters,
            ..Default::default()
        };
        let mut sim = Simulator::new(go2.clone(), opts).expect("sim");
        let mut ctrl = PdHoldController::stand(&go2);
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
            "| go2 | PD stand 10 s | {backend} | {} | {:.0} | {:.1} | {:.2} | {:.2} | {:.2} |",
            iterations_label(backend, iters),
            steps / secs,
            out.survived_s / secs,
            out.base_height_drift * 1e3,
            out.max_foot_slip * 1e3,
            pen * 1e3
        );
        if let Some(sweeps) = sim.contact_solver_sweeps() {
            eprintln!("native contact solve: {sweeps} Gauss–Seidel sweeps in the last step");
        }
    }
    for (backend, iters) in settings(&[1, 4]) {
        let opts = SimOptions {
            backend,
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
            "| bolt | fixed-base tracking 10 s | {backend} | {} | {:.0} | {:.1} | – | – | – |",
            iterations_label(backend, iters),
            out.survived_s / 0.001 / secs,
            out.survived_s / secs
        );
    }
    for (backend, iters) in settings(&[1]) {
        let opts = SimOptions {
            backend,
            solver_iterations: iters,
            ground: false,
            ..Default::default()
        };
        let mut sim = Simulator::new(go2.clone(), opts).expect("sim");
        let mut q = go2.nominal_q();
        q[2] = 2.0;
        sim.set_state(&q, &nalgebra::DVector::zeros(go2.model.nv()))
            .expect("state");
        let (qo, vo) = (go2.model.joint_q_offset(), go2.model.joint_v_offset());
        let mut tau = vec![0.0; go2.model.n_joints()];
        let steps = 10_000;
        let t = Instant::now();
        for k in 0..steps {
            let st = sim.state();
            let time = k as f64 * 1e-3;
            for (j, x) in tau.iter_mut().enumerate() {
                let target = go2.nominal_joints[j]
                    + 0.3 * (std::f64::consts::TAU * 2.0 * time + j as f64).sin();
                *x = go2.kp[j] * (target - st.q[qo + j]) - go2.kd[j] * st.v[vo + j];
            }
            sim.step(&tau).expect("step");
        }
        let secs = t.elapsed().as_secs_f64();
        println!(
            "| go2 | free flight, PD leg swing 10 s | {backend} | {} | {:.0} | {:.1} | – | – | – |",
            iterations_label(backend, iters),
            steps as f64 / secs,
            steps as f64 * 1e-3 / secs
        );
    }
    let cfg = ExpertConfig::for_robot(&go2).expect("expert config");
    for (backend, iters) in settings(&[1]) {
        let opts = SimOptions {
            backend,
            solver_iterations: iters,
            ..Default::default()
        };
        let ep = ExpertEpisode {
            gait: Gait::trot(),
            cmd: VelocityCommand {
                vx: 0.3,
                vy: 0.0,
                yaw_rate: 0.0,
            },
            seconds: 5.0,
            switches: Vec::new(),
            pushes: Vec::new(),
        };
        let t = Instant::now();
        let r = run_expert_episode(&go2, &cfg, &opts, &ep).expect("expert episode");
        let secs = t.elapsed().as_secs_f64();
        println!(
            "| go2 | MPC expert trot 0.3 m/s, 5 s | {backend} | {} | {:.0} | {:.1} | – | – | – |",
            iterations_label(backend, iters),
            r.survived_s / 0.001 / secs,
            r.survived_s / secs
        );
    }
}
