//! The per-tick, multi-foot contact estimator: slip detection, slippage rate, window of force
//! samples, least squares, Kalman-like estimate and acceptance policy for every foot.
//!
//! # Per-foot pipeline (one [`ContactEstimator::update`] per foot per control tick)
//!
//! 1. Validate the input ([`FootInput`]): finite, force components within
//!    [`EstimatorSettings::max_abs_force`]. A bad input returns an error and changes nothing.
//! 2. Slip detection ([`crate::slip`]): filtered velocity, speed, `alpha_s`, debounced slip
//!    state and events.
//! 3. Episode bookkeeping: on a slip **onset** the window is cleared, the Kalman estimator is
//!    re-initialised to the parameters the controller currently *assumes* for that foot (the
//!    prior at construction, then whatever the acceptance policy accepted or
//!    [`ContactEstimator::set_assumed`] set) with covariance `P_0`, and the acceptance history
//!    is cleared. On a slip **end** (stop, lift-off, magnet switch) the window is cleared; the
//!    estimate is kept for inspection.
//! 4. While slipping **with the magnet on**, the force sample (eq. 16) enters the window; once
//!    it holds [`EstimatorSettings::min_samples`] samples, every tick runs one Kalman update over
//!    the window (eqs. 20-21), optionally the least-squares fit (eq. 19) over the same window,
//!    and the acceptance policy. While slipping with the magnet off no estimation runs
//!    ([`EstimationStatus::MagnetOff`]): `f_m` is the magnet-on adhesion.
//!
//! Feet are identified by name ([`ContactEstimator::foot_id`]); any number of feet.

use nalgebra::Vector3;

use crate::EstimatorError;
use crate::acceptance::{AcceptanceGate, AcceptanceSettings, Decision};
use crate::kalman::{KalmanEstimator, KalmanSettings, KalmanStatus};
use crate::least_squares::{LeastSquaresEstimate, least_squares};
use crate::params::{ContactParameters, ParameterBounds};
use crate::slip::{
    ContactMode, SlipDetector, SlipEvent, SlipOutput, SlipSettings, SpeedMeasure, VelocityFilter,
};
use crate::window::{ForceSample, ForceWindow};
use climb_core::filter::SecondOrderSettings;

/// Settings of the whole estimator (shared by every foot). Validated by
/// [`EstimatorSettings::validate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorSettings {
    /// Slip detector settings.
    pub slip: SlipSettings,
    /// Window length `T` in samples, `>= 2`. Default 15 (section 6.2; the authors' code used 10).
    pub window_len: usize,
    /// Samples needed before the first update, `2 ..= window_len`; `None` means `window_len`
    /// (the authors' rule: update once the window is full). Default `None`.
    pub min_samples: Option<usize>,
    /// Kalman-like estimator settings.
    pub kalman: KalmanSettings,
    /// Physical bounds every estimate is clamped to.
    pub bounds: ParameterBounds,
    /// Observability threshold: the smallest standard deviation of `f_z` over the window (N)
    /// for which `mu` and `f_m` are separately observable, `>= 0`. Default `0.1`.
    pub min_f_z_std: f64,
    /// Whether to also run the least-squares fit each update (for comparison). Default `true`.
    pub least_squares: bool,
    /// Acceptance policy; `None` disables it (the estimate is reported, nothing is accepted).
    /// Default `Some(AcceptanceSettings::default())` (the authors' values).
    pub acceptance: Option<AcceptanceSettings>,
    /// Prior (initially assumed) parameters for every foot. Default `mu = 0.5`, `f_m = 50` N.
    pub prior: ContactParameters,
    /// Largest admissible absolute force component, N. Default `1e5`.
    pub max_abs_force: f64,
}

impl Default for EstimatorSettings {
    fn default() -> Self {
        Self {
            slip: SlipSettings::default(),
            window_len: 15,
            min_samples: None,
            kalman: KalmanSettings::default(),
            bounds: ParameterBounds::default(),
            min_f_z_std: 0.1,
            least_squares: true,
            acceptance: Some(AcceptanceSettings::default()),
            prior: ContactParameters { mu: 0.5, f_m: 50.0 },
            max_abs_force: 1e5,
        }
    }
}

