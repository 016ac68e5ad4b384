//! Discrete low-pass filters for sampled signals (foot velocities, forces).
//!
//! # First-order filter ([`LowPass`]), the default
//!
//! The continuous prototype is `H(s) = w_c / (s + w_c)` with `w_c = 2 pi f_c` (rad/s), time
//! constant `tau = 1 / w_c`, unit DC gain. Every discretisation below is written as the
//! recursion
//!
//! ```text
//! y_k = a y_{k-1} + b0 x_k + b1 x_{k-1},        a + b0 + b1 = 1   (DC gain exactly 1)
//! ```
//!
//! - [`Discretisation::ZeroOrderHold`] (default): `a = exp(-w_c dt)`, `b0 = alpha = 1 - a`,
//!   `b1 = 0`, i.e. `y_k = y_{k-1} + alpha (x_k - y_{k-1})`. This is the exact solution of
//!   `tau y' = x - y` over one sample with the input held constant, sampled at the end of the
//!   interval, with the new sample applied at once (no extra one-sample delay). Its step
//!   response from rest is `y_k = 1 - (1 - alpha)^(k+1) = 1 - exp(-(k+1) dt / tau)`: the
//!   continuous step response sampled exactly. Its gain at `f_c` is within 0.2 % of
//!   `1/sqrt(2)` when `f_c dt <= 0.03` (30 Hz at 1 kHz: -2.997 dB).
//! - [`Discretisation::Tustin`]: bilinear transform with frequency pre-warping at `f_c`, so the
//!   discrete gain at `f_c` is exactly `1/sqrt(2)` (-3 dB):
//!   `w = (2/dt) tan(pi f_c dt)`, `a = (2/dt - w) / (2/dt + w)`, `b0 = b1 = w / (2/dt + w)`.
//!
//! **Lag.** For a ramp input `x_k = r k dt` the steady-state output is `r (k dt - L)` with
//! `L = dt (a + b1) / (1 - a)` seconds ([`LowPassSettings::ramp_lag`]); for the zero-order
//! hold this is `L = dt (1 - alpha) / alpha ~= tau - dt / 2` (4.82 ms at 30 Hz / 1 kHz). The
//! transient of the zero-order hold from `y_0 = x_0 = 0` is exactly
//! `y_k = r dt (k - c (1 - (1 - alpha)^k))`, `c = (1 - alpha) / alpha`.
//!
//! # Second-order option ([`SecondOrderLowPass`])
//!
//! `H(s) = w_n^2 / (s^2 + 2 zeta w_n s + w_n^2)` discretised by Tustin with pre-warping at
//! `f_n`; this is the filter the authors' implementation used on foot velocities (30 Hz,
//! `zeta = 0.9`, see `PAPER-NOTES.md` section 3). With `zeta = 1/sqrt(2)` it is a Butterworth
//! filter whose -3 dB point is exactly `f_n`; with larger `zeta` the -3 dB point is lower.
//!
//! # Initialisation and bad input (both filters)
//!
//! A freshly built or [`reset`](LowPass::reset) filter is *uninitialised*: its first sample
//! initialises the state to steady state at that value and is returned unchanged (no start-up
//! transient from zero). [`reset_to`](LowPass::reset_to) sets the steady state explicitly.
//! An input with any NaN or infinite component is rejected with [`CoreError::NonFinite`] and
//! leaves the state untouched, so one bad sample never poisons the filter.
//!
//! The filtered value is generic ([`FilterValue`]): `f64` and `nalgebra::SVector<f64, D>`
//! (component-wise filtering, e.g. a foot linear velocity in `C`). Updates never allocate.
//!
//! ```
//! use climb_core::filter::{LowPass, LowPassSettings};
//! use nalgebra::Vector3;
//!
//! let mut lp = LowPass::<Vector3<f64>>::try_new(LowPassSettings::new(30.0, 1e-3)).unwrap();
//! let y0 = lp.update(Vector3::new(0.0, 0.0, 0.0)).unwrap();
//! let y1 = lp.update(Vector3::new(1.0, 0.0, 0.0)).unwrap();
//! assert_eq!(y0, Vector3::zeros());
//! assert!((y1.x - lp.settings().alpha()).abs() < 1e-15);
//! ```

use std::f64::consts::PI;
use std::ops::{Add, Mul, Sub};

use nalgebra::SVector;

use crate::CoreError;

