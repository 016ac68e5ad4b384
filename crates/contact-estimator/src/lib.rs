//! # contact-estimator
//!
//! Slip detection, slippage rate (section 5.1) and estimation of each foot's friction
//! coefficient and magnetic adhesion force by least squares and by the Kalman-filter-like
//! method of section 4.1.
//!
//! Work in progress: see issue "contact-estimator".
#![warn(missing_docs)]
