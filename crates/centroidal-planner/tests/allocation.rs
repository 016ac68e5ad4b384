//! A plan (assembly + QP + trajectory + margins) and a re-plan do not allocate once the
//! workspace is sized.
#![allow(missing_docs)]

mod common;

use centroidal_planner::*;

#[test]
fn planning_does_not_allocate() {
    let problems: Vec<StepProblem> = [
        "flat_slope_AR",
        "flat_slope_BR",
        "hexagonal_AR",
        "hexagonal_BL",
    ]
    .iter()
    .map(|n| common::load_step(n))
    .collect();
    let six = common::random_problem(7, 6);
    let mut planner = Planner::with_capacity(PlannerSettings::default(), 6).unwrap();
    // warm up with every shape once
    for p in problems.iter().chain(std::iter::once(&six)) {
        planner.plan(p).unwrap();
        planner
            .replan_swing(p, 0.05, p.com_goal, nalgebra::Vector3::zeros())
            .unwrap();
    }
    let mut solved = 0;
    let info = allocation_counter::measure(|| {
        for p in &problems {
            solved += usize::from(planner.plan(p).unwrap().is_solved());
            let _ = planner
                .replan_pre_swing(p, 0.1, p.com_initial, nalgebra::Vector3::zeros())
                .unwrap();
            let _ = planner
                .replan_swing(p, 0.05, p.com_goal, nalgebra::Vector3::new(0.01, 0.0, 0.0))
                .unwrap();
        }
        let _ = planner.plan(&six).unwrap();
        let _ = planner.climb_plan().contact_force(0.3, 0);
        let _ = planner.climb_plan().com(0.3);
    });
    assert_eq!(info.count_total, 0, "allocations: {info:?}");
    assert!(solved >= 3);
}
