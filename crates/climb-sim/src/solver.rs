//! The contact solver: exact Coulomb friction (second-order cone, maximal dissipation) and
//! unilateral constraints on a Delassus matrix, by blocked Gauss-Seidel with an exact local solve.
//!
//! # Problem
//! Given the Delassus matrix `W = J M~^-1 J^T` (m x m, symmetric positive semi-definite) and the
//! free constraint velocity `b` (m/s, including the stabilisation bias), find impulses `lambda`
//! (N s) and constraint velocities `u = W lambda + b` such that every block satisfies its law:
//!
//! - **contact** block `i` (3 rows, components `(t1, t2, n)` in the contact frame `C`, friction
//!   coefficient `mu_i`), Coulomb's law with the exact cone
//!   `K_i = { ||lambda_t|| <= mu_i lambda_n }`:
//!   * take-off: `lambda_i = 0`, `u_n >= 0`;
//!   * stick: `lambda_i` in `K_i`, `u_i = 0`;
//!   * slide: `||lambda_t|| = mu_i lambda_n > 0`, `u_n = 0`, `lambda_t = -mu_i lambda_n u_t/||u_t||`
//!     (maximal dissipation).
//!
//!   Equivalently (De Saxce), `K_i* ∋ u_i + mu_i ||u_t|| e_n ⟂ lambda_i ∈ K_i`.
//! - **unilateral** block (1 row: a joint position limit): `0 <= lambda ⟂ u >= 0`.
//!
//! # Method
//! Blocked (non-linear) Gauss-Seidel: sweep the blocks, solving each block's law *exactly* with
//! the others frozen, until the largest velocity change `||W_ii d lambda_i||_inf` of a sweep falls
//! below [`SolverSettings::tolerance`]. The local contact problem (3x3 SPD `W_ii = A`, velocity
//! `r` of the other impulses) is solved in closed form up to one scalar root:
//! 1. `r_n >= 0`: take-off, `lambda = 0`;
//! 2. `lambda = -A^-1 r` if it lies in the cone: stick (`u_i = 0` to rounding);
//! 3. otherwise slide: with `lambda = lambda_n (mu d, 1)`, `d = (cos th, sin th)`, the condition
//!    `u_n = 0` gives `lambda_n(th) = -r_n / (A_nn + mu A_nt d)` and the remaining condition is that
//!    the tangential velocity `u_t(th)` is anti-parallel to `d`: the scalar root
//!    `d x u_t(th) = 0` with `d . u_t <= 0`, bracketed on 24 angles starting from the warm-start
//!    direction (384 if that finds no admissible bracket) and refined to `1e-14` rad by Newton's
//!    method (safeguarded by the bracket) on the quartic that the condition becomes in
//!    `tan(th / 2)` inside the bracket. If still no root is found (a numerically degenerate
//!    block) the stick impulse is projected on the cone (exact for an isotropic block).
//!
//! **Stalled solves.** Two mechanisms make plain Gauss-Seidel crawl, both met when several rim
//! points of one rigid pad touch (their rows make `W` singular):
//! - *null-space drift*: when `b` has a component in the null space of `W` (e.g. a per-point
//!   gap bias on a tilted or penetrating pad, which asks its rim points for velocities that no
//!   rigid motion gives; the simulator avoids that cause with a rigid pad bias, but the problem
//!   may come from elsewhere), every sweep adds the same increment to an internal force between the points until
//!   one reaches its cone boundary and slides, which may take 1e5 sweeps. From sweep
//!   [`SolverSettings::drift_after`] on, two successive equal increments trigger a jump along
//!   the increment to the first cone boundary (the velocities barely change and every block
//!   stays in its cone); once Anderson acceleration (below) runs, the increments compared are
//!   the sweeps' own, `G(x) - x`, and a jump restarts the acceleration;
//! - *slow linear convergence / cycling* between coupled sliding contacts: under-relaxation
//!   after [`SolverSettings::relax_after`] sweeps, and from sweep
//!   [`SolverSettings::anderson_after`] on Anderson acceleration (type II, memory 5, on the
//!   sweep map, each block projected back on its cone), restarted whenever a sweep's change
//!   more than doubles or the drift jump fires; at the sweep cap the iterate with the smallest sweep change is
//!   returned.
//!
//! Neither acts before its sweep count, so a warm-started standing robot (1-2 sweeps) pays
//! nothing; their fixed points are those of the plain iteration, so a converged result is
//! exact as before.
//!
//! The solution is exact when the iteration has converged; [`ContactSolver::coulomb_residual`]
//! measures the distance to the exact law (the natural-map residual in m/s), and the tests
//! compare the result with clarabel solving the equivalent SOCP fixed point (Acary et al. 2011:
//! the Coulomb solution minimises `1/2 l^T W l + (b + s)^T l` over the cones with
//! `s_i = mu_i ||u_t,i|| e_n`).
//!
//! Gauss-Seidel is chosen over an interior-point method because it warm-starts perfectly (a
//! standing robot re-converges in a few sweeps), never allocates, and its local solve is exact,
//! so a sticking contact has exactly zero velocity (no regularisation, no soft contact).

use nalgebra::{Matrix3, Vector3};

/// Settings of [`ContactSolver::solve`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverSettings {
    /// Maximum Gauss-Seidel sweeps (default 500).
    pub max_iterations: usize,
    /// Convergence threshold on the largest per-block velocity change of a sweep, m/s
    /// (default `1e-7`: 0.1 um per 1 ms step, far below the 5 mm/s slip threshold; in the
    /// climbing loop it takes 16 sweeps a step on average where 1e-10 took 27).
    pub tolerance: f64,
    /// Sweeps after which block updates are under-relaxed (default 30): breaks the cycling of
    /// Gauss-Seidel between strongly coupled sliding contacts (several rim points of one pad).
    pub relax_after: usize,
    /// Relaxation factor in `(0, 1]` used after `relax_after` sweeps (default 0.5).
    pub relaxation: f64,
    /// Sweeps after which null-space drift is detected and extrapolated (default 5; 0 disables
    /// it): see the module documentation.
    pub drift_after: usize,
    /// Sweeps after which the Gauss-Seidel map is Anderson-accelerated (default 6; 0 disables
    /// it): see the module documentation. In the climbing loop (`loop_split`, 1.5 s) 6 takes
    /// 8.9 sweeps a step on average where 40 took 13.1 (4: 8.5, 10: 10.0; the instruction
    /// count is lowest at 4-6).
    pub anderson_after: usize,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            max_iterations: 500,
            tolerance: 1e-7,
            relax_after: 30,
            relaxation: 0.5,
            drift_after: 5,
            anderson_after: 6,
        }
    }
}

/// Outcome of a solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SolveStatus {
    /// No constraint rows.
    Empty,
    /// Converged after `iterations` sweeps.
    Converged {
        /// Sweeps performed.
        iterations: usize,
    },
    /// Stopped at the sweep cap; `change` is the last sweep's largest velocity change, m/s.
    MaxIterations {
        /// Sweeps performed.
        iterations: usize,
        /// Largest velocity change of the last sweep, m/s.
        change: f64,
    },
}

