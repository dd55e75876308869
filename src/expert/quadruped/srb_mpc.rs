//! Single-rigid-body convex MPC (sparse, non-condensed QP solved with clarabel).
//!
//! State `x = [Θ (roll, pitch, yaw), p (COM, world), ω (world), v (world), g]` — 13 entries, the
//! gravity state constant. Dynamics linearised about the planned yaw `ψ_k` of each knot
//! (small roll and pitch), discretised over knots of `dt` with the force held constant over a
//! knot (exact for this double integrator: `Θ` and `p` get the `½ dt²` acceleration terms, so
//! the first knot's force already moves the pose, which keeps fast roll dynamics stable):
//! ```text
//! Θ̇ = Rz(ψ_k)ᵀ ω,   ṗ = v,   ω̇ = I_w,k⁻¹ Σ_i r_ik × f_ik,   v̇ = Σ_i f_ik / m + g
//! ```
//! with `I_w,k = Rz(ψ_k) I_b Rz(ψ_k)ᵀ` and `r_ik` from the reference COM at mid-knot to the
//! planned foot.
//! Because `g` never changes, it is folded into the affine term of the dynamics instead of being
//! a decision variable, so the QP has 12 states per knot.
//!
//! Decision variables: `x_1 … x_N`, then for each knot `k = 0 … N−1` one 3-vector force per foot
//! in stance at that knot — swing feet get no variables, so their force is zero by
//! construction. Constraints: dynamics as equalities (`ZeroConeT`), per stance force the
//! friction pyramid `|f_x|, |f_y| ≤ μ f_z` and `f_min ≤ f_z ≤ f_max` (the lower bound only when `f_min > 0`) (`NonnegativeConeT`).
//! Cost: `Σ_k (x_k − x_ref,k)ᵀ W (x_k − x_ref,k) + w_f Σ ‖f − f_ref‖²` with `f_ref` an even
//! share of the weight over the stance feet, the last knot weighted by `terminal_factor`.
//!
//! Speed: the sparsity pattern depends only on which feet are in stance at each knot, so one
//! clarabel solver is built per pattern (a periodic gait has few) and reused: later solves only
//! overwrite the values of `A`, `q`, `b` (presolve and zero-dropping are off for that).

use std::collections::HashMap;
use std::time::{Duration, Instant};

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{Matrix3, Vector3};
use thiserror::Error;

use crate::gait::HorizonSchedule;

use super::foothold::GRAVITY;

/// Number of QP states per knot (the 13th, gravity, is folded into the dynamics' affine term).
pub const NX: usize = 12;
/// Inequality rows per stance force: 4 friction-pyramid faces and `f_z ≤ f_max`, plus
/// `f_z ≥ f_min` when `f_min > 0` (with `f_min = 0` the pyramid already implies `f_z ≥ 0`).
fn rows_per_force(cfg: &SrbMpcConfig) -> usize {
    if cfg.f_min > 0.0 {
        6
    } else {
        5
    }
}
/// Solvers kept at most; a full cache is cleared (only unusual schedules get there).
const MAX_CACHED_PATTERNS: usize = 64;

