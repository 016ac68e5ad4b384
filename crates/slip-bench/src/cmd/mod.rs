//! One module per subcommand.

pub mod all;
pub mod climb;
pub mod model;
pub mod plan;
pub mod replay;
pub mod status;
pub mod steps;
pub mod sweep;
pub mod table3;

/// The worker pool of `--jobs N` (default: every core the OS reports).
pub(crate) fn worker_pool(jobs: Option<u32>) -> anyhow::Result<rayon::ThreadPool> {
    use anyhow::Context as _;
    let jobs = jobs.map_or_else(
        || std::thread::available_parallelism().map_or(1, usize::from),
        |j| j as usize,
    );
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .context("starting the worker threads")
}
