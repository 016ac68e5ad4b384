//! Optional acceptance/update policy for new estimates, modelled on the authors'
//! implementation (`PAPER-NOTES.md` section 3; the paper itself does not specify one).
//!
//! After each successful Kalman update of a slipping foot, [`AcceptanceGate::evaluate`] decides,
//! in this order:
//!
//! 1. **Consistency**: the estimate is *consistent* once the last `consistency_updates`
//!    consecutive changes of `mu` between updates are all below `consistency_tol_mu`; until then
//!    [`Decision::NotConsistent`].
//! 2. **Bounds**: accept only if `mu_accept_min < mu < mu_accept_max`, else
//!    [`Decision::OutOfRange`].
//! 3. **Significance** against the parameters the controller currently assumes: if
//!    `|mu - mu_assumed| < min_change_mu` **and** `|f_m - f_m_assumed| < min_change_f_m`,
//!    [`Decision::NoSignificantChange`].
//! 4. Otherwise [`Decision::Accepted`]: the assumed parameters become the estimate, and a CoM
//!    re-plan is requested when `|mu - mu_assumed| > replan_mu` and (authors' rule,
//!    [`ReplanRule::Both`]) / or ([`ReplanRule::Either`]) `|f_m - f_m_assumed| > replan_f_m`.
//!
//! Defaults are the authors' values: 10 updates, 0.01, `(0.1, 0.7)`, 0.01 / 5 N, 0.1 / 10 N,
//! both.

use crate::EstimatorError;
use crate::params::ContactParameters;

/// How the two re-plan thresholds combine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ReplanRule {
    /// Re-plan only if both `mu` and `f_m` changed by more than their thresholds (authors).
    #[default]
    Both,
    /// Re-plan if either changed by more than its threshold.
    Either,
}

/// Settings of the acceptance policy (see the [module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AcceptanceSettings {
    /// Number of consecutive update-to-update `mu` changes that must be small, `>= 1`.
    /// Default 10.
    pub consistency_updates: usize,
    /// Maximum update-to-update change of `mu` counted as consistent. Default `0.01`.
    pub consistency_tol_mu: f64,
    /// Exclusive lower bound on an acceptable `mu`. Default `0.1`.
    pub mu_accept_min: f64,
    /// Exclusive upper bound on an acceptable `mu`. Default `0.7`.
    pub mu_accept_max: f64,
    /// Change of `mu` below which (together with `f_m`) nothing is written. Default `0.01`.
    pub min_change_mu: f64,
    /// Change of `f_m` (N) below which (together with `mu`) nothing is written. Default `5.0`.
    pub min_change_f_m: f64,
    /// Change of `mu` above which a re-plan is requested. Default `0.1`.
    pub replan_mu: f64,
    /// Change of `f_m` (N) above which a re-plan is requested. Default `10.0`.
    pub replan_f_m: f64,
    /// How the re-plan thresholds combine. Default [`ReplanRule::Both`].
    pub replan_rule: ReplanRule,
}

impl Default for AcceptanceSettings {
    fn default() -> Self {
        Self {
            consistency_updates: 10,
            consistency_tol_mu: 0.01,
            mu_accept_min: 0.1,
            mu_accept_max: 0.7,
            min_change_mu: 0.01,
            min_change_f_m: 5.0,
            replan_mu: 0.1,
            replan_f_m: 10.0,
            replan_rule: ReplanRule::Both,
        }
    }
}

