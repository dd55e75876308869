//! The expert's published contact plan: for every foot its next contact switches.
//!
//! This is what the policies' contact goal reads (`goal::contact`), so a policy is conditioned
//! on exactly what the expert plans.
//!
//! # Feature layout ([`ContactPlan::to_features`])
//! For `k` switches ahead and `n` feet the vector has `5 n k` entries, in `k` blocks of `5 n`,
//! block `j` describing switch `j` (0 = next) of every foot:
//! ```text
//! [ target_base foot 0 (x, y, z), …, foot n−1 (x, y, z)   3n
//!   mode after switch foot 0, …, foot n−1 (1 stance, 0 swing)  n
//!   time to switch foot 0, …, foot n−1 (s, ≥ 0)               n ]
//! ```
//! `target_base` is the foothold relative to the base, in the base frame, for a touchdown, and
//! zeros for a lift-off. A foot with fewer than `j + 1` planned switches (e.g. standing) keeps
//! its mode: a stance foot reports its current position in the base frame, a swing foot zeros,
//! and the time is `time_cap`. For `k = 1`, `n = 4` this is the 20-entry Go2 contact goal of
//! the upstream code (positions 12, flags 4, times 4).

use nalgebra::{Isometry3, Vector3};

use crate::gait::{next_switches, ContactMode, ContactTimeline};

use super::foothold::PlannedTouchdown;

/// One planned contact switch of one foot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannedSwitch {
    /// Absolute time of the switch (s).
    pub time: f64,
    /// Mode right after the switch.
    pub mode: ContactMode,
    /// Foothold (world) for a touchdown; the lift-off position estimate for a lift-off.
    pub target_world: Vector3<f64>,
}

/// The next contact switches of every foot, as planned at time `t`.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactPlan {
    /// Planning time (s).
    pub t: f64,
    /// Base pose (base -> world) at planning time.
    pub base: Isometry3<f64>,
    /// Current mode of each foot.
    pub current: Vec<ContactMode>,
    /// Current foot positions (world).
    pub foot_pos: Vec<Vector3<f64>>,
    /// Planned switches per foot, in time order.
    pub switches: Vec<Vec<PlannedSwitch>>,
    /// Time reported for switches beyond the plan (s).
    pub time_cap: f64,
}

/// Length of [`ContactPlan::to_features`] for `n_feet` feet and `k` switches ahead.
pub fn feature_len(n_feet: usize, k: usize) -> usize {
    5 * n_feet * k
}

impl ContactPlan {
    /// Builds the plan: `k` switches per foot from `timeline` after `t`, with touchdown targets
    /// from `touchdowns` (matched by time; a touchdown without a planned foothold uses the
    /// foot's current position).
    pub fn build<T: ContactTimeline + ?Sized>(
        timeline: &T,
        t: f64,
        k: usize,
        base: Isometry3<f64>,
        foot_pos: &[Vector3<f64>],
        touchdowns: &[Vec<PlannedTouchdown>],
        time_cap: f64,
    ) -> Self {
        let nf = timeline.n_feet();
        let current = (0..nf)
            .map(|i| ContactMode::from_stance(timeline.in_stance(i, t)))
            .collect();
        let switches = (0..nf)
            .map(|i| {
                next_switches(timeline, i, t, k)
                    .into_iter()
                    .map(|s| {
                        let target_world = if s.mode.is_stance() {
                            touchdowns
                                .get(i)
                                .and_then(|v| v.iter().find(|td| (td.time - s.time).abs() < 1e-6))
                                .map(|td| td.pos)
                                .unwrap_or(foot_pos[i])
                        } else {
                            foot_pos[i]
                        };
                        PlannedSwitch {
                            time: s.time,
                            mode: s.mode,
                            target_world,
                        }
                    })
                    .collect()
            })
            .collect();
        Self {
            t,
            base,
            current,
            foot_pos: foot_pos.to_vec(),
            switches,
            time_cap,
        }
    }

    /// Number of feet.
    pub fn n_feet(&self) -> usize {
        self.current.len()
    }

    /// A world point expressed relative to the base, in the base frame.
    pub fn to_base(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.base.inverse_transform_point(&(*p).into()).coords
    }

    /// Switch `j` of `foot` as (mode, target in base frame, time to switch), following the
    /// module's layout rules for missing switches.
    pub fn switch_features(&self, foot: usize, j: usize) -> (ContactMode, Vector3<f64>, f64) {
        match self.switches[foot].get(j) {
            Some(s) => {
                let target = if s.mode.is_stance() {
                    self.to_base(&s.target_world)
                } else {
                    Vector3::zeros()
                };
                (s.mode, target, (s.time - self.t).max(0.0))
            }
            None => {
                let mode = self.switches[foot]
                    .last()
                    .map(|s| s.mode)
                    .unwrap_or(self.current[foot]);
                let target = match (mode, self.switches[foot].last()) {
                    (ContactMode::Swing, _) => Vector3::zeros(),
                    (ContactMode::Stance, Some(s)) => self.to_base(&s.target_world),
                    (ContactMode::Stance, None) => self.to_base(&self.foot_pos[foot]),
                };
                (mode, target, self.time_cap)
            }
        }
    }