impl EstimatorSettings {
    /// The configuration of the authors' implementation (`PAPER-NOTES.md` section 3), where it
    /// differs from the paper: window of 10 samples, `r = 0.1`, `P_0 = Q`, the second-order
    /// 30 Hz / `zeta = 0.9` velocity filter, tangential speed with the normal-velocity
    /// condition `|v_z| < 0.001` m/s; acceptance policy on. Everything else as [`Default`].
    #[must_use]
    pub fn authors_implementation() -> Self {
        let d = Self::default();
        let kalman = KalmanSettings {
            r: 0.1,
            p0: d.kalman.q,
            ..d.kalman
        };
        let slip = SlipSettings {
            filter: VelocityFilter::SecondOrder(SecondOrderSettings::default()),
            speed_measure: SpeedMeasure::Tangential,
            max_normal_speed: Some(0.001),
            ..d.slip
        };
        Self {
            slip,
            window_len: 10,
            kalman,
            ..d
        }
    }

    /// The effective `min_samples`.
    #[must_use]
    pub fn effective_min_samples(&self) -> usize {
        self.min_samples.unwrap_or(self.window_len)
    }

    /// Checks every field.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidSetting`] naming the field, or [`EstimatorError::Core`].
    pub fn validate(&self) -> Result<(), EstimatorError> {
        self.slip.validate()?;
        self.kalman.validate()?;
        self.bounds.validate()?;
        if let Some(a) = &self.acceptance {
            a.validate()?;
        }
        if self.window_len < 2 {
            return Err(EstimatorError::InvalidSetting {
                name: "window_len",
                value: self.window_len as f64,
                reason: "the window needs at least 2 samples",
            });
        }
        let m = self.effective_min_samples();
        if m < 2 || m > self.window_len {
            return Err(EstimatorError::InvalidSetting {
                name: "min_samples",
                value: m as f64,
                reason: "must be in 2 ..= window_len",
            });
        }
        if !self.min_f_z_std.is_finite() || self.min_f_z_std < 0.0 {
            return Err(EstimatorError::InvalidSetting {
                name: "min_f_z_std",
                value: self.min_f_z_std,
                reason: "must be finite and >= 0 N",
            });
        }
        if !self.max_abs_force.is_finite() || self.max_abs_force <= 0.0 {
            return Err(EstimatorError::InvalidSetting {
                name: "max_abs_force",
                value: self.max_abs_force,
                reason: "must be finite and > 0 N",
            });
        }
        let p = self.prior;
        ContactParameters::try_new(p.mu, p.f_m)?;
        let (_, clamped) = self.bounds.clamp_theta(p.to_theta());
        if clamped {
            return Err(EstimatorError::InvalidSetting {
                name: "prior",
                value: p.mu,
                reason: "prior must lie inside the parameter bounds",
            });
        }
        Ok(())
    }
}

/// One foot's measurements for one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootInput {
    /// Linear velocity of the foot's pad centre relative to `W`, expressed in the contact frame
    /// `C`, m/s.
    pub v_C: Vector3<f64>,
    /// Measured force on the foot `[f_x, f_y, f_z]` expressed in `C`, N; `f_z` is the net
    /// reaction (contact normal force minus magnet pull, `docs/conventions.md`).
    pub f_C: Vector3<f64>,
    /// Contact mode from the controller's state machine.
    pub mode: ContactMode,
}

/// What the estimation stage did this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EstimationStatus {
    /// The foot is not slipping: nothing to estimate.
    Idle,
    /// Slipping with the magnet off: no estimation.
    MagnetOff,
    /// Collecting samples; `samples < min_samples`.
    Filling {
        /// Samples in the window.
        samples: usize,
    },
    /// A Kalman update ran over the window.
    Kalman(KalmanStatus),
}

