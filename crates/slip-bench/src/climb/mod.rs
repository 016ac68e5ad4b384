//! The climbing runs of `slip-bench climb`, `estimate` and `weights` (issue 12): scenario
//! files, the adapter to the simulator, one run, its outputs, figures and report. See
//! `docs/climbing.md`.

pub mod adapter;
pub mod output;
pub mod plots;
pub mod run;
pub mod scenario;
