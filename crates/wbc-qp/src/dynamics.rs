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
//! # First reduction: the contact accelerations
//! `xdd_c` is substituted (its definition is an equality): its cost becomes a quadratic in
//! `dqdd`. What is left has `y = [dqdd; F_r]`, `n_v + 6 n_c` variables, the `n_p` passive rows
//! as equalities and `18 n_c + 2 n_a` inequality rows (17 cone rows and the ramped normal-force
//! limit per pad, and the torque limits). For Magneto that is 54 variables, 18 equalities and
//! 96 inequalities in full support, and 48 / 18 / 78 in swing, against the authors' 78
//! variables with 42 equalities (66 / 36 in swing). The Hessian is
//! `blockdiag(W_q + J_c^T W_x J_c, W_f)`, so the QP is strictly convex. This is the
//! *unreduced* form (`DynamicLevel::assemble`); the exact-cone variant and the fallback of
//! the second reduction use it.
//!
//! # Second reduction: the passive rows, without dividing by the gimbal inertia
//! Solving the passive rows for the passive accelerations (`dqdd_P = M_PP^-1 (...)`) divides by
//! the gimbals' inertia (about 1e-4 kg m^2): we built that first, the Hessian's entries reached
//! 1e11 against the force weights' 0.1 and the solution lost six digits. The rows are instead
//! solved for variables whose coefficients are of order one:
//! - the 3 gimbal rows of a stance leg, `M_G (qdd_ref + dqdd) + b_G = J_G^T F_r`, for that
//!   pad's 3 moment components: their coefficient is `W^T`, `W` the gimbal axes in the foot
//!   frame (3 x 3, orthonormal-ish away from gimbal lock; a pad whose axes' Hadamard ratio
//!   `|det W| / prod |w_i|` is below [`GIMBAL_CONDITION_MIN`] keeps the unreduced form);
//! - the 6 floating-base rows for the base acceleration, through the composite (locked)
//!   inertia `M_bb` (about 8 kg; the gimbal rows couple in only through the foot links'
//!   tiny inertia).
//!
//! The swing legs' gimbal rows stay equalities. With `e` the eliminated variables (`6 + 3 n_c`)
//! and `z` the kept ones, the solved rows read `E_e e + E_z z + c = 0`, so `e = T_e z + t_e`
//! (one pivoted LU of the `(6 + 3 n_c)`-square `E_e`) and `y = T z + t` with `T` the identity
//! on the kept variables. The reduced Hessian is `T^T H T = diag(h_kept) + D^T D` with
//! `D = [diag(h_e)^1/2 T_e; W_x^1/2 J_c T]` (`6 + 9 n_c` rows), never a dense `H T` product;
//! the inequality rows become `A T` through the few eliminated columns they touch (3 moment
//! columns per cone row; the base and moment columns of the torque rows). Magneto: **36
//! variables, 0 equalities, 96 inequalities in full support; 33 / 3 / 78 in swing.** After the
//! solve `y` is recovered in full, so the outputs (torques, reactions, residuals) are those of
//! the unreduced QP to rounding (`tests/reduction.rs` checks it against clarabel on the
//! unreduced form).
//!
//! The problem's dimensions depend on the number of stance pads, so one preallocated workspace
//! and solver exists per contact count (`0..=n_feet`); the warm start of the dense solver lives
//! within a phase and restarts at contact switches, where the active set changes anyway. The
//! inequality rows keep their order in both forms, so the warm start's row ids mean the same.

// `!(x > y)` is used on purpose: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use climb_core::cone::{CWC_ROWS, contact_wrench_cone_rows};
use climb_core::convert::as_faer;
use climb_core::linalg::{NullaryFnOnce, Token, dot_with, token, vectorized_with};
use climb_core::qp::{DenseQpSolver, QpProblem, QpStatus};
use faer::linalg::matmul::matmul;
use faer::linalg::matmul::triangular::BlockStructure;
use faer::{Accum, Par};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix3x6, Matrix6, Matrix6x3};

use crate::contact::FootWeights;

/// Rows per stance pad: the 17 wrench-cone rows and the maximum normal force.
pub const ROWS_PER_PAD: usize = CWC_ROWS + 1;

/// Stance pads whose contact-cost scratch lives on the stack (more take a slower loop).
const MAX_PADS: usize = 8;

/// Smallest Hadamard ratio `|det W| / (|w_1| |w_2| |w_3|)` of a stance pad's gimbal axes `W`
/// (foot frame) for which the gimbal rows are solved for the pad's moments (1 for orthogonal
/// axes, 0 at gimbal lock). Below it the tick solves the unreduced QP, which keeps those rows
/// as equalities. At 0.05 the moments' map is amplified by at most about 20.
pub const GIMBAL_CONDITION_MIN: f64 = 0.05;

/// Pivots of the eliminated block `E_e` below this fraction of its largest entry count as
/// singular (the tick then solves the unreduced QP).
const PIVOT_MIN: f64 = 1e-10;