/// Kind of a block of rows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BlockKind {
    /// A frictional contact: 3 rows `(t1, t2, n)` with friction coefficient `mu >= 0`.
    Contact {
        /// Friction coefficient.
        mu: f64,
    },
    /// A unilateral constraint: 1 row, `0 <= lambda ⟂ u >= 0`.
    Unilateral,
}

impl BlockKind {
    /// Number of rows of the block.
    #[must_use]
    pub fn rows(&self) -> usize {
        match self {
            Self::Contact { .. } => 3,
            Self::Unilateral => 1,
        }
    }
}

/// A block of rows `start .. start + kind.rows()`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Block {
    /// First row.
    pub start: usize,
    /// Kind of block.
    pub kind: BlockKind,
}

/// Preallocated workspace and solver for one constraint problem per step.
///
/// Use: [`clear`](Self::clear), [`push`](Self::push) the blocks, fill
/// [`w_mut`](Self::w_mut) (row-major `m x m`), [`b_mut`](Self::b_mut) and optionally a warm
/// start in [`lambda_mut`](Self::lambda_mut), then [`solve`](Self::solve). Nothing allocates
/// after [`ContactSolver::with_capacity`].
#[derive(Debug, Clone)]
pub struct ContactSolver {
    capacity: usize,
    m: usize,
    blocks: Vec<Block>,
    w: Vec<f64>,
    b: Vec<f64>,
    lambda: Vec<f64>,
    u: Vec<f64>,
    /// Per block: its diagonal block `W_ii` (contact blocks) and the inverse of it.
    diag: Vec<Matrix3<f64>>,
    inv: Vec<Matrix3<f64>>,
    prev: Vec<f64>,
    delta: Vec<f64>,
    aa: Anderson,
}

/// Number of past iterates of the Anderson acceleration.
const AA_MEMORY: usize = 5;

/// Preallocated state of the Anderson acceleration (type II) of the Gauss-Seidel map.
#[derive(Debug, Clone)]
struct Anderson {
    /// Iterate before the current sweep.
    x: Vec<f64>,
    /// Previous residual `f = G(x) - x` and map value `G(x)`.
    f_prev: Vec<f64>,
    g_prev: Vec<f64>,
    /// Ring buffers of `AA_MEMORY` differences of `f` and of `G`, column-major `capacity` each.
    df: Vec<f64>,
    dg: Vec<f64>,
    /// Valid columns, next column to write, whether `f_prev` is valid.
    len: usize,
    next: usize,
    started: bool,
    /// Iterate with the smallest sweep change since acceleration started, and that change.
    best: Vec<f64>,
    best_change: f64,
    last_change: f64,
}

impl Anderson {
    fn with_capacity(capacity: usize) -> Self {
        Self {
            x: vec![0.0; capacity],
            f_prev: vec![0.0; capacity],
            g_prev: vec![0.0; capacity],
            df: vec![0.0; capacity * AA_MEMORY],
            dg: vec![0.0; capacity * AA_MEMORY],
            len: 0,
            next: 0,
            started: false,
            best: vec![0.0; capacity],
            best_change: f64::INFINITY,
            last_change: f64::INFINITY,
        }
    }
}

impl ContactSolver {
    /// A solver for at most `capacity` rows.
    #[must_use]
    pub fn with_capacity(capacity: usize) -> Self {
        Self {
            capacity,
            m: 0,
            blocks: Vec::with_capacity(capacity),
            w: vec![0.0; capacity * capacity],
            b: vec![0.0; capacity],
            lambda: vec![0.0; capacity],
            u: vec![0.0; capacity],
            diag: vec![Matrix3::zeros(); capacity],
            inv: vec![Matrix3::zeros(); capacity],
            prev: vec![0.0; capacity],
            delta: vec![0.0; capacity],
            aa: Anderson::with_capacity(capacity),
        }
    }

    /// Removes all blocks.
    pub fn clear(&mut self) {
        self.m = 0;
        self.blocks.clear();
    }

    /// Appends a block and returns its first row, or `None` if the capacity would be exceeded.
    /// Its warm start is zero.
    pub fn push(&mut self, kind: BlockKind) -> Option<usize> {
        let start = self.m;
        if start + kind.rows() > self.capacity {
            return None;
        }
        self.blocks.push(Block { start, kind });
        self.m += kind.rows();
        for k in start..self.m {
            self.lambda[k] = 0.0;
        }
        Some(start)
    }

    /// Number of rows `m`.
    #[must_use]
    pub fn rows(&self) -> usize {
        self.m
    }

    /// The blocks in row order.
    #[must_use]
    pub fn blocks(&self) -> &[Block] {
        &self.blocks
    }

    /// Delassus matrix `W`, row-major `m x m` (1/kg, m/(N s) for contact rows).
    pub fn w_mut(&mut self) -> &mut [f64] {
        let m = self.m;
        &mut self.w[..m * m]
    }

    /// Delassus matrix `W`, row-major `m x m`.
    #[must_use]
    pub fn w(&self) -> &[f64] {
        &self.w[..self.m * self.m]
    }

    /// Free constraint velocity `b` (m/s or rad/s), length `m`.
    pub fn b_mut(&mut self) -> &mut [f64] {
        &mut self.b[..self.m]
    }

    /// Free constraint velocity `b`.
    #[must_use]
    pub fn b(&self) -> &[f64] {
        &self.b[..self.m]
    }

    /// Impulses `lambda` (N s or N m s): the warm start before, the solution after a solve.
    pub fn lambda_mut(&mut self) -> &mut [f64] {
        &mut self.lambda[..self.m]
    }

    /// Impulses `lambda` (N s or N m s) of the last solve.
    #[must_use]
    pub fn lambda(&self) -> &[f64] {
        &self.lambda[..self.m]
    }

    /// Constraint velocities `u = W lambda + b` of the current `lambda` (after a solve: of its
    /// solution), m/s. Computed on demand (`m^2` products), since the simulator step does not
    /// need them.
    pub fn velocity(&mut self) -> &[f64] {
        for k in 0..self.m {
            self.u[k] = self.row_dot(k);
        }
        &self.u[..self.m]
    }

    fn block3(&self, s: usize) -> Matrix3<f64> {
        let m = self.m;
        let w = &self.w;
        Matrix3::new(
            w[s * m + s],
            w[s * m + s + 1],
            w[s * m + s + 2],
            w[(s + 1) * m + s],
            w[(s + 1) * m + s + 1],
            w[(s + 1) * m + s + 2],
            w[(s + 2) * m + s],
            w[(s + 2) * m + s + 1],
            w[(s + 2) * m + s + 2],
        )
    }

    #[inline]
    fn row_dot(&self, row: usize) -> f64 {
        let m = self.m;
        let wr = &self.w[row * m..row * m + m];
        let l = &self.lambda[..m];
        self.b[row] + dot(wr, l)
    }

