//! Dynamic-level WBC: the QP of eq. 4, reduced before the solver sees it.
//!
//! # The problem (eq. 4, with the authors' reading, PAPER-NOTES 4.2)
//! ```text
//! min  1/2 (dqdd^T W_q dqdd + F_r^T W_f F_r + xdd_c^T W_x xdd_c)
//! s.t. S_p [M (qdd_ref + dqdd) + b] = S_p J_c^T F_r          (floating base + passive gimbals)
//!      xdd_c = J_c (qdd_ref + dqdd) + Jdot_c v                (contact accelerations)
//!      U (F_r - F_m) >= u                                     (wrench cone + max normal force)
//!      -tau_max <= S_a [M (qdd_ref + dqdd) + b - J_c^T F_r] <= tau_max
//! ```
//! `F_r = F_c + F_m` is the stance pads' reaction wrench (foot frames `F_k`, `[force; torque]`),
//! `F_m = (0, 0, -f_m, 0, 0, 0)` per magnet that is on, `b = C(q, v) v + g(q) + D v` (the
//! model's joint damping `D` included, as the simulator applies it), `S_p`/`S_a` select the
//! passive / actuated velocity coordinates. The passive rows have zero torque: they are
//! constraints, not outputs.
//!
//! # Reduction
//! 1. `xdd_c` is substituted (its definition is an equality): its cost becomes a quadratic in
//!    `dqdd`.
//! 2. The passive rows are solved for the passive part of `dqdd` (`M_PP` is a principal block of
//!    the SPD mass matrix, so it is SPD; one Cholesky of `n_p x n_p`):
//!    `dqdd_P = M_PP^-1 (J_cP^T F_r - M_PA dqdd_A - M_P. qdd_ref - b_P) = X y + x0`.
//!
//! What is left has `y = [dqdd_A; F_r]`, `n_a + 6 n_c` variables, **no equality** and
//! `18 n_c + 2 n_a` inequality rows (17 cone rows and the maximum normal force per pad, and the
//! torque limits). For Magneto that is 36 variables and 96 rows in full support and 30 / 78 in
//! swing, against the authors' 78 variables with 42 equalities (66 / 36 in swing). The Hessian
//! is `S^T S + diag(W_qA, W_f)` with `S = [W_qP^1/2 X; W_x^1/2 K]`, `K = J_c T` the
//! contact-acceleration map; the QP is strictly convex.
//!
//! The problem's dimensions depend on the number of stance pads, so one preallocated workspace
//! and solver exists per contact count (`0..=n_feet`); the warm start of the dense solver lives
//! within a phase and restarts at contact switches, where the active set changes anyway.

use climb_core::cone::{CWC_ROWS, contact_wrench_cone_rows};
use climb_core::convert::{as_faer, as_faer_mut};
use climb_core::qp::{DenseQpSolver, QpProblem, QpSolver, QpStatus};
use faer::linalg::matmul::matmul;
use faer::{Accum, Par};
use nalgebra::{DMatrix, DVector};

use crate::contact::FootWeights;

/// Rows per stance pad: the 17 wrench-cone rows and the maximum normal force.
pub const ROWS_PER_PAD: usize = CWC_ROWS + 1;

/// One stance pad's data for the QP.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PadData {
    pub mu: f64,
    pub pull: f64,
    pub max_normal: f64,
    pub weights: FootWeights,
}

/// The workspace of one contact count.
#[derive(Debug, Clone)]
pub(crate) struct QpSpace {
    pub ny: usize,
    /// Stacked stance-pad Jacobians (`6 n_c x n_v`, foot frames).
    pub jc: DMatrix<f64>,
    /// Stacked `Jdot_c v` (`6 n_c`).
    pub jdv: DVector<f64>,
    /// `[-M_PA | J_cP^T | r_P]`, solved in place into `[X | x0]` (`n_p x (n_y + 1)`).
    pub rhs: DMatrix<f64>,
    jcp: DMatrix<f64>,
    /// `S` and `s0` of the cost.
    s: DMatrix<f64>,
    s0: DVector<f64>,
    /// Contact-acceleration map `K` and offset `k0`.
    pub k: DMatrix<f64>,
    pub k0: DVector<f64>,
    /// Torque map `G` (`n_a x n_y`) and offset `tau0`.
    pub g: DMatrix<f64>,
    pub tau0: DVector<f64>,
    pub problem: QpProblem,
    pub solver: DenseQpSolver,
    pub y: DVector<f64>,
}

