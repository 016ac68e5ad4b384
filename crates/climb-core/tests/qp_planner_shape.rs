//! The dense solver on the planner's problem shape (3 variables, 70 rows, `H = I`), checked
//! against clarabel, and the shape's realism (several rows active at the optimum).

#[path = "common/planner_shape.rs"]
mod planner_shape;

use climb_core::qp::{ClarabelQpSettings, ClarabelQpSolver, DenseQpSolver, QpSolver, QpStatus};
use nalgebra::DVector;
use planner_shape::planner_like_problem;

#[test]
fn dense_matches_clarabel_on_planner_shaped_problems() {
    let mut dense = DenseQpSolver::new(3, 0, 70);
    // Tighter than the default: these problems have rows of norm ~10 and optima of size ~0.05.
    let mut clarabel = ClarabelQpSolver::with_settings(ClarabelQpSettings {
        tolerance: 1e-11,
        ..ClarabelQpSettings::default()
    });
    let (mut solved, mut infeasible, mut active_total) = (0, 0, 0);
    for seed in 0..200 {
        let p = planner_like_problem(seed);
        let mut xd = DVector::zeros(3);
        let mut xc = DVector::zeros(3);
        let od = dense.solve(&p, &mut xd).unwrap();
        let oc = clarabel.solve(&p, &mut xc).unwrap();
        match (od.status, oc.status) {
            (QpStatus::Solved, QpStatus::Solved) => {
                solved += 1;
                active_total += dense.active_set().count();
                assert!((&xd - &xc).amax() < 1e-6, "seed {seed}: {xd} vs {xc}");
                let (_, v) = p.max_violation(&xd);
                assert!(v < 1e-9, "seed {seed}: violation {v}");
            }
            (QpStatus::Infeasible { .. }, QpStatus::Infeasible { .. }) => infeasible += 1,
            (a, b) => panic!("seed {seed}: dense {a:?}, clarabel {b:?}"),
        }
    }
    // The family is meant to be realistic: mostly feasible, with active constraints.
    assert!(
        solved >= 100,
        "only {solved} feasible problems ({infeasible} infeasible)"
    );
    let mean_active = active_total as f64 / solved as f64;
    assert!(mean_active >= 1.5, "mean active set size {mean_active}");
    eprintln!("solved {solved}, infeasible {infeasible}, mean active {mean_active:.2}");
}

/// Warm start: re-solving a slowly changing problem (the planner's re-planning pattern) gives
/// the same solutions as a cold start and needs no more active-set changes in total.
#[test]
fn warm_start_matches_cold_start_on_a_drifting_problem() {
    use climb_core::qp::{DenseQpSettings, QpProblem};
    let base: QpProblem = (0..50)
        .map(planner_like_problem)
        .find(|p| {
            let mut s = DenseQpSolver::new(3, 0, 70);
            let mut x = DVector::zeros(3);
            s.solve(p, &mut x)
                .is_ok_and(|o| o.status == QpStatus::Solved)
                && s.active_set().count() >= 2
        })
        .expect("a feasible problem with an active set");
    let cold_settings = DenseQpSettings {
        warm_start: false,
        ..DenseQpSettings::default()
    };
    let mut warm = DenseQpSolver::new(3, 0, 70);
    let mut cold = DenseQpSolver::with_settings(3, 0, 70, cold_settings);
    let (mut it_warm, mut it_cold) = (0, 0);
    let mut p = base.clone();
    for k in 0..100 {
        let drift = 0.002 * f64::from(k);
        for i in 0..p.n_in() {
            p.b_in[i] = base.b_in[i] * (1.0 + drift * ((i % 7) as f64 - 3.0) / 3.0);
        }
        let (mut xw, mut xc) = (DVector::zeros(3), DVector::zeros(3));
        let ow = warm.solve(&p, &mut xw).unwrap();
        let oc = cold.solve(&p, &mut xc).unwrap();
        assert_eq!(ow.status.is_solved(), oc.status.is_solved(), "step {k}");
        if ow.status.is_solved() {
            assert!((&xw - &xc).amax() < 1e-10, "step {k}");
        }
        it_warm += ow.iterations;
        it_cold += oc.iterations;
    }
    assert!(it_warm <= it_cold, "warm {it_warm} vs cold {it_cold}");
    eprintln!("active-set changes over 100 re-solves: warm {it_warm}, cold {it_cold}");
}
