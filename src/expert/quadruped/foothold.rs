//! Raibert-style foothold heuristic with velocity feedback, for a commanded (vx, vy, yaw rate).
//!
//! For a touchdown at time `t_td` with the following stance lasting `T_st`:
//! ```text
//! p = hip(t_td) + v_hip,cmd · T_st / 2 + k_v (v − v_cmd) + ½ √(h/g) (v_cmd × ω_cmd)
//! ```
//! `hip(t_td)` is the hip's ground projection (base-frame `hip_offsets`) on the base pose
//! predicted under the command; `v_hip,cmd = v_cmd + ω_cmd × r_hip` is the commanded hip
//! velocity (this carries the yaw-rate term of the step); the feedback term uses the measured
//! base velocity; the last term is the centripetal correction for turning. The offset from the
//! hip is clamped to `max_reach` horizontally.

use nalgebra::{Vector2, Vector3};

use crate::gait::{next_switches, ContactMode, ContactTimeline};

/// Standard gravity (m/s²).
pub const GRAVITY: f64 = 9.81;

/// A commanded base velocity in the heading (yaw-only) frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VelocityCommand {
    /// Forward velocity (m/s).
    pub vx: f64,
    /// Lateral velocity (m/s).
    pub vy: f64,
    /// Yaw rate (rad/s).
    pub yaw_rate: f64,
}

impl VelocityCommand {
    /// One control tick of following `target` from `self` with acceleration limits (m/s², rad/s²):
    /// the expert and the standalone contact planner both ramp their command this way.
    pub fn ramp_towards(
        &self,
        target: &VelocityCommand,
        accel: f64,
        yaw_accel: f64,
        dt: f64,
    ) -> Self {
        let step = |now: f64, to: f64, rate: f64| now + (to - now).clamp(-rate * dt, rate * dt);
        Self {
            vx: step(self.vx, target.vx, accel),
            vy: step(self.vy, target.vy, accel),
            yaw_rate: step(self.yaw_rate, target.yaw_rate, yaw_accel),
        }
    }
}

/// Measured horizontal base motion used by the heuristic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaseMotion {
    /// Base position (world, m).
    pub pos: Vector3<f64>,
    /// Base yaw (rad).
    pub yaw: f64,
    /// Base linear velocity (world, m/s).
    pub vel: Vector3<f64>,
}

/// Parameters of the foothold heuristic.
#[derive(Debug, Clone, PartialEq)]
pub struct FootholdConfig {
    /// Hip ground projections in the base frame (x, y), one per foot.
    pub hip_offsets: Vec<Vector2<f64>>,
    /// Velocity feedback gain k_v (s).
    pub k_vel: f64,
    /// Nominal base height h for the centripetal term (m).
    pub nominal_height: f64,
    /// Height of the foot frame when the foot touches flat ground (m), e.g. the foot radius.
    pub ground_z: f64,
    /// Largest horizontal distance of a foothold from its hip projection (m).
    pub max_reach: f64,
}

impl FootholdConfig {
    /// Go2 defaults: hips at (±0.1934, ±0.0465) plus the 0.0955 thigh offset, foot radius 0.022.
    pub fn go2() -> Self {
        let (x, y) = (0.1934, 0.0465 + 0.0955);
        Self {
            hip_offsets: vec![
                Vector2::new(x, y),
                Vector2::new(x, -y),
                Vector2::new(-x, y),
                Vector2::new(-x, -y),
            ],
            k_vel: 0.08,
            nominal_height: 0.32,
            ground_z: 0.022,
            max_reach: 0.22,
        }
    }
}

fn rot2(yaw: f64, v: Vector2<f64>) -> Vector2<f64> {
    let (s, c) = yaw.sin_cos();
    Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}

