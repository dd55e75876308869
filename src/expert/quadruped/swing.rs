//! Swing-foot trajectory from lift-off to the planned foothold.
//!
//! Horizontal motion follows the quintic smoothstep `s(τ) = 10τ³ − 15τ⁴ + 6τ⁵` (zero velocity
//! and acceleration at both ends). Height is two quintic pieces: lift-off height to the apex
//! `max(z0, z1) + height` over the first half, apex to the foothold height over the second, so
//! the apex has zero vertical velocity and both ends have zero velocity and acceleration.

use nalgebra::Vector3;

/// Position, velocity and acceleration of a swing foot (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwingSample {
    /// Position (m).
    pub pos: Vector3<f64>,
    /// Velocity (m/s).
    pub vel: Vector3<f64>,
    /// Acceleration (m/s²).
    pub acc: Vector3<f64>,
}

/// A swing trajectory of fixed timing; the end point may be retargeted while in flight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwingTrajectory {
    /// Lift-off position.
    pub start: Vector3<f64>,
    /// Touchdown position (foothold).
    pub end: Vector3<f64>,
    /// Lift-off time (s).
    pub t_start: f64,
    /// Swing duration (s), > 0.
    pub duration: f64,
    /// Apex height above the higher end point (m).
    pub height: f64,
}

/// Quintic smoothstep and its first two derivatives with respect to τ.
fn smoothstep(tau: f64) -> (f64, f64, f64) {
    let t = tau.clamp(0.0, 1.0);
    let t2 = t * t;
    let t3 = t2 * t;
    (
        t3 * (10.0 - 15.0 * t + 6.0 * t2),
        30.0 * t2 * (1.0 - 2.0 * t + t2),
        60.0 * t * (1.0 - 3.0 * t + 2.0 * t2),
    )
}

impl SwingTrajectory {
    /// Trajectory from `start` at `t_start` to `end` after `duration` seconds.
    pub fn new(
        start: Vector3<f64>,
        end: Vector3<f64>,
        t_start: f64,
        duration: f64,
        height: f64,
    ) -> Self {
        Self {
            start,
            end,
            t_start,
            duration: duration.max(1e-3),
            height,
        }
    }

    /// Normalised time τ in [0, 1] at absolute time `t`.
    pub fn progress(&self, t: f64) -> f64 {
        ((t - self.t_start) / self.duration).clamp(0.0, 1.0)
    }

    /// Apex height (world z).
    pub fn apex_z(&self) -> f64 {
        self.start.z.max(self.end.z) + self.height
    }

    /// Position, velocity and acceleration at absolute time `t` (clamped to the ends).
    pub fn sample(&self, t: f64) -> SwingSample {
        let tau = self.progress(t);
        let inside = t > self.t_start && t < self.t_start + self.duration;
        let big_t = self.duration;
        let (s, ds, dds) = smoothstep(tau);
        let d = self.end - self.start;
        let mut pos = self.start + d * s;
        let mut vel = d * (ds / big_t);
        let mut acc = d * (dds / (big_t * big_t));
        // vertical: two halves, each a smoothstep of its own normalised time
        let half = 0.5 * big_t;
        let apex = self.apex_z();
        let (z0, z1, tau_h) = if tau < 0.5 {
            (self.start.z, apex, tau * 2.0)
        } else {
            (apex, self.end.z, tau * 2.0 - 1.0)
        };
        let (sz, dsz, ddsz) = smoothstep(tau_h);
        pos.z = z0 + (z1 - z0) * sz;
        vel.z = (z1 - z0) * dsz / half;
        acc.z = (z1 - z0) * ddsz / (half * half);
        if !inside {
            vel = Vector3::zeros();
            acc = Vector3::zeros();
        }
        SwingSample { pos, vel, acc }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn traj() -> SwingTrajectory {
        SwingTrajectory::new(
            Vector3::new(0.1, 0.2, 0.02),
            Vector3::new(0.25, 0.15, 0.03),
            1.0,
            0.2,
            0.055,
        )
    }

    #[test]
    fn ends_and_apex() {
        let tr = traj();
        let a = tr.sample(1.0);
        let b = tr.sample(1.2);
        assert!((a.pos - tr.start).norm() < 1e-12 && a.vel.norm() < 1e-12);
        assert!((b.pos - tr.end).norm() < 1e-12 && b.vel.norm() < 1e-12);
        let mid = tr.sample(1.1);
        assert!((mid.pos.z - (0.03 + 0.055)).abs() < 1e-12);
        assert!(mid.vel.z.abs() < 1e-12);
        // highest point over the whole swing is the apex
        let zmax = (0..=200)
            .map(|k| tr.sample(1.0 + k as f64 * 0.001).pos.z)
            .fold(f64::MIN, f64::max);
        assert!((zmax - tr.apex_z()).abs() < 1e-9);
        // velocity and acceleration vanish just inside both ends
        assert!(tr.sample(1.0 + 1e-6).vel.norm() < 1e-6);
        assert!(tr.sample(1.2 - 1e-6).vel.norm() < 1e-6);
        assert!(tr.sample(1.0 + 1e-6).acc.norm() < 1e-2);
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let tr = traj();
        let h = 1e-6;
        for k in 1..40 {
            let t = 1.0 + 0.2 * k as f64 / 40.0 + 1e-4; // avoid the apex knot
            let p = tr.sample(t);
            let fd_v = (tr.sample(t + h).pos - tr.sample(t - h).pos) / (2.0 * h);
            let fd_a = (tr.sample(t + h).vel - tr.sample(t - h).vel) / (2.0 * h);
            assert!(
                (fd_v - p.vel).norm() < 1e-5,
                "vel at {t}: {fd_v} vs {}",
                p.vel
            );
            assert!(
                (fd_a - p.acc).norm() < 1e-3,
                "acc at {t}: {fd_a} vs {}",
                p.acc
            );
        }
    }
}
