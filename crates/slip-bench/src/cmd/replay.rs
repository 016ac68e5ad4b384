//! `slip-bench replay RUN_DIR [--out FILE.html]`: the self-contained 3-D replay of a climbing
//! run (issue 14, `docs/replay.md`). `RUN_DIR` is a run directory of `slip-bench climb` (it
//! holds `replay.csv`), or the output directory of `climb --controller all`, whose runs the
//! page shows switchable or side by side.

use std::path::{Path, PathBuf};

use clap::Args;

use crate::climb::scenario::Scenario;
use crate::replay;

/// Arguments of `slip-bench replay`.
#[derive(Debug, Args, Clone)]
pub struct ReplayArgs {
    /// Run directory (holds `replay.csv`), or a directory of runs (`climb --controller all`).
    pub run_dir: PathBuf,
    /// Output HTML file. Default: `RUN_DIR/replay.html`.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Scenario file the runs came from (for the robot and the structure). Default: the one
    /// named in the run's `report.md`, else the shipped scenario of its `summary.json`
    /// structure.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Display rate of the replay, frames per second (the page interpolates the body poses
    /// between frames).
    #[arg(long, default_value_t = replay::document::DEFAULT_FPS)]
    pub fps: f64,
}

/// Runs `slip-bench replay`.
///
/// # Errors
/// A missing or malformed run directory (the message names the file), an unknown scenario, or
/// the output cannot be written.
pub fn run(args: &ReplayArgs) -> anyhow::Result<()> {
    let runs = replay::run_dir::discover(&args.run_dir)?;
    let scenario_path = match &args.scenario {
        Some(p) => p.clone(),
        None => replay::infer_scenario(&runs[0])?,
    };
    let scenario = Scenario::load(&scenario_path)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.run_dir.join("replay.html"));
    let w = replay::write(&scenario, &runs, &out, args.fps)?;
    println!("{}", written(&w, &scenario.path));
    Ok(())
}

/// Writes the replay of the runs `dirs` of `scenario` to `out` (for `climb --replay`).
///
/// # Errors
/// As [`replay::write`].
pub fn write_for_climb(scenario: &Scenario, dirs: &[PathBuf], out: &Path) -> anyhow::Result<()> {
    let w = replay::write(scenario, dirs, out, replay::document::DEFAULT_FPS)?;
    // stderr: `climb --json -` keeps stdout for the JSON.
    eprintln!("{}", written(&w, &scenario.path));
    Ok(())
}

fn written(w: &replay::Written, scenario: &Path) -> String {
    format!(
        "replay of {} ({} display frames) with the geometry of {}: {} ({:.2} MB)",
        w.controllers.join(", "),
        w.frames
            .iter()
            .map(ToString::to_string)
            .collect::<Vec<_>>()
            .join(" / "),
        scenario.display(),
        w.path.display(),
        w.bytes as f64 / 1e6
    )
}
