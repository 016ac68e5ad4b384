//! The hot path does not allocate: slip detection, window push, Kalman update, least squares
//! and the full per-foot pipeline.

use contact_estimator::{
    ContactEstimator, ContactMode, EstimatorSettings, FootInput, ForceSample, ForceWindow,
    KalmanEstimator, KalmanSettings, ParameterBounds, SlipDetector, SlipSettings, least_squares,
};
use nalgebra::Vector3;

fn input(k: usize, foot: usize) -> FootInput {
    let f_z = 10.0 + 10.0 * (0.0628 * k as f64).sin();
    // Each foot alternates stance-slip / stance-still / swing / magnet-off phases.
    let phase = (k / 50 + foot) % 4;
    let (v, mode) = match phase {
        0 => (0.02, ContactMode::STANCE),
        1 => (0.0, ContactMode::STANCE),
        2 => (0.3, ContactMode::Swing),
        _ => (0.02, ContactMode::Stance { magnet_on: false }),
    };
    FootInput {
        v_C: Vector3::new(v, 0.0, 0.0),
        f_C: Vector3::new(0.3 * (f_z + 20.0), 0.0, f_z),
        mode,
    }
}

#[test]
fn the_counter_counts() {
    // Guards the tests below against a setup where allocations would go unnoticed.
    let info = allocation_counter::measure(|| {
        std::hint::black_box(vec![1.0f64; 15]);
    });
    assert_eq!(info.count_total, 1);
}

#[test]
fn pipeline_does_not_allocate() {
    let mut est =
        ContactEstimator::try_new(EstimatorSettings::default(), &["AL", "AR", "BL", "BR"]).unwrap();
    // Warm up once outside the measurement.
    for f in 0..4 {
        est.update(f, &input(0, f)).unwrap();
    }
    let mut updates = 0;
    let info = allocation_counter::measure(|| {
        for k in 1..2000 {
            for f in 0..4 {
                let out = est.update(f, &input(k, f)).unwrap();
                updates += usize::from(out.decision.is_some());
            }
        }
    });
    assert_eq!(info.count_total, 0, "{info:?}");
    assert!(updates > 0, "the loop exercised the estimation path");
}

#[test]
fn components_do_not_allocate() {
    let mut det = SlipDetector::try_new(SlipSettings::default()).unwrap();
    let mut kf = KalmanEstimator::try_new(
        KalmanSettings::default(),
        EstimatorSettings::default().prior,
    )
    .unwrap();
    let mut w = ForceWindow::try_new(15).unwrap();
    let b = ParameterBounds::default();
    let info = allocation_counter::measure(|| {
        for k in 0..1000 {
            let f_z = 10.0 + 10.0 * (0.0628 * k as f64).sin();
            det.update(&Vector3::new(0.01, 0.0, 0.0), ContactMode::STANCE)
                .unwrap();
            w.push(ForceSample {
                f_t: 0.3 * (f_z + 20.0),
                f_z,
            })
            .unwrap();
            let _ = kf.update(&w.stats(), 0.1, &b);
            let _ = least_squares(w.samples_unordered(), 0.1, &b);
        }
    });
    assert_eq!(info.count_total, 0, "{info:?}");
}
