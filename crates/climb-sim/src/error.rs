//! The error type of `climb-sim`.

use thiserror::Error;

/// Errors returned by `climb-sim` constructors, setters and the step.
///
/// Solver *outcomes* that are not failures (converged, iteration cap reached) are reported in
/// [`crate::solver::SolveStatus`]; this enum is for input that cannot be processed and for a
/// state that has diverged.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SimError {
    /// A value that must be finite is NaN or infinite.
    #[error("non-finite value in {what} at index {index}")]
    NonFinite {
        /// Which input holds the value (for example `"tau"`).
        what: &'static str,
        /// Index of the first offending entry.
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
    /// A foot name that the robot does not have.
    #[error("unknown foot {name:?}")]
    UnknownFoot {
        /// The name that was asked for.
        name: String,
    },
    /// A foot index out of range.
    #[error("foot index {index} out of range (robot has {count} feet)")]
    FootIndex {
        /// The index that was asked for.
        index: usize,
        /// Number of feet.
        count: usize,
    },
    /// A scene/panel description that is not a valid geometry.
    #[error("invalid geometry in {item}: {reason}")]
    Geometry {
        /// Which item (for example `"panel 3 (wall)"`).
        item: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A scene file that cannot be read or parsed.
    #[error("cannot read scene {source_name}: {reason}")]
    SceneParse {
        /// File name or `"<string>"`.
        source_name: String,
        /// The parser's or the file system's message.
        reason: String,
    },
    /// The robot model could not be used (missing frame, unsupported joint...).
    #[error("robot model: {reason}")]
    Model {
        /// What the model crate reported.
        reason: String,
    },
    /// The state became non-finite or exceeded the divergence bounds during a step.
    #[error("state diverged at step {step}: {reason}")]
    Diverged {
        /// Index of the step (0-based count of completed steps before this one).
        step: u64,
        /// Which quantity diverged.
        reason: &'static str,
    },
    /// `step2` was called without a preceding `step1`.
    #[error("step2 called without step1")]
    StepOrder,
}
