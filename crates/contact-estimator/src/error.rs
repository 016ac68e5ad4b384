//! The error type of `contact-estimator`.

use climb_core::CoreError;
use thiserror::Error;

/// Errors returned by `contact-estimator` constructors, validators and updates.
///
/// Data conditions that are expected during operation (a window whose normal force does not
/// vary, too few samples yet, an estimate that had to be clamped) are *status values*
/// ([`crate::KalmanStatus`], [`crate::Decision`]) on the update path; the stand-alone
/// [`crate::least_squares()`] reports them as errors because it has no prior to fall back on.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum EstimatorError {
    /// A setting is out of its admissible range.
    #[error("invalid setting {name} = {value}: {reason}")]
    InvalidSetting {
        /// Setting name (for example `"window_len"`).
        name: &'static str,
        /// The offending value (converted to `f64`).
        value: f64,
        /// What the admissible range is.
        reason: &'static str,
    },
    /// A measurement or parameter that must be finite is NaN or infinite.
    #[error("non-finite {what} for foot {foot:?} (component {index})")]
    NonFinite {
        /// Foot name (empty when the input is not tied to a foot).
        foot: String,
        /// Which input (for example `"v_C"`, `"f_C"`).
        what: &'static str,
        /// Index of the first offending component.
        index: usize,
    },
    /// A finite measurement is beyond the admissible magnitude.
    #[error("{what} for foot {foot:?} has magnitude {value} above the limit {limit}")]
    OutOfRange {
        /// Foot name (empty when the input is not tied to a foot).
        foot: String,
        /// Which input.
        what: &'static str,
        /// The offending magnitude.
        value: f64,
        /// The admissible limit.
        limit: f64,
    },
    /// Fewer samples than the computation needs.
    #[error("too few samples: got {got}, need at least {needed}")]
    TooFewSamples {
        /// Samples available.
        got: usize,
        /// Samples needed.
        needed: usize,
    },
    /// The normal force does not vary over the window, so `mu` and `f_m` are not separately
    /// observable (eq. 19 is singular).
    #[error(
        "normal force is constant over the window (std {std} N below {min} N): mu and f_m are not separately observable"
    )]
    ConstantNormalForce {
        /// Standard deviation of `f_z` over the window, N.
        std: f64,
        /// The configured minimum, N.
        min: f64,
    },
    /// No foot has this name.
    #[error("unknown foot {name:?}")]
    UnknownFoot {
        /// The name that was asked for.
        name: String,
    },
    /// A foot index does not belong to this estimator.
    #[error("foot index {index} out of range (estimator has {count} feet)")]
    InvalidFootId {
        /// The index given.
        index: usize,
        /// Number of feet in the estimator.
        count: usize,
    },
    /// Two feet share a name, or a name is empty.
    #[error("invalid foot name {name:?}: {reason}")]
    InvalidFootName {
        /// The name.
        name: String,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// An error from `climb-core` (filter construction or input).
    #[error(transparent)]
    Core(#[from] CoreError),
}
