//! QP benchmarks on the planner's shape (3 variables, 70 inequality rows, `H = I`, `g = 0`).
//!
//! `cargo bench -p climb-core --bench qp`: `qp_dense/3x70` (Goldfarb-Idnani, this crate) and
//! `qp_clarabel/3x70` (interior point) on the same 64 feasible problems, cycled one per
//! iteration, so each median is the time of one solve. `qp_dense/3x70_drift_{warm,cold}`
//! re-solve one problem whose right-hand side drifts (the re-planning pattern) with and without
//! the warm start. `qp_small/3x70` is the fixed-size `SmallQpSolver<3>` (the planner's solver) on
//! the same 64 problems, rows handed over as `&[[f64; 3]]`, checked (`solve`) and unchecked
//! (`solve_unchecked`), and unchecked without the row pruning (`3x70_unpruned`).

#[path = "../tests/common/planner_shape.rs"]
mod planner_shape;

use climb_core::qp::{
    ClarabelQpSolver, DenseQpSettings, DenseQpSolver, QpProblem, QpSolver, QpStatus, SmallQpSolver,
};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::DVector;
use std::hint::black_box;

fn problems() -> Vec<QpProblem> {
    let mut dense = DenseQpSolver::new(3, 0, 70);
    let mut x = DVector::zeros(3);
    let mut out = Vec::new();
    let mut seed = 0;
    while out.len() < 64 {
        let p = planner_shape::planner_like_problem(seed);
        seed += 1;
        if dense.solve(&p, &mut x).map(|o| o.status) == Ok(QpStatus::Solved) {
            out.push(p);
        }
    }
    out
}

fn bench_qp(c: &mut Criterion) {
    let ps = problems();
    let mut x = DVector::zeros(3);

    let mut g = c.benchmark_group("qp_dense");
    let mut dense = DenseQpSolver::new(3, 0, 70);
    let mut k = 0;
    g.bench_function("3x70", |b| {
        b.iter(|| {
            k = (k + 1) % ps.len();
            let o = dense.solve(black_box(&ps[k]), &mut x);
            black_box(o.map(|o| o.iterations).unwrap_or(0))
        })
    });

    // Re-planning pattern: one problem whose right-hand side drifts slowly, solved in
    // sequence, with and without the warm start.
    let base = &ps[0];
    let drifting: Vec<QpProblem> = (0..64)
        .map(|k| {
            let mut p = base.clone();
            let drift = 0.002 * f64::from(k);
            for i in 0..p.n_in() {
                p.b_in[i] = base.b_in[i] * (1.0 + drift * ((i % 7) as f64 - 3.0) / 3.0);
            }
            p
        })
        .collect();
    for (name, warm) in [("3x70_drift_warm", true), ("3x70_drift_cold", false)] {
        let settings = DenseQpSettings {
            warm_start: warm,
            ..DenseQpSettings::default()
        };
        let mut solver = DenseQpSolver::with_settings(3, 0, 70, settings);
        let mut k = 0;
        g.bench_function(name, |b| {
            b.iter(|| {
                k = (k + 1) % drifting.len();
                let o = solver.solve(black_box(&drifting[k]), &mut x);
                black_box(o.map(|o| o.iterations).unwrap_or(0))
            })
        });
    }
    g.finish();

    let mut g = c.benchmark_group("qp_small");
    type Rows = (Vec<[f64; 3]>, Vec<f64>);
    let small: Vec<Rows> = ps
        .iter()
        .map(|p| {
            let rows = (0..p.n_in())
                .map(|i| std::array::from_fn(|k| p.a_in[(i, k)]))
                .collect();
            let offs = (0..p.n_in()).map(|i| -p.b_in[i]).collect();
            (rows, offs)
        })
        .collect();
    let mut solver = SmallQpSolver::<3>::with_capacity(70);
    let mut xs = [0.0; 3];
    let mut k = 0;
    g.bench_function("3x70", |b| {
        b.iter(|| {
            k = (k + 1) % small.len();
            let (rows, offs) = &small[k];
            let o = solver.solve(black_box(rows), black_box(offs), &mut xs);
            black_box(o.map(|o| o.iterations).unwrap_or(0))
        })
    });
    g.bench_function("3x70_unchecked", |b| {
        b.iter(|| {
            k = (k + 1) % small.len();
            let (rows, offs) = &small[k];
            black_box(
                solver
                    .solve_unchecked(black_box(rows), black_box(offs), &mut xs)
                    .iterations,
            )
        })
    });
    let mut plain = SmallQpSolver::<3>::with_capacity(70);
    plain.set_pruning(false);
    g.bench_function("3x70_unpruned", |b| {
        b.iter(|| {
            k = (k + 1) % small.len();
            let (rows, offs) = &small[k];
            black_box(
                plain
                    .solve_unchecked(black_box(rows), black_box(offs), &mut xs)
                    .iterations,
            )
        })
    });
    g.finish();

    let mut g = c.benchmark_group("qp_clarabel");
    let mut clarabel = ClarabelQpSolver::new();
    let mut k = 0;
    g.bench_function("3x70", |b| {
        b.iter(|| {
            k = (k + 1) % ps.len();
            let o = clarabel.solve(black_box(&ps[k]), &mut x);
            black_box(o.map(|o| o.iterations).unwrap_or(0))
        })
    });
    g.finish();
}

criterion_group!(benches, bench_qp);
criterion_main!(benches);
