//! Kalman-filter-like estimator of `theta = [mu, mu f_m]` (eqs. 20-21).
//!
//! # Model (eq. 20, with the typo fixed)
//!
//! ```text
//! theta_k = theta_{k-1} + w_k,        w_k ~ N(0, Q)
//! z_k     = H_k theta_k + v_k,        v_k ~ N(0, r I_T)
//! z_k = [f_t(t_k - T + 1), ..., f_t(t_k)]^T,   H_k = [f_z(t_k - T + 1) 1; ...; f_z(t_k) 1]
//! ```
//!
//! `H_k` is built from the measured normal force of *each* sample of the window (the paper's
//! eq. 20 repeats `f_z(t_k - T + 1)` in every row, a typo; the authors' code uses each sample).
//!
//! # Update (eq. 21) in information form
//!
//! Eq. 21 with `F = I` is
//!
//! ```text
//! P^- = P_{k-1} + Q
//! K   = P^- H^T (H P^- H^T + r I)^-1
//! P_k = (I - K H) P^-,       theta_k = theta_{k-1} + K (z - H theta_{k-1}).
//! ```
//!
//! With `R = r I` the matrix-inversion lemma gives exactly the same result as
//!
//! ```text
//! P_k = ( (P^-)^-1 + H^T H / r )^-1,       theta_k = theta_{k-1} + P_k H^T (z - H theta_{k-1}) / r,
//! ```
//!
//! and `H^T H`, `H^T (z - H theta)` depend on the window only through its centred statistics
//! ([`WindowStats`]). So one update is a fixed number of 2x2 operations whatever `T` is (the
//! integration tests check it against a literal `T x T` implementation of eq. 21).
//!
//! # Symmetric positive-definite covariance
//!
//! `P` is stored as its three distinct entries, so it is symmetric by construction, and every
//! determinant is computed as a *sum of non-negative terms*, never as a difference:
//! `det(P + Q) = det P + det Q + tr(adj(P) Q)` and
//! `det(A + c B) = det A + c tr(adj(A) B) + c^2 det B` with `A = (P^-)^-1`,
//! `B = H^T H / T` and `c = T / r`. `det P` itself is carried from the previous step as
//! `1 / det(Lambda)`. Hence `P` stays positive definite in floating point; an update whose
//! arithmetic is not finite is refused ([`KalmanStatus::NumericalError`]) and keeps the prior.
//!
//! # Non-observability and clamping
//!
//! When the normal force does not vary over the window (`std f_z < min_f_z_std`), `H^T H` has
//! rank one: the window says nothing about how `f_t` depends on `f_z`. The update is then
//! skipped entirely (no prediction either, so `P` does not grow), the state is kept, and
//! [`KalmanStatus::Unobservable`] is returned. After an update, `theta` is projected onto the
//! physical bounds ([`ParameterBounds`]) and the status says whether it was clamped.

use nalgebra::{Matrix2, Vector2};

use crate::EstimatorError;
use crate::params::{ContactParameters, ParameterBounds, Theta};
use crate::window::WindowStats;

/// Noise model and initial covariance of the Kalman-like estimator. Units: `theta` is
/// `[mu (1), mu f_m (N)]`, so covariances are in `[1, N; N, N^2]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KalmanSettings {
    /// Process noise `Q` (symmetric positive definite). Default `diag(4e-6, 0.01)` (section 6.2).
    pub q: Matrix2<f64>,
    /// Measurement noise variance `r` in N^2, with `R = r I_T`. Default `0.25` (section 6.2;
    /// the authors' code used 0.1).
    pub r: f64,
    /// Initial covariance `P_0` (symmetric positive definite). Default `diag(0.1, 100)`: a loose
    /// prior (std 0.32 on `mu`, 10 N on `mu f_m`). The authors used `P_0 = Q`, which needs about
    /// 100 samples to converge from a wrong prior (see `docs/estimator.md`).
    pub p0: Matrix2<f64>,
}

