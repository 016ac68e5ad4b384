//! Least-squares estimate of `theta = [mu, mu f_m]` over a window (eqs. 18-19).
//!
//! # Derivation
//!
//! With `theta = [theta_0, theta_1] = [mu, mu f_m]` (see [`crate::params`]), eq. 18 is the
//! linear least-squares problem
//!
//! ```text
//! min_theta  sum_t ( f_t(t) - theta_0 f_z(t) - theta_1 )^2.
//! ```
//!
//! Setting the gradient to zero gives the normal equations
//!
//! ```text
//! [ sum f_z^2   sum f_z ] [theta_0]   [ sum f_z f_t ]
//! [ sum f_z     T       ] [theta_1] = [ sum f_t     ]
//! ```
//!
//! which are eq. 19 with its two rows swapped and its unknown vector read as
//! `[mu, mu f_m]` (the paper labels the second unknown `f_m`, but `theta_1` multiplies `1`, not
//! `mu`). The determinant is `T S_zz` with `S_zz = sum (f_z - mean f_z)^2`: the system is
//! singular exactly when the normal force is constant over the window. We solve it in centred
//! form, `theta_0 = S_zt / S_zz`, `theta_1 = mean f_t - theta_0 mean f_z`, which is the same
//! solution without the cancellation of raw sums of squares.

use crate::EstimatorError;
use crate::params::{ContactParameters, ParameterBounds, Theta};
use crate::window::{ForceSample, WindowStats};
use nalgebra::Vector2;

/// Result of [`least_squares()`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeastSquaresEstimate {
    /// Unconstrained minimiser `theta = [mu, mu f_m]` (dimensionless, N).
    pub theta: Theta,
    /// `theta` clamped to the bounds and converted to `(mu, f_m)`; always physical.
    pub parameters: ContactParameters,
    /// Whether clamping changed `theta`.
    pub clamped: bool,
    /// Root-mean-square residual `sqrt(mean (f_t - theta_0 f_z - theta_1)^2)` of the
    /// unconstrained fit, N.
    pub rms_residual: f64,
    /// Number of samples used.
    pub samples: usize,
}

/// Solves eq. 19 (in the centred form of the [module docs](self)) over `samples`.
///
/// `min_f_z_std` (N) is the smallest standard deviation of `f_z` over the window for which
/// `mu` and `f_m` are considered separately observable.
///
/// ```
/// use contact_estimator::{ForceSample, ParameterBounds, least_squares};
///
/// // Noise-free samples of mu = 0.3, f_m = 20 N: f_t = 0.3 (f_z + 20).
/// let samples: Vec<ForceSample> =
///     (0..15).map(|k| ForceSample { f_z: k as f64, f_t: 0.3 * (k as f64 + 20.0) }).collect();
/// let est = least_squares(&samples, 0.1, &ParameterBounds::default()).unwrap();
/// assert!((est.parameters.mu - 0.3).abs() < 1e-12);
/// assert!((est.parameters.f_m - 20.0).abs() < 1e-10);
/// assert!((est.theta.mu_f_m() - 6.0).abs() < 1e-11); // theta_1 = mu f_m
/// ```
///
/// # Errors
/// - [`EstimatorError::TooFewSamples`] for fewer than 2 samples;
/// - [`EstimatorError::NonFinite`] (`index` = sample index, `what = "force sample"`) for a NaN
///   or infinite sample;
/// - [`EstimatorError::ConstantNormalForce`] when the `f_z` standard deviation is below
///   `min_f_z_std` (or the arithmetic overflows).
pub fn least_squares(
    samples: &[ForceSample],
    min_f_z_std: f64,
    bounds: &ParameterBounds,
) -> Result<LeastSquaresEstimate, EstimatorError> {
    if samples.len() < 2 {
        return Err(EstimatorError::TooFewSamples {
            got: samples.len(),
            needed: 2,
        });
    }
    if let Some(index) = samples
        .iter()
        .position(|s| !(s.f_t.is_finite() && s.f_z.is_finite()))
    {
        return Err(EstimatorError::NonFinite {
            foot: String::new(),
            what: "force sample",
            index,
        });
    }
    let stats = WindowStats::from_samples(samples);
    let theta = solve_stats(&stats, min_f_z_std)?;
    let mut ss = 0.0;
    for s in samples {
        let r = s.f_t - theta.0[0] * s.f_z - theta.0[1];
        ss += r * r;
    }
    let (parameters, clamped) = bounds.to_parameters(theta);
    Ok(LeastSquaresEstimate {
        theta,
        parameters,
        clamped,
        rms_residual: (ss / samples.len() as f64).sqrt(),
        samples: samples.len(),
    })
}

/// The unconstrained least-squares `theta` from window statistics.
///
/// # Errors
/// [`EstimatorError::TooFewSamples`] for `n < 2`, [`EstimatorError::ConstantNormalForce`] when
/// the `f_z` standard deviation is below `min_f_z_std` or the solution is not finite.
pub fn solve_stats(stats: &WindowStats, min_f_z_std: f64) -> Result<Theta, EstimatorError> {
    if stats.n < 2 {
        return Err(EstimatorError::TooFewSamples {
            got: stats.n,
            needed: 2,
        });
    }
    let std = stats.std_f_z();
    // `!(std >= min)` also catches NaN; `s_zz > 0` guards min_f_z_std = 0.
    if !(std >= min_f_z_std && stats.s_zz > 0.0) {
        return Err(EstimatorError::ConstantNormalForce {
            std,
            min: min_f_z_std,
        });
    }
    let t0 = stats.s_zt / stats.s_zz;
    let t1 = stats.mean_f_t - t0 * stats.mean_f_z;
    if !(t0.is_finite() && t1.is_finite()) {
        return Err(EstimatorError::ConstantNormalForce {
            std,
            min: min_f_z_std,
        });
    }
    Ok(Theta(Vector2::new(t0, t1)))
}
