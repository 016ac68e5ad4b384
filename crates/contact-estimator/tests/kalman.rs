//! Kalman-like estimator (eqs. 20-21): cross-check of the O(1) information form against a
//! literal T x T implementation of eq. 21, covariance stays symmetric positive definite,
//! non-observability with a constant normal force, clamping, never NaN.

use contact_estimator::{
    ContactParameters, EstimatorError, ForceSample, ForceWindow, KalmanEstimator, KalmanSettings,
    KalmanStatus, ParameterBounds, WindowStats,
};
use nalgebra::{DMatrix, DVector, Matrix2, Vector2};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Literal eq. 21 with `H_k = [f_z(t) 1]` per sample, `R = r I_T`, dense inverse.
struct Literal {
    theta: Vector2<f64>,
    p: Matrix2<f64>,
    q: Matrix2<f64>,
    r: f64,
}

impl Literal {
    fn update(&mut self, samples: &[ForceSample]) {
        let t = samples.len();
        let h = DMatrix::from_fn(t, 2, |i, j| if j == 0 { samples[i].f_z } else { 1.0 });
        let z = DVector::from_fn(t, |i, _| samples[i].f_t);
        let pm = DMatrix::from_column_slice(2, 2, (self.p + self.q).as_slice());
        let s = &h * &pm * h.transpose() + DMatrix::identity(t, t) * self.r;
        let k = &pm * h.transpose() * s.try_inverse().unwrap();
        let theta = DVector::from_column_slice(self.theta.as_slice());
        let theta_new = &theta + &k * (&z - &h * &theta);
        let p_new = (DMatrix::identity(2, 2) - &k * &h) * &pm;
        self.theta = Vector2::new(theta_new[0], theta_new[1]);
        self.p = Matrix2::from_column_slice(p_new.as_slice());
    }
}

fn wide_bounds() -> ParameterBounds {
    ParameterBounds {
        mu_min: 1e-9,
        mu_max: 1e9,
        f_m_max: 1e9,
    }
}

#[test]
fn information_form_equals_literal_eq21() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let settings = KalmanSettings::default();
    let prior = ContactParameters { mu: 0.5, f_m: 50.0 };
    let mut kf = KalmanEstimator::try_new(settings, prior).unwrap();
    let mut lit = Literal {
        theta: prior.to_theta().0,
        p: settings.p0,
        q: settings.q,
        r: settings.r,
    };
    let mut window = ForceWindow::try_new(15).unwrap();
    let bounds = wide_bounds();
    for k in 0..200 {
        let f_z = 10.0 + 10.0 * (0.0628 * k as f64).sin() + rng.random_range(-0.5..0.5);
        let f_t = 0.3 * (f_z + 20.0) + rng.random_range(-1.0..1.0);
        window.push(ForceSample { f_t, f_z }).unwrap();
        if window.len() < 3 {
            continue;
        }
        let chrono: Vec<ForceSample> = window.iter().copied().collect();
        assert_eq!(
            kf.update(&window.stats(), 0.0, &bounds),
            KalmanStatus::Updated { clamped: false }
        );
        lit.update(&chrono);
        let (a, b) = (kf.theta().0, lit.theta);
        assert!(
            (a - b).norm() <= 1e-9 * (1.0 + b.norm()),
            "k {k}: {a} vs {b}"
        );
        let (pa, pb) = (kf.covariance(), lit.p);
        assert!((pa - pb).norm() <= 1e-8 * pb.norm(), "k {k}: {pa} vs {pb}");
    }
}

#[test]
fn covariance_stays_symmetric_positive_definite() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    // Tiny Q and tiny R: the regime where the covariance form loses definiteness first.
    let settings = KalmanSettings {
        q: Matrix2::new(1e-12, 0.0, 0.0, 1e-12),
        r: 1e-6,
        p0: Matrix2::new(1.0, 0.0, 0.0, 1e4),
    };
    let mut kf =
        KalmanEstimator::try_new(settings, ContactParameters { mu: 0.5, f_m: 50.0 }).unwrap();
    let mut window = ForceWindow::try_new(15).unwrap();
    let bounds = ParameterBounds::default();
    for k in 0..20_000 {
        let f_z = 50.0 + 5.0 * (k as f64 * 0.1).sin() + rng.random_range(-0.1..0.1);
        window
            .push(ForceSample {
                f_t: 0.3 * (f_z + 20.0),
                f_z,
            })
            .unwrap();
        if window.is_full() {
            let st = kf.update(&window.stats(), 0.1, &bounds);
            assert!(matches!(st, KalmanStatus::Updated { .. }), "k {k}: {st:?}");
            let p = kf.covariance();
            assert_eq!(p[(0, 1)], p[(1, 0)]);
            assert!(p[(0, 0)] > 0.0 && p[(1, 1)] > 0.0);
            let eig = p.symmetric_eigenvalues();
            assert!(eig.min() > 0.0, "k {k}: {eig}");
        }
    }
    let est = kf.parameters(&bounds);
    assert!(
        (est.mu - 0.3).abs() < 1e-6 && (est.f_m - 20.0).abs() < 1e-4,
        "{est:?}"
    );
}

