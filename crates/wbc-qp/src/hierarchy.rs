//! Kinematic-level WBC: the prioritised task hierarchy of eqs. 2-3, by an orthonormal
//! null-space basis and rank-revealing QR (no SVD).
//!
//! # The equations
//! For tasks `k = 1..N` with Jacobians `J_k`, position errors `e_k = x_k^des - x_k`, desired
//! velocities `xd_k` and accelerations `xdd_k`, eqs. 2-3 are
//!
//! ```text
//! J_{k|k-1} = J_k N_{k-1},                          N_0 = I
//! dq_k      = dq_{k-1}   + J_{k|k-1}^+ (e_k   - J_k dq_{k-1})
//! qd_k      = qd_{k-1}   + J_{k|k-1}^+ (xd_k  - J_k qd_{k-1})
//! qdd_k     = qdd_{k-1}  + J_{k|k-1}^+ (xdd_k - Jdot_k v - J_k qdd_{k-1})
//! N_k       = N_{k-1} - J_{k|k-1}^+ J_{k|k-1}
//! ```
//!
//! read, as in WBLC (Kim et al. 2020), with cumulative `dq_k`; the paper's
//! `q^d = q + sum_k dq_k` is the same sum written with the increments. The outputs are
//! `q^d = q (+) dq_N`, `qd^d = qd_N`, `qdd^d = qdd_N`.
//!
//! # How it is computed
//! Instead of the `n x n` projectors, the hierarchy keeps an orthonormal basis `Z_{k-1}`
//! (`n x r`) of the remaining null space, `N_{k-1} = Z Z^T`. Then
//! `J_{k|k-1}^+ = Z (J_k Z)^+` exactly, and only the small `m_k x r` matrix `J_k Z` is
//! decomposed: a Householder QR with column pivoting of `(J_k Z)^T = Q R P^T`. Its rank `p` is
//! the number of pivots `|R_ii|` above [`TaskHierarchy::tolerance`] (the authors' pseudo-inverse
//! threshold, 0.005 by default). A full-rank task is solved exactly,
//! `(J_k Z)^+ b = Q_1 R^{-T} P^T b`; a rank-deficient one (`p < m_k`, for example the posture
//! task when the null space is nearly used up) by the minimum-norm least-squares solution of
//! its rank-`p` part, `Q_1 (R R^T)^{-1} R P^T b`, which is the truncated pseudo-inverse of
//! eqs. 2-3 up to the difference between the QR's and the SVD's rank-`p` approximations. The
//! next basis is `Z_k = Z_{k-1} Q_2`, the last `r - p` columns of `Q`. A task with dependent
//! rows reports them ([`TaskOutcome::dropped`]).
//!
//! Because `Z_k` is orthonormal and `J_k Z_k = 0` to rounding, lower-priority tasks cannot
//! change the errors of higher ones (tested to 1e-9), which a damped inverse with
//! `N = I - J^+_lambda J` cannot promise. On full-rank tasks the result equals the damped-pinv
//! formula of eqs. 2-3 with the authors' threshold (tested on random configurations).
//!
//! # Block elimination for the contact task
//! The first task can be pushed with its column structure ([`TaskHierarchy::push_blocks`],
//! [`BlockColumns`]): rows in blocks of `d`, block `b` touching only the `s` shared columns
//! (`B_b`, `d x s`, Magneto's floating base) and its own `d` columns (`L_b`, `d x d`, the
//! stance leg). With `X_b = L_b^{-1} B_b`, the null space of `J` is spanned by the columns of
//! `N` (identity on the shared coordinates, `-X_b` on block `b`'s, zero on the untouched ones,
//! whose unit vectors join it as they are), so
//!
//! ```text
//! G = N^T N = I + sum_b X_b^T X_b = R^T R (Cholesky),    Z = N R^{-1}   (orthonormal),
//! x_s = G^{-1} sum_b X_b^T L_b^{-1} t_b,                 x_b = L_b^{-1} t_b - X_b x_s,
//! ```
//!
//! `x` (shared part `x_s`, block parts `x_b`) being the minimum-norm solution `J^+ t` of the
//! full-rank QR path (it minimises `|x_s|^2 + sum_b |L_b^{-1} t_b - X_b x_s|^2`) and `Z`
//! another orthonormal basis of the same null space (which changes no later result beyond
//! rounding). It is implemented for blocks of 6 rows with 6 shared columns (6-D contacts on a
//! floating base); other shapes take the QR path.
//!
//! Without column pivoting the rank is certified instead: `J J^T >= blockdiag(L_b L_b^T)`, so
//! `sigma_min(J) >= min_b sigma_min(L_b) >= min_b 1 / |L_b^{-1}|_F`, and when every block has
//! `1 / |L_b^{-1}|_F > 2 tolerance` every pivot of the QR path would be above the threshold
//! (full rank) with a factor 2 to spare. A block below that bound, a singular or non-finite
//! one, or a Jacobian entry outside the declared structure sends the task to the general QR
//! path.
//!
//! Cost for Magneto in full support: the contact task is four `6 x 6` eliminations (a
//! `30 x 24` QR on the general path), every later task works in the 6-dimensional null space.
//! Nothing allocates after [`TaskHierarchy::new`].

