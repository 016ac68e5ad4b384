//! A fixed-size dense QP solver for a handful of variables (the planner's QP 15 / 24).
//!
//! [`SmallQpSolver<N>`] solves
//!
//! ```text
//! minimise    1/2 x^T H x + g^T x          x in R^N, H positive definite
//! subject to  G x + d >= 0                 (m rows, m arbitrary)
//! ```
//!
//! with the same Goldfarb-Idnani dual active-set method as [`super::DenseQpSolver`], but with
//! the size `N` known at compile time: every matrix is an `N x N` stack array, the factor of
//! `H` is computed once by [`SmallQpSolver::set_objective`] (default `H = I`, `g = 0`, the
//! paper's least-norm QP 15), and a solve touches no heap once [`SmallQpSolver::with_capacity`]
//! has sized the per-row workspace. Rows are `[f64; N]` slices, so a caller assembling its rows
//! in place (the planner's `D_x`, `d_x` of eq. 14) hands them over without a copy.
//!
//! Meant for `N <= 6` or so: an iteration costs `O(m N + N^2)`.
//!
//! # Speed
//! The solver is the general [`super::DenseQpSolver`] stripped to what a fixed small size
//! allows, plus one exact shortcut. A row `i` can only be the most violated one if it is
//! violated, and by Cauchy-Schwarz `g_i . x + d_i >= s_i(x0) - |J0^T g_i| |x - x0|_H`
//! (`s_i(x0) = g_i . x0 + d_i`, `J0 = L^-T`). So once a row is violated at `x0` the later scans
//! skip the rows this bound certifies, with the radius `(s_i(x0) - threshold) / |J0^T g_i|`
//! of each row: from `x0 = 0` (the least-norm problem) the rows that may be violated within
//! 1.5 times the current radius are listed once (again if the radius outgrows that) and the
//! scans visit only them; otherwise the per-row radii are stored and tested.
//! The skipped rows are never the most violated one, so the iterates, the active sets and the
//! outcome are exactly those of the unpruned method (the bounds keep relative safety margins
//! over rounding; tested bit for bit against [`SmallQpSolver::set_pruning`]
//! `(false)`). A problem solved at `x0` (no violated row, the common case of a static plan)
//! costs one pass over the offsets.
//!
//! For `N = 3` and `H = I` (the planner's QP 15, any linear term) the inner iterations compute
//! their directions in closed form from the at most three active rows (cross products, see
//! `SmallQpSolver::add_row_closed_form`) instead of updating the factor `J`, `R` by Givens
//! rotations: the same steps and active sets, the iterates equal to rounding (tested against the
//! factored kernel, [`SmallQpSolver::set_closed_form`]).
//!
//! # Checked and unchecked
//! [`SmallQpSolver::solve`] validates its input (equal lengths, finite entries) and returns a
//! [`CoreError`]; [`SmallQpSolver::solve_unchecked`] skips the finiteness checks (they are
//! `debug_assert`s) for callers whose rows are finite by construction, and panics only on
//! mismatched lengths (a caller bug). Both never produce NaN from finite input and both report
//! an infeasible problem as [`SmallQpStatus::Infeasible`].
//!
//! ```
//! use climb_core::qp::{SmallQpSolver, SmallQpStatus};
//! // min 1/2 |x|^2  s.t.  x0 + x1 >= 1,  x2 >= 0.5
//! let rows = [[1.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
//! let offs = [-1.0, -0.5];
//! let mut qp = SmallQpSolver::<3>::new();
//! let mut x = [0.0; 3];
//! let out = qp.solve(&rows, &offs, &mut x).unwrap();
//! assert_eq!(out.status, SmallQpStatus::Solved);
//! assert!((x[0] - 0.5).abs() < 1e-12 && (x[1] - 0.5).abs() < 1e-12 && (x[2] - 0.5).abs() < 1e-12);
//! ```

// `!(x > 0.0)` is used on purpose: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::CoreError;
use nalgebra::{SMatrix, SVector};

