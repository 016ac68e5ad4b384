//! Dimension and finiteness checks of the QP layer (in the spirit of Clarabel's
//! `api_dimension_checks`): every mis-sized or non-finite field is an `Err` naming it, for both
//! solvers, and never a panic.

use climb_core::CoreError;
use climb_core::qp::{ClarabelQpSolver, DenseQpSolver, QpProblem, QpSolver, QpStatus};
use nalgebra::{DMatrix, DVector};

fn good() -> QpProblem {
    let mut p = QpProblem::new(3, 1, 2);
    p.a_eq[(0, 0)] = 1.0;
    p.b_eq[0] = 0.5;
    p.a_in[(0, 1)] = 1.0;
    p.a_in[(1, 2)] = 1.0;
    p.b_in[1] = 0.25;
    p
}

fn both(p: &QpProblem) -> [Result<climb_core::qp::QpOutput, CoreError>; 2] {
    let mut x = DVector::zeros(3);
    [
        DenseQpSolver::new(3, 1, 2).solve(p, &mut x),
        ClarabelQpSolver::new().solve(p, &mut x),
    ]
}

fn expect_dim(p: QpProblem, field: &str) {
    for r in both(&p) {
        match r {
            Err(CoreError::DimensionMismatch { what, .. }) => {
                assert!(what.starts_with(field), "{what} vs {field}")
            }
            other => panic!("{field}: expected a dimension error, got {other:?}"),
        }
    }
}

fn expect_nonfinite(p: QpProblem, field: &str, idx: usize) {
    for r in both(&p) {
        assert_eq!(
            r,
            Err(CoreError::NonFinite {
                what: field_static(field),
                index: idx
            })
        );
    }
}

fn field_static(f: &str) -> &'static str {
    [
        "qp.h", "qp.g", "qp.a_eq", "qp.b_eq", "qp.a_in", "qp.b_in", "qp.lb", "qp.ub",
    ]
    .into_iter()
    .find(|s| *s == f)
    .unwrap()
}

#[test]
fn good_problem_solves_with_both() {
    for r in both(&good()) {
        assert_eq!(r.unwrap().status, QpStatus::Solved);
    }
}

#[test]
fn mis_sized_fields_are_named() {
    let mut p = good();
    p.h = DMatrix::identity(2, 3);
    expect_dim(p, "qp.h");
    let mut p = good();
    p.h = DMatrix::identity(3, 4);
    expect_dim(p, "qp.h");
    let mut p = good();
    p.a_eq = DMatrix::zeros(2, 3);
    expect_dim(p, "qp.a_eq");
    let mut p = good();
    p.a_eq = DMatrix::zeros(1, 2);
    expect_dim(p, "qp.a_eq");
    let mut p = good();
    p.a_in = DMatrix::zeros(3, 3);
    expect_dim(p, "qp.a_in");
    let mut p = good();
    p.a_in = DMatrix::zeros(2, 4);
    expect_dim(p, "qp.a_in");
    let mut p = good();
    p.lb = DVector::zeros(2);
    expect_dim(p, "qp.lb");
    let mut p = good();
    p.ub = DVector::zeros(4);
    expect_dim(p, "qp.ub");
}

#[test]
fn non_finite_entries_are_located() {
    let mut p = good();
    p.h[(1, 1)] = f64::NAN;
    expect_nonfinite(p, "qp.h", 4);
    let mut p = good();
    p.g[2] = f64::INFINITY;
    expect_nonfinite(p, "qp.g", 2);
    let mut p = good();
    p.a_eq[(0, 2)] = f64::NEG_INFINITY;
    expect_nonfinite(p, "qp.a_eq", 2);
    let mut p = good();
    p.b_eq[0] = f64::NAN;
    expect_nonfinite(p, "qp.b_eq", 0);
    let mut p = good();
    p.a_in[(1, 0)] = f64::NAN;
    expect_nonfinite(p, "qp.a_in", 1);
    let mut p = good();
    p.b_in[1] = f64::INFINITY;
    expect_nonfinite(p, "qp.b_in", 1);
    let mut p = good();
    p.lb[1] = f64::NAN;
    expect_nonfinite(p, "qp.lb", 1);
    let mut p = good();
    p.lb[0] = f64::INFINITY;
    expect_nonfinite(p, "qp.lb", 0);
    let mut p = good();
    p.ub[2] = f64::NEG_INFINITY;
    expect_nonfinite(p, "qp.ub", 2);
}

#[test]
fn infinite_bounds_mean_absent() {
    let mut p = good();
    p.lb[2] = f64::NEG_INFINITY;
    p.ub[2] = f64::INFINITY;
    for r in both(&p) {
        assert_eq!(r.unwrap().status, QpStatus::Solved);
    }
}

