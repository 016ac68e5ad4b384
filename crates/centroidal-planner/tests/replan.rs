//! Re-planning (section 4.2): after a slip in pre-swing and in swing (Table 2, eqs. 22-24 as
//! re-derived in docs/planner.md), from the current state of a nominal plan, with lowered
//! friction estimates. Continuity at `t_now`, the cone on the true trajectory, the dynamics.
#![allow(missing_docs)]

mod common;

use centroidal_planner::*;
use proptest::prelude::*;

fn degrade(problem: &StepProblem, seed: u64) -> StepProblem {
    // the estimator's update: one stance foot turns out worse than assumed
    let mut p = problem.clone();
    let n = p.feet.len();
    let mut foot = (seed as usize) % n;
    if foot == p.swing_foot {
        foot = (foot + 1) % n;
    }
    p.feet[foot].mu *= 0.8;
    p.feet[foot].f_m *= 0.8;
    p
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn swing_replan_is_continuous_and_safe(seed in any::<u64>(), n in 4usize..=6, frac in 0.0f64..0.95) {
        let problem = common::random_problem(seed, n);
        let mut planner = Planner::new(PlannerSettings::default()).unwrap();
        if !planner.plan(&problem).unwrap().is_solved() {
            return Ok(());
        }
        let old = planner.climb_plan().clone();
        let d = problem.durations;
        let t_now = frac * d.t2;
        let t_abs = d.t1 + t_now;
        let (p_now, v_now, _) = old.com(t_abs);
        let updated = degrade(&problem, seed);
        let status = planner.replan_swing(&updated, t_now, p_now, v_now).unwrap();
        let plan = planner.climb_plan();
        // continuity in position and velocity at t_now, whatever the status
        let (p, v, _) = plan.com(t_abs);
        prop_assert!((p - p_now).norm() < 1e-12 && (v - v_now).norm() < 1e-12);
        prop_assert_eq!(plan.knots().start.t, t_abs);
        prop_assert!(!plan.has_phase(Phase::PreSwing));
        if status.is_solved() {
            common::check_solved_plan(plan, &updated, 400);
            // the Bernstein rows are sufficient: every row at the solution is >= 0
            let c = planner.constraints();
            let x = plan.x();
            for (r, o) in c.d_x_rows.iter().zip(c.d_x) {
                prop_assert!(r[0] * x[0] + r[1] * x[1] + r[2] * x[2] + o >= -1e-6);
            }
        }
    }

    #[test]
    fn pre_swing_replan_is_continuous_and_safe(seed in any::<u64>(), frac in 0.0f64..0.95) {
        let problem = common::random_problem(seed, 4);
        let mut planner = Planner::new(PlannerSettings::default()).unwrap();
        if !planner.plan(&problem).unwrap().is_solved() {
            return Ok(());
        }
        let old = planner.climb_plan().clone();
        let t_now = frac * problem.durations.t1;
        let (p_now, v_now, _) = old.com(t_now);
        let updated = degrade(&problem, seed);
        let status = planner.replan_pre_swing(&updated, t_now, p_now, v_now).unwrap();
        let plan = planner.climb_plan();
        let (p, v, _) = plan.com(t_now);
        prop_assert!((p - p_now).norm() < 1e-12 && (v - v_now).norm() < 1e-12);
        if status.is_solved() {
            common::check_solved_plan(plan, &updated, 300);
        }
    }
}

#[test]
fn swing_replan_sees_motion_and_solutions() {
    // the property test above must exercise solved re-plans with a moving CoM
    let mut planner = Planner::new(PlannerSettings::default()).unwrap();
    let (mut solved, mut moving) = (0, 0);
    for seed in 0..300 {
        let problem = common::random_problem(seed, 4);
        if !planner.plan(&problem).unwrap().is_solved() {
            continue;
        }
        let old = planner.climb_plan().clone();
        let t_now = 0.5 * problem.durations.t2;
        let (p, v, _) = old.com(problem.durations.t1 + t_now);
        if planner
            .replan_swing(&degrade(&problem, seed), t_now, p, v)
            .unwrap()
            .is_solved()
        {
            solved += 1;
            if v.norm() > 1e-6 {
                moving += 1;
            }
        }
    }
    assert!(solved > 100, "{solved}");
    assert!(moving > 10, "{moving}");
}

#[test]
fn swing_replan_with_zero_velocity_is_table_2() {
    // Table 2: from rest, p_1 = p_a + 1/2 alpha T2'^2 d, v_1 = alpha T2' d
    let problem = common::load_step("flat_slope_BR");
    let mut planner = Planner::new(PlannerSettings::default()).unwrap();
    let t_now = 0.1;
    let p_a = problem.com_goal;
    planner
        .replan_swing(&problem, t_now, p_a, nalgebra::Vector3::zeros())
        .unwrap();
    let plan = planner.climb_plan();
    let t2p = problem.durations.t2 - t_now;
    let k = plan.knots();
    let ad = plan.d() * plan.alpha();
    assert!((k.post_swing_start.p - (p_a + ad * (0.5 * t2p * t2p))).norm() < 1e-12);
    assert!((k.post_swing_start.v - ad * t2p).norm() < 1e-12);
    assert!((k.end.p - problem.com_goal).norm() < 1e-15);
}

#[test]
fn replan_time_outside_the_phase_is_an_error() {
    let problem = common::load_step("flat_slope_AR");
    let mut planner = Planner::new(PlannerSettings::default()).unwrap();
    let z = nalgebra::Vector3::zeros();
    for t in [-0.1, problem.durations.t2, f64::NAN] {
        assert!(matches!(
            planner.replan_swing(&problem, t, problem.com_initial, z),
            Err(PlannerError::ReplanTime { .. })
        ));
    }
    assert!(matches!(
        planner.replan_pre_swing(&problem, problem.durations.t1, problem.com_initial, z),
        Err(PlannerError::ReplanTime { .. })
    ));
    let nan = nalgebra::Vector3::new(f64::NAN, 0.0, 0.0);
    assert!(matches!(
        planner.replan_swing(&problem, 0.1, problem.com_initial, nan),
        Err(PlannerError::NonFinite { .. })
    ));
}

/// A plan's `com_trajectory` copy samples exactly as the plan, over the whole step and beyond
/// its ends (clamped), for a nominal plan and a swing re-plan; it outlives the planner's plan.
#[test]
fn com_trajectory_samples_as_the_plan() {
    let problem = common::load_step("flat_slope_BR");
    let mut planner = Planner::new(PlannerSettings::default()).unwrap();
    planner.plan(&problem).unwrap();
    let nominal = planner.climb_plan().clone();
    let copies = [planner.climb_plan().com_trajectory()];
    let t1 = problem.durations.t1;
    let (p, v, _) = nominal.com(t1 + 0.05);
    planner.replan_swing(&problem, 0.05, p, v).unwrap();
    let replanned = planner.climb_plan();
    let end = replanned.end_time();
    for (track, plan) in [
        (copies[0], &nominal),
        (replanned.com_trajectory(), replanned),
    ] {
        for i in -10..=(end * 1000.0) as i32 + 10 {
            let t = f64::from(i) * 1e-3;
            assert_eq!(track.com(t), plan.com(t), "t = {t}");
        }
    }
}