/// Output of one [`ContactEstimator::update`].
#[derive(Debug, Clone, PartialEq)]
pub struct FootOutput {
    /// Slip detection and slippage rate.
    pub slip: SlipOutput,
    /// Estimation stage status.
    pub estimation: EstimationStatus,
    /// Least-squares fit over the same window, when it ran (`EstimationStatus::Kalman` and
    /// [`EstimatorSettings::least_squares`]); an error for a degenerate window.
    pub least_squares: Option<Result<LeastSquaresEstimate, EstimatorError>>,
    /// Current Kalman-like estimate `(mu, f_m)`, physical (clamped).
    pub estimate: ContactParameters,
    /// Parameters the controller should assume for this foot (changed only by accepted
    /// estimates or [`ContactEstimator::set_assumed`]).
    pub assumed: ContactParameters,
    /// Acceptance decision, when the policy is enabled and a Kalman update succeeded.
    pub decision: Option<Decision>,
}

/// Per-foot state held by [`ContactEstimator`].
#[derive(Debug, Clone, PartialEq)]
pub struct FootState {
    name: String,
    detector: SlipDetector,
    window: ForceWindow,
    kalman: KalmanEstimator,
    gate: Option<AcceptanceGate>,
    assumed: ContactParameters,
}

impl FootState {
    /// Foot name.
    #[must_use]
    pub fn name(&self) -> &str {
        &self.name
    }
    /// The slip detector.
    #[must_use]
    pub fn detector(&self) -> &SlipDetector {
        &self.detector
    }
    /// The force window.
    #[must_use]
    pub fn window(&self) -> &ForceWindow {
        &self.window
    }
    /// The Kalman-like estimator.
    #[must_use]
    pub fn kalman(&self) -> &KalmanEstimator {
        &self.kalman
    }
    /// The parameters currently assumed for this foot.
    #[must_use]
    pub fn assumed(&self) -> ContactParameters {
        self.assumed
    }
}

/// Contact estimator for a set of named feet (see the [module docs](self)). All buffers are
/// sized at construction; [`update`](Self::update) does not allocate (except to build an
/// error).
#[derive(Debug, Clone, PartialEq)]
pub struct ContactEstimator {
    settings: EstimatorSettings,
    feet: Vec<FootState>,
}

impl ContactEstimator {
    /// An estimator for the feet `names` (in the order given), all starting in swing at the
    /// prior.
    ///
    /// # Errors
    /// Invalid settings, or an empty or duplicated foot name
    /// ([`EstimatorError::InvalidFootName`]).
    pub fn try_new<S: AsRef<str>>(
        settings: EstimatorSettings,
        names: &[S],
    ) -> Result<Self, EstimatorError> {
        settings.validate()?;
        let mut feet: Vec<FootState> = Vec::with_capacity(names.len());
        for n in names {
            let name = n.as_ref();
            if name.is_empty() {
                return Err(EstimatorError::InvalidFootName {
                    name: String::new(),
                    reason: "empty name",
                });
            }
            if feet.iter().any(|f| f.name == name) {
                return Err(EstimatorError::InvalidFootName {
                    name: name.to_owned(),
                    reason: "duplicate name",
                });
            }
            feet.push(FootState {
                name: name.to_owned(),
                detector: SlipDetector::try_new(settings.slip)?,
                window: ForceWindow::try_new(settings.window_len)?,
                kalman: KalmanEstimator::try_new(settings.kalman, settings.prior)?,
                gate: settings
                    .acceptance
                    .map(AcceptanceGate::try_new)
                    .transpose()?,
                assumed: settings.prior,
            });
        }
        Ok(Self { settings, feet })
    }

    /// The settings.
    #[must_use]
    pub fn settings(&self) -> &EstimatorSettings {
        &self.settings
    }

    /// Number of feet.
    #[must_use]
    pub fn num_feet(&self) -> usize {
        self.feet.len()
    }

    /// Index of the foot called `name`: its position in the names given to
    /// [`ContactEstimator::try_new`], the `foot` argument of [`ContactEstimator::update`].
    /// Foot indices are plain `usize` in every crate of the workspace
    /// (`docs/conventions.md`, "Name lookups").
    ///
    /// # Errors
    /// [`EstimatorError::UnknownFoot`] naming `name`.
    pub fn foot_id(&self, name: &str) -> Result<usize, EstimatorError> {
        self.feet
            .iter()
            .position(|f| f.name == name)
            .ok_or_else(|| EstimatorError::UnknownFoot {
                name: name.to_owned(),
            })
    }

