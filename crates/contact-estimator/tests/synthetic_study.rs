//! Issue 5's 200-seed synthetic slip study: the bars on the Kalman-like estimator.
//! The table in `docs/estimator.md` is printed by
//! `cargo run -p contact-estimator --example synthetic_study` (same code, `tests/common/study.rs`).

mod common;

use common::study::{self, quantile};
use contact_estimator::KalmanSettings;
use nalgebra::Matrix2;

#[test]
fn kalman_meets_the_issue_bars_over_200_seeds() {
    let report = study::run(200, KalmanSettings::default());
    println!("{}", study::table(&report));
    let at = |n: usize| report.iter().find(|e| e.0 == n).unwrap();
    let (_, kf30, ls30) = at(30);
    let kf_mu_30 = quantile(&kf30.mu, 0.5);
    let ls_mu_30 = quantile(&ls30.mu, 0.5);
    assert!(
        kf_mu_30 < 0.10,
        "KF median mu error at 30 samples {kf_mu_30}"
    );
    assert!(
        kf_mu_30 < ls_mu_30 / 3.0,
        "KF {kf_mu_30} vs LS {ls_mu_30} at 30 samples"
    );
    let (_, kf100, _) = at(100);
    let (mu100, fm100) = (quantile(&kf100.mu, 0.5), quantile(&kf100.f_m, 0.5));
    assert!(mu100 < 0.05, "KF median mu error at 100 samples {mu100}");
    assert!(fm100 < 0.05, "KF median f_m error at 100 samples {fm100}");
    // The estimate keeps improving or stays put; it does not diverge by 300 samples.
    let (_, kf300, _) = at(300);
    assert!(quantile(&kf300.mu, 0.5) < 0.05 && quantile(&kf300.f_m, 0.5) < 0.05);
}

#[test]
fn authors_tiny_initial_covariance_converges_slower() {
    // P0 = Q (the authors' choice): slow from a wrong prior, as the issue's reference says.
    let q = Matrix2::new(4e-6, 0.0, 0.0, 0.01);
    let tight = study::run(
        50,
        KalmanSettings {
            p0: q,
            ..KalmanSettings::default()
        },
    );
    let loose = study::run(50, KalmanSettings::default());
    let med =
        |r: &study::Report, n: usize| quantile(&r.iter().find(|e| e.0 == n).unwrap().1.mu, 0.5);
    assert!(
        med(&tight, 30) > 2.0 * med(&loose, 30),
        "{} vs {}",
        med(&tight, 30),
        med(&loose, 30)
    );
    assert!(med(&tight, 30) > 0.15);
    // ...but it also gets there by about 100-300 samples.
    assert!(med(&tight, 300) < 0.05, "{}", med(&tight, 300));
}

#[test]
fn noisy_normal_force_degrades_gracefully() {
    // Sensor noise on f_z too (errors in variables): the estimate stays physical and close.
    let report = study::run_with(100, KalmanSettings::default(), 0.5);
    let (_, kf100, _) = report.iter().find(|e| e.0 == 100).unwrap();
    let (mu, fm) = (quantile(&kf100.mu, 0.5), quantile(&kf100.f_m, 0.5));
    assert!(mu < 0.10 && fm < 0.12, "median errors mu {mu}, f_m {fm}");
    for (_, kf, _) in &report {
        assert!(kf.mu.iter().chain(&kf.f_m).all(|e| e.is_finite()));
    }
}
