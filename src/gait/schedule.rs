//! Contact schedules in absolute time: contact state of each foot, the knot schedule over an
//! MPC horizon, and the next contact switches per foot.

use super::gait::{wrap01, Gait};

/// Time tolerance (s) below which two event times are the same instant.
pub const TIME_EPS: f64 = 1e-9;

/// Contact mode of one foot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ContactMode {
    /// Foot on the ground, may carry force.
    Stance,
    /// Foot in the air.
    Swing,
}

impl ContactMode {
    /// Mode from a stance flag.
    pub fn from_stance(stance: bool) -> Self {
        if stance {
            Self::Stance
        } else {
            Self::Swing
        }
    }

    /// True for stance.
    pub fn is_stance(self) -> bool {
        self == Self::Stance
    }
}

/// One planned change of a foot's contact mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactSwitch {
    /// Absolute time of the switch (s).
    pub time: f64,
    /// Foot index.
    pub foot: usize,
    /// Mode right after the switch.
    pub mode: ContactMode,
}

/// Anything that tells the contact state of each foot at any time.
///
/// Contact state is right-continuous: at an event time the foot is already in its new mode.
pub trait ContactTimeline {
    /// Number of feet.
    fn n_feet(&self) -> usize;
    /// Whether `foot` is in stance at time `t`.
    fn in_stance(&self, foot: usize, t: f64) -> bool;
    /// The first contact change of `foot` strictly after `t` (beyond [`TIME_EPS`]), if any.
    fn next_switch(&self, foot: usize, t: f64) -> Option<ContactSwitch>;
    /// Swing apex height at time `t` (from the gait active then).
    fn swing_height(&self, t: f64) -> f64;
}

/// A gait whose phase is pinned to absolute time: `phase(t) = phase0 + (t - t0) / period`.
#[derive(Debug, Clone, PartialEq)]
pub struct AnchoredGait {
    /// The gait.
    pub gait: Gait,
    /// Anchor time (s).
    pub t0: f64,
    /// Gait phase at the anchor time, in [0, 1).
    pub phase0: f64,
}

impl AnchoredGait {
    /// Pins `gait` so that its phase is `phase0` at time `t0`.
    pub fn new(gait: Gait, t0: f64, phase0: f64) -> Self {
        Self {
            gait,
            t0,
            phase0: wrap01(phase0),
        }
    }

    /// Gait phase in [0, 1) at time `t`.
    pub fn phase(&self, t: f64) -> f64 {
        wrap01(self.phase0 + (t - self.t0) / self.gait.period)
    }

    /// Phase of one foot in [0, 1) at time `t`.
    pub fn foot_phase(&self, foot: usize, t: f64) -> f64 {
        self.gait.foot_phase(foot, self.phase(t))
    }

    /// Time spent in the current mode of `foot` at time `t` (s).
    pub fn time_in_mode(&self, foot: usize, t: f64) -> f64 {
        let p = self.foot_phase(foot, t);
        let g = &self.gait;
        if g.is_static() {
            f64::INFINITY
        } else if p < g.stance_fraction {
            p * g.period
        } else {
            (p - g.stance_fraction) * g.period
        }
    }
}

impl ContactTimeline for AnchoredGait {
    fn n_feet(&self) -> usize {
        self.gait.n_feet()
    }

    fn in_stance(&self, foot: usize, t: f64) -> bool {
        // Evaluate a hair after t so an event at exactly t (up to rounding) already counts.
        self.gait.in_stance(foot, self.phase(t + TIME_EPS))
    }

    fn next_switch(&self, foot: usize, t: f64) -> Option<ContactSwitch> {
        let g = &self.gait;
        if g.is_static() {
            return None;
        }
        let te = t + TIME_EPS;
        let p = self.foot_phase(foot, te);
        let (dphase, mode) = if p < g.stance_fraction {
            (g.stance_fraction - p, ContactMode::Swing)
        } else {
            (1.0 - p, ContactMode::Stance)
        };
        Some(ContactSwitch {
            time: te + dphase * g.period,
            foot,
            mode,
        })
    }

    fn swing_height(&self, _t: f64) -> f64 {
        self.gait.swing_height
    }
}

/// Which feet are in stance at each knot of an MPC horizon.
#[derive(Debug, Clone, PartialEq)]
pub struct HorizonSchedule {
    /// Time of the first knot (s).
    pub t0: f64,
    /// Knot length (s).
    pub dt: f64,
    /// Number of feet.
    pub n_feet: usize,
    /// `stance[k * n_feet + i]`: foot `i` in stance during knot `k`.
    pub stance: Vec<bool>,
}

impl HorizonSchedule {
    /// Number of knots.
    pub fn n_knots(&self) -> usize {
        self.stance.len() / self.n_feet.max(1)
    }

