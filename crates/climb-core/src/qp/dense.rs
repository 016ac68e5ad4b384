//! Dense Goldfarb-Idnani dual active-set QP solver.

// `!(x > 0.0)` is used on purpose: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::{QpConstraint, QpOutput, QpProblem, QpSolver, QpStatus};
use crate::CoreError;
use crate::linalg::{
    NullaryFnOnce, Token, cholesky_in_place, dot, dot_with, token, vectorized, vectorized_with,
};
use nalgebra::{DMatrix, DVector};

/// Settings of [`DenseQpSolver`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DenseQpSettings {
    /// Maximum number of active-set changes (additions plus drops) per solve.
    /// Default `1000`.
    pub max_iterations: usize,
    /// Feasibility tolerance: constraint `i` counts as violated when its residual is below
    /// `-tolerance * (1 + |b_i|)`. Default `1e-10`.
    pub tolerance: f64,
    /// Prefer the previous solve's active set when choosing constraints (see the module doc).
    /// Default `true`.
    pub warm_start: bool,
}

impl Default for DenseQpSettings {
    fn default() -> Self {
        Self {
            max_iterations: 1000,
            tolerance: 1e-10,
            warm_start: true,
        }
    }
}

/// A normal is considered linearly dependent on the active ones when the part of `J^T n` outside
/// the active span is below this fraction of `||J^T n||`.
const DEPENDENCE_TOL: f64 = 1e-10;

/// Goldfarb-Idnani dual active-set solver for small dense strictly convex QPs.
///
/// Reference: D. Goldfarb and A. Idnani, "A numerically stable dual method for solving
/// strictly convex quadratic programs", Math. Programming 27 (1983) 1-33. This is the algorithm
/// of QuadProg++, which the paper's authors use for the CoM planning QP (section 3.2) and the
/// whole-body controller (eq. 4). The implementation here is our own.
///
/// # Method
/// With `H = L L^T` (Cholesky) the solver keeps `J = L^{-T} Q` and an upper-triangular `R`
/// such that `J^T N = [R; 0]`, where `N` holds the normals of the `q` active constraints. It
/// starts from the unconstrained minimum `x = -H^{-1} g` (dual feasible), adds every equality
/// with a full step, then repeatedly picks the most violated inequality `p` (rows of `A_in`
/// and finite bounds, normal `n_p`) and moves along
/// - the primal direction `z = J_2 J_2^T n_p` (`J_2`: the last `n - q` columns of `J`) and
/// - the dual direction `r = R^{-1} J_1^T n_p`,
///
/// taking the smaller of the full step `t_2 = -s_p / (z^T n_p)` (which makes `p` active) and
/// the partial step `t_1 = min_{r_k > 0} u_k / r_k` (which drops the active inequality that
/// would lose dual feasibility). Adding and dropping constraints update `J` and `R` with
/// orthogonal transformations (`O(n^2)` each: one Householder reflection to add a constraint
/// when `n > 6`, Givens rotations otherwise and to drop one), never re-factorising. For a
/// non-diagonal `H` the transformations act on `Q` alone (`J = U^{-1} Q`, `U = L^T`, `Q = I`
/// at the start): `J^T n_p = Q^T (U^{-T} n_p)` and `J_2 d_2 = U^{-1} (Q_2 d_2)` take one
/// triangular solve each, so `U^{-1}` (`n^3 / 6` multiply-adds) is never formed. For
/// `n > 6`, `Q` itself starts as the list of the Householder reflections added so far (each
/// product with `Q` then costs `2 n` multiply-adds per active constraint, and an addition
/// only stores its reflection); it is formed explicitly at the first drop or once half the
/// columns are active. When no
/// step is possible (`z = 0` and no
/// `r_k > 0`) the constraints are infeasible and `p` is the culprit.
///
/// # Cost and allocation
/// [`DenseQpSolver::new`] sizes every buffer. A solve with the same dimensions does not touch
/// the heap. `H` is factorised only when it differs (bitwise) from the previous solve's `H`;
/// a diagonal `H` (the planner's `H = I`) skips the Cholesky altogether.
///
/// # Warm start
/// With [`DenseQpSettings::warm_start`], the constraints active at the previous solution are
/// preferred when choosing the next violated constraint. Any choice of a violated constraint
/// keeps the method correct (Goldfarb & Idnani, section 3); preferring the previous active set
/// makes a re-solve of a slightly changed problem add its active constraints first and
/// typically avoids drops.
///
/// `H` must be positive definite.
///
/// # Errors (from [`QpSolver::solve`])
/// Validation errors of [`QpProblem::validate`], [`CoreError::InvalidParameter`] for a
/// tolerance that is negative or not finite, and [`CoreError::Singular`] (`"qp.h"`) when `H`
/// is not numerically positive definite.
#[derive(Debug, Clone)]
pub struct DenseQpSolver {
    settings: DenseQpSettings,
    n: usize,
    n_eq: usize,
    n_in: usize,
    /// Copy of the last factorised `H`, and `J0 = H^{-1/2}` when it is diagonal.
    h_cache: DMatrix<f64>,
    j0: DMatrix<f64>,
    h_cached: bool,
    /// The cached `H` is diagonal (`J0 = H^{-1/2}` then, and no Cholesky factor).
    h_diagonal: bool,
    /// The Cholesky factor `L` of `H = L L^T` (lower triangle, column-major; the strict upper
    /// triangle holds a copy of `H`'s, unused). `U = L^T`.
    l: DMatrix<f64>,
    /// Scratch column of the Cholesky factorisation (`n`).
    chol_scratch: Vec<f64>,
    /// `J = L^{-T} Q`, `n x n`, column-major (for a non-diagonal `H`: `Q` alone, see
    /// `reflectors`).
    j: DMatrix<f64>,
    /// `Q` is kept as its reflectors (`Q = P_0 P_1 ... P_{q-1}`, `P_k = I - tau_k v_k v_k^T`
    /// acting on coordinates `k..n`) instead of in `j`: non-diagonal `H` with `n > 6`, until
    /// the first drop or until `q` reaches `n / 2` (then `Q` is formed in `j`).
    reflectors: bool,
    /// `v_k` in column `k` (rows `k + 1..n`; `v_k[k] = 1` is implicit), `n x n`.
    v: DMatrix<f64>,
    /// `tau_k` (`0` for an identity `P_k`), `n`.
    tau: DVector<f64>,
    /// Upper-triangular `R`, `n x n` (only the leading `q x q` block is meaningful).
    r: DMatrix<f64>,
    d: DVector<f64>,
    z: DVector<f64>,
    rr: DVector<f64>,
    /// Scratch `J_2 v` of the Householder update (`n`).
    w: DVector<f64>,
    np: DVector<f64>,
    /// `U^{-T} n_p` (non-diagonal `H`, `n`).
    npt: DVector<f64>,
    /// Multipliers of the active constraints.
    u: DVector<f64>,
    /// Active constraint ids (see `decode`).
    active: Vec<usize>,
    /// Previous solution's active set (warm start).
    previous: Vec<usize>,
    /// Residuals of `A_in x - b_in`.
    s: Vec<f64>,
}

