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
///
/// Storage: row `i` of `L` is kept packed as `L[i][a_0], ..., L[i][a_{d-1}], L[i][i]`, with
/// `a_0 < ... < a_{d-1}` the `d` ancestors of DOF `i` (its only non-zeros). Because the
/// ancestors of an ancestor `a_p` of `i` are exactly `a_0 .. a_{p-1}`, every update of the
/// factorisation and of a solve along a root-to-leaf chain is a contiguous slice operation.
#[derive(Debug, Clone)]
pub struct TreeCholesky {
    parent: Vec<usize>,
    /// Ancestors of each DOF, ascending, packed: DOF `i`'s are `anc[start[i]..start[i] + depth]`.
    anc: Vec<usize>,
    /// Start of row `i` in `anc` and `rows`; row `i` has `start[i + 1] - start[i]` entries (its
    /// ancestors, then the diagonal).
    start: Vec<usize>,
    /// Packed rows of `L`.
    rows: Vec<f64>,
    /// `1 / L[i][i]`.
    inv_diag: Vec<f64>,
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
        let mut anc = Vec::new();
        let mut start = Vec::with_capacity(n + 1);
        for i in 0..n {
            start.push(anc.len());
            let mut chain = Vec::new();
            let mut j = parent[i];
            while j != NO_PARENT {
                chain.push(j);
                j = parent[j];
            }
            chain.reverse();
            anc.extend_from_slice(&chain);
            // The diagonal's slot (its `anc` entry is the DOF itself).
            anc.push(i);
        }
        start.push(anc.len());
        Self {
            parent: parent.to_vec(),
            rows: vec![0.0; anc.len()],
            anc,
            start,
            inv_diag: vec![0.0; n],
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
        self.factor_shifted(m, None)
    }

    /// Factorises `m + diag(shift)` (`shift` of length `nv`, `None` for zero); see
    /// [`factor`](Self::factor).
    ///
    /// # Panics
    /// If `m` is not `nv x nv` or `shift` is not `nv` long.
    pub fn factor_shifted(&mut self, m: &DMatrix<f64>, shift: Option<&[f64]>) -> bool {
        climb_core::linalg::vectorized(FactorShifted(self, m, shift))
    }

    /// [`Self::factor_shifted`]'s body (compiled for AVX2 where the CPU has it, the same
    /// arithmetic).
    #[inline(always)]
    fn factor_now(&mut self, m: &DMatrix<f64>, shift: Option<&[f64]>) -> bool {
        let n = self.parent.len();
        assert!(m.nrows() == n && m.ncols() == n);
        if let Some(s) = shift {
            assert_eq!(s.len(), n);
        }
        // Copy the tree entries of the lower triangle (column-major storage: (i, j) at j n + i).
        let src = m.as_slice();
        for i in 0..n {
            let (s0, s1) = (self.start[i], self.start[i + 1]);
            for (r, &j) in self.rows[s0..s1].iter_mut().zip(&self.anc[s0..s1]) {
                *r = src[j * n + i];
            }
            if let Some(s) = shift {
                self.rows[s1 - 1] += s[i];
            }
        }
        for k in (0..n).rev() {
            let (s0, s1) = (self.start[k], self.start[k + 1]);
            let d = self.rows[s1 - 1];
            if d.is_nan() || d <= 0.0 {
                return false;
            }
            let a = d.sqrt();
            let inv = 1.0 / a;
            self.rows[s1 - 1] = a;
            self.inv_diag[k] = inv;
            let depth = s1 - 1 - s0;
            for r in &mut self.rows[s0..s0 + depth] {
                *r *= inv;
            }
            // L[i][j] -= L[k][i] L[k][j] for every ancestor i of k and j <= i on i's chain:
            // row i (depth p) is updated by the first p + 1 entries of row k.
            let (head, tail) = self.rows.split_at_mut(s0);
            let lk = &tail[..depth];
            for p in 0..depth {
                let i = self.anc[s0 + p];
                let si = self.start[i];
                let lki = lk[p];
                for (x, &y) in head[si..si + p + 1].iter_mut().zip(&lk[..=p]) {
                    *x -= lki * y;
                }
            }
        }
        true
    }

    /// Entry `L[i][j]` of the factor (meaningful for `j` an ancestor of `i` or `j == i`; 0
    /// otherwise).
    #[must_use]
    pub fn entry(&self, i: usize, j: usize) -> f64 {
        let (s0, s1) = (self.start[i], self.start[i + 1]);
        self.anc[s0..s1]
            .iter()
            .position(|&a| a == j)
            .map_or(0.0, |p| self.rows[s0 + p])
    }

    /// In place `x <- L^-T x` (touches only ancestors of the non-zeros of `x`).
    pub fn solve_lt(&self, x: &mut [f64]) {
        for i in (0..self.parent.len()).rev() {
            if x[i] == 0.0 {
                continue;
            }
            let xi = x[i] * self.inv_diag[i];
            x[i] = xi;
            let (s0, s1) = (self.start[i], self.start[i + 1] - 1);
            for (&j, &l) in self.anc[s0..s1].iter().zip(&self.rows[s0..s1]) {
                x[j] -= l * xi;
            }
        }
    }

