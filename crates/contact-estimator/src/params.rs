//! Contact parameters `(mu, f_m)`, the estimated vector `theta = [mu, mu f_m]` and physical
//! bounds.
//!
//! # Why `theta = [mu, mu f_m]`
//!
//! Eq. 17 is `f_t = mu (f_z + f_m) = mu f_z + mu f_m`: nonlinear in `(mu, f_m)` but *linear* in
//! `theta = [theta_0, theta_1] = [mu, mu f_m]` with the regressor `h = [f_z, 1]`. Eq. 19's normal
//! equations and eq. 20's observation matrix `H_k = [f_z 1]` are exactly those of this linear
//! model (section 6.2 writes `theta = [mu, mu F_m]`; section 4.1's `[mu, f_m]` is inconsistent
//! with its own eq. 19). So the estimators work on `theta`; `f_m = theta_1 / theta_0` is derived
//! ([`Theta::to_parameters`]) and the conversion is a bijection for `mu > 0`. Because it is a
//! bijection, the least-squares minimiser of eq. 18 over `(mu, f_m)` is the image of the linear
//! least-squares minimiser over `theta` whenever that has `theta_0 > 0`.

use nalgebra::Vector2;

use crate::EstimatorError;

/// Friction coefficient and magnetic adhesion of one foot's contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactParameters {
    /// Coulomb friction coefficient `mu` (dimensionless), `> 0`.
    pub mu: f64,
    /// Magnitude of the magnetic pull `f_m` in N along `-z_C`, `>= 0`.
    pub f_m: f64,
}

impl ContactParameters {
    /// Builds parameters, checking `mu > 0`, `f_m >= 0`, both finite.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidSetting`] naming `mu` or `f_m`.
    pub fn try_new(mu: f64, f_m: f64) -> Result<Self, EstimatorError> {
        if !mu.is_finite() || mu <= 0.0 {
            return Err(EstimatorError::InvalidSetting {
                name: "mu",
                value: mu,
                reason: "friction coefficient must be finite and > 0",
            });
        }
        if !f_m.is_finite() || f_m < 0.0 {
            return Err(EstimatorError::InvalidSetting {
                name: "f_m",
                value: f_m,
                reason: "magnetic force must be finite and >= 0 N",
            });
        }
        Ok(Self { mu, f_m })
    }

    /// `theta = [mu, mu f_m]`.
    #[must_use]
    pub fn to_theta(&self) -> Theta {
        Theta(Vector2::new(self.mu, self.mu * self.f_m))
    }

    /// Friction limit `mu (f_z + f_m)` (N) on the tangential force for a net normal reaction
    /// `f_z` (N, in `C`), eq. 17.
    #[must_use]
    pub fn friction_limit(&self, f_z: f64) -> f64 {
        self.mu * (f_z + self.f_m)
    }
}

/// The estimated parameter vector `theta = [mu, mu f_m]` (dimensionless, N). See the
/// [module docs](self) for why this parameterisation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Theta(pub Vector2<f64>);

impl Theta {
    /// `theta_0 = mu`.
    #[must_use]
    pub fn mu(&self) -> f64 {
        self.0[0]
    }

    /// `theta_1 = mu f_m`, N.
    #[must_use]
    pub fn mu_f_m(&self) -> f64 {
        self.0[1]
    }

    /// `(mu, f_m = theta_1 / theta_0)`; `None` unless `theta_0 > 0` and both are finite.
    #[must_use]
    pub fn to_parameters(&self) -> Option<ContactParameters> {
        let (mu, t1) = (self.0[0], self.0[1]);
        if !(mu > 0.0 && mu.is_finite() && t1.is_finite()) {
            return None;
        }
        let f_m = t1 / mu;
        f_m.is_finite().then_some(ContactParameters { mu, f_m })
    }
}