impl DenseQpSolver {
    /// A solver preallocated for `n` variables, `n_eq` equalities and `n_in` inequalities, with
    /// default settings.
    #[must_use]
    pub fn new(n: usize, n_eq: usize, n_in: usize) -> Self {
        Self::with_settings(n, n_eq, n_in, DenseQpSettings::default())
    }

    /// Like [`DenseQpSolver::new`] with explicit settings.
    #[must_use]
    pub fn with_settings(n: usize, n_eq: usize, n_in: usize, settings: DenseQpSettings) -> Self {
        Self {
            settings,
            n,
            n_eq,
            n_in,
            h_cache: DMatrix::zeros(n, n),
            j0: DMatrix::zeros(n, n),
            h_cached: false,
            h_diagonal: false,
            l: DMatrix::zeros(n, n),
            chol_scratch: vec![0.0; n],
            j: DMatrix::zeros(n, n),
            reflectors: false,
            v: DMatrix::zeros(n, n),
            tau: DVector::zeros(n),
            r: DMatrix::zeros(n, n),
            d: DVector::zeros(n),
            z: DVector::zeros(n),
            rr: DVector::zeros(n),
            w: DVector::zeros(n),
            np: DVector::zeros(n),
            npt: DVector::zeros(n),
            u: DVector::zeros(n),
            active: Vec::with_capacity(n),
            previous: Vec::with_capacity(n),
            s: vec![0.0; n_in],
        }
    }

    /// The settings.
    #[must_use]
    pub fn settings(&self) -> &DenseQpSettings {
        &self.settings
    }

    /// Mutable settings (take effect at the next solve).
    pub fn settings_mut(&mut self) -> &mut DenseQpSettings {
        &mut self.settings
    }

    /// Forgets the warm-start active set and the cached factorisation of `H`.
    pub fn reset(&mut self) {
        self.previous.clear();
        self.h_cached = false;
    }