    /// State of a foot.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidFootId`].
    pub fn foot(&self, foot: usize) -> Result<&FootState, EstimatorError> {
        self.feet.get(foot).ok_or(EstimatorError::InvalidFootId {
            index: foot,
            count: self.feet.len(),
        })
    }

    /// Overrides the parameters assumed for a foot (for example after the controller changed
    /// them). They seed the Kalman estimator at the next slip onset.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidFootId`], or [`EstimatorError::InvalidSetting`] for
    /// non-physical parameters.
    pub fn set_assumed(
        &mut self,
        foot: usize,
        parameters: ContactParameters,
    ) -> Result<(), EstimatorError> {
        let p = ContactParameters::try_new(parameters.mu, parameters.f_m)?;
        let count = self.feet.len();
        let state = self
            .feet
            .get_mut(foot)
            .ok_or(EstimatorError::InvalidFootId { index: foot, count })?;
        state.assumed = p;
        Ok(())
    }

    /// One control tick for one foot (see the [module docs](self)).
    ///
    /// # Errors
    /// [`EstimatorError::InvalidFootId`]; [`EstimatorError::NonFinite`] or
    /// [`EstimatorError::OutOfRange`] for a bad input (the foot's state is then unchanged).
    pub fn update(&mut self, foot: usize, input: &FootInput) -> Result<FootOutput, EstimatorError> {
        let s = &self.settings;
        let count = self.feet.len();
        let index = foot;
        let foot = self
            .feet
            .get_mut(index)
            .ok_or(EstimatorError::InvalidFootId { index, count })?;
        for (what, v) in [("v_C", &input.v_C), ("f_C", &input.f_C)] {
            if let Some(index) = v.iter().position(|x| !x.is_finite()) {
                return Err(EstimatorError::NonFinite {
                    foot: foot.name.clone(),
                    what,
                    index,
                });
            }
        }
        let f_max = input.f_C.amax();
        if f_max > s.max_abs_force {
            return Err(EstimatorError::OutOfRange {
                foot: foot.name.clone(),
                what: "f_C",
                value: f_max,
                limit: s.max_abs_force,
            });
        }
        let slip = foot
            .detector
            .update(&input.v_C, input.mode)
            .map_err(|e| match e {
                EstimatorError::NonFinite { what, index, .. } => EstimatorError::NonFinite {
                    foot: foot.name.clone(),
                    what,
                    index,
                },
                other => other,
            })?;
        match slip.event {
            SlipEvent::Onset => {
                foot.window.clear();
                foot.kalman.reset(foot.assumed);
                if let Some(g) = foot.gate.as_mut() {
                    g.reset();
                }
            }
            SlipEvent::Ended(_) => foot.window.clear(),
            SlipEvent::None => {}
        }
        let mut estimation = EstimationStatus::Idle;
        let mut ls = None;
        let mut decision = None;
        if slip.slipping {
            if input.mode == (ContactMode::Stance { magnet_on: true }) {
                foot.window.push(ForceSample::from_force(&input.f_C))?;
                if foot.window.len() >= s.effective_min_samples() {
                    let stats = foot.window.stats();
                    let status = foot.kalman.update(&stats, s.min_f_z_std, &s.bounds);
                    estimation = EstimationStatus::Kalman(status);
                    if s.least_squares {
                        ls = Some(least_squares(
                            foot.window.samples_unordered(),
                            s.min_f_z_std,
                            &s.bounds,
                        ));
                    }
                    if let (KalmanStatus::Updated { .. }, Some(g)) = (status, foot.gate.as_mut()) {
                        let est = foot.kalman.parameters(&s.bounds);
                        decision = Some(g.evaluate(est, &mut foot.assumed));
                    }
                } else {
                    estimation = EstimationStatus::Filling {
                        samples: foot.window.len(),
                    };
                }
            } else {
                estimation = EstimationStatus::MagnetOff;
            }
        }
        Ok(FootOutput {
            slip,
            estimation,
            least_squares: ls,
            estimate: foot.kalman.parameters(&s.bounds),
            assumed: foot.assumed,
            decision,
        })
    }
}
