//! Swing-foot trajectory to a target that moves every tick: horizontally a quintic re-planned
//! from the current desired state (position, velocity, acceleration) to the target with zero
//! end velocity and acceleration over the remaining time; vertically a lift–apex–touchdown
//! profile of the swing phase.

use nalgebra::Vector3;

/// The desired state of one swinging foot (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwingTrajectory {
    /// Desired position.
    pub position: Vector3<f64>,
    /// Desired velocity.
    pub velocity: Vector3<f64>,
    acceleration: Vector3<f64>,
    start_height: f64,
    /// Apex height above the touchdown height, m.
    pub apex: f64,
}

/// Below this remaining time the horizontal target is no longer chased (s): the quintic's gains
/// grow as 1/T^5 and would only add chatter at touchdown.
const FREEZE_REMAINING: f64 = 0.01;

impl SwingTrajectory {
    /// A swing starting at rest at `start` (world) with the given apex.
    pub fn start(start: Vector3<f64>, apex: f64) -> Self {
        Self {
            position: start,
            velocity: Vector3::zeros(),
            acceleration: Vector3::zeros(),
            start_height: start.z,
            apex,
        }
    }

    /// Vertical profile: from the lift-off height up to `ground + apex` at mid swing and down to
    /// `ground` at s = 1 (s = elapsed / duration), with zero vertical velocity at both ends.
    fn height(&self, s: f64, duration: f64, ground: f64) -> (f64, f64) {
        let s = s.clamp(0.0, 1.0);
        let top = ground + self.apex;
        if s < 0.5 {
            let x = 2.0 * s;
            let (h, dh) = smoothstep(x);
            (
                self.start_height + (top - self.start_height) * h,
                (top - self.start_height) * dh * 2.0 / duration,
            )
        } else {
            let x = 2.0 * s - 1.0;
            let (h, dh) = smoothstep(x);
            (
                top + (ground - top) * h,
                (ground - top) * dh * 2.0 / duration,
            )
        }
    }

    /// Advances the desired state by `dt` towards `target` (world; its z is the touchdown
    /// height), with `elapsed` seconds of a swing that lasts `duration` in total.
    pub fn advance(&mut self, dt: f64, target: Vector3<f64>, elapsed: f64, duration: f64) {
        let remaining = duration - elapsed;
        if remaining > FREEZE_REMAINING {
            for i in 0..2 {
                let (p, v, a) = quintic_step(
                    self.position[i],
                    self.velocity[i],
                    self.acceleration[i],
                    target[i],
                    remaining,
                    dt,
                );
                self.position[i] = p;
                self.velocity[i] = v;
                self.acceleration[i] = a;
            }
        } else {
            for i in 0..2 {
                self.position[i] += self.velocity[i] * dt;
                self.velocity[i] *= 0.9;
                self.acceleration[i] = 0.0;
            }
        }
        let s = (elapsed + dt) / duration.max(1e-3);
        let (z, dz) = self.height(s, duration.max(1e-3), target.z);
        self.position.z = z;
        self.velocity.z = if s >= 1.0 { 0.0 } else { dz };
    }
}

/// 3x² − 2x³ and its derivative, on [0, 1].
fn smoothstep(x: f64) -> (f64, f64) {
    let x = x.clamp(0.0, 1.0);
    (x * x * (3.0 - 2.0 * x), 6.0 * x * (1.0 - x))
}

/// One step of the quintic from (p0, v0, a0) to (p1, 0, 0) over `horizon`, evaluated at `dt`.
fn quintic_step(p0: f64, v0: f64, a0: f64, p1: f64, horizon: f64, dt: f64) -> (f64, f64, f64) {
    let t = horizon;
    let (t2, t3, t4, t5) = (t * t, t * t * t, t.powi(4), t.powi(5));
    let d = p1 - p0;
    let c3 = (20.0 * d - (12.0 * v0 * t) - 3.0 * a0 * t2) / (2.0 * t3);
    let c4 = (-30.0 * d + 16.0 * v0 * t + 3.0 * a0 * t2) / (2.0 * t4);
    let c5 = (12.0 * d - 6.0 * v0 * t - a0 * t2) / (2.0 * t5);
    let c2 = a0 / 2.0;
    let s = dt.min(t);
    let p = p0 + v0 * s + c2 * s * s + c3 * s.powi(3) + c4 * s.powi(4) + c5 * s.powi(5);
    let v = v0 + 2.0 * c2 * s + 3.0 * c3 * s * s + 4.0 * c4 * s.powi(3) + 5.0 * c5 * s.powi(4);
    let a = 2.0 * c2 + 6.0 * c3 * s + 12.0 * c4 * s * s + 20.0 * c5 * s.powi(3);
    (p, v, a)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reaches_a_fixed_target_with_the_apex_at_mid_swing() {
        let mut sw = SwingTrajectory::start(Vector3::new(0.0, 0.1, 0.02), 0.05);
        let target = Vector3::new(0.2, -0.05, 0.02);
        let (dt, duration) = (0.001, 0.25);
        let mut top: f64 = 0.0;
        for k in 0..250 {
            sw.advance(dt, target, k as f64 * dt, duration);
            top = top.max(sw.position.z);
        }
        assert!((sw.position - target).norm() < 2e-3, "{:?}", sw.position);
        assert!((top - 0.07).abs() < 1e-3, "apex {top}");
    }
}
