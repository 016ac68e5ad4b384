//! The error type of `centroidal-planner`.
//!
//! Errors are for input that cannot be planned at all (NaN, non-physical parameters,
//! degenerate contact sets, malformed JSON). An *infeasible* step is not an error: it is the
//! solver outcome [`crate::PlanStatus::Infeasible`].

use thiserror::Error;

/// Errors returned when a step problem cannot be processed.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum PlannerError {
    /// A value that must be finite is NaN or infinite.
    #[error("non-finite value in {what}")]
    NonFinite {
        /// Which input holds the value (for example `"feet[2].position"`).
        what: String,
    },
    /// A physical parameter is out of its admissible range.
    #[error("invalid {name} = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name, with the foot when it is per-foot (for example `"feet[1].mu"`).
        name: String,
        /// The offending value.
        value: f64,
        /// The admissible range.
        reason: &'static str,
    },
    /// The swing foot does not name a foot of the contact set.
    #[error("unknown swing foot {name:?} (feet are {known})")]
    UnknownSwingFoot {
        /// The requested name or index.
        name: String,
        /// The feet of the problem, comma separated.
        known: String,
    },
    /// No foot of the problem has this name (a lookup by name, [`crate::StepProblem::foot_index`]).
    #[error("unknown foot {name:?} (feet are {known})")]
    UnknownFoot {
        /// The requested name.
        name: String,
        /// The feet of the problem, comma separated.
        known: String,
    },
    /// A step file cannot be read ([`crate::StepProblem::from_file`]).
    #[error("cannot read step file {path}: {message}")]
    Io {
        /// The path as given.
        path: String,
        /// The operating-system message.
        message: String,
    },
    /// Two feet share a name.
    #[error("duplicate foot name {name:?}")]
    DuplicateFoot {
        /// The repeated name.
        name: String,
    },
    /// Too few feet: a step needs at least one stance foot besides the swing foot.
    #[error("a step needs at least 2 feet, got {got}")]
    TooFewFeet {
        /// The number of feet given.
        got: usize,
    },
    /// The contact set of a phase cannot balance an arbitrary wrench: `A W^-1 A^T` (appendix
    /// 8.2) is singular, e.g. fewer than three stance feet or collinear feet.
    #[error("contact set of the {phase} phase is degenerate (A W^-1 A^T is singular)")]
    DegenerateContacts {
        /// The phase whose contact set is degenerate.
        phase: crate::Phase,
    },
    /// A re-planning time is outside the phase it refers to.
    #[error("re-planning time {t_now} s is outside [0, {duration}) s of the {phase} phase")]
    ReplanTime {
        /// The phase being re-planned.
        phase: crate::Phase,
        /// Time since the start of that phase, s.
        t_now: f64,
        /// The phase duration, s.
        duration: f64,
    },
    /// The JSON step description is malformed (serde's message names the key and position).
    #[error("invalid step description: {0}")]
    Json(String),
}