// `!(x > y)` is used on purpose: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use climb_core::linalg::{NullaryFnOnce, Token, dot, dot_with, token, vectorized_with};
use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use nalgebra::DMatrix;

/// Result of one [`TaskHierarchy::push`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct TaskOutcome {
    /// Rank of the projected task Jacobian `J_k N_{k-1}` (numerical, at the tolerance).
    pub rank: usize,
    /// Task rows that could not be served (dependent on higher-priority tasks or singular).
    pub dropped: usize,
    /// Null-space dimension left for lower-priority tasks.
    pub null_space: usize,
}

/// Column structure of a block-separable task for [`TaskHierarchy::push_blocks`] (see the
/// module docs): the task's rows come in blocks of `block_rows`; block `b` may touch the
/// `shared` columns and its own columns `own[b * block_rows .. (b + 1) * block_rows]`, no
/// other. For the contact task of Magneto: the base's 6 velocity columns, and per stance pad
/// (6 rows) the 6 columns of its leg.
#[derive(Debug, Clone, Copy)]
pub struct BlockColumns<'a> {
    /// Columns any block may touch (indices into `0..n`).
    pub shared: &'a [usize],
    /// Per block, in row order, its `block_rows` own columns; `own.len()` is the task's row
    /// count.
    pub own: &'a [usize],
    /// Rows per block (`d`, the number of own columns of each block).
    pub block_rows: usize,
}

/// Column owner marks of [`TaskHierarchy::push_blocks`]'s structure check.
const OWNER_NONE: usize = usize::MAX;
const OWNER_SHARED: usize = usize::MAX - 1;

/// The prioritised task hierarchy of eqs. 2-3 on a preallocated workspace.
#[derive(Debug, Clone)]
pub struct TaskHierarchy {
    n: usize,
    max_m: usize,
    tol: f64,
    /// Null-space basis `Z` (`n x r`, column-major, leading dimension `n`).
    z: Vec<f64>,
    z_new: Vec<f64>,
    r: usize,
    z_identity: bool,
    /// `(J Z)^T`, `r x m`, leading dimension `n`, overwritten by the QR factors.
    a: Vec<f64>,
    tau: Vec<f64>,
    perm: Vec<usize>,
    norms: Vec<f64>,
    /// `Q_2`, `r x (r - p)`, leading dimension `n`.
    q2: Vec<f64>,
    rhs: Vec<f64>,
    u: Vec<f64>,
    /// Cholesky factor of `R R^T` for rank-deficient tasks (`max_m x max_m`).
    gram: Vec<f64>,
    y: Vec<f64>,
    /// With `Z = I`: the coordinates the task touches.
    live: Vec<usize>,
    dq: Vec<f64>,
    dqd: Vec<f64>,
    dqdd: Vec<f64>,
    /// Block elimination: per column its block, `OWNER_SHARED` or `OWNER_NONE` (`n`).
    owner: Vec<usize>,
    /// `L_b^{-1}` per block (`d x d` each, column-major, blocks in order).
    linv: Vec<f64>,
    /// `X_b = L_b^{-1} B_b` per block (`d x s` each, column-major, blocks in order).
    xs: Vec<f64>,
    /// Whether the last push was solved by block elimination.
    eliminated: bool,
}

impl TaskHierarchy {
    /// A hierarchy for `n` velocity coordinates and tasks of at most `max_task_dim` rows,
    /// with rank threshold `tolerance` (> 0).
    #[must_use]
    pub fn new(n: usize, max_task_dim: usize, tolerance: f64) -> Self {
        let m = max_task_dim.max(1);
        let mut h = Self {
            n,
            max_m: m,
            tol: tolerance,
            z: vec![0.0; n * n],
            z_new: vec![0.0; n * n],
            r: n,
            z_identity: true,
            a: vec![0.0; n * m],
            tau: vec![0.0; m],
            perm: vec![0; m],
            norms: vec![0.0; m],
            q2: vec![0.0; n * n],
            rhs: vec![0.0; 3 * m],
            u: vec![0.0; m],
            gram: vec![0.0; m * m],
            y: vec![0.0; n],
            live: Vec::with_capacity(n),
            dq: vec![0.0; n],
            dqd: vec![0.0; n],
            dqdd: vec![0.0; n],
            owner: vec![OWNER_NONE; n],
            linv: vec![0.0; m * m],
            xs: vec![0.0; m * n],
            eliminated: false,
        };
        h.reset();
        h
    }

