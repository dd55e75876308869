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

/// Random pushes on `link` between `t0` and `t_end`: in each second, with `probability`, one
/// push of `force_n` newtons in a random horizontal direction, at a random instant of that
/// second, lasting `duration` seconds.
pub fn random_pushes<R: rand::Rng + ?Sized>(
    link: &str,
    probability: f64,
    force_n: f64,
    duration: f64,
    t0: f64,
    t_end: f64,
    rng: &mut R,
) -> Vec<Push> {
    if probability <= 0.0 || force_n <= 0.0 {
        return Vec::new();
    }
    let mut out = Vec::new();
    let mut t = t0;
    while t < t_end {
        if rng.gen::<f64>() < probability {
            let start = t + rng.gen::<f64>();
            let a = rng.gen::<f64>() * std::f64::consts::TAU;
            out.push(Push {
                link: link.to_string(),
                start,
                duration,
                force: [force_n * a.cos(), force_n * a.sin(), 0.0],
            });
        }
        t += 1.0;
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
}