impl QpSpace {
    fn new(nc: usize, np: usize, na: usize, nv: usize) -> Self {
        let ny = na + 6 * nc;
        let n_in = ROWS_PER_PAD * nc + 2 * na;
        Self {
            ny,
            jc: DMatrix::zeros(6 * nc, nv),
            jdv: DVector::zeros(6 * nc),
            rhs: DMatrix::zeros(np, ny + 1),
            jcp: DMatrix::zeros(6 * nc, np),
            s: DMatrix::zeros(np + 6 * nc, ny),
            s0: DVector::zeros(np + 6 * nc),
            k: DMatrix::zeros(6 * nc, ny),
            k0: DVector::zeros(6 * nc),
            g: DMatrix::zeros(na, ny),
            tau0: DVector::zeros(na),
            problem: QpProblem::new(ny, 0, n_in),
            solver: DenseQpSolver::new(ny, 0, n_in),
            y: DVector::zeros(ny),
        }
    }
}

/// The reduced dynamic QP for every contact count.
#[derive(Debug, Clone)]
pub(crate) struct DynamicLevel {
    pub nv: usize,
    pub na: usize,
    pub np: usize,
    /// Velocity indices of the passive coordinates (floating base first, then the passive
    /// joints) and of the actuated joints.
    pub passive: Vec<usize>,
    pub actuated: Vec<usize>,
    /// Joint-space damping `D` diagonal (N m s/rad), from the model.
    pub damping: DVector<f64>,
    pub spaces: Vec<QpSpace>,
    /// Cholesky factor of `M_PP`.
    lpp: DMatrix<f64>,
    /// Full `b = nle + D v`.
    pub b: DVector<f64>,
    /// `W_q` diagonal (`n_v`).
    pub wq: DVector<f64>,
}

/// Why the dynamic level produced no usable solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum DynFailure {
    /// `M_PP` is not numerically positive definite.
    Singular,
    /// The solver's status.
    Qp(QpStatus),
}

impl DynamicLevel {
    pub fn new(nv: usize, passive: Vec<usize>, actuated: Vec<usize>, damping: DVector<f64>, n_feet: usize) -> Self {
        let np = passive.len();
        let na = actuated.len();
        let spaces = (0..=n_feet).map(|nc| QpSpace::new(nc, np, na, nv)).collect();
        Self {
            nv,
            na,
            np,
            passive,
            actuated,
            damping,
            spaces,
            lpp: DMatrix::zeros(np, np),
            b: DVector::zeros(nv),
            wq: DVector::zeros(nv),
        }
    }

    /// Assembles and solves (dense Goldfarb-Idnani) the reduced QP of `nc = pads.len()` stance
    /// pads; see [`DynamicLevel::assemble`]. On success `spaces[nc].y` holds the solution and
    /// the solver's iteration count is returned.
    pub fn solve(
        &mut self,
        m: &DMatrix<f64>,
        qdd_ref: &DVector<f64>,
        pads: &[PadData],
        half: [f64; 2],
        torque_limit: f64,
    ) -> Result<usize, DynFailure> {
        self.assemble(m, qdd_ref, pads, half, torque_limit)?;
        let sp = &mut self.spaces[pads.len()];
        match sp.solver.solve(&sp.problem, &mut sp.y) {
            Ok(out) if out.status.is_solved() => Ok(out.iterations),
            Ok(out) => Err(DynFailure::Qp(out.status)),
            Err(_) => Err(DynFailure::Qp(QpStatus::NumericalError)),
        }
    }

