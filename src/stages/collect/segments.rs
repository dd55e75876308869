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

/// Samples `segments_per_rollout` segments. A segment after the first keeps the previous one's
/// velocity with probability `hold_velocity`; the extra draw is made only when that is above 0,
/// so distributions without it sample exactly as before it existed.
pub fn sample_segments(rollout: &RolloutSection, rng: &mut impl Rng) -> Vec<Segment> {
    let gaits: Vec<(&String, f64)> = rollout.gaits.iter().map(|(g, w)| (g, *w)).collect();
    let total: f64 = gaits.iter().map(|(_, w)| w).sum();
    let mut segments: Vec<Segment> = Vec::new();
    for _ in 0..rollout.segments_per_rollout {
        let u = |r: [f64; 2], rng: &mut dyn rand::RngCore| {
            if r[1] > r[0] {
                r[0] + (r[1] - r[0]) * rng.gen::<f64>()
            } else {
                r[0]
            }
        };
        let held = match segments.last() {
            Some(prev)
                if rollout.hold_velocity > 0.0 && rng.gen::<f64>() < rollout.hold_velocity =>
            {
                Some((prev.vx, prev.vy))
            }
            _ => None,
        };
        let (vx, vy) = match held {
            Some(v) => v,
            None => (u(rollout.vx, rng), u(rollout.vy, rng)),
        };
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
        segments.push(Segment {
            vx,
            vy,
            duration,
            gait,
        });
    }
    segments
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn biped(hold: f64) -> RolloutSection {
        RolloutSection {
            segments_per_rollout: 5,
            vx: [-1.0, 1.2],
            vy: [0.0, 0.0],
            gaits: [("walk".to_string(), 1.0), ("run".to_string(), 1.0)].into(),
            hold_velocity: hold,
            ..RolloutSection::default()
        }
    }

    #[test]
    fn held_velocity_repeats_the_previous_segment_at_the_set_rate() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (mut held, mut boundaries, mut held_switches) = (0, 0, 0);
        for _ in 0..2000 {
            let s = sample_segments(&biped(0.5), &mut rng);
            assert_eq!(s.len(), 5);
            for w in s.windows(2) {
                boundaries += 1;
                if w[1].vx == w[0].vx {
                    held += 1;
                    held_switches += (w[1].gait != w[0].gait) as u32;
                }
                assert!((-1.0..=1.2).contains(&w[1].vx));
            }
        }
        let rate = held as f64 / boundaries as f64;
        assert!((rate - 0.5).abs() < 0.02, "held {rate}");
        // Half the held boundaries switch gait (two gaits of equal weight).
        let switch_rate = held_switches as f64 / held as f64;
        assert!((switch_rate - 0.5).abs() < 0.03, "switches {switch_rate}");
    }

    #[test]
    fn no_hold_never_repeats_a_velocity() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..500 {
            let s = sample_segments(&biped(0.0), &mut rng);
            assert!(s.windows(2).all(|w| w[1].vx != w[0].vx));
        }
    }
}