    /// `b + W lambda` on the three rows `s..s + 3`, in one pass over `lambda`: each `lambda`
    /// pair is loaded once for the three rows, each row accumulating two lanes (even and odd
    /// columns, summed at the end, then the odd tail). Equal to three [`Self::row_dot`] calls up
    /// to rounding.
    #[inline]
    fn row_dot3(&self, s: usize) -> Vector3<f64> {
        let [w0, w1, w2] = self.rows3(s);
        let l = &self.lambda[..self.m];
        let n2 = self.m - self.m % 2;
        let mut acc = [[0.0; 2]; 3];
        for (((x0, x1), x2), y) in w0[..n2]
            .chunks_exact(2)
            .zip(w1[..n2].chunks_exact(2))
            .zip(w2[..n2].chunks_exact(2))
            .zip(l[..n2].chunks_exact(2))
        {
            for (a, x) in acc.iter_mut().zip([x0, x1, x2]) {
                a[0] += x[0] * y[0];
                a[1] += x[1] * y[1];
            }
        }
        // Opaque to the vectoriser: otherwise it pairs the rows' sums (for the vector below)
        // and then the rows' lanes, with shuffles in the loop.
        self.finish3(s, std::hint::black_box(acc))
    }

    /// Rows `s..s + 3` of `W`.
    #[inline(always)]
    fn rows3(&self, s: usize) -> [&[f64]; 3] {
        let m = self.m;
        [
            &self.w[s * m..(s + 1) * m],
            &self.w[(s + 1) * m..(s + 2) * m],
            &self.w[(s + 2) * m..(s + 3) * m],
        ]
    }

    /// `b + W lambda` on rows `s..s + 3` from each row's two lane sums over the even part of
    /// the columns (`acc`): the lanes summed, then the odd tail column.
    #[inline(always)]
    fn finish3(&self, s: usize, acc: [[f64; 2]; 3]) -> Vector3<f64> {
        let m = self.m;
        let l = &self.lambda[..m];
        let n2 = m - m % 2;
        let mut out = [0.0; 3];
        for (o, (a, w)) in out.iter_mut().zip(acc.iter().zip(self.rows3(s))) {
            let mut v = a[0] + a[1];
            if n2 < m {
                v += w[n2] * l[n2];
            }
            *o = v;
        }
        Vector3::new(
            self.b[s] + out[0],
            self.b[s + 1] + out[1],
            self.b[s + 2] + out[2],
        )
    }

    /// `b + W lambda` on rows `s..s + 3` as [`Self::row_dot3`], bitwise, with AVX2 where
    /// `token` has it (the caller then runs inside `V3::vectorize`): rows 0 and 1 share one
    /// 4-lane vector (their even and odd lanes side by side, each lane the same sequence of
    /// multiplies and adds), row 2 keeps its 2-lane one.
    #[inline(always)]
    fn row_dot3_with(&self, s: usize, token: Token) -> Vector3<f64> {
        #[cfg(target_arch = "x86_64")]
        if let Some(simd) = token {
            use pulp::{Simd, f64x4};
            let [w0, w1, w2] = self.rows3(s);
            let l = &self.lambda[..self.m];
            let n2 = self.m - self.m % 2;
            let mut a01 = simd.splat_f64s(0.0);
            let mut a2 = [0.0; 2];
            for (((x0, x1), x2), y) in w0[..n2]
                .chunks_exact(2)
                .zip(w1[..n2].chunks_exact(2))
                .zip(w2[..n2].chunks_exact(2))
                .zip(l[..n2].chunks_exact(2))
            {
                let w = f64x4(x0[0], x0[1], x1[0], x1[1]);
                let ly = f64x4(y[0], y[1], y[0], y[1]);
                a01 = simd.add_f64s(a01, simd.mul_f64s(w, ly));
                a2[0] += x2[0] * y[0];
                a2[1] += x2[1] * y[1];
            }
            return self.finish3(s, [[a01.0, a01.1], [a01.2, a01.3], a2]);
        }
        let _ = token;
        self.row_dot3(s)
    }

    /// Solves the problem (see the module documentation), starting from the current `lambda`.
    ///
    /// The sweeps' products run with AVX2 where the CPU has it (detected at run time; the
    /// same arithmetic, fewer instructions).
    pub fn solve(&mut self, settings: &SolverSettings) -> SolveStatus {
        #[cfg(target_arch = "x86_64")]
        if let Some(simd) = pulp::x86::V3::try_new() {
            return simd.vectorize(Solve {
                solver: self,
                settings,
                token: Some(simd),
            });
        }
        self.solve_now(settings, Token::default())
    }

    /// [`Self::solve`]'s body.
    #[inline(always)]
    fn solve_now(&mut self, settings: &SolverSettings, token: Token) -> SolveStatus {
        let m = self.m;
        if m == 0 {
            return SolveStatus::Empty;
        }
        // Local blocks and their inverses.
        for bi in 0..self.blocks.len() {
            let Block { start, kind } = self.blocks[bi];
            if let BlockKind::Contact { .. } = kind {
                let a = self.block3(start);
                self.diag[bi] = a;
                let scale = a.trace().abs().max(1e-300);
                let inv = a.try_inverse().unwrap_or_else(|| {
                    (a + Matrix3::identity() * (1e-12 * scale))
                        .pseudo_inverse(0.0)
                        .unwrap_or_else(|_| Matrix3::zeros())
                });
                self.inv[bi] = inv;
            }
        }
        let mut status = SolveStatus::MaxIterations {
            iterations: settings.max_iterations,
            change: f64::INFINITY,
        };
        let mut steady = 0usize;
        if settings.drift_after > 0 {
            self.prev[..m].copy_from_slice(&self.lambda[..m]);
            self.delta[..m].fill(0.0);
        }
        self.aa.len = 0;
        self.aa.next = 0;
        self.aa.started = false;
        self.aa.best_change = f64::INFINITY;
        self.aa.last_change = f64::INFINITY;
        for it in 1..=settings.max_iterations {
            let use_aa = settings.anderson_after > 0 && it >= settings.anderson_after;
            if use_aa {
                self.aa.x[..m].copy_from_slice(&self.lambda[..m]);
            }
            let mut change: f64 = 0.0;
            let nb = self.blocks.len();
            for bi in 0..nb {
                let Block { start: s, kind } = self.blocks[bi];
                match kind {
                    BlockKind::Contact { mu } => {
                        let a = self.diag[bi];
                        let li =
                            Vector3::new(self.lambda[s], self.lambda[s + 1], self.lambda[s + 2]);
                        let ui = self.row_dot3_with(s, token);
                        let r = ui - a * li;
                        let exact = solve_local(&a, &self.inv[bi], &r, mu, &li);
                        // Under-relaxed after `relax_after` sweeps (the cone is convex, so the
                        // blend stays admissible; the fixed point is unchanged).
                        let ln = if it > settings.relax_after {
                            li + (exact - li) * settings.relaxation
                        } else {
                            exact
                        };
                        let dv = a * (ln - li);
                        change = change.max(dv.amax());
                        self.lambda[s] = ln.x;
                        self.lambda[s + 1] = ln.y;
                        self.lambda[s + 2] = ln.z;
                    }
                    BlockKind::Unilateral => {
                        let a = self.w[s * m + s];
                        let li = self.lambda[s];
                        let r = self.row_dot(s) - a * li;
                        let exact = if a > 0.0 { (-r / a).max(0.0) } else { 0.0 };
                        let ln = if it > settings.relax_after {
                            li + (exact - li) * settings.relaxation
                        } else {
                            exact
                        };
                        change = change.max((a * (ln - li)).abs());
                        self.lambda[s] = ln;
                    }
                }
            }
            if !change.is_finite() {
                status = SolveStatus::MaxIterations {
                    iterations: it,
                    change,
                };
                break;
            }
            if change <= settings.tolerance {
                status = SolveStatus::Converged { iterations: it };
                break;
            }
            let mut jumped = false;
            if settings.drift_after > 0 && it >= settings.drift_after {
                if use_aa {
                    // The drift shows in the sweep's own increment `G(x) - x`, not in the change
                    // since the last sweep (which includes the Anderson step).
                    self.prev[..m].copy_from_slice(&self.aa.x[..m]);
                }
                (steady, jumped) = self.drift_step(steady, token);
            }
            if use_aa && jumped {
                // The iterate jumped along the drift: the stored differences no longer apply.
                self.aa.len = 0;
                self.aa.next = 0;
                self.aa.started = false;
            } else if use_aa {
                if change < self.aa.best_change {
                    self.aa.best_change = change;
                    self.aa.best[..m].copy_from_slice(&self.lambda[..m]);
                }
                if change > 2.0 * self.aa.last_change {
                    // The extrapolation made things worse: restart from plain sweeps.
                    self.aa.len = 0;
                    self.aa.next = 0;
                    self.aa.started = false;
                } else {
                    self.anderson_step(token);
                }
                self.aa.last_change = change;
            }
            status = SolveStatus::MaxIterations {
                iterations: it,
                change,
            };
        }
        if let SolveStatus::MaxIterations { change, .. } = status {
            if self.aa.best_change < change {
                self.lambda[..m].copy_from_slice(&self.aa.best[..m]);
                status = SolveStatus::MaxIterations {
                    iterations: settings.max_iterations,
                    change: self.aa.best_change,
                };
            }
        }
        status
    }

