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
//! `xdd_c` is substituted (its definition is an equality): its cost becomes a quadratic in
//! `dqdd`. What is left has `y = [dqdd; F_r]`, `n_v + 6 n_c` variables, the `n_p` passive rows
//! as equalities and `18 n_c + 2 n_a` inequality rows (17 cone rows and the ramped normal-force
//! limit per pad, and the torque limits). For Magneto that is 54 variables, 18 equalities and
//! 96 inequalities in full support, and 48 / 18 / 78 in swing, against the authors' 78
//! variables with 42 equalities (66 / 36 in swing). The Hessian is
//! `blockdiag(W_q + J_c^T W_x J_c, W_f)`, so the QP is strictly convex.
//!
//! The passive rows stay equalities on purpose. Solving them for the passive accelerations
//! (`dqdd_P = M_PP^-1 (...)`, 36 variables and no equality) divides by the gimbals' inertia
//! (about 1e-4 kg m^2): the Hessian's entries reached 1e11 against the force weights' 0.1, the
//! dense solver and clarabel agreed on the objective to seven digits and disagreed on the
//! solution by 1 (in N and rad/s^2), and a tick demanded 2.7 m/s^2 of contact acceleration
//! where its neighbours demanded 0.09. The Goldfarb-Idnani solver adds equalities by
//! orthogonal updates, which stay accurate however small the inertia rows are.
//!
//! The problem's dimensions depend on the number of stance pads, so one preallocated workspace
//! and solver exists per contact count (`0..=n_feet`); the warm start of the dense solver lives
//! within a phase and restarts at contact switches, where the active set changes anyway.

use climb_core::cone::{CWC_ROWS, contact_wrench_cone_rows};
use climb_core::convert::as_faer;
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
    /// `W_x^1/2 J_c` (`6 n_c x n_v`) and `W_x^1/2 (J_c qdd_ref + Jdot_c v)`.
    wj: DMatrix<f64>,
    wk: DVector<f64>,
    /// Torque map `G = [M_A., -J_cA^T]` (`n_a x n_y`) and offset `tau0 = M_A. qdd_ref + b_A`.
    pub g: DMatrix<f64>,
    pub tau0: DVector<f64>,
    pub problem: QpProblem,
    pub solver: DenseQpSolver,
    pub y: DVector<f64>,
}

impl QpSpace {
    fn new(nc: usize, np: usize, na: usize, nv: usize) -> Self {
        let ny = nv + 6 * nc;
        let n_in = ROWS_PER_PAD * nc + 2 * na;
        Self {
            ny,
            jc: DMatrix::zeros(6 * nc, nv),
            jdv: DVector::zeros(6 * nc),
            wj: DMatrix::zeros(6 * nc, nv),
            wk: DVector::zeros(6 * nc),
            g: DMatrix::zeros(na, ny),
            tau0: DVector::zeros(na),
            problem: QpProblem::new(ny, np, n_in),
            solver: DenseQpSolver::new(ny, np, n_in),
            y: DVector::zeros(ny),
        }
    }
}

/// The dynamic QP for every contact count.
#[derive(Debug, Clone)]
pub(crate) struct DynamicLevel {
    pub nv: usize,
    pub na: usize,
    /// Velocity indices of the passive coordinates (floating base first, then the passive
    /// joints) and of the actuated joints.
    pub passive: Vec<usize>,
    pub actuated: Vec<usize>,
    /// Joint-space damping `D` diagonal (N m s/rad), from the model.
    pub damping: DVector<f64>,
    pub spaces: Vec<QpSpace>,
    /// Full `b = nle + D v (+ passive springs)`.
    pub b: DVector<f64>,
    /// `W_q` diagonal (`n_v`).
    pub wq: DVector<f64>,
}

/// Why the dynamic level produced no usable solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum DynFailure {
    /// The solver's status.
    Qp(QpStatus),
}

impl DynamicLevel {
    pub fn new(
        nv: usize,
        passive: Vec<usize>,
        actuated: Vec<usize>,
        damping: DVector<f64>,
        n_feet: usize,
    ) -> Self {
        let np = passive.len();
        let na = actuated.len();
        let spaces = (0..=n_feet)
            .map(|nc| QpSpace::new(nc, np, na, nv))
            .collect();
        Self {
            nv,
            na,
            passive,
            actuated,
            damping,
            spaces,
            b: DVector::zeros(nv),
            wq: DVector::zeros(nv),
        }
    }

