//! The joint-space mass matrix factorised in place (dense Cholesky), once per step, reused for
//! the free velocity and for every column of the contact operator.

use nalgebra::DMatrix;

/// Lower-triangular Cholesky factor `L` with `M = L Lᵀ`, stored row-major in a buffer sized once.
pub(crate) struct MassFactor {
    n: usize,
    l: Vec<f64>,
}

impl MassFactor {
    /// A factor for `n × n` matrices.
    pub fn new(n: usize) -> Self {
        Self {
            n,
            l: vec![0.0; n * n],
        }
    }

    /// Factorises `m` (its lower triangle is read); `false` when it is not positive definite.
    pub fn factor(&mut self, m: &DMatrix<f64>) -> bool {
        let n = self.n;
        let l = &mut self.l;
        for j in 0..n {
            let mut d = m[(j, j)];
            for k in 0..j {
                d -= l[j * n + k] * l[j * n + k];
            }
            // Not positive, or NaN.
            if d.is_nan() || d <= 0.0 {
                return false;
            }
            let djj = d.sqrt();
            l[j * n + j] = djj;
            for i in (j + 1)..n {
                let mut s = m[(i, j)];
                for k in 0..j {
                    s -= l[i * n + k] * l[j * n + k];
                }
                l[i * n + j] = s / djj;
            }
        }
        true
    }

    /// Overwrites `x` with `M⁻¹ x`.
    pub fn solve_in_place(&self, x: &mut [f64]) {
        let n = self.n;
        let l = &self.l;
        for i in 0..n {
            let mut s = x[i];
            for k in 0..i {
                s -= l[i * n + k] * x[k];
            }
            x[i] = s / l[i * n + i];
        }
        for i in (0..n).rev() {
            let mut s = x[i];
            for k in (i + 1)..n {
                s -= l[k * n + i] * x[k];
            }
            x[i] = s / l[i * n + i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_symmetric_positive_definite_system() {
        let a = DMatrix::from_fn(5, 5, |i, j| 1.0 / (1.0 + i as f64 + j as f64));
        let m = &a * a.transpose() + DMatrix::identity(5, 5);
        let mut f = MassFactor::new(5);
        assert!(f.factor(&m));
        let b = [1.0, -2.0, 0.5, 3.0, -1.0];
        let mut x = b;
        f.solve_in_place(&mut x);
        let back = &m * nalgebra::DVector::from_column_slice(&x);
        for i in 0..5 {
            assert!((back[i] - b[i]).abs() < 1e-12, "{back} vs {b:?}");
        }
    }

    #[test]
    fn refuses_an_indefinite_matrix() {
        let mut m = DMatrix::identity(3, 3);
        m[(1, 1)] = -1.0;
        assert!(!MassFactor::new(3).factor(&m));
    }
}
