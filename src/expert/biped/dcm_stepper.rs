//! The reactive_planners step-location and step-timing QP (Khadiv et al.), solved with clarabel
//! at every control tick.
//!
//! Variables x = (u_x, u_y, τ, b_x, b_y, t_f, s_1..s_4) in the stance foot's heading frame
//! (origin at the stance foot u0, x along the base yaw): next footstep u, τ = e^{ωT} for the
//! stance duration T, the DCM offset b = ξ_land − u at the next touchdown, the flight time t_f
//! and four slacks of the step-length/width bounds. The LIPM DCM ξ(t) − u0 = (ξ_0 − u0)e^{ωt},
//! followed by a ballistic flight that moves ξ by t_f·ẋ(t_s), gives the one equality
//!   u + b − τ (ξ(t) − u0) e^{−ωt} − t_f ẋ(t_s) = u0,
//! and the cost Σ w_i (x_i − x_i,nom)² pulls towards the periodic gait at the commanded velocity.
//! The sparse problem is built once; each solve overwrites the changing values of A, q and b.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{Rotation2, Vector2};

use super::error::BipedError;
use super::gait::GaitParams;

const N_VAR: usize = 10;
const N_EQ: usize = 2;
const N_INEQ: usize = 12;
/// Positions in A's nonzero values of the entries that change every tick (see `structure`).
const IDX_TAU_X: usize = 6;
const IDX_TAU_Y: usize = 7;
const IDX_TAU_FLIGHT_HI: usize = 10;
const IDX_TAU_FLIGHT_LO: usize = 11;
const IDX_TF_X: usize = 14;
const IDX_TF_Y: usize = 15;
/// Width of the τ interval kept open when the step is already overdue (s).
const MIN_REMAINING: f64 = 0.001;

/// Diagonal cost weights of the QP (upstream: [1, 1, 5, 1000, 1000, 5, 1e7 × 4]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepperWeights {
    /// Step location (x, y).
    pub step: [f64; 2],
    /// τ = e^{ωT}.
    pub tau: f64,
    /// DCM offset (x, y).
    pub offset: [f64; 2],
    /// Flight time.
    pub flight: f64,
    /// Slacks of the length/width bounds.
    pub slack: f64,
}

impl Default for StepperWeights {
    fn default() -> Self {
        Self {
            step: [1.0, 1.0],
            tau: 5.0,
            offset: [1000.0, 1000.0],
            flight: 5.0,
            slack: 1e7,
        }
    }
}

/// What one solve reads: the measured DCM, the stance foot, the command and the gait.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepperInput {
    /// Time since the start of the current stance, s.
    pub t: f64,
    /// Measured DCM ξ = c + ċ/ω (world x, y).
    pub dcm: Vector2<f64>,
    /// Stance foot position u0 (world x, y).
    pub stance_foot: Vector2<f64>,
    /// COM velocity used for the flight drift ẋ(t_s) (world x, y).
    pub com_velocity: Vector2<f64>,
    /// Heading (base yaw) that the step bounds are aligned with, rad.
    pub yaw: f64,
    /// Whether the stance foot is the left one (then the step goes to the right).
    pub stance_is_left: bool,
    /// Commanded velocity in the heading frame (vx, vy), m/s.
    pub command: [f64; 2],
    /// Gait timing and bounds.
    pub gait: GaitParams,
}

/// The QP's answer, in world coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepSolution {
    /// Next footstep (world x, y).
    pub step: Vector2<f64>,
    /// τ = e^{ωT}.
    pub tau: f64,
    /// Stance duration T = ln(τ)/ω, s.
    pub duration: f64,
    /// DCM offset at the next touchdown (world x, y).
    pub offset: Vector2<f64>,
    /// Flight time, s (0 when walking).
    pub flight: f64,
    /// Bound slacks [length max, length min, width max, width min].
    pub slack: [f64; 4],
    /// Nominal step (world x, y), for reference.
    pub nominal_step: Vector2<f64>,
}

/// Nominal lateral step and DCM offset of the periodic gait (heading frame, relative to the
/// stance foot) for stance duration τ = e^{ωT}, flight `t_f` and command (vx, vy):
/// step (L, ∓l + W) with L = vx(T + t_f), W = vy(T + t_f); offset
/// b = ((L − vx t_f)/(τ − 1), ±l/(1 + τ) + (W − vy t_f)/(τ − 1)), upper signs for a left stance,
/// where l = max(l_p, |W| + min_width) keeps the inward step off the stance foot.
pub fn nominal_offset(
    gait: &GaitParams,
    stance_is_left: bool,
    command: [f64; 2],
    tau: f64,
    flight: f64,
) -> (Vector2<f64>, Vector2<f64>) {
    let duration = tau.ln() / gait.omega;
    let period = duration + flight;
    let side = if stance_is_left { 1.0 } else { -1.0 };
    let length = command[0] * period;
    let width = command[1] * period;
    let lateral = gait.lateral_offset.max(width.abs() + gait.min_width);
    let step = Vector2::new(length, -side * lateral + width);
    let offset = Vector2::new(
        (length - command[0] * flight) / (tau - 1.0),
        side * lateral / (1.0 + tau) + (width - command[1] * flight) / (tau - 1.0),
    );
    (step, offset)
}