    /// Null-space drift extrapolation, called after a sweep that did not converge; `steady` is
    /// the number of consecutive sweeps with the same impulse increment so far (the increment
    /// since `self.prev`), the return value its new value and whether the impulses jumped.
    ///
    /// When `W` is singular (rim points of one rigid pad) and `b` has a component in its null
    /// space (the gap bias of a tilted pad asks for velocities no rigid motion has), Gauss-Seidel
    /// drifts: every sweep adds the same increment `delta` (an internal force between rim points,
    /// `W delta ~ 0`) until a contact reaches its cone boundary and slides, which can take 1e5
    /// sweeps. Once two successive increments agree to 1e-3 relative, the impulses jump along
    /// `delta` to the first cone boundary (or to 1e4 increments if no cone bounds the drift):
    /// the velocities `u` barely change, every block stays in its cone, and the iteration
    /// resumes from the state it was crawling towards.
    ///
    /// With AVX2 in `token` its loops run compiled for it (the same arithmetic).
    #[inline(never)]
    fn drift_step(&mut self, steady: usize, token: Token) -> (usize, bool) {
        #[cfg(target_arch = "x86_64")]
        if let Some(simd) = token {
            return simd.vectorize(DriftStep(self, steady));
        }
        let _ = token;
        self.drift_now(steady)
    }

    /// [`Self::drift_step`]'s body.
    #[inline(always)]
    fn drift_now(&mut self, steady: usize) -> (usize, bool) {
        let m = self.m;
        let mut dmax: f64 = 0.0;
        let mut diff: f64 = 0.0;
        // `if x > acc` is `acc.max(x)` for a finite `acc` (both ignore a NaN `x`), without its
        // NaN-propagating code.
        for ((&l, p), dl) in self.lambda[..m]
            .iter()
            .zip(&mut self.prev[..m])
            .zip(&mut self.delta[..m])
        {
            let d = l - *p;
            let e = (d - *dl).abs();
            if e > diff {
                diff = e;
            }
            if d.abs() > dmax {
                dmax = d.abs();
            }
            *dl = d;
            *p = l;
        }
        if dmax == 0.0 || diff > 1e-3 * dmax {
            return (0, false);
        }
        if steady < 1 {
            return (steady + 1, false);
        }
        // Largest step t in [0, T] keeping every block admissible (bisection per block on the
        // interval {t : lambda + t delta in K}, which contains 0).
        const T: f64 = 1e4;
        let mut t_max = T;
        for blk in &self.blocks {
            let s = blk.start;
            let n = blk.kind.rows();
            if self.delta[s..s + n].iter().all(|d| d.abs() <= 1e-12 * dmax) {
                // Not drifting: the jump leaves this block where it is.
                continue;
            }
            let inside = |t: f64| -> bool {
                match blk.kind {
                    BlockKind::Contact { mu } => {
                        let x = self.lambda[s] + t * self.delta[s];
                        let y = self.lambda[s + 1] + t * self.delta[s + 1];
                        let z = self.lambda[s + 2] + t * self.delta[s + 2];
                        // Relative slack: a sliding block is on the boundary up to rounding.
                        (x * x + y * y).sqrt() <= mu * z * (1.0 + 1e-12)
                    }
                    BlockKind::Unilateral => self.lambda[s] + t * self.delta[s] >= 0.0,
                }
            };
            if inside(t_max) {
                continue;
            }
            if !inside(0.0) {
                // Already on the boundary (sliding): the drift leaves it at once.
                if blk.kind != BlockKind::Unilateral || self.delta[s] < 0.0 {
                    t_max = 0.0;
                    break;
                }
            }
            let (mut lo, mut hi) = (0.0, t_max);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if inside(mid) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            t_max = lo;
        }
        if t_max <= 1.0 {
            return (0, false);
        }
        for blk in &self.blocks {
            let s = blk.start;
            match blk.kind {
                BlockKind::Contact { mu } => {
                    let x = Vector3::new(
                        self.lambda[s] + t_max * self.delta[s],
                        self.lambda[s + 1] + t_max * self.delta[s + 1],
                        self.lambda[s + 2] + t_max * self.delta[s + 2],
                    );
                    let p = project_cone(&x, mu);
                    self.lambda[s] = p.x;
                    self.lambda[s + 1] = p.y;
                    self.lambda[s + 2] = p.z;
                }
                BlockKind::Unilateral => {
                    self.lambda[s] = (self.lambda[s] + t_max * self.delta[s]).max(0.0);
                }
            }
        }
        for k in 0..m {
            self.prev[k] = self.lambda[k];
            self.delta[k] = 0.0;
        }
        (0, true)
    }

    /// One Anderson (type II) step after a sweep: `self.lambda` holds `g = G(x)`, `aa.x` holds
    /// `x`. Replaces `lambda` by `g - dG gamma` with `gamma` the least-squares fit of the
    /// residual `f = g - x` by the stored residual differences `dF`, then projects every block on
    /// its cone (so the iterate stays admissible).
    ///
    /// With AVX2 in `token` its loops run compiled for it (the same arithmetic).
    #[inline(never)]
    fn anderson_step(&mut self, token: Token) {
        #[cfg(target_arch = "x86_64")]
        if let Some(simd) = token {
            simd.vectorize(AndersonStep(self));
            return;
        }
        let _ = token;
        self.anderson_now();
    }

