//! `slip-bench replay` (issue 14): a self-contained 3-D replay of a climbing run, one HTML
//! file that opens offline from `file://` in any browser.
//!
//! - [`run_dir`] reads the run directories of `slip-bench climb` (`replay.csv`, `events.csv`,
//!   `summary.json`);
//! - [`geometry`] turns the robot model, its URDF and the scenario's scene into static shapes;
//! - [`document()`] builds the embedded JSON (decimated to the display rate);
//! - [`html`] assembles the page: the JSON blob, the vendored three.js 0.185.0 modules (MIT,
//!   `crates/slip-bench/vendor/three/`) and the page's own script and style.
//!
//! The page exposes `window.replay` (counts of panels, links and pads in the scene, `seek`,
//! the pads' screen positions, the state at the current time) for the browser test
//! (`crates/slip-bench/tests/replay_browser.rs`). See `docs/replay.md`.

pub mod document;
pub mod geometry;
pub mod html;
pub mod run_dir;

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};

use crate::climb::scenario::Scenario;
use document::{ReplayDoc, RobotDoc, SceneDoc};
use geometry::RobotGeometry;
use run_dir::RunRecord;

/// What [`write()`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Written {
    /// The HTML file.
    pub path: PathBuf,
    /// Its size, bytes.
    pub bytes: usize,
    /// Controllers, in page order.
    pub controllers: Vec<String>,
    /// Display frames per run.
    pub frames: Vec<usize>,
}

/// Reads `runs` (run directories of one scenario) and builds the replay document with the
/// geometry of `scenario`, at `fps` display frames per second.
///
/// # Errors
/// A run directory is missing or malformed, or the runs do not fit the scenario's robot.
pub fn document(scenario: &Scenario, runs: &[PathBuf], fps: f64) -> anyhow::Result<ReplayDoc> {
    if runs.is_empty() {
        bail!("no run to replay");
    }
    if !(fps.is_finite() && fps > 0.0) {
        bail!("--fps = {fps}: must be a finite number > 0");
    }
    let urdf_path = scenario.path.parent().map_or_else(
        || scenario.file.robot.urdf.clone(),
        |d| d.join(&scenario.file.robot.urdf),
    );
    let urdf = urdf_rs::read_file(&urdf_path)
        .with_context(|| format!("reading the visuals of {}", urdf_path.display()))?;
    let geometry = RobotGeometry::new(
        &scenario.model,
        &scenario.spec,
        Some(&urdf),
        climb_sim::SimSettings::default().pad_radius,
    );
    let records = runs
        .iter()
        .map(|d| RunRecord::load(d, &scenario.model))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let docs = records
        .iter()
        .map(|r| document::run_doc(&scenario.model, &geometry, r, fps))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let steps = docs
        .first()
        .and_then(|d| d.summary.get("steps_planned"))
        .and_then(serde_json::Value::as_u64);
    Ok(ReplayDoc {
        format: document::FORMAT,
        title: format!(
            "{}{}: {}",
            scenario.file.name,
            steps.map_or(String::new(), |s| format!(" ({s} steps)")),
            docs.iter()
                .map(|d| d.controller.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ),
        scenario: scenario.path.file_name().map_or_else(
            || scenario.path.display().to_string(),
            |f| f.to_string_lossy().into_owned(),
        ),
        scene: SceneDoc {
            name: scenario.scene.name.clone(),
            panels: geometry::panels(&scenario.scene),
        },
        robot: RobotDoc {
            name: scenario.model.name.clone(),
            geometry,
        },
        poor_foot: document::poor_foot(&records),
        slip_threshold: crate::climb::run::SLIP_THRESHOLD,
        fps,
        runs: docs,
    })
}

/// Writes the replay of `runs` to `out` and returns what was written.
///
/// # Errors
/// As [`document()`], or the file cannot be written.
pub fn write(
    scenario: &Scenario,
    runs: &[PathBuf],
    out: &Path,
    fps: f64,
) -> anyhow::Result<Written> {
    let doc = document(scenario, runs, fps)?;
    let page = html::page(&doc)?;
    std::fs::write(out, &page).with_context(|| format!("writing {}", out.display()))?;
    Ok(Written {
        path: out.to_path_buf(),
        bytes: page.len(),
        controllers: doc.runs.iter().map(|r| r.controller.clone()).collect(),
        frames: doc.runs.iter().map(|r| r.t.len()).collect(),
    })
}

/// The scenario of a run directory when the command line names none: the path in the first
/// run's `report.md` (`Scenario `PATH``) if that file exists, else the shipped scenario of the
/// `structure` label in its `summary.json` (`slope` -> `slope-unknown.toml`, `hexagonal` ->
/// `hexagonal-unknown.toml`, `overhang` -> `overhang.toml`). Only the robot and the scene are
/// taken from it; everything that moves comes from the CSV files.
///
/// # Errors
/// Neither source names a scenario file that exists.
pub fn infer_scenario(run: &Path) -> anyhow::Result<PathBuf> {
    if let Ok(report) = std::fs::read_to_string(run.join("report.md")) {
        if let Some(rest) = report.split("Scenario `").nth(1) {
            if let Some((path, _)) = rest.split_once('`') {
                let p = PathBuf::from(path);
                if p.is_file() {
                    return Ok(p);
                }
            }
        }
    }
    let summary = run.join("summary.json");
    let structure = std::fs::read_to_string(&summary)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v.get("structure")?.as_str().map(str::to_string));
    let file = match structure.as_deref() {
        Some("slope") => "slope-unknown.toml",
        Some("hexagonal") => "hexagonal-unknown.toml",
        Some("overhang") => "overhang.toml",
        _ => bail!(
            "cannot tell the scenario of {} (no report.md naming an existing scenario file, no \
             known `structure` in summary.json): pass --scenario FILE",
            run.display()
        ),
    };
    let local = PathBuf::from("assets/scenarios").join(file);
    if local.is_file() {
        return Ok(local);
    }
    Ok(Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/scenarios")
        .join(file))
}