/// The step-location/timing QP with its fixed sparse structure and solver.
pub struct DcmStepper {
    weights: StepperWeights,
    solver: DefaultSolver<f64>,
    a_values: Vec<f64>,
    q: Vec<f64>,
    b: Vec<f64>,
}

impl std::fmt::Debug for DcmStepper {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DcmStepper")
            .field("weights", &self.weights)
            .finish_non_exhaustive()
    }
}

/// Column-major (CSC) structure of A: per column, (row, initial value). The order fixes the
/// `IDX_*` positions above.
fn structure() -> Vec<Vec<(usize, f64)>> {
    vec![
        vec![(0, 1.0), (2, 1.0), (3, -1.0)], // u_x
        vec![(1, 1.0), (4, 1.0), (5, -1.0)], // u_y
        vec![
            (0, -0.1),
            (1, -0.1),
            (6, 1.0),
            (7, -1.0),
            (8, -0.1),
            (9, 0.1),
        ], // τ
        vec![(0, 1.0)],                      // b_x
        vec![(1, 1.0)],                      // b_y
        vec![(0, -0.1), (1, -0.1), (8, 1.0), (9, -1.0)], // t_f
        vec![(2, -1.0), (10, -1.0)],         // s_1
        vec![(3, -1.0), (11, -1.0)],         // s_2
        vec![(4, -1.0), (12, -1.0)],         // s_3
        vec![(5, -1.0), (13, -1.0)],         // s_4
    ]
}

fn settings() -> Result<DefaultSettings<f64>, BipedError> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .input_sparse_dropzeros(false)
        .max_iter(60)
        .tol_gap_abs(1e-7)
        .tol_gap_rel(1e-7)
        .tol_feas(1e-7)
        .build()
        .map_err(|e| BipedError::Setup(e.to_string()))
}

