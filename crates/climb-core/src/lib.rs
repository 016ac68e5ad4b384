//! # climb-core
//!
//! The foundation of the `climb` workspace: everything the model, planner, estimator,
//! controller and simulator share.
//!
//! - [`spatial`]: rigid transforms (`Se3`), spatial motion and force vectors, spatial inertia,
//!   skew-symmetric matrices and quaternion utilities, in Pinocchio's `[linear; angular]` order.
//! - [`spline`]: the cubic Hermite spline of the paper's appendix 8.1 and piecewise curves.
//! - [`cone`]: linearised friction pyramids (eq. 6/26), the rectangular contact wrench cone
//!   (Caron et al. 2015) used by eq. 4, the exact second-order cone test and the weighted inverse
//!   of appendix 8.2.
//! - [`pinv`]: damped pseudo-inverse and null-space projector for task hierarchies (eqs. 2-3).
//! - [`quadratic`]: exact bounds of `a t^2 + b t + c` on `[0, T]`, the ingredient of
//!   Proposition 1.
//! - [`qp`]: one quadratic-program type and two interchangeable solvers (a dense
//!   Goldfarb-Idnani dual active-set solver and a clarabel backend), plus a fixed-size
//!   allocation-free solver for a few variables ([`qp::SmallQpSolver`], the planner's QP 15).
//! - [`filter`]: first-order low-pass filter.
//! - [`convert`]: the single place where nalgebra, faer and clarabel matrices are converted.
//!
//! Conventions (frames, units, orderings) are documented once in `docs/conventions.md`.
//!
//! The crates whose types the API takes and returns are re-exported: [`nalgebra`] (everywhere),
//! [`faer`] and [`clarabel`] (the [`convert`] and [`qp`] modules), so a dependent crate needs
//! no version-matched dependency of its own.
#![warn(missing_docs)]

pub use clarabel;
pub use faer;
pub use nalgebra;

pub mod cone;
pub mod convert;
pub mod error;
pub mod filter;
pub mod linalg;
pub mod pinv;
pub mod qp;
pub mod quadratic;
pub mod spatial;
pub mod spline;

pub use error::CoreError;
