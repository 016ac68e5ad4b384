//! Prints the table of `docs/estimator.md`: median and 90th-percentile relative errors of the
//! Kalman-like and least-squares estimators over issue 5's 200-seed synthetic slip study.
//!
//! Run: `cargo run -p contact-estimator --example synthetic_study [--release]`.

#[path = "../tests/common/study.rs"]
mod study;

use contact_estimator::KalmanSettings;
use nalgebra::Matrix2;

fn main() {
    println!("Default settings (P0 = diag(0.1, 100)), 200 seeds:\n");
    println!(
        "{}",
        study::table(&study::run(200, KalmanSettings::default()))
    );
    let q = Matrix2::new(4e-6, 0.0, 0.0, 0.01);
    println!("Authors' P0 = Q, 200 seeds:\n");
    println!(
        "{}",
        study::table(&study::run(
            200,
            KalmanSettings {
                p0: q,
                ..KalmanSettings::default()
            }
        ))
    );
    println!("Default settings, normal force also measured with 0.5 N noise, 200 seeds:\n");
    println!(
        "{}",
        study::table(&study::run_with(200, KalmanSettings::default(), 0.5))
    );
}