    /// The rank threshold.
    #[must_use]
    pub fn tolerance(&self) -> f64 {
        self.tol
    }

    /// Starts a new hierarchy: `N_0 = I`, zero outputs.
    pub fn reset(&mut self) {
        self.r = self.n;
        self.z_identity = true;
        self.dq.fill(0.0);
        self.dqd.fill(0.0);
        self.dqdd.fill(0.0);
    }

    /// Dimension of the null space left by the tasks pushed so far.
    #[must_use]
    pub fn null_space_dim(&self) -> usize {
        self.r
    }

    /// Accumulated position change `dq_N` (tangent space, `n`).
    #[must_use]
    pub fn dq(&self) -> &[f64] {
        &self.dq
    }

    /// Accumulated desired velocity `qd_N` (`n`).
    #[must_use]
    pub fn qd(&self) -> &[f64] {
        &self.dqd
    }

    /// Accumulated desired acceleration `qdd_N` (`n`).
    #[must_use]
    pub fn qdd(&self) -> &[f64] {
        &self.dqdd
    }

    /// Whether the last push was solved by block elimination ([`TaskHierarchy::push_blocks`]
    /// on its fast path) rather than by the pivoted QR.
    #[must_use]
    pub fn last_push_eliminated(&self) -> bool {
        self.eliminated
    }

    /// The current null-space basis `Z` (`n x r`, orthonormal columns, `N_k = Z Z^T`; the
    /// identity before the first task). A diagnostic: it allocates.
    #[must_use]
    pub fn null_space_basis(&self) -> DMatrix<f64> {
        if self.z_identity {
            DMatrix::identity(self.n, self.n)
        } else {
            DMatrix::from_column_slice(self.n, self.r, &self.z[..self.n * self.r])
        }
    }

    /// Pushes a task whose Jacobian rows `row0 .. row0 + m` (`m = blocks.own.len()`) have the
    /// block structure `blocks`, with targets as for [`TaskHierarchy::push`]. As the first task
    /// of a hierarchy, with blocks of 6 rows, 6 shared columns and every block certified full
    /// rank (see the module docs), it is solved by block elimination; otherwise (a later task,
    /// another shape, a block near singular, an entry outside the structure, inconsistent
    /// `blocks`) exactly as [`TaskHierarchy::push`]. Both give the
    /// same results up to rounding.
    ///
    /// # Panics
    /// As [`TaskHierarchy::push`].
    pub fn push_blocks(
        &mut self,
        jac: &DMatrix<f64>,
        row0: usize,
        blocks: &BlockColumns<'_>,
        e_pos: &[f64],
        xd: &[f64],
        xdd_minus_bias: &[f64],
    ) -> TaskOutcome {
        let t = token();
        vectorized_with(
            t,
            PushBlocks {
                h: self,
                jac,
                row0,
                blocks,
                targets: [e_pos, xd, xdd_minus_bias],
            },
        )
    }

    /// [`Self::push_blocks`]' body (compiled for AVX2 where the CPU has it, the same
    /// arithmetic).
    #[inline(always)]
    fn push_blocks_now(
        &mut self,
        jac: &DMatrix<f64>,
        row0: usize,
        blocks: &BlockColumns<'_>,
        e_pos: &[f64],
        xd: &[f64],
        xdd_minus_bias: &[f64],
    ) -> TaskOutcome {
        let m = blocks.own.len();
        if self.z_identity
            && m > 0
            && m <= self.max_m
            && jac.ncols() == self.n
            && jac.nrows() >= row0 + m
            && e_pos.len() == m
            && xd.len() == m
            && xdd_minus_bias.len() == m
            && match (blocks.block_rows, blocks.shared.len()) {
                (6, 6) => self.eliminate::<6, 6>(jac, row0, blocks, [e_pos, xd, xdd_minus_bias]),
                _ => false,
            }
        {
            self.eliminated = true;
            return TaskOutcome {
                rank: m,
                dropped: 0,
                null_space: self.r,
            };
        }
        self.push(jac, row0, m, e_pos, xd, xdd_minus_bias)
    }