    /// The active constraints of the last solve with their Lagrange multipliers `u_k`, such
    /// that at a solution `H x + g = sum_k u_k n_k` with `n_k` the row of `A_eq` / `A_in`,
    /// `e_i` for `Lower(i)` and `-e_i` for `Upper(i)`; `u_k >= 0` for every inequality and
    /// bound. Inactive constraints have zero multipliers.
    pub fn active_set(&self) -> impl Iterator<Item = (QpConstraint, f64)> + '_ {
        self.active
            .iter()
            .enumerate()
            .map(|(k, &id)| (self.decode(id), self.u[k]))
    }

    fn decode(&self, id: usize) -> QpConstraint {
        let (ne, ni, n) = (self.n_eq, self.n_in, self.n);
        if id < ne {
            QpConstraint::Eq(id)
        } else if id < ne + ni {
            QpConstraint::Ineq(id - ne)
        } else if id < ne + ni + n {
            QpConstraint::Lower(id - ne - ni)
        } else {
            QpConstraint::Upper(id - ne - ni - n)
        }
    }

    /// Resizes the buffers (allocates) when the problem's dimensions differ from the current
    /// ones.
    fn ensure_dims(&mut self, n: usize, n_eq: usize, n_in: usize) {
        if n != self.n || n_eq != self.n_eq || n_in != self.n_in {
            *self = Self::with_settings(n, n_eq, n_in, self.settings);
        }
    }

    /// Factorises `H = L L^T` (`L` lower triangular, in `self.l`; `U = L^T`) or reuses the factor
    /// when `H` is unchanged. A diagonal `H` gets `J0 = H^{-1/2}` at once; otherwise `U^{-1}`
    /// is never formed (the iterations keep `J = U^{-1} Q` through `Q` and `U`).
    fn factor(&mut self, h: &DMatrix<f64>) -> Result<(), CoreError> {
        let n = self.n;
        if self.h_cached && self.h_cache.as_slice() == h.as_slice() {
            return Ok(());
        }
        self.h_cached = false;
        let hs = h.as_slice();
        let mut diagonal = true;
        'outer: for c in 0..n {
            for r in 0..n {
                if r != c && hs[c * n + r] != 0.0 {
                    diagonal = false;
                    break 'outer;
                }
            }
        }
        let singular = CoreError::Singular {
            what: "qp.h (not positive definite)",
        };
        if diagonal {
            let j0 = self.j0.as_mut_slice();
            j0.fill(0.0);
            for i in 0..n {
                let hii = hs[i * n + i];
                if !(hii > 0.0) {
                    return Err(singular);
                }
                j0[i * n + i] = 1.0 / hii.sqrt();
            }
        } else {
            let scale = (0..n).fold(0.0_f64, |m, i| m.max(hs[i * n + i].abs()));
            // H = L L^T on a copy of H (the lower triangle is read and overwritten by L,
            // column-major: `l[i * n + j] = L[j, i]`, so column `i` of `L` is row `i` of
            // `U = L^T`, contiguous). The left-looking kernel of `linalg` costs about a third
            // of faer's blocked Cholesky at n = 36 (whose recursion and dispatch dominate at
            // that size), and a quarter of the scalar Crout loop before it.
            self.l.copy_from(h);
            if !cholesky_in_place(self.l.as_mut_slice(), n, &mut self.chol_scratch) {
                return Err(singular);
            }
            let l = self.l.as_slice();
            for j in 0..n {
                let ljj = l[j * n + j];
                if !(ljj * ljj > 1e-14 * scale) {
                    return Err(singular);
                }
            }
        }
        self.h_diagonal = diagonal;
        self.h_cache.copy_from(h);
        self.h_cached = true;
        Ok(())
    }

    /// `x = -H^{-1} g`, the unconstrained minimum: through `J0` for a diagonal `H` (`x = -J0
    /// J0^T g`), else by the two triangular solves `U^T w = g`, `U x = -w`.
    fn unconstrained(&mut self, g: &[f64], x: &mut [f64]) {
        let t = token();
        vectorized_with(t, Unconstrained { s: self, g, x, t });
    }

    /// [`Self::unconstrained`]'s body.
    #[inline(always)]
    fn unconstrained_now(&mut self, g: &[f64], x: &mut [f64], t: Token) {
        let n = self.n;
        if self.h_diagonal {
            let j0 = self.j0.as_slice();
            let d = self.d.as_mut_slice();
            for c in 0..n {
                d[c] = (0..n).map(|k| j0[c * n + k] * g[k]).sum();
            }
            x.fill(0.0);
            for c in 0..n {
                for k in 0..n {
                    x[k] -= j0[c * n + k] * d[c];
                }
            }
            return;
        }
        x.copy_from_slice(g);
        forward_ut(self.l.as_slice(), n, x);
        back_u(self.l.as_slice(), n, x, t);
        for v in x.iter_mut() {
            *v = -*v;
        }
    }

    /// The start of the active-set iterations: `J = J0` for a diagonal `H`; otherwise `J` holds the orthogonal factor `Q` of `J = U^{-1} Q`,
    /// which starts as `I` (so `U^{-1}` is never formed: [`Self::directions`] applies `U^{-T}`
    /// to the normal before and `U^{-1}` to the primal direction after the products with `Q`).
    fn load_j(&mut self) {
        self.reflectors = false;
        if self.h_diagonal {
            self.j.as_mut_slice().copy_from_slice(self.j0.as_slice());
        } else if self.n > 6 {
            // Q = I as an empty product of reflectors.
            self.reflectors = true;
        } else {
            self.j.fill_with_identity();
        }
    }

    /// Forms `Q = P_0 ... P_{q-1}` in `self.j` from the stored reflectors (`J <- J P_k` from
    /// `J = I`, the operations [`Self::add_constraint_householder`] applies to an explicit
    /// `J`) and leaves the reflector mode.
    fn form_q(&mut self, q: usize) {
        let n = self.n;
        self.j.fill_with_identity();
        self.reflectors = false;
        let (j, v, w) = (
            self.j.as_mut_slice(),
            self.v.as_slice(),
            self.w.as_mut_slice(),
        );
        for k in 0..q {
            let tau = self.tau[k];
            if tau != 0.0 {
                reflect_columns(j, n, k, &v[k * n + k + 1..(k + 1) * n], tau, w);
            }
        }
    }

    /// `x <- P_k x` for the stored reflector `k`.
    #[inline(always)]
    fn apply_reflector(v: &[f64], tau: f64, k: usize, x: &mut [f64], t: Token) {
        if tau == 0.0 {
            return;
        }
        let n = x.len();
        let vk = &v[k * n + k + 1..(k + 1) * n];
        let (head, tail) = x.split_at_mut(k + 1);
        let s = tau * (head[k] + dot_with(t, vk, tail));
        head[k] -= s;
        for (t, &a) in tail.iter_mut().zip(vk) {
            *t -= s * a;
        }
    }

    /// Loads the normal of constraint `id` into `np` and returns its right-hand side.
    fn load_normal(&mut self, p: &QpProblem, id: usize) -> f64 {
        let (ne, ni, n) = (self.n_eq, self.n_in, self.n);
        let np = self.np.as_mut_slice();
        if id < ne {
            let a = p.a_eq.as_slice();
            for (k, v) in np.iter_mut().enumerate() {
                *v = a[k * ne + id];
            }
            p.b_eq[id]
        } else if id < ne + ni {
            let i = id - ne;
            let a = p.a_in.as_slice();
            for (k, v) in np.iter_mut().enumerate() {
                *v = a[k * ni + i];
            }
            p.b_in[i]
        } else if id < ne + ni + n {
            let i = id - ne - ni;
            np.fill(0.0);
            np[i] = 1.0;
            p.lb[i]
        } else {
            let i = id - ne - ni - n;
            np.fill(0.0);
            np[i] = -1.0;
            -p.ub[i]
        }
    }

    /// `d = J^T n_p`, `z = J_2 d_2`, `r = R^{-1} d_1`; returns `(||d_2||^2, ||d||^2)`. With a
    /// non-diagonal `H`, `J = U^{-1} Q` with `Q` in `self.j`: `d = Q^T (U^{-T} n_p)` and
    /// `z = U^{-1} (Q_2 d_2)` (two triangular solves instead of forming `U^{-1}`).
    fn directions(&mut self, q: usize) -> (f64, f64) {
        let t = token();
        vectorized_with(t, Directions { s: self, q, t })
    }

    /// [`Self::directions`]' body.
    #[inline(always)]
    fn directions_now(&mut self, q: usize, t: Token) -> (f64, f64) {
        if self.reflectors {
            return self.directions_reflectors(q, t);
        }
        let n = self.n;
        let implicit = !self.h_diagonal;
        if implicit {
            // npt = U^-T n_p.
            self.npt.copy_from(&self.np);
            forward_ut(self.l.as_slice(), n, self.npt.as_mut_slice());
        }
        let args = (
            self.j.as_slice(),
            if implicit {
                self.npt.as_slice()
            } else {
                self.np.as_slice()
            },
            self.r.as_slice(),
            self.d.as_mut_slice(),
            self.z.as_mut_slice(),
            self.rr.as_mut_slice(),
        );
        let (j, np, r, d, z, rr) = args;
        let out = match n {
            1 => directions_kernel::<1>(n, q, j, np, r, d, z, rr, t),
            2 => directions_kernel::<2>(n, q, j, np, r, d, z, rr, t),
            3 => directions_kernel::<3>(n, q, j, np, r, d, z, rr, t),
            4 => directions_kernel::<4>(n, q, j, np, r, d, z, rr, t),
            6 => directions_kernel::<6>(n, q, j, np, r, d, z, rr, t),
            _ => directions_kernel::<0>(n, q, j, np, r, d, z, rr, t),
        };
        if implicit {
            back_u(self.l.as_slice(), n, self.z.as_mut_slice(), t);
        }
        out
    }

    /// [`Self::directions`] with `Q` kept as reflectors: `d = P_{q-1} ... P_0 (U^{-T} n_p)`,
    /// `z = U^{-1} P_0 ... P_{q-1} [0; d_2]` (`4 q n` multiply-adds instead of the `2 n^2 - q n`
    /// of the products with an explicit `Q`).
    #[inline(always)]
    fn directions_reflectors(&mut self, q: usize, t: Token) -> (f64, f64) {
        let n = self.n;
        let (u, v, tau) = (self.l.as_slice(), self.v.as_slice(), self.tau.as_slice());
        let (d, z, rr, r) = (
            self.d.as_mut_slice(),
            self.z.as_mut_slice(),
            self.rr.as_mut_slice(),
            self.r.as_slice(),
        );
        // d = U^-T n_p, then the reflectors in order.
        d.copy_from_slice(self.np.as_slice());
        forward_ut(u, n, d);
        for k in 0..q {
            Self::apply_reflector(v, tau[k], k, d, t);
        }
        let mut dd = 0.0;
        let mut dd2 = 0.0;
        for (c, &x) in d.iter().enumerate() {
            dd += x * x;
            if c >= q {
                dd2 += x * x;
            }
        }
        z[..q].fill(0.0);
        z[q..].copy_from_slice(&d[q..]);
        for k in (0..q).rev() {
            Self::apply_reflector(v, tau[k], k, z, t);
        }
        back_u(u, n, z, t);
        back_r(r, n, q, d, rr);
        (dd2, dd)
    }

    /// Appends the constraint whose `d = J^T n_p` is in `self.d` as active column `q`: an
    /// orthogonal transformation of `J`'s columns `q..n` maps `d[q..n]` onto `(h, 0, ..., 0)`.
    /// Small problems (`n <= 6`, the planner's) use Givens rotations from the bottom up; larger
    /// ones one Householder reflection (two passes over `J_2` instead of `n - q - 1` rotations,
    /// each with its square root; `h` may then be negative, which the method does not mind:
    /// `J^T N = [R; 0]` holds with any signs).
    fn add_constraint(&mut self, q: usize) {
        let n = self.n;
        if self.reflectors {
            self.add_reflector(q);
        } else if n > 6 && q + 1 < n {
            self.add_constraint_householder(q);
        } else {
            self.add_constraint_givens(q);
        }
        let (d, r) = (self.d.as_slice(), self.r.as_mut_slice());
        r[q * n..q * n + q + 1].copy_from_slice(&d[..=q]);
    }

    /// [`Self::add_constraint`] in the reflector mode: stores the reflection of
    /// [`Self::add_constraint_householder`] as `P_q` instead of applying it to `J`. Forms `Q`
    /// once `q + 1` reaches `n / 2`, where the explicit products become the cheaper ones.
    fn add_reflector(&mut self, q: usize) {
        let n = self.n;
        let d = self.d.as_mut_slice();
        self.tau[q] = 0.0;
        if let Some((tau, beta, inv)) = householder(d, q) {
            self.tau[q] = tau;
            let vq = &mut self.v.as_mut_slice()[q * n..(q + 1) * n];
            for k in q + 1..n {
                vq[k] = d[k] * inv;
                d[k] = 0.0;
            }
            d[q] = beta;
        }
        if 2 * (q + 1) >= n {
            self.form_q(q + 1);
        }
    }

    /// [`Self::add_constraint`] by one Householder reflection `I - tau v v^T`,
    /// `v = [1; d[q+1..n] / v0]`.
    fn add_constraint_householder(&mut self, q: usize) {
        let n = self.n;
        let d = self.d.as_mut_slice();
        let Some((tau, beta, inv)) = householder(d, q) else {
            return; // already (h, 0, ..., 0)
        };
        // d[q+1..n] becomes v's tail, J_2 <- J_2 (I - tau v v^T), then d = (beta, 0, ..., 0).
        for x in &mut d[q + 1..n] {
            *x *= inv;
        }
        reflect_columns(
            self.j.as_mut_slice(),
            n,
            q,
            &d[q + 1..n],
            tau,
            self.w.as_mut_slice(),
        );
        d[q + 1..n].fill(0.0);
        d[q] = beta;
    }

    /// [`Self::add_constraint`] by Givens rotations from the bottom up.
    fn add_constraint_givens(&mut self, q: usize) {
        let n = self.n;
        let d = self.d.as_mut_slice();
        let j = self.j.as_mut_slice();
        for i in (q..n.saturating_sub(1)).rev() {
            let (a, b) = (d[i], d[i + 1]);
            if b == 0.0 {
                continue;
            }
            let (c, s, h) = givens(a, b);
            d[i] = h;
            d[i + 1] = 0.0;
            rotate_columns(j, n, i, c, s);
        }
    }

    /// Removes active constraint at position `l` (of `q`), restoring `R` to triangular form.
    fn drop_constraint(&mut self, l: usize, q: usize) {
        let n = self.n;
        if self.reflectors {
            self.form_q(q);
        }
        let r = self.r.as_mut_slice();
        for k in l..q - 1 {
            r.copy_within((k + 1) * n..(k + 1) * n + k + 2, k * n);
        }
        let j = self.j.as_mut_slice();
        for jj in l..q - 1 {
            let (a, b) = (r[jj * n + jj], r[jj * n + jj + 1]);
            if b == 0.0 {
                continue;
            }
            let (c, s, h) = givens(a, b);
            r[jj * n + jj] = h;
            r[jj * n + jj + 1] = 0.0;
            for k in (jj + 1)..q - 1 {
                let (x, y) = (r[k * n + jj], r[k * n + jj + 1]);
                r[k * n + jj] = c * x + s * y;
                r[k * n + jj + 1] = -s * x + c * y;
            }
            rotate_columns(j, n, jj, c, s);
        }
        self.active.remove(l);
        let u = self.u.as_mut_slice();
        u.copy_within(l + 1..q, l);
    }

    /// Residual of inequality-type constraint `id` (ineq row or bound) at `x`; returns
    /// `(residual, threshold)`. A row's residual is summed in the order of [`scan_kernel`]
    /// (`-b_i`, then column by column), so it equals the scan's `s_i` bitwise.
    #[inline(always)]
    fn ineq_residual(&self, p: &QpProblem, x: &[f64], id: usize) -> (f64, f64) {
        let (ne, ni, n) = (self.n_eq, self.n_in, self.n);
        let tol = self.settings.tolerance;
        if id < ne + ni {
            let i = id - ne;
            let a = p.a_in.as_slice();
            let mut v = -p.b_in[i];
            for (c, &xc) in x[..n].iter().enumerate() {
                v += a[c * ni + i] * xc;
            }
            (v, tol * (1.0 + p.b_in[i].abs()))
        } else if id < ne + ni + n {
            let i = id - ne - ni;
            (x[i] - p.lb[i], tol * (1.0 + p.lb[i].abs()))
        } else {
            let i = id - ne - ni - n;
            (p.ub[i] - x[i], tol * (1.0 + p.ub[i].abs()))
        }
    }

    /// Returns the most violated inactive inequality or bound, preferring (warm start) the
    /// previous solve's active set: those residuals are computed one row at a time first, and
    /// `s = A_in x - b_in` is recomputed in full only when none of them is violated.
    fn most_violated(&mut self, p: &QpProblem, x: &[f64]) -> Option<(usize, f64)> {
        vectorized(MostViolated { s: self, p, x })
    }

    /// [`Self::most_violated`]'s body.
    #[inline(always)]
    fn most_violated_now(&mut self, p: &QpProblem, x: &[f64]) -> Option<(usize, f64)> {
        let (ne, ni, n) = (self.n_eq, self.n_in, self.n);
        let (a, b) = (p.a_in.as_slice(), p.b_in.as_slice());
        let tol = self.settings.tolerance;
        if self.settings.warm_start {
            let mut best: Option<(usize, f64)> = None;
            for &id in &self.previous {
                if id < ne || self.active.contains(&id) {
                    continue;
                }
                let (res, thr) = self.ineq_residual(p, x, id);
                if res < -thr && best.is_none_or(|(_, b)| res < b) {
                    best = Some((id, res));
                }
            }
            if best.is_some() {
                return best;
            }
        }
        let s = self.s.as_mut_slice();
        let (scan_i, scan_v) = match n {
            1 => scan_kernel::<1>(n, a, b, tol, x, s),
            2 => scan_kernel::<2>(n, a, b, tol, x, s),
            3 => scan_kernel::<3>(n, a, b, tol, x, s),
            4 => scan_kernel::<4>(n, a, b, tol, x, s),
            6 => scan_kernel::<6>(n, a, b, tol, x, s),
            _ => scan_kernel::<0>(n, a, b, tol, x, s),
        };
        let mut best_v = 0.0;
        let mut best_id = usize::MAX;
        if scan_i != usize::MAX {
            if !self.active.contains(&(ne + scan_i)) {
                best_v = scan_v;
                best_id = ne + scan_i;
            } else {
                // Rare: rounding made an active row look violated; search the others.
                for (i, (&v, &bi)) in self.s.iter().zip(p.b_in.as_slice()).enumerate() {
                    if v < best_v && v < -tol * (1.0 + bi.abs()) && !self.active.contains(&(ne + i))
                    {
                        best_v = v;
                        best_id = ne + i;
                    }
                }
            }
        }
        for i in 0..n {
            let lo = x[i] - p.lb[i];
            if lo < best_v
                && lo < -tol * (1.0 + p.lb[i].abs())
                && !self.active.contains(&(ne + ni + i))
            {
                best_v = lo;
                best_id = ne + ni + i;
            }
            let up = p.ub[i] - x[i];
            if up < best_v
                && up < -tol * (1.0 + p.ub[i].abs())
                && !self.active.contains(&(ne + ni + n + i))
            {
                best_v = up;
                best_id = ne + ni + n + i;
            }
        }
        (best_id != usize::MAX).then_some((best_id, best_v))
    }

    fn finish(&mut self, p: &QpProblem, x: &DVector<f64>, status: QpStatus, it: usize) -> QpOutput {
        if status == QpStatus::Solved {
            self.previous.clear();
            self.previous.extend_from_slice(&self.active);
        }
        QpOutput {
            status,
            objective: {
                let t = token();
                vectorized_with(t, Objective { p, x, n: self.n, t })
            },
            iterations: it,
        }
    }
}

