//! The error type of `wbc-qp`.

use thiserror::Error;

/// Errors of the whole-body controller: bad settings, bad per-tick input, and model failures.
///
/// A QP that has no solution is *not* an error: the tick falls back to a safe command and says
/// so in [`crate::TickReport::status`].
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum WbcError {
    /// A setting or input parameter is out of range.
    #[error("invalid parameter `{name}` = {value}: {reason}")]
    InvalidParameter {
        /// The parameter (for per-foot inputs `contacts[k].field`).
        name: String,
        /// The rejected value.
        value: f64,
        /// Why it was rejected.
        reason: &'static str,
    },
    /// A vector or slice has the wrong length.
    #[error("{what}: expected length {expected}, got {got}")]
    DimensionMismatch {
        /// What was passed.
        what: &'static str,
        /// Required length.
        expected: usize,
        /// Given length.
        got: usize,
    },
    /// A state or reference entry is NaN or infinite.
    #[error("{what}[{index}] is not finite")]
    NonFinite {
        /// Which input.
        what: &'static str,
        /// First offending index.
        index: usize,
    },
    /// A foot name or index that the robot spec does not have.
    #[error("unknown foot `{name}`")]
    UnknownFoot {
        /// The name (or `#index`).
        name: String,
    },
    /// The robot spec does not fit the controller (no feet, a foot frame missing).
    #[error("robot spec: {reason}")]
    InvalidSpec {
        /// What is wrong.
        reason: String,
    },
    /// An error of the rigid-body model (bad configuration, unknown frame).
    #[error("model: {0}")]
    Model(#[from] magneto_model::ModelError),
    /// An error of `climb-core` (trajectory pieces, cone parameters).
    #[error("core: {0}")]
    Core(#[from] climb_core::CoreError),
}

/// Checks the length and finiteness of a slice.
pub(crate) fn check_slice(what: &'static str, x: &[f64], expected: usize) -> Result<(), WbcError> {
    if x.len() != expected {
        return Err(WbcError::DimensionMismatch {
            what,
            expected,
            got: x.len(),
        });
    }
    if let Some(index) = x.iter().position(|e| !e.is_finite()) {
        return Err(WbcError::NonFinite { what, index });
    }
    Ok(())
}

/// `Err(InvalidParameter)` unless `value` is finite and `>= lo`.
pub(crate) fn check_at_least(
    name: &str,
    value: f64,
    lo: f64,
    reason: &'static str,
) -> Result<(), WbcError> {
    if value.is_finite() && value >= lo {
        Ok(())
    } else {
        Err(WbcError::InvalidParameter {
            name: name.to_owned(),
            value,
            reason,
        })
    }
}
