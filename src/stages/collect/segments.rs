//! The rollout distribution of the paper's Table II: each rollout is a sequence of
//! (vx, vy, T_dur, gait) tuples sampled uniformly and categorically.

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::config::schema::RolloutSection;

/// One commanded segment of a rollout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    /// Commanded forward velocity, m/s.
    pub vx: f64,
    /// Commanded lateral velocity, m/s.
    pub vy: f64,
    /// Duration, s.
    pub duration: f64,
    /// Gait name.
    pub gait: String,
}

/// Samples `segments_per_rollout` segments.
pub fn sample_segments(rollout: &RolloutSection, rng: &mut impl Rng) -> Vec<Segment> {
    let gaits: Vec<(&String, f64)> = rollout.gaits.iter().map(|(g, w)| (g, *w)).collect();
    let total: f64 = gaits.iter().map(|(_, w)| w).sum();
    (0..rollout.segments_per_rollout)
        .map(|_| {
            let u = |r: [f64; 2], rng: &mut dyn rand::RngCore| {
                if r[1] > r[0] {
                    r[0] + (r[1] - r[0]) * rng.gen::<f64>()
                } else {
                    r[0]
                }
            };
            let vx = u(rollout.vx, rng);
            let vy = u(rollout.vy, rng);
            let duration = u(rollout.duration, rng);
            let mut pick = rng.gen::<f64>() * total;
            let mut gait = gaits.last().map(|(g, _)| (*g).clone()).unwrap_or_default();
            for (g, w) in &gaits {
                if pick < *w {
                    gait = (*g).clone();
                    break;
                }
                pick -= w;
            }
            Segment {
                vx,
                vy,
                duration,
                gait,
            }
        })
        .collect()
}

/// The segment active at time `t` since the rollout start (the last one past the end).
pub fn segment_at(segments: &[Segment], t: f64) -> usize {
    let mut end = 0.0;
    for (i, s) in segments.iter().enumerate() {
        end += s.duration;
        if t < end {
            return i;
        }
    }
    segments.len().saturating_sub(1)
}

/// Total duration of a rollout, s.
pub fn total_duration(segments: &[Segment]) -> f64 {
    segments.iter().map(|s| s.duration).sum()
}