/// `1/2 x^T H x + g^T x` over contiguous column-major data, as an operation for
/// [`vectorized_with`] (AVX2 where the CPU has it; bitwise the same).
struct Objective<'a> {
    p: &'a QpProblem,
    x: &'a DVector<f64>,
    n: usize,
    t: Token,
}

impl NullaryFnOnce for Objective<'_> {
    type Output = f64;
    #[inline(always)]
    fn call(self) -> f64 {
        let (p, x, n, t) = (self.p, self.x, self.n, self.t);
        let (h, g, xs) = (p.h.as_slice(), p.g.as_slice(), x.as_slice());
        let mut objective = 0.0;
        for c in 0..n {
            let col = &h[c * n..(c + 1) * n];
            let hx = dot_with(t, col, xs);
            objective += xs[c] * (0.5 * hx + g[c]);
        }
        objective
    }
}

/// `s = A_in x - b_in` for a column-major `A_in` with `n` columns, returning the row with the
/// most negative `s_i` among those with `s_i < -tol (1 + |b_i|)` (`usize::MAX` if none).
///
/// `N > 0` fixes `n = N` at compile time (unrolled inner loops); `N = 0` uses the run-time `n`.
#[inline(always)]
fn scan_kernel<const N: usize>(
    n: usize,
    a: &[f64],
    b: &[f64],
    tol: f64,
    x: &[f64],
    s: &mut [f64],
) -> (usize, f64) {
    let n = if N == 0 { n } else { N };
    let m = b.len();
    let (a, x, s) = (&a[..n * m], &x[..n], &mut s[..m]);
    let mut best = (usize::MAX, 0.0);
    if N == 0 {
        for (si, &bi) in s.iter_mut().zip(b) {
            *si = -bi;
        }
        // Four columns per pass over `s` (one load and store of `s_i` per four products); the
        // additions stay in column order, so `s_i` is the serial sum bitwise.
        let quads = n / 4;
        for cq in 0..quads {
            let c = 4 * cq;
            let (a0, a1, a2, a3) = (
                &a[c * m..][..m],
                &a[(c + 1) * m..][..m],
                &a[(c + 2) * m..][..m],
                &a[(c + 3) * m..][..m],
            );
            let (x0, x1, x2, x3) = (x[c], x[c + 1], x[c + 2], x[c + 3]);
            for i in 0..m {
                s[i] = (((s[i] + a0[i] * x0) + a1[i] * x1) + a2[i] * x2) + a3[i] * x3;
            }
        }
        for c in 4 * quads..n {
            let col = &a[c * m..(c + 1) * m];
            let xc = x[c];
            for (si, &aic) in s.iter_mut().zip(col) {
                *si += aic * xc;
            }
        }
        for (i, (&v, &bi)) in s.iter().zip(b).enumerate() {
            if v < best.1 && v < -tol * (1.0 + bi.abs()) {
                best = (i, v);
            }
        }
    } else {
        // Fused passes over blocks of four rows, everything in registers (N is a constant, so
        // the column loop unrolls and the block vectorises); the violation test runs once per
        // block unless the block holds a candidate.
        let cols: [&[f64]; N] = std::array::from_fn(|c| &a[c * m..][..m]);
        let xs: [f64; N] = std::array::from_fn(|c| x[c]);
        let b = &b[..m];
        let blocks = m / 4;
        for blk in 0..blocks {
            let i0 = 4 * blk;
            let bb = &b[i0..i0 + 4];
            let mut v = [-bb[0], -bb[1], -bb[2], -bb[3]];
            for c in 0..N {
                let col = &cols[c][i0..i0 + 4];
                for k in 0..4 {
                    v[k] += col[k] * xs[c];
                }
            }
            s[i0..i0 + 4].copy_from_slice(&v);
            // Plain comparisons (not f64::min, whose NaN rules cost extra instructions); the
            // inputs are validated finite.
            let lo01 = if v[0] < v[1] { v[0] } else { v[1] };
            let lo23 = if v[2] < v[3] { v[2] } else { v[3] };
            let lo = if lo01 < lo23 { lo01 } else { lo23 };
            if lo < best.1 {
                for k in 0..4 {
                    if v[k] < best.1 && v[k] < -tol * (1.0 + bb[k].abs()) {
                        best = (i0 + k, v[k]);
                    }
                }
            }
        }
        for i in 4 * blocks..m {
            let mut v = -b[i];
            for c in 0..N {
                v += cols[c][i] * xs[c];
            }
            s[i] = v;
            if v < best.1 && v < -tol * (1.0 + b[i].abs()) {
                best = (i, v);
            }
        }
    }
    best
}