/// Outcome of a [`SmallQpSolver`] solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SmallQpStatus {
    /// Optimal (every row satisfied within the tolerance); `x` holds the solution.
    Solved,
    /// The rows are inconsistent: row `row` cannot be made active together with the current
    /// active set (the dual step is unbounded). `violation` is its value `g_row . x + d_row`
    /// (negative, in the rows' units) at the last iterate, which is left in `x`.
    Infeasible {
        /// Index of the row the method could not add.
        row: usize,
        /// Its value at the last iterate (negative).
        violation: f64,
    },
    /// `4 m + 20` active-set changes without convergence (a safeguard; not expected).
    MaxIterations,
}

impl SmallQpStatus {
    /// `true` for [`SmallQpStatus::Solved`].
    #[must_use]
    pub fn is_solved(&self) -> bool {
        matches!(self, SmallQpStatus::Solved)
    }
}

/// Result of a [`SmallQpSolver`] solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmallQpOutput {
    /// The outcome.
    pub status: SmallQpStatus,
    /// Active-set changes (rows added plus rows dropped).
    pub iterations: usize,
}

/// Goldfarb-Idnani dual active-set solver for `N`-variable strictly convex QPs with inequality
/// rows `G x + d >= 0` (see the [module documentation](self)).
///
/// A row counts as violated when `g_i . x + d_i < -tolerance (1 + max_j |d_j|)` (one threshold
/// for all rows, relative to the largest offset; default tolerance `1e-10`).
///
/// Holds the factor of `H`, the active set of the last solve and a per-row workspace (sized by
/// [`SmallQpSolver::with_capacity`], grown, which allocates, only when a problem has more
/// rows).
#[derive(Debug, Clone)]
pub struct SmallQpSolver<const N: usize> {
    tolerance: f64,
    /// Columns of `J0 = L^-T` (`H = L L^T`): `j0[c]` is column `c`.
    j0: [[f64; N]; N],
    /// `L^T` (upper triangular) by rows, for `|v|_H = |L^T v|`.
    lt: [[f64; N]; N],
    /// Unconstrained minimum `x0 = -H^-1 g`.
    x0: [f64; N],
    /// `x0 == 0` (then the first scan reads the offsets directly).
    zero_start: bool,
    /// `H = I` (then `|J0^T g| = |g|`).
    identity: bool,
    /// Active rows and their multipliers after the last solve.
    active: [usize; N],
    u: [f64; N],
    q: usize,
    /// Skip rows certified satisfied (see the module documentation).
    pruning: bool,
    /// For `N = 3`, `H = I`: directions in closed form instead of the factor.
    closed_form: bool,
    /// Pruning data: per row, the radius `|x - x0|_H` below which the row is certainly not
    /// violated (from `x0 != 0`).
    radius: Vec<f64>,
    /// Pruning data from `x0 = 0`: the rows that may be violated within the listed radius.
    list: Vec<usize>,
}

impl<const N: usize> Default for SmallQpSolver<N> {
    fn default() -> Self {
        Self::new()
    }
}

/// Outcome of one inner step: row `p` added, or active entry `k` dropped.
enum Step {
    Add,
    Drop(usize),
}

#[inline]
fn dot<const N: usize>(a: &[f64; N], b: &[f64; N]) -> f64 {
    let mut s = 0.0;
    for k in 0..N {
        s += a[k] * b[k];
    }
    s
}

/// `min_i v_i` (`+inf` for no entries), in four lanes so that it vectorises; exact, the same
/// value as a sequential scan for finite entries.
#[inline]
fn min_lanes(v: &[f64]) -> f64 {
    let mut acc = [f64::INFINITY; 4];
    let chunks = v.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for k in 0..4 {
            acc[k] = if c[k] < acc[k] { c[k] } else { acc[k] };
        }
    }
    for (k, &r) in rest.iter().enumerate() {
        acc[k] = if r < acc[k] { r } else { acc[k] };
    }
    let a = if acc[1] < acc[0] { acc[1] } else { acc[0] };
    let b = if acc[3] < acc[2] { acc[3] } else { acc[2] };
    if b < a { b } else { a }
}

/// `max(0, max_i |v_i|)`, in four lanes so that it vectorises; exact.
#[inline]
fn abs_max_lanes(v: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let chunks = v.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for k in 0..4 {
            let a = c[k].abs();
            acc[k] = if a > acc[k] { a } else { acc[k] };
        }
    }
    for (k, &r) in rest.iter().enumerate() {
        let a = r.abs();
        acc[k] = if a > acc[k] { a } else { acc[k] };
    }
    let a = if acc[1] > acc[0] { acc[1] } else { acc[0] };
    let b = if acc[3] > acc[2] { acc[3] } else { acc[2] };
    if b > a { b } else { a }
}