/// One stance pad's data for the QP.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PadData {
    pub mu: f64,
    pub pull: f64,
    pub max_normal: f64,
    pub weights: FootWeights,
}

/// The second reduction's workspace for one contact count (module doc).
#[derive(Debug, Clone)]
pub(crate) struct Reduced {
    /// Kept variables `n_z` and eliminated ones `n_e = 6 + 3 n_c`.
    pub nz: usize,
    ne: usize,
    /// `y` indices of the eliminated variables (base accelerations, then 3 moments per pad)
    /// and of the kept ones (increasing).
    elim: Vec<usize>,
    kept: Vec<usize>,
    /// Per `y` index: its position in `kept` or in `elim`, and whether it is eliminated.
    pos: Vec<usize>,
    is_elim: Vec<bool>,
    /// Passive rows (indices into [`DynamicLevel::passive`]) solved for `elim`, and the rows
    /// kept as equalities.
    rows_elim: Vec<usize>,
    rows_eq: Vec<usize>,
    /// `E_e` (`n_e x n_e`), LU-factorised in place, and `-E_e^-1`.
    ee: DMatrix<f64>,
    einv: DMatrix<f64>,
    /// `[E_z | c]` (`n_e x (n_z + 1)`).
    ez: DMatrix<f64>,
    /// `G[:, elim]` (`n_a x n_e`).
    ge: DMatrix<f64>,
    /// Block inverse of `E_e`: per pad `D_f^-1`, `D_f^-1 C_f`, `B_f D_f^-1`; the Schur
    /// complement `S` (LU in place) and `-S^-1`.
    di: Vec<Matrix3<f64>>,
    dic: Vec<Matrix3x6<f64>>,
    bdi: Vec<Matrix6x3<f64>>,
    s6: DMatrix<f64>,
    s6inv: DMatrix<f64>,
    /// `[T_e | t_e]` (`n_e x (n_z + 1)`).
    te: DMatrix<f64>,
    /// Coefficients of one passive row over `y` (scratch, `n_y`).
    row: DVector<f64>,
    /// Velocity index of each solved row, their constants `c` (then LU scratch), the LU's row
    /// order, `h_e^1/2` and a scratch of `n_e`.
    vrow: Vec<usize>,
    cst: DVector<f64>,
    perm: Vec<usize>,
    sh: DVector<f64>,
    re: DVector<f64>,
    /// `D` (`(n_e + 6 n_c) x n_z`) and its offset `d` (`n_e + 6 n_c`): `T^T H T = diag + D^T D`.
    d: DMatrix<f64>,
    dv: DVector<f64>,
    /// Reduced torque map `G T` (`n_a x n_z`) and offset `tau0 + G t`.
    gz: DMatrix<f64>,
    tau0z: DVector<f64>,
    pub problem: QpProblem,
    pub solver: DenseQpSolver,
    pub z: DVector<f64>,
}

impl Reduced {
    fn new(nc: usize, np: usize, na: usize, nv: usize, n_in: usize) -> Option<Self> {
        let ny = nv + 6 * nc;
        let ne = 6 + 3 * nc;
        if np < ne || ny < ne {
            return None;
        }
        let nz = ny - ne;
        let n_eq = np - ne;
        let nd = ne + 6 * nc;
        Some(Self {
            nz,
            ne,
            elim: Vec::with_capacity(ne),
            kept: Vec::with_capacity(nz),
            pos: vec![0; ny],
            is_elim: vec![false; ny],
            rows_elim: Vec::with_capacity(ne),
            rows_eq: Vec::with_capacity(n_eq),
            ee: DMatrix::zeros(ne, ne),
            einv: DMatrix::zeros(ne, ne),
            ez: DMatrix::zeros(ne, nz + 1),
            ge: DMatrix::zeros(na, ne),
            di: vec![Matrix3::zeros(); nc],
            dic: vec![Matrix3x6::zeros(); nc],
            bdi: vec![Matrix6x3::zeros(); nc],
            s6: DMatrix::zeros(6, 6),
            s6inv: DMatrix::zeros(6, 6),
            te: DMatrix::zeros(ne, nz + 1),
            row: DVector::zeros(ny),
            vrow: vec![0; ne],
            cst: DVector::zeros(ne),
            perm: vec![0; ne],
            sh: DVector::zeros(ne),
            re: DVector::zeros(ne),
            d: DMatrix::zeros(nd, nz),
            dv: DVector::zeros(nd),
            gz: DMatrix::zeros(na, nz),
            tau0z: DVector::zeros(na),
            problem: QpProblem::new(nz, n_eq, n_in),
            solver: DenseQpSolver::new(nz, n_eq, n_in),
            z: DVector::zeros(nz),
        })
    }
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
    /// The unreduced QP over `y` and its solver.
    pub problem: QpProblem,
    pub solver: DenseQpSolver,
    /// The solution `y = [dqdd; F_r]` of the last tick (from either form).
    pub y: DVector<f64>,
    /// The second reduction (`None` when the passive rows are too few for it).
    pub reduced: Option<Reduced>,
    /// The last tick solved the reduced QP.
    pub used_reduced: bool,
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
            reduced: Reduced::new(nc, np, na, nv, n_in),
            used_reduced: false,
        }
    }

    /// The QP the last tick solved (reduced or not) and its solution.
    pub fn solved_qp(&self) -> (&QpProblem, &DVector<f64>) {
        match (&self.reduced, self.used_reduced) {
            (Some(r), true) => (&r.problem, &r.z),
            _ => (&self.problem, &self.y),
        }
    }
}

