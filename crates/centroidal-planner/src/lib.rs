//! # centroidal-planner
//!
//! The one-step CoM trajectory optimisation of Lee, Bandyopadhyay and Sentis (2022), section 3,
//! and its online re-planning after a slip (section 4.2), for climbing robots with magnetic
//! feet, any number of feet and non-coplanar contacts.
//!
//! ## The problem
//! Given the contact set of a step (foot positions `p_i`, contact orientations `R_i`, friction
//! coefficients `mu_i`, magnet forces `f_m,i`), the swing foot and its displacement, the initial
//! and goal CoM `p_a`, `p_b` and the durations `T1, T2, T3`, the CoM follows three cubic
//! Hermite pieces (Table 1): pre-swing `p_a -> p_1`, swing with constant acceleration
//! `alpha d`, post-swing with constant acceleration `beta d` to `p_b` at rest, with
//! `alpha = gamma* beta` (eq. 11). Contact forces are the weighted inverse of appendix 8.2
//! applied to the centroidal dynamics (eqs. 7, 9); requiring them inside the friction pyramid
//! (eq. 6) over the whole swing and post-swing phases is, by Proposition 1, a finite set of
//! linear inequalities `D_x x + d_x >= 0` (eq. 14) in `x = beta d`, and the plan is
//!
//! ```text
//! min |x|^2  s.t.  D_x x + d_x >= 0          (QP 15)
//! ```
//!
//! solved here by `climb_core`'s fixed-size allocation-free Goldfarb-Idnani solver
//! (`climb_core::qp::SmallQpSolver<3>`).
//!
//! ## Entry points
//! - [`Planner::plan`]: section 3; [`Planner::replan_pre_swing`], [`Planner::replan_swing`]:
//!   section 4.2 (Table 2, eqs. 22-24, re-derived).
//! - [`ClimbPlan`]: `alpha, beta, d`, knots, CoM and contact forces at any time, exact
//!   friction margins per foot and phase (pre-swing verified too).
//! - [`baseline`]: a direct-transcription planner (Ponton et al. 2018 style) with clarabel,
//!   the comparison of the paper's Table 3.
//! - [`StepProblem::from_json`]: the JSON step format of `docs/step-input.md`.
//!
//! Frames and units follow `docs/conventions.md`: positions in `W` (m), contact forces in each
//! foot's contact frame `C` (z out of the surface, into the robot), magnet pull `(0, 0, -f_m)`
//! in `C`. The decisions on the paper's ambiguities are in `docs/planner.md`.
//!
//! ## Dependencies re-exported
//! Positions, forces and rotations are [`nalgebra`] types and the plan's pieces are
//! [`climb_core`] splines; both crates are re-exported (`centroidal_planner::nalgebra`,
//! `centroidal_planner::climb_core`). `examples/plan_step.rs` plans a step file.
#![warn(missing_docs)]

pub use climb_core;
pub use nalgebra;

pub mod baseline;
mod clarabel_qp;
pub mod error;
mod output;
mod phase;
mod plan;
mod planner;
mod poly;
mod problem;

pub use error::PlannerError;

/// The README's quick start, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
pub struct ReadmeDoctests;
pub use climb_core::spline::HermitePiece3;
pub use output::PlanOutput;
pub use phase::{Phase, friction_pyramid};
pub use plan::{ClimbPlan, CoMTrajectory, Infeasibility, Knot, Knots, PlanKind, PlanStatus};
pub use planner::{
    Constraints, Planner, PlannerSettings, PreSwingCheck, QpBackend, RowTag, SwingBounds,
    SwingMomentArm, gamma_star,
};
pub use problem::{
    DEFAULT_GRAVITY, FootContact, FootInput, PhaseDurations, StepInput, StepProblem,
};
