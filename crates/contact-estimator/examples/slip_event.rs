//! A tour of `contact-estimator` through its public API and re-exports only: a synthetic slip
//! event at 1 kHz on two named feet. `AL` stands still all along; `AR` stands still for
//! 200 ms, then slides at 2 cm/s for 300 ms while its measured forces follow the slip law of
//! eqs. 16-17 with a true `mu = 0.3`, `f_m = 20 N` (normal force `f_z = 10 + 10 sin(2 pi 10 t)`
//! N, so that `(mu, f_m)` is observable), then sticks again. The estimator detects the slip,
//! reports the slippage rate `alpha_s` and estimates `(mu, f_m)` from the prior
//! `(0.5, 50 N)`.
//!
//! Run: `cargo run -p contact-estimator --example slip_event`. `tests/examples.rs` runs it and
//! checks what it prints.

use contact_estimator::nalgebra::Vector3;
use contact_estimator::{
    ContactEstimator, ContactMode, EstimationStatus, EstimatorSettings, FootInput, SlipEvent,
};
use std::io::Write;

/// The slip law's truth.
pub const MU: f64 = 0.3;
/// The slip law's truth, N.
pub const F_M: f64 = 20.0;
/// Tick at which `AR` starts sliding (1 ms ticks).
pub const SLIDE_START: usize = 200;
/// Tick at which `AR` stops sliding.
pub const SLIDE_END: usize = 500;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    run(&mut std::io::stdout().lock())
}

/// Runs the event for 700 ticks, printing `key: value` lines to `out`.
#[allow(non_snake_case)]
pub fn run(out: &mut dyn Write) -> Result<(), Box<dyn std::error::Error>> {
    let mut est = ContactEstimator::try_new(EstimatorSettings::default(), &["AL", "AR"])?;
    let (al, ar) = (est.foot_id("AL")?, est.foot_id("AR")?);
    let mut onset = None;
    let mut end = None;
    let mut max_alpha: f64 = 1.0;
    let mut al_slipped = false;
    let mut kalman_updates = 0;
    let (mut kf, mut ls) = (None, None);
    for k in 0..700 {
        let t = k as f64 * 1e-3;
        // AL: at rest, loaded.
        let still = FootInput {
            v_C: Vector3::zeros(),
            f_C: Vector3::new(0.5, 0.0, 15.0),
            mode: ContactMode::STANCE,
        };
        al_slipped |= est.update(al, &still)?.slip.slipping;
        // AR: sliding along x_C between SLIDE_START and SLIDE_END, forces on the slip law.
        let sliding = (SLIDE_START..SLIDE_END).contains(&k);
        let f_z = 10.0 + 10.0 * (std::f64::consts::TAU * 10.0 * t).sin();
        let f_t = if sliding { MU * (f_z + F_M) } else { 0.2 * f_z };
        let input = FootInput {
            v_C: Vector3::new(if sliding { 0.02 } else { 0.0 }, 0.0, 0.0),
            f_C: Vector3::new(f_t, 0.0, f_z),
            mode: ContactMode::STANCE,
        };
        let o = est.update(ar, &input)?;
        max_alpha = max_alpha.max(o.slip.alpha_s);
        match o.slip.event {
            SlipEvent::Onset if onset.is_none() => onset = Some(k),
            SlipEvent::Ended(_) if end.is_none() => end = Some(k),
            _ => {}
        }
        if matches!(o.estimation, EstimationStatus::Kalman(_)) {
            kalman_updates += 1;
        }
        // The estimates at the last tick of the slide (afterwards the window holds samples
        // of a foot that sticks again, until the detector sees the stop).
        if k + 1 == SLIDE_END {
            kf = Some(o.estimate);
            ls = o.least_squares.and_then(Result::ok).map(|e| e.parameters);
        }
    }
    let fmt = |k: Option<usize>| k.map_or("none".to_owned(), |k| k.to_string());
    writeln!(out, "slide: ticks {SLIDE_START} to {SLIDE_END}")?;
    writeln!(out, "AR slip onset tick: {}", fmt(onset))?;
    writeln!(out, "AR slip end tick: {}", fmt(end))?;
    writeln!(out, "AR max alpha_s: {max_alpha:.3}")?;
    writeln!(out, "AR kalman updates: {kalman_updates}")?;
    if let Some(kf) = kf {
        writeln!(
            out,
            "AR kalman estimate: mu {:.5} f_m {:.4} N",
            kf.mu, kf.f_m
        )?;
    }
    if let Some(ls) = ls {
        writeln!(
            out,
            "AR least-squares estimate: mu {:.5} f_m {:.4} N",
            ls.mu, ls.f_m
        )?;
    }
    writeln!(out, "truth: mu {MU} f_m {F_M} N")?;
    writeln!(
        out,
        "AR assumed after the event: mu {:.5} f_m {:.4} N",
        est.foot(ar)?.assumed().mu,
        est.foot(ar)?.assumed().f_m
    )?;
    writeln!(out, "AL slipped: {al_slipped}")?;
    Ok(())
}