/// The dynamic QP for every contact count.
#[derive(Debug, Clone)]
pub(crate) struct DynamicLevel {
    pub nv: usize,
    pub na: usize,
    /// Velocity indices of the passive coordinates (the floating base `0..6` first, then the
    /// passive joints) and of the actuated joints.
    pub passive: Vec<usize>,
    pub actuated: Vec<usize>,
    /// Per spec foot: the 3 passive rows (indices into `passive`) of the joints that carry that
    /// foot alone (its gimbals); `None` for every foot when the robot's passive joints are not
    /// 3 per foot, each carrying one foot (the second reduction is then off).
    pub foot_rows: Vec<Option<[usize; 3]>>,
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
        foot_rows: Vec<Option<[usize; 3]>>,
        damping: DVector<f64>,
    ) -> Self {
        let np = passive.len();
        let na = actuated.len();
        let n_feet = foot_rows.len();
        let spaces = (0..=n_feet)
            .map(|nc| QpSpace::new(nc, np, na, nv))
            .collect();
        Self {
            nv,
            na,
            passive,
            actuated,
            foot_rows,
            damping,
            spaces,
            b: DVector::zeros(nv),
            wq: DVector::zeros(nv),
        }
    }

    /// Assembles and solves (dense Goldfarb-Idnani) the QP of `nc = pads.len()` stance pads
    /// (`stance[f]`: the spec foot of pad `f`): the reduced form of the module doc when every
    /// stance pad's gimbal axes are well conditioned, else the unreduced one
    /// ([`DynamicLevel::assemble`]). On success `spaces[nc].y` holds the full solution
    /// `y = [dqdd; F_r]` and the solver's iteration count is returned.
    pub fn solve(
        &mut self,
        m: &DMatrix<f64>,
        qdd_ref: &DVector<f64>,
        pads: &[PadData],
        stance: &[usize],
        half: [f64; 2],
        torque_limit: f64,
    ) -> Result<usize, DynFailure> {
        let nc = pads.len();
        // Compiled for AVX2 where the CPU has it (the same arithmetic, fewer instructions).
        let t = token();
        let reduced = vectorized_with(
            t,
            Assemble {
                level: self,
                m,
                qdd_ref,
                pads,
                stance,
                half,
                torque_limit,
                t,
            },
        );
        self.spaces[nc].used_reduced = reduced;
        let out = if reduced {
            let QpSpace { reduced, y, .. } = &mut self.spaces[nc];
            let Some(rd) = reduced.as_mut() else {
                return Err(DynFailure::Qp(QpStatus::NumericalError));
            };
            let out = rd.solver.solve_symmetric(&rd.problem, &mut rd.z);
            if matches!(out, Ok(o) if o.status.is_solved()) {
                rd.recover(y);
            }
            out
        } else {
            self.assemble_unreduced(m, qdd_ref, pads, half, torque_limit);
            let sp = &mut self.spaces[nc];
            sp.solver.solve_symmetric(&sp.problem, &mut sp.y)
        };
        match out {
            Ok(out) if out.status.is_solved() => Ok(out.iterations),
            Ok(out) => Err(DynFailure::Qp(out.status)),
            Err(_) => Err(DynFailure::Qp(QpStatus::NumericalError)),
        }
    }

    /// Assembles the unreduced QP over `y` of `nc = pads.len()` stance pads into
    /// `spaces[nc].problem`. Inputs: `m` (`M`), `self.b` and `self.wq` (filled by the caller),
    /// `spaces[nc].jc` / `.jdv` (filled by the caller), `qdd_ref`, the pads (in stacking order).
    pub fn assemble(
        &mut self,
        m: &DMatrix<f64>,
        qdd_ref: &DVector<f64>,
        pads: &[PadData],
        half: [f64; 2],
        torque_limit: f64,
    ) {
        self.contact_cost(qdd_ref, pads);
        self.torque_map(m, qdd_ref, pads.len());
        self.assemble_unreduced(m, qdd_ref, pads, half, torque_limit);
    }

    /// Contact-acceleration cost: `wj = W_x^1/2 J_c`, `wk = W_x^1/2 (J_c qdd_ref + Jdot_c v)`.
    #[inline(always)]
    fn contact_cost(&mut self, qdd_ref: &DVector<f64>, pads: &[PadData]) {
        let nv = self.nv;
        let sp = &mut self.spaces[pads.len()];
        let m6 = sp.jc.nrows();
        let (jcs, wjs) = (sp.jc.as_slice(), sp.wj.as_mut_slice());
        let wk = sp.wk.as_mut_slice();
        for (f, pad) in pads.iter().enumerate() {
            for d in 0..6 {
                wk[6 * f + d] = pad.weights.w_x[d].sqrt();
            }
        }
        // k0 = J_c qdd_ref + Jdot_c v, column by column; wj = W_x^1/2 J_c.
        let mut k0 = [0.0; 6 * MAX_PADS];
        let k0 = &mut k0[..m6.min(6 * MAX_PADS)];
        if k0.len() < m6 {
            // More pads than the stack buffer: the plain loops.
            for c in 0..m6 {
                let mut s = sp.jdv[c];
                for j in 0..nv {
                    s += jcs[j * m6 + c] * qdd_ref[j];
                    wjs[j * m6 + c] = wk[c] * jcs[j * m6 + c];
                }
                wk[c] *= s;
            }
            return;
        }
        k0.copy_from_slice(sp.jdv.as_slice());
        for j in 0..nv {
            let (col, wcol) = (&jcs[j * m6..(j + 1) * m6], &mut wjs[j * m6..(j + 1) * m6]);
            let qj = qdd_ref[j];
            for c in 0..m6 {
                k0[c] += col[c] * qj;
                wcol[c] = wk[c] * col[c];
            }
        }
        for c in 0..m6 {
            wk[c] *= k0[c];
        }
    }

    /// Torque map `G = [M_A., -J_cA^T]` and `tau0 = M_A. qdd_ref + b_A`.
    #[inline(always)]
    fn torque_map(&mut self, m: &DMatrix<f64>, qdd_ref: &DVector<f64>, nc: usize) {
        let nv = self.nv;
        let sp = &mut self.spaces[nc];
        let na = self.na;
        let (ms, jcs, gs) = (m.as_slice(), sp.jc.as_slice(), sp.g.as_mut_slice());
        let m6 = 6 * nc;
        for (aa, &a) in self.actuated.iter().enumerate() {
            sp.tau0[aa] = self.b[a];
        }
        for j in 0..nv {
            let (mcol, gcol) = (&ms[j * nv..(j + 1) * nv], &mut gs[j * na..(j + 1) * na]);
            let qj = qdd_ref[j];
            for (aa, &a) in self.actuated.iter().enumerate() {
                gcol[aa] = mcol[a];
                sp.tau0[aa] += mcol[a] * qj;
            }
        }
        for (aa, &a) in self.actuated.iter().enumerate() {
            let jcol = &jcs[a * m6..(a + 1) * m6];
            for c in 0..m6 {
                gs[(nv + c) * na + aa] = -jcol[c];
            }
        }
    }

    /// The unreduced problem's cost, equalities and inequalities (after `contact_cost` and
    /// `torque_map`).
    fn assemble_unreduced(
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

    /// The reduced problem of the module doc (after `contact_cost` and `torque_map`) into
    /// `spaces[nc].reduced`; `false` (nothing usable assembled) when the reduction does not
    /// apply: no reduced workspace, a stance foot without its 3 gimbal rows, gimbal axes below
    /// [`GIMBAL_CONDITION_MIN`], or a singular `E_e`.
    ///
    /// Every product runs over contiguous columns (all matrices are column-major): `T_e`'s
    /// column `k` is the map of kept variable `k` into the eliminated ones.
    #[inline(always)]
    fn assemble_reduced(
        &mut self,
        m: &DMatrix<f64>,
        qdd_ref: &DVector<f64>,
        pads: &[PadData],
        stance: &[usize],
        half: [f64; 2],
        torque_limit: f64,
        t: Token,
    ) -> bool {
        let nc = pads.len();
        let (nv, na) = (self.nv, self.na);
        let np = self.passive.len();
        let (passive, b, wq) = (&self.passive, &self.b, &self.wq);
        let sp = &mut self.spaces[nc];
        let ny = sp.ny;
        let QpSpace {
            jc,
            wj,
            wk,
            g,
            tau0,
            reduced,
            ..
        } = sp;
        let Some(rd) = reduced.as_mut() else {
            return false;
        };
        if stance.len() != nc || np < 6 {
            return false;
        }
        let m6 = 6 * nc;
        // Index maps: the base rows for the base accelerations, each stance pad's gimbal rows
        // for its moments.
        rd.elim.clear();
        rd.rows_elim.clear();
        for i in 0..6 {
            rd.elim.push(i);
            rd.rows_elim.push(i);
        }
        for (f, &k) in stance.iter().enumerate() {
            let Some(rows) = self.foot_rows.get(k).copied().flatten() else {
                return false;
            };
            // Gimbal axes in the foot frame: the angular rows of the pad's Jacobian at the
            // gimbal columns.
            let mut w = Matrix3::zeros();
            for (c, &r) in rows.iter().enumerate() {
                for d in 0..3 {
                    w[(d, c)] = jc[(6 * f + 3 + d, passive[r])];
                }
            }
            let norms = w.column(0).norm() * w.column(1).norm() * w.column(2).norm();
            if !(norms > 0.0 && w.determinant().abs() >= GIMBAL_CONDITION_MIN * norms) {
                return false;
            }
            for d in 3..6 {
                rd.elim.push(nv + 6 * f + d);
            }
            rd.rows_elim.extend_from_slice(&rows);
        }
        let (ne, nz) = (rd.ne, rd.nz);
        if rd.elim.len() != ne {
            return false;
        }
        rd.is_elim.fill(false);
        for (a, &i) in rd.elim.iter().enumerate() {
            rd.is_elim[i] = true;
            rd.pos[i] = a;
        }
        rd.kept.clear();
        for i in 0..ny {
            if !rd.is_elim[i] {
                rd.pos[i] = rd.kept.len();
                rd.kept.push(i);
            }
        }
        rd.rows_eq.clear();
        for r in 0..np {
            if !rd.rows_elim.contains(&r) {
                rd.rows_eq.push(r);
            }
        }
        if rd.kept.len() != nz || rd.rows_eq.len() != rd.problem.n_eq() {
            return false;
        }
        let (ms, jcs) = (m.as_slice(), jc.as_slice());
        // E_e e + E_z z + c = 0 (rows: passive velocity index vrow[a]), column by column.
        // `M` is symmetric (CRBA mirrors it exactly): row `i` is the contiguous column `i`.
        for a in 0..ne {
            let i = passive[rd.rows_elim[a]];
            rd.vrow[a] = i;
            rd.cst[a] = b[i] + dot_with(t, &ms[i * nv..(i + 1) * nv], qdd_ref.as_slice());
        }
        {
            let (ees, tes) = (rd.ee.as_mut_slice(), rd.ez.as_mut_slice());
            for j in 0..ny {
                let dst = if rd.is_elim[j] {
                    &mut ees[rd.pos[j] * ne..][..ne]
                } else {
                    &mut tes[rd.pos[j] * ne..][..ne]
                };
                if j < nv {
                    let mcol = &ms[j * nv..][..nv];
                    for (x, &i) in dst.iter_mut().zip(&rd.vrow) {
                        *x = mcol[i];
                    }
                } else {
                    let c = j - nv;
                    for (x, &i) in dst.iter_mut().zip(&rd.vrow) {
                        *x = -jcs[i * m6 + c];
                    }
                }
            }
            tes[nz * ne..][..ne].copy_from_slice(rd.cst.as_slice());
        }
        // [T_e | t_e] = -E_e^-1 [E_z | c]: the (negated) inverse by one pivoted LU, then one
        // product.
        if !rd.block_inverse_neg(nc) {
            rd.einv.fill_with_identity();
            if !lu_solve_neg(&mut rd.ee, &mut rd.perm, &mut rd.einv, &mut rd.cst) {
                return false;
            }
        }
        matmul(
            climb_core::convert::as_faer_mut(&mut rd.te),
            Accum::Replace,
            as_faer(&rd.einv),
            as_faer(&rd.ez),
            1.0,
            Par::Seq,
        );
        let tes = rd.te.as_slice();
        let te_col = |k: usize| &tes[k * ne..(k + 1) * ne];
        // Cost: diag(h_kept) + D^T D, g = D^T d, D = [h_e^1/2 T_e; W_x^1/2 J_c T]. The
        // eliminated accelerations are the base's, `elim[..6] = 0..6`.
        let h_of = |j: usize| -> f64 {
            if j < nv {
                wq[j]
            } else {
                let c = j - nv;
                pads[c / 6].weights.w_f[c % 6]
            }
        };
        for a in 0..ne {
            rd.sh[a] = h_of(rd.elim[a]).sqrt();
        }
        let nd = ne + m6;
        let wjs = wj.as_slice();
        {
            let ds = rd.d.as_mut_slice();
            for k in 0..=nz {
                let tk = te_col(k);
                let dcol: &mut [f64] = if k < nz {
                    &mut ds[k * nd..(k + 1) * nd]
                } else {
                    rd.dv.as_mut_slice()
                };
                for ((x, &s), &t) in dcol[..ne].iter_mut().zip(&rd.sh.as_slice()[..ne]).zip(tk) {
                    *x = s * t;
                }
                let lower = &mut dcol[ne..];
                if k < nz && rd.kept[k] < nv {
                    lower.copy_from_slice(&wjs[rd.kept[k] * m6..][..m6]);
                } else if k < nz {
                    lower.fill(0.0);
                } else {
                    lower.copy_from_slice(wk.as_slice());
                    for (a, &ta) in tk[..6].iter().enumerate() {
                        for (x, &w) in lower.iter_mut().zip(&wjs[a * m6..][..m6]) {
                            *x += w * ta;
                        }
                    }
                }
            }
            // D[n_e.., :] += (W_x^1/2 J_c)[:, base] T_e[base, :].
            if m6 > 0 {
                matmul(
                    faer::MatMut::from_column_major_slice_with_stride_mut(
                        &mut ds[ne..],
                        m6,
                        nz,
                        nd,
                    ),
                    Accum::Add,
                    faer::MatRef::from_column_major_slice(&wjs[..6 * m6], m6, 6),
                    faer::MatRef::from_column_major_slice_with_stride(tes, 6, nz, ne),
                    1.0,
                    Par::Seq,
                );
            }
        }
        let pr = &mut rd.problem;
        // The lower triangle of D^T D, then mirrored (exactly symmetric).
        faer::linalg::matmul::triangular::matmul(
            climb_core::convert::as_faer_mut(&mut pr.h),
            BlockStructure::TriangularLower,
            Accum::Replace,
            as_faer(&rd.d).transpose(),
            BlockStructure::Rectangular,
            as_faer(&rd.d),
            BlockStructure::Rectangular,
            1.0,
            Par::Seq,
        );
        {
            let hs = pr.h.as_mut_slice();
            for j in 0..nz {
                hs[j * nz + j] += h_of(rd.kept[j]);
                // Column j's upper part from row j of the lower triangle (stride n_z; no
                // bounds checks).
                let (left, right) = hs.split_at_mut(j * nz);
                for (x, &v) in right[..j].iter_mut().zip(left[j..].iter().step_by(nz)) {
                    *x = v;
                }
            }
        }
        {
            let ds = rd.d.as_slice();
            for zk in 0..nz {
                let col = &ds[zk * nd..(zk + 1) * nd];
                pr.g[zk] = dot_with(t, col, rd.dv.as_slice());
            }
        }
        // Equalities: the swing legs' gimbal rows over z.
        for e in 0..rd.rows_eq.len() {
            let c0 = passive_row(m, jc, qdd_ref, b, passive[rd.rows_eq[e]], &mut rd.row);
            for a in 0..ne {
                rd.re[a] = rd.row[rd.elim[a]];
            }
            let re = &rd.re.as_slice()[..ne];
            let dot = |v: &[f64]| -> f64 { dot_with(t, v, re) };
            pr.b_eq[e] = -c0 - dot(te_col(nz));
            for zk in 0..nz {
                pr.a_eq[(e, zk)] = rd.row[rd.kept[zk]] + dot(te_col(zk));
            }
        }
        // Torque map over z: G T = G[:, kept] + G[:, elim] T_e, tau0 + G[:, elim] t_e.
        {
            let gs = g.as_slice();
            let ges = rd.ge.as_mut_slice();
            for (a, &j) in rd.elim.iter().enumerate() {
                ges[a * na..(a + 1) * na].copy_from_slice(&gs[j * na..][..na]);
            }
            let gzs = rd.gz.as_mut_slice();
            for (k, &j) in rd.kept.iter().enumerate() {
                gzs[k * na..(k + 1) * na].copy_from_slice(&gs[j * na..][..na]);
            }
            rd.tau0z.copy_from(tau0);
            let tk = te_col(nz);
            for a in 0..ne {
                for (x, &gv) in rd
                    .tau0z
                    .as_mut_slice()
                    .iter_mut()
                    .zip(&ges[a * na..(a + 1) * na])
                {
                    *x += gv * tk[a];
                }
            }
            matmul(
                climb_core::convert::as_faer_mut(&mut rd.gz),
                Accum::Add,
                as_faer(&rd.ge),
                faer::MatRef::from_column_major_slice_with_stride(tes, ne, nz, ne),
                1.0,
                Par::Seq,
            );
        }
        // Inequalities, in the unreduced order: the kept force columns directly, the moments
        // through their rows of T_e.
        let n_in = pr.n_in();
        let ais = pr.a_in.as_mut_slice();
        for (f, pad) in pads.iter().enumerate() {
            let u = contact_wrench_cone_rows(pad.mu, half[0], half[1]);
            let r0 = ROWS_PER_PAD * f;
            let c0 = nv + 6 * f;
            // ut[d] = column d of the cone rows U (17 x 6).
            let mut ut = [[0.0; CWC_ROWS]; 6];
            for (r, row) in u.iter().enumerate() {
                for d in 0..6 {
                    ut[d][r] = row[d];
                }
            }
            // The pad's moments are consecutive among the eliminated variables.
            let a0 = rd.pos[c0 + 3];
            if rd.pos[c0 + 4] != a0 + 1 || rd.pos[c0 + 5] != a0 + 2 {
                return false;
            }
            let tk = te_col(nz);
            for r in 0..CWC_ROWS {
                let moment = ut[3][r] * tk[a0] + ut[4][r] * tk[a0 + 1] + ut[5][r] * tk[a0 + 2];
                pr.b_in[r0 + r] = -pad.pull * ut[2][r] - moment;
            }
            // Rows r0..r0 + 17 = U[:, moments] T_e[moments, :], then the kept force columns.
            let un = [ut[3], ut[4], ut[5]];
            matmul(
                faer::MatMut::from_column_major_slice_with_stride_mut(
                    &mut ais[r0..],
                    CWC_ROWS,
                    nz,
                    n_in,
                ),
                Accum::Replace,
                faer::MatRef::from_column_major_slice(un.as_flattened(), CWC_ROWS, 3),
                faer::MatRef::from_column_major_slice_with_stride(&tes[a0..], 3, nz, ne),
                1.0,
                Par::Seq,
            );
            for k in 0..nz {
                ais[k * n_in + r0 + CWC_ROWS] = 0.0;
            }
            for d in 0..3 {
                let col = &mut ais[rd.pos[c0 + d] * n_in + r0..][..CWC_ROWS];
                for r in 0..CWC_ROWS {
                    col[r] += ut[d][r];
                }
            }
            ais[rd.pos[c0 + 2] * n_in + r0 + CWC_ROWS] = -1.0;
            pr.b_in[r0 + CWC_ROWS] = -pad.max_normal;
        }
        let t0 = ROWS_PER_PAD * nc;
        {
            let gzs = rd.gz.as_slice();
            for zk in 0..nz {
                let src = &gzs[zk * na..(zk + 1) * na];
                let (pos, neg) = ais[zk * n_in + t0..][..2 * na].split_at_mut(na);
                for ((p, m), &v) in pos.iter_mut().zip(neg.iter_mut()).zip(src) {
                    *p = v;
                    *m = -v;
                }
            }
        }
        for aa in 0..na {
            pr.b_in[t0 + aa] = -torque_limit - rd.tau0z[aa];
            pr.b_in[t0 + na + aa] = -torque_limit + rd.tau0z[aa];
        }
        true
    }
}

