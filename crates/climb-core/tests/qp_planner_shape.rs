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