impl<const N: usize> SmallQpSolver<N> {
    /// The least-norm problem `min 1/2 |x|^2` (`H = I`, `g = 0`), tolerance `1e-10`.
    #[must_use]
    pub fn new() -> Self {
        const { assert!(N > 0, "SmallQpSolver needs at least one variable") };
        let mut eye = [[0.0; N]; N];
        for (k, col) in eye.iter_mut().enumerate() {
            col[k] = 1.0;
        }
        Self {
            tolerance: 1e-10,
            j0: eye,
            lt: eye,
            x0: [0.0; N],
            zero_start: true,
            identity: true,
            active: [0; N],
            u: [0.0; N],
            q: 0,
            pruning: true,
            closed_form: true,
            radius: Vec::new(),
            list: Vec::new(),
        }
    }

    /// [`SmallQpSolver::new`] with the per-row workspace sized for `rows` rows (no allocation
    /// in later solves with at most that many rows).
    #[must_use]
    pub fn with_capacity(rows: usize) -> Self {
        let mut s = Self::new();
        s.radius.reserve(rows);
        s.list.reserve(rows);
        s
    }

    /// Sets the feasibility tolerance (see the type documentation).
    ///
    /// # Errors
    /// [`CoreError::InvalidParameter`] (`"tolerance"`) unless finite and `>= 0`.
    pub fn set_tolerance(&mut self, tolerance: f64) -> Result<(), CoreError> {
        if !(tolerance.is_finite() && tolerance >= 0.0) {
            return Err(CoreError::InvalidParameter {
                name: "tolerance",
                value: tolerance,
                reason: "must be finite and >= 0",
            });
        }
        self.tolerance = tolerance;
        Ok(())
    }

    /// The feasibility tolerance.
    #[must_use]
    pub fn tolerance(&self) -> f64 {
        self.tolerance
    }

    /// Turns the exact row pruning of the later scans on (default) or off. The outcome, the
    /// iterates and the iteration count are the same either way (tested); off only costs time.
    pub fn set_pruning(&mut self, on: bool) {
        self.pruning = on;
    }

    /// For `N = 3` and `H = I` (the default objective, or any `g` with `H = I`): compute the
    /// search directions in closed form from the active rows (cross products, see
    /// the module documentation) instead of updating the factor `J, R` by Givens
    /// rotations (default on). The active sets and the outcome are the same either way, the
    /// iterates equal to rounding (tested); off is the general method, slower.
    pub fn set_closed_form(&mut self, on: bool) {
        self.closed_form = on;
    }