#[test]
fn constant_normal_force_is_flagged_and_prior_kept() {
    let prior = ContactParameters { mu: 0.5, f_m: 50.0 };
    let mut kf = KalmanEstimator::try_new(KalmanSettings::default(), prior).unwrap();
    let mut window = ForceWindow::try_new(15).unwrap();
    let bounds = ParameterBounds::default();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..5000 {
        // Constant normal force, noisy tangential force from a different (mu, f_m).
        let f_z = 15.0;
        window
            .push(ForceSample {
                f_t: 0.3 * (f_z + 20.0) + rng.random_range(-0.5..0.5),
                f_z,
            })
            .unwrap();
        if window.is_full() {
            let st = kf.update(&window.stats(), 0.1, &bounds);
            assert!(
                matches!(st, KalmanStatus::Unobservable { std_f_z } if std_f_z < 1e-12),
                "{st:?}"
            );
        }
    }
    // Physical, unchanged, no drift.
    assert_eq!(kf.parameters(&bounds), prior);
    assert_eq!(kf.covariance(), KalmanSettings::default().p0);
    assert_eq!(kf.updates(), 0);
    // A window whose normal force varies by less than the threshold is flagged too.
    let mut w = ForceWindow::try_new(15).unwrap();
    for i in 0..15 {
        w.push(ForceSample {
            f_t: 10.0,
            f_z: 15.0 + 1e-3 * i as f64,
        })
        .unwrap();
    }
    assert!(matches!(
        kf.update(&w.stats(), 0.1, &bounds),
        KalmanStatus::Unobservable { .. }
    ));
    // Once the normal force varies again the estimator converges.
    let mut window = ForceWindow::try_new(15).unwrap();
    for k in 0..400 {
        let f_z = 10.0 + 10.0 * (0.0628 * k as f64).sin();
        window
            .push(ForceSample {
                f_t: 0.3 * (f_z + 20.0),
                f_z,
            })
            .unwrap();
        if window.is_full() {
            let _ = kf.update(&window.stats(), 0.1, &bounds);
        }
    }
    let est = kf.parameters(&bounds);
    assert!(
        (est.mu - 0.3).abs() < 1e-3 && (est.f_m - 20.0).abs() < 0.1,
        "{est:?}"
    );
}

#[test]
fn estimates_are_clamped_to_physical_bounds() {
    let bounds = ParameterBounds::default();
    let mut kf = KalmanEstimator::try_new(
        KalmanSettings::default(),
        ContactParameters { mu: 0.5, f_m: 50.0 },
    )
    .unwrap();
    // Tangential force decreasing with normal force: the unconstrained slope is negative.
    let mut clamped_updates = 0;
    let mut window = ForceWindow::try_new(15).unwrap();
    for k in 0..300 {
        let f_z = 10.0 + 10.0 * (0.0628 * k as f64).sin();
        window
            .push(ForceSample {
                f_t: (30.0 - f_z).max(0.0),
                f_z,
            })
            .unwrap();
        if window.is_full() {
            if let KalmanStatus::Updated { clamped: true } =
                kf.update(&window.stats(), 0.1, &bounds)
            {
                clamped_updates += 1;
            }
            let th = kf.theta();
            assert!(th.mu() >= bounds.mu_min && th.mu() <= bounds.mu_max);
            assert!(th.mu_f_m() >= 0.0 && th.mu_f_m() <= th.mu() * bounds.f_m_max);
        }
    }
    assert!(clamped_updates > 0);
    let p = kf.parameters(&bounds);
    assert!(p.mu > 0.0 && p.f_m >= 0.0 && p.f_m <= bounds.f_m_max);
}