    /// [`Self::anderson_step`]'s body.
    #[inline(always)]
    fn anderson_now(&mut self) {
        let m = self.m;
        let cap = self.capacity;
        let aa = &mut self.aa;
        let mut fnorm2 = 0.0;
        if aa.started {
            let c = aa.next;
            let df = &mut aa.df[c * cap..c * cap + m];
            let dg = &mut aa.dg[c * cap..c * cap + m];
            for ((((&l, &x), (&fp, &gp)), df), dg) in self.lambda[..m]
                .iter()
                .zip(&aa.x[..m])
                .zip(aa.f_prev[..m].iter().zip(&aa.g_prev[..m]))
                .zip(df)
                .zip(dg)
            {
                let f = l - x;
                fnorm2 += f * f;
                *df = f - fp;
                *dg = l - gp;
            }
            aa.next = (c + 1) % AA_MEMORY;
            aa.len = (aa.len + 1).min(AA_MEMORY);
        }
        for (((&l, &x), fp), gp) in self.lambda[..m]
            .iter()
            .zip(&aa.x[..m])
            .zip(&mut aa.f_prev[..m])
            .zip(&mut aa.g_prev[..m])
        {
            *fp = l - x;
            *gp = l;
        }
        aa.started = true;
        let n = aa.len;
        if n == 0 || fnorm2 == 0.0 {
            return;
        }
        let mut h = nalgebra::SMatrix::<f64, AA_MEMORY, AA_MEMORY>::identity();
        let mut rhs = nalgebra::SVector::<f64, AA_MEMORY>::zeros();
        let mut scale: f64 = 0.0;
        for i in 0..n {
            let di = &aa.df[i * cap..i * cap + m];
            for j in 0..=i {
                let dj = &aa.df[j * cap..j * cap + m];
                let v = dot(di, dj);
                h[(i, j)] = v;
                h[(j, i)] = v;
            }
            scale = scale.max(h[(i, i)]);
            rhs[i] = dot(di, &aa.f_prev[..m]);
        }
        if scale <= 0.0 {
            return;
        }
        for i in 0..n {
            h[(i, i)] += 1e-10 * scale;
        }
        let Some(ch) = h.cholesky() else {
            return;
        };
        let gamma = ch.solve(&rhs);
        if !gamma.iter().all(|g| g.is_finite()) {
            return;
        }
        let dg: [&[f64]; AA_MEMORY] = std::array::from_fn(|i| &aa.dg[i * cap..i * cap + m]);
        for (k, l) in self.lambda[..m].iter_mut().enumerate() {
            let mut corr = 0.0;
            for (d, g) in dg[..n].iter().zip(gamma.iter()) {
                corr += d[k] * g;
            }
            *l -= corr;
        }
        for blk in &self.blocks {
            let s = blk.start;
            match blk.kind {
                BlockKind::Contact { mu } => {
                    let x = Vector3::new(self.lambda[s], self.lambda[s + 1], self.lambda[s + 2]);
                    let p = project_cone(&x, mu);
                    self.lambda[s] = p.x;
                    self.lambda[s + 1] = p.y;
                    self.lambda[s + 2] = p.z;
                }
                BlockKind::Unilateral => self.lambda[s] = self.lambda[s].max(0.0),
            }
        }
    }

    /// Distance of the current `(lambda, u)` to the exact law, m/s: the largest natural-map
    /// residual `||A_i (lambda_i - P_K(lambda_i - A_i^-1-scaled (u_i + mu ||u_t|| e_n)))||` over the
    /// blocks, with the scaling `rho_i = 3 / tr(A_i)`. Zero exactly at a solution.
    #[must_use]
    pub fn coulomb_residual(&self) -> f64 {
        let mut worst: f64 = 0.0;
        for blk in &self.blocks {
            let s = blk.start;
            match blk.kind {
                BlockKind::Contact { mu } => {
                    let a = self.block3(s);
                    let rho = 3.0 / a.trace().max(1e-300);
                    let l = Vector3::new(self.lambda[s], self.lambda[s + 1], self.lambda[s + 2]);
                    let u = Vector3::new(self.row_dot(s), self.row_dot(s + 1), self.row_dot(s + 2));
                    let ut = (u.x * u.x + u.y * u.y).sqrt();
                    let us = Vector3::new(u.x, u.y, u.z + mu * ut);
                    let p = project_cone(&(l - us * rho), mu);
                    worst = worst.max((l - p).norm() / rho);
                }
                BlockKind::Unilateral => {
                    let a = self.w[s * self.m + s].max(1e-300);
                    let rho = 1.0 / a;
                    let l = self.lambda[s];
                    let p = (l - rho * self.row_dot(s)).max(0.0);
                    worst = worst.max((l - p).abs() / rho);
                }
            }
        }
        worst
    }
}

/// Euclidean projection on the cone `{ ||x_t|| <= mu x_n }`, components `(t1, t2, n)`.
#[must_use]
pub fn project_cone(x: &Vector3<f64>, mu: f64) -> Vector3<f64> {
    let t = (x.x * x.x + x.y * x.y).sqrt();
    if t <= mu * x.z {
        return *x;
    }
    if mu * t <= -x.z {
        return Vector3::zeros();
    }
    let n = (mu * t + x.z) / (mu * mu + 1.0);
    if t > 0.0 {
        let k = mu * n / t;
        Vector3::new(x.x * k, x.y * k, n)
    } else {
        Vector3::new(0.0, 0.0, n.max(0.0))
    }
}

/// `cos(pi/12)` and `sin(pi/12)`: the rotation between neighbouring angles of the first
/// 24-angle bracketing of [`solve_local`] (checked against `sin_cos` in the tests).
const ROT_24: (f64, f64) = (0.965_925_826_289_068_3, 0.258_819_045_102_520_74);

/// The product of two quadratics (coefficients of `1, u, u^2`): a quartic.
#[inline(always)]
fn quad_product(a: [f64; 3], b: [f64; 3]) -> [f64; 5] {
    [
        a[0] * b[0],
        a[0] * b[1] + a[1] * b[0],
        a[0] * b[2] + a[1] * b[1] + a[2] * b[0],
        a[1] * b[2] + a[2] * b[1],
        a[2] * b[2],
    ]
}

/// A quadratic's value at `u` (Horner).
#[inline(always)]
fn quadratic_at(c: [f64; 3], u: f64) -> f64 {
    (c[2] * u + c[1]) * u + c[0]
}

