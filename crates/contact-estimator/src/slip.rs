//! Per-foot slip detection and slippage rate (sections 5.1 and 6.2).
//!
//! # Signal
//!
//! The input is the linear velocity of the foot's pad centre relative to the world, expressed
//! in the contact frame `C` (m/s): `v_C = R_WC^T (J_c(q) v)_linear` for a
//! `LocalWorldAligned` Jacobian. It is low-pass filtered component-wise
//! (default [`climb_core::filter::LowPass`], first-order zero-order hold at 30 Hz, 1 kHz; option
//! [`VelocityFilter::SecondOrder`], the authors' 30 Hz, `zeta = 0.9` filter), and the
//! *speed* is the norm of the filtered velocity: the full 3-D norm by default (section 5.1's
//! `||v_contact foot||`), or the tangential norm `||(v_x, v_y)||` ([`SpeedMeasure`]).
//!
//! # Slippage rate (section 5.1)
//!
//! `alpha_s = 1` if `speed <= v_threshold`, else `speed / v_threshold`: continuous, `>= 1`.
//! It is computed from the filtered speed on every stance tick, independently of the debounce
//! below, and is `1` in swing. See [`slippage_rate`].
//!
//! # Slip state and its rules (explicit debounce and resets)
//!
//! A stance tick is a *slip candidate* when `speed > v_threshold` and, if
//! [`SlipSettings::max_normal_speed`] is set (the authors' condition, `PAPER-NOTES.md` section 3:
//! `|v_z| < 0.001` m/s), `|v_z| < max_normal_speed`, and at least
//! [`SlipSettings::touchdown_blank_ticks`] stance ticks have passed since touchdown.
//!
//! - **Onset**: the foot becomes *slipping* after `onset_ticks` consecutive candidate ticks
//!   (default 1: the tick the filtered speed first exceeds the threshold). Event
//!   [`SlipEvent::Onset`].
//! - **Slip stop**: a slipping foot stops slipping after `release_ticks` consecutive
//!   non-candidate ticks (default 1). Event [`SlipEvent::Ended`] with [`SlipEndReason::Stopped`].
//! - **Lift-off** (mode becomes [`ContactMode::Swing`]): the filter is reset and held reset for
//!   the whole swing, counters are cleared, the foot is not slipping and `alpha_s = 1`. If it was
//!   slipping: [`SlipEndReason::LiftOff`]. At touchdown the filter is re-initialised by the first
//!   stance sample (no transient from the swing velocity).
//! - **Magnet switched** (stance with a different `magnet_on`): the filter keeps running (the
//!   velocity is continuous), but counters are cleared and a slipping foot ends its slip
//!   ([`SlipEndReason::MagnetSwitched`]): the adhesion being estimated has changed, so a new
//!   slip episode must start from a fresh onset. The switch tick itself is never a candidate.
//! - **Non-finite velocity**: the update returns an error and changes nothing.

use climb_core::CoreError;
use climb_core::filter::{LowPass, LowPassSettings, SecondOrderLowPass, SecondOrderSettings};
use nalgebra::Vector3;

use crate::EstimatorError;

/// What a foot is doing this tick, as known by the controller's state machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactMode {
    /// Foot in the air (or commanded to leave the surface): no slip detection, no estimation.
    Swing,
    /// Foot on the surface.
    Stance {
        /// Whether its electromagnet is on.
        magnet_on: bool,
    },
}

impl ContactMode {
    /// Stance with the magnet on (the normal climbing state).
    pub const STANCE: Self = Self::Stance { magnet_on: true };
}

/// Which low-pass filter smooths the foot velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VelocityFilter {
    /// First-order filter (the choice). Default: 30 Hz, `dt = 1e-3` s, zero-order hold.
    FirstOrder(LowPassSettings),
    /// Second-order Tustin filter (the authors' implementation: 30 Hz, `zeta = 0.9`).
    SecondOrder(SecondOrderSettings),
}

impl Default for VelocityFilter {
    fn default() -> Self {
        Self::FirstOrder(LowPassSettings::new(30.0, 1e-3))
    }
}

impl VelocityFilter {
    /// Sample period `dt`, s.
    #[must_use]
    pub fn dt(&self) -> f64 {
        match self {
            Self::FirstOrder(s) => s.dt,
            Self::SecondOrder(s) => s.dt,
        }
    }

