//! Seeded trot → jump → trot switching trials (issue 4): each trial draws a first switch time
//! `t1 ~ U(1.5, 4.5)` to jump, a second `t2 ~ U(5.5, 8.5)` back to trot and an in-range command
//! `vx ~ U(-0.1, 0.5)`, `vy ~ U(-0.3, 0.3)`, then runs a 10 s expert episode.
//!
//! Trial `i` of a set with base seed `s` draws from its own ChaCha8 stream seeded with `s + i`,
//! so any single trial is reproducible on its own.

use std::sync::Arc;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::gait::Gait;
use crate::robot::RobotDescription;
use crate::sim::SimOptions;

use super::controller::ExpertConfig;
use super::foothold::VelocityCommand;
use super::grid::{run_expert_episode, ExpertEpisode, ExpertEpisodeResult, GridError};

/// One drawn switching trial.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwitchTrial {
    /// Seed of this trial's random stream.
    pub seed: u64,
    /// Request time of the switch to jump (s).
    pub t1: f64,
    /// Request time of the switch back to trot (s).
    pub t2: f64,
    /// Commanded velocity (constant over the episode).
    pub cmd: VelocityCommand,
}

impl SwitchTrial {
    /// Draws the trial of stream seed `seed`.
    pub fn draw(seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let t1 = rng.gen_range(1.5..4.5);
        let t2 = rng.gen_range(5.5..8.5);
        let vx = rng.gen_range(-0.1..0.5);
        let vy = rng.gen_range(-0.3..0.3);
        Self {
            seed,
            t1,
            t2,
            cmd: VelocityCommand {
                vx,
                vy,
                yaw_rate: 0.0,
            },
        }
    }

    /// The expert episode of this trial, `seconds` long.
    pub fn episode(&self, seconds: f64) -> ExpertEpisode {
        ExpertEpisode {
            gait: Gait::trot(),
            cmd: self.cmd,
            seconds,
            switches: vec![(self.t1, Gait::jump()), (self.t2, Gait::trot())],
            pushes: Vec::new(),
        }
    }
}

/// `n` trials with stream seeds `seed, seed + 1, …`.
pub fn draw_trials(seed: u64, n: usize) -> Vec<SwitchTrial> {
    (0..n as u64).map(|i| SwitchTrial::draw(seed + i)).collect()
}

/// Results of a set of switching trials.
#[derive(Debug, Clone, PartialEq)]
pub struct SwitchSummary {
    /// Each trial with its episode result.
    pub results: Vec<(SwitchTrial, ExpertEpisodeResult)>,
}

impl SwitchSummary {
    /// Trials that ran to the end.
    pub fn survived(&self) -> usize {
        self.results.iter().filter(|(_, r)| r.survived).count()
    }

    /// A markdown table (seed, t1, t2, command, survived s, reason) and the survival count.
    pub fn to_markdown(&self) -> String {
        let mut s = String::from(
            "| seed | t1 s | t2 s | vx | vy | survived s | reason | mean vx | mean vy |\n|---|---|---|---|---|---|---|---|---|\n",
        );
        for (t, r) in &self.results {
            s += &format!(
                "| {} | {:.2} | {:.2} | {:.3} | {:.3} | {:.2} | {} | {:.3} | {:.3} |\n",
                t.seed,
                t.t1,
                t.t2,
                t.cmd.vx,
                t.cmd.vy,
                r.survived_s,
                r.termination.as_deref().unwrap_or("-"),
                r.mean_velocity[0],
                r.mean_velocity[1],
            );
        }
        let solves: usize = self.results.iter().map(|(_, r)| r.mpc.solves).sum();
        let failures: usize = self.results.iter().map(|(_, r)| r.mpc.failures).sum();
        s += &format!(
            "\nsurvived {}/{} trials ({failures} failed MPC solves of {solves})\n",
            self.survived(),
            self.results.len()
        );
        s
    }
}

/// Runs every trial for `seconds`, in parallel (rayon).
pub fn run_switch_trials(
    desc: &Arc<RobotDescription>,
    cfg: &ExpertConfig,
    sim_options: &SimOptions,
    trials: &[SwitchTrial],
    seconds: f64,
) -> Result<SwitchSummary, GridError> {
    let results: Result<Vec<_>, GridError> = trials
        .par_iter()
        .map(|t| run_expert_episode(desc, cfg, sim_options, &t.episode(seconds)).map(|r| (*t, r)))
        .collect();
    Ok(SwitchSummary { results: results? })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trials_are_reproducible_and_in_range() {
        let a = draw_trials(7, 20);
        assert_eq!(a, draw_trials(7, 20));
        assert_eq!(a[3], SwitchTrial::draw(10));
        for t in &a {
            assert!((1.5..4.5).contains(&t.t1) && (5.5..8.5).contains(&t.t2));
            assert!((-0.1..0.5).contains(&t.cmd.vx) && (-0.3..0.3).contains(&t.cmd.vy));
        }
        assert_ne!(a[0], a[1]);
    }
}