/// Errors of the MPC.
#[derive(Debug, Error)]
pub enum MpcError {
    /// Input lengths do not match the configuration.
    #[error("MPC input `{what}`: expected {expected} entries, got {got}")]
    Dimensions {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    /// clarabel rejected the problem at setup.
    #[error("MPC solver setup failed: {0}")]
    Setup(String),
    /// clarabel did not find a solution.
    #[error("MPC solve failed with status {0:?}")]
    Status(SolverStatus),
    /// Invalid configuration.
    #[error("MPC config `{key}`: {msg}")]
    Config { key: &'static str, msg: String },
}

/// MPC parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct SrbMpcConfig {
    /// Number of knots N.
    pub horizon: usize,
    /// Knot length (s).
    pub dt: f64,
    /// Total mass (kg).
    pub mass: f64,
    /// Body-frame inertia about the COM (kg m²).
    pub inertia: Matrix3<f64>,
    /// Friction coefficient of the pyramid.
    pub mu: f64,
    /// Smallest normal force of a stance foot (N).
    pub f_min: f64,
    /// Largest normal force of a stance foot (N).
    pub f_max: f64,
    /// Weights on roll, pitch, yaw error.
    pub w_rpy: Vector3<f64>,
    /// Weights on COM position error.
    pub w_pos: Vector3<f64>,
    /// Weights on angular velocity error.
    pub w_omega: Vector3<f64>,
    /// Weights on linear velocity error.
    pub w_vel: Vector3<f64>,
    /// Weight on force deviation from an even weight share (per N²).
    pub w_force: f64,
    /// Factor on the state weights of the last knot.
    pub terminal_factor: f64,
    /// clarabel gap and feasibility tolerance. 1e-3 by default: against 1e-4 it took 3.5
    /// instead of 4.7 interior-point iterations per trot solve and left the issue-4 grids
    /// unchanged (trot 0.024 vs 0.025 m/s, jump 0.034 vs 0.034 m/s mean velocity error).
    pub tolerance: f64,
    /// clarabel iteration limit.
    pub max_iter: u32,
    /// clarabel's Ruiz equilibration of the problem data. Off by default: on this QP it took
    /// more interior-point iterations (5.6 vs 4.7 per trot solve), not fewer.
    pub equilibrate: bool,
    /// clarabel's iterative refinement of every KKT solve. Off by default: at the MPC's
    /// 1e-4 tolerance it never changed the iteration count and cost ~30 % of the solve time.
    pub iterative_refinement: bool,
}

impl SrbMpcConfig {
    /// Go2 defaults (BiConMP horizon: 10 knots of 0.05 s).
    pub fn go2() -> Self {
        Self {
            horizon: 10,
            dt: 0.05,
            mass: 15.0,
            inertia: Matrix3::from_diagonal(&Vector3::new(0.08, 0.20, 0.22)),
            mu: 0.6,
            f_min: 0.0,
            f_max: 180.0,
            w_rpy: Vector3::new(150.0, 150.0, 10.0),
            w_pos: Vector3::new(5.0, 5.0, 200.0),
            w_omega: Vector3::new(2.0, 2.0, 2.0),
            w_vel: Vector3::new(20.0, 20.0, 5.0),
            w_force: 1e-4,
            terminal_factor: 2.0,
            tolerance: 1e-3,
            max_iter: 60,
            equilibrate: false,
            iterative_refinement: false,
        }
    }

    // `!(x > 0)` also rejects NaN, which `x <= 0` would let through.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    fn validate(&self) -> Result<(), MpcError> {
        let bad = |key, msg: &str| {
            Err(MpcError::Config {
                key,
                msg: msg.to_string(),
            })
        };
        if self.horizon == 0 {
            return bad("horizon", "must be >= 1");
        }
        if !(self.dt > 0.0) {
            return bad("dt", "must be > 0");
        }
        if !(self.mass > 0.0) {
            return bad("mass", "must be > 0");
        }
        if self.inertia.try_inverse().is_none() {
            return bad("inertia", "must be invertible");
        }
        if !(self.mu > 0.0) || !(self.f_max > self.f_min) || self.f_min < 0.0 {
            return bad("mu/f_min/f_max", "need mu > 0 and 0 <= f_min < f_max");
        }
        if !(self.tolerance > 0.0) {
            return bad("tolerance", "must be > 0");
        }
        Ok(())
    }

    fn state_weights(&self) -> [f64; NX] {
        let mut w = [0.0; NX];
        for j in 0..3 {
            w[j] = self.w_rpy[j];
            w[3 + j] = self.w_pos[j];
            w[6 + j] = self.w_omega[j];
            w[9 + j] = self.w_vel[j];
        }
        w
    }

    fn settings(&self) -> DefaultSettings<f64> {
        let t = self.tolerance;
        DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            .tol_gap_abs(t)
            .tol_gap_rel(t)
            .tol_feas(t)
            .tol_ktratio(t.max(1e-6))
            .max_iter(self.max_iter)
            .direct_solve_method("qdldl".to_string())
            .equilibrate_enable(self.equilibrate)
            .iterative_refinement_enable(self.iterative_refinement)
            .build()
            .unwrap_or_default()
    }
}

/// SRB state without the constant gravity entry.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SrbState {
    /// Roll, pitch, yaw (rad).
    pub rpy: Vector3<f64>,
    /// COM position (world, m).
    pub pos: Vector3<f64>,
    /// Angular velocity (world, rad/s).
    pub omega: Vector3<f64>,
    /// COM velocity (world, m/s).
    pub vel: Vector3<f64>,
}