/// Physical bounds the estimates are clamped to: `mu_min <= mu <= mu_max`,
/// `0 <= f_m <= f_m_max`. In `theta` space: `theta_0 in [mu_min, mu_max]`,
/// `theta_1 in [0, theta_0 f_m_max]` (after clamping `theta_0`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParameterBounds {
    /// Smallest admissible `mu`, `> 0`. Default `1e-3`.
    pub mu_min: f64,
    /// Largest admissible `mu`. Default `2.0`.
    pub mu_max: f64,
    /// Largest admissible `f_m`, N. Default `1000.0`.
    pub f_m_max: f64,
}

impl Default for ParameterBounds {
    fn default() -> Self {
        Self {
            mu_min: 1e-3,
            mu_max: 2.0,
            f_m_max: 1000.0,
        }
    }
}

impl ParameterBounds {
    /// Checks `0 < mu_min < mu_max`, `f_m_max > 0`, all finite.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidSetting`] naming the offending bound.
    pub fn validate(&self) -> Result<(), EstimatorError> {
        if !self.mu_min.is_finite() || self.mu_min <= 0.0 {
            return Err(EstimatorError::InvalidSetting {
                name: "bounds.mu_min",
                value: self.mu_min,
                reason: "must be finite and > 0",
            });
        }
        if !self.mu_max.is_finite() || self.mu_max <= self.mu_min {
            return Err(EstimatorError::InvalidSetting {
                name: "bounds.mu_max",
                value: self.mu_max,
                reason: "must be finite and > mu_min",
            });
        }
        if !self.f_m_max.is_finite() || self.f_m_max <= 0.0 {
            return Err(EstimatorError::InvalidSetting {
                name: "bounds.f_m_max",
                value: self.f_m_max,
                reason: "must be finite and > 0 N",
            });
        }
        Ok(())
    }

    /// Projects `theta` onto the bounds; returns the clamped vector and whether it changed.
    /// Non-finite components are replaced by the nearest bound (`mu_min`, `0`).
    #[must_use]
    pub fn clamp_theta(&self, theta: Theta) -> (Theta, bool) {
        let (t0, t1) = (theta.0[0], theta.0[1]);
        let c0 = if t0.is_nan() {
            self.mu_min
        } else {
            t0.clamp(self.mu_min, self.mu_max)
        };
        let c1 = if t1.is_nan() {
            0.0
        } else {
            t1.clamp(0.0, c0 * self.f_m_max)
        };
        let changed = c0 != t0 || c1 != t1;
        (Theta(Vector2::new(c0, c1)), changed)
    }

    /// Clamps `theta` and converts it to `(mu, f_m)`; always physical and finite.
    #[must_use]
    pub fn to_parameters(&self, theta: Theta) -> (ContactParameters, bool) {
        let (c, changed) = self.clamp_theta(theta);
        let mu = c.0[0];
        let f_m = (c.0[1] / mu).clamp(0.0, self.f_m_max);
        (ContactParameters { mu, f_m }, changed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn theta_round_trip_and_clamping() {
        let p = ContactParameters::try_new(0.4, 25.0).unwrap();
        let back = p.to_theta().to_parameters().unwrap();
        assert!((back.mu - 0.4).abs() < 1e-15 && (back.f_m - 25.0).abs() < 1e-13);
        assert!(Theta(Vector2::new(0.0, 1.0)).to_parameters().is_none());
        assert!(Theta(Vector2::new(-0.2, 1.0)).to_parameters().is_none());
        let b = ParameterBounds::default();
        let (c, changed) = b.clamp_theta(Theta(Vector2::new(f64::NAN, f64::INFINITY)));
        assert!(changed && c.0[0] == b.mu_min && c.0[1] == b.mu_min * b.f_m_max);
        let (c, changed) = b.clamp_theta(p.to_theta());
        assert!(!changed && c == p.to_theta());
        let (q, changed) = b.to_parameters(Theta(Vector2::new(5.0, -3.0)));
        assert!(changed && q.mu == b.mu_max && q.f_m == 0.0);
    }
}