/// The sliding condition of one contact on the directions of an angular interval from the unit
/// direction `lo`, in the half-angle parametrisation `p(u) = (1 - u^2) lo + 2 u lo_perp`
/// (`|p| = 1 + u^2`, `u = tan(angle from lo / 2)`): with `lambda = lambda_n (mu d, 1)`,
/// `d = p / |p|`, `u_n = 0` gives `lambda_n = -r_n |p| / D` with `D = A_nn |p| + mu A_nt p`
/// (`|p|` times `lambda_n`'s denominator, positive where the direction is admissible), and
/// `u_t = -r_n N_t / D + r_t` with `N_t = mu A_tt p + A_tn |p|`; the sliding condition
/// `g = d x u_t` (zero at a root; see the module documentation) scaled by `D |p| > 0` is the
/// quartic `-r_n (p x N_t) + D (p x r_t)`. `D` and `N_t` are quadratics in `u`.
///
/// Algebraic and without square roots or divisions until the root: the sliding solves were
/// latency-bound on the chain of a square root and two divisions that an evaluation of `g` at
/// a direction is.
struct SlideQuartic {
    lo: (f64, f64),
    perp: (f64, f64),
    /// The scaled condition's coefficients (of `1, u, ..., u^4`).
    g: [f64; 5],
    /// `D`'s coefficients.
    den: [f64; 3],
    /// `N_t`'s coefficients.
    n0: [f64; 3],
    n1: [f64; 3],
}

impl SlideQuartic {
    #[inline(always)]
    fn new(a: &Matrix3<f64>, r: &Vector3<f64>, mu: f64, lo: (f64, f64)) -> Self {
        let perp = (-lo.1, lo.0);
        // `mu` times a linear function `f` of `p`, plus `c |p|`.
        let quadratic = |f0: f64, f1: f64, c: f64| {
            let (l, q) = (
                mu * (f0 * lo.0 + f1 * lo.1),
                mu * (f0 * perp.0 + f1 * perp.1),
            );
            [l + c, 2.0 * q, c - l]
        };
        let n0 = quadratic(a[(0, 0)], a[(0, 1)], a[(0, 2)]);
        let n1 = quadratic(a[(1, 0)], a[(1, 1)], a[(1, 2)]);
        let den = quadratic(a[(2, 0)], a[(2, 1)], a[(2, 2)]);
        let px = [lo.0, 2.0 * perp.0, -lo.0];
        let py = [lo.1, 2.0 * perp.1, -lo.1];
        let (e0, e1) = (lo.0 * r.y - lo.1 * r.x, perp.0 * r.y - perp.1 * r.x);
        let pn = quad_product(px, n1);
        let qn = quad_product(py, n0);
        let de = quad_product(den, [e0, 2.0 * e1, -e0]);
        let g = std::array::from_fn(|k| -r.z * (pn[k] - qn[k]) + de[k]);
        Self {
            lo,
            perp,
            g,
            den,
            n0,
            n1,
        }
    }

    /// The scaled condition and its derivative at `u` (Horner).
    #[inline(always)]
    fn at(&self, u: f64) -> (f64, f64) {
        let c = &self.g;
        let (mut v, mut dv) = (c[4], 0.0);
        for &ck in c[..4].iter().rev() {
            dv = dv * u + v;
            v = v * u + ck;
        }
        (v, dv)
    }

    /// The root in `[0, u_hi]` of a sign change of the condition between the ends (values
    /// `g0`, `g1`), to `tol` in `u`: Newton's method from the chord's root, safeguarded by the
    /// bracket (bisection when a step leaves it).
    #[inline(always)]
    fn root(&self, u_hi: f64, g0: f64, g1: f64, tol: f64) -> f64 {
        let (mut xa, mut ga, mut xb) = (0.0, g0, u_hi);
        let mut x = if g1 != g0 {
            (xa * g1 - xb * g0) / (g1 - g0)
        } else {
            0.5 * (xa + xb)
        };
        for _ in 0..100 {
            let (gx, dgx) = self.at(x);
            if gx == 0.0 {
                break;
            }
            if (gx < 0.0) == (ga < 0.0) {
                (xa, ga) = (x, gx);
            } else {
                xb = x;
            }
            let mut next = x - gx / dgx;
            if !(next > xa.min(xb) && next < xa.max(xb)) {
                next = 0.5 * (xa + xb);
            }
            let step = (next - x).abs();
            x = next;
            if step < tol || (xb - xa).abs() < tol {
                break;
            }
        }
        x
    }

    /// The impulse `lambda_n (mu d, 1)` at `u` if the contact slides there (`D > 0`,
    /// `lambda_n >= 0` and `d . u_t <= 0`: against `d`).
    #[inline(always)]
    fn impulse(&self, r: &Vector3<f64>, mu: f64, u: f64) -> Option<Vector3<f64>> {
        let (cu, su) = (1.0 - u * u, 2.0 * u);
        let (px, py) = (
            cu * self.lo.0 + su * self.perp.0,
            cu * self.lo.1 + su * self.perp.1,
        );
        let den = quadratic_at(self.den, u);
        if den <= 0.0 {
            return None;
        }
        let norm = (px * px + py * py).sqrt();
        let k = -r.z / den;
        let ln = k * norm;
        let (ut0, ut1) = (
            k * quadratic_at(self.n0, u) + r.x,
            k * quadratic_at(self.n1, u) + r.y,
        );
        let (c, s) = (px / norm, py / norm);
        (c * ut0 + s * ut1 <= 0.0 && ln >= 0.0).then(|| Vector3::new(mu * ln * c, mu * ln * s, ln))
    }
}

/// Exact solution of one contact's Coulomb law (see the module documentation): `a` is the
/// 3x3 SPD block `W_ii`, `inv` its inverse, `r` the velocity due to everything but this contact,
/// `warm` the previous impulse (sets the search start of the sliding direction).
///
/// The sliding direction is searched without trigonometry: the intervals are bounded by the
/// warm start's direction rotated by multiples of `2 pi / n` (a fixed rotation applied
/// repeatedly), the condition on each is a quartic in the half-angle from its first end
/// (`SlideQuartic`), and a root is refined on it. Take-off and stick are inlined into the
/// caller's sweep, the sliding search is a call.
#[must_use]
#[inline]
pub fn solve_local(
    a: &Matrix3<f64>,
    inv: &Matrix3<f64>,
    r: &Vector3<f64>,
    mu: f64,
    warm: &Vector3<f64>,
) -> Vector3<f64> {
    if r.z >= 0.0 {
        return Vector3::zeros();
    }
    if mu == 0.0 {
        let ln = if a[(2, 2)] > 0.0 {
            -r.z / a[(2, 2)]
        } else {
            0.0
        };
        return Vector3::new(0.0, 0.0, ln);
    }
    let stick = -(inv * r);
    if stick.z > 0.0 && (stick.x * stick.x + stick.y * stick.y).sqrt() <= mu * stick.z {
        return stick;
    }
    solve_sliding(a, r, mu, warm, &stick)
}

