//! Contact-space solve: unilateral rows (contact normals, joint stops) and Coulomb friction
//! discs, by projected Gauss–Seidel on the Delassus operator A = J M⁻¹ Jᵀ, warm-started.
//!
//! Rows are velocity-level impulses over one step. A row whose points are apart (gap ≥ 0) is
//! hard and speculative: the gap may close within the step but not overshoot. A row already
//! penetrating is soft: its target push-out velocity comes from a spring–damper and its
//! regularisation R = A_ii / X makes the impulse a function of the violation, the same soft
//! step as rapier's contacts (Box2D's "soft step"; MuJoCo's solref plays the same role).

use super::mass_factor::MassFactor;

/// Maximum Gauss–Seidel sweeps per step.
const MAX_SWEEPS: usize = 200;
/// Stop when no impulse moved more than this, relative to the largest impulse.
const RELATIVE_TOLERANCE: f64 = 1e-9;

/// How a group of rows is projected.
#[derive(Debug, Clone, Copy)]
enum Block {
    /// A normal row followed by two tangent rows, friction coefficient `mu`.
    Contact { row: usize, mu: f64 },
    /// One row with a non-negative impulse.
    Unilateral { row: usize },
}

/// Rows of one step and the buffers of their solve, reused from step to step.
pub(crate) struct ConstraintSolver {
    nv: usize,
    rows: usize,
    /// Row-major Jacobian rows (rows × nv).
    j: Vec<f64>,
    /// Row r holds M⁻¹ J_rᵀ.
    minv_jt: Vec<f64>,
    /// Delassus operator (rows × rows, row-major with stride `rows`).
    a: Vec<f64>,
    /// Row velocity of the free motion, J_r v_free.
    free: Vec<f64>,
    bias: Vec<f64>,
    /// Whether the row is regularised (soft).
    soft: Vec<bool>,
    reg: Vec<f64>,
    lambda: Vec<f64>,
    blocks: Vec<Block>,
    sweeps: usize,
}

/// The softness of penetrating rows, from a natural frequency and a damping ratio.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Softness {
    /// Push-out velocity per metre (or radian) of violation, 1/s.
    pub bias_rate: f64,
    /// X in R = A_ii / X.
    pub stiffness_ratio: f64,
}

impl Softness {
    /// The soft step of a spring with natural frequency `hz` and damping ratio `zeta` at step `dt`.
    pub fn new(hz: f64, zeta: f64, dt: f64) -> Self {
        let omega = std::f64::consts::TAU * hz;
        let h_omega = dt * omega;
        Self {
            bias_rate: omega / (2.0 * zeta + h_omega),
            stiffness_ratio: h_omega * (2.0 * zeta + h_omega),
        }
    }
}

impl ConstraintSolver {
    /// A solver for `nv` velocity coordinates with room for `rows` rows before it grows.
    pub fn new(nv: usize, rows: usize) -> Self {
        Self {
            nv,
            rows: 0,
            j: Vec::with_capacity(rows * nv),
            minv_jt: Vec::with_capacity(rows * nv),
            a: Vec::with_capacity(rows * rows),
            free: Vec::with_capacity(rows),
            bias: Vec::with_capacity(rows),
            soft: Vec::with_capacity(rows),
            reg: Vec::with_capacity(rows),
            lambda: Vec::with_capacity(rows),
            blocks: Vec::with_capacity(rows),
            sweeps: 0,
        }
    }

    /// Forgets the rows of the last step.
    pub fn clear(&mut self) {
        self.rows = 0;
        self.j.clear();
        self.bias.clear();
        self.soft.clear();
        self.lambda.clear();
        self.blocks.clear();
    }

    fn push_row(&mut self, bias: f64, soft: bool, warm: f64) -> usize {
        self.j.resize(self.j.len() + self.nv, 0.0);
        self.bias.push(bias);
        self.soft.push(soft);
        self.lambda.push(warm);
        self.rows += 1;
        self.rows - 1
    }

    /// Mutable Jacobian row `r`.
    pub fn row_mut(&mut self, r: usize) -> &mut [f64] {
        &mut self.j[r * self.nv..(r + 1) * self.nv]
    }

    /// Adds a contact (normal row, then two tangent rows; fill them with [`Self::row_mut`])
    /// and returns its first row. `bias` is the normal row's velocity offset; `warm` the
    /// impulses of the same contact in the last step.
    pub fn add_contact(&mut self, mu: f64, bias: f64, soft: bool, warm: [f64; 3]) -> usize {
        let r = self.push_row(bias, soft, warm[0].max(0.0));
        self.push_row(0.0, false, warm[1]);
        self.push_row(0.0, false, warm[2]);
        self.blocks.push(Block::Contact { row: r, mu });
        r
    }

