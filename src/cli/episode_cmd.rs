//! `gaitlab episode`: one closed-loop episode of a robot with a named controller, reported as
//! text or JSON, optionally drawn as a stick-figure GIF.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde_json::json;

use super::episode_args::EpisodeArgs;
use super::CliError;
use crate::plot::{
    segments_from_parents, write_stick_figure_gif, GifOptions, StickFigureAnimation, StickFrame,
};
use crate::robot::{self, RobotDescription};
use crate::sim::{run_episode, EpisodeOptions, EpisodeOutcome, Push, SimOptions, Simulator};

/// Resolves `go2` to `robots/go2` when it is not itself a folder.
pub fn robot_dir(name: &str) -> PathBuf {
    let p = Path::new(name);
    if p.join("robot.toml").exists() {
        p.to_path_buf()
    } else {
        Path::new("robots").join(name)
    }
}

/// Parses `t:gait,t:gait`.
pub fn parse_switches(text: &str) -> Result<Vec<(f64, String)>, CliError> {
    text.split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|item| {
            let (t, g) = item.split_once(':').ok_or_else(|| {
                CliError::Input(format!("--switch `{item}`: expected `time:gait`"))
            })?;
            let t: f64 = t
                .trim()
                .parse()
                .map_err(|_| CliError::Input(format!("--switch `{item}`: `{t}` is not a time")))?;
            Ok((t, g.trim().to_string()))
        })
        .collect()
}

/// Runs `gaitlab episode`.
pub fn episode(args: &EpisodeArgs, out: &mut dyn Write) -> Result<(), CliError> {
    if !(args.seconds > 0.0 && args.seconds.is_finite()) {
        return Err(CliError::Input(format!(
            "--seconds must be > 0, got {}",
            args.seconds
        )));
    }
    let desc = Arc::new(RobotDescription::load(&robot_dir(&args.robot))?);
    let pushes = args
        .pushes
        .iter()
        .map(|p| Push::parse(p).map_err(CliError::Input))
        .collect::<Result<Vec<_>, _>>()?;
    let switches = match &args.switch {
        Some(s) => parse_switches(s)?,
        None => Vec::new(),
    };
    let (mut controller, actuation) = super::controllers::build(&desc, args, &switches)?;
    let mut sim = Simulator::new(
        desc.clone(),
        SimOptions {
            actuation,
            backend: args.backend,
            ..SimOptions::default()
        },
    )?;
    sim.set_pushes(pushes)?;
    if args.drop != 0.0 {
        let mut q = desc.nominal_q();
        if desc.model.nq() > desc.model.n_joints() {
            q[2] += args.drop;
        }
        sim.set_state(&q, &nalgebra::DVector::zeros(desc.model.nv()))?;
    }
    let opts = EpisodeOptions {
        record_every: if args.gif.is_some() { 10 } else { 0 },
        grace_s: if args.drop > 0.0 { 1.0 } else { 0.0 },
        ..EpisodeOptions::for_robot(&desc, args.seconds)
    };
    let outcome = run_episode(&mut sim, controller.as_controller(), &opts)?;
    let gif = match &args.gif {
        Some(path) => Some(draw_gif(&desc, &outcome, path, &args.controller)?),
        None => None,
    };
    let mut report = json!({
        "robot": desc.name,
        "controller": args.controller,
        "backend": args.backend.name(),
        "gait": args.gait,
        "seconds": args.seconds,
        "survived_s": outcome.survived_s,
        "survived": outcome.survived(),
        "termination": outcome.termination.map(|r| r.as_str()),
        "message": outcome.message,
        "commanded_velocity": [args.vx, args.vy, args.yaw_rate],
        "mean_velocity": outcome.mean_velocity,
        "velocity_error": outcome.velocity_error([args.vx, args.vy]),
        "base_height": outcome.base_height,
        "base_height_drift": outcome.base_height_drift,
        "max_foot_slip": outcome.max_foot_slip,
        "gif": gif.map(|(p, n)| json!({"path": p.display().to_string(), "frames": n})),
    });
    if let Some(stats) = controller.stats() {
        report["controller_stats"] = stats;
    }
    if args.json {
        writeln!(
            out,
            "{}",
            serde_json::to_string_pretty(&report).map_err(|e| CliError::Input(e.to_string()))?
        )?;
    } else {
        let status = match outcome.termination {
            None => "survived".to_string(),
            Some(r) => format!("terminated ({r})"),
        };
        writeln!(
            out,
            "{} / {} ({} physics): {} after {:.3} s of {:.1} s",
            desc.name, args.controller, args.backend, status, outcome.survived_s, args.seconds
        )?;
        writeln!(
            out,
            "  commanded v = ({:+.3}, {:+.3}) m/s, achieved mean v = ({:+.3}, {:+.3}) m/s",
            args.vx, args.vy, outcome.mean_velocity[0], outcome.mean_velocity[1]
        )?;
        writeln!(
            out,
            "  base height {:.4} → {:.4} m, drift {:.2} mm, max foot slip {:.2} mm",
            outcome.base_height[0],
            outcome.base_height[1],
            outcome.base_height_drift * 1e3,
            outcome.max_foot_slip * 1e3
        )?;
        if let Some(m) = &outcome.message {
            writeln!(out, "  why: {m}")?;
        }
        if let Some(stats) = report.get("controller_stats") {
            writeln!(out, "  controller: {stats}")?;
        }
        if let Some(g) = report.get("gif").filter(|g| !g.is_null()) {
            writeln!(out, "  animation: {}", g["path"])?;
        }
    }
    Ok(())
}

/// Stick figure: body origins joined parent to child, plus the feet.
fn draw_gif(
    desc: &RobotDescription,
    outcome: &EpisodeOutcome,
    path: &Path,
    controller: &str,
) -> Result<(PathBuf, usize), CliError> {
    let model = &desc.model;
    let mut parents: Vec<Option<usize>> = model.links().iter().map(|l| l.parent).collect();
    let n_bodies = parents.len();
    let mut feet = Vec::new();
    for f in &desc.foot_frames {
        parents.push(Some(model.frame(*f).body));
        feet.push(parents.len() - 1);
    }
    let segments = segments_from_parents(&parents);
    let mut data = model.new_data();
    let frames = outcome
        .trace
        .iter()
        .map(|s| {
            let q = nalgebra::DVector::from_column_slice(&s.q);
            robot::forward_kinematics(model, &mut data, &q);
            let mut points: Vec<[f64; 3]> = (0..n_bodies)
                .map(|b| {
                    let p = data.body_placement(b).translation.vector;
                    [p.x, p.y, p.z]
                })
                .collect();
            points.extend(s.feet.iter().copied());
            StickFrame {
                t: s.t,
                points,
                contacts: s.contact.clone(),
            }
        })
        .collect();
    let anim = StickFigureAnimation {
        title: format!("{} — {}", desc.name, controller),
        segments,
        feet,
        base: 0,
        frames,
    };
    Ok(write_stick_figure_gif(&anim, path, &GifOptions::default())?)
}