    /// Whether foot `foot` is in stance during knot `k`.
    pub fn in_stance(&self, k: usize, foot: usize) -> bool {
        self.stance[k * self.n_feet + foot]
    }

    /// Stance pattern of knot `k` as a bit mask (bit `i` = foot `i`), for up to 32 feet.
    pub fn mask(&self, k: usize) -> u32 {
        (0..self.n_feet)
            .filter(|&i| self.in_stance(k, i))
            .fold(0, |m, i| m | (1 << i))
    }

    /// Number of feet in stance during knot `k`.
    pub fn n_stance(&self, k: usize) -> usize {
        (0..self.n_feet).filter(|&i| self.in_stance(k, i)).count()
    }
}

/// Schedule of `n` knots of length `dt` starting at `t`. A knot counts as stance for a foot when
/// the foot is in stance at the knot's midpoint, which keeps the result stable against rounding
/// when knots line up with gait events.
pub fn horizon_schedule<T: ContactTimeline + ?Sized>(
    timeline: &T,
    t: f64,
    n: usize,
    dt: f64,
) -> HorizonSchedule {
    let nf = timeline.n_feet();
    let mut stance = Vec::with_capacity(n * nf);
    for k in 0..n {
        let tm = t + (k as f64 + 0.5) * dt;
        for i in 0..nf {
            stance.push(timeline.in_stance(i, tm));
        }
    }
    HorizonSchedule {
        t0: t,
        dt,
        n_feet: nf,
        stance,
    }
}

/// The next `k` contact switches of `foot` after time `t`, in time order (fewer if the timeline
/// has no more, e.g. a standing gait).
pub fn next_switches<T: ContactTimeline + ?Sized>(
    timeline: &T,
    foot: usize,
    t: f64,
    k: usize,
) -> Vec<ContactSwitch> {
    let mut out = Vec::with_capacity(k);
    let mut tc = t;
    while out.len() < k {
        match timeline.next_switch(foot, tc) {
            Some(s) => {
                tc = s.time;
                out.push(s);
            }
            None => break,
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trot_horizon_has_two_or_four_feet_in_stance() {
        let tl = AnchoredGait::new(Gait::trot(), 0.0, 0.0);
        let h = horizon_schedule(&tl, 0.0, 10, 0.05);
        assert_eq!(h.n_knots(), 10);
        for k in 0..10 {
            let n = h.n_stance(k);
            assert!(n == 2 || n == 4, "knot {k}: {n}");
        }
        // knots 0..5 FL/RR stance (phase 0..0.3 of foot 0 < 0.6) and knots 6..9 FL/RR swing
        assert!(h.in_stance(0, 0) && h.in_stance(5, 0) && !h.in_stance(6, 0));
        // FR: stance until global phase 0.1 (t = 0.05, knot 0), swing until phase 0.5 (knot 5)
        assert!(h.in_stance(0, 1) && !h.in_stance(1, 1) && !h.in_stance(4, 1));
        assert!(h.in_stance(5, 1) && h.in_stance(9, 1));
        assert_eq!(h.mask(0), 0b1111);
        assert_eq!(h.mask(3), 0b1001);
    }

    #[test]
    fn next_switches_alternate_and_are_spaced_by_stance_and_swing() {
        let g = Gait::trot();
        let tl = AnchoredGait::new(g.clone(), 0.0, 0.0);
        let s = next_switches(&tl, 0, 0.01, 4);
        assert_eq!(s.len(), 4);
        assert_eq!(s[0].mode, ContactMode::Swing);
        assert!((s[0].time - 0.3).abs() < 1e-6);
        assert_eq!(s[1].mode, ContactMode::Stance);
        assert!((s[1].time - 0.5).abs() < 1e-6);
        assert!((s[2].time - 0.8).abs() < 1e-6);
        assert!((s[3].time - 1.0).abs() < 1e-6);
        // queried exactly at an event: the next one, not the same one
        let s = next_switches(&tl, 0, 0.3, 1);
        assert!((s[0].time - 0.5).abs() < 1e-6 && s[0].mode == ContactMode::Stance);
        assert!(next_switches(&AnchoredGait::new(Gait::stand(4), 0.0, 0.0), 0, 0.0, 3).is_empty());
    }

    #[test]
    fn contact_is_consistent_with_switches() {
        let tl = AnchoredGait::new(Gait::jump(), 0.13, 0.3);
        for foot in 0..4 {
            let mut t = 0.2;
            for s in next_switches(&tl, foot, t, 6) {
                assert_eq!(tl.in_stance(foot, s.time), s.mode.is_stance());
                assert_eq!(tl.in_stance(foot, s.time - 1e-4), !s.mode.is_stance());
                assert_eq!(tl.in_stance(foot, (t + s.time) / 2.0), !s.mode.is_stance());
                t = s.time;
            }
        }
    }
}