    /// The block elimination of [`TaskHierarchy::push_blocks`] for the first task (`Z = I`,
    /// zero accumulated increments), blocks of `D` rows and `S` shared columns; `false`, with
    /// nothing changed, when it does not apply.
    fn eliminate<const D: usize, const S: usize>(
        &mut self,
        jac: &DMatrix<f64>,
        row0: usize,
        blocks: &BlockColumns<'_>,
        targets: [&[f64]; 3],
    ) -> bool {
        let n = self.n;
        let (shared, own) = (blocks.shared, blocks.own);
        let m = own.len();
        if shared.len() != S || m % D != 0 || S + m > n {
            return false;
        }
        let nb = m / D;
        // Column owners; a repeated or out-of-range column is not a block structure.
        self.owner.fill(OWNER_NONE);
        for (i, &c) in shared.iter().chain(own).enumerate() {
            if c >= n || self.owner[c] != OWNER_NONE {
                return false;
            }
            self.owner[c] = if i < S { OWNER_SHARED } else { (i - S) / D };
        }
        // The Jacobian must be zero outside each block's columns (NaN counts as non-zero).
        let js = jac.as_slice();
        let ldj = jac.nrows();
        for c in 0..n {
            let col = &js[c * ldj + row0..c * ldj + row0 + m];
            let ok = match self.owner[c] {
                OWNER_SHARED => true,
                OWNER_NONE => col.iter().all(|&x| x == 0.0),
                b => col[..b * D]
                    .iter()
                    .chain(&col[(b + 1) * D..])
                    .all(|&x| x == 0.0),
            };
            if !ok {
                return false;
            }
        }
        // Per block: Gauss-Jordan on [L_b | I | B_b] gives L_b^{-1} and X_b (column-major);
        // certify the rank; accumulate G = I + sum X_b^T X_b (upper triangle, g[i][j], i <= j).
        let bound = 2.0 * self.tol;
        let mut g = [[0.0; S]; S];
        for (i, gi) in g.iter_mut().enumerate() {
            gi[i] = 1.0;
        }
        for b in 0..nb {
            let r0 = row0 + b * D;
            let mut l = [[0.0; D]; D];
            let mut inv = [[0.0; D]; D];
            let mut x = [[0.0; D]; S];
            for (j, (lj, ij)) in l.iter_mut().zip(inv.iter_mut()).enumerate() {
                let c = own[b * D + j];
                lj.copy_from_slice(&js[c * ldj + r0..c * ldj + r0 + D]);
                ij[j] = 1.0;
            }
            for (xj, &c) in x.iter_mut().zip(shared) {
                xj.copy_from_slice(&js[c * ldj + r0..c * ldj + r0 + D]);
            }
            if !gauss_jordan(&mut l, &mut inv, &mut x) {
                return false;
            }
            // sigma_min(L_b) >= 1 / |L_b^{-1}|_F must exceed twice the threshold (NaN fails).
            let fro: f64 = inv.iter().flatten().map(|v| v * v).sum();
            if !(fro * bound * bound < 1.0) {
                return false;
            }
            for i in 0..S {
                for j in i..S {
                    g[i][j] += dot(&x[i], &x[j]);
                }
            }
            let dst = self.linv[b * D * D..(b + 1) * D * D].chunks_exact_mut(D);
            for (d, src) in dst.zip(&inv) {
                d.copy_from_slice(src);
            }
            let dst = self.xs[b * D * S..(b + 1) * D * S].chunks_exact_mut(D);
            for (d, src) in dst.zip(&x) {
                d.copy_from_slice(src);
            }
        }
        // G = R^T R (R upper; pivots >= 1 in exact arithmetic, as G >= I), and R^{-1}.
        let mut r = [[0.0; S]; S];
        for i in 0..S {
            let mut dd = g[i][i];
            for rk in &r[..i] {
                dd -= rk[i] * rk[i];
            }
            if !(dd > 0.5 && dd.is_finite()) {
                return false;
            }
            let rii = dd.sqrt();
            r[i][i] = rii;
            for j in i + 1..S {
                let mut v = g[i][j];
                for rk in &r[..i] {
                    v -= rk[i] * rk[j];
                }
                r[i][j] = v / rii;
            }
        }
        let mut rinv = [[0.0; S]; S];
        for k in 0..S {
            rinv[k][k] = 1.0 / r[k][k];
            for i in (0..k).rev() {
                let mut v = 0.0;
                for l in i + 1..=k {
                    v += r[i][l] * rinv[l][k];
                }
                rinv[i][k] = -v / r[i][i];
            }
        }
        // Z = N R^{-1}: R^{-1} on the shared coordinates, -X_b R^{-1} on block b's; then the
        // unit vectors of the untouched coordinates in increasing order.
        let rn = n - m;
        self.z[..n * rn].fill(0.0);
        for k in 0..S {
            let zk = &mut self.z[k * n..(k + 1) * n];
            for (j, &c) in shared.iter().enumerate().take(k + 1) {
                zk[c] = rinv[j][k];
            }
            for (b, xb) in self.xs[..m * S].chunks_exact(D * S).enumerate() {
                let mut v = [0.0; D];
                for (l, xl) in xb.chunks_exact(D).enumerate().take(k + 1) {
                    let f = rinv[l][k];
                    for (vi, xi) in v.iter_mut().zip(xl) {
                        *vi -= f * xi;
                    }
                }
                for (&c, vi) in own[b * D..(b + 1) * D].iter().zip(&v) {
                    zk[c] = *vi;
                }
            }
        }
        let mut col = S;
        for c in 0..n {
            if self.owner[c] == OWNER_NONE {
                self.z[col * n + c] = 1.0;
                col += 1;
            }
        }
        // Minimum-norm solutions per level: x_p,b = L_b^{-1} t_b, x_s = G^{-1} sum X_b^T x_p,b,
        // x_b = x_p,b - X_b x_s.
        for (level, t) in targets.into_iter().enumerate() {
            if t.iter().all(|&v| v == 0.0) {
                continue;
            }
            let mut w = [0.0; S];
            for b in 0..nb {
                let mut xp = [0.0; D];
                let lb = &self.linv[b * D * D..(b + 1) * D * D];
                for (lj, &tj) in lb.chunks_exact(D).zip(&t[b * D..(b + 1) * D]) {
                    for (xi, li) in xp.iter_mut().zip(lj) {
                        *xi += li * tj;
                    }
                }
                let xb = &self.xs[b * D * S..(b + 1) * D * S];
                for (wl, xl) in w.iter_mut().zip(xb.chunks_exact(D)) {
                    *wl += dot(xl, &xp);
                }
                self.u[b * D..(b + 1) * D].copy_from_slice(&xp);
            }
            // R^T y = w, then R x_s = y.
            for i in 0..S {
                let mut v = w[i];
                for k in 0..i {
                    v -= r[k][i] * w[k];
                }
                w[i] = v / r[i][i];
            }
            for i in (0..S).rev() {
                let mut v = w[i];
                for k in i + 1..S {
                    v -= r[i][k] * w[k];
                }
                w[i] = v / r[i][i];
            }
            let acc = match level {
                0 => &mut self.dq,
                1 => &mut self.dqd,
                _ => &mut self.dqdd,
            };
            for (&c, &ws) in shared.iter().zip(&w) {
                acc[c] += ws;
            }
            for b in 0..nb {
                let mut v = [0.0; D];
                v.copy_from_slice(&self.u[b * D..(b + 1) * D]);
                let xb = &self.xs[b * D * S..(b + 1) * D * S];
                for (xl, &wl) in xb.chunks_exact(D).zip(&w) {
                    for (vi, xi) in v.iter_mut().zip(xl) {
                        *vi -= xi * wl;
                    }
                }
                for (&c, vi) in own[b * D..(b + 1) * D].iter().zip(&v) {
                    acc[c] += vi;
                }
            }
        }
        self.r = rn;
        self.z_identity = false;
        true
    }

