//! # centroidal-planner
//!
//! The one-step CoM trajectory optimisation of Lee, Bandyopadhyay and Sentis (2022), section 3,
//! and its online re-planning after a slip (section 4.2).
//!
//! Work in progress: see issue "centroidal-planner".
#![warn(missing_docs)]
