//! The expert's command grid: episodes at evenly spaced forward velocities per gait, with
//! survival and velocity-tracking error.

use std::sync::Arc;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::controller::{BipedDcmExpert, BipedExpertOptions, GaitCommand};
use super::error::BipedError;
use super::gait::BipedGait;
use crate::robot::RobotDescription;
use crate::sim::{run_episode, EpisodeOptions, EpisodeOutcome, SimOptions, Simulator};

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
    /// ‖(mean vx, mean vy) − (command, 0)‖, m/s (lateral drift counts).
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

/// Runs the expert from the nominal pose through a command schedule for `seconds`, on the
/// simulator `sim_options` describes (backend, step).
pub fn run_expert_episode(
    desc: &Arc<RobotDescription>,
    options: &BipedExpertOptions,
    sim_options: &SimOptions,
    schedule: Vec<GaitCommand>,
    seconds: f64,
) -> Result<EpisodeOutcome, BipedError> {
    let mut sim = Simulator::new(desc.clone(), sim_options.clone())?;
    let q = desc.nominal_q();
    sim.set_state(&q, &nalgebra::DVector::zeros(desc.model.nv()))?;
    let mut expert = BipedDcmExpert::new(desc, options.clone(), schedule)?;
    let opts = EpisodeOptions::for_robot(desc, seconds);
    Ok(run_episode(&mut sim, &mut expert, &opts)?)
}

/// Runs one episode per (gait, vx) with vy = 0, in parallel.
pub fn run_grid(
    desc: &Arc<RobotDescription>,
    options: &BipedExpertOptions,
    sim_options: &SimOptions,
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
            let out = run_expert_episode(desc, options, sim_options, schedule, seconds)?;
            Ok(GridRow {
                gait,
                vx,
                survived_s: out.survived_s,
                survived: out.survived(),
                mean_vx: out.mean_velocity[0],
                velocity_error: out.velocity_error([vx, 0.0]),
                termination: out.termination.map(|r| r.as_str().to_string()),
            })
        })
        .collect()
}

/// One seeded multi-segment episode's result (`switch_sequences`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SequenceRow {
    /// Seed of the sampled sequence.
    pub seed: u64,
    /// The sampled segments.
    pub schedule: Vec<GaitCommand>,
    /// Total commanded time, s.
    pub seconds: f64,
    /// Time survived, s.
    pub survived_s: f64,
    /// Whether the episode ran to its end.
    pub survived: bool,
    /// Gait switches inside the sequence.
    pub switches: usize,
    /// Why it ended early, if it did.
    pub termination: Option<String>,
}

/// A Table II biped sequence: `n` segments with vx ~ U(vx), T ~ U(duration), gait uniform
/// over walk/run, vy = 0.
pub fn sample_sequence(seed: u64, n: usize, vx: [f64; 2], duration: [f64; 2]) -> Vec<GaitCommand> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut t = 0.0;
    (0..n)
        .map(|_| {
            let c = GaitCommand {
                t,
                vx: rng.gen_range(vx[0]..=vx[1]),
                vy: 0.0,
                gait: if rng.gen_bool(0.5) {
                    BipedGait::Walk
                } else {
                    BipedGait::Run
                },
            };
            t += rng.gen_range(duration[0]..=duration[1]);
            c
        })
        .collect()
}

/// Runs the seeded sequences (`seeds`) of `n` segments each, in parallel; each episode lasts
/// until the end of its last segment.
pub fn switch_sequences(
    desc: &Arc<RobotDescription>,
    options: &BipedExpertOptions,
    sim_options: &SimOptions,
    seeds: &[u64],
    n: usize,
    vx: [f64; 2],
    duration: [f64; 2],
) -> Result<Vec<SequenceRow>, BipedError> {
    seeds
        .par_iter()
        .map(|&seed| {
            let schedule = sample_sequence(seed, n, vx, duration);
            // The end of the last segment: its start plus one more sampled duration.
            let mut rng_end = sample_sequence(seed, n + 1, vx, duration);
            let seconds = rng_end.pop().map(|c| c.t).unwrap_or(1.0);
            let switches = schedule
                .windows(2)
                .filter(|w| w[0].gait != w[1].gait)
                .count();
            let out = run_expert_episode(desc, options, sim_options, schedule.clone(), seconds)?;
            Ok(SequenceRow {
                seed,
                schedule,
                seconds,
                survived_s: out.survived_s,
                survived: out.survived(),
                switches,
                termination: out.termination.map(|r| r.as_str().to_string()),
            })
        })
        .collect()
}

/// One direction of the polar walk (`polar_walk`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolarRow {
    /// Command direction in the heading frame, degrees (0 = forward, 90 = left).
    pub direction_deg: f64,
    /// Commanded (vx, vy), m/s.
    pub command: [f64; 2],
    /// Achieved mean (vx, vy) over the episode (world = initial heading frame), m/s.
    pub achieved: [f64; 2],
    /// Time survived, s.
    pub survived_s: f64,
    /// Whether the episode ran to its end.
    pub survived: bool,
    /// Why it ended early, if it did.
    pub termination: Option<String>,
}

/// Walks at `speed` in `n` evenly spaced directions for `seconds` each, in parallel.
pub fn polar_walk(
    desc: &Arc<RobotDescription>,
    options: &BipedExpertOptions,
    sim_options: &SimOptions,
    speed: f64,
    n: usize,
    seconds: f64,
) -> Result<Vec<PolarRow>, BipedError> {
    (0..n)
        .into_par_iter()
        .map(|i| {
            let deg = 360.0 * i as f64 / n as f64;
            let (s, c) = deg.to_radians().sin_cos();
            let command = [speed * c, speed * s];
            let schedule = vec![GaitCommand {
                t: 0.0,
                gait: BipedGait::Walk,
                vx: command[0],
                vy: command[1],
            }];
            let out = run_expert_episode(desc, options, sim_options, schedule, seconds)?;
            Ok(PolarRow {
                direction_deg: deg,
                command,
                achieved: out.mean_velocity,
                survived_s: out.survived_s,
                survived: out.survived(),
                termination: out.termination.map(|r| r.as_str().to_string()),
            })
        })
        .collect()
}