impl Reduced {
    /// `einv = -E_e^-1` by blocks when the moment block of `E_e` is block diagonal (3 x 3 per
    /// pad: `D_f = -W_f^T`, the pad's gimbal axes, whose conditioning was checked), as it is
    /// when each gimbal carries one pad: with `E_e = [A B; C D]` (`A = M_bb`, 6 x 6) and the
    /// Schur complement `S = A - B D^-1 C` (the base's composite inertia corrected by the foot
    /// links' coupling),
    /// `E_e^-1 = [S^-1, -S^-1 B D^-1; -D^-1 C S^-1, D^-1 + D^-1 C S^-1 B D^-1]`.
    /// `false` (nothing written) when `D` is not block diagonal or a block is singular.
    fn block_inverse_neg(&mut self, nc: usize) -> bool {
        let ee = &self.ee;
        for f in 0..nc {
            for g in 0..nc {
                if f != g
                    && ee
                        .view((6 + 3 * f, 6 + 3 * g), (3, 3))
                        .iter()
                        .any(|&v| v != 0.0)
                {
                    return false;
                }
            }
        }
        let mut s: Matrix6<f64> = ee.fixed_view::<6, 6>(0, 0).into_owned();
        for f in 0..nc {
            let o = 6 + 3 * f;
            let d: Matrix3<f64> = ee.fixed_view::<3, 3>(o, o).into_owned();
            let Some(di) = d.try_inverse() else {
                return false;
            };
            let c: Matrix3x6<f64> = ee.fixed_view::<3, 6>(o, 0).into_owned();
            let b: Matrix6x3<f64> = ee.fixed_view::<6, 3>(0, o).into_owned();
            self.dic[f] = di * c;
            self.bdi[f] = b * di;
            self.di[f] = di;
            s -= b * self.dic[f];
        }
        // -S^-1 by the pivoted LU.
        self.s6.copy_from(&s);
        self.s6inv.fill_with_identity();
        if !lu_solve_neg(
            &mut self.s6,
            &mut self.perm[..6],
            &mut self.s6inv,
            &mut self.cst,
        ) {
            return false;
        }
        let nsi: Matrix6<f64> = self.s6inv.fixed_view::<6, 6>(0, 0).into_owned();
        let e = &mut self.einv;
        e.fixed_view_mut::<6, 6>(0, 0).copy_from(&nsi);
        for f in 0..nc {
            let o = 6 + 3 * f;
            e.fixed_view_mut::<6, 3>(0, o)
                .copy_from(&(-(nsi * self.bdi[f])));
            let dn = self.dic[f] * nsi;
            e.fixed_view_mut::<3, 6>(o, 0).copy_from(&(-dn));
            for g in 0..nc {
                let mut br = dn * self.bdi[g];
                if f == g {
                    br -= self.di[f];
                }
                e.fixed_view_mut::<3, 3>(o, 6 + 3 * g).copy_from(&br);
            }
        }
        true
    }

