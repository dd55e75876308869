//! Bolt's two gaits and their step timing: walking (no flight) and running (short stance, flight).

use serde::{Deserialize, Serialize};

use crate::robot::GRAVITY;

/// The biped expert's gaits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BipedGait {
    /// Alternating single support, no flight.
    Walk,
    /// Short stance, then a ballistic flight.
    Run,
}

impl BipedGait {
    /// Parses `walk` or `run`.
    pub fn parse(text: &str) -> Option<Self> {
        match text {
            "walk" => Some(Self::Walk),
            "run" => Some(Self::Run),
            _ => None,
        }
    }

    /// The gait's name.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Walk => "walk",
            Self::Run => "run",
        }
    }

    /// Upstream timing, DCM frequency and bounds for this gait.
    pub fn params(&self) -> GaitParams {
        match self {
            Self::Walk => GaitParams::walking(),
            Self::Run => GaitParams::running(),
        }
    }
}

/// Timing, DCM model and step bounds of one gait (UPSTREAM.md, reactive_planners).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GaitParams {
    /// DCM natural frequency ω, 1/s.
    pub omega: f64,
    /// Nominal stance duration, s.
    pub stance: f64,
    /// Stance duration bounds [min, max], s (τ = e^{ωT} bounds).
    pub stance_bounds: [f64; 2],
    /// Nominal flight duration, s (0 for walking).
    pub flight: f64,
    /// Apex-height bounds of the ballistic flight [min, max], m (unused when walking).
    pub flight_height_bounds: [f64; 2],
    /// Step length bounds about the nominal step, m.
    pub length_bounds: [f64; 2],
    /// Step width bounds about the nominal lateral step, m: [outward, inward] (mirrored with the
    /// stance foot, so a step never crosses under the stance leg by more than `inward`).
    pub width_bounds: [f64; 2],
    /// Lateral distance between the feet in the nominal stance, m (l_p).
    pub lateral_offset: f64,
    /// Margin of the nominal inward step past the stance foot, m: lateral walking widens the
    /// nominal stance to l = max(l_p, |W| + margin) so the inward step never crosses under the
    /// stance leg (0: any larger margin lowered the 0.5 m/s polar survival, 36 → 34 at 0.02).
    pub min_width: f64,
    /// Centre-of-mass height, m.
    pub com_height: f64,
    /// Swing apex above the touchdown height, m.
    pub swing_apex: f64,
}

impl GaitParams {
    /// Walking: ω = √(g/0.30), stance 0.25 s, no flight.
    pub fn walking() -> Self {
        Self {
            omega: (GRAVITY / 0.30).sqrt(),
            stance: 0.25,
            stance_bounds: [0.15, 0.35],
            flight: 0.0,
            flight_height_bounds: [0.0, 0.0],
            length_bounds: [-0.2, 0.2],
            width_bounds: [0.2, 0.08],
            lateral_offset: 0.1235,
            min_width: 0.0,
            com_height: 0.30,
            swing_apex: 0.05,
        }
    }

    /// Running: ω = 10.18, stance 0.1 s, flight ≈ 0.2 s from ballistic height bounds 0.1..0.4 m.
    pub fn running() -> Self {
        let mut p = Self {
            omega: 10.18,
            stance: 0.1,
            stance_bounds: [0.08, 0.2],
            flight: 0.0,
            flight_height_bounds: [0.1, 0.4],
            // ±0.2 cut fast running's steps short of what the DCM needed (velocity_bias_limit).
            length_bounds: [-0.4, 0.4],
            width_bounds: [0.2, 0.08],
            lateral_offset: 0.1235,
            min_width: 0.0,
            com_height: 0.30,
            swing_apex: 0.05,
        };
        p.flight = p.nominal_flight(p.tau_nominal(), p.com_height);
        p
    }

    /// Whether the gait has a flight phase.
    pub fn has_flight(&self) -> bool {
        self.flight_height_bounds[1] > 0.0
    }

    /// τ = e^{ωT} at the nominal stance.
    pub fn tau_nominal(&self) -> f64 {
        (self.omega * self.stance).exp()
    }

    /// Ballistic flight time after a stance of τ = e^{ωT} with reference height z0 (upstream):
    /// t_f = 2ω(τ − 1) / (g(τ + 1)) · (z0 − g/ω²).
    pub fn nominal_flight(&self, tau: f64, z0: f64) -> f64 {
        2.0 * self.omega * (tau - 1.0) / (GRAVITY * (tau + 1.0))
            * (z0 - GRAVITY / self.omega.powi(2))
    }

    /// Nominal period of one step (stance plus flight), s.
    pub fn step_period(&self) -> f64 {
        self.stance + self.flight
    }
}
