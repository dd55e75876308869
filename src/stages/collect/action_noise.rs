//! Piecewise-constant Gaussian noise on the torques the expert applies during collection.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::config::schema::ActionNoise;

/// Per-joint torque noise, resampled every `hold` ticks from its own seeded stream.
pub struct TorqueNoise {
    sigma: Vec<f64>,
    hold: usize,
    tick: usize,
    current: Vec<f64>,
    rng: ChaCha8Rng,
}

impl TorqueNoise {
    /// Noise for joints with `torque_limits`, or `None` when the section turns it off.
    pub fn new(
        section: &ActionNoise,
        torque_limits: &[f64],
        control_dt: f64,
        seed: u64,
    ) -> Option<Self> {
        if section.torque_fraction <= 0.0 {
            return None;
        }
        Some(Self {
            sigma: torque_limits
                .iter()
                .map(|l| l * section.torque_fraction)
                .collect(),
            hold: ((section.hold_s / control_dt).round() as usize).max(1),
            tick: 0,
            current: vec![0.0; torque_limits.len()],
            rng: ChaCha8Rng::seed_from_u64(seed),
        })
    }

    /// Adds the current noise sample to `torques` (resampling when the hold ends).
    pub fn apply(&mut self, torques: &mut [f64]) {
        if self.tick.is_multiple_of(self.hold) {
            for (c, s) in self.current.iter_mut().zip(&self.sigma) {
                *c = match Normal::new(0.0, *s) {
                    Ok(n) => n.sample(&mut self.rng),
                    Err(_) => 0.0,
                };
            }
        }
        self.tick += 1;
        for (t, c) in torques.iter_mut().zip(&self.current) {
            *t += c;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn off_by_default_and_held_between_resamples() {
        assert!(TorqueNoise::new(&ActionNoise::default(), &[10.0], 0.001, 1).is_none());
        let section = ActionNoise {
            torque_fraction: 0.1,
            hold_s: 0.005,
        };
        let mut n = TorqueNoise::new(&section, &[10.0, 40.0], 0.001, 3).unwrap();
        let mut seen = Vec::new();
        for _ in 0..2000 {
            let mut t = [0.0, 0.0];
            n.apply(&mut t);
            seen.push(t);
        }
        // Held for 5 ticks, then a new sample.
        assert!(seen[..5].iter().all(|t| t == &seen[0]));
        assert_ne!(seen[5], seen[4]);
        // Standard deviation is the fraction of each joint's limit.
        for (j, want) in [(0, 1.0), (1, 4.0)] {
            let xs: Vec<f64> = seen.iter().step_by(5).map(|t| t[j]).collect();
            let m = xs.iter().sum::<f64>() / xs.len() as f64;
            let sd = (xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / xs.len() as f64).sqrt();
            assert!(
                (sd - want).abs() < 0.15 * want,
                "joint {j}: sd {sd}, want {want}"
            );
        }
    }
}
