//! The data of a replay page: one JSON document (`ReplayDoc`), embedded in the page as a
//! `<script type="application/json">` element.
//!
//! Layout (format `slip-bench-replay/1`):
//! - the static geometry once: `panels`, `robot.bodies` (shapes in body frames), `robot.pads`;
//! - per run, sample times `t` (s) at the display rate (every `k`-th row of `replay.csv`,
//!   `k = round(rate / fps)`, the last row always kept), and per body flat position
//!   (`[x, y, z, ...]`, m) and quaternion (`[x, y, z, w, ...]`) tracks on those times: three.js
//!   `VectorKeyframeTrack` / `QuaternionKeyframeTrack` input as is;
//! - on the same times: the CoM planned and achieved, each pad's force (in `C`, N) and slip
//!   speed (m/s);
//! - step tracks `{t, v}` (the value holds from `t[i]` until `t[i + 1]`) built from every row
//!   of `replay.csv`, not only the displayed ones: pad states, believed and true `mu` and
//!   `f_m`, and the phases (`{t0, t1, phase, foot}`);
//! - the events of `events.csv` and the run's `summary.json`.
//!
//! Numbers are rounded for size: positions to 0.1 mm, quaternions to 1e-5, forces to 0.01 N,
//! speeds to 0.1 mm/s, `mu` to 1e-4, `f_m` to 1e-3 N; times to 1 us. Non-finite values are
//! `null`.

use magneto_model::{Data, Model};
use serde::Serialize;
use serde_json::Value;

use super::geometry::{PanelGeometry, Pose, RobotGeometry};
use super::run_dir::{EventRecord, RunRecord};

/// The format tag of the document.
pub const FORMAT: &str = "slip-bench-replay/1";
/// Default display rate, frames per second.
pub const DEFAULT_FPS: f64 = 60.0;

/// Rounds `x` to a multiple of `step` (`None` for non-finite values: JSON `null`).
fn round(x: f64, step: f64) -> Option<f64> {
    x.is_finite().then(|| {
        let r = (x / step).round() * step;
        // Print the shortest decimal of the rounded value (0.1 + 0.2 style noise removed).
        let digits = (-step.log10()).ceil().max(0.0) as usize;
        format!("{r:.digits$}").parse().unwrap_or(r)
    })
}

/// Rounding steps of the document's quantities.
pub mod precision {
    /// Times, s.
    pub const TIME: f64 = 1e-6;
    /// Positions, m.
    pub const POSITION: f64 = 1e-4;
    /// Quaternion components.
    pub const QUATERNION: f64 = 1e-5;
    /// Forces, N.
    pub const FORCE: f64 = 1e-2;
    /// Speeds, m/s.
    pub const SPEED: f64 = 1e-4;
    /// Friction coefficients.
    pub const MU: f64 = 1e-4;
    /// Magnetic adhesion, N.
    pub const ADHESION: f64 = 1e-3;
}
use precision as p;

/// A step track: `v[i]` holds from `t[i]` until `t[i + 1]` (and after the last).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepTrack<T> {
    /// Change times, s (the first is the run's first time).
    pub t: Vec<f64>,
    /// Values.
    pub v: Vec<T>,
}

impl<T: PartialEq + Clone> StepTrack<T> {
    /// The change points of `values` sampled at `times`.
    fn of(times: &[f64], values: impl IntoIterator<Item = T>) -> Self {
        let mut track = StepTrack {
            t: Vec::new(),
            v: Vec::new(),
        };
        for (t, v) in times.iter().zip(values) {
            if track.v.last() != Some(&v) {
                track.t.push(round(*t, p::TIME).unwrap_or(*t));
                track.v.push(v);
            }
        }
        track
    }
}

/// A body's pose tracks on the run's display times.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BodyTrack {
    /// Positions `[x, y, z, ...]`, `W`, m.
    pub p: Vec<Option<f64>>,
    /// Quaternions `[x, y, z, w, ...]` (`R_WB`), sign-continuous from frame to frame.
    pub q: Vec<Option<f64>>,
}

/// One foot's tracks.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FootDoc {
    /// Foot name.
    pub foot: String,
    /// Pad state (`stance`, `swing`, `slipping`, `lost`), every row of `replay.csv`.
    pub state: StepTrack<&'static str>,
    /// Measured force in `C` (net of the magnet), `[x, y, z, ...]` on the display times, N.
    pub force: Vec<Option<f64>>,
    /// True slip speed on the display times, m/s.
    pub slip: Vec<Option<f64>>,
    /// Believed `mu`.
    pub mu_believed: StepTrack<Option<f64>>,
    /// True `mu`.
    pub mu_true: StepTrack<Option<f64>>,
    /// Believed `f_m`, N.
    pub f_m_believed: StepTrack<Option<f64>>,
    /// True `f_m`, N.
    pub f_m_true: StepTrack<Option<f64>>,
}