impl DcmStepper {
    /// Builds the QP structure and its solver once.
    pub fn new(weights: StepperWeights) -> Result<Self, BipedError> {
        let cols = structure();
        let mut colptr = vec![0usize];
        let mut rowval = Vec::new();
        let mut nzval = Vec::new();
        for col in &cols {
            for &(r, v) in col {
                rowval.push(r);
                nzval.push(v);
            }
            colptr.push(rowval.len());
        }
        let a = CscMatrix::new(N_EQ + N_INEQ, N_VAR, colptr, rowval, nzval.clone());
        let w = Self::weight_vector(&weights);
        let p = CscMatrix::new(
            N_VAR,
            N_VAR,
            (0..=N_VAR).collect(),
            (0..N_VAR).collect(),
            w.to_vec(),
        );
        let q = vec![0.0; N_VAR];
        let mut b = vec![0.0; N_EQ + N_INEQ];
        b[2..10].copy_from_slice(&[0.3, 0.1, 0.3, 0.1, 4.0, -1.5, 0.3, 0.0]);
        let cones = [
            SupportedConeT::ZeroConeT(N_EQ),
            SupportedConeT::NonnegativeConeT(N_INEQ),
        ];
        let solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings()?)
            .map_err(|e| BipedError::Setup(format!("{e:?}")))?;
        if !solver.is_data_update_allowed() {
            return Err(BipedError::Setup("clarabel refuses data updates".into()));
        }
        Ok(Self {
            weights,
            solver,
            a_values: nzval,
            q,
            b,
        })
    }

    fn weight_vector(w: &StepperWeights) -> [f64; N_VAR] {
        [
            w.step[0],
            w.step[1],
            w.tau,
            w.offset[0],
            w.offset[1],
            w.flight,
            w.slack,
            w.slack,
            w.slack,
            w.slack,
        ]
    }

    /// The cost weights.
    pub fn weights(&self) -> &StepperWeights {
        &self.weights
    }

    /// Solves for the next step, its timing and the DCM offset.
    pub fn solve(&mut self, input: &StepperInput) -> Result<StepSolution, BipedError> {
        let g = &input.gait;
        let w = g.omega;
        let rot = Rotation2::new(input.yaw);
        let to_local = |p: Vector2<f64>| rot.inverse() * p;
        let dcm = to_local(input.dcm - input.stance_foot);
        let vel = to_local(input.com_velocity);

        let tau_nom = g.tau_nominal();
        let flight_nom = if g.has_flight() { g.flight } else { 0.0 };
        let (step_nom, offset_nom) =
            nominal_offset(g, input.stance_is_left, input.command, tau_nom, flight_nom);

        // Equality: u + b − τ e^{−ωt}(ξ − u0) − t_f ẋ = 0 (u0 is the local origin).
        let decay = (-w * input.t).exp();
        self.a_values[IDX_TAU_X] = -decay * dcm.x;
        self.a_values[IDX_TAU_Y] = -decay * dcm.y;
        let (vx, vy) = if g.has_flight() {
            (vel.x, vel.y)
        } else {
            (0.0, 0.0)
        };
        self.a_values[IDX_TF_X] = -vx;
        self.a_values[IDX_TF_Y] = -vy;

        // Length and width bounds about the nominal step; width mirrored with the stance side.
        let (out, inw) = (g.width_bounds[0], g.width_bounds[1]);
        let (w_lo, w_hi) = if input.stance_is_left {
            (-out, inw)
        } else {
            (-inw, out)
        };
        self.b[2] = step_nom.x + g.length_bounds[1];
        self.b[3] = -(step_nom.x + g.length_bounds[0]);
        self.b[4] = step_nom.y + w_hi;
        self.b[5] = -(step_nom.y + w_lo);

        // τ bounds from the stance-time bounds, and the step must end after now.
        let t_min = g.stance_bounds[0].max(input.t);
        let t_max = g.stance_bounds[1].max(t_min + MIN_REMAINING);
        let (tau_min, tau_max) = ((w * t_min).exp(), (w * t_max).exp());
        self.b[6] = tau_max;
        self.b[7] = -tau_min;

        // Ballistic flight bounds t_f ∈ k(z)·r(τ), r = (τ−1)/(τ+1), linearised at the nominal τ
        // (clamped into the feasible τ range); walking frees t_f in [0, 1] with no effect.
        if g.has_flight() {
            let tau_bar = tau_nom.clamp(tau_min, tau_max);
            let r = (tau_bar - 1.0) / (tau_bar + 1.0);
            let dr = 2.0 / (tau_bar + 1.0).powi(2);
            let k =
                |z: f64| 2.0 * w * (z - crate::robot::GRAVITY / (w * w)) / crate::robot::GRAVITY;
            let (k_lo, k_hi) = (
                k(g.flight_height_bounds[0]).max(0.0),
                k(g.flight_height_bounds[1]),
            );
            self.a_values[IDX_TAU_FLIGHT_HI] = -k_hi * dr;
            self.a_values[IDX_TAU_FLIGHT_LO] = k_lo * dr;
            self.b[8] = k_hi * (r - dr * tau_bar);
            self.b[9] = -k_lo * (r - dr * tau_bar);
        } else {
            self.a_values[IDX_TAU_FLIGHT_HI] = 0.0;
            self.a_values[IDX_TAU_FLIGHT_LO] = 0.0;
            self.b[8] = 1.0;
            self.b[9] = 0.0;
        }

        let wv = Self::weight_vector(&self.weights);
        let nominal = [
            step_nom.x,
            step_nom.y,
            tau_nom,
            offset_nom.x,
            offset_nom.y,
            flight_nom,
        ];
        for i in 0..N_VAR {
            self.q[i] = if i < nominal.len() {
                -wv[i] * nominal[i]
            } else {
                0.0
            };
        }

        let upd = |e: clarabel::solver::DataUpdateError| BipedError::Setup(format!("{e:?}"));
        self.solver.update_A(&self.a_values).map_err(upd)?;
        self.solver.update_q(&self.q).map_err(upd)?;
        self.solver.update_b(&self.b).map_err(upd)?;
        self.solver.solve();
        let status = self.solver.solution.status;
        if !matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
            return Err(BipedError::Solve {
                t: input.t,
                status: format!("{status:?}"),
            });
        }
        let x = &self.solver.solution.x;
        let tau = x[2].clamp(tau_min, tau_max);
        // The flight bounds were linearised in τ; project onto the exact ballistic interval.
        let flight = if g.has_flight() {
            let lo = g.nominal_flight(tau, g.flight_height_bounds[0]).max(0.0);
            let hi = g.nominal_flight(tau, g.flight_height_bounds[1]).max(lo);
            x[5].clamp(lo, hi)
        } else {
            0.0
        };
        Ok(StepSolution {
            step: input.stance_foot + rot * Vector2::new(x[0], x[1]),
            tau,
            duration: tau.ln() / w,
            offset: rot * Vector2::new(x[3], x[4]),
            flight,
            slack: [x[6], x[7], x[8], x[9]],
            nominal_step: input.stance_foot + rot * step_nom,
        })
    }
}