    /// Pushes the next task: rows `row0 .. row0 + m` of `jac` (`? x n`) with position error
    /// `e_pos`, desired velocity `xd` and acceleration term `xdd_minus_bias = xdd - Jdot v`
    /// (all length `m`). Tasks must be pushed in priority order.
    ///
    /// # Panics
    /// If `m` exceeds the task capacity, `jac` has not `n` columns or too few rows, or a
    /// vector's length is not `m` (caller bugs).
    pub fn push(
        &mut self,
        jac: &DMatrix<f64>,
        row0: usize,
        m: usize,
        e_pos: &[f64],
        xd: &[f64],
        xdd_minus_bias: &[f64],
    ) -> TaskOutcome {
        let t = token();
        vectorized_with(
            t,
            Push {
                h: self,
                jac,
                row0,
                m,
                targets: [e_pos, xd, xdd_minus_bias],
                t,
            },
        )
    }

    /// [`Self::push`]'s body (compiled for AVX2 where the CPU has it, the same arithmetic).
    #[inline(always)]
    fn push_now(
        &mut self,
        jac: &DMatrix<f64>,
        row0: usize,
        m: usize,
        e_pos: &[f64],
        xd: &[f64],
        xdd_minus_bias: &[f64],
        t: Token,
    ) -> TaskOutcome {
        self.eliminated = false;
        let n = self.n;
        assert!(
            m <= self.max_m,
            "task of {m} rows exceeds the capacity {}",
            self.max_m
        );
        assert!(
            jac.ncols() == n && jac.nrows() >= row0 + m,
            "task Jacobian shape"
        );
        assert!(
            e_pos.len() == m && xd.len() == m && xdd_minus_bias.len() == m,
            "task vectors must have m entries"
        );
        let r = self.r;
        if m == 0 {
            return TaskOutcome {
                rank: 0,
                dropped: 0,
                null_space: r,
            };
        }
        if r == 0 {
            return TaskOutcome {
                rank: 0,
                dropped: m,
                null_space: 0,
            };
        }
        let js = jac.as_slice();
        let ldj = jac.nrows();
        // Right-hand sides b = target - J * accumulated, for the three levels.
        // The first task sees zero accumulated increments (nothing pushed yet): J * 0 needs no
        // loop.
        let n_acc = if self.z_identity { 0 } else { n };
        for i in 0..m {
            let row = row0 + i;
            let (mut s0, mut s1, mut s2) = (0.0, 0.0, 0.0);
            for c in 0..n_acc {
                let jv = js[c * ldj + row];
                s0 += jv * self.dq[c];
                s1 += jv * self.dqd[c];
                s2 += jv * self.dqdd[c];
            }
            self.rhs[i] = e_pos[i] - s0;
            self.rhs[m + i] = xd[i] - s1;
            self.rhs[2 * m + i] = xdd_minus_bias[i] - s2;
        }
        // a = (J Z)^T, rq x m (leading dimension n). With Z = I, only the coordinates the task
        // touches (`live`) enter the QR: the others are exact zero rows, whose unit vectors
        // belong to the null space as they are (the next basis is then another orthonormal
        // basis of the same null space, which changes no later result beyond rounding).
        let rq = if self.z_identity {
            self.live.clear();
            for c in 0..n {
                if (0..m).any(|j| js[c * ldj + row0 + j] != 0.0) {
                    self.live.push(c);
                }
            }
            for j in 0..m {
                for (i, &c) in self.live.iter().enumerate() {
                    self.a[j * n + i] = js[c * ldj + row0 + j];
                }
            }
            self.live.len()
        } else {
            r
        };
        if !self.z_identity {
            // (J Z)^T = Z^T J^T, one product (J's rows row0.. as an m x n view).
            matmul(
                MatMut::from_column_major_slice_with_stride_mut(&mut self.a, r, m, n),
                Accum::Replace,
                MatRef::from_column_major_slice(&self.z[..n * r], n, r).transpose(),
                MatRef::from_column_major_slice_with_stride(&js[row0..], m, n, ldj).transpose(),
                1.0,
                Par::Seq,
            );
        }
        let p = self.pivoted_qr(rq, m, t);
        // Rank-deficient task: the least-squares solution over its rank-p part needs the Gram
        // matrix R R^T (p x p, R = the first p rows of the trapezoidal factor), Cholesky in place.
        if p < m {
            for i in 0..p {
                for j in 0..=i {
                    let mut s = 0.0;
                    for c in i.max(j)..m {
                        s += self.r_entry(i, c) * self.r_entry(j, c);
                    }
                    self.gram[j * self.max_m + i] = s;
                }
            }
            let ld = self.max_m;
            for j in 0..p {
                let mut d = self.gram[j * ld + j];
                for k in 0..j {
                    d -= self.gram[k * ld + j] * self.gram[k * ld + j];
                }
                let d = d.max(f64::MIN_POSITIVE).sqrt();
                self.gram[j * ld + j] = d;
                for i in j + 1..p {
                    let mut v = self.gram[j * ld + i];
                    for k in 0..j {
                        v -= self.gram[k * ld + i] * self.gram[k * ld + j];
                    }
                    self.gram[j * ld + i] = v / d;
                }
            }
        }
        // Solve each level and accumulate Z y.
        for level in 0..3 {
            if self.rhs[level * m..(level + 1) * m]
                .iter()
                .all(|&b| b == 0.0)
            {
                // Nothing to correct at this level (the contact task's positions and
                // velocities): the increment is exactly zero.
                continue;
            }
            if p == m {
                for i in 0..p {
                    // R_11^T u = P^T b, forward substitution (R stored in a's upper part).
                    let mut s = self.rhs[level * m + self.perm[i]];
                    for k in 0..i {
                        s -= self.a[i * n + k] * self.u[k];
                    }
                    self.u[i] = s / self.a[i * n + i];
                }
            } else {
                // u = (R R^T)^-1 R P^T b: the minimum-norm least-squares solution of the
                // rank-p part (the pseudo-inverse of eqs. 2-3 with the dropped directions zeroed).
                let ld = self.max_m;
                for i in 0..p {
                    let mut s = 0.0;
                    for c in i..m {
                        s += self.r_entry(i, c) * self.rhs[level * m + self.perm[c]];
                    }
                    self.u[i] = s;
                }
                for i in 0..p {
                    let mut v = self.u[i];
                    for k in 0..i {
                        v -= self.gram[k * ld + i] * self.u[k];
                    }
                    self.u[i] = v / self.gram[i * ld + i];
                }
                for i in (0..p).rev() {
                    let mut v = self.u[i];
                    for k in i + 1..p {
                        v -= self.gram[i * ld + k] * self.u[k];
                    }
                    self.u[i] = v / self.gram[i * ld + i];
                }
            }
            let y = &mut self.y[..rq];
            y.fill(0.0);
            y[..p].copy_from_slice(&self.u[..p]);
            apply_q(&self.a, &self.tau, n, rq, p, y, t);
            let acc = match level {
                0 => &mut self.dq,
                1 => &mut self.dqd,
                _ => &mut self.dqdd,
            };
            if self.z_identity {
                for (i, &c) in self.live.iter().enumerate() {
                    acc[c] += self.y[i];
                }
            } else {
                for k in 0..r {
                    let yk = self.y[k];
                    if yk != 0.0 {
                        let zc = &self.z[k * n..k * n + n];
                        for i in 0..n {
                            acc[i] += zc[i] * yk;
                        }
                    }
                }
            }
        }
        // Next basis Z Q_2 (Q_2: the last rq - p columns of Q).
        let rn = r - p;
        let rqn = rq - p;
        for c in 0..rqn {
            let col = &mut self.q2[c * n..c * n + rq];
            col.fill(0.0);
            col[p + c] = 1.0;
            apply_q(&self.a, &self.tau, n, rq, p, col, t);
        }
        if self.z_identity {
            // Q_2 on the live coordinates, then the unit vectors of the untouched ones.
            self.z[..n * rn].fill(0.0);
            for c in 0..rqn {
                for (i, &lc) in self.live.iter().enumerate() {
                    self.z[c * n + lc] = self.q2[c * n + i];
                }
            }
            let mut c = rqn;
            let mut next_live = self.live.iter().peekable();
            for i in 0..n {
                if next_live.peek() == Some(&&i) {
                    next_live.next();
                } else {
                    self.z[c * n + i] = 1.0;
                    c += 1;
                }
            }
        } else if rn > 0 {
            // Z Q_2, one product.
            matmul(
                MatMut::from_column_major_slice_mut(&mut self.z_new[..n * rn], n, rn),
                Accum::Replace,
                MatRef::from_column_major_slice(&self.z[..n * r], n, r),
                MatRef::from_column_major_slice_with_stride(&self.q2, r, rn, n),
                1.0,
                Par::Seq,
            );
            std::mem::swap(&mut self.z, &mut self.z_new);
        }
        self.r = rn;
        self.z_identity = false;
        TaskOutcome {
            rank: p,
            dropped: m - p,
            null_space: rn,
        }
    }