/// One phase interval.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PhaseDoc {
    /// Start, s.
    pub t0: f64,
    /// End (the next interval's start, or the run's last time), s.
    pub t1: f64,
    /// Phase name.
    pub phase: String,
    /// Moving foot (empty when none).
    pub foot: String,
}

/// One run (one controller).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunDoc {
    /// Controller name.
    pub controller: String,
    /// The run directory's name.
    pub dir: String,
    /// `summary.json` (`null` when absent).
    pub summary: Value,
    /// Rows of `replay.csv` the run had (the display keeps fewer).
    pub rows: usize,
    /// Display times, s.
    pub t: Vec<f64>,
    /// Per body of `robot.bodies`.
    pub bodies: Vec<BodyTrack>,
    /// Planned CoM `[x, y, z, ...]`, `W`, m.
    pub com_ref: Vec<Option<f64>>,
    /// Achieved CoM.
    pub com: Vec<Option<f64>>,
    /// Per pad of `robot.pads`.
    pub feet: Vec<FootDoc>,
    /// Phases.
    pub phases: Vec<PhaseDoc>,
    /// `events.csv`.
    pub events: Vec<EventRecord>,
}

/// The scene part.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SceneDoc {
    /// Scene name.
    pub name: String,
    /// Panels.
    pub panels: Vec<PanelGeometry>,
}

/// The whole document.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplayDoc {
    /// [`FORMAT`].
    pub format: &'static str,
    /// Page title.
    pub title: String,
    /// File name of the scenario the geometry came from.
    pub scenario: String,
    /// The structure.
    pub scene: SceneDoc,
    /// Robot name and geometry.
    pub robot: RobotDoc,
    /// The foot with the smallest true `mu` (the poor foot of the slip plot).
    pub poor_foot: String,
    /// Slip threshold of the `slipping` state, m/s.
    pub slip_threshold: f64,
    /// Display rate asked for, frames per second.
    pub fps: f64,
    /// The runs.
    pub runs: Vec<RunDoc>,
}

/// The robot part.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobotDoc {
    /// Model name.
    pub name: String,
    /// Geometry.
    #[serde(flatten)]
    pub geometry: RobotGeometry,
}

/// The display rows of a run: every `k`-th row, `k = round(rate / fps)` (at least 1), and the
/// last row.
#[must_use]
pub fn display_rows(t: &[f64], fps: f64) -> Vec<usize> {
    let n = t.len();
    if n < 2 {
        return (0..n).collect();
    }
    let dt = (t[n - 1] - t[0]) / (n - 1) as f64;
    let k = if dt > 0.0 && fps > 0.0 {
        ((1.0 / fps) / dt).round().max(1.0) as usize
    } else {
        1
    };
    let mut rows: Vec<usize> = (0..n).step_by(k).collect();
    if rows.last() != Some(&(n - 1)) {
        rows.push(n - 1);
    }
    rows
}

