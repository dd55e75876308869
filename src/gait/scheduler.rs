//! Gait switching at any time without a discontinuity in the contact schedule.
//!
//! # Switching rule
//! A switch to gait `G'` requested at time `t_req` takes effect at the *switch instant* `t_s`
//! and anchors `G'` at a *switch phase* `φ*`:
//!
//! 1. Candidates for `t_s` are `t_req` itself, then the contact events of the running gait
//!    after `t_req`, in time order (searched over at most [`SEARCH_PERIODS`] periods).
//!    Candidates for `φ*` are the event phases of `G'` (phase 0 if `G'` never lifts a foot).
//! 2. `t_s` is the first candidate at which the contact state of every foot right after `t_s`
//!    under the running gait equals its state right after `φ*` under `G'`, for some `φ*`.
//!    Hence no foot changes mode at `t_s` except through an event the running gait has there
//!    anyway: feet in stance stay in stance, feet in swing stay in swing.
//! 3. Among matching `φ*`, the one whose touchdown set equals the running gait's touchdowns at
//!    `t_s` is preferred (a new stance then starts with both gaits agreeing), else the smallest.
//! 4. If no candidate matches (gaits with no common contact state), the switch happens at the
//!    first candidate with `φ*` maximising the number of feet whose state is kept.
//!
//! Examples (Go2): trot -> jump waits for the next four-foot support and starts the jump's
//! stance there; jump -> trot during stance is immediate, during flight it waits for the
//! landing; anything -> stand waits for all feet to be down; stand -> trot is immediate.

use super::gait::{Gait, GaitError};
use super::schedule::{AnchoredGait, ContactMode, ContactSwitch, ContactTimeline, TIME_EPS};

/// How many periods of the running gait are searched for a consistent switch instant.
pub const SEARCH_PERIODS: f64 = 4.0;

/// A timeline of anchored gaits; segment `i` is active from `starts[i]` to `starts[i + 1]`.
#[derive(Debug, Clone, PartialEq)]
pub struct GaitScheduler {
    segments: Vec<AnchoredGait>,
    starts: Vec<f64>,
}

impl GaitScheduler {
    /// Starts `gait` at time `t0` with gait phase `phase0`.
    pub fn new(gait: Gait, t0: f64, phase0: f64) -> Self {
        Self {
            segments: vec![AnchoredGait::new(gait, t0, phase0)],
            starts: vec![f64::NEG_INFINITY],
        }
    }

    /// Number of feet.
    pub fn n_feet(&self) -> usize {
        self.segments[0].gait.n_feet()
    }

    fn index_at(&self, t: f64) -> usize {
        // last segment whose start is <= t (a segment starting within TIME_EPS counts as started)
        self.starts
            .iter()
            .rposition(|&s| s <= t + TIME_EPS)
            .unwrap_or(0)
    }

    /// The anchored gait active at time `t`.
    pub fn active(&self, t: f64) -> &AnchoredGait {
        &self.segments[self.index_at(t)]
    }

    /// The gait active at time `t`.
    pub fn gait_at(&self, t: f64) -> &Gait {
        &self.active(t).gait
    }

    /// Times at which later gaits take over (after the first segment).
    pub fn switch_times(&self) -> &[f64] {
        &self.starts[1..]
    }