/// The body of [`DenseQpSolver::directions`] (`N` as in [`scan_kernel`]).
#[inline(always)]
fn directions_kernel<const N: usize>(
    n: usize,
    q: usize,
    j: &[f64],
    np: &[f64],
    r: &[f64],
    d: &mut [f64],
    z: &mut [f64],
    rr: &mut [f64],
    t: Token,
) -> (f64, f64) {
    let n = if N == 0 { n } else { N };
    let (j, np, r, d, z, rr) = (
        &j[..n * n],
        &np[..n],
        &r[..n * n],
        &mut d[..n],
        &mut z[..n],
        &mut rr[..n],
    );
    let mut dd = 0.0;
    let mut dd2 = 0.0;
    for c in 0..n {
        let col = &j[c * n..(c + 1) * n];
        let v = if N == 0 {
            // Run-time sizes are the larger problems: four partial sums.
            dot_with(t, col, np)
        } else {
            let mut v = 0.0;
            for k in 0..n {
                v += col[k] * np[k];
            }
            v
        };
        d[c] = v;
        dd += v * v;
        if c >= q {
            dd2 += v * v;
        }
    }
    for k in 0..n {
        z[k] = 0.0;
    }
    for c in q..n {
        let col = &j[c * n..(c + 1) * n];
        let dc = d[c];
        for k in 0..n {
            z[k] += col[k] * dc;
        }
    }
    back_r(r, n, q, d, rr);
    (dd2, dd)
}