    /// Assembles and solves (dense Goldfarb-Idnani) the QP of `nc = pads.len()` stance pads;
    /// see [`DynamicLevel::assemble`]. On success `spaces[nc].y` holds the solution and the
    /// solver's iteration count is returned.
    pub fn solve(
        &mut self,
        m: &DMatrix<f64>,
        qdd_ref: &DVector<f64>,
        pads: &[PadData],
        half: [f64; 2],
        torque_limit: f64,
    ) -> Result<usize, DynFailure> {
        self.assemble(m, qdd_ref, pads, half, torque_limit);
        let sp = &mut self.spaces[pads.len()];
        match sp.solver.solve(&sp.problem, &mut sp.y) {
            Ok(out) if out.status.is_solved() => Ok(out.iterations),
            Ok(out) => Err(DynFailure::Qp(out.status)),
            Err(_) => Err(DynFailure::Qp(QpStatus::NumericalError)),
        }
    }

    /// Assembles the QP of `nc = pads.len()` stance pads into `spaces[nc].problem`. Inputs:
    /// `m` (`M`), `self.b` and `self.wq` (filled by the caller), `spaces[nc].jc` / `.jdv`
    /// (filled by the caller), `qdd_ref`, the pads (in stacking order).
    pub fn assemble(
        &mut self,
        m: &DMatrix<f64>,
        qdd_ref: &DVector<f64>,
        pads: &[PadData],
        half: [f64; 2],
        torque_limit: f64,
    ) {
        let nc = pads.len();
        let (na, nv) = (self.na, self.nv);
        let sp = &mut self.spaces[nc];
        let ny = sp.ny;
        // Contact-acceleration cost: W_x^1/2 (J_c (qdd_ref + dqdd) + Jdot_c v).
        for (f, pad) in pads.iter().enumerate() {
            for d in 0..6 {
                let c = 6 * f + d;
                let w = pad.weights.w_x[d].sqrt();
                let mut k0 = sp.jdv[c];
                for j in 0..nv {
                    let v = sp.jc[(c, j)];
                    sp.wj[(c, j)] = w * v;
                    k0 += v * qdd_ref[j];
                }
                sp.wk[c] = w * k0;
            }
        }
        let pr = &mut sp.problem;
        // H = blockdiag(W_q + (W_x^1/2 J_c)^T (W_x^1/2 J_c), W_f), g = [(W_x^1/2 J_c)^T wk; 0].
        pr.h.fill(0.0);
        {
            // The top-left n_v x n_v block of the column-major n_y x n_y Hessian.
            let hv = faer::MatMut::from_column_major_slice_with_stride_mut(
                pr.h.as_mut_slice(),
                nv,
                nv,
                ny,
            );
            matmul(
                hv,
                Accum::Replace,
                as_faer(&sp.wj).transpose(),
                as_faer(&sp.wj),
                1.0,
                Par::Seq,
            );
        }
        for j in 0..nv {
            pr.h[(j, j)] += self.wq[j];
            for i in 0..j {
                let a = 0.5 * (pr.h[(i, j)] + pr.h[(j, i)]);
                pr.h[(i, j)] = a;
                pr.h[(j, i)] = a;
            }
        }
        for (f, pad) in pads.iter().enumerate() {
            for d in 0..6 {
                let c = nv + 6 * f + d;
                pr.h[(c, c)] = pad.weights.w_f[d];
            }
        }
        pr.g.fill(0.0);
        for j in 0..nv {
            let mut s = 0.0;
            for c in 0..6 * nc {
                s += sp.wj[(c, j)] * sp.wk[c];
            }
            pr.g[j] = s;
        }
        // Equalities: M_P. dqdd - J_cP^T F_r = -(M_P. qdd_ref + b_P).
        for (r, &i) in self.passive.iter().enumerate() {
            let mut rhs = -self.b[i];
            for j in 0..nv {
                let mij = m[(i, j)];
                pr.a_eq[(r, j)] = mij;
                rhs -= mij * qdd_ref[j];
            }
            for c in 0..6 * nc {
                pr.a_eq[(r, nv + c)] = -sp.jc[(c, i)];
            }
            pr.b_eq[r] = rhs;
        }
        // Torque map.
        for (aa, &a) in self.actuated.iter().enumerate() {
            let mut t = self.b[a];
            for j in 0..nv {
                let maj = m[(a, j)];
                sp.g[(aa, j)] = maj;
                t += maj * qdd_ref[j];
            }
            for c in 0..6 * nc {
                sp.g[(aa, nv + c)] = -sp.jc[(c, a)];
            }
            sp.tau0[aa] = t;
        }
        // Inequalities.
        pr.a_in.fill(0.0);
        for (f, pad) in pads.iter().enumerate() {
            let u = contact_wrench_cone_rows(pad.mu, half[0], half[1]);
            let r0 = ROWS_PER_PAD * f;
            let c0 = nv + 6 * f;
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
    }
}
