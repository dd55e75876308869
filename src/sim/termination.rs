//! When an episode ends early: the base leaves its height band, tips over, or the state blows up.

use serde::{Deserialize, Serialize};

use super::state::RobotState;

/// Limits on the base beyond which the robot counts as fallen (paper: height outside
/// (0.1, 1) m, |pitch| >= 30°, |roll| >= 45°).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TerminationLimits {
    /// Lowest allowed base height, m.
    pub min_height: f64,
    /// Highest allowed base height, m.
    pub max_height: f64,
    /// Largest allowed |pitch|, radians.
    pub max_pitch: f64,
    /// Largest allowed |roll|, radians.
    pub max_roll: f64,
    /// Largest allowed speed of any generalised velocity entry, a blow-up guard.
    pub max_speed: f64,
}

impl Default for TerminationLimits {
    fn default() -> Self {
        Self {
            min_height: 0.1,
            max_height: 1.0,
            max_pitch: 30f64.to_radians(),
            max_roll: 45f64.to_radians(),
            max_speed: 100.0,
        }
    }
}

/// Why an episode ended before its time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TerminationReason {
    /// Base height at or below the lower bound.
    BaseTooLow,
    /// Base height at or above the upper bound.
    BaseTooHigh,
    /// |pitch| reached the bound.
    Pitch,
    /// |roll| reached the bound.
    Roll,
    /// A state entry became NaN or infinite.
    NonFinite,
    /// A velocity exceeded the blow-up guard.
    BlowUp,
    /// The controller asked to stop (e.g. its solver failed irrecoverably).
    ControllerFailed,
}

impl TerminationReason {
    /// A short stable name, used in tables.
    pub fn as_str(&self) -> &'static str {
        match self {
            TerminationReason::BaseTooLow => "base_too_low",
            TerminationReason::BaseTooHigh => "base_too_high",
            TerminationReason::Pitch => "pitch",
            TerminationReason::Roll => "roll",
            TerminationReason::NonFinite => "non_finite",
            TerminationReason::BlowUp => "blow_up",
            TerminationReason::ControllerFailed => "controller_failed",
        }
    }
}

impl std::fmt::Display for TerminationReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl TerminationLimits {
    /// The limits a robot description declares (`[termination]` of robot.toml).
    pub fn from_description(desc: &crate::robot::RobotDescription) -> Self {
        let t = &desc.termination;
        Self {
            min_height: t.base_height_min,
            max_height: t.base_height_max,
            max_pitch: t.max_pitch_deg.to_radians(),
            max_roll: t.max_roll_deg.to_radians(),
            ..Self::default()
        }
    }

    /// Checks a state; `None` while the robot is fine.
    pub fn check(&self, state: &RobotState) -> Option<TerminationReason> {
        if !state.is_finite() {
            return Some(TerminationReason::NonFinite);
        }
        if state.v.iter().any(|x| x.abs() > self.max_speed) {
            return Some(TerminationReason::BlowUp);
        }
        if !state.floating_base {
            return None;
        }
        let z = state.q[2];
        if z <= self.min_height {
            return Some(TerminationReason::BaseTooLow);
        }
        if z >= self.max_height {
            return Some(TerminationReason::BaseTooHigh);
        }
        let rpy = state.base_rpy();
        if rpy.y.abs() >= self.max_pitch {
            return Some(TerminationReason::Pitch);
        }
        if rpy.x.abs() >= self.max_roll {
            return Some(TerminationReason::Roll);
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    fn standing(z: f64, roll: f64, pitch: f64) -> RobotState {
        let mut s = RobotState::zeros(7, 6, 0, true);
        s.q[2] = z;
        let r = UnitQuaternion::from_euler_angles(roll, pitch, 0.0);
        s.q[3] = r.i;
        s.q[4] = r.j;
        s.q[5] = r.k;
        s.q[6] = r.w;
        s
    }

    #[test]
    fn paper_thresholds() {
        let l = TerminationLimits::default();
        assert_eq!(l.check(&standing(0.3, 0.0, 0.0)), None);
        assert_eq!(
            l.check(&standing(0.05, 0.0, 0.0)),
            Some(TerminationReason::BaseTooLow)
        );
        assert_eq!(
            l.check(&standing(1.2, 0.0, 0.0)),
            Some(TerminationReason::BaseTooHigh)
        );
        assert_eq!(
            l.check(&standing(0.3, 0.0, 0.6)),
            Some(TerminationReason::Pitch)
        );
        assert_eq!(
            l.check(&standing(0.3, 0.8, 0.0)),
            Some(TerminationReason::Roll)
        );
        let mut s = standing(0.3, 0.0, 0.0);
        s.v[0] = f64::NAN;
        assert_eq!(l.check(&s), Some(TerminationReason::NonFinite));
    }
}