/// Builds one run's document.
///
/// # Errors
/// The run's feet do not match the geometry's pads, or forward kinematics rejects a
/// configuration (the message names the run directory).
pub fn run_doc(
    model: &Model,
    geometry: &RobotGeometry,
    rec: &RunRecord,
    fps: f64,
) -> anyhow::Result<RunDoc> {
    let rows = display_rows(&rec.t, fps);
    let mut data = Data::new(model);
    let mut bodies: Vec<BodyTrack> = geometry
        .bodies
        .iter()
        .map(|_| BodyTrack {
            p: Vec::with_capacity(3 * rows.len()),
            q: Vec::with_capacity(4 * rows.len()),
        })
        .collect();
    let mut last_q: Vec<[f64; 4]> = vec![[0.0, 0.0, 0.0, 1.0]; geometry.bodies.len()];
    for &r in &rows {
        magneto_model::forward_kinematics(model, &mut data, &rec.q[r]).map_err(|e| {
            anyhow::anyhow!(
                "{}: forward kinematics of the configuration at t = {} s: {e}",
                rec.dir.join("replay.csv").display(),
                rec.t[r]
            )
        })?;
        for (b, body) in geometry.bodies.iter().enumerate() {
            let pose = Pose::of(&data.oMi[body.joint]);
            let mut q = pose.quaternion;
            // Keep the quaternion on the hemisphere of the previous frame, so interpolation
            // takes the short way.
            let dot: f64 = (0..4).map(|k| q[k] * last_q[b][k]).sum();
            if dot < 0.0 {
                q = q.map(|x| -x);
            }
            last_q[b] = q;
            let track = &mut bodies[b];
            track
                .p
                .extend(pose.position.iter().map(|&x| round(x, p::POSITION)));
            track.q.extend(q.iter().map(|&x| round(x, p::QUATERNION)));
        }
    }
    let flat3 = |v: &[[f64; 3]], step: f64| -> Vec<Option<f64>> {
        rows.iter()
            .flat_map(|&r| v[r].iter().map(move |&x| round(x, step)))
            .collect()
    };
    let mut feet = Vec::with_capacity(geometry.pads.len());
    for pad in &geometry.pads {
        let f = rec
            .feet
            .iter()
            .find(|f| f.name == pad.foot)
            .ok_or_else(|| {
                anyhow::anyhow!(
                    "{}: no columns of the robot's foot {}",
                    rec.dir.join("replay.csv").display(),
                    pad.foot
                )
            })?;
        let step = |v: &[f64], s: f64| StepTrack::of(&rec.t, v.iter().map(|&x| round(x, s)));
        feet.push(FootDoc {
            foot: f.name.clone(),
            state: StepTrack::of(&rec.t, f.state.iter().map(|s| s.name())),
            force: flat3(&f.force, p::FORCE),
            slip: rows
                .iter()
                .map(|&r| round(f.slip_speed[r], p::SPEED))
                .collect(),
            mu_believed: step(&f.mu_believed, p::MU),
            mu_true: step(&f.mu_true, p::MU),
            f_m_believed: step(&f.f_m_believed, p::ADHESION),
            f_m_true: step(&f.f_m_true, p::ADHESION),
        });
    }
    let phase_track = StepTrack::of(
        &rec.t,
        rec.phase.iter().cloned().zip(rec.moving.iter().cloned()),
    );
    let t_end = round(*rec.t.last().unwrap_or(&0.0), p::TIME).unwrap_or(0.0);
    let phases = (0..phase_track.t.len())
        .map(|i| PhaseDoc {
            t0: phase_track.t[i],
            t1: phase_track.t.get(i + 1).copied().unwrap_or(t_end),
            phase: phase_track.v[i].0.clone(),
            foot: phase_track.v[i].1.clone(),
        })
        .collect();
    Ok(RunDoc {
        controller: rec.controller.clone(),
        dir: rec
            .dir
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default(),
        summary: rec.summary.clone(),
        rows: rec.t.len(),
        t: rows
            .iter()
            .map(|&r| round(rec.t[r], p::TIME).unwrap_or(rec.t[r]))
            .collect(),
        bodies,
        com_ref: flat3(&rec.com_ref, p::POSITION),
        com: flat3(&rec.com, p::POSITION),
        feet,
        phases,
        events: rec.events.clone(),
    })
}

/// The poor foot: the smallest true `mu` at the first row of the first run (ties: the first
/// foot).
#[must_use]
pub fn poor_foot(records: &[RunRecord]) -> String {
    records
        .first()
        .and_then(|r| {
            r.feet
                .iter()
                .filter(|f| f.mu_true.first().is_some_and(|m| m.is_finite()))
                .min_by(|a, b| a.mu_true[0].total_cmp(&b.mu_true[0]))
        })
        .map(|f| f.name.clone())
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_rows_take_every_kth_row_and_the_last() {
        // 250 Hz rows, 60 fps: every 4th row (62.5 fps).
        let t: Vec<f64> = (0..11).map(|i| f64::from(i) * 0.004).collect();
        assert_eq!(display_rows(&t, 60.0), [0, 4, 8, 10]);
        assert_eq!(display_rows(&t, 1000.0), (0..11).collect::<Vec<_>>());
        assert_eq!(display_rows(&t[..1], 60.0), [0]);
        assert!(display_rows(&[], 60.0).is_empty());
    }

    #[test]
    fn step_tracks_keep_change_points_only() {
        let t = [0.0, 0.1, 0.2, 0.3, 0.4];
        let s = StepTrack::of(&t, ["a", "a", "b", "b", "a"]);
        assert_eq!(s.t, [0.0, 0.2, 0.4]);
        assert_eq!(s.v, ["a", "b", "a"]);
    }

    #[test]
    fn rounding_is_to_the_step_and_nan_is_null() {
        assert_eq!(round(0.123_456, 1e-4), Some(0.1235));
        assert_eq!(round(-2.0, 1e-2), Some(-2.0));
        assert_eq!(round(f64::NAN, 1e-2), None);
        assert_eq!(round(f64::INFINITY, 1e-2), None);
    }
}
