//! The joint-space mass matrix factorised in place, once per step, reused for the free velocity
//! and for every column of the contact operator.
//!
//! The factorisation is Featherstone's LᵀDL for kinematic trees (RBDA §6.5): `M = Lᵀ D L` with
//! `L` unit lower-triangular and nonzero only where the column's dof is an ancestor of the
//! row's. Eliminating from the leaves up creates no fill-in, so a factor costs Σ d(d+1)/2 over
//! the dofs' depths d instead of n³/6, and a solve the sum of the depths instead of n²: for Go2
//! (18 dofs, legs three deep under the six base dofs) a solve touches 99 entries of `L` in each
//! pass against 153 for a dense Cholesky's triangle, and the step does one solve per contact
//! row.

use nalgebra::DMatrix;

/// No parent: a root dof.
const ROOT: usize = usize::MAX;

/// `L` (unit diagonal implied, strictly-lower ancestor entries used) and `D` of `M = Lᵀ D L`.
pub(crate) struct MassFactor {
    n: usize,
    /// Parent dof of each dof (`ROOT` for none); parents come before children.
    parent: Vec<usize>,
    /// Row-major n × n; only (row, ancestor) entries and the diagonal are read or written.
    l: Vec<f64>,
    /// The pivots `D`, one per dof.
    d: Vec<f64>,
}

impl MassFactor {
    /// A factor for the tree whose dof `i` has parent dof `parent[i]` (`None` for a root);
    /// parents must precede their children.
    pub fn new(parent: &[Option<usize>]) -> Self {
        let n = parent.len();
        let parent: Vec<usize> = parent
            .iter()
            .enumerate()
            .map(|(i, p)| match p {
                Some(p) => {
                    assert!(*p < i, "dof {i}'s parent {p} does not precede it");
                    *p
                }
                None => ROOT,
            })
            .collect();
        Self {
            n,
            parent,
            l: vec![0.0; n * n],
            d: vec![0.0; n],
        }
    }

    /// A factor for a dense `n × n` matrix: the chain tree, each dof the parent of the next.
    #[cfg(test)]
    pub fn dense(n: usize) -> Self {
        let parent: Vec<Option<usize>> = (0..n).map(|i| i.checked_sub(1)).collect();
        Self::new(&parent)
    }

    /// Factorises `m` (its lower triangle is read, and only at (dof, ancestor) entries: the
    /// others are zero for a tree's mass matrix); `false` when it is not positive definite.
    pub fn factor(&mut self, m: &DMatrix<f64>) -> bool {
        let n = self.n;
        let (l, d, parent) = (&mut self.l, &mut self.d, &self.parent);
        for k in 0..n {
            l[k * n + k] = m[(k, k)];
            let mut i = parent[k];
            while i != ROOT {
                l[k * n + i] = m[(k, i)];
                i = parent[i];
            }
        }
        for k in (0..n).rev() {
            let dk = l[k * n + k];
            // Not positive, or NaN.
            if dk.is_nan() || dk <= 0.0 {
                return false;
            }
            d[k] = dk;
            let mut i = parent[k];
            while i != ROOT {
                let a = l[k * n + i] / dk;
                let mut j = i;
                while j != ROOT {
                    l[i * n + j] -= a * l[k * n + j];
                    j = parent[j];
                }
                l[k * n + i] = a;
                i = parent[i];
            }
        }
        true
    }

    /// Overwrites `x` with `M⁻¹ x`.
    pub fn solve_in_place(&self, x: &mut [f64]) {
        let n = self.n;
        let (l, d, parent) = (&self.l, &self.d, &self.parent);
        // Lᵀ z = x, from the leaves up: each dof's value is final once its subtree is done.
        for i in (0..n).rev() {
            let xi = x[i];
            let mut j = parent[i];
            while j != ROOT {
                x[j] -= l[i * n + j] * xi;
                j = parent[j];
            }
        }
        for (x, d) in x.iter_mut().zip(d) {
            *x /= d;
        }
        // L x = z, from the roots down.
        for i in 0..n {
            let mut s = x[i];
            let mut j = parent[i];
            while j != ROOT {
                s -= l[i * n + j] * x[j];
                j = parent[j];
            }
            x[i] = s;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_solves(f: &mut MassFactor, m: &DMatrix<f64>, b: &[f64]) {
        assert!(f.factor(m));
        let mut x = b.to_vec();
        f.solve_in_place(&mut x);
        let back = m * nalgebra::DVector::from_column_slice(&x);
        for i in 0..b.len() {
            assert!((back[i] - b[i]).abs() < 1e-12, "{back} vs {b:?}");
        }
    }

    #[test]
    fn solves_a_symmetric_positive_definite_system() {
        let a = DMatrix::from_fn(5, 5, |i, j| 1.0 / (1.0 + i as f64 + j as f64));
        let m = &a * a.transpose() + DMatrix::identity(5, 5);
        assert_solves(&mut MassFactor::dense(5), &m, &[1.0, -2.0, 0.5, 3.0, -1.0]);
    }

    #[test]
    fn solves_a_branching_tree_without_reading_across_branches() {
        // A two-dof base with two three-dof legs: M = Lᵀ D L with L nonzero only at
        // (dof, ancestor), so M is zero across the legs. Entries across the legs are then set
        // to garbage, which a tree factor must not read.
        let parent = [
            None,
            Some(0),
            Some(1),
            Some(2),
            Some(3),
            Some(1),
            Some(5),
            Some(6),
        ];
        let n = parent.len();
        let ancestor = |i: usize, j: usize| {
            let mut k = parent[i];
            while let Some(p) = k {
                if p == j {
                    return true;
                }
                k = parent[p];
            }
            false
        };
        let l = DMatrix::from_fn(n, n, |i, j| match () {
            _ if i == j => 1.0,
            _ if ancestor(i, j) => 0.3 * ((i * 7 + j * 3) % 5) as f64 - 0.6,
            _ => 0.0,
        });
        let d = DMatrix::from_diagonal(&nalgebra::DVector::from_fn(n, |i, _| 1.0 + i as f64));
        let m = l.transpose() * d * &l;
        let b: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        let mut f = MassFactor::new(&parent);
        assert_solves(&mut f, &m, &b);
        let mut garbage = m.clone();
        for i in 0..n {
            for j in 0..n {
                if i != j && !ancestor(i, j) && !ancestor(j, i) {
                    assert!(
                        m[(i, j)].abs() < 1e-12,
                        "M is not tree-sparse at ({i}, {j})"
                    );
                    garbage[(i, j)] = 1e3;
                }
            }
        }
        assert!(f.factor(&garbage));
        let mut x = b.clone();
        f.solve_in_place(&mut x);
        let back = &m * nalgebra::DVector::from_column_slice(&x);
        for i in 0..n {
            assert!((back[i] - b[i]).abs() < 1e-12, "{back} vs {b:?}");
        }
    }

    #[test]
    fn refuses_an_indefinite_matrix() {
        let mut m = DMatrix::identity(3, 3);
        m[(1, 1)] = -1.0;
        assert!(!MassFactor::dense(3).factor(&m));
    }
}