/// A value a low-pass filter can filter: closed under addition, subtraction and scaling by
/// `f64`, with a finiteness check. Implemented for `f64` and `SVector<f64, D>`.
pub trait FilterValue:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<f64, Output = Self>
{
    /// Index of the first NaN or infinite component, or `None` if every component is finite.
    fn first_non_finite(&self) -> Option<usize>;
}

impl FilterValue for f64 {
    #[inline]
    fn first_non_finite(&self) -> Option<usize> {
        if self.is_finite() { None } else { Some(0) }
    }
}

impl<const D: usize> FilterValue for SVector<f64, D> {
    #[inline]
    fn first_non_finite(&self) -> Option<usize> {
        self.iter().position(|x| !x.is_finite())
    }
}

/// How the continuous first-order prototype is discretised (see the [module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Discretisation {
    /// Exact zero-order-hold step invariance: `alpha = 1 - exp(-2 pi f_c dt)`. Default.
    #[default]
    ZeroOrderHold,
    /// Bilinear (Tustin) transform pre-warped at `f_c`: exactly -3 dB at `f_c`.
    Tustin,
}

fn validate_rate(cutoff_hz: f64, dt: f64) -> Result<(), CoreError> {
    if !dt.is_finite() || dt <= 0.0 {
        return Err(CoreError::InvalidParameter {
            name: "dt",
            value: dt,
            reason: "sample period must be finite and > 0 s",
        });
    }
    if !cutoff_hz.is_finite() || cutoff_hz <= 0.0 {
        return Err(CoreError::InvalidParameter {
            name: "cutoff_hz",
            value: cutoff_hz,
            reason: "cutoff frequency must be finite and > 0 Hz",
        });
    }
    if cutoff_hz >= 0.5 / dt {
        return Err(CoreError::InvalidParameter {
            name: "cutoff_hz",
            value: cutoff_hz,
            reason: "cutoff frequency must be below the Nyquist frequency 1 / (2 dt)",
        });
    }
    Ok(())
}

/// Parameters of a first-order low-pass filter. Validated by [`LowPass::try_new`] and
/// [`LowPassSettings::validate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowPassSettings {
    /// Cutoff frequency `f_c` in Hz; finite, `0 < f_c < 1 / (2 dt)`.
    pub cutoff_hz: f64,
    /// Sample period `dt` in s; finite, `> 0`.
    pub dt: f64,
    /// Discretisation of the continuous prototype. Default [`Discretisation::ZeroOrderHold`].
    pub discretisation: Discretisation,
}

impl Default for LowPassSettings {
    /// 30 Hz at a 1 kHz tick, zero-order hold (the foot-velocity filter of issue 5).
    fn default() -> Self {
        Self::new(30.0, 1e-3)
    }
}

impl LowPassSettings {
    /// Zero-order-hold settings with cutoff `cutoff_hz` (Hz) and sample period `dt` (s).
    #[must_use]
    pub fn new(cutoff_hz: f64, dt: f64) -> Self {
        Self {
            cutoff_hz,
            dt,
            discretisation: Discretisation::ZeroOrderHold,
        }
    }

    /// The same settings with another discretisation.
    #[must_use]
    pub fn with_discretisation(mut self, discretisation: Discretisation) -> Self {
        self.discretisation = discretisation;
        self
    }

    /// Checks `cutoff_hz` and `dt` (finite, positive, cutoff below Nyquist).
    ///
    /// # Errors
    /// [`CoreError::InvalidParameter`] naming `cutoff_hz` or `dt`.
    pub fn validate(&self) -> Result<(), CoreError> {
        validate_rate(self.cutoff_hz, self.dt)
    }

    /// Time constant `tau = 1 / (2 pi f_c)` of the continuous prototype, in s.
    #[must_use]
    pub fn time_constant(&self) -> f64 {
        1.0 / (2.0 * PI * self.cutoff_hz)
    }

    /// Zero-order-hold smoothing factor `alpha = 1 - exp(-2 pi f_c dt)` (dimensionless).
    #[must_use]
    pub fn alpha(&self) -> f64 {
        -(-2.0 * PI * self.cutoff_hz * self.dt).exp_m1()
    }