/// `z <- U^{-T} z = L^{-1} z` by forward substitution over the contiguous columns of the
/// lower-triangular `l` (`n x n`, column-major; its strict upper triangle is not read).
#[inline(always)]
fn forward_ut(l: &[f64], n: usize, z: &mut [f64]) {
    for k in 0..n {
        let col = &l[k * n..(k + 1) * n];
        let zk = z[k] / col[k];
        z[k] = zk;
        if zk != 0.0 {
            for (x, &a) in z[k + 1..].iter_mut().zip(&col[k + 1..]) {
                *x -= a * zk;
            }
        }
    }
}

/// `z <- U^{-1} z = L^{-T} z` by back substitution, one dot product with a contiguous column
/// of the lower-triangular `l` per entry.
#[inline(always)]
fn back_u(l: &[f64], n: usize, z: &mut [f64], t: Token) {
    for k in (0..n).rev() {
        let col = &l[k * n..(k + 1) * n];
        z[k] = (z[k] - dot_with(t, &col[k + 1..], &z[k + 1..n])) / col[k];
    }
}

/// `rr[..q] = R^{-1} d[..q]` with `R` the leading `q x q` block of the upper-triangular `r`
/// (`n x n`, column-major).
#[inline(always)]
fn back_r(r: &[f64], n: usize, q: usize, d: &[f64], rr: &mut [f64]) {
    for i in (0..q).rev() {
        let mut v = d[i];
        for k in (i + 1)..q {
            v -= r[k * n + i] * rr[k];
        }
        rr[i] = v / r[i * n + i];
    }
}