impl Default for KalmanSettings {
    fn default() -> Self {
        Self {
            q: Matrix2::new(4e-6, 0.0, 0.0, 0.01),
            r: 0.25,
            p0: Matrix2::new(0.1, 0.0, 0.0, 100.0),
        }
    }
}

fn check_spd(m: &Matrix2<f64>, name: &'static str) -> Result<(), EstimatorError> {
    if let Some(i) = m.iter().position(|x| !x.is_finite()) {
        return Err(EstimatorError::InvalidSetting {
            name,
            value: m[i],
            reason: "matrix entries must be finite",
        });
    }
    let sym_tol = 1e-12 * m.abs().max();
    if (m[(0, 1)] - m[(1, 0)]).abs() > sym_tol {
        return Err(EstimatorError::InvalidSetting {
            name,
            value: m[(0, 1)] - m[(1, 0)],
            reason: "matrix must be symmetric",
        });
    }
    let det = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
    if !(m[(0, 0)] > 0.0 && det > 0.0) {
        return Err(EstimatorError::InvalidSetting {
            name,
            value: det,
            reason: "matrix must be positive definite",
        });
    }
    Ok(())
}

impl KalmanSettings {
    /// Checks `Q` and `P_0` symmetric positive definite and `r` finite and `> 0`.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidSetting`] naming `kalman.q`, `kalman.r` or `kalman.p0`.
    pub fn validate(&self) -> Result<(), EstimatorError> {
        check_spd(&self.q, "kalman.q")?;
        check_spd(&self.p0, "kalman.p0")?;
        if !self.r.is_finite() || self.r <= 0.0 {
            return Err(EstimatorError::InvalidSetting {
                name: "kalman.r",
                value: self.r,
                reason: "measurement variance must be finite and > 0 N^2",
            });
        }
        Ok(())
    }
}

/// Symmetric 2x2 matrix `[xx xy; xy yy]`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Sym2 {
    xx: f64,
    xy: f64,
    yy: f64,
}

impl Sym2 {
    fn from_matrix(m: &Matrix2<f64>) -> Self {
        Self {
            xx: m[(0, 0)],
            xy: 0.5 * (m[(0, 1)] + m[(1, 0)]),
            yy: m[(1, 1)],
        }
    }
    fn to_matrix(self) -> Matrix2<f64> {
        Matrix2::new(self.xx, self.xy, self.xy, self.yy)
    }
    /// `adj(self) / det`, the inverse when `det` is the determinant.
    fn inv_with_det(self, det: f64) -> Self {
        let s = 1.0 / det;
        Self {
            xx: self.yy * s,
            xy: -self.xy * s,
            yy: self.xx * s,
        }
    }
    /// `tr(adj(self) other)`, non-negative for positive semi-definite inputs.
    fn tr_adj_mul(self, o: Self) -> f64 {
        self.yy * o.xx - 2.0 * self.xy * o.xy + self.xx * o.yy
    }
    fn is_finite(self) -> bool {
        self.xx.is_finite() && self.xy.is_finite() && self.yy.is_finite()
    }
}

/// Outcome of one [`KalmanEstimator::update`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum KalmanStatus {
    /// `theta` and `P` were updated (eq. 21).
    Updated {
        /// Whether `theta` had to be projected onto the physical bounds.
        clamped: bool,
    },
    /// The normal force is (nearly) constant over the window (standard deviation below
    /// `min_f_z_std`), or the window has a single sample: `mu` and `f_m` are not separately
    /// observable. State kept unchanged (no prediction step either).
    Unobservable {
        /// Standard deviation of `f_z` over the window, N.
        std_f_z: f64,
    },
    /// The window is empty. State kept unchanged.
    NoData,
    /// The update's arithmetic overflowed or lost positive definiteness. State kept unchanged.
    NumericalError,
}

