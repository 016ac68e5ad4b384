//! Criterion benchmarks of the rigid-body algorithms on Magneto (nv = 30).
//!
//! `cargo bench -p magneto-model --bench dynamics`. Targets (Pinocchio 4.1 C++, medians on the
//! project machine): fk 0.69 us, rnea 3.5 us, nle 3.0 us, crba 1.5 us, aba 6.4 us,
//! jacobians_feet (four foot Jacobians) 1.4 us, com 0.85 us, centroidal_map 1.55 us.
//!
//! `integrate` is the checked configuration update (closed-form quaternion exponential);
//! `integrate_via_matrix` re-implements, from public pieces, the previous algorithm (rotation
//! matrix, `exp6`, nalgebra's iterative `UnitQuaternion::from_matrix`) as a side-by-side
//! reference; `integrate_checks` is the validation alone (`check_configuration` +
//! `check_velocity`), the part a non-validating variant would save. Medians measured on the
//! shared, loaded 2-core machine (`cargo bench -p magneto-model --bench dynamics -- integrate`):
//! integrate 188 ns, integrate_via_matrix 2.27 us, integrate_checks 126 ns.

use climb_core::spatial::{Motion, Se3, exp6};
use criterion::{Criterion, criterion_group, criterion_main};
use magneto_model::*;
use nalgebra::{DVector, Matrix6xX, Quaternion, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/magneto.urdf");
    let model = Model::from_urdf_file(path).unwrap();
    let spec = RobotSpec::magneto(&model).unwrap();
    let feet: Vec<usize> = spec.feet.iter().map(|f| f.frame).collect();
    let mut data = Data::new(&model);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let q = random(&model, &mut rng);
    let v = DVector::from_fn(model.nv, |_, _| rng.random_range(-1.0..1.0));
    let a = DVector::from_fn(model.nv, |_, _| rng.random_range(-1.0..1.0));
    let tau = DVector::from_fn(model.nv, |_, _| rng.random_range(-1.0..1.0));
    let mut jacs = vec![Matrix6xX::zeros(model.nv); feet.len()];

    c.bench_function("fk", |b| {
        b.iter(|| forward_kinematics(&model, &mut data, black_box(&q)).unwrap())
    });
    c.bench_function("rnea", |b| {
        b.iter(|| {
            rnea(&model, &mut data, black_box(&q), &v, &a, None).unwrap();
        })
    });
    c.bench_function("nle", |b| {
        b.iter(|| {
            nonlinear_effects(&model, &mut data, black_box(&q), &v).unwrap();
        })
    });
    c.bench_function("crba", |b| {
        b.iter(|| {
            crba(&model, &mut data, black_box(&q)).unwrap();
        })
    });
    c.bench_function("aba", |b| {
        b.iter(|| {
            aba(&model, &mut data, black_box(&q), &v, &tau, None).unwrap();
        })
    });
    c.bench_function("jacobians_feet", |b| {
        b.iter(|| {
            forward_kinematics(&model, &mut data, black_box(&q)).unwrap();
            for (f, j) in feet.iter().zip(jacs.iter_mut()) {
                frame_jacobian(&model, &data, *f, ReferenceFrame::LocalWorldAligned, j).unwrap();
            }
        })
    });
    c.bench_function("com", |b| {
        b.iter(|| {
            center_of_mass(&model, &mut data, black_box(&q)).unwrap();
        })
    });
    c.bench_function("centroidal_map", |b| {
        b.iter(|| {
            centroidal_map(&model, &mut data, black_box(&q)).unwrap();
        })
    });
}

/// The pre-closed-form `integrate` (reference for the benchmark only): through the rotation
/// matrix and back with `UnitQuaternion::from_matrix`.
fn integrate_via_matrix(q: &DVector<f64>, v: &DVector<f64>, q_out: &mut DVector<f64>) {
    let quat0 = UnitQuaternion::from_quaternion(Quaternion::new(q[6], q[3], q[4], q[5]));
    let x0 = Se3::from_quaternion(&quat0, Vector3::new(q[0], q[1], q[2]));
    let nu = Motion::new(
        Vector3::new(v[0], v[1], v[2]),
        Vector3::new(v[3], v[4], v[5]),
    );
    let x1 = x0 * exp6(&nu);
    let quat1 = UnitQuaternion::from_matrix(&x1.rotation);
    let s = if quat1.coords.dot(&q.fixed_rows::<4>(3)) < 0.0 {
        -1.0
    } else {
        1.0
    };
    for k in 0..3 {
        q_out[k] = x1.translation[k];
    }
    for k in 0..4 {
        q_out[3 + k] = s * quat1.coords[k];
    }
    for k in 7..q.len() {
        q_out[k] = q[k] + v[k - 1];
    }
}

fn bench_integrate(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/magneto.urdf");
    let model = Model::from_urdf_file(path).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let q = random(&model, &mut rng);
    // One 1 kHz step at up to 1 rad/s (m/s) per coordinate.
    let dv = DVector::from_fn(model.nv, |_, _| 1e-3 * rng.random_range(-1.0..1.0));
    let mut q_out = DVector::zeros(model.nq);
    let mut q_ref = DVector::zeros(model.nq);
    integrate(&model, &q, &dv, &mut q_out).unwrap();
    integrate_via_matrix(&q, &dv, &mut q_ref);
    assert!((&q_out - &q_ref).amax() < 1e-12, "reference disagrees");
    c.bench_function("integrate", |b| {
        b.iter(|| integrate(&model, black_box(&q), black_box(&dv), &mut q_out).unwrap())
    });
    c.bench_function("integrate_via_matrix", |b| {
        b.iter(|| integrate_via_matrix(black_box(&q), black_box(&dv), &mut q_ref))
    });
    c.bench_function("integrate_checks", |b| {
        b.iter(|| {
            check_configuration(&model, black_box(&q)).unwrap();
            check_velocity(&model, black_box(&dv)).unwrap();
        })
    });
}

criterion_group!(benches, bench, bench_integrate);
criterion_main!(benches);