/// The Householder reflection `I - tau v v^T`, `v = [1; d[q+1..] * inv]`, that maps `d[q..]`
/// onto `(beta, 0, ..., 0)`: `Some((tau, beta, inv))`, or `None` when `d[q+1..]` is zero
/// already (or not finite).
#[inline]
fn householder(d: &[f64], q: usize) -> Option<(f64, f64, f64)> {
    let tail = d.get(q + 1..)?;
    let sigma = dot(tail, tail);
    if !(sigma > 0.0) {
        return None;
    }
    let alpha = d[q];
    let norm = (alpha * alpha + sigma).sqrt();
    let beta = if alpha > 0.0 { -norm } else { norm };
    let v0 = alpha - beta; // |v0| = |alpha| + norm > 0
    Some(((beta - alpha) / beta, beta, 1.0 / v0))
}

/// `J[:, k..n] <- J[:, k..n] (I - tau v v^T)` with `v = [1; v_tail]` (`J` `n x n`,
/// column-major; `w` is scratch of length `n`).
#[inline]
fn reflect_columns(j: &mut [f64], n: usize, k: usize, v_tail: &[f64], tau: f64, w: &mut [f64]) {
    // w = J[:, k..n] v.
    w.copy_from_slice(&j[k * n..(k + 1) * n]);
    for (c, &vc) in (k + 1..n).zip(v_tail) {
        if vc != 0.0 {
            for (x, &a) in w.iter_mut().zip(&j[c * n..(c + 1) * n]) {
                *x += a * vc;
            }
        }
    }
    // J[:, k..n] -= tau w v^T.
    for (a, &x) in j[k * n..(k + 1) * n].iter_mut().zip(w.iter()) {
        *a -= tau * x;
    }
    for (c, &vc) in (k + 1..n).zip(v_tail) {
        let tv = tau * vc;
        if tv != 0.0 {
            for (a, &x) in j[c * n..(c + 1) * n].iter_mut().zip(w.iter()) {
                *a -= tv * x;
            }
        }
    }
}

/// Givens rotation `(c, s)` with `c a + s b = h`, `-s a + c b = 0`.
#[inline]
fn givens(a: f64, b: f64) -> (f64, f64, f64) {
    let mut h = (a * a + b * b).sqrt();
    if !h.is_finite() || h == 0.0 {
        h = a.hypot(b);
    }
    (a / h, b / h, h)
}

/// Applies the rotation to columns `i` and `i + 1` of the column-major `n x n` matrix `m`.
#[inline]
fn rotate_columns(m: &mut [f64], n: usize, i: usize, c: f64, s: f64) {
    let (left, right) = m.split_at_mut((i + 1) * n);
    let ci = &mut left[i * n..];
    let ci1 = &mut right[..n];
    for (a, b) in ci.iter_mut().zip(ci1.iter_mut()) {
        let (x, y) = (*a, *b);
        *a = c * x + s * y;
        *b = -s * x + c * y;
    }
}

/// The solver's loops as operations for [`vectorized`] (compiled for AVX2 where the CPU has
/// it, with the same arithmetic): structs whose `call` is forced inline, as a closure's is
/// only a hint and these bodies are large.
struct Unconstrained<'a> {
    s: &'a mut DenseQpSolver,
    g: &'a [f64],
    x: &'a mut [f64],
    t: Token,
}

impl NullaryFnOnce for Unconstrained<'_> {
    type Output = ();
    #[inline(always)]
    fn call(self) {
        self.s.unconstrained_now(self.g, self.x, self.t);
    }
}

struct Directions<'a> {
    s: &'a mut DenseQpSolver,
    q: usize,
    t: Token,
}

impl NullaryFnOnce for Directions<'_> {
    type Output = (f64, f64);
    #[inline(always)]
    fn call(self) -> (f64, f64) {
        self.s.directions_now(self.q, self.t)
    }
}