    /// Adds a row whose impulse is non-negative (a joint stop) and returns it.
    pub fn add_unilateral(&mut self, bias: f64, soft: bool, warm: f64) -> usize {
        let r = self.push_row(bias, soft, warm.max(0.0));
        self.blocks.push(Block::Unilateral { row: r });
        r
    }

    /// Impulse of row `r` after [`Self::solve`].
    pub fn impulse(&self, r: usize) -> f64 {
        self.lambda[r]
    }

    /// Gauss–Seidel sweeps the last solve took.
    pub fn sweeps(&self) -> usize {
        self.sweeps
    }

    /// Builds A = J M⁻¹ Jᵀ and the free row velocities, then solves for the impulses.
    pub fn solve(&mut self, factor: &MassFactor, v_free: &[f64], softness: Softness) {
        let (n, nv) = (self.rows, self.nv);
        self.sweeps = 0;
        if n == 0 {
            return;
        }
        self.minv_jt.clear();
        self.minv_jt.extend_from_slice(&self.j);
        for r in 0..n {
            factor.solve_in_place(&mut self.minv_jt[r * nv..(r + 1) * nv]);
        }
        self.a.clear();
        self.a.resize(n * n, 0.0);
        for r in 0..n {
            let jr = &self.j[r * nv..(r + 1) * nv];
            for c in r..n {
                let mc = &self.minv_jt[c * nv..(c + 1) * nv];
                let v: f64 = jr.iter().zip(mc).map(|(x, y)| x * y).sum();
                self.a[r * n + c] = v;
                self.a[c * n + r] = v;
            }
        }
        self.free.clear();
        self.reg.clear();
        for r in 0..n {
            let jr = &self.j[r * nv..(r + 1) * nv];
            self.free
                .push(jr.iter().zip(v_free).map(|(x, y)| x * y).sum::<f64>());
            let reg = if self.soft[r] {
                self.a[r * n + r] / softness.stiffness_ratio
            } else {
                0.0
            };
            self.reg.push(reg);
        }
        for sweep in 0..MAX_SWEEPS {
            let mut moved = 0.0f64;
            let mut largest = 0.0f64;
            for b in 0..self.blocks.len() {
                match self.blocks[b] {
                    Block::Unilateral { row } => {
                        let d = self.project_unilateral(row);
                        moved = moved.max(d);
                        largest = largest.max(self.lambda[row]);
                    }
                    Block::Contact { row, mu } => {
                        let d = self.project_unilateral(row);
                        moved = moved.max(d).max(self.project_friction(row, mu));
                        largest = largest.max(self.lambda[row]);
                    }
                }
            }
            self.sweeps = sweep + 1;
            if moved <= RELATIVE_TOLERANCE * largest.max(1e-12) {
                break;
            }
        }
    }

    /// Row velocity J_r v⁺ under the current impulses.
    fn velocity(&self, r: usize) -> f64 {
        let n = self.rows;
        let a = &self.a[r * n..(r + 1) * n];
        self.free[r] + a.iter().zip(&self.lambda).map(|(x, y)| x * y).sum::<f64>()
    }

    fn project_unilateral(&mut self, r: usize) -> f64 {
        let n = self.rows;
        let u = self.velocity(r);
        let diag = self.a[r * n + r] + self.reg[r];
        if diag <= 0.0 {
            return 0.0;
        }
        let old = self.lambda[r];
        let new = (old - (u + self.bias[r] + self.reg[r] * old) / diag).max(0.0);
        self.lambda[r] = new;
        (new - old).abs()
    }