    /// Entry `(i, c)` of the upper-trapezoidal factor `R` (`i <= c`; zero below).
    #[inline]
    fn r_entry(&self, i: usize, c: usize) -> f64 {
        if i <= c { self.a[c * self.n + i] } else { 0.0 }
    }

    /// Householder QR with column pivoting of `a` (`r x m`, leading dimension `n`) in place;
    /// returns the numerical rank. Reflector `k` is `I - tau_k v_k v_k^T` with `v_k = [1;
    /// a[k+1.., k]]`; `R` is in the upper triangle; `perm[i]` is the task row of pivot `i`.
    #[inline(always)]
    fn pivoted_qr(&mut self, r: usize, m: usize, t: Token) -> usize {
        let n = self.n;
        for j in 0..m {
            self.perm[j] = j;
        }
        let kmax = r.min(m);
        // Squared norms of the remaining columns over the remaining rows: computed exactly
        // (never downdated), first here, then while each reflector is applied.
        for k in 0..m {
            let col = &self.a[k * n..k * n + r];
            self.norms[k] = dot_with(t, col, col);
        }
        for j in 0..kmax {
            let (mut best, mut best_norm) = (j, -1.0);
            for k in j..m {
                let s = self.norms[k];
                if s > best_norm {
                    best_norm = s;
                    best = k;
                }
            }
            if !(best_norm.sqrt() > self.tol) {
                return j;
            }
            if best != j {
                for i in 0..r {
                    self.a.swap(j * n + i, best * n + i);
                }
                self.perm.swap(j, best);
                self.norms.swap(j, best);
            }
            // Householder vector of a[j..r, j].
            let x0 = self.a[j * n + j];
            let norm = best_norm.sqrt();
            let beta = if x0 >= 0.0 { -norm } else { norm };
            let tau = (beta - x0) / beta;
            let scale = 1.0 / (x0 - beta);
            for i in j + 1..r {
                self.a[j * n + i] *= scale;
            }
            self.a[j * n + j] = beta;
            self.tau[j] = tau;
            // Apply to the remaining columns, and recompute their norms over rows j+1..r.
            let (head, tail) = self.a.split_at_mut((j + 1) * n);
            let v = &head[j * n + j + 1..j * n + r];
            for k in 0..(m - j - 1) {
                let col = &mut tail[k * n + j..k * n + r];
                let (c0, rest) = col.split_at_mut(1);
                let s = tau * (c0[0] + dot_with(t, v, rest));
                c0[0] -= s;
                self.norms[j + 1 + k] = axpy_norm(rest, v, s);
            }
        }
        kmax
    }
}