    /// Assembles the reduced QP of `nc = pads.len()` stance pads into `spaces[nc].problem`.
    /// Inputs: `m` (`M`), `self.b` and `self.wq` (filled by the caller), `spaces[nc].jc` /
    /// `.jdv` (filled by the caller), `qdd_ref`, the pads (in stacking order).
    pub fn assemble(
        &mut self,
        m: &DMatrix<f64>,
        qdd_ref: &DVector<f64>,
        pads: &[PadData],
        half: [f64; 2],
        torque_limit: f64,
    ) -> Result<(), DynFailure> {
        let nc = pads.len();
        let (np, na, nv) = (self.np, self.na, self.nv);
        let sp = &mut self.spaces[nc];
        let ny = sp.ny;
        // 1. Cholesky of M_PP.
        for (jj, &j) in self.passive.iter().enumerate() {
            for (ii, &i) in self.passive.iter().enumerate() {
                self.lpp[(ii, jj)] = m[(i, j)];
            }
        }
        if !cholesky_in_place(&mut self.lpp) {
            return Err(DynFailure::Singular);
        }
        // 2. Right-hand sides [-M_PA | J_cP^T | r_P].
        for (ii, &i) in self.passive.iter().enumerate() {
            for (jj, &j) in self.actuated.iter().enumerate() {
                sp.rhs[(ii, jj)] = -m[(i, j)];
            }
            for c in 0..6 * nc {
                let v = sp.jc[(c, i)];
                sp.rhs[(ii, na + c)] = v;
                sp.jcp[(c, ii)] = v;
            }
            let mut r = -self.b[i];
            for k in 0..nv {
                r -= m[(i, k)] * qdd_ref[k];
            }
            sp.rhs[(ii, ny)] = r;
        }
        // 3. Solve in place: [X | x0].
        cholesky_solve_in_place(&self.lpp, &mut sp.rhs);
        let x = sp.rhs.columns(0, ny);
        // 4. K = J_cP X + [J_cA, 0], k0 = J_cP x0 + J_c qdd_ref + Jdot v.
        matmul(
            as_faer_mut(&mut sp.k),
            Accum::Replace,
            as_faer(&sp.jcp),
            faer::MatRef::from_column_major_slice(&sp.rhs.as_slice()[..np * ny], np, ny),
            1.0,
            Par::Seq,
        );
        for c in 0..6 * nc {
            for (jj, &j) in self.actuated.iter().enumerate() {
                sp.k[(c, jj)] += sp.jc[(c, j)];
            }
            let mut s = sp.jdv[c];
            for k in 0..nv {
                s += sp.jc[(c, k)] * qdd_ref[k];
            }
            for ii in 0..np {
                s += sp.jcp[(c, ii)] * sp.rhs[(ii, ny)];
            }
            sp.k0[c] = s;
        }
        // S = [W_qP^1/2 X; W_x^1/2 K], s0 likewise.
        for (ii, &i) in self.passive.iter().enumerate() {
            let w = self.wq[i].sqrt();
            for j in 0..ny {
                sp.s[(ii, j)] = w * x[(ii, j)];
            }
            sp.s0[ii] = w * sp.rhs[(ii, ny)];
        }
        for (f, pad) in pads.iter().enumerate() {
            for d in 0..6 {
                let c = 6 * f + d;
                let w = pad.weights.w_x[d].sqrt();
                for j in 0..ny {
                    sp.s[(np + c, j)] = w * sp.k[(c, j)];
                }
                sp.s0[np + c] = w * sp.k0[c];
            }
        }
        // 5. H = S^T S + diag(W_qA, W_f), g = S^T s0.
        let pr = &mut sp.problem;
        matmul(
            as_faer_mut(&mut pr.h),
            Accum::Replace,
            as_faer(&sp.s).transpose(),
            as_faer(&sp.s),
            1.0,
            Par::Seq,
        );
        for (jj, &j) in self.actuated.iter().enumerate() {
            pr.h[(jj, jj)] += self.wq[j];
        }
        for (f, pad) in pads.iter().enumerate() {
            for d in 0..6 {
                let c = na + 6 * f + d;
                pr.h[(c, c)] += pad.weights.w_f[d];
            }
        }
        // Symmetrise against rounding in the product.
        for j in 0..ny {
            for i in 0..j {
                let a = 0.5 * (pr.h[(i, j)] + pr.h[(j, i)]);
                pr.h[(i, j)] = a;
                pr.h[(j, i)] = a;
            }
        }
        pr.g.gemv_tr(1.0, &sp.s, &sp.s0, 0.0);
        // 6. Torque map G = M_AP X + [M_AA, -J_cA^T], tau0 = M_AP x0 + M_A. qdd_ref + b_A.
        for (aa, &a) in self.actuated.iter().enumerate() {
            for j in 0..ny {
                let mut s = 0.0;
                for (ii, &i) in self.passive.iter().enumerate() {
                    s += m[(a, i)] * x[(ii, j)];
                }
                sp.g[(aa, j)] = s;
            }
            for (jj, &j) in self.actuated.iter().enumerate() {
                sp.g[(aa, jj)] += m[(a, j)];
            }
            for c in 0..6 * nc {
                sp.g[(aa, na + c)] -= sp.jc[(c, a)];
            }
            let mut t = self.b[a];
            for k in 0..nv {
                t += m[(a, k)] * qdd_ref[k];
            }
            for (ii, &i) in self.passive.iter().enumerate() {
                t += m[(a, i)] * sp.rhs[(ii, ny)];
            }
            sp.tau0[aa] = t;
        }
        // 7. Inequalities.
        pr.a_in.fill(0.0);
        for (f, pad) in pads.iter().enumerate() {
            let u = contact_wrench_cone_rows(pad.mu, half[0], half[1]);
            let r0 = ROWS_PER_PAD * f;
            let c0 = na + 6 * f;
            for (r, row) in u.iter().enumerate() {
                for d in 0..6 {
                    pr.a_in[(r0 + r, c0 + d)] = row[d];
                }
                // U (F_r - F_m) >= 0 with F_m = (0, 0, -pull, 0, 0, 0): U F_r >= -pull U[:, 2].
                pr.b_in[r0 + r] = -pad.pull * row[2];
            }
            // The ramped limit bounds the net normal reaction the pad passes to the leg,
            // -F_r,z >= -max_normal (docs/wbc.md: the magnet's pull is balanced by the wall at
            // the pad; bounding F_c,z instead, as the authors' code, makes the leg carry the
            // whole pull at touchdown).
            pr.a_in[(r0 + CWC_ROWS, c0 + 2)] = -1.0;
            pr.b_in[r0 + CWC_ROWS] = -pad.max_normal;
        }
        let t0 = ROWS_PER_PAD * nc;
        for aa in 0..na {
            for j in 0..ny {
                let gv = sp.g[(aa, j)];
                pr.a_in[(t0 + aa, j)] = gv;
                pr.a_in[(t0 + na + aa, j)] = -gv;
            }
            pr.b_in[t0 + aa] = -torque_limit - sp.tau0[aa];
            pr.b_in[t0 + na + aa] = -torque_limit + sp.tau0[aa];
        }
        Ok(())
    }
}

