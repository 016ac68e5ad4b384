//! Quadratic programs: one problem type, two interchangeable solvers behind one trait.
//!
//! The problem ([`QpProblem`]) is
//!
//! ```text
//! minimise    1/2 x^T H x + g^T x
//! subject to  A_eq x  = b_eq
//!             A_in x >= b_in
//!             lb <= x <= ub            (entries may be -inf / +inf when absent)
//! ```
//!
//! with `H` symmetric positive (semi-)definite. This is the form of the paper's CoM planning QP
//! (section 3.2, eqs. 12-15: `min ||x||^2 s.t. D_stack x >= d_stack`, solved by QuadProg++) and
//! of the whole-body controller's QP (eq. 4).
//!
//! Solvers implement [`QpSolver`]:
//! - [`DenseQpSolver`]: Goldfarb & Idnani's dual active-set method (Math. Programming 27, 1983),
//!   the algorithm behind QuadProg++, written here for tiny dense problems: preallocated,
//!   allocation-free per solve, with a warm start from the previous active set. `H` must be
//!   positive definite.
//! - [`ClarabelQpSolver`]: the interior-point solver clarabel, for general and larger problems
//!   (allows a positive semi-definite `H`).
//!
//! For a handful of variables known at compile time and inequality rows only, [`SmallQpSolver`]
//! (module [`small`]) runs the same dual method on stack arrays, with rows given as
//! `&[[f64; N]]` (no copy into a [`QpProblem`]), an unchecked fast path and an exact row
//! pruning: the solver of the planner's QP 15 / 24.
//!
//! Bad input (wrong sizes, NaN, infinities outside the bounds) is an `Err(CoreError)`; the
//! solver's outcome is a [`QpStatus`] value inside an `Ok(QpOutput)`.
//!
//! ```
//! use climb_core::qp::{DenseQpSolver, QpProblem, QpSolver, QpStatus};
//! use nalgebra::DVector;
//! // min 1/2 ||x||^2  s.t.  x0 + x1 >= 1
//! let mut p = QpProblem::new(2, 0, 1);
//! p.a_in[(0, 0)] = 1.0;
//! p.a_in[(0, 1)] = 1.0;
//! p.b_in[0] = 1.0;
//! let mut solver = DenseQpSolver::new(2, 0, 1);
//! let mut x = DVector::zeros(2);
//! let out = solver.solve(&p, &mut x).unwrap();
//! assert_eq!(out.status, QpStatus::Solved);
//! assert!((x[0] - 0.5).abs() < 1e-12 && (x[1] - 0.5).abs() < 1e-12);
//! ```

mod clarabel;
mod dense;
mod problem;
pub mod small;

pub use self::clarabel::{ClarabelQpSettings, ClarabelQpSolver};
pub use self::dense::{DenseQpSettings, DenseQpSolver};
pub use self::problem::QpProblem;
pub use self::small::{SmallQpOutput, SmallQpSolver, SmallQpStatus};

use crate::CoreError;
use nalgebra::DVector;

/// One constraint of a [`QpProblem`], by kind and row/variable index.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum QpConstraint {
    /// Row `i` of `A_eq x = b_eq`.
    Eq(usize),
    /// Row `i` of `A_in x >= b_in`.
    Ineq(usize),
    /// Lower bound `lb[i] <= x[i]`.
    Lower(usize),
    /// Upper bound `x[i] <= ub[i]`.
    Upper(usize),
}

/// Outcome of a QP solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum QpStatus {
    /// An optimal solution was found (within the solver's tolerance); `x` holds it.
    Solved,
    /// The constraints have no common point.
    ///
    /// `constraint` is the constraint the solver could not satisfy and `violation > 0` a measure
    /// of by how much (see each solver's documentation for the precise meaning). The dense
    /// solver leaves its last (infeasible) iterate in `x`; clarabel leaves `x` unchanged.
    Infeasible {
        /// The most violated constraint (dense solver) or the constraint with the largest
        /// weight in the infeasibility certificate (clarabel).
        constraint: QpConstraint,
        /// How much it is violated, in the units of that constraint's right-hand side.
        violation: f64,
    },
    /// The iteration limit was reached before a solution or an infeasibility proof.
    MaxIterations,
    /// The solver failed numerically (or, for clarabel, found the problem unbounded, which is
    /// only possible for a singular `H`).
    NumericalError,
}

impl QpStatus {
    /// `true` for [`QpStatus::Solved`].
    #[must_use]
    pub fn is_solved(&self) -> bool {
        matches!(self, QpStatus::Solved)
    }

    /// `true` for [`QpStatus::Infeasible`].
    #[must_use]
    pub fn is_infeasible(&self) -> bool {
        matches!(self, QpStatus::Infeasible { .. })
    }
}

/// Result of [`QpSolver::solve`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QpOutput {
    /// The outcome.
    pub status: QpStatus,
    /// `1/2 x^T H x + g^T x` at the returned `x` (NaN when the solver has no meaningful iterate,
    /// e.g. clarabel on an infeasible problem).
    pub objective: f64,
    /// Iterations used (active-set changes for the dense solver, interior-point iterations for
    /// clarabel).
    pub iterations: usize,
}

/// A QP solver: solves a [`QpProblem`] into a caller-provided `x`.
pub trait QpSolver {
    /// Solves `problem`, writing the solution into `x` (resized to `problem.n()` if needed,
    /// which allocates only then).
    ///
    /// # Errors
    /// [`CoreError::DimensionMismatch`] or [`CoreError::NonFinite`] when the problem fails
    /// [`QpProblem::validate`]; solver-specific errors are documented on each solver.
    fn solve(&mut self, problem: &QpProblem, x: &mut DVector<f64>) -> Result<QpOutput, CoreError>;
}