    /// Recursion coefficients `(a, b0, b1)` of `y_k = a y_{k-1} + b0 x_k + b1 x_{k-1}`.
    #[must_use]
    pub fn coefficients(&self) -> (f64, f64, f64) {
        match self.discretisation {
            Discretisation::ZeroOrderHold => {
                let alpha = self.alpha();
                (1.0 - alpha, alpha, 0.0)
            }
            Discretisation::Tustin => {
                let k = 2.0 / self.dt;
                let w = k * (PI * self.cutoff_hz * self.dt).tan();
                let b = w / (k + w);
                ((k - w) / (k + w), b, b)
            }
        }
    }

    /// Steady-state lag `L` (s) of the output behind a ramp input: `L = dt (a + b1) / (1 - a)`.
    #[must_use]
    pub fn ramp_lag(&self) -> f64 {
        let (a, _, b1) = self.coefficients();
        self.dt * (a + b1) / (1.0 - a)
    }

    /// Magnitude of the discrete frequency response at `f_hz` (Hz):
    /// `|b0 + b1 e^{-jw}| / |1 - a e^{-jw}|`, `w = 2 pi f dt`.
    #[must_use]
    pub fn gain_at(&self, f_hz: f64) -> f64 {
        let (a, b0, b1) = self.coefficients();
        let w = 2.0 * PI * f_hz * self.dt;
        let (c, s) = (w.cos(), w.sin());
        let num = ((b0 + b1 * c).powi(2) + (b1 * s).powi(2)).sqrt();
        let den = ((1.0 - a * c).powi(2) + (a * s).powi(2)).sqrt();
        num / den
    }
}

/// First-order discrete low-pass filter of a [`FilterValue`] (see the [module docs](self) for
/// the discretisation, lag, initialisation and NaN rules).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowPass<T: FilterValue> {
    settings: LowPassSettings,
    a: f64,
    b0: f64,
    b1: f64,
    /// `(y_{k-1}, x_{k-1})`, `None` while uninitialised.
    state: Option<(T, T)>,
}

impl<T: FilterValue> LowPass<T> {
    /// Builds an uninitialised filter.
    ///
    /// # Errors
    /// [`CoreError::InvalidParameter`] if `cutoff_hz` or `dt` is not finite and positive, or
    /// the cutoff is not below the Nyquist frequency.
    pub fn try_new(settings: LowPassSettings) -> Result<Self, CoreError> {
        settings.validate()?;
        let (a, b0, b1) = settings.coefficients();
        Ok(Self {
            settings,
            a,
            b0,
            b1,
            state: None,
        })
    }

    /// The settings the filter was built with.
    #[must_use]
    pub fn settings(&self) -> &LowPassSettings {
        &self.settings
    }

    /// Filters one sample `x` and returns the new output `y_k`. The first sample after
    /// construction or [`reset`](Self::reset) is returned unchanged.
    ///
    /// # Errors
    /// [`CoreError::NonFinite`] (`what = "low-pass input"`, index of the first bad component)
    /// if `x` has a NaN or infinite component; the state is left unchanged.
    #[inline]
    pub fn update(&mut self, x: T) -> Result<T, CoreError> {
        if let Some(index) = x.first_non_finite() {
            return Err(CoreError::NonFinite {
                what: "low-pass input",
                index,
            });
        }
        let y = match self.state {
            None => x,
            Some((y_prev, x_prev)) => y_prev * self.a + x * self.b0 + x_prev * self.b1,
        };
        self.state = Some((y, x));
        Ok(y)
    }

    /// The last output, `None` while uninitialised.
    #[must_use]
    pub fn output(&self) -> Option<T> {
        self.state.map(|(y, _)| y)
    }

    /// Whether the filter has seen a sample since construction or the last reset.
    #[must_use]
    pub fn is_initialised(&self) -> bool {
        self.state.is_some()
    }

    /// Forgets the state: the next sample initialises the filter.
    pub fn reset(&mut self) {
        self.state = None;
    }

    /// Sets the filter to steady state at `y` (as if `y` had been the input forever).
    ///
    /// # Errors
    /// [`CoreError::NonFinite`] if `y` has a NaN or infinite component (state unchanged).
    pub fn reset_to(&mut self, y: T) -> Result<(), CoreError> {
        if let Some(index) = y.first_non_finite() {
            return Err(CoreError::NonFinite {
                what: "low-pass reset value",
                index,
            });
        }
        self.state = Some((y, y));
        Ok(())
    }
}

