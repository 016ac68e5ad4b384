//! Clarabel backend for [`QpProblem`].

use super::{QpConstraint, QpOutput, QpProblem, QpSolver, QpStatus};
use crate::CoreError;
use crate::convert;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{DMatrix, DVector};

/// Settings of [`ClarabelQpSolver`] (a subset of clarabel's `DefaultSettings`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClarabelQpSettings {
    /// Maximum interior-point iterations. Default `200` (clarabel's default).
    pub max_iterations: u32,
    /// Absolute and relative duality-gap and feasibility tolerances. Default `1e-10`
    /// (clarabel's default is `1e-8`; tighter so that solutions match the dense solver to
    /// `1e-6` on degenerate problems).
    pub tolerance: f64,
    /// Print clarabel's log. Default `false`.
    pub verbose: bool,
}

impl Default for ClarabelQpSettings {
    fn default() -> Self {
        Self {
            max_iterations: 200,
            tolerance: 1e-10,
            verbose: false,
        }
    }
}

/// Solves [`QpProblem`]s with the interior-point solver clarabel.
///
/// The problem is mapped to clarabel's `min 1/2 x^T P x + q^T x, A x + s = b, s in K` with
/// `P = triu(H)`, `q = g` and the rows, in this order,
/// `[A_eq; -A_in; -I (finite lb); I (finite ub)]`, `b = [b_eq; -b_in; -lb; ub]`,
/// `K = {0}^{n_eq} x R_+^{rest}`. Infinite bounds are left out.
///
/// Each solve builds clarabel's data and solver afresh (it allocates): use it for general and
/// larger problems, and as the reference for [`super::DenseQpSolver`].
///
/// On primal infeasibility clarabel returns a certificate `z >= 0` (on the inequality rows)
/// with `A^T z = 0` and `b^T z < 0`. [`QpStatus::Infeasible`] then names the row with the
/// largest certificate weight `|z_i|`, and `violation = -b^T z / |z_i|`: the amount by which the
/// certificate's non-negative combination of constraints, scaled so that row `i` has weight 1,
/// is contradictory. `x` is left unchanged in that case (clarabel has no primal iterate).
#[derive(Debug, Clone, Default)]
pub struct ClarabelQpSolver {
    settings: ClarabelQpSettings,
}

impl ClarabelQpSolver {
    /// A solver with default settings.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// A solver with explicit settings.
    #[must_use]
    pub fn with_settings(settings: ClarabelQpSettings) -> Self {
        Self { settings }
    }

    /// The settings.
    #[must_use]
    pub fn settings(&self) -> &ClarabelQpSettings {
        &self.settings
    }

    fn clarabel_settings(&self) -> Result<DefaultSettings<f64>, CoreError> {
        let t = self.settings.tolerance;
        if !(t > 0.0 && t.is_finite()) {
            return Err(CoreError::InvalidParameter {
                name: "clarabel.tolerance",
                value: t,
                reason: "must be positive and finite",
            });
        }
        DefaultSettingsBuilder::default()
            .max_iter(self.settings.max_iterations)
            .verbose(self.settings.verbose)
            .tol_gap_abs(t)
            .tol_gap_rel(t)
            .tol_feas(t)
            .presolve_enable(false)
            .build()
            .map_err(|_| CoreError::InvalidParameter {
                name: "clarabel.settings",
                value: t,
                reason: "rejected by clarabel's settings validation",
            })
    }
}

impl QpSolver for ClarabelQpSolver {
    fn solve(&mut self, p: &QpProblem, x: &mut DVector<f64>) -> Result<QpOutput, CoreError> {
        p.validate()?;
        let settings = self.clarabel_settings()?;
        let (n, ne, ni) = (p.n(), p.n_eq(), p.n_in());
        if x.len() != n {
            *x = DVector::zeros(n);
        }
        // Row map: which QpConstraint each clarabel row is.
        let mut rows: Vec<QpConstraint> = (0..ne)
            .map(QpConstraint::Eq)
            .chain((0..ni).map(QpConstraint::Ineq))
            .collect();
        rows.extend(
            (0..n)
                .filter(|&i| p.lb[i].is_finite())
                .map(QpConstraint::Lower),
        );
        rows.extend(
            (0..n)
                .filter(|&i| p.ub[i].is_finite())
                .map(QpConstraint::Upper),
        );
        let m = rows.len();
        let mut a = DMatrix::zeros(m, n);
        let mut b = DVector::zeros(m);
        for (r, c) in rows.iter().enumerate() {
            match *c {
                QpConstraint::Eq(i) => {
                    a.row_mut(r).copy_from(&p.a_eq.row(i));
                    b[r] = p.b_eq[i];
                }
                QpConstraint::Ineq(i) => {
                    a.row_mut(r).copy_from(&(-p.a_in.row(i)));
                    b[r] = -p.b_in[i];
                }
                QpConstraint::Lower(i) => {
                    a[(r, i)] = -1.0;
                    b[r] = -p.lb[i];
                }
                QpConstraint::Upper(i) => {
                    a[(r, i)] = 1.0;
                    b[r] = p.ub[i];
                }
            }
        }
        let pm = convert::to_csc_upper(&p.h);
        let am = convert::to_csc(&a);
        let mut cones = Vec::with_capacity(2);
        if ne > 0 {
            cones.push(SupportedConeT::ZeroConeT(ne));
        }
        if m > ne {
            cones.push(SupportedConeT::NonnegativeConeT(m - ne));
        }
        let Ok(mut solver) =
            DefaultSolver::new(&pm, p.g.as_slice(), &am, b.as_slice(), &cones, settings)
        else {
            // The data passed validate(), so clarabel refusing it is a numerical failure.
            return Ok(QpOutput {
                status: QpStatus::NumericalError,
                objective: f64::NAN,
                iterations: 0,
            });
        };
        solver.solve();
        let sol = &solver.solution;
        let iterations = sol.iterations as usize;
        let status = match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
                x.as_mut_slice().copy_from_slice(&sol.x);
                QpStatus::Solved
            }
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                let z = &sol.z;
                let (mut k, mut zmax) = (0, 0.0);
                for (i, zi) in z.iter().enumerate() {
                    if zi.abs() > zmax {
                        zmax = zi.abs();
                        k = i;
                    }
                }
                let btz: f64 = b.iter().zip(z).map(|(bi, zi)| bi * zi).sum();
                QpStatus::Infeasible {
                    constraint: rows.get(k).copied().unwrap_or(QpConstraint::Ineq(0)),
                    violation: if zmax > 0.0 { -btz / zmax } else { f64::NAN },
                }
            }
            SolverStatus::MaxIterations | SolverStatus::MaxTime => {
                x.as_mut_slice().copy_from_slice(&sol.x);
                QpStatus::MaxIterations
            }
            _ => QpStatus::NumericalError,
        };
        let objective = if status.is_solved() || status == QpStatus::MaxIterations {
            p.objective(x)
        } else {
            f64::NAN
        };
        Ok(QpOutput {
            status,
            objective,
            iterations,
        })
    }
}