/// The sliding case of [`solve_local`] (`r_n < 0`, `mu > 0`, the stick impulse `stick` outside
/// the cone).
#[inline(never)]
fn solve_sliding(
    a: &Matrix3<f64>,
    r: &Vector3<f64>,
    mu: f64,
    warm: &Vector3<f64>,
    stick: &Vector3<f64>,
) -> Vector3<f64> {
    // Sliding: scalar root in the direction. Start from the warm start's direction, else the
    // one opposing the stick candidate's tangential velocity ~ the stick impulse.
    let d0 = if warm.x * warm.x + warm.y * warm.y > 0.0 {
        (warm.x, warm.y)
    } else if stick.x * stick.x + stick.y * stick.y > 0.0 {
        (stick.x, stick.y)
    } else {
        (1.0, 0.0)
    };
    let n0 = (d0.0 * d0.0 + d0.1 * d0.1).sqrt();
    let d0 = (d0.0 / n0, d0.1 / n0);
    // 24 intervals first; if no valid bracket is found (a root next to an angle where
    // lambda_n is not admissible, or two roots in one interval), 384.
    for n in [24usize, 384] {
        let (ch, sh) = if n == 24 {
            ROT_24
        } else {
            let (s, c) = (std::f64::consts::TAU / n as f64).sin_cos();
            (c, s)
        };
        // The interval's end: tan(h / 2) = sin h / (1 + cos h).
        let u_hi = sh / (1.0 + ch);
        // Visit intervals in order of distance from d0: [d0, d0 + h], [d0 - h, d0], ...; the
        // frontier directions of both sides.
        let (mut pos, mut neg) = (d0, d0);
        for k in 0..n {
            let lo = if k % 2 == 0 {
                let lo = pos;
                pos = (lo.0 * ch - lo.1 * sh, lo.1 * ch + lo.0 * sh);
                lo
            } else {
                neg = (neg.0 * ch + neg.1 * sh, neg.1 * ch - neg.0 * sh);
                neg
            };
            let f = SlideQuartic::new(a, r, mu, lo);
            // Both ends admissible, and a sign change between them.
            if !(f.den[0] > 0.0 && quadratic_at(f.den, u_hi) > 0.0) {
                continue;
            }
            let (g0, g1) = (f.g[0], f.at(u_hi).0);
            if g0 * g1 > 0.0 {
                continue;
            }
            // 1e-14 rad (`u` is half the angle to first order).
            let u = f.root(u_hi, g0, g1, 0.5e-14);
            if let Some(l) = f.impulse(r, mu, u) {
                return l;
            }
        }
    }
    // No sliding root (numerically degenerate block): fall back to the cone projection of the
    // stick impulse, which is the exact answer for an isotropic block.
    project_cone(stick, mu)
}

/// The AVX2 token of the sweeps (`None`: plain loops).
#[cfg(target_arch = "x86_64")]
type Token = Option<pulp::x86::V3>;
#[cfg(not(target_arch = "x86_64"))]
type Token = ();

/// [`ContactSolver::solve`] as an operation for `V3::vectorize` (its `call` forced inline).
struct Solve<'a> {
    solver: &'a mut ContactSolver,
    settings: &'a SolverSettings,
    token: Token,
}

impl pulp::NullaryFnOnce for Solve<'_> {
    type Output = SolveStatus;
    #[inline(always)]
    fn call(self) -> SolveStatus {
        self.solver.solve_now(self.settings, self.token)
    }
}

/// [`ContactSolver::drift_step`] as an operation for `V3::vectorize`.
struct DriftStep<'a>(&'a mut ContactSolver, usize);

impl pulp::NullaryFnOnce for DriftStep<'_> {
    type Output = (usize, bool);
    #[inline(always)]
    fn call(self) -> (usize, bool) {
        self.0.drift_now(self.1)
    }
}

/// [`ContactSolver::anderson_step`] as an operation for `V3::vectorize`.
struct AndersonStep<'a>(&'a mut ContactSolver);

impl pulp::NullaryFnOnce for AndersonStep<'_> {
    type Output = ();
    #[inline(always)]
    fn call(self) {
        self.0.anderson_now();
    }
}

