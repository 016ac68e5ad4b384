//! The crate's error type.

use thiserror::Error;

/// Everything that can go wrong when building or running the climbing controller. Each variant
/// names the offending item.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ControlError {
    /// A setting or script value is out of its domain (negative, NaN, empty, ...).
    #[error("invalid {name} = {value}: {reason}")]
    InvalidSetting {
        /// Dotted path of the setting (`script.durations[2]`, `settings.contact_loss_distance`).
        name: String,
        /// The offending value (NaN when not numeric).
        value: f64,
        /// What is wrong.
        reason: &'static str,
    },
    /// A foot name that the robot does not have.
    #[error("unknown foot `{name}` in {context}: the robot's feet are {known}")]
    UnknownFoot {
        /// The name.
        name: String,
        /// Where it was used (`script.sequence[3]`, `assumed_contact`).
        context: String,
        /// The robot's foot names, comma separated.
        known: String,
    },
    /// A sensor reading with the wrong size.
    #[error("sensor reading {what}: expected {expected} entries, got {got}")]
    DimensionMismatch {
        /// Which reading (`q`, `v`, `feet`).
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A non-finite sensor reading.
    #[error("sensor reading {what}[{index}] is not finite")]
    NonFinite {
        /// Which reading (`q`, `v`, `feet[k].wrench`, `time`).
        what: &'static str,
        /// Index of the first bad entry.
        index: usize,
    },
    /// The robot model rejected a configuration.
    #[error("robot model: {0}")]
    Model(#[from] magneto_model::ModelError),
    /// The centroidal planner rejected a problem or its settings.
    #[error("centroidal planner: {0}")]
    Planner(#[from] centroidal_planner::PlannerError),
    /// The contact estimator rejected an input or its settings.
    #[error("contact estimator: {0}")]
    Estimator(#[from] contact_estimator::EstimatorError),
    /// The whole-body controller rejected its settings or a request.
    #[error("whole-body controller: {0}")]
    Wbc(#[from] wbc_qp::WbcError),
    /// `climb-core` (splines, filters) rejected a value.
    #[error("climb-core: {0}")]
    Core(#[from] climb_core::CoreError),
}

impl ControlError {
    pub(crate) fn invalid(name: impl Into<String>, value: f64, reason: &'static str) -> Self {
        Self::InvalidSetting {
            name: name.into(),
            value,
            reason,
        }
    }

    /// `Err` naming the first `(name, value)` that is not finite and `> 0`.
    pub(crate) fn check_positive(items: &[(&'static str, f64)]) -> Result<(), Self> {
        match items.iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
            Some(&(name, v)) => Err(Self::invalid(name, v, "must be finite and > 0")),
            None => Ok(()),
        }
    }

    /// `Err` naming `name` unless `value` lies in `(0, 1]`.
    pub(crate) fn check_fraction(name: &'static str, value: f64) -> Result<(), Self> {
        if value > 0.0 && value <= 1.0 {
            Ok(())
        } else {
            Err(Self::invalid(name, value, "must lie in (0, 1]"))
        }
    }
}