/// In-place Cholesky `A = L L^T` of a symmetric matrix (lower triangle read and overwritten;
/// the strict upper triangle is zeroed). `false` if not numerically positive definite.
pub(crate) fn cholesky_in_place(a: &mut DMatrix<f64>) -> bool {
    let n = a.nrows();
    let scale = (0..n).fold(0.0_f64, |s, i| s.max(a[(i, i)].abs()));
    let s = a.as_mut_slice();
    for j in 0..n {
        let mut d = s[j * n + j];
        for k in 0..j {
            d -= s[k * n + j] * s[k * n + j];
        }
        if !(d > 1e-14 * scale) {
            return false;
        }
        let d = d.sqrt();
        s[j * n + j] = d;
        for i in j + 1..n {
            let mut v = s[j * n + i];
            for k in 0..j {
                v -= s[k * n + i] * s[k * n + j];
            }
            s[j * n + i] = v / d;
        }
        for i in 0..j {
            s[j * n + i] = 0.0;
        }
    }
    true
}

/// Solves `L L^T X = B` in place for every column of `b` (`L` from [`cholesky_in_place`]).
pub(crate) fn cholesky_solve_in_place(l: &DMatrix<f64>, b: &mut DMatrix<f64>) {
    let n = l.nrows();
    let ls = l.as_slice();
    let cols = b.ncols();
    let bs = b.as_mut_slice();
    for c in 0..cols {
        let x = &mut bs[c * n..c * n + n];
        for i in 0..n {
            let mut v = x[i];
            for k in 0..i {
                v -= ls[k * n + i] * x[k];
            }
            x[i] = v / ls[i * n + i];
        }
        for i in (0..n).rev() {
            let mut v = x[i];
            for k in i + 1..n {
                v -= ls[i * n + k] * x[k];
            }
            x[i] = v / ls[i * n + i];
        }
    }
}