/// Base position and yaw predicted `dt` seconds ahead under the command (exact arc for a
/// constant body-frame velocity and yaw rate).
pub fn predict_base(base: &BaseMotion, cmd: &VelocityCommand, dt: f64) -> (Vector2<f64>, f64) {
    let w = cmd.yaw_rate;
    let vb = Vector2::new(cmd.vx, cmd.vy);
    let disp_heading = if w.abs() < 1e-6 {
        vb * dt
    } else {
        // ∫ Rz(w τ) vb dτ over [0, dt]
        let (s, c) = (w * dt).sin_cos();
        Vector2::new(
            (s * vb.x - (1.0 - c) * vb.y) / w,
            ((1.0 - c) * vb.x + s * vb.y) / w,
        )
    };
    (
        base.pos.xy() + rot2(base.yaw, disp_heading),
        base.yaw + w * dt,
    )
}

/// Foothold (world) of `foot` for a touchdown at `t_td`, now being `t_now`, followed by a stance
/// of `stance_duration` seconds.
pub fn foothold(
    cfg: &FootholdConfig,
    foot: usize,
    base: &BaseMotion,
    cmd: &VelocityCommand,
    t_now: f64,
    t_td: f64,
    stance_duration: f64,
) -> Vector3<f64> {
    let (p_td, yaw_td) = predict_base(base, cmd, (t_td - t_now).max(0.0));
    let r_hip = rot2(yaw_td, cfg.hip_offsets[foot]);
    let hip = p_td + r_hip;
    let v_cmd = rot2(yaw_td, Vector2::new(cmd.vx, cmd.vy));
    let w = cmd.yaw_rate;
    let v_hip_cmd = v_cmd + Vector2::new(-w * r_hip.y, w * r_hip.x);
    let v = base.vel.xy();
    let centripetal =
        0.5 * (cfg.nominal_height / GRAVITY).sqrt() * Vector2::new(v_cmd.y * w, -v_cmd.x * w);
    let mut off = v_hip_cmd * (0.5 * stance_duration) + (v - v_cmd) * cfg.k_vel + centripetal;
    let n = off.norm();
    if n > cfg.max_reach {
        off *= cfg.max_reach / n;
    }
    let p = hip + off;
    Vector3::new(p.x, p.y, cfg.ground_z)
}

/// A planned touchdown of one foot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannedTouchdown {
    /// Absolute touchdown time (s).
    pub time: f64,
    /// Foothold (world, m).
    pub pos: Vector3<f64>,
    /// Duration of the stance it starts (s; the gait's lift-off, or `fallback_stance` if none).
    pub stance_duration: f64,
}