    /// In place `x <- L^-1 x`.
    pub fn solve_l(&self, x: &mut [f64]) {
        for i in 0..self.parent.len() {
            let (s0, s1) = (self.start[i], self.start[i + 1] - 1);
            let mut acc = x[i];
            for (&j, &l) in self.anc[s0..s1].iter().zip(&self.rows[s0..s1]) {
                acc -= l * x[j];
            }
            x[i] = acc * self.inv_diag[i];
        }
    }

    /// In place `x <- M^-1 x`.
    pub fn solve(&self, x: &mut DVector<f64>) {
        self.solve_lt(x.as_mut_slice());
        self.solve_l(x.as_mut_slice());
    }

    /// In place `y <- L_p^-T y` for `rows` vectors restricted to the root-to-leaf chain `path`
    /// (ascending DOFs, each the parent of the next): `y` holds `rows` vectors of stride
    /// `stride` (`>= path.len()`), entry `r` of a vector being its value at DOF `path[r]`.
    /// Since the ancestors of `path[r]` are `path[..r]`, this equals [`solve_lt`](Self::solve_lt)
    /// on vectors supported on the chain, and the result stays on the chain.
    ///
    /// # Panics
    /// If `path` is not a chain of this tree or `y` is shorter than `rows * stride`.
    ///
    /// Inlined into its callers (`Simulator::build_constraints` runs it compiled for AVX2).
    #[inline(always)]
    pub fn solve_lt_path(&self, path: &[usize], y: &mut [f64], rows: usize, stride: usize) {
        let len = path.len();
        assert!(stride >= len && y.len() >= rows * stride);
        for (r, &d) in path.iter().enumerate() {
            assert_eq!(
                self.start[d + 1] - 1 - self.start[d],
                r,
                "path is not a root-to-leaf chain"
            );
        }
        // Three vectors at a time share each row of L (a contact point's three rows).
        let mut k = 0;
        while k + 3 <= rows {
            let (v0, rest) = y[k * stride..].split_at_mut(stride);
            let (v1, rest) = rest.split_at_mut(stride);
            let (v0, v1, v2) = (&mut v0[..len], &mut v1[..len], &mut rest[..len]);
            for (r, &d) in path.iter().enumerate().rev() {
                let s0 = self.start[d];
                let inv = self.inv_diag[d];
                let (a, b, c) = (v0[r] * inv, v1[r] * inv, v2[r] * inv);
                v0[r] = a;
                v1[r] = b;
                v2[r] = c;
                let lrow = &self.rows[s0..s0 + r];
                for (((&l, x0), x1), x2) in lrow
                    .iter()
                    .zip(&mut v0[..r])
                    .zip(&mut v1[..r])
                    .zip(&mut v2[..r])
                {
                    *x0 -= l * a;
                    *x1 -= l * b;
                    *x2 -= l * c;
                }
            }
            k += 3;
        }
        for k in k..rows {
            let v = &mut y[k * stride..k * stride + len];
            for (r, &d) in path.iter().enumerate().rev() {
                let s0 = self.start[d];
                let yr = v[r] * self.inv_diag[d];
                v[r] = yr;
                if yr != 0.0 {
                    for (x, &l) in v[..r].iter_mut().zip(&self.rows[s0..s0 + r]) {
                        *x -= l * yr;
                    }
                }
            }
        }
    }
}

/// [`TreeCholesky::factor_shifted`] as an operation for `vectorized` (its `call` forced
/// inline).
struct FactorShifted<'a>(&'a mut TreeCholesky, &'a DMatrix<f64>, Option<&'a [f64]>);

impl climb_core::linalg::NullaryFnOnce for FactorShifted<'_> {
    type Output = bool;
    #[inline(always)]
    fn call(self) -> bool {
        self.0.factor_now(self.1, self.2)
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
        // The chain solve equals the general one on vectors supported on a chain.
        let path = [0, 1, 2, 3, 4];
        let mut rows = vec![0.0; 4 * 6];
        for r in 0..4 {
            for k in 0..5 {
                rows[6 * r + k] = ((r + 1) as f64 * 0.7 * k as f64 + r as f64).sin();
            }
        }
        let general: Vec<Vec<f64>> = (0..4)
            .map(|r| {
                let mut x = vec![0.0; n];
                for (k, &d) in path.iter().enumerate() {
                    x[d] = rows[6 * r + k];
                }
                f.solve_lt(&mut x);
                x
            })
            .collect();
        f.solve_lt_path(&path, &mut rows, 4, 6);
        for r in 0..4 {
            for (k, &d) in path.iter().enumerate() {
                assert!((rows[6 * r + k] - general[r][d]).abs() < 1e-14);
            }
        }
        // L^T L reproduces M (tree entries), and a shifted factorisation solves M + diag(s).
        for i in 0..n {
            for j in 0..=i {
                let mut acc = 0.0;
                for k in 0..n {
                    acc += f.entry(k, i) * f.entry(k, j);
                }
                assert!((acc - m[(i, j)]).abs() < 1e-12, "({i}, {j})");
            }
        }
        let shift: Vec<f64> = (0..n).map(|i| 0.1 * i as f64).collect();
        assert!(f.factor_shifted(&m, Some(&shift)));
        let ms = &m + DMatrix::from_diagonal(&DVector::from_vec(shift));
        let mut x = b.clone();
        f.solve(&mut x);
        assert!((&ms * &x - &b).amax() < 1e-12);
        // Not positive definite.
        assert!(!f.factor(&(-&m)));
    }
}
