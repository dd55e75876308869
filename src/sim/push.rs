//! External pushes: a constant force on a named link for a time window.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// A force applied at a link's centre of mass from `start` for `duration` seconds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Push {
    /// Name of the link (URDF link name) that receives the force.
    pub link: String,
    /// Start time in seconds since the episode start.
    pub start: f64,
    /// How long the force lasts, in seconds.
    pub duration: f64,
    /// Force in world axes, in newtons.
    pub force: [f64; 3],
}

impl Push {
    /// Whether the push acts at time `t`.
    pub fn active(&self, t: f64) -> bool {
        t >= self.start && t < self.start + self.duration
    }

    /// The force as a vector.
    pub fn force_vector(&self) -> Vector3<f64> {
        Vector3::new(self.force[0], self.force[1], self.force[2])
    }

    /// Parses the CLI form `link:t:fx,fy,fz:duration`.
    pub fn parse(text: &str) -> Result<Self, String> {
        let parts: Vec<&str> = text.split(':').collect();
        if parts.len() != 4 {
            return Err(format!(
                "push `{text}`: expected `link:t:fx,fy,fz:duration`, got {} field(s)",
                parts.len()
            ));
        }
        let num = |s: &str, what: &str| -> Result<f64, String> {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("push `{text}`: {what} `{s}` is not a finite number"))
        };
        let f: Vec<&str> = parts[2].split(',').collect();
        if f.len() != 3 {
            return Err(format!(
                "push `{text}`: force must be fx,fy,fz, got `{}`",
                parts[2]
            ));
        }
        let push = Push {
            link: parts[0].to_string(),
            start: num(parts[1], "start time")?,
            duration: num(parts[3], "duration")?,
            force: [num(f[0], "fx")?, num(f[1], "fy")?, num(f[2], "fz")?],
        };
        if push.duration < 0.0 || push.start < 0.0 {
            return Err(format!("push `{text}`: start and duration must be >= 0"));
        }
        Ok(push)
    }
}

/// The CLI form [`Push::parse`] reads, `link:t:fx,fy,fz:duration`, with every number in its
/// shortest exact decimal form, so the printed push parses back to the same push.
impl std::fmt::Display for Push {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let [fx, fy, fz] = self.force;
        write!(
            f,
            "{}:{}:{fx},{fy},{fz}:{}",
            self.link, self.start, self.duration
        )
    }
}

/// How often random pushes come.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PushRate {
    /// In each second of simulated time, one push with this probability, at a uniform instant
    /// of that second.
    PerSecond(f64),
    /// One push per episode with this probability, at a uniform instant of the episode
    /// (upstream's Bolt data: half of the rollouts pushed once).
    PerEpisode(f64),
}

/// In which directions random pushes point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PushDirection {
    /// Uniform on the horizontal circle.
    Horizontal,
    /// Uniform on the unit sphere.
    Spherical,
}

/// A distribution of random pushes: when, how strong, how long and which way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PushDistribution {
    /// How often pushes come.
    pub rate: PushRate,
    /// Force magnitude range `[lo, hi]`, N, uniform (`lo == hi`: fixed).
    pub force_n: [f64; 2],
    /// Duration range `[lo, hi]`, s, uniform (`lo == hi`: fixed).
    pub duration_s: [f64; 2],
    /// Direction of the force.
    pub direction: PushDirection,
}

impl PushDistribution {
    /// One push drawn at `start`. The draw order (angle, then magnitude and duration only where
    /// their range is open) keeps fixed-magnitude schedules identical to earlier releases.
    fn draw<R: rand::Rng + ?Sized>(&self, link: &str, start: f64, rng: &mut R) -> Push {
        let a = rng.gen::<f64>() * std::f64::consts::TAU;
        let uniform = |r: [f64; 2], rng: &mut R| {
            if r[1] > r[0] {
                r[0] + (r[1] - r[0]) * rng.gen::<f64>()
            } else {
                r[0]
            }
        };
        let magnitude = uniform(self.force_n, rng);
        let duration = uniform(self.duration_s, rng);
        let dir = match self.direction {
            PushDirection::Horizontal => [a.cos(), a.sin(), 0.0],
            PushDirection::Spherical => {
                // Archimedes: a uniform height on [-1, 1] and a uniform angle are uniform on
                // the sphere.
                let z = 2.0 * rng.gen::<f64>() - 1.0;
                let r = (1.0 - z * z).max(0.0).sqrt();
                [r * a.cos(), r * a.sin(), z]
            }
        };
        Push {
            link: link.to_string(),
            start,
            duration,
            force: dir.map(|d| magnitude * d),
        }
    }
}

