//! The specialised dense QP equals clarabel on the same QP 15 / 24.
#![allow(missing_docs)]

mod common;

use centroidal_planner::*;

#[test]
fn dense_and_clarabel_agree_on_random_steps() {
    let clarabel = PlannerSettings {
        backend: QpBackend::Clarabel,
        ..PlannerSettings::default()
    };
    let mut dense = Planner::new(PlannerSettings::default()).unwrap();
    let mut ipm = Planner::new(clarabel).unwrap();
    let mut compared = 0;
    let mut moving = 0;
    for seed in 0..300 {
        let problem = common::random_problem(1000 + seed, 4 + (seed as usize % 3));
        let a = dense.plan(&problem).unwrap();
        let b = ipm.plan(&problem).unwrap();
        assert_eq!(a.is_solved(), b.is_solved(), "seed {seed}: {a:?} vs {b:?}");
        if a.is_solved() {
            let (xa, xb) = (dense.climb_plan().x(), ipm.climb_plan().x());
            assert!(
                (xa - xb).norm() < 1e-6 * (1.0 + xa.norm()),
                "seed {seed}: {xa} vs {xb}"
            );
            compared += 1;
            moving += usize::from(xa.norm() > 1e-6);
        }
        // swing re-plan QP 24
        let t = 0.4 * problem.durations.t2;
        let v = nalgebra::Vector3::new(0.01, -0.02, 0.005);
        let a = dense
            .replan_swing(&problem, t, problem.com_goal, v)
            .unwrap();
        let b = ipm.replan_swing(&problem, t, problem.com_goal, v).unwrap();
        if a.is_solved() && b.is_solved() {
            let (xa, xb) = (dense.climb_plan().x(), ipm.climb_plan().x());
            assert!(
                (xa - xb).norm() < 1e-6 * (1.0 + xa.norm()),
                "replan seed {seed}: {xa} vs {xb}"
            );
        }
    }
    assert!(
        compared > 100 && moving > 10,
        "{compared} compared, {moving} with x != 0"
    );
}