/// Gauss-Jordan elimination with partial pivoting of `[L | I | B]`, each part as columns
/// (`l`: `D x D`, `inv`: `D x D` starting as the identity, `x`: `D x S`): on success `inv` holds
/// `L^{-1}` and `x` holds `L^{-1} B` (`l` is left partly reduced). `false` on an exactly zero
/// or non-finite pivot.
fn gauss_jordan<const D: usize, const S: usize>(
    l: &mut [[f64; D]; D],
    inv: &mut [[f64; D]; D],
    x: &mut [[f64; D]; S],
) -> bool {
    for k in 0..D {
        let (mut p, mut best) = (k, l[k][k].abs());
        for i in k + 1..D {
            let v = l[k][i].abs();
            if v > best {
                best = v;
                p = i;
            }
        }
        if !(best > 0.0 && best.is_finite()) {
            return false;
        }
        if p != k {
            for col in l.iter_mut().chain(inv.iter_mut()).chain(x.iter_mut()) {
                col.swap(p, k);
            }
        }
        // Row k / pivot, then row i -= l_ik row k: per column, t = col_k / pivot and
        // col -= t pivot_column, with t in row k.
        let pk = l[k];
        let pivot_inv = 1.0 / pk[k];
        let update = |col: &mut [f64; D]| {
            let t = col[k] * pivot_inv;
            if t != 0.0 {
                for (c, p) in col.iter_mut().zip(&pk) {
                    *c -= t * p;
                }
                col[k] = t;
            }
        };
        l[k + 1..].iter_mut().for_each(update);
        inv.iter_mut().for_each(update);
        x.iter_mut().for_each(update);
    }
    true
}

