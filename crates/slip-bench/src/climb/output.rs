//! What a run writes into its directory (documented in `docs/climbing.md`, "Run directory"):
//! tidy CSV time series with units in the headers, the replay data, the events, the JSON
//! summary. Written deterministically: the same seed gives byte-identical files (numbers are
//! printed in Rust's shortest round-trip form; nothing depends on the wall clock).

use std::path::Path;

use anyhow::Context;
use serde::Serialize;
use serde_json::{Map, Value, json};

use super::run::RunResult;

/// Decimation of `replay.csv`: one row every this many ticks (4 ms at 1 kHz).
pub const REPLAY_EVERY: usize = 4;

fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        String::new()
    }
}

fn opt(x: Option<f64>) -> String {
    x.map_or_else(String::new, num)
}

/// `wbc_status` of `timeseries.csv`: `solved`, `not-held` (the QP's solution lets a stance pad
/// accelerate; torques applied), `fallback`, empty with the PD hold.
fn status_name(s: Option<wbc_qp::TickStatus>) -> &'static str {
    match s {
        None => "",
        Some(wbc_qp::TickStatus::Solved) => "solved",
        Some(wbc_qp::TickStatus::ContactsNotHeld { .. }) => "not-held",
        Some(wbc_qp::TickStatus::Fallback(_)) => "fallback",
    }
}

fn writer(path: &Path) -> anyhow::Result<csv::Writer<std::fs::File>> {
    csv::Writer::from_path(path).with_context(|| format!("writing {}", path.display()))
}

/// Writes `timeseries.csv`, `feet.csv`, `replay.csv` and `events.csv` into `dir`.
///
/// # Errors
/// File system errors.
pub fn write_csv(dir: &Path, r: &RunResult) -> anyhow::Result<()> {
    let phase = |p: Option<climb_control::StepPhase>| p.map_or("hold", |p| p.name());
    let moving = |m: Option<usize>| m.map_or(String::new(), |k| r.feet[k].clone());
    // Base and CoM, planned and achieved.
    let mut w = writer(&dir.join("timeseries.csv"))?;
    w.write_record([
        "t_s",
        "step",
        "phase",
        "moving_foot",
        "com_ref_x_m",
        "com_ref_y_m",
        "com_ref_z_m",
        "com_x_m",
        "com_y_m",
        "com_z_m",
        "com_goal_x_m",
        "com_goal_y_m",
        "com_goal_z_m",
        "base_x_m",
        "base_y_m",
        "base_z_m",
        "base_goal_x_m",
        "base_goal_y_m",
        "base_goal_z_m",
        "replanned",
        "wbc_status",
        "sim_solver_sweeps",
    ])?;
    for t in &r.ticks {
        let mut row = vec![
            num(t.t),
            t.step.map_or(String::new(), |s| s.to_string()),
            phase(t.phase).to_string(),
            moving(t.moving),
        ];
        for v in [t.com_ref, t.com, t.com_goal, t.base, t.base_goal] {
            row.extend(v.iter().map(|&x| num(x)));
        }
        row.push(u8::from(t.replanned).to_string());
        row.push(status_name(t.body_status).into());
        row.push(t.solver_sweeps.to_string());
        w.write_record(&row)?;
    }
    w.flush()?;
    // Per foot, one row per tick and foot (tidy).
    let mut w = writer(&dir.join("feet.csv"))?;
    w.write_record([
        "t_s",
        "foot",
        "phase",
        "stance",
        "magnet_on",
        "in_contact",
        "active_points",
        "gap_m",
        "slip_speed_true_mps",
        "sliding_speed_true_mps",
        "speed_filtered_mps",
        "spin_radps",
        "alpha_s",
        "slipping",
        "f_x_N",
        "f_y_N",
        "f_z_N",
        "f_t_N",
        "tau_x_Nm",
        "tau_y_Nm",
        "tau_z_Nm",
        "friction_limit_true_N",
        "friction_limit_believed_N",
        "mu_true",
        "f_m_true_N",
        "mu_believed",
        "f_m_believed_N",
        "mu_kalman",
        "f_m_kalman_N",
        "mu_ls",
        "f_m_ls_N",
        "mu_steady",
        "w_tangential",
        "w_normal",
        "qp_f_x_N",
        "qp_f_y_N",
        "qp_f_z_N",
        "qp_tau_x_Nm",
        "qp_tau_y_Nm",
        "qp_tau_z_Nm",
    ])?;
    for t in &r.ticks {
        for (k, f) in t.feet.iter().enumerate() {
            let tc = r.true_at(k, t.t);
            let [fx, fy, fz] = f.f_C;
            let ft = fx.hypot(fy);
            w.write_record([
                num(t.t),
                r.feet[k].clone(),
                phase(t.phase).to_string(),
                u8::from(f.stance).to_string(),
                u8::from(f.magnet_on).to_string(),
                u8::from(f.in_contact).to_string(),
                f.active_points.to_string(),
                num(f.gap),
                num(f.slip_speed),
                num(f.sliding_speed),
                num(f.speed_estimate),
                num(f.spin),
                num(f.alpha_s),
                u8::from(f.slipping).to_string(),
                num(fx),
                num(fy),
                num(fz),
                num(ft),
                num(f.tau_F[0]),
                num(f.tau_F[1]),
                num(f.tau_F[2]),
                num(tc.mu * (fz + tc.f_m)),
                num(f.believed.mu * (fz + f.believed.f_m)),
                num(tc.mu),
                num(tc.f_m),
                num(f.believed.mu),
                num(f.believed.f_m),
                num(f.kalman.mu),
                num(f.kalman.f_m),
                opt(f.least_squares.map(|p| p.mu)),
                opt(f.least_squares.map(|p| p.f_m)),
                opt(f.mu_only),
                opt(f.weights.map(|w| w.0)),
                opt(f.weights.map(|w| w.1)),
                opt(f.planned_reaction.map(|r| r[0])),
                opt(f.planned_reaction.map(|r| r[1])),
                opt(f.planned_reaction.map(|r| r[2])),
                opt(f.planned_reaction.map(|r| r[3])),
                opt(f.planned_reaction.map(|r| r[4])),
                opt(f.planned_reaction.map(|r| r[5])),
            ])?;
        }
    }
    w.flush()?;
    // The replay of issue 14: full q, per-foot state, force, believed and true mu; CoM.
    let mut w = writer(&dir.join("replay.csv"))?;
    let mut header: Vec<String> = ["t_s", "phase", "moving_foot"].map(String::from).to_vec();
    for n in [
        "base_x_m", "base_y_m", "base_z_m", "base_qx", "base_qy", "base_qz", "base_qw",
    ] {
        header.push(n.into());
    }
    header.extend(r.joints.iter().map(|j| format!("{j}_rad")));
    for c in ["com_ref", "com"] {
        for a in ["x", "y", "z"] {
            header.push(format!("{c}_{a}_m"));
        }
    }
    for foot in &r.feet {
        for c in [
            "state",
            "f_x_N",
            "f_y_N",
            "f_z_N",
            "mu_believed",
            "mu_true",
            "f_m_believed_N",
            "f_m_true_N",
            "slip_speed_mps",
        ] {
            header.push(format!("{foot}_{c}"));
        }
    }
    w.write_record(&header)?;
    for t in r.ticks.iter().step_by(REPLAY_EVERY) {
        let mut row = vec![num(t.t), phase(t.phase).to_string(), moving(t.moving)];
        row.extend(t.q.iter().map(|&x| num(x)));
        row.extend(t.com_ref.iter().chain(&t.com).map(|&x| num(x)));
        for (k, f) in t.feet.iter().enumerate() {
            let state = if !f.stance {
                "swing"
            } else if f.gap.is_nan() || f.gap > 0.01 {
                "lost"
            } else if f.slip_speed > super::run::SLIP_THRESHOLD {
                "slipping"
            } else {
                "stance"
            };
            let tc = r.true_at(k, t.t);
            row.push(state.into());
            row.extend(f.f_C.iter().map(|&x| num(x)));
            row.push(num(f.believed.mu));
            row.push(num(tc.mu));
            row.push(num(f.believed.f_m));
            row.push(num(tc.f_m));
            row.push(num(f.slip_speed));
        }
        w.write_record(&row)?;
    }
    w.flush()?;
    let mut w = writer(&dir.join("events.csv"))?;
    w.write_record(["t_s", "event", "foot", "detail"])?;
    for e in &r.events {
        w.write_record([
            num(e.t),
            e.kind.to_string(),
            e.foot.clone().unwrap_or_default(),
            e.detail.clone(),
        ])?;
    }
    w.flush()?;
    Ok(())
}

