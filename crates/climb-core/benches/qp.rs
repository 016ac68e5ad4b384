//! QP benchmarks on the planner's shape (3 variables, 70 inequality rows, `H = I`, `g = 0`).
//!
//! `cargo bench -p climb-core --bench qp`: `qp_dense/3x70` (Goldfarb-Idnani, this crate) and
//! `qp_clarabel/3x70` (interior point) on the same 64 feasible problems, cycled one per
//! iteration, so each median is the time of one solve.

#[path = "../tests/common/planner_shape.rs"]
mod planner_shape;

use climb_core::qp::{ClarabelQpSolver, DenseQpSolver, QpProblem, QpSolver, QpStatus};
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