    /// `y = T z + t` from the reduced solution.
    fn recover(&mut self, y: &mut DVector<f64>) {
        let (nz, ne) = (self.nz, self.ne);
        let tes = self.te.as_slice();
        let acc = &mut self.re.as_mut_slice()[..ne];
        acc.copy_from_slice(&tes[nz * ne..(nz + 1) * ne]);
        for (zk, &j) in self.kept.iter().enumerate() {
            let zv = self.z[zk];
            y[j] = zv;
            for (x, &t) in acc.iter_mut().zip(&tes[zk * ne..(zk + 1) * ne]) {
                *x += t * zv;
            }
        }
        for (a, &j) in self.elim.iter().enumerate() {
            y[j] = acc[a];
        }
    }
}

/// [`DynamicLevel::solve`]'s assembly (`contact_cost`, `torque_map`, `assemble_reduced`) as
/// an operation for [`vectorized`] (its `call` forced inline).
struct Assemble<'a> {
    level: &'a mut DynamicLevel,
    m: &'a DMatrix<f64>,
    qdd_ref: &'a DVector<f64>,
    pads: &'a [PadData],
    stance: &'a [usize],
    half: [f64; 2],
    torque_limit: f64,
    t: Token,
}

impl NullaryFnOnce for Assemble<'_> {
    type Output = bool;
    #[inline(always)]
    fn call(self) -> bool {
        let Self {
            level,
            m,
            qdd_ref,
            pads,
            stance,
            half,
            torque_limit,
            t,
        } = self;
        level.contact_cost(qdd_ref, pads);
        level.torque_map(m, qdd_ref, pads.len());
        level.assemble_reduced(m, qdd_ref, pads, stance, half, torque_limit, t)
    }
}