impl SrbState {
    fn to_array(self) -> [f64; NX] {
        let mut a = [0.0; NX];
        a[0..3].copy_from_slice(self.rpy.as_slice());
        a[3..6].copy_from_slice(self.pos.as_slice());
        a[6..9].copy_from_slice(self.omega.as_slice());
        a[9..12].copy_from_slice(self.vel.as_slice());
        a
    }

    fn from_slice(s: &[f64]) -> Self {
        Self {
            rpy: Vector3::new(s[0], s[1], s[2]),
            pos: Vector3::new(s[3], s[4], s[5]),
            omega: Vector3::new(s[6], s[7], s[8]),
            vel: Vector3::new(s[9], s[10], s[11]),
        }
    }
}

/// One MPC problem instance.
#[derive(Debug, Clone, Copy)]
pub struct MpcInput<'a> {
    /// Current state.
    pub x0: SrbState,
    /// Reference for knots 1 … N (`reference[k]` is the target of `x_{k+1}`); its yaw is the
    /// planned yaw the dynamics are linearised about.
    pub reference: &'a [SrbState],
    /// Which feet are in stance at knots 0 … N−1.
    pub schedule: &'a HorizonSchedule,
    /// Planned foot positions (world), `foot_pos[k * n_feet + i]`; read only for stance feet.
    pub foot_pos: &'a [Vector3<f64>],
}