impl AcceptanceSettings {
    /// Checks that counts are `>= 1` and thresholds finite and non-negative with
    /// `mu_accept_min < mu_accept_max`.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidSetting`] naming the field.
    pub fn validate(&self) -> Result<(), EstimatorError> {
        if self.consistency_updates == 0 {
            return Err(EstimatorError::InvalidSetting {
                name: "acceptance.consistency_updates",
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        let fields = [
            ("acceptance.consistency_tol_mu", self.consistency_tol_mu),
            ("acceptance.mu_accept_min", self.mu_accept_min),
            ("acceptance.mu_accept_max", self.mu_accept_max),
            ("acceptance.min_change_mu", self.min_change_mu),
            ("acceptance.min_change_f_m", self.min_change_f_m),
            ("acceptance.replan_mu", self.replan_mu),
            ("acceptance.replan_f_m", self.replan_f_m),
        ];
        for (name, value) in fields {
            if !value.is_finite() || value < 0.0 {
                return Err(EstimatorError::InvalidSetting {
                    name,
                    value,
                    reason: "must be finite and >= 0",
                });
            }
        }
        if self.mu_accept_max <= self.mu_accept_min {
            return Err(EstimatorError::InvalidSetting {
                name: "acceptance.mu_accept_max",
                value: self.mu_accept_max,
                reason: "must be > mu_accept_min",
            });
        }
        Ok(())
    }
}

/// What the policy decided about the newest estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Decision {
    /// The estimate has not settled yet.
    NotConsistent,
    /// The settled `mu` is outside `(mu_accept_min, mu_accept_max)`.
    OutOfRange {
        /// The rejected `mu`.
        mu: f64,
    },
    /// The settled estimate is too close to the assumed parameters to be worth writing.
    NoSignificantChange,
    /// The estimate replaces the assumed parameters.
    Accepted {
        /// The new assumed parameters.
        parameters: ContactParameters,
        /// Whether a CoM re-plan is requested (section 4.2).
        replan: bool,
    },
}

/// Per-foot state of the acceptance policy (history of `mu` changes). Never allocates after
/// construction.
#[derive(Debug, Clone, PartialEq)]
pub struct AcceptanceGate {
    settings: AcceptanceSettings,
    last_mu: Option<f64>,
    deltas: Box<[f64]>,
    head: usize,
    count: usize,
}

impl AcceptanceGate {
    /// A gate with an empty history.
    ///
    /// # Errors
    /// Invalid settings ([`AcceptanceSettings::validate`]).
    pub fn try_new(settings: AcceptanceSettings) -> Result<Self, EstimatorError> {
        settings.validate()?;
        Ok(Self {
            settings,
            last_mu: None,
            deltas: vec![0.0; settings.consistency_updates].into_boxed_slice(),
            head: 0,
            count: 0,
        })
    }

    /// The settings.
    #[must_use]
    pub fn settings(&self) -> &AcceptanceSettings {
        &self.settings
    }

    /// Forgets the history (a new slip episode).
    pub fn reset(&mut self) {
        self.last_mu = None;
        self.head = 0;
        self.count = 0;
    }

    /// Evaluates the newest estimate against the history and the `assumed` parameters, and on
    /// [`Decision::Accepted`] overwrites `assumed` with it.
    pub fn evaluate(
        &mut self,
        estimate: ContactParameters,
        assumed: &mut ContactParameters,
    ) -> Decision {
        let s = &self.settings;
        if let Some(last) = self.last_mu {
            self.deltas[self.head] = (estimate.mu - last).abs();
            self.head = (self.head + 1) % self.deltas.len();
            self.count = (self.count + 1).min(self.deltas.len());
        }
        self.last_mu = Some(estimate.mu);
        let consistent = self.count == self.deltas.len()
            && self.deltas.iter().all(|&d| d < s.consistency_tol_mu);
        if !consistent {
            return Decision::NotConsistent;
        }
        if !(estimate.mu > s.mu_accept_min && estimate.mu < s.mu_accept_max) {
            return Decision::OutOfRange { mu: estimate.mu };
        }
        let d_mu = (estimate.mu - assumed.mu).abs();
        let d_fm = (estimate.f_m - assumed.f_m).abs();
        if d_mu < s.min_change_mu && d_fm < s.min_change_f_m {
            return Decision::NoSignificantChange;
        }
        let replan = match s.replan_rule {
            ReplanRule::Both => d_mu > s.replan_mu && d_fm > s.replan_f_m,
            ReplanRule::Either => d_mu > s.replan_mu || d_fm > s.replan_f_m,
        };
        *assumed = estimate;
        Decision::Accepted {
            parameters: estimate,
            replan,
        }
    }
}