    /// Sets the objective `1/2 x^T H x + g^T x` (Cholesky of `H`, once; the lower triangle of
    /// `H` is read).
    ///
    /// # Errors
    /// [`CoreError::NonFinite`] (`"small_qp.h"`, `"small_qp.g"`) for NaN or infinite entries;
    /// [`CoreError::Singular`] (`"small_qp.h"`) when `H` is not numerically positive definite.
    /// On error the previous objective is kept.
    pub fn set_objective(
        &mut self,
        h: &SMatrix<f64, N, N>,
        g: &SVector<f64, N>,
    ) -> Result<(), CoreError> {
        if let Some(index) = h.iter().position(|v| !v.is_finite()) {
            return Err(CoreError::NonFinite {
                what: "small_qp.h",
                index,
            });
        }
        if let Some(index) = g.iter().position(|v| !v.is_finite()) {
            return Err(CoreError::NonFinite {
                what: "small_qp.g",
                index,
            });
        }
        let singular = CoreError::Singular {
            what: "small_qp.h (not positive definite)",
        };
        let scale = (0..N).fold(0.0_f64, |m, i| m.max(h[(i, i)].abs()));
        // Cholesky H = L L^T
        let mut l = [[0.0; N]; N]; // l[r][c]
        for c in 0..N {
            let mut diag = h[(c, c)];
            for k in 0..c {
                diag -= l[c][k] * l[c][k];
            }
            if !(diag > 1e-14 * scale) {
                return Err(singular);
            }
            let lcc = diag.sqrt();
            l[c][c] = lcc;
            for r in (c + 1)..N {
                let mut v = h[(r, c)];
                for k in 0..c {
                    v -= l[r][k] * l[c][k];
                }
                l[r][c] = v / lcc;
            }
        }
        // L^-1 by forward substitution: li[r][c]
        let mut li = [[0.0; N]; N];
        for c in 0..N {
            for r in c..N {
                let mut v = if r == c { 1.0 } else { 0.0 };
                for k in c..r {
                    v -= l[r][k] * li[k][c];
                }
                li[r][c] = v / l[r][r];
            }
        }
        // J0 = L^-T: column c of J0 = row c of L^-1; L^T by rows = columns of L
        let mut j0 = [[0.0; N]; N];
        let mut lt = [[0.0; N]; N];
        for c in 0..N {
            for k in 0..N {
                j0[c][k] = li[c][k];
                lt[c][k] = l[k][c];
            }
        }
        // x0 = -H^-1 g = -J0 J0^T g
        let mut w = [0.0; N];
        let gv: [f64; N] = std::array::from_fn(|k| g[k]);
        for c in 0..N {
            w[c] = dot(&j0[c], &gv);
        }
        let mut x0 = [0.0; N];
        for c in 0..N {
            for k in 0..N {
                x0[k] -= w[c] * j0[c][k];
            }
        }
        self.identity = (0..N).all(|c| (0..N).all(|k| j0[c][k] == f64::from(u8::from(c == k))));
        self.j0 = j0;
        self.lt = lt;
        self.zero_start = x0.iter().all(|v| *v == 0.0);
        self.x0 = x0;
        Ok(())
    }

    /// The unconstrained minimum `x0 = -H^-1 g`.
    #[must_use]
    pub fn unconstrained_minimum(&self) -> [f64; N] {
        self.x0
    }

    /// The rows active at the last solve's iterate with their multipliers `u_k >= 0`, such that
    /// at a solution `H x + g = sum_k u_k g_k`.
    pub fn active_set(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.active[..self.q]
            .iter()
            .zip(&self.u[..self.q])
            .map(|(&r, &u)| (r, u))
    }

    /// Solves the QP with rows `rows[i] . x + offsets[i] >= 0`, writing the solution (or the
    /// last iterate when infeasible) into `x`.
    ///
    /// # Errors
    /// [`CoreError::DimensionMismatch`] (`"small_qp.offsets"`) when the lengths differ;
    /// [`CoreError::NonFinite`] (`"small_qp.rows"` with the flat index `N i + k`,
    /// `"small_qp.offsets"`) for NaN or infinite entries.
    pub fn solve(
        &mut self,
        rows: &[[f64; N]],
        offsets: &[f64],
        x: &mut [f64; N],
    ) -> Result<SmallQpOutput, CoreError> {
        if rows.len() != offsets.len() {
            return Err(CoreError::DimensionMismatch {
                what: "small_qp.offsets",
                expected: rows.len(),
                got: offsets.len(),
            });
        }
        if let Some(index) = rows.iter().flatten().position(|v| !v.is_finite()) {
            return Err(CoreError::NonFinite {
                what: "small_qp.rows",
                index,
            });
        }
        if let Some(index) = offsets.iter().position(|v| !v.is_finite()) {
            return Err(CoreError::NonFinite {
                what: "small_qp.offsets",
                index,
            });
        }
        Ok(self.solve_unchecked(rows, offsets, x))
    }