/// Footholds of every touchdown of every foot in `(t_now, t_now + horizon]`, plus at least
/// the first touchdown beyond it, each in time order.
pub fn plan_touchdowns<T: ContactTimeline + ?Sized>(
    cfg: &FootholdConfig,
    timeline: &T,
    base: &BaseMotion,
    cmd: &VelocityCommand,
    t_now: f64,
    horizon: f64,
    fallback_stance: f64,
) -> Vec<Vec<PlannedTouchdown>> {
    let nf = timeline.n_feet();
    let mut out = Vec::with_capacity(nf);
    for foot in 0..nf {
        let mut tds = Vec::new();
        let mut t = t_now;
        // 2 switches per cycle; 64 is a cap against degenerate timelines
        for _ in 0..64 {
            let Some(s) = timeline.next_switch(foot, t) else {
                break;
            };
            t = s.time;
            if s.mode != ContactMode::Stance {
                continue;
            }
            let stance = next_switches(timeline, foot, s.time, 1)
                .first()
                .map(|lo| lo.time - s.time)
                .unwrap_or(fallback_stance);
            tds.push(PlannedTouchdown {
                time: s.time,
                pos: foothold(cfg, foot, base, cmd, t_now, s.time, stance),
                stance_duration: stance,
            });
            if s.time > t_now + horizon {
                break;
            }
        }
        out.push(tds);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gait::{AnchoredGait, Gait};

    fn still() -> BaseMotion {
        BaseMotion {
            pos: Vector3::new(1.0, 2.0, 0.3),
            yaw: 0.0,
            vel: Vector3::zeros(),
        }
    }

    #[test]
    fn zero_command_steps_under_the_hips() {
        let cfg = FootholdConfig::go2();
        let cmd = VelocityCommand::default();
        for f in 0..4 {
            let p = foothold(&cfg, f, &still(), &cmd, 0.0, 0.2, 0.3);
            let hip = still().pos.xy() + cfg.hip_offsets[f];
            assert!((p.xy() - hip).norm() < 1e-12);
            assert_eq!(p.z, cfg.ground_z);
        }
    }

    #[test]
    fn forward_command_steps_ahead_of_the_predicted_hip() {
        let cfg = FootholdConfig::go2();
        let cmd = VelocityCommand {
            vx: 0.4,
            vy: 0.0,
            yaw_rate: 0.0,
        };
        let mut base = still();
        base.vel = Vector3::new(0.4, 0.0, 0.0);
        let p = foothold(&cfg, 0, &base, &cmd, 0.0, 0.2, 0.3);
        // hip moves 0.08 m by touchdown, then half a stance ahead: 0.4 * 0.15 = 0.06
        assert!((p.x - (1.0 + 0.1934 + 0.08 + 0.06)).abs() < 1e-12);
        // feedback: moving slower than commanded steps shorter
        base.vel.x = 0.2;
        let q = foothold(&cfg, 0, &base, &cmd, 0.0, 0.2, 0.3);
        assert!((p.x - q.x - cfg.k_vel * 0.2).abs() < 1e-12);
        // lateral drift to the left (+y) is caught by stepping to the left
        base.vel = Vector3::new(0.4, 0.1, 0.0);
        assert!(foothold(&cfg, 0, &base, &cmd, 0.0, 0.2, 0.3).y > p.y);
    }

    #[test]
    fn yaw_rate_rotates_footholds_and_reach_is_clamped() {
        let cfg = FootholdConfig::go2();
        let cmd = VelocityCommand {
            vx: 0.0,
            vy: 0.0,
            yaw_rate: 1.0,
        };
        // turning left (counter-clockwise): front feet step left (+y), rear feet right (-y)
        let fl = foothold(&cfg, 0, &still(), &cmd, 0.0, 0.0, 0.3);
        let rl = foothold(&cfg, 2, &still(), &cmd, 0.0, 0.0, 0.3);
        assert!(fl.y - (2.0 + cfg.hip_offsets[0].y) > 0.01);
        assert!(rl.y - (2.0 + cfg.hip_offsets[2].y) < -0.01);
        let fast = VelocityCommand {
            vx: 5.0,
            vy: 0.0,
            yaw_rate: 0.0,
        };
        let p = foothold(&cfg, 0, &still(), &fast, 0.0, 0.0, 0.3);
        assert!((p.xy() - (still().pos.xy() + cfg.hip_offsets[0])).norm() <= cfg.max_reach + 1e-12);
    }

    #[test]
    fn prediction_follows_an_arc() {
        let cmd = VelocityCommand {
            vx: 0.5,
            vy: 0.0,
            yaw_rate: std::f64::consts::PI,
        };
        let (p, yaw) = predict_base(&still(), &cmd, 1.0); // half a turn, radius 0.5/π
        let r = 0.5 / std::f64::consts::PI;
        assert!((p - Vector2::new(1.0, 2.0 + 2.0 * r)).norm() < 1e-9, "{p}");
        assert!((yaw - std::f64::consts::PI).abs() < 1e-12);
    }

    #[test]
    fn touchdowns_over_the_horizon_follow_the_trot_schedule() {
        let cfg = FootholdConfig::go2();
        let tl = AnchoredGait::new(Gait::trot(), 0.0, 0.0);
        let cmd = VelocityCommand {
            vx: 0.3,
            vy: 0.0,
            yaw_rate: 0.0,
        };
        let tds = plan_touchdowns(&cfg, &tl, &still(), &cmd, 0.01, 0.5, 0.3);
        assert_eq!(tds.len(), 4);
        // FL: next touchdown at 0.5, FR at 0.25 and 0.75
        assert!((tds[0][0].time - 0.5).abs() < 1e-6);
        assert!((tds[1][0].time - 0.25).abs() < 1e-6 && (tds[1][1].time - 0.75).abs() < 1e-6);
        assert!((tds[1][0].stance_duration - 0.3).abs() < 1e-6);
        // later touchdowns land further ahead by v * Δt
        let d = tds[1][1].pos.x - tds[1][0].pos.x;
        assert!((d - 0.3 * 0.5).abs() < 1e-9);
    }
}
