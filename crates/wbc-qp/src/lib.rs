//! # wbc-qp
//!
//! Whole-body locomotion controller for climbing (section 2.2 of Lee et al. 2022): a kinematic
//! task hierarchy (eqs. 2-3), a dynamic QP (eq. 4) with magnetic reaction forces, the four-phase
//! state machine and online QP-weight adaptation from the slippage rate (section 5, eq. 25).
//!
//! Not started yet: this crate will follow the model, planner, estimator and simulator.
#![warn(missing_docs)]