    /// [`SmallQpSolver::solve`] without the finiteness checks (`debug_assert`s only), for rows
    /// finite by construction.
    ///
    /// # Panics
    /// If `rows.len() != offsets.len()` (a caller bug).
    pub fn solve_unchecked(
        &mut self,
        rows: &[[f64; N]],
        offsets: &[f64],
        x: &mut [f64; N],
    ) -> SmallQpOutput {
        assert_eq!(
            rows.len(),
            offsets.len(),
            "small_qp: rows and offsets differ"
        );
        debug_assert!(rows.iter().flatten().all(|v| v.is_finite()));
        debug_assert!(offsets.iter().all(|v| v.is_finite()));
        let m = rows.len();
        *x = self.x0;
        self.q = 0;
        let mut jm = self.j0;
        let mut rm = [[0.0f64; N]; N]; // rm[r][c], upper triangular
        let mut iterations = 0usize;
        let max_iter = 4 * m + 20;
        // first scan at x0, fused with max |d| (the threshold's scale): the most violated row
        // is the first row of smallest value if that value is below the threshold
        let offsets = &offsets[..m];
        let mut best = f64::INFINITY;
        let mut p = usize::MAX;
        if self.zero_start {
            // smallest offset in lanes (vectorises), its first row only when it is negative
            best = min_lanes(offsets);
            if best < 0.0 {
                p = offsets
                    .iter()
                    .position(|&d| d == best)
                    .unwrap_or(usize::MAX);
            }
        } else {
            let xs = *x;
            for i in 0..m {
                let s = dot(&rows[i], &xs) + offsets[i];
                if s < best {
                    best = s;
                    p = i;
                }
            }
        }
        // the threshold is negative: it is needed only when some row is
        let dmax = if best < 0.0 {
            abs_max_lanes(offsets)
        } else {
            0.0
        };
        let threshold = -self.tolerance * (1.0 + dmax);
        if !(best < threshold) {
            p = usize::MAX;
        }
        if p == usize::MAX {
            return SmallQpOutput {
                status: SmallQpStatus::Solved,
                iterations,
            };
        }
        // Pruning certificates: row i is satisfied while |x - x0|_H is below its radius
        // (s_i(x0) - threshold) / |J0^T g_i|. From x0 = 0 the rows that may be violated
        // within a radius R are listed once (R = 1.5 times the current radius, listed again when
        // the radius exceeds it); otherwise per-row radii are stored.
        let list_mode = self.pruning && self.zero_start;
        let mut list_radius2 = f64::NEG_INFINITY;
        if self.pruning && !list_mode {
            self.fill_radii(rows, offsets, threshold);
        }
        let no_prune = !self.pruning;
        // rounding margin of the cut-off (|d_i| <= dmax)
        let cut_base = threshold + 1e-11 * (1.0 + threshold.abs() + dmax);

        let closed = N == 3 && self.identity && self.closed_form;
        loop {
            let added = if closed {
                self.add_row_closed_form(rows, offsets, p, x, (&mut iterations, max_iter))
            } else {
                self.add_row_factored(
                    rows,
                    offsets,
                    p,
                    x,
                    (&mut jm, &mut rm),
                    (&mut iterations, max_iter),
                )
            };
            if let Err(status) = added {
                return SmallQpOutput { status, iterations };
            }

            // next most violated row, skipping rows certified satisfied at this radius
            let mut dx = [0.0; N];
            for k in 0..N {
                dx[k] = x[k] - self.x0[k];
            }
            let rad2 = if self.identity {
                dot(&dx, &dx)
            } else {
                let mut rad2 = 0.0;
                for row in &self.lt {
                    let v = dot(row, &dx);
                    rad2 += v * v;
                }
                rad2
            };
            // squared radius with a relative safety margin (no square root on the list path)
            let rad2 = rad2 * (1.0 + 2e-9);
            p = usize::MAX;
            let mut worst = threshold;
            let xs = *x;
            if list_mode {
                if rad2 > list_radius2 {
                    list_radius2 = 2.25 * rad2;
                    self.list_rows(rows, offsets, cut_base, list_radius2);
                }
                for &i in &self.list {
                    let s = dot(&rows[i], &xs) + offsets[i];
                    if s < worst {
                        worst = s;
                        p = i;
                    }
                }
            } else if no_prune {
                for i in 0..m {
                    let s = dot(&rows[i], &xs) + offsets[i];
                    if s < worst {
                        worst = s;
                        p = i;
                    }
                }
            } else {
                let rad = rad2.sqrt();
                let radius = &self.radius[..m];
                for i in 0..m {
                    if radius[i] > rad {
                        continue;
                    }
                    let s = dot(&rows[i], &xs) + offsets[i];
                    if s < worst {
                        worst = s;
                        p = i;
                    }
                }
            }
            if p == usize::MAX {
                return SmallQpOutput {
                    status: SmallQpStatus::Solved,
                    iterations,
                };
            }
        }
    }

