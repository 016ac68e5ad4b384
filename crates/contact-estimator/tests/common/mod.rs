//! Shared test helpers.
pub mod study;