/// One passive row `M_i. (qdd_ref + dqdd) + b_i - J_c[:, i]^T F_r = 0` of velocity index `i`:
/// its coefficients over `y` into `row[..n_y]`; returns the constant `M_i. qdd_ref + b_i`.
fn passive_row(
    m: &DMatrix<f64>,
    jc: &DMatrix<f64>,
    qdd_ref: &DVector<f64>,
    b: &DVector<f64>,
    i: usize,
    row: &mut DVector<f64>,
) -> f64 {
    let nv = m.ncols();
    let mut c0 = b[i];
    for j in 0..nv {
        let mij = m[(i, j)];
        row[j] = mij;
        c0 += mij * qdd_ref[j];
    }
    for c in 0..jc.nrows() {
        row[nv + c] = -jc[(c, i)];
    }
    c0
}

/// Solves `A X = -B` in place: LU with partial pivoting of the square `A` (factors left in it,
/// row order in `perm`), then `B <- -A^-1 B` column by column (`tmp`: scratch of `n`). `false`
/// when a pivot is below [`PIVOT_MIN`] times the largest entry of `A`.
fn lu_solve_neg(
    a: &mut DMatrix<f64>,
    perm: &mut [usize],
    b: &mut DMatrix<f64>,
    tmp: &mut DVector<f64>,
) -> bool {
    let n = a.nrows();
    let nb = b.ncols();
    let scale = a.amax();
    if !(scale > 0.0 && scale.is_finite()) {
        return false;
    }
    let s = a.as_mut_slice();
    for (k, p) in perm.iter_mut().enumerate().take(n) {
        *p = k;
    }
    for k in 0..n {
        let col = &s[k * n..(k + 1) * n];
        let (mut p, mut best) = (k, col[k].abs());
        for (i, &v) in col.iter().enumerate().skip(k + 1) {
            if v.abs() > best {
                best = v.abs();
                p = i;
            }
        }
        if !(best > PIVOT_MIN * scale) {
            return false;
        }
        if p != k {
            for c in 0..n {
                s.swap(c * n + k, c * n + p);
            }
            perm.swap(k, p);
        }
        let inv = 1.0 / s[k * n + k];
        for x in &mut s[k * n + k + 1..(k + 1) * n] {
            *x *= inv;
        }
        let (left, right) = s.split_at_mut((k + 1) * n);
        let lk = &left[k * n..];
        for c in 0..(n - k - 1) {
            let colc = &mut right[c * n..(c + 1) * n];
            let u = colc[k];
            if u != 0.0 {
                for i in k + 1..n {
                    colc[i] -= lk[i] * u;
                }
            }
        }
    }
    let bs = b.as_mut_slice();
    let t = &mut tmp.as_mut_slice()[..n];
    for j in 0..nb {
        let col = &mut bs[j * n..(j + 1) * n];
        for i in 0..n {
            t[i] = col[perm[i]];
        }
        for k in 0..n {
            let xk = t[k];
            if xk != 0.0 {
                let lk = &s[k * n..(k + 1) * n];
                for i in k + 1..n {
                    t[i] -= lk[i] * xk;
                }
            }
        }
        for k in (0..n).rev() {
            let xk = t[k] / s[k * n + k];
            t[k] = xk;
            if xk != 0.0 {
                let uk = &s[k * n..k * n + k];
                for i in 0..k {
                    t[i] -= uk[i] * xk;
                }
            }
        }
        for (x, &v) in col.iter_mut().zip(t.iter()) {
            *x = -v;
        }
    }
    true
}