    /// The inner loop of Goldfarb-Idnani for the violated row `p`, with the factor
    /// `J = L^-T Q` and the triangular `R` updated by Givens rotations (any `N`, any `H`):
    /// partial steps drop active rows until `p` can be added (`Ok`), or the dual step is
    /// unbounded (`Err(Infeasible)`), or the iteration cap is hit.
    fn add_row_factored(
        &mut self,
        rows: &[[f64; N]],
        offsets: &[f64],
        p: usize,
        x: &mut [f64; N],
        (jm, rm): (&mut [[f64; N]; N], &mut [[f64; N]; N]),
        (iterations, max_iter): (&mut usize, usize),
    ) -> Result<(), SmallQpStatus> {
        let np = &rows[p];
        let mut up = 0.0;
        loop {
            *iterations += 1;
            if *iterations > max_iter {
                return Err(SmallQpStatus::MaxIterations);
            }
            let q = self.q;
            let mut dv = [0.0; N];
            for j in 0..N {
                dv[j] = dot(&jm[j], np);
            }
            // primal direction z = sum_{j >= q} d_j J_j
            let mut z = [0.0; N];
            for j in q..N {
                for k in 0..N {
                    z[k] += dv[j] * jm[j][k];
                }
            }
            // dual direction r = R^-1 d[0..q]
            let mut r = [0.0; N];
            for i in (0..q).rev() {
                let mut s = dv[i];
                for k in i + 1..q {
                    s -= rm[i][k] * r[k];
                }
                r[i] = s / rm[i][i];
            }
            match self.step(p, np, offsets[p], &z, &r, x, &mut up)? {
                Step::Add => {
                    // rotate d so that d[q+1..] = 0, apply to the columns of J
                    for j in (q + 1..N).rev() {
                        let (a, b) = (dv[j - 1], dv[j]);
                        let h = (a * a + b * b).sqrt();
                        if h == 0.0 {
                            continue;
                        }
                        let (c, s) = (a / h, b / h);
                        dv[j - 1] = h;
                        dv[j] = 0.0;
                        for k in 0..N {
                            let (ja, jb) = (jm[j - 1][k], jm[j][k]);
                            jm[j - 1][k] = c * ja + s * jb;
                            jm[j][k] = -s * ja + c * jb;
                        }
                    }
                    for i in 0..=q {
                        rm[i][q] = dv[i];
                    }
                    self.push_active(p, up);
                    return Ok(());
                }
                Step::Drop(k) => self.drop_active(k, jm, rm),
            }
        }
    }

    /// [`SmallQpSolver::add_row_factored`] for `N = 3` and `H = I`, with the directions in
    /// closed form from the (at most three, linearly independent) active rows instead of a
    /// factor: with `a, b, c` the active rows and `g` row `p`,
    /// - none active: `z = g`;
    /// - `a`: `r = (a . g) / |a|^2`, `z = g - r a`;
    /// - `a, b`, `n = a x b`: `z = n (n . g) / |n|^2`, `r = ((g x b) . n, (a x g) . n) / |n|^2`
    ///   (Cramer's rule in the plane of `a, b`);
    /// - `a, b, c`: `z = 0`, `r = (g . (b x c), g . (c x a), g . (a x b)) / (a . (b x c))`.
    ///
    /// A drop only shortens the active list (no factor to update). Same steps and choices as
    /// the factored kernel, so the same active sets and outcome up to rounding (tested).
    #[inline(always)]
    fn add_row_closed_form(
        &mut self,
        rows: &[[f64; N]],
        offsets: &[f64],
        p: usize,
        x: &mut [f64; N],
        (iterations, max_iter): (&mut usize, usize),
    ) -> Result<(), SmallQpStatus> {
        debug_assert!(N == 3 && self.identity);
        let g = &rows[p];
        let mut up = 0.0;
        let cross = |a: &[f64; N], b: &[f64; N]| {
            let mut c = [0.0; N];
            c[0] = a[1] * b[2] - a[2] * b[1];
            c[1] = a[2] * b[0] - a[0] * b[2];
            c[2] = a[0] * b[1] - a[1] * b[0];
            c
        };
        loop {
            *iterations += 1;
            if *iterations > max_iter {
                return Err(SmallQpStatus::MaxIterations);
            }
            let mut z = [0.0; N];
            let mut r = [0.0; N];
            match self.q {
                0 => z = *g,
                1 => {
                    let a = &rows[self.active[0]];
                    let ra = dot(a, g) / dot(a, a);
                    for k in 0..N {
                        z[k] = g[k] - ra * a[k];
                    }
                    r[0] = ra;
                }
                2 => {
                    let (a, b) = (&rows[self.active[0]], &rows[self.active[1]]);
                    let n = cross(a, b);
                    let inv = 1.0 / dot(&n, &n);
                    let w = dot(&n, g) * inv;
                    for k in 0..N {
                        z[k] = w * n[k];
                    }
                    r[0] = dot(&cross(g, b), &n) * inv;
                    r[1] = dot(&cross(a, g), &n) * inv;
                }
                _ => {
                    let (a, b, c) = (
                        &rows[self.active[0]],
                        &rows[self.active[1]],
                        &rows[self.active[2]],
                    );
                    let bc = cross(b, c);
                    let inv = 1.0 / dot(a, &bc);
                    r[0] = dot(g, &bc) * inv;
                    r[1] = dot(g, &cross(c, a)) * inv;
                    r[2] = dot(g, &cross(a, b)) * inv;
                }
            }
            match self.step(p, g, offsets[p], &z, &r, x, &mut up)? {
                Step::Add => {
                    self.push_active(p, up);
                    return Ok(());
                }
                Step::Drop(k) => self.remove_active(k),
            }
        }
    }

