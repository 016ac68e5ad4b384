//! Least squares over a window (eqs. 18-19): exact recovery on noise-free data, agreement
//! with eq. 19 as printed (rows swapped), optimality for eq. 18's nonlinear form, degenerate
//! windows.

use contact_estimator::{
    ContactParameters, EstimatorError, ForceSample, ForceWindow, ParameterBounds, least_squares,
};
use nalgebra::{Matrix2, Vector2};
use proptest::prelude::*;

fn sinus_window(mu: f64, f_m: f64, n: usize) -> Vec<ForceSample> {
    (0..n)
        .map(|k| {
            let f_z = 10.0 + 10.0 * (0.0628 * k as f64).sin();
            ForceSample {
                f_t: mu * (f_z + f_m),
                f_z,
            }
        })
        .collect()
}

#[test]
fn eq19_as_printed_has_the_same_solution() {
    // The paper's eq. 19: [sum f_z, T; sum f_z^2, sum f_z] [mu; X] = [sum f_t; sum f_t f_z],
    // whose second unknown X is mu f_m (not f_m).
    let samples: Vec<ForceSample> = (0..15)
        .map(|k| {
            let f_z = 3.0 + 0.7 * k as f64;
            ForceSample {
                f_t: 0.4 * (f_z + 12.0) + if k % 2 == 0 { 0.3 } else { -0.2 },
                f_z,
            }
        })
        .collect();
    let (mut sz, mut szz, mut st, mut szt) = (0.0, 0.0, 0.0, 0.0);
    for s in &samples {
        sz += s.f_z;
        szz += s.f_z * s.f_z;
        st += s.f_t;
        szt += s.f_z * s.f_t;
    }
    let a = Matrix2::new(sz, samples.len() as f64, szz, sz);
    let x = a.lu().solve(&Vector2::new(st, szt)).unwrap();
    let est = least_squares(&samples, 0.1, &ParameterBounds::default()).unwrap();
    assert!(
        (est.theta.mu() - x[0]).abs() < 1e-10,
        "{} vs {}",
        est.theta.mu(),
        x[0]
    );
    assert!(
        (est.theta.mu_f_m() - x[1]).abs() < 1e-9,
        "{} vs {}",
        est.theta.mu_f_m(),
        x[1]
    );
    assert!(!est.clamped);
    assert_eq!(est.samples, 15);
}

#[test]
fn minimises_the_nonlinear_objective_of_eq18() {
    let samples: Vec<ForceSample> = (0..15)
        .map(|k| {
            let f_z = 10.0 + 8.0 * (0.3 * k as f64).sin();
            ForceSample {
                f_t: 0.3 * (f_z + 20.0) + 0.4 * (1.7 * k as f64).cos(),
                f_z,
            }
        })
        .collect();
    let obj = |mu: f64, f_m: f64| -> f64 {
        samples
            .iter()
            .map(|s| (s.f_t - mu * (s.f_z + f_m)).powi(2))
            .sum()
    };
    let est = least_squares(&samples, 0.1, &ParameterBounds::default()).unwrap();
    let (mu, f_m) = (est.parameters.mu, est.parameters.f_m);
    let best = obj(mu, f_m);
    assert!((best / samples.len() as f64 - est.rms_residual.powi(2)).abs() < 1e-10);
    for (dm, df) in [
        (1e-3, 0.0),
        (-1e-3, 0.0),
        (0.0, 0.1),
        (0.0, -0.1),
        (1e-3, -0.1),
        (-1e-3, 0.1),
    ] {
        assert!(obj(mu + dm, f_m + df) > best, "perturbation ({dm}, {df})");
    }
}

#[test]
fn order_of_samples_does_not_matter_and_window_wraps() {
    let all = sinus_window(0.45, 33.0, 40);
    let mut w = ForceWindow::try_new(15).unwrap();
    for s in &all {
        w.push(*s).unwrap();
    }
    let chrono: Vec<ForceSample> = w.iter().copied().collect();
    assert_eq!(chrono, all[25..].to_vec());
    let a = least_squares(&chrono, 0.1, &ParameterBounds::default()).unwrap();
    let b = least_squares(w.samples_unordered(), 0.1, &ParameterBounds::default()).unwrap();
    assert!((a.theta.0 - b.theta.0).norm() < 1e-12);
}

