//! One episode of a sweep through the climbing runner of `slip-bench climb`
//! ([`crate::climb::run::run`], no files written), as one CSV row.
//!
//! The row holds every input (the episode's place in the sweep, its controller and seed, every
//! foot's true and assumed parameters) and every field of the `climb --json` summary except
//! the two that depend on the machine, `wall_time_s` and `realtime_factor`: those go to the
//! timing file beside the CSV, so the CSV is the same on every machine and for every job count.
//!
//! Numbers are printed in a fixed format: inputs with [`super::spec::INPUT_DECIMALS`] decimals
//! (they are rounded to it, so the printed value is the one that ran), measured values with 9.

use climb_control::ControllerMode;
use indicatif::ProgressBar;
use serde_json::Value;

use super::spec::{Episode, INPUT_DECIMALS, SweepInputs};
use crate::climb::output::{Summary, summary};
use crate::climb::run::{RunConfig, run};
use crate::climb::scenario::Scenario;

/// Per-foot summary fields of `climb --json` besides the true parameters (which are inputs),
/// as `(json key, CSV column suffix)`.
pub const FOOT_FIELDS: [&str; 10] = [
    "max_slip_speed_mps",
    "max_filtered_slip_speed_mps",
    "slip_distance_m",
    "slip_time_s",
    "max_sliding_speed_mps",
    "sliding_distance_m",
    "final_mu_estimate",
    "final_fm_estimate_n",
    "final_mu_believed",
    "final_fm_believed_n",
];

/// An input value in the fixed format (6 decimals).
#[must_use]
pub fn input(x: f64) -> String {
    format!("{x:.*}", INPUT_DECIMALS)
}

/// A measured value in the fixed format (9 decimals); empty when not finite.
#[must_use]
pub fn measured(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.9}")
    } else {
        String::new()
    }
}

/// The CSV columns for a robot with these feet (spec order).
#[must_use]
pub fn columns(feet: &[String]) -> Vec<String> {
    let mut c: Vec<String> = [
        "episode",
        "cell",
        "i_mu",
        "i_fm",
        "repeat",
        "controller",
        "structure",
        "seed",
        "poor_foot",
        "poor_mu",
        "poor_fm_n",
    ]
    .map(String::from)
    .to_vec();
    for f in feet {
        for s in ["true_mu", "true_fm_n", "assumed_mu", "assumed_fm_n"] {
            c.push(format!("{f}_{s}"));
        }
    }
    for s in [
        "steps_planned",
        "steps_completed",
        "contact_loss",
        "contact_loss_count",
        "fell",
        "success",
    ] {
        c.push(s.into());
    }
    for f in feet {
        for s in FOOT_FIELDS {
            c.push(format!("{f}_{s}"));
        }
    }
    c.push("sim_time_s".into());
    c.push("error".into());
    c
}

/// The outcome of one episode.
#[derive(Debug, Clone)]
pub struct EpisodeResult {
    /// Episode index.
    pub index: usize,
    /// Controller.
    pub mode: ControllerMode,
    /// The CSV row ([`columns`]).
    pub row: Vec<String>,
    /// Whether the episode succeeded: every step completed, no contact loss, no fall, no error.
    pub success: bool,
    /// Simulated time, s.
    pub sim_time: f64,
    /// Wall time, s (machine-dependent: the timing file only).
    pub wall_time: f64,
    /// The runner's error, if the episode failed to run (a diverged simulation, a controller
    /// error): recorded in the row's `error` column, the episode counts as a failure.
    pub error: Option<String>,
}

fn foot_value(s: &Summary, foot: &str, key: &str) -> Option<f64> {
    s.feet
        .get(foot)
        .and_then(|v| v.get(key))
        .and_then(Value::as_f64)
}

/// Runs one episode of the sweep.
#[must_use]
pub fn run_episode(scenario: &Scenario, inputs: &SweepInputs, ep: &Episode) -> EpisodeResult {
    let cfg = RunConfig {
        mode: ep.mode,
        steps: inputs.steps,
        seed: ep.seed,
        true_contact: ep.true_contact.clone(),
        assumed_override: None,
        true_from: scenario.file.contact.true_from,
    };
    let outcome = run(scenario, &cfg, &ProgressBar::hidden())
        .map(|r| summary(&r, &inputs.structure, ep.seed));
    let poor = inputs
        .feet
        .iter()
        .position(|f| *f == inputs.poor_foot)
        .unwrap_or(0);
    let mut row = vec![
        ep.index.to_string(),
        ep.cell.to_string(),
        ep.i_mu.to_string(),
        ep.i_fm.to_string(),
        ep.repeat.to_string(),
        ep.mode.name().to_string(),
        inputs.structure.clone(),
        ep.seed.to_string(),
        inputs.poor_foot.clone(),
        input(ep.true_contact[poor].mu),
        input(ep.true_contact[poor].f_m),
    ];
    let contact = &scenario.file.contact;
    for (k, f) in inputs.feet.iter().enumerate() {
        let assumed = contact
            .assumed_feet
            .get(f)
            .copied()
            .unwrap_or(contact.assumed);
        row.push(input(ep.true_contact[k].mu));
        row.push(input(ep.true_contact[k].f_m));
        row.push(input(assumed.mu));
        row.push(input(assumed.f_m));
    }
    match outcome {
        Ok(s) => {
            let success =
                s.steps_completed == s.steps_planned && s.contact_loss.is_empty() && !s.fell;
            let losses: Vec<String> = s
                .contact_loss
                .iter()
                .map(|v| {
                    format!(
                        "{}@{}",
                        v.get("foot").and_then(Value::as_str).unwrap_or("?"),
                        measured(v.get("time_s").and_then(Value::as_f64).unwrap_or(f64::NAN))
                    )
                })
                .collect();
            row.push(s.steps_planned.to_string());
            row.push(s.steps_completed.to_string());
            row.push(losses.join(";"));
            row.push(s.contact_loss.len().to_string());
            row.push(u8::from(s.fell).to_string());
            row.push(u8::from(success).to_string());
            for f in &inputs.feet {
                for key in FOOT_FIELDS {
                    row.push(foot_value(&s, f, key).map_or_else(String::new, measured));
                }
            }
            row.push(measured(s.sim_time_s));
            row.push(String::new());
            EpisodeResult {
                index: ep.index,
                mode: ep.mode,
                row,
                success,
                sim_time: s.sim_time_s,
                wall_time: s.wall_time_s,
                error: None,
            }
        }
        Err(e) => {
            let msg = format!("{e:#}");
            row.push(inputs.steps.to_string());
            row.extend(std::iter::repeat_n(String::new(), 4));
            row.push("0".into());
            row.extend(std::iter::repeat_n(
                String::new(),
                inputs.feet.len() * FOOT_FIELDS.len() + 1,
            ));
            row.push(msg.clone());
            EpisodeResult {
                index: ep.index,
                mode: ep.mode,
                row,
                success: false,
                sim_time: 0.0,
                wall_time: 0.0,
                error: Some(msg),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_formats() {
        assert_eq!(input(0.15), "0.150000");
        assert_eq!(measured(0.1 + 0.2), "0.300000000");
        assert_eq!(measured(f64::NAN), "");
        let c = columns(&["AR".into(), "BL".into()]);
        assert_eq!(c.first().map(String::as_str), Some("episode"));
        assert!(c.contains(&"BL_final_fm_estimate_n".to_string()));
        let unique: std::collections::BTreeSet<&String> = c.iter().collect();
        assert_eq!(unique.len(), c.len(), "column names are unique");
    }
}
