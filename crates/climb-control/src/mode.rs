//! The controller modes of section 6.4 and the steady-slide rule.
//!
//! # A steady slide is unobservable
//!
//! The estimator fits `f_t = mu (f_z + f_m)` (eq. 17) to a window of samples. When the normal
//! force does not vary over the window (a foot sliding under a constant load) that is one
//! equation in two unknowns: the Kalman-like update reports
//! [`contact_estimator::KalmanStatus::Unobservable`] and keeps the prior, possibly for the
//! whole slide. The loop offers two answers ([`SteadySlide`]):
//!
//! - [`SteadySlide::MuOnly`] (default): estimate `mu` alone with the believed `f_m`,
//!   `mu_hat = sum f_t (f_z + f_m) / sum (f_z + f_m)^2` (the one-parameter least squares of
//!   eq. 18 with `theta_1 = mu f_m` fixed by the believed `f_m`), see
//!   [`mu_with_believed_adhesion`]. If the believed `f_m` is wrong, `mu_hat` is biased by
//!   `(f_z + f_m,true) / (f_z + f_m,believed)`, but `mu_hat (f_z + f_m,believed)` is then exactly
//!   the true friction limit at the load the foot carries, which is what the whole-body QP's
//!   cone needs next tick. It is accepted with the estimator's acceptance thresholds
//!   (consistent for `consistency_updates` ticks, inside `(mu_accept_min, mu_accept_max)`,
//!   changed by more than `min_change_mu`).
//! - [`SteadySlide::Excite`]: keep the prior and rely on the load shift of weight adaptation
//!   (eq. 25 moves normal load off the slipping foot) to make `f_z` vary; meaningful only in
//!   the modes with weight adaptation (`both`).

use contact_estimator::WindowStats;
use serde::{Deserialize, Serialize};

/// Which adaptation the climbing controller runs (section 6.4, Figure 8, plus the authors'
/// weight rule).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerMode {
    /// No adaptation: the assumed contact parameters and the nominal weights throughout.
    None,
    /// Estimation of `mu`, `f_m` (eqs. 16-21) and CoM re-planning (eqs. 15, 22-24).
    Estimation,
    /// Online weight adaptation from the slippage rate (eq. 25, the paper's linear rule).
    Weights,
    /// Estimation with re-planning, and weight adaptation.
    Both,
    /// Weight adaptation with the authors' rule (rate squared, capped at 400, contact
    /// accelerations scaled too; PAPER-NOTES 4.4), no estimation.
    WeightsAuthors,
}

impl ControllerMode {
    /// Every mode, in the order of the reports.
    pub const ALL: [ControllerMode; 5] = [
        ControllerMode::None,
        ControllerMode::Estimation,
        ControllerMode::Weights,
        ControllerMode::Both,
        ControllerMode::WeightsAuthors,
    ];

    /// The command-line name (`none`, `estimation`, `weights`, `both`, `weights-authors`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            ControllerMode::None => "none",
            ControllerMode::Estimation => "estimation",
            ControllerMode::Weights => "weights",
            ControllerMode::Both => "both",
            ControllerMode::WeightsAuthors => "weights-authors",
        }
    }

    /// The mode called `name`, if any.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }

    /// Whether accepted estimates change the believed parameters and trigger re-plans.
    #[must_use]
    pub fn estimates(self) -> bool {
        matches!(self, ControllerMode::Estimation | ControllerMode::Both)
    }

    /// Whether the QP weights adapt to the slippage rate.
    #[must_use]
    pub fn adapts_weights(self) -> bool {
        matches!(
            self,
            ControllerMode::Weights | ControllerMode::Both | ControllerMode::WeightsAuthors
        )
    }

    /// Whether the weight rule is the authors' (squared, capped) rather than eq. 25.
    #[must_use]
    pub fn authors_weight_rule(self) -> bool {
        self == ControllerMode::WeightsAuthors
    }
}

/// What the loop does when a slide is unobservable (see the [module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SteadySlide {
    /// Estimate `mu` alone with the believed `f_m` (default).
    #[default]
    MuOnly,
    /// Keep the prior; rely on the load shift of weight adaptation to excite `f_z`.
    Excite,
}

