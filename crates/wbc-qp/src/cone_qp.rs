//! The exact second-order friction cone variant of the dynamic QP (ours; the paper uses the
//! pyramid): the reduced problem of [`crate::dynamics`] with each pad's four pyramid rows
//! replaced by `||(F_c,x, F_c,y)|| <= mu F_c,z`, `F_c = F_r - F_m`, and every other row kept
//! (unilaterality, centre of pressure, yaw torque, maximum normal force, torque limits).
//! Solved by clarabel, which builds its solver per call (this variant allocates; it is the
//! reference and study path, not the 1 kHz fast path).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use climb_core::convert::{to_csc, to_csc_upper};
use climb_core::qp::{QpConstraint, QpStatus};
use nalgebra::DMatrix;

use crate::dynamics::{DynFailure, DynamicLevel, PadData, ROWS_PER_PAD};

/// Is inequality row `r` of a pad block one of the four pyramid friction rows (1-4)?
fn is_pyramid_row(r: usize) -> bool {
    (1..=4).contains(&r)
}

/// Assembles the reduced QP and solves it with second-order friction cones.
pub(crate) fn solve_cone(
    dynamic: &mut DynamicLevel,
    m: &DMatrix<f64>,
    qdd_ref: &nalgebra::DVector<f64>,
    pads: &[PadData],
    half: [f64; 2],
    torque_limit: f64,
) -> Result<usize, DynFailure> {
    dynamic.assemble(m, qdd_ref, pads, half, torque_limit);
    let nc = pads.len();
    let sp = &mut dynamic.spaces[nc];
    sp.used_reduced = false;
    let p = &sp.problem;
    let (ny, n_eq, n_in) = (sp.ny, p.n_eq(), p.n_in());
    let nf0 = ny - 6 * nc;
    // Linear rows (A y >= b becomes -A y + s = -b, s >= 0), then one SOC3 per pad.
    let linear: Vec<usize> = (0..n_in)
        .filter(|&i| i >= ROWS_PER_PAD * nc || !is_pyramid_row(i % ROWS_PER_PAD))
        .collect();
    let rows = n_eq + linear.len() + 3 * nc;
    let mut a = DMatrix::zeros(rows, ny);
    let mut b = vec![0.0; rows];
    for r in 0..n_eq {
        for j in 0..ny {
            a[(r, j)] = p.a_eq[(r, j)];
        }
        b[r] = p.b_eq[r];
    }
    for (r, &i) in linear.iter().enumerate() {
        for j in 0..ny {
            a[(n_eq + r, j)] = -p.a_in[(i, j)];
        }
        b[n_eq + r] = -p.b_in[i];
    }
    for (f, pad) in pads.iter().enumerate() {
        let r0 = n_eq + linear.len() + 3 * f;
        let c0 = nf0 + 6 * f;
        // s = (mu (F_r,z + pull), F_r,x, F_r,y) = b - A y.
        a[(r0, c0 + 2)] = -pad.mu;
        b[r0] = pad.mu * pad.pull;
        a[(r0 + 1, c0)] = -1.0;
        a[(r0 + 2, c0 + 1)] = -1.0;
    }
    let mut cones = vec![
        SupportedConeT::ZeroConeT(n_eq),
        SupportedConeT::NonnegativeConeT(linear.len()),
    ];
    cones.extend((0..nc).map(|_| SupportedConeT::SecondOrderConeT(3)));
    let pm: CscMatrix<f64> = to_csc_upper(&p.h);
    let am = to_csc(&a);
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-9)
        .tol_gap_rel(1e-9)
        .tol_feas(1e-9)
        .presolve_enable(false)
        .build()
        .map_err(|_| DynFailure::Qp(QpStatus::NumericalError))?;
    let Ok(mut solver) = DefaultSolver::new(&pm, p.g.as_slice(), &am, &b, &cones, settings) else {
        return Err(DynFailure::Qp(QpStatus::NumericalError));
    };
    solver.solve();
    let sol = &solver.solution;
    match sol.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            sp.y.as_mut_slice().copy_from_slice(&sol.x);
            Ok(sol.iterations as usize)
        }
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            Err(DynFailure::Qp(QpStatus::Infeasible {
                constraint: QpConstraint::Ineq(0),
                violation: f64::NAN,
            }))
        }
        SolverStatus::MaxIterations | SolverStatus::MaxTime => {
            Err(DynFailure::Qp(QpStatus::MaxIterations))
        }
        _ => Err(DynFailure::Qp(QpStatus::NumericalError)),
    }
}