/// Dot product with four independent accumulators (lets the compiler use SIMD lanes).
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a4, b4) = (&a[..n - n % 4], &b[..n - n % 4]);
    let mut acc = [0.0; 4];
    for (x, y) in a4.chunks_exact(4).zip(b4.chunks_exact(4)) {
        acc[0] += x[0] * y[0];
        acc[1] += x[1] * y[1];
        acc[2] += x[2] * y[2];
        acc[3] += x[3] * y[3];
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for k in n - n % 4..n {
        s += a[k] * b[k];
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn projection_is_idempotent_and_in_cone() {
        let mu = 0.6;
        for x in [
            Vector3::new(1.0, 0.5, 2.0),
            Vector3::new(1.0, 0.5, 0.2),
            Vector3::new(1.0, 0.5, -3.0),
            Vector3::new(0.0, 0.0, -1.0),
        ] {
            let p = project_cone(&x, mu);
            assert!((p.x * p.x + p.y * p.y).sqrt() <= mu * p.z + 1e-12);
            assert_relative_eq!(project_cone(&p, mu), p, epsilon = 1e-12);
            // Moreau: x - p is orthogonal to p.
            assert!((x - p).dot(&p).abs() < 1e-12);
        }
    }

    #[test]
    fn isotropic_sliding_matches_closed_form() {
        // A = diag(a, a, c): slide against r_t with ln = -r_n / c.
        let a = Matrix3::from_diagonal(&Vector3::new(2.0, 2.0, 3.0));
        let inv = a.try_inverse().unwrap();
        let r = Vector3::new(3.0, -4.0, -1.5);
        let mu = 0.5;
        let l = solve_local(&a, &inv, &r, mu, &Vector3::zeros());
        let ln = 0.5;
        assert_relative_eq!(l.z, ln, epsilon = 1e-12);
        assert_relative_eq!(l.x, -mu * ln * 0.6, epsilon = 1e-12);
        assert_relative_eq!(l.y, mu * ln * 0.8, epsilon = 1e-12);
        let u = a * l + r;
        assert!(u.z.abs() < 1e-12);
        // u_t anti-parallel to lambda_t.
        assert!((u.x * l.y - u.y * l.x).abs() < 1e-12 && u.x * l.x + u.y * l.y < 0.0);
    }

    /// The angle-parametrised local solve that [`solve_local`] replaced (sessions 1-9): the
    /// reference of the algebraic one.
    fn solve_local_trig(
        a: &Matrix3<f64>,
        inv: &Matrix3<f64>,
        r: &Vector3<f64>,
        mu: f64,
        warm: &Vector3<f64>,
    ) -> Vector3<f64> {
        if r.z >= 0.0 {
            return Vector3::zeros();
        }
        let stick = -(inv * r);
        if stick.z > 0.0 && (stick.x * stick.x + stick.y * stick.y).sqrt() <= mu * stick.z {
            return stick;
        }
        let eval = |th: f64| -> (f64, f64, f64, bool) {
            let (s, c) = th.sin_cos();
            let den = a[(2, 2)] + mu * (a[(2, 0)] * c + a[(2, 1)] * s);
            if den <= 0.0 {
                return (0.0, 0.0, 0.0, false);
            }
            let ln = -r.z / den;
            let ut0 = ln * (mu * (a[(0, 0)] * c + a[(0, 1)] * s) + a[(0, 2)]) + r.x;
            let ut1 = ln * (mu * (a[(1, 0)] * c + a[(1, 1)] * s) + a[(1, 2)]) + r.y;
            (c * ut1 - s * ut0, c * ut0 + s * ut1, ln, true)
        };
        let th0 = if warm.x * warm.x + warm.y * warm.y > 0.0 {
            warm.y.atan2(warm.x)
        } else {
            stick.y.atan2(stick.x)
        };
        for n in [24usize, 384] {
            let h = std::f64::consts::TAU / n as f64;
            for k in 0..n {
                let j = (k / 2) as f64;
                let (lo, hi) = if k % 2 == 0 {
                    (th0 + j * h, th0 + (j + 1.0) * h)
                } else {
                    (th0 - (j + 1.0) * h, th0 - j * h)
                };
                let (glo, _, _, vlo) = eval(lo);
                let (ghi, _, _, vhi) = eval(hi);
                if !(vlo && vhi) || glo * ghi > 0.0 {
                    continue;
                }
                let (mut x0, mut g0, mut x1, mut g1) = (lo, glo, hi, ghi);
                let mut side = 0i8;
                let mut root = 0.5 * (lo + hi);
                for _ in 0..100 {
                    let x = if g1 != g0 {
                        (x0 * g1 - x1 * g0) / (g1 - g0)
                    } else {
                        0.5 * (x0 + x1)
                    };
                    let (gx, _, _, vx) = eval(x);
                    root = x;
                    if !vx || gx == 0.0 || (x1 - x0).abs() < 1e-14 {
                        break;
                    }
                    if gx * g1 < 0.0 {
                        (x0, g0, x1, g1) = (x1, g1, x, gx);
                        side = 0;
                    } else {
                        (x1, g1) = (x, gx);
                        if side == 1 {
                            g0 *= 0.5;
                        }
                        side = 1;
                    }
                    if (x1 - x0).abs() < 1e-14 {
                        root = x1;
                        break;
                    }
                }
                let (_, dot, ln, v) = eval(root);
                if v && dot <= 0.0 && ln >= 0.0 {
                    let (s, c) = root.sin_cos();
                    return Vector3::new(mu * ln * c, mu * ln * s, ln);
                }
            }
        }
        project_cone(&stick, mu)
    }

    /// Relative violation of the sliding law by `l`: `|d x u_t| / |u_t|` and `|u_n| / |r_n|`.
    fn law_residual(a: &Matrix3<f64>, r: &Vector3<f64>, mu: f64, l: &Vector3<f64>) -> f64 {
        let u = a * l + r;
        let lt = (l.x * l.x + l.y * l.y).sqrt();
        let ut = (u.x * u.x + u.y * u.y).sqrt();
        if lt < mu * l.z * (1.0 - 1e-12) {
            return (u.norm() / r.norm()).max(0.0);
        }
        ((u.x * l.y - u.y * l.x) / (lt * ut))
            .abs()
            .max((u.z / r.z).abs())
    }

    #[test]
    fn rotation_constant_is_the_24_gons() {
        let (s, c) = (std::f64::consts::TAU / 24.0).sin_cos();
        assert!((ROT_24.0 - c).abs() <= f64::EPSILON && (ROT_24.1 - s).abs() <= f64::EPSILON);
    }

    /// The algebraic local solve finds the trigonometric one's solution, to 1e-12 relative, on
    /// seeded random blocks (SPD of condition up to ~1e4, sliding and sticking, with and without
    /// a warm start near or far from the answer).
    #[test]
    fn algebraic_local_solve_matches_the_trigonometric_one() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(10);
        let mut sliding = 0;
        let mut worst: f64 = 0.0;
        for case in 0..20_000 {
            let b = Matrix3::from_fn(|_, _| rng.random_range(-1.0..1.0));
            let eps = 10f64.powf(rng.random_range(-4.0..0.0));
            let a = b * b.transpose() + Matrix3::identity() * eps;
            let inv = a.try_inverse().unwrap();
            let r = Vector3::new(
                rng.random_range(-2.0..2.0),
                rng.random_range(-2.0..2.0),
                -rng.random_range(0.01..2.0),
            );
            let mu = rng.random_range(0.05..1.5);
            let old0 = solve_local_trig(&a, &inv, &r, mu, &Vector3::zeros());
            let warm = match case % 3 {
                0 => Vector3::zeros(),
                1 => {
                    old0 + Vector3::new(
                        rng.random_range(-0.1..0.1),
                        rng.random_range(-0.1..0.1),
                        0.0,
                    )
                }
                _ => Vector3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    1.0,
                ),
            };
            let old = solve_local_trig(&a, &inv, &r, mu, &warm);
            let new = solve_local(&a, &inv, &r, mu, &warm);
            if (new.x * new.x + new.y * new.y).sqrt() >= mu * new.z * (1.0 - 1e-12) {
                sliding += 1;
            }
            let diff = (new - old).norm() / old.norm().max(1e-300);
            assert!(
                diff <= 1e-12,
                "case {case}: {new:?} vs {old:?} (A = {a:?}, r = {r:?}, mu = {mu}, residuals {:e} {:e})",
                law_residual(&a, &r, mu, &new),
                law_residual(&a, &r, mu, &old)
            );
            worst = worst.max(diff);
        }
        eprintln!("{sliding} of 20000 sliding, largest relative difference {worst:e}");
        assert!(sliding > 5_000, "only {sliding} sliding cases");
    }

    /// The AVX2 sweep product equals the plain one bitwise (even and odd row counts, with
    /// the vector path inside `V3::vectorize` as in `solve`).
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn vector_row_products_equal_the_plain_ones_bitwise() {
        struct Rows<'a>(&'a ContactSolver, pulp::x86::V3);
        impl pulp::NullaryFnOnce for Rows<'_> {
            type Output = Vec<Vector3<f64>>;
            #[inline(always)]
            fn call(self) -> Self::Output {
                let n = self.0.rows();
                (0..n - 2)
                    .map(|s| self.0.row_dot3_with(s, Some(self.1)))
                    .collect()
            }
        }
        let Some(simd) = pulp::x86::V3::try_new() else {
            return;
        };
        for blocks in [3, 4] {
            let mut c = ContactSolver::with_capacity(20);
            for _ in 0..blocks {
                c.push(BlockKind::Contact { mu: 0.5 });
            }
            c.push(BlockKind::Unilateral);
            let m = c.rows();
            let mut x = 0.1_f64;
            let mut next = move || {
                x = (x * 3.7 + 0.31).fract();
                x - 0.5
            };
            c.w_mut()[..m * m].iter_mut().for_each(|v| *v = next());
            c.b_mut()[..m].iter_mut().for_each(|v| *v = next());
            c.lambda_mut()[..m]
                .iter_mut()
                .for_each(|v| *v = 1e3 * next());
            let fast = simd.vectorize(Rows(&c, simd));
            for (s, v) in fast.iter().enumerate() {
                assert_eq!(*v, c.row_dot3(s), "m = {m}, s = {s}");
            }
        }
    }

    #[test]
    fn sticking_has_zero_velocity() {
        let a = Matrix3::new(2.0, 0.3, 0.1, 0.3, 1.5, 0.2, 0.1, 0.2, 3.0);
        let inv = a.try_inverse().unwrap();
        let r = Vector3::new(0.1, -0.1, -2.0);
        let l = solve_local(&a, &inv, &r, 0.8, &Vector3::zeros());
        assert!((a * l + r).norm() < 1e-14);
    }
}
