//! Speed targets of issue 5 (run: `cargo bench -p contact-estimator --bench estimator`):
//! - `kalman_update`: one estimator update of one foot (push the sample into the 15-sample
//!   window, window statistics, eq. 21 update, clamping): <= 100 ns median;
//! - `least_squares_window`: eq. 19 over a full 15-sample window (with residual);
//! - `slip_detection_4_feet`: filter + speed + alpha_s + debounce for four feet: <= 100 ns;
//! - `estimator_tick_4_feet`: the whole per-foot pipeline (slip detection, window, Kalman,
//!   least squares, acceptance) for four slipping feet (informative).

use std::hint::black_box;

use contact_estimator::{
    ContactEstimator, ContactMode, EstimatorSettings, FootInput, ForceSample, ForceWindow,
    KalmanEstimator, KalmanSettings, ParameterBounds, SlipDetector, SlipSettings, least_squares,
};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector3;

const N: usize = 1000;

fn samples() -> Vec<ForceSample> {
    (0..N)
        .map(|k| {
            let f_z = 10.0 + 10.0 * (2.0 * std::f64::consts::PI * 10.0 * k as f64 * 1e-3).sin();
            let noise = 0.5 * ((k * 7919 % 101) as f64 / 50.0 - 1.0);
            ForceSample {
                f_t: 0.3 * (f_z + 20.0) + noise,
                f_z,
            }
        })
        .collect()
}

fn benches(c: &mut Criterion) {
    let s = samples();
    let bounds = ParameterBounds::default();
    let prior = EstimatorSettings::default().prior;

    let mut kf = KalmanEstimator::try_new(KalmanSettings::default(), prior).unwrap();
    let mut w = ForceWindow::try_new(15).unwrap();
    for x in &s[..15] {
        w.push(*x).unwrap();
    }
    let mut k = 0;
    c.bench_function("kalman_update", |b| {
        b.iter(|| {
            k = (k + 1) % N;
            w.push(black_box(s[k])).unwrap();
            black_box(kf.update(&w.stats(), 0.1, &bounds))
        })
    });

    let mut w = ForceWindow::try_new(15).unwrap();
    for x in &s[..15] {
        w.push(*x).unwrap();
    }
    c.bench_function("least_squares_window", |b| {
        b.iter(|| {
            black_box(least_squares(
                black_box(w.samples_unordered()),
                0.1,
                &bounds,
            ))
        })
    });

    let mut dets: Vec<SlipDetector> = (0..4)
        .map(|_| SlipDetector::try_new(SlipSettings::default()).unwrap())
        .collect();
    let vel: Vec<Vector3<f64>> = (0..N)
        .map(|k| Vector3::new(0.01 * (k as f64 * 0.01).sin(), 0.004, 1e-4 * (k % 7) as f64))
        .collect();
    let mut k = 0;
    c.bench_function("slip_detection_4_feet", |b| {
        b.iter(|| {
            k = (k + 1) % N;
            let mut acc = 0.0;
            for (i, d) in dets.iter_mut().enumerate() {
                let out = d
                    .update(black_box(&vel[(k + 97 * i) % N]), ContactMode::STANCE)
                    .unwrap();
                acc += out.alpha_s;
            }
            black_box(acc)
        })
    });

    let mut est =
        ContactEstimator::try_new(EstimatorSettings::default(), &["AL", "AR", "BL", "BR"]).unwrap();
    let inputs: Vec<FootInput> = s
        .iter()
        .map(|x| FootInput {
            v_C: Vector3::new(0.02, 0.0, 0.0),
            f_C: Vector3::new(x.f_t, 0.0, x.f_z),
            mode: ContactMode::STANCE,
        })
        .collect();
    let mut k = 0;
    c.bench_function("estimator_tick_4_feet", |b| {
        b.iter(|| {
            k = (k + 1) % N;
            for f in 0..4 {
                black_box(est.update(f, black_box(&inputs[(k + 31 * f) % N])).unwrap());
            }
        })
    });
}

criterion_group!(estimator, benches);
criterion_main!(estimator);