/// `mu` of a window with the adhesion fixed at the believed `f_m` (N): the minimiser of
/// `sum (f_t - mu (f_z + f_m))^2` (eq. 18 with one unknown),
/// `mu = sum f_t (f_z + f_m) / sum (f_z + f_m)^2`, from the window's centred statistics:
/// `sum f_t x = n mean_t mean_x + S_zt`, `sum x^2 = n mean_x^2 + S_zz` with `x = f_z + f_m`.
///
/// `None` for an empty window, a non-positive total normal load `mean_x <= 0` (the pad is
/// pulled off, nothing to learn) or a non-finite result.
///
/// ```
/// use climb_control::mode::mu_with_believed_adhesion;
/// use contact_estimator::{ForceSample, WindowStats};
/// // A steady slide: f_z = 12 N, f_m = 20 N, mu = 0.3 -> f_t = 9.6 N.
/// let s = [ForceSample { f_t: 9.6, f_z: 12.0 }; 15];
/// let mu = mu_with_believed_adhesion(&WindowStats::from_samples(&s), 20.0).unwrap();
/// assert!((mu - 0.3).abs() < 1e-12);
/// ```
#[must_use]
pub fn mu_with_believed_adhesion(stats: &WindowStats, f_m: f64) -> Option<f64> {
    if stats.n == 0 {
        return None;
    }
    let n = stats.n as f64;
    let mean_x = stats.mean_f_z + f_m;
    if mean_x.is_nan() || mean_x <= 0.0 {
        return None;
    }
    let num = n * stats.mean_f_t * mean_x + stats.s_zt;
    let den = n * mean_x * mean_x + stats.s_zz;
    let mu = num / den;
    (mu.is_finite() && den > 0.0).then_some(mu.max(0.0))
}

/// Per-foot state of the [`SteadySlide::MuOnly`] estimate: the last value and how many
/// consecutive updates moved it by less than the consistency tolerance.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct MuOnlyState {
    pub(crate) last: Option<f64>,
    pub(crate) consistent: usize,
}

impl MuOnlyState {
    /// Feeds a new estimate; returns the consistent-run length.
    pub(crate) fn push(&mut self, mu: f64, tol: f64) -> usize {
        self.consistent = match self.last {
            Some(l) if (mu - l).abs() < tol => self.consistent + 1,
            _ => 0,
        };
        self.last = Some(mu);
        self.consistent
    }

    pub(crate) fn reset(&mut self) {
        *self = Self::default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use contact_estimator::ForceSample;

    #[test]
    fn mode_names_round_trip_and_flags_are_the_papers() {
        for m in ControllerMode::ALL {
            assert_eq!(ControllerMode::from_name(m.name()), Some(m));
        }
        assert!(ControllerMode::from_name("all").is_none());
        assert!(!ControllerMode::None.estimates() && !ControllerMode::None.adapts_weights());
        assert!(ControllerMode::Both.estimates() && ControllerMode::Both.adapts_weights());
        assert!(ControllerMode::Estimation.estimates());
        assert!(!ControllerMode::Estimation.adapts_weights());
        assert!(!ControllerMode::WeightsAuthors.estimates());
        assert!(ControllerMode::WeightsAuthors.authors_weight_rule());
    }

    #[test]
    fn mu_only_recovers_mu_with_the_true_adhesion_and_matches_the_limit_with_a_wrong_one() {
        // Varying load: f_z in [5, 15] N, true mu 0.3, f_m 20 N.
        let samples: Vec<ForceSample> = (0..15)
            .map(|k| {
                let f_z = 5.0 + k as f64 * 10.0 / 14.0;
                ForceSample {
                    f_t: 0.3 * (f_z + 20.0),
                    f_z,
                }
            })
            .collect();
        let stats = WindowStats::from_samples(&samples);
        let mu = mu_with_believed_adhesion(&stats, 20.0).unwrap();
        assert!((mu - 0.3).abs() < 1e-12);
        // Steady slide at f_z = 10 N, believed f_m = 50 N: the believed limit equals the true.
        let steady = [ForceSample {
            f_t: 0.3 * 30.0,
            f_z: 10.0,
        }; 15];
        let mu = mu_with_believed_adhesion(&WindowStats::from_samples(&steady), 50.0).unwrap();
        assert!((mu * (10.0 + 50.0) - 9.0).abs() < 1e-12);
        assert!(mu < 0.3);
    }

    #[test]
    fn mu_only_refuses_degenerate_windows() {
        assert!(mu_with_believed_adhesion(&WindowStats::default(), 20.0).is_none());
        let pulled = [ForceSample {
            f_t: 1.0,
            f_z: -30.0,
        }; 5];
        assert!(mu_with_believed_adhesion(&WindowStats::from_samples(&pulled), 20.0).is_none());
        let s = [ForceSample { f_t: 1.0, f_z: 5.0 }; 5];
        assert!(mu_with_believed_adhesion(&WindowStats::from_samples(&s), f64::NAN).is_none());
    }

    #[test]
    fn consistency_counter_resets_on_a_jump() {
        let mut s = MuOnlyState::default();
        assert_eq!(s.push(0.3, 0.01), 0);
        assert_eq!(s.push(0.305, 0.01), 1);
        assert_eq!(s.push(0.309, 0.01), 2);
        assert_eq!(s.push(0.4, 0.01), 0);
        s.reset();
        assert_eq!(s.last, None);
    }
}