/// The result of one solve.
#[derive(Debug, Clone, Default)]
pub struct MpcSolution {
    /// Ground reaction forces (world), `forces[k * n_feet + i]`; zero for swing feet.
    pub forces: Vec<Vector3<f64>>,
    /// Predicted states x_1 … x_N.
    pub predicted: Vec<SrbState>,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Wall time of this solve, including the value updates (and solver setup for a new
    /// contact pattern).
    pub solve_time: Duration,
    /// Whether this solve had to build a new solver (first time this contact pattern is seen).
    pub built_solver: bool,
    /// Final clarabel status.
    pub status: Option<SolverStatus>,
}

impl MpcSolution {
    /// Force of foot `foot` at knot `k`.
    pub fn force(&self, k: usize, foot: usize) -> Vector3<f64> {
        let nf = self.forces.len() / self.predicted.len().max(1);
        self.forces[k * nf + foot]
    }
}

/// A clarabel solver for one contact pattern plus the map from emitted entries to its CSC.
struct PatternQp {
    solver: DefaultSolver<f64>,
    knot_feet: Vec<Vec<usize>>,
    force_col: Vec<usize>,
    perm: Vec<usize>,
    a_vals: Vec<f64>,
    q: Vec<f64>,
    b: Vec<f64>,
}

/// The MPC: configuration, per-pattern solver cache and output buffers.
pub struct SrbMpc {
    cfg: SrbMpcConfig,
    inertia_inv: Matrix3<f64>,
    cache: HashMap<Vec<u32>, PatternQp>,
    key: Vec<u32>,
    psi: Vec<f64>,
    solution: MpcSolution,
}

/// Emits the constraint matrix entries (row, col, value) in a fixed order for a pattern.
#[allow(clippy::too_many_arguments)]
fn emit_a(
    cfg: &SrbMpcConfig,
    inertia_inv: &Matrix3<f64>,
    knot_feet: &[Vec<usize>],
    force_col: &[usize],
    input: &MpcInput,
    psi: &[f64],
    mut put: impl FnMut(usize, usize, f64),
) {
    let n = cfg.horizon;
    let dt = cfg.dt;
    let nf = input.schedule.n_feet;
    for k in 0..n {
        let r0 = NX * k;
        // +x_{k+1}
        for j in 0..NX {
            put(r0 + j, NX * k + j, 1.0);
        }
        // −A x_k (x_0 is data, moved to b)
        if k >= 1 {
            let c0 = NX * (k - 1);
            let (s, c) = psi[k].sin_cos();
            for j in 0..NX {
                put(r0 + j, c0 + j, -1.0);
            }
            // Θ rows, ω columns: −dt Rz(ψ)ᵀ
            put(r0, c0 + 6, -dt * c);
            put(r0, c0 + 7, -dt * s);
            put(r0 + 1, c0 + 6, dt * s);
            put(r0 + 1, c0 + 7, -dt * c);
            put(r0 + 2, c0 + 8, -dt);
            for j in 0..3 {
                put(r0 + 3 + j, c0 + 9 + j, -dt);
            }
        }
        // −B f_k
        let (s, c) = psi[k].sin_cos();
        let rz = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
        let iw_inv = rz * inertia_inv * rz.transpose();
        // Lever arms from the COM at the middle of the knot: the force is held over the knot
        // while the COM moves on, and the start-of-knot COM gave a torque error of
        // f · v dt / 2 that leaned the trunk into the direction of travel (trot roll offset
        // ≈ −0.5 rad per m/s of lateral speed).
        let (com, vel) = if k == 0 {
            (input.x0.pos, input.x0.vel)
        } else {
            (input.reference[k - 1].pos, input.reference[k - 1].vel)
        };
        let com = com + vel * (0.5 * dt);
        for (slot, &foot) in knot_feet[k].iter().enumerate() {
            let col = force_col[k] + 3 * slot;
            let r = input.foot_pos[k * nf + foot] - com;
            let m = iw_inv * r.cross_matrix();
            // exact zero-order hold of the force over the knot: Θ and p also move by ½dt²·accel
            let mt = rz.transpose() * m;
            let h2 = 0.5 * dt * dt;
            for cj in 0..3 {
                for ri in 0..3 {
                    put(r0 + ri, col + cj, -h2 * mt[(ri, cj)]);
                }
                put(r0 + 3 + cj, col + cj, -h2 / cfg.mass);
                for ri in 0..3 {
                    put(r0 + 6 + ri, col + cj, -dt * m[(ri, cj)]);
                }
                put(r0 + 9 + cj, col + cj, -dt / cfg.mass);
            }
        }
    }
    // inequalities
    let mut row = NX * n;
    let mu = cfg.mu;
    let rows = rows_per_force(cfg);
    for k in 0..n {
        for slot in 0..knot_feet[k].len() {
            let col = force_col[k] + 3 * slot;
            put(row, col, 1.0);
            put(row, col + 2, -mu);
            put(row + 1, col, -1.0);
            put(row + 1, col + 2, -mu);
            put(row + 2, col + 1, 1.0);
            put(row + 2, col + 2, -mu);
            put(row + 3, col + 1, -1.0);
            put(row + 3, col + 2, -mu);
            put(row + 4, col + 2, 1.0);
            if rows == 6 {
                put(row + 5, col + 2, -1.0);
            }
            row += rows;
        }
    }
}

impl SrbMpc {
    /// An MPC with the given configuration.
    pub fn new(cfg: SrbMpcConfig) -> Result<Self, MpcError> {
        cfg.validate()?;
        let inertia_inv = cfg.inertia.try_inverse().unwrap_or_else(Matrix3::identity);
        let n = cfg.horizon;
        Ok(Self {
            inertia_inv,
            cache: HashMap::new(),
            key: Vec::with_capacity(n),
            psi: vec![0.0; n],
            solution: MpcSolution::default(),
            cfg,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &SrbMpcConfig {
        &self.cfg
    }

    /// Changes the body-frame inertia (values only: cached solvers stay valid).
    pub fn set_inertia(&mut self, inertia: Matrix3<f64>) -> Result<(), MpcError> {
        let inv = inertia.try_inverse().ok_or(MpcError::Config {
            key: "inertia",
            msg: "must be invertible".into(),
        })?;
        self.cfg.inertia = inertia;
        self.inertia_inv = inv;
        Ok(())
    }

    /// Number of distinct contact patterns seen (one solver each).
    pub fn cached_patterns(&self) -> usize {
        self.cache.len()
    }

    /// The last solution.
    pub fn solution(&self) -> &MpcSolution {
        &self.solution
    }

    fn check(&self, input: &MpcInput) -> Result<(), MpcError> {
        let n = self.cfg.horizon;
        let nf = input.schedule.n_feet;
        let dims = [
            ("reference", n, input.reference.len()),
            ("schedule knots", n, input.schedule.n_knots()),
            ("foot_pos", n * nf, input.foot_pos.len()),
        ];
        for (what, expected, got) in dims {
            if expected != got {
                return Err(MpcError::Dimensions {
                    what,
                    expected,
                    got,
                });
            }
        }
        if nf > 32 {
            return Err(MpcError::Dimensions {
                what: "feet (at most 32)",
                expected: 32,
                got: nf,
            });
        }
        Ok(())
    }

    /// Solves the MPC for `input`; the solution stays available via [`SrbMpc::solution`].
    pub fn solve(&mut self, input: &MpcInput) -> Result<&MpcSolution, MpcError> {
        let start = Instant::now();
        self.check(input)?;
        let cfg = &self.cfg;
        let n = cfg.horizon;
        let nf = input.schedule.n_feet;
        self.psi[0] = input.x0.rpy.z;
        for k in 1..n {
            self.psi[k] = input.reference[k - 1].rpy.z;
        }
        self.key.clear();
        self.key.extend((0..n).map(|k| input.schedule.mask(k)));

        let built = !self.cache.contains_key(&self.key);
        if built {
            if self.cache.len() >= MAX_CACHED_PATTERNS {
                self.cache.clear();
            }
            let qp = Self::build(cfg, &self.inertia_inv, input, &self.psi)?;
            self.cache.insert(self.key.clone(), qp);
        }
        let qp = self
            .cache
            .get_mut(&self.key)
            .ok_or_else(|| MpcError::Setup("pattern cache".into()))?;
        if !built {
            let mut t = 0;
            let (perm, vals) = (&qp.perm, &mut qp.a_vals);
            emit_a(
                cfg,
                &self.inertia_inv,
                &qp.knot_feet,
                &qp.force_col,
                input,
                &self.psi,
                |_, _, v| {
                    vals[perm[t]] = v;
                    t += 1;
                },
            );
            fill_qb(cfg, input, &self.psi, &qp.knot_feet, &mut qp.q, &mut qp.b);
            let upd = qp
                .solver
                .update_A(&qp.a_vals)
                .and_then(|_| qp.solver.update_q(&qp.q))
                .and_then(|_| qp.solver.update_b(&qp.b));
            upd.map_err(|e| MpcError::Setup(e.to_string()))?;
        }
        qp.solver.solve();
        let sol = &qp.solver.solution;
        let status = sol.status;
        let out = &mut self.solution;
        out.status = Some(status);
        out.iterations = sol.iterations;
        out.built_solver = built;
        if !matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
            out.solve_time = start.elapsed();
            return Err(MpcError::Status(status));
        }
        out.forces.clear();
        out.forces.resize(n * nf, Vector3::zeros());
        for k in 0..n {
            for (slot, &foot) in qp.knot_feet[k].iter().enumerate() {
                let c = qp.force_col[k] + 3 * slot;
                out.forces[k * nf + foot] = Vector3::new(sol.x[c], sol.x[c + 1], sol.x[c + 2]);
            }
        }
        out.predicted.clear();
        out.predicted
            .extend((0..n).map(|k| SrbState::from_slice(&sol.x[NX * k..NX * (k + 1)])));
        out.solve_time = start.elapsed();
        Ok(&self.solution)
    }

    fn build(
        cfg: &SrbMpcConfig,
        inertia_inv: &Matrix3<f64>,
        input: &MpcInput,
        psi: &[f64],
    ) -> Result<PatternQp, MpcError> {
        let n = cfg.horizon;
        let knot_feet: Vec<Vec<usize>> = (0..n)
            .map(|k| {
                (0..input.schedule.n_feet)
                    .filter(|&i| input.schedule.in_stance(k, i))
                    .collect()
            })
            .collect();
        let mut force_col = Vec::with_capacity(n);
        let mut col = NX * n;
        for feet in &knot_feet {
            force_col.push(col);
            col += 3 * feet.len();
        }
        let n_var = col;
        let n_forces: usize = knot_feet.iter().map(Vec::len).sum();
        let n_eq = NX * n;
        let n_ineq = rows_per_force(cfg) * n_forces;
        let n_row = n_eq + n_ineq;

        let mut trip: Vec<(usize, usize, f64)> = Vec::new();
        emit_a(
            cfg,
            inertia_inv,
            &knot_feet,
            &force_col,
            input,
            psi,
            |r, c, v| trip.push((r, c, v)),
        );
        let (a, perm) = csc_from_triplets(n_row, n_var, &trip);
        let a_vals = a.nzval.clone();

        // diagonal P (upper triangle = diagonal)
        let w = cfg.state_weights();
        let mut p_diag = Vec::with_capacity(n_var);
        for k in 0..n {
            let f = if k + 1 == n { cfg.terminal_factor } else { 1.0 };
            p_diag.extend(w.iter().map(|x| 2.0 * x * f));
        }
        p_diag.resize(n_var, 2.0 * cfg.w_force);
        let p = CscMatrix::new(
            n_var,
            n_var,
            (0..=n_var).collect(),
            (0..n_var).collect(),
            p_diag,
        );

        let mut q = vec![0.0; n_var];
        let mut b = vec![0.0; n_row];
        fill_qb(cfg, input, psi, &knot_feet, &mut q, &mut b);
        let mut cones = vec![SupportedConeT::ZeroConeT(n_eq)];
        if n_forces > 0 {
            cones.push(SupportedConeT::NonnegativeConeT(n_ineq));
        }
        let solver = DefaultSolver::new(&p, &q, &a, &b, &cones, cfg.settings())
            .map_err(|e| MpcError::Setup(e.to_string()))?;
        Ok(PatternQp {
            solver,
            knot_feet,
            force_col,
            perm,
            a_vals,
            q,
            b,
        })
    }
}

/// Linear cost term and constraint right-hand side for the current input.
fn fill_qb(
    cfg: &SrbMpcConfig,
    input: &MpcInput,
    psi: &[f64],
    knot_feet: &[Vec<usize>],
    q: &mut [f64],
    b: &mut [f64],
) {
    let n = cfg.horizon;
    let dt = cfg.dt;
    let w = cfg.state_weights();
    for k in 0..n {
        let f = if k + 1 == n { cfg.terminal_factor } else { 1.0 };
        let r = input.reference[k].to_array();
        for j in 0..NX {
            q[NX * k + j] = -2.0 * w[j] * f * r[j];
        }
    }
    let mut col = NX * n;
    for feet in knot_feet {
        let share = cfg.mass * GRAVITY / feet.len().max(1) as f64;
        for _ in feet {
            q[col] = 0.0;
            q[col + 1] = 0.0;
            q[col + 2] = -2.0 * cfg.w_force * share.clamp(cfg.f_min, cfg.f_max);
            col += 3;
        }
    }
    // dynamics: x_{k+1} − A_k x_k − B_k f_k = g dt (+ A_0 x_0 for k = 0)
    b[..NX * n].fill(0.0);
    for k in 0..n {
        b[NX * k + 5] = -0.5 * GRAVITY * dt * dt;
        b[NX * k + 11] = -GRAVITY * dt;
    }
    let x0 = input.x0.to_array();
    let (s, c) = psi[0].sin_cos();
    for j in 0..NX {
        b[j] += x0[j];
    }
    b[0] += dt * (c * x0[6] + s * x0[7]);
    b[1] += dt * (-s * x0[6] + c * x0[7]);
    b[2] += dt * x0[8];
    for j in 0..3 {
        b[3 + j] += dt * x0[9 + j];
    }
    // inequalities: pyramid faces ≤ 0, f_z ≤ f_max, −f_z ≤ −f_min
    let mut row = NX * n;
    let rows = rows_per_force(cfg);
    for feet in knot_feet {
        for _ in feet {
            b[row..row + 4].fill(0.0);
            b[row + 4] = cfg.f_max;
            if rows == 6 {
                b[row + 5] = -cfg.f_min;
            }
            row += rows;
        }
    }
}

/// CSC matrix from triplets without duplicates, and the position of each triplet in `nzval`.
fn csc_from_triplets(
    m: usize,
    n: usize,
    trip: &[(usize, usize, f64)],
) -> (CscMatrix<f64>, Vec<usize>) {
    let mut order: Vec<usize> = (0..trip.len()).collect();
    order.sort_by_key(|&t| (trip[t].1, trip[t].0));
    let mut colptr = vec![0usize; n + 1];
    let mut rowval = Vec::with_capacity(trip.len());
    let mut nzval = Vec::with_capacity(trip.len());
    let mut perm = vec![0usize; trip.len()];
    for (pos, &t) in order.iter().enumerate() {
        let (r, c, v) = trip[t];
        debug_assert!(
            pos == 0 || (trip[order[pos - 1]].1, trip[order[pos - 1]].0) != (c, r),
            "duplicate entry ({r}, {c})"
        );
        colptr[c + 1] += 1;
        rowval.push(r);
        nzval.push(v);
        perm[t] = pos;
    }
    for c in 0..n {
        colptr[c + 1] += colptr[c];
    }
    (CscMatrix::new(m, n, colptr, rowval, nzval), perm)
}