    fn project_friction(&mut self, r: usize, mu: f64) -> f64 {
        let n = self.rows;
        let (t1, t2) = (r + 1, r + 2);
        let (u1, u2) = (self.velocity(t1), self.velocity(t2));
        let (a11, a12, a22) = (
            self.a[t1 * n + t1],
            self.a[t1 * n + t2],
            self.a[t2 * n + t2],
        );
        let det = a11 * a22 - a12 * a12;
        let (old1, old2) = (self.lambda[t1], self.lambda[t2]);
        let (mut l1, mut l2) = if det > 1e-14 * (a11 * a22).max(1e-300) {
            (
                old1 - (a22 * u1 - a12 * u2) / det,
                old2 - (a11 * u2 - a12 * u1) / det,
            )
        } else if a11 > 0.0 && a22 > 0.0 {
            (old1 - u1 / a11, old2 - u2 / a22)
        } else {
            (0.0, 0.0)
        };
        let limit = mu * self.lambda[r];
        let norm = (l1 * l1 + l2 * l2).sqrt();
        if norm > limit {
            let s = if norm > 0.0 { limit / norm } else { 0.0 };
            l1 *= s;
            l2 *= s;
        }
        self.lambda[t1] = l1;
        self.lambda[t2] = l2;
        (l1 - old1).abs().max((l2 - old2).abs())
    }

    /// Adds the velocity change of the impulses, Σ_r λ_r M⁻¹ J_rᵀ, to `v`.
    pub fn apply(&self, v: &mut [f64]) {
        let nv = self.nv;
        for r in 0..self.rows {
            let l = self.lambda[r];
            if l == 0.0 {
                continue;
            }
            for (vi, m) in v.iter_mut().zip(&self.minv_jt[r * nv..(r + 1) * nv]) {
                *vi += l * m;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    /// A point mass of 2 kg (three coordinates) falling onto the ground.
    fn point_mass() -> MassFactor {
        let mut f = MassFactor::dense(3);
        assert!(f.factor(&(DMatrix::identity(3, 3) * 2.0)));
        f
    }

    #[test]
    fn a_resting_contact_cancels_the_approach_and_friction_stops_sliding() {
        let f = point_mass();
        let mut s = ConstraintSolver::new(3, 3);
        let r = s.add_contact(1.0, 0.0, false, [0.0; 3]);
        s.row_mut(r).copy_from_slice(&[0.0, 0.0, 1.0]);
        s.row_mut(r + 1).copy_from_slice(&[1.0, 0.0, 0.0]);
        s.row_mut(r + 2).copy_from_slice(&[0.0, 1.0, 0.0]);
        // Sliding at 0.001 m/s, approaching at 0.01 m/s: friction (μ = 1) can stop it.
        let mut v = [0.001, 0.0, -0.01];
        s.solve(&f, &v, Softness::new(300.0, 5.0, 1e-3));
        s.apply(&mut v);
        assert!(v.iter().all(|x| x.abs() < 1e-12), "{v:?}");
        assert!((s.impulse(r) - 0.02).abs() < 1e-12);
    }

    #[test]
    fn friction_is_bounded_by_the_cone() {
        let f = point_mass();
        let mut s = ConstraintSolver::new(3, 3);
        let r = s.add_contact(0.5, 0.0, false, [0.0; 3]);
        s.row_mut(r).copy_from_slice(&[0.0, 0.0, 1.0]);
        s.row_mut(r + 1).copy_from_slice(&[1.0, 0.0, 0.0]);
        s.row_mut(r + 2).copy_from_slice(&[0.0, 1.0, 0.0]);
        let mut v = [3.0, 4.0, -0.01];
        s.solve(&f, &v, Softness::new(300.0, 5.0, 1e-3));
        s.apply(&mut v);
        let t = (s.impulse(r + 1).powi(2) + s.impulse(r + 2).powi(2)).sqrt();
        assert!((t - 0.5 * s.impulse(r)).abs() < 1e-12, "{t}");
        // Kinetic friction slows the slide along its own direction.
        assert!((v[1] / v[0] - 4.0 / 3.0).abs() < 1e-9 && v[0] < 3.0);
    }

    #[test]
    fn a_gap_may_close_but_not_overshoot() {
        let f = point_mass();
        let mut s = ConstraintSolver::new(3, 1);
        // 5 mm apart at 1 ms: approaching at 2 m/s would overshoot by 1 mm.
        let r = s.add_unilateral(0.005 / 1e-3, false, 0.0);
        s.row_mut(r).copy_from_slice(&[0.0, 0.0, 1.0]);
        let mut v = [0.0, 0.0, -6.0];
        s.solve(&f, &v, Softness::new(300.0, 5.0, 1e-3));
        s.apply(&mut v);
        assert!((v[2] + 5.0).abs() < 1e-12, "{v:?}");
        let mut slow = [0.0, 0.0, -1.0];
        s.solve(&f, &slow, Softness::new(300.0, 5.0, 1e-3));
        s.apply(&mut slow);
        assert_eq!(slow[2], -1.0);
    }
}