    /// The contact-goal feature vector for `k` switches ahead (layout in the module docs).
    pub fn to_features(&self, k: usize) -> Vec<f64> {
        let mut out = Vec::with_capacity(feature_len(self.n_feet(), k));
        self.write_features(k, &mut out);
        out
    }

    /// Appends the feature vector to `out` (allocation-free when `out` has capacity).
    pub fn write_features(&self, k: usize, out: &mut Vec<f64>) {
        let nf = self.n_feet();
        for j in 0..k {
            let f: Vec<(ContactMode, Vector3<f64>, f64)> =
                (0..nf).map(|i| self.switch_features(i, j)).collect();
            for (_, p, _) in &f {
                out.extend_from_slice(&[p.x, p.y, p.z]);
            }
            out.extend(
                f.iter()
                    .map(|(m, _, _)| if m.is_stance() { 1.0 } else { 0.0 }),
            );
            out.extend(f.iter().map(|(_, _, t)| *t));
        }
    }

    /// Planned world position of `foot` while in stance at absolute time `t_abs`: its current
    /// position if no touchdown comes before `t_abs`, else the last planned foothold before it.
    pub fn stance_position(&self, foot: usize, t_abs: f64) -> Vector3<f64> {
        self.switches[foot]
            .iter()
            .rfind(|s| s.mode.is_stance() && s.time <= t_abs + 1e-9)
            .map(|s| s.target_world)
            .unwrap_or(self.foot_pos[foot])
    }

    /// Next planned touchdown of `foot` after the planning time, if any.
    pub fn next_touchdown(&self, foot: usize) -> Option<&PlannedSwitch> {
        self.switches[foot].iter().find(|s| s.mode.is_stance())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expert::quadruped::foothold::{
        plan_touchdowns, BaseMotion, FootholdConfig, VelocityCommand,
    };
    use crate::gait::{AnchoredGait, Gait};
    use nalgebra::{Translation3, UnitQuaternion};

    fn setup(gait: Gait, yaw: f64) -> ContactPlan {
        let cfg = FootholdConfig::go2();
        let tl = AnchoredGait::new(gait, 0.0, 0.0);
        let pos = Vector3::new(0.5, -0.2, 0.3);
        let base = BaseMotion {
            pos,
            yaw,
            vel: Vector3::zeros(),
        };
        let cmd = VelocityCommand {
            vx: 0.3,
            vy: 0.0,
            yaw_rate: 0.0,
        };
        let iso = Isometry3::from_parts(
            Translation3::from(pos),
            UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
        );
        let feet: Vec<Vector3<f64>> = cfg
            .hip_offsets
            .iter()
            .map(|h| {
                iso.transform_point(&Vector3::new(h.x, h.y, -0.278).into())
                    .coords
            })
            .collect();
        let tds = plan_touchdowns(&cfg, &tl, &base, &cmd, 0.1, 1.0, 0.3);
        ContactPlan::build(&tl, 0.1, 3, iso, &feet, &tds, 0.5)
    }

    #[test]
    fn trot_features_follow_the_layout() {
        let plan = setup(Gait::trot(), 0.7);
        let f = plan.to_features(2);
        assert_eq!(f.len(), feature_len(4, 2));
        assert_eq!(f.len(), 40);
        // at t = 0.1: FL/RR in stance (lift-off at 0.3), FR/RL in swing (touchdown at 0.25)
        assert_eq!(&f[12..16], &[0.0, 1.0, 1.0, 0.0]);
        assert!((f[16] - 0.2).abs() < 1e-6 && (f[17] - 0.15).abs() < 1e-6);
        // lift-off targets are zeros, touchdown targets are the foothold in base frame
        assert_eq!(&f[0..3], &[0.0, 0.0, 0.0]);
        let fr = Vector3::new(f[3], f[4], f[5]);
        // base frame: FR foothold ahead of (x > hip x) and right of the base, 0.278 below it
        assert!(
            fr.x > 0.1934 && fr.y < -0.1 && (fr.z - (0.022 - 0.3)).abs() < 1e-9,
            "{fr}"
        );
        // second block: FL touches down at 0.5, FR lifts off at 0.55
        assert_eq!(&f[32..36], &[1.0, 0.0, 0.0, 1.0]);
        assert!((f[36] - 0.4).abs() < 1e-6 && (f[37] - 0.45).abs() < 1e-6);
    }

    #[test]
    fn standing_reports_current_feet_and_time_cap() {
        let plan = setup(Gait::stand(4), 0.0);
        let f = plan.to_features(1);
        assert_eq!(&f[12..16], &[1.0; 4]);
        assert_eq!(&f[16..20], &[0.5; 4]);
        assert!((f[0] - 0.1934).abs() < 1e-9 && (f[2] + 0.278).abs() < 1e-9);
    }

    #[test]
    fn stance_positions_switch_at_touchdown() {
        let plan = setup(Gait::trot(), 0.0);
        let now = plan.stance_position(1, 0.2);
        assert_eq!(now, plan.foot_pos[1]);
        let later = plan.stance_position(1, 0.3);
        assert_eq!(later, plan.next_touchdown(1).unwrap().target_world);
    }
}