#[test]
fn asymmetric_or_indefinite_hessian() {
    let mut p = good();
    p.h[(0, 1)] = 1.0;
    for r in both(&p) {
        assert!(matches!(
            r,
            Err(CoreError::InvalidParameter { name: "qp.h", .. })
        ));
    }
    let mut p = good();
    p.h[(2, 2)] = -1.0;
    let mut x = DVector::zeros(3);
    assert!(matches!(
        DenseQpSolver::new(3, 1, 2).solve(&p, &mut x),
        Err(CoreError::Singular { .. })
    ));
    let mut p = good();
    p.h = DMatrix::from_row_slice(3, 3, &[1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
    assert!(matches!(
        DenseQpSolver::new(3, 1, 2).solve(&p, &mut x),
        Err(CoreError::Singular { .. })
    ));
}

#[test]
fn solver_resizes_for_other_dimensions_and_x() {
    // A solver built for another size still solves (after reallocating), and x is resized.
    let mut s = DenseQpSolver::new(1, 0, 0);
    let mut x = DVector::zeros(0);
    let out = s.solve(&good(), &mut x).unwrap();
    assert_eq!(out.status, QpStatus::Solved);
    assert_eq!(x.len(), 3);
    assert!((x[0] - 0.5).abs() < 1e-12 && (x[2] - 0.25).abs() < 1e-12);
}

#[test]
fn empty_problem() {
    let p = QpProblem::new(0, 0, 0);
    let mut x = DVector::zeros(0);
    assert_eq!(
        DenseQpSolver::new(0, 0, 0)
            .solve(&p, &mut x)
            .unwrap()
            .status,
        QpStatus::Solved
    );
}

#[test]
fn dependent_and_contradictory_equalities() {
    let mut p = QpProblem::new(2, 2, 0);
    p.a_eq = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 2.0, 2.0]);
    p.b_eq = DVector::from_row_slice(&[1.0, 2.0]);
    let mut x = DVector::zeros(2);
    let mut d = DenseQpSolver::new(2, 2, 0);
    assert_eq!(d.solve(&p, &mut x).unwrap().status, QpStatus::Solved);
    assert!((x[0] - 0.5).abs() < 1e-12 && (x[1] - 0.5).abs() < 1e-12);
    p.b_eq[1] = 3.0;
    match d.solve(&p, &mut x).unwrap().status {
        QpStatus::Infeasible {
            constraint,
            violation,
        } => {
            assert_eq!(constraint, climb_core::qp::QpConstraint::Eq(1));
            assert!((violation - 1.0).abs() < 1e-12);
        }
        s => panic!("{s:?}"),
    }
    assert!(
        ClarabelQpSolver::new()
            .solve(&p, &mut x)
            .unwrap()
            .status
            .is_infeasible()
    );
}

#[test]
fn crossing_bounds_are_infeasible() {
    let mut p = QpProblem::new(2, 0, 0);
    p.lb[1] = 1.0;
    p.ub[1] = 0.5;
    let mut x = DVector::zeros(2);
    match DenseQpSolver::new(2, 0, 0)
        .solve(&p, &mut x)
        .unwrap()
        .status
    {
        QpStatus::Infeasible {
            constraint,
            violation,
        } => {
            assert!(matches!(
                constraint,
                climb_core::qp::QpConstraint::Upper(1) | climb_core::qp::QpConstraint::Lower(1)
            ));
            assert!((violation - 0.5).abs() < 1e-12);
        }
        s => panic!("{s:?}"),
    }
    assert!(
        ClarabelQpSolver::new()
            .solve(&p, &mut x)
            .unwrap()
            .status
            .is_infeasible()
    );
}

#[test]
fn bad_settings_are_rejected() {
    use climb_core::qp::{ClarabelQpSettings, DenseQpSettings};
    let mut x = DVector::zeros(3);
    let mut d = DenseQpSolver::with_settings(
        3,
        1,
        2,
        DenseQpSettings {
            tolerance: f64::NAN,
            ..DenseQpSettings::default()
        },
    );
    assert!(matches!(
        d.solve(&good(), &mut x),
        Err(CoreError::InvalidParameter { .. })
    ));
    let mut c = ClarabelQpSolver::with_settings(ClarabelQpSettings {
        tolerance: -1.0,
        ..ClarabelQpSettings::default()
    });
    assert!(matches!(
        c.solve(&good(), &mut x),
        Err(CoreError::InvalidParameter { .. })
    ));
}

#[test]
fn solve_symmetric_checks_all_but_symmetry() {
    // Same answer as the checked path on a symmetric H.
    let p = good();
    let (mut xa, mut xb) = (DVector::zeros(3), DVector::zeros(3));
    let a = DenseQpSolver::new(3, 1, 2).solve(&p, &mut xa).unwrap();
    let b = DenseQpSolver::new(3, 1, 2)
        .solve_symmetric(&p, &mut xb)
        .unwrap();
    assert_eq!(a.status, b.status);
    assert_eq!(xa, xb);
    // Dimensions and finiteness are still checked.
    let mut p = good();
    p.a_in[(1, 0)] = f64::NAN;
    assert!(matches!(
        DenseQpSolver::new(3, 1, 2).solve_symmetric(&p, &mut xb),
        Err(CoreError::NonFinite {
            what: "qp.a_in",
            ..
        })
    ));
    let mut p = good();
    p.g = DVector::zeros(2);
    assert!(matches!(
        DenseQpSolver::new(3, 1, 2).solve_symmetric(&p, &mut xb),
        Err(CoreError::DimensionMismatch { .. })
    ));
    // The symmetry check is the one left out.
    let mut p = good();
    p.h[(0, 1)] = 1.0;
    assert!(p.validate().is_err());
    assert!(p.validate_except_symmetry().is_ok());
}
