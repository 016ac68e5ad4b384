//! Criterion benchmarks of the rigid-body algorithms on Magneto (nv = 30).
//!
//! `cargo bench -p magneto-model --bench dynamics`. Targets (Pinocchio 4.1 C++, medians on the
//! project machine): fk 0.69 us, rnea 3.5 us, nle 3.0 us, crba 1.5 us, aba 6.4 us,
//! jacobians_feet (four foot Jacobians) 1.4 us, com 0.85 us, centroidal_map 1.55 us.

use criterion::{Criterion, criterion_group, criterion_main};
use magneto_model::*;
use nalgebra::{DVector, Matrix6xX};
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

criterion_group!(benches, bench);
criterion_main!(benches);