/// Per-foot state of the Kalman-like estimator: `theta = [mu, mu f_m]` and its covariance `P`.
/// Updating never allocates.
///
/// ```
/// use contact_estimator::{
///     ContactParameters, ForceSample, ForceWindow, KalmanEstimator, KalmanSettings, KalmanStatus,
///     ParameterBounds,
/// };
///
/// let prior = ContactParameters { mu: 0.5, f_m: 50.0 };
/// let mut kf = KalmanEstimator::try_new(KalmanSettings::default(), prior).unwrap();
/// let mut window = ForceWindow::try_new(15).unwrap();
/// let bounds = ParameterBounds::default();
/// for k in 0..200 {
///     let f_z = 10.0 + 10.0 * (0.063 * k as f64).sin();
///     window.push(ForceSample { f_z, f_t: 0.3 * (f_z + 20.0) }).unwrap();
///     if window.is_full() {
///         let status = kf.update(&window.stats(), 0.1, &bounds);
///         assert!(matches!(status, KalmanStatus::Updated { .. }));
///     }
/// }
/// let p = kf.parameters(&bounds);
/// assert!((p.mu - 0.3).abs() < 1e-3 && (p.f_m - 20.0).abs() < 0.1);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KalmanEstimator {
    settings: KalmanSettings,
    q: Sym2,
    det_q: f64,
    theta: Vector2<f64>,
    p: Sym2,
    det_p: f64,
    updates: u64,
}

impl KalmanEstimator {
    /// An estimator at `prior` with covariance `settings.p0`.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidSetting`] if the settings are invalid.
    pub fn try_new(
        settings: KalmanSettings,
        prior: ContactParameters,
    ) -> Result<Self, EstimatorError> {
        settings.validate()?;
        let prior = ContactParameters::try_new(prior.mu, prior.f_m)?;
        let q = Sym2::from_matrix(&settings.q);
        let p = Sym2::from_matrix(&settings.p0);
        Ok(Self {
            settings,
            q,
            det_q: q.xx * q.yy - q.xy * q.xy,
            theta: prior.to_theta().0,
            p,
            det_p: p.xx * p.yy - p.xy * p.xy,
            updates: 0,
        })
    }

    /// The settings.
    #[must_use]
    pub fn settings(&self) -> &KalmanSettings {
        &self.settings
    }

    /// Re-initialises to `prior` with covariance `P_0` (`prior` is assumed physical; see
    /// [`ContactParameters::try_new`]).
    pub fn reset(&mut self, prior: ContactParameters) {
        self.theta = prior.to_theta().0;
        self.p = Sym2::from_matrix(&self.settings.p0);
        self.det_p = self.p.xx * self.p.yy - self.p.xy * self.p.xy;
        self.updates = 0;
    }

    /// Current `theta = [mu, mu f_m]`.
    #[must_use]
    pub fn theta(&self) -> Theta {
        Theta(self.theta)
    }

    /// Current covariance `P` of `theta` (symmetric positive definite).
    #[must_use]
    pub fn covariance(&self) -> Matrix2<f64> {
        self.p.to_matrix()
    }

    /// Current estimate as `(mu, f_m)`, clamped to `bounds` (always physical and finite).
    #[must_use]
    pub fn parameters(&self, bounds: &ParameterBounds) -> ContactParameters {
        bounds.to_parameters(Theta(self.theta)).0
    }

    /// First-order covariance of `(mu, f_m)` derived from `P` (delta method with
    /// `f_m = theta_1 / theta_0`): `J P J^T`, `J = [1 0; -theta_1/theta_0^2 1/theta_0]`.
    #[must_use]
    pub fn parameter_covariance(&self) -> Matrix2<f64> {
        let (t0, t1) = (self.theta[0], self.theta[1]);
        let j = Matrix2::new(1.0, 0.0, -t1 / (t0 * t0), 1.0 / t0);
        j * self.p.to_matrix() * j.transpose()
    }

