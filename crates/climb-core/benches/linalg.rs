//! Benchmarks of the cone and pseudo-inverse kernels.
//!
//! `cargo bench -p climb-core --bench linalg`:
//! - `weighted_inverse/6x9`, `6x12`, `6x18`: `cone_weighted_inverse_into` on fixed-size
//!   matrices (the planner's 3- and 4-contact shapes and a 6-contact hexapod);
//! - `pinv/faer_workspace_30x30`: `damped_pinv_and_projector_into` (faer SVD, preallocated);
//! - `pinv/nalgebra_svd_30x30`: the same pseudo-inverse and projector from nalgebra's
//!   allocating `DMatrix::svd`, for the backend choice documented in `climb_core::pinv`.

use climb_core::cone::cone_weighted_inverse_into;
use climb_core::pinv::{PinvSettings, PinvWorkspace, damped_pinv_and_projector_into};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{DMatrix, SMatrix};
use std::hint::black_box;

fn a_matrix<const M: usize>() -> SMatrix<f64, 6, M> {
    SMatrix::<f64, 6, M>::from_fn(|i, j| {
        ((i * 5 + j * 7) % 13) as f64 / 13.0 - 0.5 + if i == j % 6 { 1.0 } else { 0.0 }
    })
}

fn bench_weighted_inverse(c: &mut Criterion) {
    let mut g = c.benchmark_group("weighted_inverse");
    let mu = [0.4, 0.5, 0.6, 0.7, 0.8, 0.9];
    let a9 = a_matrix::<9>();
    let mut o9 = SMatrix::<f64, 9, 6>::zeros();
    g.bench_function("6x9", |b| {
        b.iter(|| cone_weighted_inverse_into(black_box(&a9), &mu[..3], &mut o9).is_ok())
    });
    let a12 = a_matrix::<12>();
    let mut o12 = SMatrix::<f64, 12, 6>::zeros();
    g.bench_function("6x12", |b| {
        b.iter(|| cone_weighted_inverse_into(black_box(&a12), &mu[..4], &mut o12).is_ok())
    });
    let a18 = a_matrix::<18>();
    let mut o18 = SMatrix::<f64, 18, 6>::zeros();
    g.bench_function("6x18", |b| {
        b.iter(|| cone_weighted_inverse_into(black_box(&a18), &mu, &mut o18).is_ok())
    });
    g.finish();
}

fn bench_pinv(c: &mut Criterion) {
    let n = 30;
    let j = DMatrix::from_fn(n, n, |r, c| (((r * 31 + c * 17) % 23) as f64 - 11.0) / 7.0);
    let s = PinvSettings {
        damping: 0.01,
        rcond: 1e-9,
    };
    let mut g = c.benchmark_group("pinv");
    let mut ws = PinvWorkspace::new(n, n);
    let mut p = DMatrix::zeros(n, n);
    let mut nn = DMatrix::zeros(n, n);
    g.bench_function("faer_workspace_30x30", |b| {
        b.iter(|| damped_pinv_and_projector_into(&mut ws, black_box(&j), &s, &mut p, &mut nn))
    });
    g.bench_function("nalgebra_svd_30x30", |b| {
        b.iter(|| {
            let svd = black_box(&j).clone().svd(true, true);
            let (Some(u), Some(vt)) = (svd.u.as_ref(), svd.v_t.as_ref()) else {
                return 0.0;
            };
            let lam2 = s.damping * s.damping;
            let gains = svd.singular_values.map(|si| si / (si * si + lam2));
            let pinv = vt.transpose() * DMatrix::from_diagonal(&gains) * u.transpose();
            let smax = svd.singular_values.max();
            let mut proj = DMatrix::<f64>::identity(n, n);
            for (i, &si) in svd.singular_values.iter().enumerate() {
                if si > s.rcond * smax {
                    let v = vt.row(i);
                    proj -= v.transpose() * v;
                }
            }
            pinv[(0, 0)] + proj[(0, 0)]
        })
    });
    g.finish();
}

criterion_group!(benches, bench_weighted_inverse, bench_pinv);
criterion_main!(benches);
