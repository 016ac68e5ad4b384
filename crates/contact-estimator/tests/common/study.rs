//! The synthetic slip study of issue 5, shared by `tests/synthetic_study.rs` and
//! `examples/synthetic_study.rs` (included with `#[path]`).
//!
//! Setup: 1 kHz samples, normal force `f_z(t) = 10 + 10 sin(2 pi 10 t)` N (noise-free),
//! tangential force `f_t = mu (f_z + f_m) + N(0, 0.5^2)` N with truth `mu = 0.3`, `f_m = 20` N;
//! prior `mu = 0.5`, `f_m = 50` N; window 15; the Kalman update runs every sample once the
//! window is full (the default rule), least squares over the same window. Errors are relative,
//! of the physical (clamped) `(mu, f_m)` of each estimator, at the given sample counts.

#![allow(dead_code)]

use contact_estimator::{
    ContactParameters, ForceSample, ForceWindow, KalmanEstimator, KalmanSettings, ParameterBounds,
    least_squares,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// Sample counts at which errors are reported.
pub const CHECKPOINTS: [usize; 3] = [30, 100, 300];
/// Truth.
pub const TRUTH: ContactParameters = ContactParameters { mu: 0.3, f_m: 20.0 };
/// Prior.
pub const PRIOR: ContactParameters = ContactParameters { mu: 0.5, f_m: 50.0 };

/// Relative errors `(mu, f_m)` of one estimator at one checkpoint, over all seeds.
#[derive(Debug, Clone, Default)]
pub struct Errors {
    pub mu: Vec<f64>,
    pub f_m: Vec<f64>,
}

/// Per checkpoint: (Kalman errors, least-squares errors).
pub type Report = Vec<(usize, Errors, Errors)>;

fn rel(est: ContactParameters) -> (f64, f64) {
    (
        (est.mu - TRUTH.mu).abs() / TRUTH.mu,
        (est.f_m - TRUTH.f_m).abs() / TRUTH.f_m,
    )
}

/// Runs the study for `seeds` seeds (0..seeds) with the given Kalman settings.
pub fn run(seeds: u64, kalman: KalmanSettings) -> Report {
    run_with(seeds, kalman, 0.0)
}

/// As [`run`], with Gaussian noise of std `f_z_noise` (N) on the measured normal force as well
/// (the truth uses the noise-free force; no extra draw when `f_z_noise == 0`).
pub fn run_with(seeds: u64, kalman: KalmanSettings, f_z_noise: f64) -> Report {
    let bounds = ParameterBounds::default();
    let min_std = 0.1;
    let window_len = 15;
    let n_max = *CHECKPOINTS.last().unwrap();
    let mut report: Report = CHECKPOINTS
        .iter()
        .map(|&c| (c, Errors::default(), Errors::default()))
        .collect();
    let noise = Normal::new(0.0, 0.5).unwrap();
    for seed in 0..seeds {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut window = ForceWindow::try_new(window_len).unwrap();
        let mut kf = KalmanEstimator::try_new(kalman, PRIOR).unwrap();
        for k in 0..n_max {
            let t = k as f64 * 1e-3;
            let f_z = 10.0 + 10.0 * (2.0 * std::f64::consts::PI * 10.0 * t).sin();
            let f_t = TRUTH.mu * (f_z + TRUTH.f_m) + noise.sample(&mut rng);
            let f_z_meas = if f_z_noise > 0.0 {
                f_z + f_z_noise * noise.sample(&mut rng) / 0.5
            } else {
                f_z
            };
            window.push(ForceSample { f_t, f_z: f_z_meas }).unwrap();
            if window.is_full() {
                let _ = kf.update(&window.stats(), min_std, &bounds);
            }
            let samples = k + 1;
            if let Some(entry) = report.iter_mut().find(|e| e.0 == samples) {
                let (kmu, kfm) = rel(kf.parameters(&bounds));
                entry.1.mu.push(kmu);
                entry.1.f_m.push(kfm);
                // A degenerate window would keep the prior: count its error.
                let ls = least_squares(window.samples_unordered(), min_std, &bounds)
                    .map(|e| e.parameters)
                    .unwrap_or(PRIOR);
                let (lmu, lfm) = rel(ls);
                entry.2.mu.push(lmu);
                entry.2.f_m.push(lfm);
            }
        }
    }
    report
}

/// The `q`-quantile (0..=1) of `v` by linear interpolation between order statistics.
pub fn quantile(v: &[f64], q: f64) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let pos = q * (s.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    s[lo] + (s[hi] - s[lo]) * (pos - lo as f64)
}

/// Markdown table of medians and 90th percentiles (percent).
pub fn table(report: &Report) -> String {
    let mut out = String::from(
        "| samples | KF mu median | KF mu p90 | KF f_m median | KF f_m p90 | LS mu median | LS mu p90 | LS f_m median | LS f_m p90 |\n\
         | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n",
    );
    for (n, kf, ls) in report {
        let cells: Vec<String> = [&kf.mu, &kf.f_m, &ls.mu, &ls.f_m]
            .iter()
            .flat_map(|v| [quantile(v, 0.5), quantile(v, 0.9)])
            .map(|x| format!("{:.1} %", 100.0 * x))
            .collect();
        out.push_str(&format!("| {n} | {} |\n", cells.join(" | ")));
    }
    out
}
