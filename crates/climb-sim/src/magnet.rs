//! The magnetic adhesion law.
//!
//! Each foot's electromagnet pulls its pad towards the panel under it along the panel normal,
//! `F_W = -f(d) n` at the pad centre, where `d = max(0, n . (p_pad - p_panel))` is the gap
//! between the pad centre and the surface (m) and
//!
//! ```text
//! f(d) = s f_m (phi(d) - phi(R)) / (1 - phi(R))   for d < R,     0 for d >= R,
//! phi(d) = (d0 / (d + d0))^2,
//! ```
//!
//! with `s = 1` when the magnet is on and `s = residual` (a fraction in `[0, 1]`, default 0) when
//! it is off. `phi` is the authors' residual-magnetism decay (PAPER-NOTES §5, `d0 = 0.02 m`);
//! the shift by `phi(R)` makes the force vanish continuously at the range `R` (default 0.1 m,
//! where `phi(R) = 0.028`), so `f(0) = s f_m` exactly. The authors' simulator applies the full
//! `f_m` at any distance when on; that is [`MagnetLaw::constant`].

use crate::error::SimError;

/// Parameters of the adhesion law (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MagnetLaw {
    /// Decay length `d0`, m (default 0.02).
    pub d0: f64,
    /// Range `R` beyond which the pull is zero, m (default 0.1). `f64::INFINITY` disables the
    /// cut-off (and then the law is the plain `phi(d)`).
    pub range: f64,
    /// Residual fraction of `f_m` when switched off, in `[0, 1]` (default 0).
    pub residual: f64,
    /// If `true`, the pull does not decay with the gap (authors' simulator); default `false`.
    pub constant: bool,
}

impl Default for MagnetLaw {
    fn default() -> Self {
        Self {
            d0: 0.02,
            range: 0.1,
            residual: 0.0,
            constant: false,
        }
    }
}

impl MagnetLaw {
    /// The authors' law: full `f_m` when on regardless of the gap (within `range`).
    #[must_use]
    pub fn constant() -> Self {
        Self {
            constant: true,
            ..Self::default()
        }
    }

    /// Checks the parameters.
    ///
    /// # Errors
    /// [`SimError::InvalidParameter`] if `d0 <= 0`, `range <= 0` or `residual` is outside
    /// `[0, 1]` (or any is NaN).
    pub fn validate(&self) -> Result<(), SimError> {
        if !(self.d0 > 0.0 && self.d0.is_finite()) {
            return Err(SimError::InvalidParameter {
                name: "magnet.d0",
                value: self.d0,
                reason: "must be finite and > 0",
            });
        }
        if self.range.is_nan() || self.range <= 0.0 {
            return Err(SimError::InvalidParameter {
                name: "magnet.range",
                value: self.range,
                reason: "must be > 0",
            });
        }
        if !(0.0..=1.0).contains(&self.residual) {
            return Err(SimError::InvalidParameter {
                name: "magnet.residual",
                value: self.residual,
                reason: "must be in [0, 1]",
            });
        }
        Ok(())
    }

    /// Magnitude of the pull, N, for a pad at gap `gap` (m; negative values count as contact)
    /// from a magnet of strength `f_m` (N) that is `on` or off.
    #[must_use]
    pub fn pull(&self, f_m: f64, on: bool, gap: f64) -> f64 {
        let s = if on { 1.0 } else { self.residual };
        if s == 0.0 || f_m == 0.0 {
            return 0.0;
        }
        let d = gap.max(0.0);
        if d >= self.range {
            return 0.0;
        }
        if self.constant {
            return s * f_m;
        }
        let phi = |x: f64| (self.d0 / (x + self.d0)).powi(2);
        if self.range.is_finite() {
            let pr = phi(self.range);
            s * f_m * (phi(d) - pr) / (1.0 - pr)
        } else {
            s * f_m * phi(d)
        }
    }
}

/// Validates per-foot contact parameters: `mu >= 0` and `f_m >= 0`, both finite.
///
/// # Errors
/// [`SimError::InvalidParameter`] naming `mu` or `f_m`.
pub fn validate_contact_params(mu: f64, f_m: f64) -> Result<(), SimError> {
    if !(mu >= 0.0 && mu.is_finite()) {
        return Err(SimError::InvalidParameter {
            name: "mu",
            value: mu,
            reason: "friction coefficient must be finite and >= 0",
        });
    }
    if !(f_m >= 0.0 && f_m.is_finite()) {
        return Err(SimError::InvalidParameter {
            name: "f_m",
            value: f_m,
            reason: "magnet force must be finite and >= 0",
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn full_pull_at_contact_monotone_decay_and_zero_at_range() {
        let law = MagnetLaw::default();
        assert_relative_eq!(law.pull(70.0, true, 0.0), 70.0, epsilon = 1e-12);
        assert_relative_eq!(law.pull(70.0, true, -0.01), 70.0, epsilon = 1e-12);
        let mut prev = 70.0;
        for k in 1..=100 {
            let f = law.pull(70.0, true, k as f64 * 1e-3);
            assert!(f < prev && f >= 0.0);
            prev = f;
        }
        assert_eq!(law.pull(70.0, true, 0.1), 0.0);
        assert!(law.pull(70.0, true, 0.0999999) < 1e-4);
        // At d = d0 the uncut law gives 1/4; with the cut-off, (1/4 - 1/36) / (1 - 1/36).
        let half = law.pull(1.0, true, 0.02);
        assert_relative_eq!(
            half,
            (0.25 - 1.0 / 36.0) / (1.0 - 1.0 / 36.0),
            epsilon = 1e-14
        );
        let raw = MagnetLaw {
            range: f64::INFINITY,
            ..law
        };
        assert_relative_eq!(raw.pull(1.0, true, 0.02), 0.25, epsilon = 1e-15);
    }

    #[test]
    fn residual_when_off() {
        let law = MagnetLaw {
            residual: 0.05,
            ..MagnetLaw::default()
        };
        assert_relative_eq!(law.pull(100.0, false, 0.0), 5.0, epsilon = 1e-12);
        assert_eq!(MagnetLaw::default().pull(100.0, false, 0.0), 0.0);
        assert_relative_eq!(MagnetLaw::constant().pull(30.0, true, 0.05), 30.0);
    }

    #[test]
    fn bad_parameters_are_typed_errors() {
        assert!(validate_contact_params(-0.1, 1.0).is_err());
        assert!(validate_contact_params(0.1, -1.0).is_err());
        assert!(validate_contact_params(f64::NAN, 1.0).is_err());
        assert!(validate_contact_params(0.0, 0.0).is_ok());
        let bad = MagnetLaw {
            residual: 1.5,
            ..MagnetLaw::default()
        };
        assert!(bad.validate().is_err());
    }
}