    /// Requests a switch to `gait` at time `t_req`; returns the switch instant `t_s >= t_req`
    /// chosen by the module's rule. Any switch planned after `t_req` is replaced.
    pub fn request_switch(&mut self, t_req: f64, gait: Gait) -> Result<f64, GaitError> {
        if gait.n_feet() != self.n_feet() {
            return Err(GaitError::FootCountMismatch {
                name: gait.name.clone(),
                expected: self.n_feet(),
                got: gait.n_feet(),
            });
        }
        let a = self.index_at(t_req);
        self.segments.truncate(a + 1);
        self.starts.truncate(a + 1);
        let old = self.segments[a].clone();
        let nf = gait.n_feet();

        // candidate phases of the new gait with the contact state right after each
        let mut phases: Vec<f64> = gait.events().iter().map(|e| e.phase).collect();
        phases.dedup_by(|x, y| (*x - *y).abs() < 1e-12);
        if phases.is_empty() {
            phases.push(0.0);
        }
        let new_states: Vec<(f64, Vec<bool>, Vec<bool>)> = phases
            .iter()
            .map(|&ph| {
                let st: Vec<bool> = (0..nf).map(|i| gait.in_stance(i, ph + 1e-9)).collect();
                let td: Vec<bool> = (0..nf)
                    .map(|i| st[i] && !gait.in_stance(i, ph - 1e-9))
                    .collect();
                (ph, st, td)
            })
            .collect();

        // candidate switch instants: t_req, then events of the running gait
        let horizon = t_req + SEARCH_PERIODS * old.gait.period;
        let mut cands = vec![t_req];
        let mut t = t_req;
        while let Some(next) = (0..nf)
            .filter_map(|i| old.next_switch(i, t))
            .map(|s| s.time)
            .reduce(f64::min)
        {
            if next > horizon {
                break;
            }
            cands.push(next);
            t = next;
        }

        let mut best: Option<(f64, f64, usize)> = None; // (t_s, phase, kept feet) fallback
        for &ts in &cands {
            let st: Vec<bool> = (0..nf).map(|i| old.in_stance(i, ts)).collect();
            let td: Vec<bool> = (0..nf)
                .map(|i| st[i] && !old.in_stance(i, ts - 1e-6))
                .collect();
            let matching: Vec<&(f64, Vec<bool>, Vec<bool>)> =
                new_states.iter().filter(|(_, s, _)| *s == st).collect();
            if let Some(m) = matching
                .iter()
                .find(|(_, _, t2)| *t2 == td)
                .or(matching.first())
            {
                self.push(ts, gait, m.0);
                return Ok(ts);
            }
            for (ph, s, _) in &new_states {
                let kept = s.iter().zip(&st).filter(|(a, b)| a == b).count();
                if best.is_none_or(|b| kept > b.2) {
                    best = Some((ts, *ph, kept));
                }
            }
        }
        let (ts, ph, _) = best.unwrap_or((t_req, 0.0, 0));
        self.push(ts, gait, ph);
        Ok(ts)
    }

    fn push(&mut self, ts: f64, gait: Gait, phase: f64) {
        self.segments.push(AnchoredGait::new(gait, ts, phase));
        self.starts.push(ts);
    }

    /// Drops segments that ended before time `t` (keeps the one active at `t`).
    pub fn forget_before(&mut self, t: f64) {
        let a = self.index_at(t);
        if a > 0 {
            self.segments.drain(..a);
            self.starts.drain(..a);
            self.starts[0] = f64::NEG_INFINITY;
        }
    }
}

impl ContactTimeline for GaitScheduler {
    fn n_feet(&self) -> usize {
        GaitScheduler::n_feet(self)
    }

    fn in_stance(&self, foot: usize, t: f64) -> bool {
        self.active(t).in_stance(foot, t)
    }

    fn next_switch(&self, foot: usize, t: f64) -> Option<ContactSwitch> {
        let mut a = self.index_at(t);
        let mut t = t;
        loop {
            let end = self.starts.get(a + 1).copied().unwrap_or(f64::INFINITY);
            if let Some(s) = self.segments[a].next_switch(foot, t) {
                if s.time <= end + TIME_EPS {
                    return Some(s);
                }
            }
            if end.is_infinite() {
                return None;
            }
            let before = self.segments[a].in_stance(foot, end - 1e-6);
            let after = self.segments[a + 1].in_stance(foot, end);
            if before != after {
                return Some(ContactSwitch {
                    time: end,
                    foot,
                    mode: ContactMode::from_stance(after),
                });
            }
            t = end;
            a += 1;
        }
    }

    fn swing_height(&self, t: f64) -> f64 {
        self.gait_at(t).swing_height
    }
}
