//! Property tests of the nominal plan (section 3) on random, non-coplanar contact sets of 4 to
//! 6 feet: Proposition 1 in action (`D f >= 0` densely over swing and post-swing on the true
//! trajectory), the forces reproduce the centroidal dynamics, the CoM reaches `p_b` at rest,
//! the margins are the exact minima.
#![allow(missing_docs)]

mod common;

use centroidal_planner::*;
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn solved_plans_satisfy_the_cone_on_the_true_trajectory(seed in any::<u64>(), n in 4usize..=6) {
        let problem = common::random_problem(seed, n);
        let mut planner = Planner::new(PlannerSettings::default()).unwrap();
        let status = planner.plan(&problem).unwrap();
        let plan = planner.climb_plan();
        // rows: 5 per foot and sample, 2 samples per phase (the paper's 70 for 4 feet)
        prop_assert_eq!(planner.constraints().d_x.len(), 10 * (2 * n - 1));
        if status.is_solved() {
            common::check_solved_plan(plan, &problem, 400);
            // the QP minimiser is the least-norm feasible x: alpha = gamma beta, beta = -|x|
            prop_assert!(plan.beta() <= 0.0 && plan.alpha() >= 0.0);
            prop_assert!((plan.alpha() - plan.gamma() * plan.beta()).abs() < 1e-12);
        } else if let PlanStatus::Infeasible(inf) = status {
            prop_assert!(inf.violation < 0.0 && inf.violation.is_finite());
            prop_assert!(inf.foot < n && inf.phase != Phase::PreSwing);
            prop_assert!(plan.x().iter().all(|v| v.is_finite()));
        }
    }

    #[test]
    fn authors_variant_is_feasible_for_the_corrected_problem(seed in any::<u64>()) {
        // The printed moment arm has a range containing the true one (PAPER-NOTES 2.6), so a
        // plan that satisfies the authors' rows satisfies the true cone too.
        let problem = common::random_problem(seed, 4);
        let settings = PlannerSettings { alpha_max: None, ..PlannerSettings::authors() };
        let mut planner = Planner::new(settings).unwrap();
        if planner.plan(&problem).unwrap().is_solved() {
            common::check_solved_plan(planner.climb_plan(), &problem, 300);
            // the printed f_s range contains the true one: the corrected problem is feasible
            // too, with a least-norm x no larger
            let x_typo = planner.climb_plan().x().norm();
            let mut exact = Planner::new(PlannerSettings::default()).unwrap();
            prop_assert!(exact.plan(&problem).unwrap().is_solved());
            prop_assert!(exact.climb_plan().x().norm() <= x_typo + 1e-9);
        }
    }
}

#[test]
fn random_problems_are_mostly_feasible_and_some_need_motion() {
    // keeps the property tests above honest: they must see solved plans with x != 0
    let mut planner = Planner::new(PlannerSettings::default()).unwrap();
    let (mut solved, mut moving) = (0, 0);
    for seed in 0..400 {
        let problem = common::random_problem(seed, 4 + (seed as usize % 3));
        if planner.plan(&problem).unwrap().is_solved() {
            solved += 1;
            if planner.climb_plan().x().norm() > 1e-9 {
                moving += 1;
            }
        }
    }
    eprintln!("solved {solved}, moving {moving}");
    assert!(solved > 150, "only {solved}/400 solved");
    assert!(moving > 20, "only {moving} solved plans with x != 0");
}

#[test]
fn gamma_star_minimises_the_largest_swing_offset() {
    for (t2, t3) in [(0.3, 0.1), (0.3, 0.15), (0.25, 0.25), (0.5, 0.05)] {
        let g_of = |gamma: f64| {
            (0..=2000)
                .map(|k| {
                    let t = t2 * k as f64 / 2000.0;
                    (0.5 * gamma * (t2 - t).powi(2) + t3 * (t2 - t) + 0.5 * t3 * t3).abs()
                })
                .fold(0.0, f64::max)
        };
        let g = gamma_star(t2, t3);
        assert!(g < 0.0);
        // root of 1/2 T2^2 g^2 + T3 (T2 + T3) g - 1/2 T3^2
        assert!((0.5 * t2 * t2 * g * g + t3 * (t2 + t3) * g - 0.5 * t3 * t3).abs() < 1e-14);
        let best = g_of(g);
        for dg in [-0.05, -0.01, 0.01, 0.05] {
            assert!(
                g_of(g + dg) >= best - 1e-9,
                "gamma* not optimal for {t2}, {t3}"
            );
        }
    }
    // PAPER-NOTES 2.5
    assert!((gamma_star(0.30, 0.10) + 1.0).abs() < 1e-12);
    assert!((gamma_star(0.30, 0.15) + 1.6514).abs() < 1e-4);
}

#[test]
fn margins_from_rows_match_the_generic_polynomial_margins() {
    // swing / post-swing margins of a nominal plan come from Proposition 1; a swing re-plan at
    // t_now = 0 with zero velocity computes them by exact polynomial minimisation of the same
    // kind of trajectory: for x = 0 plans both describe a CoM at rest at p_b.
    for seed in 0..50 {
        let mut problem = common::random_problem(seed, 4);
        problem.com_initial = problem.com_goal;
        let mut planner = Planner::new(PlannerSettings::default()).unwrap();
        if !planner.plan(&problem).unwrap().is_solved() || planner.climb_plan().x().norm() > 0.0 {
            continue;
        }
        let nominal: Vec<_> = (0..4)
            .map(|f| planner.climb_plan().margin(f, Phase::PostSwing))
            .collect();
        let mut re = Planner::new(PlannerSettings::default()).unwrap();
        let st = re
            .replan_swing(&problem, 0.0, problem.com_goal, nalgebra::Vector3::zeros())
            .unwrap();
        if st.is_solved() && re.climb_plan().x().norm() == 0.0 {
            for f in 0..4 {
                let (a, b) = (
                    nominal[f].unwrap(),
                    re.climb_plan().margin(f, Phase::PostSwing).unwrap(),
                );
                assert!((a - b).abs() < 1e-9, "foot {f}: {a} vs {b}");
            }
        }
    }
}
