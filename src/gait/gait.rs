//! Periodic gaits: the contact pattern of n feet as a function of the gait phase.

use thiserror::Error;

/// Invalid gait parameters.
#[derive(Debug, Error, PartialEq)]
pub enum GaitError {
    /// The period must be finite and positive.
    #[error("gait `{name}`: period must be > 0 s, got {got}")]
    Period { name: String, got: f64 },
    /// The stance fraction must lie in (0, 1].
    #[error("gait `{name}`: stance_fraction must be in (0, 1], got {got}")]
    StanceFraction { name: String, got: f64 },
    /// Phase offsets must lie in [0, 1).
    #[error("gait `{name}`: phase offset of foot {foot} must be in [0, 1), got {got}")]
    PhaseOffset { name: String, foot: usize, got: f64 },
    /// A gait needs at least one foot.
    #[error("gait `{name}`: needs at least one foot")]
    NoFeet { name: String },
    /// A gait switch must keep the number of feet.
    #[error("gait switch to `{name}`: it has {got} feet, the running gait has {expected}")]
    FootCountMismatch {
        name: String,
        expected: usize,
        got: usize,
    },
    /// The swing height must be finite and non-negative.
    #[error("gait `{name}`: swing_height must be >= 0 m, got {got}")]
    SwingHeight { name: String, got: f64 },
}

/// A periodic gait over any number of feet.
///
/// Foot `i` has phase `φ_i = frac(φ + phase_offsets[i])` where `φ` is the gait phase; it is in
/// stance while `φ_i < stance_fraction` (touchdown at `φ_i = 0`, lift-off at
/// `φ_i = stance_fraction`). `stance_fraction == 1` means the foot never lifts.
#[derive(Debug, Clone, PartialEq)]
pub struct Gait {
    /// Name used in configs, logs and the gait goal feature.
    pub name: String,
    /// Duration of one cycle in seconds.
    pub period: f64,
    /// Fraction of the cycle each foot spends in stance, in (0, 1].
    pub stance_fraction: f64,
    /// Phase offset of each foot, in [0, 1); its length is the number of feet.
    pub phase_offsets: Vec<f64>,
    /// Apex height of swing-foot trajectories above the ground, in metres.
    pub swing_height: f64,
}

/// A contact change of one foot at a fixed gait phase.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaitEvent {
    /// Gait phase in [0, 1) at which the change happens.
    pub phase: f64,
    /// Foot index.
    pub foot: usize,
    /// True for touchdown (stance after the event), false for lift-off.
    pub touchdown: bool,
}

impl Gait {
    /// Builds a gait and checks its parameters.
    pub fn new(
        name: &str,
        period: f64,
        stance_fraction: f64,
        phase_offsets: Vec<f64>,
        swing_height: f64,
    ) -> Result<Self, GaitError> {
        let name_s = name.to_string();
        if !(period.is_finite() && period > 0.0) {
            return Err(GaitError::Period {
                name: name_s,
                got: period,
            });
        }
        if !(stance_fraction > 0.0 && stance_fraction <= 1.0) {
            return Err(GaitError::StanceFraction {
                name: name_s,
                got: stance_fraction,
            });
        }
        if phase_offsets.is_empty() {
            return Err(GaitError::NoFeet { name: name_s });
        }
        for (foot, &o) in phase_offsets.iter().enumerate() {
            if !(0.0..1.0).contains(&o) {
                return Err(GaitError::PhaseOffset {
                    name: name_s,
                    foot,
                    got: o,
                });
            }
        }
        if !(swing_height.is_finite() && swing_height >= 0.0) {
            return Err(GaitError::SwingHeight {
                name: name_s,
                got: swing_height,
            });
        }
        Ok(Self {
            name: name_s,
            period,
            stance_fraction,
            phase_offsets,
            swing_height,
        })
    }

    /// Quadruped trot (BiConMP Go2): 0.5 s, 60 % stance, diagonal pairs FL+RR / FR+RL.
    pub fn trot() -> Self {
        Self {
            name: "trot".into(),
            period: 0.5,
            stance_fraction: 0.6,
            phase_offsets: vec![0.0, 0.5, 0.5, 0.0],
            swing_height: 0.055,
        }
    }

