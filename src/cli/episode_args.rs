//! The flags of `gaitlab episode`, checked as clap parses them.

use std::path::PathBuf;
use std::str::FromStr;

use clap::Args;

use crate::sim::Backend;

/// Arguments of `gaitlab episode`.
#[derive(Debug, Clone, Args)]
pub struct EpisodeArgs {
    /// Robot: a name under `robots/` (go2, bolt) or a robot folder.
    #[arg(long)]
    pub robot: String,
    /// Controller: `stand` (PD hold with static feed-forward), `expert`, or `policy` (needs
    /// `--policy`).
    #[arg(long, default_value = "stand")]
    pub controller: String,
    /// A trained policy: a train stage's output folder or its copy
    /// `results/<experiment>/policies/<goal>_seed<s>`.
    #[arg(long)]
    pub policy: Option<PathBuf>,
    /// With `--controller policy`: run the expert on every state the policy visits and report
    /// the torque gap (the on-policy imitation error) per 0.25 s.
    #[arg(long)]
    pub shadow_expert: bool,
    /// With `--controller policy`: the expert drives and the policy only shadows it (the
    /// off-policy imitation error on the expert's own states).
    #[arg(long)]
    pub expert_drives: bool,
    /// Gait for the expert (go2: trot, jump, stand; bolt: walk, run).
    #[arg(long)]
    pub gait: Option<String>,
    /// Commanded forward velocity, m/s.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, value_parser = finite)]
    pub vx: f64,
    /// Commanded lateral velocity, m/s.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, value_parser = finite)]
    pub vy: f64,
    /// Commanded yaw rate, rad/s.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, value_parser = finite)]
    pub yaw_rate: f64,
    /// Episode length, s.
    #[arg(long, default_value_t = 10.0, value_parser = finite)]
    pub seconds: f64,
    /// Gait switches `t:gait,t:gait` (e.g. `4.0:jump,7.5:trot`).
    #[arg(long)]
    pub switch: Option<String>,
    /// Push `link:t:fx,fy,fz:duration` (repeatable).
    #[arg(long = "push")]
    pub pushes: Vec<String>,
    /// Start this far above the nominal base height, m (a drop test).
    #[arg(long, default_value_t = 0.0, value_parser = finite)]
    pub drop: f64,
    /// Write a stick-figure animation (side and top view) here.
    #[arg(long)]
    pub gif: Option<PathBuf>,
    /// Physics backend: `native` (the project's own dynamics, what both robots' experiments run
    /// on, so a policy episode here reproduces its eval stage) or `rapier` (the reference).
    #[arg(long, default_value = "native", value_parser = Backend::from_str)]
    pub backend: Backend,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
}

/// A number flag: a command of `nan` or `inf` would run an episode the expert cannot track.
fn finite(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(x) => Err(format!("expected a finite number, got {x}")),
        Err(_) => Err(format!("expected a number, got `{text}`")),
    }
}