    /// Number of successful updates since construction or reset.
    #[must_use]
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// One eq. 21 update with the window summarised by `stats` (see the [module docs](self)).
    /// `min_f_z_std` (N) is the observability threshold, `bounds` the physical box.
    #[must_use = "the status says whether the estimate changed"]
    pub fn update(
        &mut self,
        stats: &WindowStats,
        min_f_z_std: f64,
        bounds: &ParameterBounds,
    ) -> KalmanStatus {
        if stats.n == 0 {
            return KalmanStatus::NoData;
        }
        let std_f_z = stats.std_f_z();
        if !(stats.n >= 2 && std_f_z >= min_f_z_std && stats.s_zz > 0.0) {
            return KalmanStatus::Unobservable { std_f_z };
        }
        let n = stats.n as f64;
        let (mz, mt) = (stats.mean_f_z, stats.mean_f_t);
        let var_z = stats.s_zz / n;
        let r = self.settings.r;
        // Prediction: P^- = P + Q, det via non-negative terms.
        let pm = Sym2 {
            xx: self.p.xx + self.q.xx,
            xy: self.p.xy + self.q.xy,
            yy: self.p.yy + self.q.yy,
        };
        let det_pm = self.det_p + self.det_q + self.p.tr_adj_mul(self.q);
        // Information: Lambda = A + c B, A = (P^-)^-1, B = H^T H / n, c = n / r.
        let a = pm.inv_with_det(det_pm);
        let det_a = 1.0 / det_pm;
        let c = n / r;
        let b = Sym2 {
            xx: mz * mz + var_z,
            xy: mz,
            yy: 1.0,
        };
        let lambda = Sym2 {
            xx: a.xx + c * b.xx,
            xy: a.xy + c * b.xy,
            yy: a.yy + c * b.yy,
        };
        // tr(adj(A) B) = a_yy (mz^2 + var) - 2 a_xy mz + a_xx
        //              = a_yy (mz - a_xy / a_yy)^2 + det(A) / a_yy + a_yy var   (all >= 0).
        let u = mz - a.xy / a.yy;
        let tr = a.yy * u * u + det_a / a.yy + a.yy * var_z;
        let det_lambda = det_a + c * tr + c * c * var_z;
        let p_new = lambda.inv_with_det(det_lambda);
        // Gradient g = H^T (z - H theta) from the centred statistics.
        let (t0, t1) = (self.theta[0], self.theta[1]);
        let e = mt - mz * t0 - t1;
        let g0 = stats.s_zt - stats.s_zz * t0 + mz * n * e;
        let g1 = n * e;
        let inv_r = 1.0 / r;
        let d0 = (p_new.xx * g0 + p_new.xy * g1) * inv_r;
        let d1 = (p_new.xy * g0 + p_new.yy * g1) * inv_r;
        let theta_new = Vector2::new(t0 + d0, t1 + d1);
        let ok = det_pm.is_finite()
            && det_pm > 0.0
            && det_lambda.is_finite()
            && det_lambda > 0.0
            && p_new.is_finite()
            && p_new.xx > 0.0
            && p_new.yy > 0.0
            && theta_new.iter().all(|x| x.is_finite());
        if !ok {
            return KalmanStatus::NumericalError;
        }
        let (clamped_theta, clamped) = bounds.clamp_theta(Theta(theta_new));
        self.theta = clamped_theta.0;
        self.p = p_new;
        self.det_p = 1.0 / det_lambda;
        self.updates += 1;
        KalmanStatus::Updated { clamped }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn determinant_identities() {
        let p = Sym2 {
            xx: 2.0,
            xy: 0.3,
            yy: 0.7,
        };
        let q = Sym2 {
            xx: 0.5,
            xy: -0.1,
            yy: 1.1,
        };
        let det = |m: Sym2| m.xx * m.yy - m.xy * m.xy;
        let sum = Sym2 {
            xx: p.xx + q.xx,
            xy: p.xy + q.xy,
            yy: p.yy + q.yy,
        };
        assert!((det(sum) - (det(p) + det(q) + p.tr_adj_mul(q))).abs() < 1e-14);
        let inv = p.inv_with_det(det(p));
        let m = p.to_matrix() * inv.to_matrix();
        assert!((m - Matrix2::identity()).norm() < 1e-14);
    }
}