/// [`TaskHierarchy::push`] as an operation for [`vectorized_with`] (its `call` forced inline).
struct Push<'a> {
    h: &'a mut TaskHierarchy,
    jac: &'a DMatrix<f64>,
    row0: usize,
    m: usize,
    targets: [&'a [f64]; 3],
    t: Token,
}

impl NullaryFnOnce for Push<'_> {
    type Output = TaskOutcome;
    #[inline(always)]
    fn call(self) -> TaskOutcome {
        let [e, xd, xdd] = self.targets;
        self.h
            .push_now(self.jac, self.row0, self.m, e, xd, xdd, self.t)
    }
}

/// [`TaskHierarchy::push_blocks`] as an operation for [`vectorized_with`].
struct PushBlocks<'a, 'b> {
    h: &'a mut TaskHierarchy,
    jac: &'a DMatrix<f64>,
    row0: usize,
    blocks: &'a BlockColumns<'b>,
    targets: [&'a [f64]; 3],
}

impl NullaryFnOnce for PushBlocks<'_, '_> {
    type Output = TaskOutcome;
    #[inline(always)]
    fn call(self) -> TaskOutcome {
        let [e, xd, xdd] = self.targets;
        self.h
            .push_blocks_now(self.jac, self.row0, self.blocks, e, xd, xdd)
    }
}

/// `y <- Q y` with `Q = H_0 H_1 ... H_{p-1}` from the factors in `a` (`r` rows, leading
/// dimension `n`).
#[inline(always)]
fn apply_q(a: &[f64], tau: &[f64], n: usize, r: usize, p: usize, y: &mut [f64], t: Token) {
    for k in (0..p).rev() {
        let v = &a[k * n..k * n + r];
        let s = tau[k] * (y[k] + dot_with(t, &v[k + 1..r], &y[k + 1..r]));
        y[k] -= s;
        for i in k + 1..r {
            y[i] -= s * v[i];
        }
    }
}

/// `x <- x - s v` over the common length; returns `|x|^2` of the result (four partial sums).
#[inline(always)]
fn axpy_norm(x: &mut [f64], v: &[f64], s: f64) -> f64 {
    let n = x.len().min(v.len());
    let (x, v) = (&mut x[..n], &v[..n]);
    let mut acc = [0.0_f64; 4];
    let mut cx = x.chunks_exact_mut(4);
    let mut cv = v.chunks_exact(4);
    for (a, b) in (&mut cx).zip(&mut cv) {
        for k in 0..4 {
            let y = a[k] - s * b[k];
            a[k] = y;
            acc[k] += y * y;
        }
    }
    let mut t = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (a, b) in cx.into_remainder().iter_mut().zip(cv.remainder()) {
        let y = *a - s * b;
        *a = y;
        t += y * y;
    }
    t
}