#[test]
fn degenerate_windows_are_typed_errors() {
    let b = ParameterBounds::default();
    assert_eq!(
        least_squares(&[ForceSample { f_t: 1.0, f_z: 2.0 }], 0.1, &b),
        Err(EstimatorError::TooFewSamples { got: 1, needed: 2 })
    );
    assert!(matches!(
        least_squares(&[], 0.1, &b),
        Err(EstimatorError::TooFewSamples { got: 0, .. })
    ));
    let constant: Vec<ForceSample> = (0..15)
        .map(|k| ForceSample {
            f_t: k as f64,
            f_z: 12.0,
        })
        .collect();
    assert!(matches!(
        least_squares(&constant, 0.1, &b),
        Err(EstimatorError::ConstantNormalForce { std, min }) if std == 0.0 && min == 0.1
    ));
    // Exactly constant normal force is singular even with a zero threshold.
    assert!(matches!(
        least_squares(&constant, 0.0, &b),
        Err(EstimatorError::ConstantNormalForce { .. })
    ));
    let mut bad = sinus_window(0.3, 20.0, 15);
    bad[4].f_z = f64::NAN;
    assert!(matches!(
        least_squares(&bad, 0.1, &b),
        Err(EstimatorError::NonFinite { index: 4, .. })
    ));
    bad[4].f_z = 1.0;
    bad[7].f_t = f64::INFINITY;
    assert!(matches!(
        least_squares(&bad, 0.1, &b),
        Err(EstimatorError::NonFinite { index: 7, .. })
    ));
    let mut w = ForceWindow::try_new(5).unwrap();
    assert!(
        w.push(ForceSample {
            f_t: f64::NAN,
            f_z: 0.0
        })
        .is_err()
    );
    assert!(w.is_empty());
    assert!(ForceWindow::try_new(1).is_err());
}

#[test]
fn clamps_a_non_physical_fit() {
    // f_t decreasing with f_z: negative slope, clamped to mu_min, flagged.
    let samples: Vec<ForceSample> = (0..15)
        .map(|k| ForceSample {
            f_t: 20.0 - k as f64,
            f_z: k as f64,
        })
        .collect();
    let b = ParameterBounds::default();
    let est = least_squares(&samples, 0.1, &b).unwrap();
    assert!(est.theta.mu() < 0.0);
    assert!(est.clamped);
    assert!(
        est.parameters.mu >= b.mu_min
            && est.parameters.f_m >= 0.0
            && est.parameters.f_m <= b.f_m_max
    );
}

proptest! {
    /// Noise-free data of any physical theta is recovered exactly when the normal force varies.
    #[test]
    fn noise_free_data_is_recovered_exactly(
        mu in 0.01..2.0f64,
        f_m in 0.0..500.0f64,
        f_z in prop::collection::vec(-50.0..200.0f64, 2..40),
    ) {
        let n = f_z.len() as f64;
        let mean = f_z.iter().sum::<f64>() / n;
        let std = (f_z.iter().map(|z| (z - mean).powi(2)).sum::<f64>() / n).sqrt();
        prop_assume!(std > 0.5);
        let samples: Vec<ForceSample> = f_z.iter().map(|&z| ForceSample { f_t: mu * (z + f_m), f_z: z }).collect();
        let est = least_squares(&samples, 0.1, &ParameterBounds::default()).unwrap();
        let truth = ContactParameters { mu, f_m }.to_theta();
        let scale = 1.0 + f_z.iter().fold(0.0f64, |m, z| m.max(z.abs())) / std;
        prop_assert!((est.theta.mu() - mu).abs() <= 1e-12 * scale * (1.0 + mu * f_m), "{} vs {mu}", est.theta.mu());
        prop_assert!((est.theta.mu_f_m() - truth.mu_f_m()).abs() <= 1e-10 * scale * (1.0 + truth.mu_f_m()));
        prop_assert!((est.parameters.f_m - f_m).abs() <= 1e-8 * scale * (1.0 + f_m) / mu);
        prop_assert!(est.rms_residual <= 1e-10 * (1.0 + truth.mu_f_m()) * scale);
    }

    /// Arbitrary finite input: an error or a finite, physical estimate; never NaN.
    #[test]
    fn never_nan(samples in prop::collection::vec((-1e6..1e6f64, -1e6..1e6f64), 0..30), min_std in 0.0..10.0f64) {
        let s: Vec<ForceSample> = samples.iter().map(|&(t, z)| ForceSample { f_t: t.abs(), f_z: z }).collect();
        let b = ParameterBounds::default();
        if let Ok(est) = least_squares(&s, min_std, &b) {
            prop_assert!(est.theta.0.iter().all(|x| x.is_finite()));
            prop_assert!(est.parameters.mu >= b.mu_min && est.parameters.mu <= b.mu_max);
            prop_assert!(est.parameters.f_m >= 0.0 && est.parameters.f_m <= b.f_m_max);
            prop_assert!(est.rms_residual.is_finite());
        }
    }
}