/// One `--json` object (issue 12's fields exactly).
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Controller mode name.
    pub controller: String,
    /// Structure label.
    pub structure: String,
    /// Seed.
    pub seed: u64,
    /// Steps planned.
    pub steps_planned: usize,
    /// Steps completed.
    pub steps_completed: usize,
    /// Contact losses.
    pub contact_loss: Vec<Value>,
    /// Fell.
    pub fell: bool,
    /// Per foot.
    pub feet: Map<String, Value>,
    /// Simulated time, s.
    pub sim_time_s: f64,
    /// Wall time, s.
    pub wall_time_s: f64,
    /// `sim_time_s / wall_time_s`.
    pub realtime_factor: f64,
}

/// The summary of a run.
pub fn summary(r: &RunResult, structure: &str, seed: u64) -> Summary {
    let last = r.ticks.last();
    let mut feet = Map::new();
    for (k, name) in r.feet.iter().enumerate() {
        let s = r.stats[k];
        let est = last.and_then(|t| {
            let f = &t.feet[k];
            f.ever_estimated.then_some(f.kalman)
        });
        // What the controller believed at the end: the assumed values unless an estimate was
        // accepted (the Kalman-like state above may sit anywhere in its box without ever
        // passing the acceptance gate).
        let believed = last.map(|t| t.feet[k].believed);
        feet.insert(
            name.clone(),
            json!({
                "max_slip_speed_mps": s.max_slip_speed,
                "max_filtered_slip_speed_mps": s.max_filtered_slip_speed,
                "slip_distance_m": s.slip_distance,
                "slip_time_s": s.slip_time,
                "max_sliding_speed_mps": s.max_sliding_speed,
                "sliding_distance_m": s.sliding_distance,
                "true_mu": r.true_contact[k].mu,
                "true_fm_n": r.true_contact[k].f_m,
                "final_mu_estimate": est.map(|p| p.mu),
                "final_fm_estimate_n": est.map(|p| p.f_m),
                "final_mu_believed": believed.map(|p| p.mu),
                "final_fm_believed_n": believed.map(|p| p.f_m),
            }),
        );
    }
    Summary {
        controller: r.mode.name().into(),
        structure: structure.into(),
        seed,
        steps_planned: r.steps_planned,
        steps_completed: r.steps_completed,
        contact_loss: r
            .contact_loss
            .iter()
            .map(|(f, t)| json!({"foot": f, "time_s": t}))
            .collect(),
        fell: r.fell,
        feet,
        sim_time_s: r.sim_time,
        wall_time_s: r.wall_time,
        realtime_factor: if r.wall_time > 0.0 {
            r.sim_time / r.wall_time
        } else {
            0.0
        },
    }
}
