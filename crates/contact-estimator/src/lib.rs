//! # contact-estimator
//!
//! Slip detection, slippage rate (section 5.1) and estimation of each foot's friction
//! coefficient `mu` and magnetic adhesion force `f_m` (section 4.1, 6.2) by least squares
//! (eqs. 18-19) and by the Kalman-filter-like method (eqs. 20-21), for any number of named
//! feet, run every control tick.
//!
//! ## The problem
//!
//! For a slipping foot the measured force in the contact frame `C`, `f_C = [f_x, f_y, f_z]`
//! (N; `f_z` the net reaction, contact normal force minus magnet pull), gives the tangential
//! force `f_t = sqrt(f_x^2 + f_y^2)` (eq. 16), modelled as `f_t = mu (f_z + f_m)` (eq. 17),
//! i.e. linear in `theta = [mu, mu f_m]`:
//!
//! ```text
//! f_t = theta_0 f_z + theta_1,      mu = theta_0,   f_m = theta_1 / theta_0.
//! ```
//!
//! Over a sliding window of the last `T` samples (default 15):
//! - [`least_squares()`]: the minimiser of eq. 18, via the normal equations of eq. 19 (see
//!   [`least_squares`](mod@least_squares) for the derivation and the paper's row swap);
//! - [`KalmanEstimator`]: eq. 21 with the time-varying `H_k = [f_z(t) 1]` of each window sample
//!   (eq. 20), `Q = diag(4e-6, 0.01)`, `R = 0.25 I`, computed in information form in O(1).
//!
//! Estimates are clamped to physical bounds ([`ParameterBounds`]); a window whose normal force
//! does not vary is flagged ([`KalmanStatus::Unobservable`],
//! [`EstimatorError::ConstantNormalForce`]) and the prior is kept.
//!
//! ## Modules
//! - [`slip`]: filtered foot velocity, slip state with explicit debounce/reset rules, `alpha_s`.
//! - [`window`]: force samples and the fixed-size ring buffer.
//! - [`least_squares`](mod@least_squares), [`kalman`]: the two estimators.
//! - [`acceptance`]: optional acceptance / re-plan policy (the authors').
//! - [`estimator`]: the per-foot pipeline over named feet ([`ContactEstimator`]).
//! - [`params`]: `(mu, f_m)`, `theta`, bounds.
//!
//! Nothing on the update path allocates (checked by `tests/allocation.rs`). See
//! `docs/estimator.md` for the synthetic study and the design choices.
//!
//! ```
//! use contact_estimator::{ContactEstimator, EstimatorSettings, FootInput, ContactMode};
//! use contact_estimator::nalgebra::Vector3;
//!
//! let mut est = ContactEstimator::try_new(EstimatorSettings::default(), &["AL", "AR"]).unwrap();
//! let ar = est.foot_id("AR").unwrap();
//! let input = FootInput {
//!     v_C: Vector3::new(0.02, 0.0, 0.0), // sliding at 2 cm/s
//!     f_C: Vector3::new(3.0, 0.0, 10.0),
//!     mode: ContactMode::STANCE,
//! };
//! let out = est.update(ar, &input).unwrap();
//! assert!(out.slip.slipping && out.slip.alpha_s > 1.0);
//! ```
//!
//! ## Dependencies re-exported
//! Inputs are [`nalgebra`] vectors; `nalgebra` and [`climb_core`] are re-exported
//! (`contact_estimator::nalgebra`, `contact_estimator::climb_core`) so that a dependent crate
//! needs no version-matched dependency of its own. `examples/slip_event.rs` runs a synthetic
//! slip event through the estimator.
#![warn(missing_docs)]
// Monogram names (`v_C`, `f_C`: quantity, expressed-in frame), per docs/conventions.md.
#![allow(non_snake_case)]

pub mod acceptance;
pub mod error;
pub mod estimator;
pub mod kalman;
pub mod least_squares;
pub mod params;
pub mod slip;
pub mod window;

pub use climb_core;
pub use nalgebra;

pub use acceptance::{AcceptanceGate, AcceptanceSettings, Decision, ReplanRule};
pub use error::EstimatorError;
pub use estimator::{
    ContactEstimator, EstimationStatus, EstimatorSettings, FootInput, FootOutput, FootState,
};
pub use kalman::{KalmanEstimator, KalmanSettings, KalmanStatus};
pub use least_squares::{LeastSquaresEstimate, least_squares};
pub use params::{ContactParameters, ParameterBounds, Theta};
pub use slip::{
    ContactMode, SlipDetector, SlipEndReason, SlipEvent, SlipOutput, SlipSettings, SpeedMeasure,
    VelocityFilter, slippage_rate,
};
pub use window::{ForceSample, ForceWindow, WindowStats};