/// Parameters of the optional second-order low-pass filter [`SecondOrderLowPass`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SecondOrderSettings {
    /// Natural frequency `f_n` in Hz (the pre-warping frequency); `0 < f_n < 1 / (2 dt)`.
    pub cutoff_hz: f64,
    /// Sample period `dt` in s; finite, `> 0`.
    pub dt: f64,
    /// Damping ratio `zeta`, finite and `> 0`. `1/sqrt(2)` is Butterworth; the authors used 0.9.
    pub zeta: f64,
}

impl Default for SecondOrderSettings {
    /// The authors' foot-velocity filter: 30 Hz, `zeta = 0.9`, 1 kHz.
    fn default() -> Self {
        Self {
            cutoff_hz: 30.0,
            dt: 1e-3,
            zeta: 0.9,
        }
    }
}

impl SecondOrderSettings {
    /// Checks the parameters.
    ///
    /// # Errors
    /// [`CoreError::InvalidParameter`] naming `cutoff_hz`, `dt` or `zeta`.
    pub fn validate(&self) -> Result<(), CoreError> {
        validate_rate(self.cutoff_hz, self.dt)?;
        if !self.zeta.is_finite() || self.zeta <= 0.0 {
            return Err(CoreError::InvalidParameter {
                name: "zeta",
                value: self.zeta,
                reason: "damping ratio must be finite and > 0",
            });
        }
        Ok(())
    }

    /// Normalised biquad coefficients `([b0, b1, b2], [a1, a2])` of
    /// `y_k = b0 x_k + b1 x_{k-1} + b2 x_{k-2} - a1 y_{k-1} - a2 y_{k-2}`.
    #[must_use]
    pub fn coefficients(&self) -> ([f64; 3], [f64; 2]) {
        let k = 2.0 / self.dt;
        let w = k * (PI * self.cutoff_hz * self.dt).tan();
        let (k2, w2, zwk) = (k * k, w * w, 2.0 * self.zeta * w * k);
        let a0 = k2 + zwk + w2;
        let b = [w2 / a0, 2.0 * w2 / a0, w2 / a0];
        let a = [(2.0 * w2 - 2.0 * k2) / a0, (k2 - zwk + w2) / a0];
        (b, a)
    }
}

/// Second-order (Tustin, pre-warped) low-pass filter, offered as an option beside the default
/// first-order [`LowPass`]. Same initialisation and NaN rules as [`LowPass`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SecondOrderLowPass<T: FilterValue> {
    settings: SecondOrderSettings,
    b: [f64; 3],
    a: [f64; 2],
    /// `(x_{k-1}, x_{k-2}, y_{k-1}, y_{k-2})`, `None` while uninitialised.
    state: Option<(T, T, T, T)>,
}

impl<T: FilterValue> SecondOrderLowPass<T> {
    /// Builds an uninitialised filter.
    ///
    /// # Errors
    /// [`CoreError::InvalidParameter`] for a bad cutoff, sample period or damping ratio.
    pub fn try_new(settings: SecondOrderSettings) -> Result<Self, CoreError> {
        settings.validate()?;
        let (b, a) = settings.coefficients();
        Ok(Self {
            settings,
            b,
            a,
            state: None,
        })
    }

    /// The settings the filter was built with.
    #[must_use]
    pub fn settings(&self) -> &SecondOrderSettings {
        &self.settings
    }

    /// Filters one sample; the first sample after construction or reset is returned unchanged.
    ///
    /// # Errors
    /// [`CoreError::NonFinite`] if `x` has a NaN or infinite component (state unchanged).
    #[inline]
    pub fn update(&mut self, x: T) -> Result<T, CoreError> {
        if let Some(index) = x.first_non_finite() {
            return Err(CoreError::NonFinite {
                what: "low-pass input",
                index,
            });
        }
        let Some((x1, x2, y1, y2)) = self.state else {
            self.state = Some((x, x, x, x));
            return Ok(x);
        };
        let y = x * self.b[0] + x1 * self.b[1] + x2 * self.b[2] - y1 * self.a[0] - y2 * self.a[1];
        self.state = Some((x, x1, y, y1));
        Ok(y)
    }

    /// The last output, `None` while uninitialised.
    #[must_use]
    pub fn output(&self) -> Option<T> {
        self.state.map(|(_, _, y, _)| y)
    }

    /// Forgets the state: the next sample initialises the filter.
    pub fn reset(&mut self) {
        self.state = None;
    }
}
