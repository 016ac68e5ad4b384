//! QP 15 / 24 solved by clarabel (interior point), the reference for the dense solver.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

/// `min 1/2 |x|^2 s.t. G x + d >= 0` with clarabel; `None` unless clarabel reports `Solved`.
/// Returns `x` and the interior-point iterations. Allocates.
pub(crate) fn solve(g: &[[f64; 3]], d: &[f64]) -> Option<([f64; 3], usize)> {
    let m = g.len();
    let p = CscMatrix::new(3, 3, vec![0, 1, 2, 3], vec![0, 1, 2], vec![1.0; 3]);
    // clarabel: A x + s = b, s >= 0  <=>  -G x + s = d
    let mut colptr = Vec::with_capacity(4);
    let mut rowval = Vec::with_capacity(3 * m);
    let mut nzval = Vec::with_capacity(3 * m);
    colptr.push(0);
    for c in 0..3 {
        for (r, row) in g.iter().enumerate() {
            if row[c] != 0.0 {
                rowval.push(r);
                nzval.push(-row[c]);
            }
        }
        colptr.push(rowval.len());
    }
    let a = CscMatrix::new(m, 3, colptr, rowval, nzval);
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-12)
        .tol_gap_rel(1e-12)
        .tol_feas(1e-12)
        .build()
        .ok()?;
    let cones = [SupportedConeT::NonnegativeConeT(m)];
    let mut solver = DefaultSolver::new(&p, &[0.0; 3], &a, d, &cones, settings).ok()?;
    solver.solve();
    let sol = &solver.solution;
    if sol.status != SolverStatus::Solved {
        return None;
    }
    Some(([sol.x[0], sol.x[1], sol.x[2]], sol.iterations as usize))
}
