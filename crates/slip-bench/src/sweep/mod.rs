//! `slip-bench sweep` (issue 13): a Monte Carlo robustness map of the climbing controllers over
//! the poor foot's true friction coefficient and magnetic adhesion, run on all cores and in
//! shards on a cluster. See `docs/sweep.md`.
//!
//! The pieces, in the order a sweep uses them:
//! - [`spec`]: the grids, the sweep's inputs and their hash (the sweep id), the episode list
//!   with its deterministic per-episode seeds and perturbations, the shards;
//! - [`episode`]: one episode (one controller on one instance of one cell) through the
//!   climbing runner of `slip-bench climb`, as one CSV row;
//! - [`table`]: the episode CSV (a commented header naming the sweep, one row per episode),
//!   its reader, and the merge of shards;
//! - [`maps`]: per controller and cell, the success rate and the mean slip distance; the
//!   heatmaps and the difference maps against `none`;
//! - [`report`]: the markdown summary (success boundaries, `both` against `none`).

pub mod episode;
pub mod maps;
pub mod report;
pub mod spec;
pub mod table;