    /// The step of one inner iteration for row `p` (`g . x + d >= 0`) along the primal
    /// direction `z` and the dual direction `r` of the active multipliers: the partial
    /// (dual) step length `t1` that zeroes a multiplier, the full (primal) step `t2` that
    /// satisfies row `p`; takes the shorter one, updating `x`, the multipliers and `p`'s
    /// multiplier `up`. `Err(Infeasible)` when neither step is bounded.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn step(
        &mut self,
        p: usize,
        g: &[f64; N],
        d: f64,
        z: &[f64; N],
        r: &[f64; N],
        x: &mut [f64; N],
        up: &mut f64,
    ) -> Result<Step, SmallQpStatus> {
        let q = self.q;
        // t1 = min u_j / r_j over r_j > 0, compared as fractions (one division)
        let (mut num, mut den) = (f64::INFINITY, 1.0);
        let mut kdrop = usize::MAX;
        for j in 0..q {
            if r[j] > 1e-14 && self.u[j] * den < num * r[j] {
                (num, den) = (self.u[j], r[j]);
                kdrop = j;
            }
        }
        let t1 = num / den;
        let zn = dot(z, g);
        let nn = dot(g, g);
        let sp = dot(g, x) + d;
        let t2 = if zn > 1e-14 * nn.max(1e-300) {
            -sp / zn
        } else {
            f64::INFINITY
        };
        if t1.is_infinite() && t2.is_infinite() {
            return Err(SmallQpStatus::Infeasible {
                row: p,
                violation: sp,
            });
        }
        // a partial step only (no primal move) when t2 is unbounded
        let t = t1.min(t2);
        if t2.is_finite() {
            for k in 0..N {
                x[k] += t * z[k];
            }
        }
        for j in 0..q {
            self.u[j] -= t * r[j];
        }
        *up += t;
        if t2 <= t1 {
            Ok(Step::Add)
        } else {
            Ok(Step::Drop(kdrop))
        }
    }

    fn push_active(&mut self, p: usize, up: f64) {
        let q = self.q;
        self.active[q] = p;
        self.u[q] = up;
        self.q = q + 1;
    }

    /// Removes entry `k` of the active set and of its multipliers.
    fn remove_active(&mut self, k: usize) {
        for c in k..self.q - 1 {
            self.active[c] = self.active[c + 1];
            self.u[c] = self.u[c + 1];
        }
        self.q -= 1;
    }

    /// `radius[i]`: the row is certainly satisfied while `|x - x0|_H <= radius[i]`, i.e.
    /// `(s_i(x0) - threshold - margin) / |J0^T g_i|_2` (`-inf` when not certified), because
    /// `|g_i . (x - x0)| <= |J0^T g_i| |L^T (x - x0)|`.
    fn fill_radii(&mut self, rows: &[[f64; N]], offsets: &[f64], threshold: f64) {
        self.radius.clear();
        let (x0, j0) = (&self.x0, &self.j0);
        // margin over the rounding of s_i(x) = s_i(x0) + g_i . (x - x0)
        let base = threshold + 1e-12 * (1.0 + threshold.abs());
        let fill = |gi: &[f64; N], di: f64| {
            let (s0, mag) = if self.zero_start {
                (di, di.abs())
            } else {
                let mut mag = di.abs();
                for k in 0..N {
                    mag += (gi[k] * x0[k]).abs();
                }
                (dot(gi, x0) + di, mag)
            };
            let slack = s0 - base - 1e-12 * mag;
            let gn2 = if self.identity {
                dot(gi, gi)
            } else {
                let mut gn2 = 0.0;
                for col in j0 {
                    let v = dot(col, gi);
                    gn2 += v * v;
                }
                gn2
            };
            if slack > 0.0 {
                // gn = 0 gives +inf: a constant satisfied row
                slack / (gn2.sqrt() * (1.0 + 1e-9))
            } else {
                f64::NEG_INFINITY
            }
        };
        self.radius
            .extend(rows.iter().zip(offsets).map(|(gi, &di)| fill(gi, di)));
    }

    /// From `x0 = 0`: lists in `self.list` the rows not certified satisfied for
    /// `|x|_H^2 <= radius2`, i.e. all but those with `d_i - base > |J0^T g_i| sqrt(radius2)`.
    fn list_rows(&mut self, rows: &[[f64; N]], offsets: &[f64], base: f64, radius2: f64) {
        self.list.clear();
        let r2 = radius2 * (1.0 + 1e-8);
        for (i, (gi, &di)) in rows.iter().zip(offsets).enumerate() {
            let slack = di - base;
            if slack > 0.0 {
                let gn2 = if self.identity {
                    dot(gi, gi)
                } else {
                    let mut v = 0.0;
                    for col in &self.j0 {
                        let c = dot(col, gi);
                        v += c * c;
                    }
                    v
                };
                if slack * slack > gn2 * r2 {
                    continue;
                }
            }
            self.list.push(i);
        }
    }

    fn drop_active(&mut self, k: usize, jm: &mut [[f64; N]; N], rm: &mut [[f64; N]; N]) {
        let n = self.q;
        // remove column k of R, entry k of the active set and of u
        for c in k..n - 1 {
            for row in rm.iter_mut().take(n) {
                row[c] = row[c + 1];
            }
        }
        self.remove_active(k);
        for row in rm.iter_mut() {
            row[n - 1] = 0.0;
        }
        // restore triangularity (upper Hessenberg from column k) by Givens rotations
        for j in k..n - 1 {
            let (a, b) = (rm[j][j], rm[j + 1][j]);
            let h = (a * a + b * b).sqrt();
            if h == 0.0 {
                continue;
            }
            let (c, s) = (a / h, b / h);
            for l in j..n - 1 {
                let (ra, rb) = (rm[j][l], rm[j + 1][l]);
                rm[j][l] = c * ra + s * rb;
                rm[j + 1][l] = -s * ra + c * rb;
            }
            for kk in 0..N {
                let (ja, jb) = (jm[j][kk], jm[j + 1][kk]);
                jm[j][kk] = c * ja + s * jb;
                jm[j + 1][kk] = -s * ja + c * jb;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{abs_max_lanes, min_lanes};

    /// The four-lane reductions equal the sequential scans (every length up to 13, so every
    /// remainder, with repeated values and the extremum in every position).
    #[test]
    fn lane_reductions_equal_sequential_scans() {
        let pool = [3.0, -1.5, 0.25, -7.0, 7.0, -1.5, 2.0, -0.0, 1e-300, -1e300];
        for len in 0..=13 {
            for shift in 0..pool.len() {
                let v: Vec<f64> = (0..len)
                    .map(|i| pool[(i * 7 + shift) % pool.len()])
                    .collect();
                let min = v
                    .iter()
                    .fold(f64::INFINITY, |a, &x| if x < a { x } else { a });
                let amax = v.iter().fold(0.0f64, |a, &x| a.max(x.abs()));
                assert_eq!(min_lanes(&v), min, "{v:?}");
                assert_eq!(abs_max_lanes(&v), amax, "{v:?}");
            }
        }
    }
}
