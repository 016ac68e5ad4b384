//! Hot paths do not allocate: the dense QP solve (after construction), the weighted inverse,
//! the damped pseudo-inverse / null-space projector with a workspace, the pyramid stack and
//! spline evaluation. Measured with `allocation-counter`.

#[path = "common/planner_shape.rs"]
mod planner_shape;

use climb_core::cone::{cone_weighted_inverse_into, friction_pyramid_stack_into};
use climb_core::pinv::{PinvSettings, PinvWorkspace, damped_pinv_and_projector_into};
use climb_core::qp::{DenseQpSolver, QpProblem, QpSolver, QpStatus};
use climb_core::spline::PiecewiseHermite3;
use nalgebra::{DMatrix, DVector, SMatrix, Vector3};

fn assert_no_alloc(what: &str, f: impl FnOnce()) {
    let info = allocation_counter::measure(f);
    assert_eq!(
        info.count_total, 0,
        "{what} allocated {} times",
        info.count_total
    );
}

#[test]
fn dense_qp_solve_does_not_allocate() {
    let problems: Vec<QpProblem> = (0..20).map(planner_shape::planner_like_problem).collect();
    let mut solver = DenseQpSolver::new(3, 0, 70);
    let mut x = DVector::zeros(3);
    let mut solved = 0;
    assert_no_alloc("DenseQpSolver::solve (3x70)", || {
        for p in &problems {
            if let Ok(o) = solver.solve(p, &mut x) {
                solved += usize::from(o.status == QpStatus::Solved);
            }
        }
    });
    assert!(solved > 10);

    // A general problem: dense H (Cholesky path), equalities and bounds.
    let mut p = QpProblem::new(4, 1, 3);
    p.h = DMatrix::from_row_slice(
        4,
        4,
        &[
            4.0, 1.0, 0.0, 0.0, 1.0, 3.0, 0.5, 0.0, 0.0, 0.5, 2.0, 0.1, 0.0, 0.0, 0.1, 1.0,
        ],
    );
    p.g = DVector::from_row_slice(&[1.0, -2.0, 0.5, 0.0]);
    p.a_eq = DMatrix::from_row_slice(1, 4, &[1.0, 1.0, 1.0, 1.0]);
    p.b_eq[0] = 1.0;
    p.a_in = DMatrix::from_row_slice(
        3,
        4,
        &[1.0, 0.0, 0.0, 0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, 1.0, 1.0],
    );
    p.b_in = DVector::from_row_slice(&[0.2, 0.1, 0.3]);
    p.ub[1] = 0.4;
    let mut solver = DenseQpSolver::new(4, 1, 3);
    let mut x = DVector::zeros(4);
    let mut status = None;
    assert_no_alloc("DenseQpSolver::solve (general)", || {
        for _ in 0..3 {
            status = solver.solve(&p, &mut x).ok().map(|o| o.status);
            p.g[3] += 0.01; // new data, same H: the factorisation is reused
        }
    });
    assert_eq!(status, Some(QpStatus::Solved));
}

#[test]
fn weighted_inverse_does_not_allocate() {
    let a = SMatrix::<f64, 6, 18>::from_fn(|i, j| {
        ((i * 5 + j * 7) % 13) as f64 - 6.0 + if i == j % 6 { 5.0 } else { 0.0 }
    });
    let mu = [0.4, 0.5, 0.6, 0.7, 0.8, 0.9];
    let mut out = SMatrix::<f64, 18, 6>::zeros();
    let mut ok = false;
    assert_no_alloc("cone_weighted_inverse_into (6x18)", || {
        ok = cone_weighted_inverse_into(&a, &mu, &mut out).is_ok();
    });
    assert!(ok);
    // Dynamic storage views work too.
    let ad = DMatrix::from_column_slice(6, 18, a.as_slice());
    let mut od = DMatrix::zeros(18, 6);
    assert_no_alloc("cone_weighted_inverse_into (dynamic)", || {
        let a6 = ad.fixed_rows::<6>(0);
        let mut o6 = od.fixed_columns_mut::<6>(0);
        ok = cone_weighted_inverse_into(&a6, &mu, &mut o6).is_ok();
    });
    assert!(ok);
}

#[test]
fn pinv_and_projector_do_not_allocate() {
    let (m, n) = (12, 30);
    let j = DMatrix::from_fn(m, n, |r, c| (((r * 31 + c * 17) % 23) as f64 - 11.0) / 7.0);
    // Construction warms faer's per-thread buffers, so even the first call is allocation-free.
    let mut ws = PinvWorkspace::new(m, n);
    let mut p = DMatrix::zeros(n, m);
    let mut nn = DMatrix::zeros(n, n);
    let s = PinvSettings {
        damping: 0.05,
        rcond: 1e-9,
    };
    let mut ok = false;
    assert_no_alloc("damped_pinv_and_projector_into (12x30)", || {
        ok = damped_pinv_and_projector_into(&mut ws, &j, &s, &mut p, &mut nn).is_ok();
    });
    assert!(ok);
    assert!((&j * &nn).amax() < 1e-9);
}

#[test]
fn pyramid_stack_and_spline_do_not_allocate() {
    let mu = [0.5, 0.6, 0.7, 0.8];
    let mut d = DMatrix::zeros(24, 12);
    let mut rhs = DVector::zeros(24);
    let c = PiecewiseHermite3::from_knots(
        &[0.25, 0.3, 0.1],
        &[
            Vector3::zeros(),
            Vector3::new(0.1, 0.0, 0.0),
            Vector3::new(0.2, 0.1, 0.0),
            Vector3::new(0.3, 0.1, 0.0),
        ],
        &[
            Vector3::zeros(),
            Vector3::new(0.2, 0.0, 0.0),
            Vector3::new(0.1, 0.1, 0.0),
            Vector3::zeros(),
        ],
    )
    .unwrap();
    let mut acc = 0.0;
    assert_no_alloc("friction_pyramid_stack_into + spline state", || {
        friction_pyramid_stack_into(&mu, Some(80.0), &mut d, &mut rhs).unwrap();
        for k in 0..100 {
            acc += c.state(f64::from(k) * 0.01).position.x;
        }
    });
    assert!(acc > 0.0);
    assert_eq!(rhs[5], -80.0);
}
