//! Velocity-grid evaluation of the expert: one episode per (vx, vy) cell, in parallel.
//!
//! The integrator wires [`run_grid`] to a CLI / xtask command; [`GridSummary`] holds the
//! per-gait numbers issue 4 asks for (survival rate, mean velocity error).

use std::sync::Arc;

use rayon::prelude::*;

use crate::gait::Gait;
use crate::robot::RobotDescription;
use crate::sim::{run_episode, EpisodeOptions, Push, SimOptions, Simulator};

use super::controller::{ExpertConfig, ExpertError, QuadrupedMpcExpert};
use super::foothold::VelocityCommand;
use crate::expert::solve_times::SolveStats;

/// Settings of one expert episode.
#[derive(Debug, Clone, PartialEq)]
pub struct ExpertEpisode {
    /// Gait at the start.
    pub gait: Gait,
    /// Commanded velocity.
    pub cmd: VelocityCommand,
    /// Episode length (s).
    pub seconds: f64,
    /// Gait switches (request time, gait).
    pub switches: Vec<(f64, Gait)>,
    /// External pushes.
    pub pushes: Vec<Push>,
}

/// What one expert episode gave.
#[derive(Debug, Clone, PartialEq)]
pub struct ExpertEpisodeResult {
    /// Commanded velocity.
    pub cmd: VelocityCommand,
    /// Survived time (s).
    pub survived_s: f64,
    /// Whether it ran to the end.
    pub survived: bool,
    /// Termination reason, if any.
    pub termination: Option<String>,
    /// Mean base velocity (world x, y) over the episode (m/s).
    pub mean_velocity: [f64; 2],
    /// ‖mean velocity − commanded velocity‖ (m/s); the heading stays near 0 on the grid.
    pub velocity_error: f64,
    /// MPC solve-time statistics.
    pub mpc: SolveStats,
    /// Wall time of the episode (s).
    pub wall_s: f64,
}

/// Errors of expert episodes.
#[derive(Debug, thiserror::Error)]
pub enum GridError {
    /// The expert could not be built.
    #[error(transparent)]
    Expert(#[from] ExpertError),
    /// The simulation failed.
    #[error("simulation: {0}")]
    Sim(#[from] crate::sim::SimError),
}

/// Runs one expert episode from the robot's nominal pose.
pub fn run_expert_episode(
    desc: &Arc<RobotDescription>,
    cfg: &ExpertConfig,
    sim_options: &SimOptions,
    ep: &ExpertEpisode,
) -> Result<ExpertEpisodeResult, GridError> {
    let start = std::time::Instant::now();
    let mut sim = Simulator::new(desc.clone(), sim_options.clone())?;
    if !ep.pushes.is_empty() {
        sim.set_pushes(ep.pushes.clone())?;
    }
    let mut expert = QuadrupedMpcExpert::new(desc.clone(), cfg.clone(), ep.gait.clone(), ep.cmd)?;
    for (t, g) in &ep.switches {
        expert.schedule_switch(*t, g.clone())?;
    }
    // The robot's own limits, as the eval stage judges the expert (Go2's equal the defaults).
    let opts = EpisodeOptions::for_robot(desc, ep.seconds);
    let out = run_episode(&mut sim, &mut expert, &opts)?;
    Ok(ExpertEpisodeResult {
        cmd: ep.cmd,
        survived_s: out.survived_s,
        survived: out.survived(),
        termination: out.termination.map(|r| r.as_str().to_string()),
        mean_velocity: out.mean_velocity,
        velocity_error: out.velocity_error([ep.cmd.vx, ep.cmd.vy]),
        mpc: expert.mpc_stats(),
        wall_s: start.elapsed().as_secs_f64(),
    })
}

/// Per-gait summary of a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct GridSummary {
    /// Gait name.
    pub gait: String,
    /// Cells run.
    pub cells: usize,
    /// Fraction of cells that survived the full episode.
    pub survival_rate: f64,
    /// Mean velocity error over surviving cells (m/s).
    pub mean_velocity_error: f64,
    /// Largest velocity error over surviving cells (m/s).
    pub max_velocity_error: f64,
    /// All cells, row-major over (vx, vy).
    pub results: Vec<ExpertEpisodeResult>,
}

/// `n` evenly spaced values from `lo` to `hi` inclusive.
pub fn linspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    match n {
        0 => Vec::new(),
        1 => vec![0.5 * (lo + hi)],
        _ => (0..n)
            .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
            .collect(),
    }
}

/// Runs `gait` on every (vx, vy) cell for `seconds`, cells in parallel (rayon).
pub fn run_grid(
    desc: &Arc<RobotDescription>,
    cfg: &ExpertConfig,
    sim_options: &SimOptions,
    gait: &Gait,
    vx: &[f64],
    vy: &[f64],
    seconds: f64,
) -> Result<GridSummary, GridError> {
    let cells: Vec<(f64, f64)> = vx
        .iter()
        .flat_map(|&x| vy.iter().map(move |&y| (x, y)))
        .collect();
    let results: Result<Vec<_>, GridError> = cells
        .par_iter()
        .map(|&(x, y)| {
            let ep = ExpertEpisode {
                gait: gait.clone(),
                cmd: VelocityCommand {
                    vx: x,
                    vy: y,
                    yaw_rate: 0.0,
                },
                seconds,
                switches: Vec::new(),
                pushes: Vec::new(),
            };
            run_expert_episode(desc, cfg, sim_options, &ep)
        })
        .collect();
    let results = results?;
    let alive: Vec<&ExpertEpisodeResult> = results.iter().filter(|r| r.survived).collect();
    let n_alive = alive.len();
    Ok(GridSummary {
        gait: gait.name.clone(),
        cells: results.len(),
        survival_rate: n_alive as f64 / results.len().max(1) as f64,
        mean_velocity_error: alive.iter().map(|r| r.velocity_error).sum::<f64>()
            / n_alive.max(1) as f64,
        max_velocity_error: alive.iter().map(|r| r.velocity_error).fold(0.0, f64::max),
        results,
    })
}

impl GridSummary {
    /// A markdown table of the grid: one row per cell.
    pub fn to_markdown(&self) -> String {
        let mut s = format!(
            "gait `{}`: {} cells, survival {:.0} %, mean |v error| {:.3} m/s, max {:.3} m/s, {} failed MPC solves\n\n| vx | vy | survived s | mean vx | mean vy | error | MPC median ms | MPC p99 ms |\n|---|---|---|---|---|---|---|---|\n",
            self.gait,
            self.cells,
            100.0 * self.survival_rate,
            self.mean_velocity_error,
            self.max_velocity_error,
            self.results.iter().map(|r| r.mpc.failures).sum::<usize>()
        );
        for r in &self.results {
            s += &format!(
                "| {:.2} | {:.2} | {:.2} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} |\n",
                r.cmd.vx,
                r.cmd.vy,
                r.survived_s,
                r.mean_velocity[0],
                r.mean_velocity[1],
                r.velocity_error,
                r.mpc.median_ms,
                r.mpc.p99_ms
            );
        }
        s
    }
}