/// Random pushes on `link` between `t0` and `t_end`, drawn from `dist`.
pub fn random_pushes<R: rand::Rng + ?Sized>(
    link: &str,
    dist: &PushDistribution,
    t0: f64,
    t_end: f64,
    rng: &mut R,
) -> Vec<Push> {
    let mut out = Vec::new();
    if dist.force_n[1] <= 0.0 {
        return out;
    }
    match dist.rate {
        PushRate::PerSecond(p) if p > 0.0 => {
            let mut t = t0;
            while t < t_end {
                if rng.gen::<f64>() < p {
                    let start = t + rng.gen::<f64>();
                    out.push(dist.draw(link, start, rng));
                }
                t += 1.0;
            }
        }
        PushRate::PerEpisode(p) if p > 0.0 && t_end > t0 => {
            let pushed = rng.gen::<f64>() < p;
            if pushed {
                let start = t0 + (t_end - t0) * rng.gen::<f64>();
                out.push(dist.draw(link, start, rng));
            }
        }
        _ => {}
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_cli_push() {
        let p = Push::parse("base:2.0:0,30,0:0.1").unwrap();
        assert_eq!(p.link, "base");
        assert_eq!(p.force, [0.0, 30.0, 0.0]);
        assert!(p.active(2.05) && !p.active(2.1) && !p.active(1.99));
    }

    #[test]
    fn rejects_malformed_push() {
        assert!(Push::parse("base:2.0:0,30:0.1").is_err());
        assert!(Push::parse("base:x:0,0,0:0.1").is_err());
        assert!(Push::parse("base:1").is_err());
    }

    fn upstream() -> PushDistribution {
        PushDistribution {
            rate: PushRate::PerEpisode(0.5),
            force_n: [0.0, 10.0],
            duration_s: [0.0, 0.25],
            direction: PushDirection::Spherical,
        }
    }

    #[test]
    fn distribution_draws_stay_in_range_and_repeat_per_seed() {
        use rand::SeedableRng;
        let dist = upstream();
        let mut pushed = 0;
        for seed in 0..400u64 {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let pushes = random_pushes("base", &dist, 1.0, 6.0, &mut rng);
            let mut again = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            assert_eq!(pushes, random_pushes("base", &dist, 1.0, 6.0, &mut again));
            assert!(pushes.len() <= 1, "one push per episode at most");
            for p in &pushes {
                pushed += 1;
                let f = p.force_vector().norm();
                assert!((0.0..=10.0).contains(&f), "magnitude {f}");
                assert!((0.0..=0.25).contains(&p.duration), "{p:?}");
                assert!((1.0..6.0).contains(&p.start), "{p:?}");
            }
        }
        // Half of the episodes, within sampling noise (sd 10 of 400).
        assert!((160..=240).contains(&pushed), "{pushed} of 400 pushed");
    }

    #[test]
    fn spherical_pushes_point_up_and_down_and_horizontal_ones_do_not() {
        use rand::SeedableRng;
        let mut dist = upstream();
        dist.rate = PushRate::PerSecond(1.0);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let pushes = random_pushes("base", &dist, 0.0, 200.0, &mut rng);
        assert_eq!(pushes.len(), 200);
        let up = pushes.iter().filter(|p| p.force[2] > 0.0).count();
        assert!((70..=130).contains(&up), "{up} of 200 upwards");
        let mean_f: f64 = pushes.iter().map(|p| p.force_vector().norm()).sum::<f64>() / 200.0;
        assert!((4.0..6.0).contains(&mean_f), "mean magnitude {mean_f}");
        dist.direction = PushDirection::Horizontal;
        dist.force_n = [2.0, 2.0];
        dist.duration_s = [0.125, 0.125];
        let flat = random_pushes("base", &dist, 0.0, 50.0, &mut rng);
        for p in &flat {
            assert_eq!(p.force[2], 0.0);
            assert!((p.force_vector().norm() - 2.0).abs() < 1e-12);
            assert_eq!(p.duration, 0.125);
        }
    }
}