    /// Checks the filter parameters.
    ///
    /// # Errors
    /// [`CoreError::InvalidParameter`].
    pub fn validate(&self) -> Result<(), CoreError> {
        match self {
            Self::FirstOrder(s) => s.validate(),
            Self::SecondOrder(s) => s.validate(),
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
enum FilterState {
    First(LowPass<Vector3<f64>>),
    Second(SecondOrderLowPass<Vector3<f64>>),
}

impl FilterState {
    fn new(f: VelocityFilter) -> Result<Self, CoreError> {
        Ok(match f {
            VelocityFilter::FirstOrder(s) => Self::First(LowPass::try_new(s)?),
            VelocityFilter::SecondOrder(s) => Self::Second(SecondOrderLowPass::try_new(s)?),
        })
    }
    #[inline]
    fn update(&mut self, v: Vector3<f64>) -> Result<Vector3<f64>, CoreError> {
        match self {
            Self::First(f) => f.update(v),
            Self::Second(f) => f.update(v),
        }
    }
    fn output(&self) -> Option<Vector3<f64>> {
        match self {
            Self::First(f) => f.output(),
            Self::Second(f) => f.output(),
        }
    }
    fn reset(&mut self) {
        match self {
            Self::First(f) => f.reset(),
            Self::Second(f) => f.reset(),
        }
    }
}

/// Which norm of the filtered velocity is compared with the threshold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SpeedMeasure {
    /// `||v||`, all three components (section 5.1). Default.
    #[default]
    Full,
    /// `||(v_x, v_y)||`, the tangential part only (the authors' detector).
    Tangential,
}

/// Settings of the slip detector. Validated by [`SlipSettings::validate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlipSettings {
    /// Velocity low-pass filter. Default first order, 30 Hz, `dt = 1e-3` s, zero-order hold.
    pub filter: VelocityFilter,
    /// Slip threshold `v_threshold` on the filtered speed, m/s, `> 0`. Default `0.005`.
    pub speed_threshold: f64,
    /// Norm used for the speed. Default [`SpeedMeasure::Full`].
    pub speed_measure: SpeedMeasure,
    /// Optional extra condition `|v_z| < max_normal_speed` (m/s) for a slip candidate (the
    /// authors used `Some(0.001)`). Default `None`.
    pub max_normal_speed: Option<f64>,
    /// Consecutive candidate ticks needed for an onset, `>= 1`. Default 1.
    pub onset_ticks: u32,
    /// Consecutive non-candidate ticks needed to end a slip, `>= 1`. Default 1.
    pub release_ticks: u32,
    /// Stance ticks after touchdown during which no tick is a candidate. Default 0.
    pub touchdown_blank_ticks: u32,
}

impl Default for SlipSettings {
    fn default() -> Self {
        Self {
            filter: VelocityFilter::default(),
            speed_threshold: 0.005,
            speed_measure: SpeedMeasure::Full,
            max_normal_speed: None,
            onset_ticks: 1,
            release_ticks: 1,
            touchdown_blank_ticks: 0,
        }
    }
}

impl SlipSettings {
    /// Checks every field.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidSetting`] or [`EstimatorError::Core`] (filter parameters).
    pub fn validate(&self) -> Result<(), EstimatorError> {
        self.filter.validate()?;
        if !self.speed_threshold.is_finite() || self.speed_threshold <= 0.0 {
            return Err(EstimatorError::InvalidSetting {
                name: "slip.speed_threshold",
                value: self.speed_threshold,
                reason: "must be finite and > 0 m/s",
            });
        }
        if let Some(v) = self.max_normal_speed {
            if !v.is_finite() || v <= 0.0 {
                return Err(EstimatorError::InvalidSetting {
                    name: "slip.max_normal_speed",
                    value: v,
                    reason: "must be finite and > 0 m/s",
                });
            }
        }
        if self.onset_ticks == 0 {
            return Err(EstimatorError::InvalidSetting {
                name: "slip.onset_ticks",
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        if self.release_ticks == 0 {
            return Err(EstimatorError::InvalidSetting {
                name: "slip.release_ticks",
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        Ok(())
    }
}

/// Slippage rate of section 5.1: `1` if `speed <= threshold`, else `speed / threshold`.
/// `speed` in m/s (`>= 0`), `threshold > 0` m/s; a NaN speed gives 1.
#[must_use]
#[inline]
pub fn slippage_rate(speed: f64, threshold: f64) -> f64 {
    if speed > threshold {
        speed / threshold
    } else {
        1.0
    }
}

/// Why a slip ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SlipEndReason {
    /// The filtered speed stayed at or below the threshold for `release_ticks` ticks.
    Stopped,
    /// The foot went to swing.
    LiftOff,
    /// The magnet was switched on or off.
    MagnetSwitched,
}

/// Slip state change on this tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SlipEvent {
    /// No change.
    None,
    /// The foot started slipping this tick.
    Onset,
    /// The foot stopped slipping this tick.
    Ended(SlipEndReason),
}

/// Output of one [`SlipDetector::update`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlipOutput {
    /// Filtered foot velocity in `C`, m/s (zero in swing).
    pub v_C_filtered: Vector3<f64>,
    /// Filtered speed (per [`SpeedMeasure`]), m/s (zero in swing).
    pub speed: f64,
    /// Slippage rate `alpha_s >= 1` (section 5.1).
    pub alpha_s: f64,
    /// Whether the foot is slipping after this tick (debounced).
    pub slipping: bool,
    /// State change on this tick.
    pub event: SlipEvent,
}

/// Slip detector of one foot. Updating never allocates.
#[derive(Debug, Clone, PartialEq)]
pub struct SlipDetector {
    settings: SlipSettings,
    filter: FilterState,
    mode: ContactMode,
    slipping: bool,
    above: u32,
    below: u32,
    stance_ticks: u32,
}

impl SlipDetector {
    /// A detector for a foot that starts in `ContactMode::Swing` (not slipping).
    ///
    /// # Errors
    /// Invalid settings ([`SlipSettings::validate`]).
    pub fn try_new(settings: SlipSettings) -> Result<Self, EstimatorError> {
        settings.validate()?;
        Ok(Self {
            settings,
            filter: FilterState::new(settings.filter)?,
            mode: ContactMode::Swing,
            slipping: false,
            above: 0,
            below: 0,
            stance_ticks: 0,
        })
    }

    /// The settings.
    #[must_use]
    pub fn settings(&self) -> &SlipSettings {
        &self.settings
    }

    /// Whether the foot is currently slipping.
    #[must_use]
    pub fn is_slipping(&self) -> bool {
        self.slipping
    }

    /// The contact mode of the last update.
    #[must_use]
    pub fn mode(&self) -> ContactMode {
        self.mode
    }

    /// Back to the initial state (swing, not slipping, filter reset).
    pub fn reset(&mut self) {
        self.filter.reset();
        self.mode = ContactMode::Swing;
        self.slipping = false;
        self.above = 0;
        self.below = 0;
        self.stance_ticks = 0;
    }

    fn end(&mut self, reason: SlipEndReason) -> SlipEvent {
        let was = self.slipping;
        self.slipping = false;
        self.above = 0;
        self.below = 0;
        if was {
            SlipEvent::Ended(reason)
        } else {
            SlipEvent::None
        }
    }

    /// One control tick: `v_C` is the foot velocity in `C` (m/s), `mode` the foot's contact mode
    /// this tick. Applies the rules of the [module docs](self).
    ///
    /// # Errors
    /// [`EstimatorError::NonFinite`] (`what = "v_C"`) for a NaN or infinite component; the
    /// detector is unchanged.
    #[inline]
    pub fn update(
        &mut self,
        v_C: &Vector3<f64>,
        mode: ContactMode,
    ) -> Result<SlipOutput, EstimatorError> {
        if let Some(index) = v_C.iter().position(|x| !x.is_finite()) {
            return Err(EstimatorError::NonFinite {
                foot: String::new(),
                what: "v_C",
                index,
            });
        }
        let prev = self.mode;
        self.mode = mode;
        let magnet_on = match mode {
            ContactMode::Swing => {
                self.filter.reset();
                self.stance_ticks = 0;
                let event = self.end(SlipEndReason::LiftOff);
                return Ok(SlipOutput {
                    v_C_filtered: Vector3::zeros(),
                    speed: 0.0,
                    alpha_s: 1.0,
                    slipping: false,
                    event,
                });
            }
            ContactMode::Stance { magnet_on } => magnet_on,
        };
        let mut event = SlipEvent::None;
        let switched =
            matches!(prev, ContactMode::Stance { magnet_on: was_on } if was_on != magnet_on);
        if switched {
            event = self.end(SlipEndReason::MagnetSwitched);
        }
        // The input was checked finite above, so the filter cannot fail; keep the previous
        // output defensively if it ever did.
        let v = self
            .filter
            .update(*v_C)
            .unwrap_or_else(|_| self.filter.output().unwrap_or(*v_C));
        self.stance_ticks = self.stance_ticks.saturating_add(1);
        let s = &self.settings;
        let speed = match s.speed_measure {
            SpeedMeasure::Full => v.norm(),
            SpeedMeasure::Tangential => v.x.hypot(v.y),
        };
        let alpha_s = slippage_rate(speed, s.speed_threshold);
        let normal_ok = s.max_normal_speed.is_none_or(|m| v.z.abs() < m);
        let blanked = self.stance_ticks <= s.touchdown_blank_ticks;
        let candidate = speed > s.speed_threshold && normal_ok && !blanked && !switched;
        if candidate {
            self.below = 0;
            self.above = self.above.saturating_add(1);
            if !self.slipping && self.above >= s.onset_ticks {
                self.slipping = true;
                event = SlipEvent::Onset;
            }
        } else {
            self.above = 0;
            self.below = self.below.saturating_add(1);
            if self.slipping && self.below >= s.release_ticks {
                self.slipping = false;
                self.below = 0;
                event = SlipEvent::Ended(SlipEndReason::Stopped);
            }
        }
        Ok(SlipOutput {
            v_C_filtered: v,
            speed,
            alpha_s,
            slipping: self.slipping,
            event,
        })
    }
}