#[test]
fn parameter_covariance_matches_monte_carlo() {
    // Drive the estimator to a small covariance, then sample theta ~ N(theta_hat, P) and
    // compare the empirical covariance of (mu, f_m = theta_1 / theta_0) with J P J^T.
    let bounds = ParameterBounds::default();
    let mut kf = KalmanEstimator::try_new(
        KalmanSettings::default(),
        ContactParameters { mu: 0.5, f_m: 50.0 },
    )
    .unwrap();
    let mut window = ForceWindow::try_new(15).unwrap();
    for k in 0..100 {
        let f_z = 10.0 + 10.0 * (0.0628 * k as f64).sin();
        window
            .push(ForceSample {
                f_t: 0.3 * (f_z + 20.0),
                f_z,
            })
            .unwrap();
        if window.is_full() {
            let _ = kf.update(&window.stats(), 0.1, &bounds);
        }
    }
    let p = kf.covariance();
    let l = p.cholesky().unwrap().l();
    let th = kf.theta().0;
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let normal = rand_distr::StandardNormal;
    let n = 200_000;
    let mut samples = Vec::with_capacity(n);
    for _ in 0..n {
        let e = Vector2::new(
            rand_distr::Distribution::<f64>::sample(&normal, &mut rng),
            rand_distr::Distribution::<f64>::sample(&normal, &mut rng),
        );
        let t = th + l * e;
        samples.push(Vector2::new(t[0], t[1] / t[0]));
    }
    let mean = samples.iter().fold(Vector2::zeros(), |a, x| a + x) / n as f64;
    let emp = samples.iter().fold(Matrix2::zeros(), |a, x| {
        a + (x - mean) * (x - mean).transpose()
    }) / (n as f64 - 1.0);
    let lin = kf.parameter_covariance();
    for (i, j) in [(0, 0), (1, 1), (0, 1)] {
        let scale = (lin[(i, i)] * lin[(j, j)]).sqrt();
        assert!(
            (emp[(i, j)] - lin[(i, j)]).abs() < 0.03 * scale,
            "({i},{j}): {} vs {}",
            emp[(i, j)],
            lin[(i, j)]
        );
    }
}

#[test]
fn parameter_covariance_is_the_delta_method() {
    let kf = KalmanEstimator::try_new(
        KalmanSettings::default(),
        ContactParameters { mu: 0.4, f_m: 30.0 },
    )
    .unwrap();
    // Monte-Carlo check of the linearisation for a small covariance would be slow; check the
    // Jacobian identity instead: var(f_m) = (t1^2 P00 / t0^4 - 2 t1 P01 / t0^3 + P11 / t0^2).
    let (t0, t1): (f64, f64) = (0.4, 12.0);
    let p = KalmanSettings::default().p0;
    let c = kf.parameter_covariance();
    let var_fm = t1 * t1 * p[(0, 0)] / t0.powi(4) - 2.0 * t1 * p[(0, 1)] / t0.powi(3)
        + p[(1, 1)] / t0.powi(2);
    assert!((c[(1, 1)] - var_fm).abs() < 1e-9 * var_fm);
    assert!((c[(0, 0)] - p[(0, 0)]).abs() < 1e-15);
    assert!((c[(0, 1)] - (-t1 / (t0 * t0) * p[(0, 0)] + p[(0, 1)] / t0)).abs() < 1e-12);
}