struct MostViolated<'a> {
    s: &'a mut DenseQpSolver,
    p: &'a QpProblem,
    x: &'a [f64],
}

impl NullaryFnOnce for MostViolated<'_> {
    type Output = Option<(usize, f64)>;
    #[inline(always)]
    fn call(self) -> Option<(usize, f64)> {
        self.s.most_violated_now(self.p, self.x)
    }
}

impl DenseQpSolver {
    /// [`QpSolver::solve`] for a problem whose `H` is exactly symmetric by construction (its
    /// builder writes one triangle and mirrors it): dimensions and finiteness are checked
    /// ([`QpProblem::validate_except_symmetry`]) but not the symmetry of `H`, an `O(n^2)`
    /// strided pass. An `H` that breaks the promise is a caller bug: the result is then
    /// unspecified (the factorisation reads one triangle), but never undefined behaviour.
    ///
    /// # Errors
    /// As [`QpSolver::solve`], less the symmetry error.
    pub fn solve_symmetric(
        &mut self,
        p: &QpProblem,
        x: &mut DVector<f64>,
    ) -> Result<QpOutput, CoreError> {
        p.validate_except_symmetry()?;
        self.solve_validated(p, x)
    }

    /// The solve after validation.
    fn solve_validated(
        &mut self,
        p: &QpProblem,
        x: &mut DVector<f64>,
    ) -> Result<QpOutput, CoreError> {
        let t = self.settings.tolerance;
        if !(t.is_finite() && t >= 0.0) {
            return Err(CoreError::InvalidParameter {
                name: "DenseQpSettings::tolerance",
                value: t,
                reason: "must be finite and >= 0",
            });
        }
        let (n, ne) = (p.n(), p.n_eq());
        self.ensure_dims(n, ne, p.n_in());
        if x.len() != n {
            *x = DVector::zeros(n);
        }
        self.factor(&p.h)?;
        self.active.clear();
        let tol = self.settings.tolerance;
        let max_it = self.settings.max_iterations;

        // Unconstrained minimum x = -H^{-1} g.
        self.unconstrained(p.g.as_slice(), x.as_mut_slice());
        let mut j_loaded = false;
        if ne > 0 {
            self.load_j();
            j_loaded = true;
        }

        let mut it = 0usize;
        let mut q = 0usize;
        // Equalities: full steps, never dropped.
        for i in 0..ne {
            let b = self.load_normal(p, i);
            let (dd2, dd) = self.directions(q);
            let s = self.np.dot(x) - b;
            if dd2 <= (DEPENDENCE_TOL * DEPENDENCE_TOL) * dd {
                if s.abs() <= tol * (1.0 + b.abs()) {
                    continue; // redundant with the equalities already active
                }
                let status = QpStatus::Infeasible {
                    constraint: QpConstraint::Eq(i),
                    violation: s.abs(),
                };
                return Ok(self.finish(p, x, status, it));
            }
            let t = -s / dd2;
            x.axpy(t, &self.z, 1.0);
            for k in 0..q {
                self.u[k] -= t * self.rr[k];
            }
            self.add_constraint(q);
            self.u[q] = t;
            self.active.push(i);
            q += 1;
            it += 1;
        }
        let q_eq = q;

        loop {
            let Some((pid, mut sp)) = self.most_violated(p, x.as_slice()) else {
                return Ok(self.finish(p, x, QpStatus::Solved, it));
            };
            if !j_loaded {
                self.load_j();
                j_loaded = true;
            }
            // The right-hand side is already folded into `sp` by the scan.
            self.load_normal(p, pid);
            let mut u_new = 0.0;
            loop {
                it += 1;
                if it > max_it {
                    return Ok(self.finish(p, x, QpStatus::MaxIterations, it));
                }
                let (dd2, dd) = self.directions(q);
                // Partial (dual) step: the active inequality that would lose dual feasibility.
                let mut t1 = f64::INFINITY;
                let mut l = usize::MAX;
                for k in q_eq..q {
                    let rk = self.rr[k];
                    if rk > 0.0 {
                        let v = self.u[k] / rk;
                        if v < t1 {
                            t1 = v;
                            l = k;
                        }
                    }
                }
                let full = dd2 > (DEPENDENCE_TOL * DEPENDENCE_TOL) * dd && dd2 > 0.0;
                if !full {
                    if l == usize::MAX {
                        let status = QpStatus::Infeasible {
                            constraint: self.decode(pid),
                            violation: -sp,
                        };
                        return Ok(self.finish(p, x, status, it));
                    }
                    // Dual step only: x does not move.
                    for k in 0..q {
                        self.u[k] -= t1 * self.rr[k];
                    }
                    u_new += t1;
                    self.drop_constraint(l, q);
                    q -= 1;
                    continue;
                }
                let t2 = -sp / dd2;
                let t = t1.min(t2);
                if !t.is_finite() {
                    return Ok(self.finish(p, x, QpStatus::NumericalError, it));
                }
                x.axpy(t, &self.z, 1.0);
                for k in 0..q {
                    self.u[k] -= t * self.rr[k];
                }
                u_new += t;
                if t2 <= t1 {
                    self.add_constraint(q);
                    self.u[q] = u_new;
                    self.active.push(pid);
                    q += 1;
                    break;
                }
                sp += t * dd2;
                self.drop_constraint(l, q);
                q -= 1;
            }
            if !x.as_slice().iter().all(|v| v.is_finite()) {
                return Ok(self.finish(p, x, QpStatus::NumericalError, it));
            }
        }
    }
}

impl QpSolver for DenseQpSolver {
    fn solve(&mut self, p: &QpProblem, x: &mut DVector<f64>) -> Result<QpOutput, CoreError> {
        p.validate()?;
        self.solve_validated(p, x)
    }
}
