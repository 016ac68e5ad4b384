//! Branch-induced sparse `L^T L` factorisation of a joint-space inertia matrix (Featherstone,
//! *Rigid Body Dynamics Algorithms*, 2008, section 6.5, algorithm "LTL").
//!
//! For a kinematic tree, `M[i][j] != 0` only if DOF `j` is an ancestor of `i` (or vice versa).
//! Factorising `M = L^T L` with `L` lower triangular *from the leaves up* produces no fill-in:
//! `L[i][j] != 0` only for `j` an ancestor of `i`. Then `L^-T x` and `L^-1 x` touch only the
//! ancestors of the non-zeros of `x`, so `Y = L^-T J^T` for a foot Jacobian `J` is non-zero only
//! on that foot's branch, and the Delassus matrix `W = J M^-1 J^T = Y^T Y` is cheap.
//!
//! Hand-written because dense factorisations (faer, nalgebra) do not exploit the tree sparsity,
//! which is what makes the simulator step fast.

use nalgebra::{DMatrix, DVector};

/// Root marker in a DOF parent table.
pub const NO_PARENT: usize = usize::MAX;

/// Workspace for the factorisation of an `nv x nv` matrix with a given DOF parent table.
#[derive(Debug, Clone)]
pub struct TreeCholesky {
    parent: Vec<usize>,
    /// Factor `L` (lower triangle, tree entries only are meaningful).
    l: DMatrix<f64>,
}

impl TreeCholesky {
    /// Creates the workspace. `parent[i]` is the parent DOF of DOF `i` (`NO_PARENT` for a root),
    /// with `parent[i] < i`.
    ///
    /// # Panics
    /// If a parent index is not smaller than its child's (not a depth-first DOF order).
    #[must_use]
    pub fn new(parent: &[usize]) -> Self {
        for (i, &p) in parent.iter().enumerate() {
            assert!(p == NO_PARENT || p < i, "DOF parents must precede children");
        }
        let n = parent.len();
        Self {
            parent: parent.to_vec(),
            l: DMatrix::zeros(n, n),
        }
    }

    /// DOF parent table.
    #[must_use]
    pub fn parents(&self) -> &[usize] {
        &self.parent
    }

    /// Factorises `m` (symmetric positive definite; only the lower triangle's tree entries are
    /// read). Returns `false` if a pivot is not strictly positive (not SPD).
    ///
    /// # Panics
    /// If `m` is not `nv x nv`.
    pub fn factor(&mut self, m: &DMatrix<f64>) -> bool {
        let n = self.parent.len();
        assert!(m.nrows() == n && m.ncols() == n);
        // Copy the tree entries of the lower triangle (column-major storage: (i, j) at j n + i).
        let src = m.as_slice();
        let l = self.l.as_mut_slice();
        let par = &self.parent;
        for k in 0..n {
            let mut j = k;
            while j != NO_PARENT {
                l[j * n + k] = src[j * n + k];
                j = par[j];
            }
        }
        for k in (0..n).rev() {
            let d = l[k * n + k];
            if d.is_nan() || d <= 0.0 {
                return false;
            }
            let a = d.sqrt();
            let inv = 1.0 / a;
            l[k * n + k] = a;
            let mut i = par[k];
            while i != NO_PARENT {
                l[i * n + k] *= inv;
                i = par[i];
            }
            let mut i = par[k];
            while i != NO_PARENT {
                let lki = l[i * n + k];
                let mut j = i;
                while j != NO_PARENT {
                    l[j * n + i] -= lki * l[j * n + k];
                    j = par[j];
                }
                i = par[i];
            }
        }
        true
    }

    /// Entry `L[i][j]` of the factor (meaningful for `j` an ancestor of `i` or `j == i`).
    #[must_use]
    pub fn entry(&self, i: usize, j: usize) -> f64 {
        self.l[(i, j)]
    }

    /// In place `x <- L^-T x` (touches only ancestors of the non-zeros of `x`).
    pub fn solve_lt(&self, x: &mut [f64]) {
        for i in (0..self.parent.len()).rev() {
            if x[i] == 0.0 {
                continue;
            }
            x[i] /= self.l[(i, i)];
            let xi = x[i];
            let mut j = self.parent[i];
            while j != NO_PARENT {
                x[j] -= self.l[(i, j)] * xi;
                j = self.parent[j];
            }
        }
    }

    /// In place `x <- L^-1 x`.
    pub fn solve_l(&self, x: &mut [f64]) {
        for i in 0..self.parent.len() {
            let mut acc = x[i];
            let mut j = self.parent[i];
            while j != NO_PARENT {
                acc -= self.l[(i, j)] * x[j];
                j = self.parent[j];
            }
            x[i] = acc / self.l[(i, i)];
        }
    }

    /// In place `x <- M^-1 x`.
    pub fn solve(&self, x: &mut DVector<f64>) {
        self.solve_lt(x.as_mut_slice());
        self.solve_l(x.as_mut_slice());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn tree_factor_solves_like_dense() {
        // A branched tree: 0-1-2 base chain, then two legs 3-4 and 5-6 off DOF 2.
        let parent = [NO_PARENT, 0, 1, 2, 3, 2, 5];
        let n = parent.len();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        // Build M = sum over DOFs of a_k a_k^T restricted to ancestor sets (tree-sparse SPD).
        let mut m = DMatrix::<f64>::identity(n, n) * 0.5;
        for k in 0..n {
            let mut set = vec![];
            let mut j = k;
            while j != NO_PARENT {
                set.push(j);
                j = parent[j];
            }
            let a: Vec<f64> = set.iter().map(|_| rng.random_range(-1.0..1.0)).collect();
            for (x, &i) in set.iter().enumerate() {
                for (y, &j) in set.iter().enumerate() {
                    m[(i, j)] += a[x] * a[y];
                }
            }
        }
        let mut f = TreeCholesky::new(&parent);
        assert!(f.factor(&m));
        let b = DVector::from_fn(n, |i, _| i as f64 - 2.0);
        let mut x = b.clone();
        f.solve(&mut x);
        assert!((&m * &x - &b).amax() < 1e-12);
        let mut e = vec![0.0; n];
        e[4] = 1.0;
        f.solve_lt(&mut e);
        // Non-zeros only on the ancestors of 4: {0, 1, 2, 3, 4}.
        assert_eq!(e[5], 0.0);
        assert_eq!(e[6], 0.0);
    }
}