#[test]
fn invalid_settings_are_typed_errors() {
    let prior = ContactParameters { mu: 0.5, f_m: 50.0 };
    let cases = [
        (
            KalmanSettings {
                r: 0.0,
                ..Default::default()
            },
            "kalman.r",
        ),
        (
            KalmanSettings {
                r: f64::NAN,
                ..Default::default()
            },
            "kalman.r",
        ),
        (
            KalmanSettings {
                q: Matrix2::new(1.0, 2.0, 2.0, 1.0),
                ..Default::default()
            },
            "kalman.q",
        ),
        (
            KalmanSettings {
                q: Matrix2::new(1.0, 0.1, 0.0, 1.0),
                ..Default::default()
            },
            "kalman.q",
        ),
        (
            KalmanSettings {
                p0: Matrix2::new(-1.0, 0.0, 0.0, 1.0),
                ..Default::default()
            },
            "kalman.p0",
        ),
        (
            KalmanSettings {
                p0: Matrix2::new(f64::INFINITY, 0.0, 0.0, 1.0),
                ..Default::default()
            },
            "kalman.p0",
        ),
    ];
    for (s, which) in cases {
        match KalmanEstimator::try_new(s, prior) {
            Err(EstimatorError::InvalidSetting { name, .. }) => assert_eq!(name, which),
            other => panic!("{which}: {other:?}"),
        }
    }
    assert!(matches!(
        KalmanEstimator::try_new(
            KalmanSettings::default(),
            ContactParameters { mu: 0.0, f_m: 1.0 }
        ),
        Err(EstimatorError::InvalidSetting { name: "mu", .. })
    ));
    assert_eq!(
        KalmanEstimator::try_new(KalmanSettings::default(), prior)
            .unwrap()
            .update(&WindowStats::default(), 0.1, &ParameterBounds::default()),
        KalmanStatus::NoData
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Arbitrary finite samples (within the estimator's admissible magnitude) and arbitrary
    /// valid noise settings never produce a NaN estimate or a non-SPD covariance.
    #[test]
    fn never_nan_on_arbitrary_finite_input(
        samples in prop::collection::vec((-1e5..1e5f64, -1e5..1e5f64), 2..60),
        window_len in 2usize..20,
        log_r in -12.0..6.0f64,
        log_q0 in -12.0..2.0f64,
        log_q1 in -12.0..6.0f64,
        min_std in 0.0..1.0f64,
    ) {
        let settings = KalmanSettings {
            q: Matrix2::new(10f64.powf(log_q0), 0.0, 0.0, 10f64.powf(log_q1)),
            r: 10f64.powf(log_r),
            ..Default::default()
        };
        let bounds = ParameterBounds::default();
        let mut kf = KalmanEstimator::try_new(settings, ContactParameters { mu: 0.5, f_m: 50.0 }).unwrap();
        let mut window = ForceWindow::try_new(window_len).unwrap();
        for (a, b) in samples {
            window.push(ForceSample { f_t: a.abs(), f_z: b }).unwrap();
            let _ = kf.update(&window.stats(), min_std, &bounds);
            let th = kf.theta();
            prop_assert!(th.0.iter().all(|x| x.is_finite()));
            let p = kf.parameters(&bounds);
            prop_assert!(p.mu > 0.0 && p.f_m >= 0.0 && p.mu.is_finite() && p.f_m.is_finite());
            let c = kf.covariance();
            prop_assert!(c.iter().all(|x| x.is_finite()));
            prop_assert!(c[(0, 0)] > 0.0 && c[(1, 1)] > 0.0 && c[(0, 1)] == c[(1, 0)]);
        }
    }

    /// Noise-free data of any physical theta with a varying normal force: the estimator
    /// converges to the truth from any prior.
    #[test]
    fn converges_on_noise_free_data(
        mu in 0.05..1.5f64,
        f_m in 0.0..200.0f64,
        mean in -5.0..50.0f64,
        amp in 2.0..20.0f64,
    ) {
        let bounds = ParameterBounds::default();
        let mut kf = KalmanEstimator::try_new(KalmanSettings::default(), ContactParameters { mu: 0.5, f_m: 50.0 }).unwrap();
        let mut window = ForceWindow::try_new(15).unwrap();
        for k in 0..3000 {
            let f_z = mean + amp * (0.0628 * k as f64).sin();
            window.push(ForceSample { f_t: mu * (f_z + f_m), f_z }).unwrap();
            if window.is_full() {
                let _ = kf.update(&window.stats(), 0.1, &bounds);
            }
        }
        let th = kf.theta();
        prop_assert!((th.mu() - mu).abs() < 1e-3 * (1.0 + mu), "{} vs {mu}", th.mu());
        prop_assert!((th.mu_f_m() - mu * f_m).abs() < 1e-2 * (1.0 + mu * f_m), "{} vs {}", th.mu_f_m(), mu * f_m);
    }
}

#[test]
fn one_update_from_a_flat_prior_is_least_squares() {
    // With P0 -> infinity the posterior after one update is the least-squares fit of the
    // window (the information form's Lambda -> H^T H / r): two independent computations.
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for trial in 0..20 {
        let mut window = ForceWindow::try_new(15).unwrap();
        for _ in 0..15 {
            let f_z = rng.random_range(-5.0..40.0);
            window
                .push(ForceSample {
                    f_t: 0.2 * (f_z + 30.0) + rng.random_range(-1.0..1.0),
                    f_z,
                })
                .unwrap();
        }
        let settings = KalmanSettings {
            p0: Matrix2::new(1e10, 0.0, 0.0, 1e12),
            ..Default::default()
        };
        let mut kf = KalmanEstimator::try_new(
            settings,
            ContactParameters {
                mu: 1.0,
                f_m: 100.0,
            },
        )
        .unwrap();
        assert!(matches!(
            kf.update(&window.stats(), 0.0, &wide_bounds()),
            KalmanStatus::Updated { .. }
        ));
        let ls = contact_estimator::least_squares(window.samples_unordered(), 0.0, &wide_bounds())
            .unwrap();
        let (a, b) = (kf.theta().0, ls.theta.0);
        assert!(
            (a - b).norm() < 1e-6 * (1.0 + b.norm()),
            "trial {trial}: {a} vs {b}"
        );
    }
}
