//! The expert's command grid: episodes at evenly spaced forward velocities per gait, with
//! survival and velocity-tracking error.

use std::sync::Arc;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::controller::{BipedDcmExpert, BipedExpertOptions, GaitCommand};
use super::error::BipedError;
use super::gait::BipedGait;
use crate::robot::RobotDescription;
use crate::sim::{
    run_episode, EpisodeOptions, EpisodeOutcome, SimOptions, Simulator, TerminationLimits,
};

/// One grid cell's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridRow {
    /// Gait.
    pub gait: BipedGait,
    /// Commanded forward velocity, m/s.
    pub vx: f64,
    /// Time survived, s.
    pub survived_s: f64,
    /// Whether the episode ran to its end.
    pub survived: bool,
    /// Mean forward velocity over the survived time, m/s.
    pub mean_vx: f64,
    /// |mean vx − command|, m/s.
    pub velocity_error: f64,
    /// Why it ended early, if it did.
    pub termination: Option<String>,
}

/// `n` commands evenly spaced over [lo, hi] (the paper's 23 over [−1.0, 1.2]).
pub fn grid_commands(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if n <= 1 {
        return vec![lo];
    }
    (0..n)
        .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
        .collect()
}

/// Runs the expert from the nominal pose through a command schedule for `seconds`.
pub fn run_expert_episode(
    desc: &Arc<RobotDescription>,
    options: &BipedExpertOptions,
    schedule: Vec<GaitCommand>,
    seconds: f64,
) -> Result<EpisodeOutcome, BipedError> {
    let mut sim = Simulator::new(desc.clone(), SimOptions::default())?;
    let q = desc.nominal_q();
    sim.set_state(&q, &nalgebra::DVector::zeros(desc.model.nv()))?;
    let mut expert = BipedDcmExpert::new(desc, options.clone(), schedule)?;
    let opts = EpisodeOptions {
        seconds,
        control_dt: desc.control_dt,
        limits: TerminationLimits::from_description(desc),
        ..Default::default()
    };
    Ok(run_episode(&mut sim, &mut expert, &opts)?)
}

/// Runs one episode per (gait, vx) with vy = 0, in parallel.
pub fn run_grid(
    desc: &Arc<RobotDescription>,
    options: &BipedExpertOptions,
    gaits: &[BipedGait],
    commands: &[f64],
    seconds: f64,
) -> Result<Vec<GridRow>, BipedError> {
    let cells: Vec<(BipedGait, f64)> = gaits
        .iter()
        .flat_map(|&g| commands.iter().map(move |&v| (g, v)))
        .collect();
    cells
        .par_iter()
        .map(|&(gait, vx)| {
            let schedule = vec![GaitCommand {
                t: 0.0,
                gait,
                vx,
                vy: 0.0,
            }];
            let out = run_expert_episode(desc, options, schedule, seconds)?;
            Ok(GridRow {
                gait,
                vx,
                survived_s: out.survived_s,
                survived: out.survived(),
                mean_vx: out.mean_velocity[0],
                velocity_error: (out.mean_velocity[0] - vx).abs(),
                termination: out.termination.map(|r| r.as_str().to_string()),
            })
        })
        .collect()
}
