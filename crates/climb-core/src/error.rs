//! The error type of `climb-core`.

use thiserror::Error;

/// Errors returned by `climb-core` constructors and validators.
///
/// Solver *outcomes* (solved, infeasible, ...) are status values, not errors; see
/// [`crate::qp`]. This enum is for input that cannot be processed at all.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum CoreError {
    /// A value that must be finite is NaN or infinite.
    #[error("non-finite value in {what} at index {index}")]
    NonFinite {
        /// Which input holds the value (for example `"qp.h"`).
        what: &'static str,
        /// Flat index of the first offending entry.
        index: usize,
    },
    /// Two dimensions that must agree do not.
    #[error("dimension mismatch in {what}: expected {expected}, got {got}")]
    DimensionMismatch {
        /// Which input is mis-sized.
        what: &'static str,
        /// The expected size.
        expected: usize,
        /// The size that was given.
        got: usize,
    },
    /// A physical parameter is out of its admissible range.
    #[error("invalid parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name (for example `"mu"`).
        name: &'static str,
        /// The offending value.
        value: f64,
        /// What the admissible range is.
        reason: &'static str,
    },
    /// A spatial inertia is not physically realisable.
    #[error("non-physical inertia: {reason}")]
    InvalidInertia {
        /// Which condition fails (non-positive mass, indefinite, triangle inequality...).
        reason: String,
    },
    /// A spatial inertia violates a physical-validity condition.
    #[error("non-physical inertia: {0}")]
    NonPhysicalInertia(crate::spatial::InertiaViolation),
    /// A matrix that must be invertible is (numerically) singular.
    #[error("singular matrix in {what}")]
    Singular {
        /// Which matrix.
        what: &'static str,
    },
}

/// The first `(what, expected, got)` whose sizes differ, as a
/// [`CoreError::DimensionMismatch`] naming that dimension.
pub(crate) fn check_dims<const K: usize>(
    dims: [(&'static str, usize, usize); K],
) -> Result<(), CoreError> {
    match dims.into_iter().find(|&(_, expected, got)| expected != got) {
        Some((what, expected, got)) => Err(CoreError::DimensionMismatch {
            what,
            expected,
            got,
        }),
        None => Ok(()),
    }
}