    /// Quadruped jump / pronk (BiConMP Go2): 0.5 s, 40 % stance, all feet in phase.
    pub fn jump() -> Self {
        Self {
            name: "jump".into(),
            period: 0.5,
            stance_fraction: 0.4,
            phase_offsets: vec![0.0; 4],
            swing_height: 0.055,
        }
    }

    /// Standing still on `n_feet` feet: every foot always in stance.
    pub fn stand(n_feet: usize) -> Self {
        Self {
            name: "stand".into(),
            period: 0.5,
            stance_fraction: 1.0,
            phase_offsets: vec![0.0; n_feet.max(1)],
            swing_height: 0.0,
        }
    }

    /// Number of feet.
    pub fn n_feet(&self) -> usize {
        self.phase_offsets.len()
    }

    /// True when no foot ever lifts.
    pub fn is_static(&self) -> bool {
        self.stance_fraction >= 1.0
    }

    /// Stance duration of one foot in seconds.
    pub fn stance_duration(&self) -> f64 {
        self.stance_fraction * self.period
    }

    /// Swing duration of one foot in seconds.
    pub fn swing_duration(&self) -> f64 {
        (1.0 - self.stance_fraction) * self.period
    }

    /// Phase of foot `foot` in [0, 1) at gait phase `phase`.
    pub fn foot_phase(&self, foot: usize, phase: f64) -> f64 {
        wrap01(phase + self.phase_offsets[foot])
    }

    /// Whether foot `foot` is in stance at gait phase `phase` (right-continuous).
    pub fn in_stance(&self, foot: usize, phase: f64) -> bool {
        self.is_static() || self.foot_phase(foot, phase) < self.stance_fraction
    }

    /// All contact changes of one cycle, sorted by phase.
    pub fn events(&self) -> Vec<GaitEvent> {
        let mut ev = Vec::new();
        if self.is_static() {
            return ev;
        }
        for (foot, &o) in self.phase_offsets.iter().enumerate() {
            ev.push(GaitEvent {
                phase: wrap01(-o),
                foot,
                touchdown: true,
            });
            ev.push(GaitEvent {
                phase: wrap01(self.stance_fraction - o),
                foot,
                touchdown: false,
            });
        }
        ev.sort_by(|a, b| a.phase.total_cmp(&b.phase).then(a.foot.cmp(&b.foot)));
        ev
    }
}

/// `x` wrapped into [0, 1), robust to values a hair below an integer.
pub(crate) fn wrap01(x: f64) -> f64 {
    let w = x.rem_euclid(1.0);
    if w >= 1.0 - 1e-12 {
        0.0
    } else {
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trot_pairs_are_diagonal() {
        let g = Gait::trot();
        for k in 0..100 {
            let ph = k as f64 / 100.0;
            assert_eq!(g.in_stance(0, ph), g.in_stance(3, ph));
            assert_eq!(g.in_stance(1, ph), g.in_stance(2, ph));
        }
        assert!(g.in_stance(0, 0.55) && g.in_stance(1, 0.55));
        assert!(g.in_stance(0, 0.2) && !g.in_stance(1, 0.2));
    }

    #[test]
    fn events_alternate_per_foot() {
        let g = Gait::trot();
        let ev = g.events();
        assert_eq!(ev.len(), 8);
        for e in ev {
            // just after the event the foot is in the new mode, just before in the old one
            assert_eq!(g.in_stance(e.foot, e.phase + 1e-6), e.touchdown);
            assert_eq!(g.in_stance(e.foot, e.phase - 1e-6), !e.touchdown);
        }
        assert!(Gait::stand(4).events().is_empty());
    }

    #[test]
    fn rejects_bad_parameters() {
        assert!(Gait::new("x", 0.0, 0.5, vec![0.0], 0.05).is_err());
        assert!(Gait::new("x", 0.5, 1.5, vec![0.0], 0.05).is_err());
        assert!(Gait::new("x", 0.5, 0.5, vec![1.0], 0.05).is_err());
        assert!(Gait::new("x", 0.5, 0.5, vec![], 0.05).is_err());
        assert!(Gait::new("walk", 0.5, 0.6, vec![0.0, 0.5], 0.05).is_ok());
    }
}
