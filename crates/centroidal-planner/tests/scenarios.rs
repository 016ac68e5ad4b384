//! The paper's scenarios (section 6.1): the 1 rad flat slope with the poor AR foot and the
//! hexagonal column (non-coplanar), each foot in the paper's order, from
//! `assets/steps/*.json` (written by `slip-bench steps` from the simulator's settled state).
#![allow(missing_docs)]

mod common;

use centroidal_planner::*;

const ORDER: [&str; 4] = ["AR", "BL", "BR", "AL"]; // left-bottom, right-top, left-top, right-bottom

fn plan(problem: &StepProblem, settings: PlannerSettings) -> (PlanStatus, ClimbPlan, usize) {
    let mut planner = Planner::new(settings).unwrap();
    let status = planner.plan(problem).unwrap();
    let rows = planner.constraints().d_x.len();
    (status, planner.climb_plan().clone(), rows)
}

#[test]
fn flat_slope_steps_are_feasible_in_every_variant() {
    for foot in ORDER {
        let problem = common::load_step(&format!("flat_slope_{foot}"));
        assert_eq!(problem.feet[problem.swing_foot].name, foot);
        let (status, p, rows) = plan(&problem, PlannerSettings::default());
        assert!(status.is_solved(), "{foot}: {status:?}");
        assert_eq!(rows, 70, "paper's 70 rows");
        common::check_solved_plan(&p, &problem, 1000);
        // the pre-swing phase (not constrained by the paper) is verified as well
        assert!(
            p.min_margin(Phase::PreSwing).unwrap() > 0.0,
            "{foot} pre-swing"
        );
        let (status, p, rows) = plan(&problem, PlannerSettings::authors());
        assert!(status.is_solved(), "{foot} authors: {status:?}");
        assert_eq!(
            rows, 85,
            "authors' 85 rows (vertex of f_s inside the swing)"
        );
        common::check_solved_plan(&p, &problem, 1000);
    }
}

#[test]
fn flat_slope_only_the_br_step_moves_as_in_the_authors_runs() {
    // PAPER-NOTES 2.7: in the authors' flat-slope runs 3 of 4 steps return x = 0, only BR is
    // active.
    for foot in ORDER {
        let problem = common::load_step(&format!("flat_slope_{foot}"));
        let (_, p, _) = plan(&problem, PlannerSettings::default());
        assert_eq!(p.x().norm() > 0.0, foot == "BR", "{foot}: x = {:?}", p.x());
    }
}

#[test]
fn hexagonal_column_steps_are_feasible_on_non_coplanar_faces() {
    for foot in ORDER {
        let problem = common::load_step(&format!("hexagonal_{foot}"));
        // non-coplanar: the two faces have different normals
        let n0 = problem.feet[0].R_WC.column(2).into_owned();
        assert!(problem.feet.iter().any(|f| f.R_WC.column(2).dot(&n0) < 0.6));
        let (status, p, rows) = plan(&problem, PlannerSettings::default());
        assert!(status.is_solved(), "{foot}: {status:?}");
        assert_eq!(rows, 70);
        common::check_solved_plan(&p, &problem, 1000);
        // The authors' variant clamps alpha at 1.2 m/s^2 (PAPER-NOTES 2): the bottom steps
        // need alpha near 2.9, so the clamped plan is reported infeasible; the static top
        // steps are unaffected.
        let (status, _, _) = plan(&problem, PlannerSettings::authors());
        assert_eq!(
            status.is_solved(),
            p.x().norm() == 0.0,
            "{foot} authors: {status:?}"
        );
        // The pre-swing phase, which the paper assumes safe, is verified and reported: the
        // bottom steps (AR, AL) unload their three-foot swing stance by accelerating the CoM
        // (x != 0), and the pre-swing piece that builds that velocity from rest leaves the
        // friction cones of two stance feet (docs/planner.md section 4); the static top steps
        // keep every pre-swing margin positive.
        let (_, p, _) = plan(&problem, PlannerSettings::default());
        let pre = p.min_margin(Phase::PreSwing).unwrap();
        assert!(pre.is_finite());
        if p.x().norm() == 0.0 {
            assert!(pre > 0.0, "{foot}: static plan with pre-swing margin {pre}");
        }
        // the authors' controller mass (PAPER-NOTES 1) is lighter: feasible as well
        let mut light = problem.clone();
        light.mass = 5.78357;
        let (status, p, _) = plan(&light, PlannerSettings::default());
        assert!(status.is_solved(), "{foot} at 5.78 kg: {status:?}");
        common::check_solved_plan(&p, &light, 1000);
    }
}

/// The smallest common scale of every foot's `mu` at which the step is still feasible
/// (bisection to 1e-4; feasibility is monotone in `mu` because the pyramids only grow).
fn mu_scale_threshold(problem: &StepProblem) -> f64 {
    let mut planner = Planner::new(PlannerSettings::default()).unwrap();
    let mut scaled = problem.clone();
    let mut solved_at = |s: f64| {
        for (f, g) in scaled.feet.iter_mut().zip(&problem.feet) {
            f.mu = g.mu * s;
        }
        planner.plan(&scaled).unwrap().is_solved()
    };
    let (mut lo, mut hi) = (0.2, 1.0);
    assert!(solved_at(hi) && !solved_at(lo));
    while hi - lo > 1e-4 {
        let mid = 0.5 * (lo + hi);
        if solved_at(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

#[test]
fn friction_reserve_of_each_paper_step() {
    // How much lower every mu could be before the planner reports the step infeasible
    // (docs/planner.md section 4): the hexagonal bottom steps are the paper's hardest, within a
    // few percent of the friction limit at the URDF mass; the others keep a large reserve.
    for scenario in ["flat_slope", "hexagonal"] {
        for foot in ORDER {
            let problem = common::load_step(&format!("{scenario}_{foot}"));
            let s = mu_scale_threshold(&problem);
            println!("{scenario} {foot}: feasible down to mu x {s:.4}");
            if scenario == "hexagonal" && (foot == "AR" || foot == "AL") {
                assert!((0.9..1.0).contains(&s), "{scenario} {foot}: {s}");
            } else {
                assert!(s < 0.9, "{scenario} {foot}: {s}");
            }
            // just below the threshold the failure is typed, names a stance foot, and is finite
            let mut p = problem.clone();
            for f in &mut p.feet {
                f.mu *= s - 2e-4;
            }
            let (status, plan_below, _) = plan(&p, PlannerSettings::default());
            let PlanStatus::Infeasible(inf) = status else {
                panic!("{scenario} {foot} below its threshold: {status:?}");
            };
            assert!(inf.violation < 0.0 && inf.violation.is_finite());
            assert!(inf.foot != p.swing_foot || inf.phase == Phase::PostSwing);
            assert!(plan_below.x().iter().all(|v| v.is_finite()));
        }
    }
}

#[test]
fn lowering_mu_makes_a_step_infeasible_and_names_the_foot() {
    // W = diag(1/mu^2, 1/mu^2, 1) (appendix 8.2) moves tangential load away from a slippery
    // foot: lowering only AR's mu keeps the BR step feasible...
    let mut problem = common::load_step("flat_slope_BR");
    let ar = problem.foot_index("AR").unwrap();
    problem.feet[ar].mu = 0.05;
    assert!(plan(&problem, PlannerSettings::default()).0.is_solved());
    // ...lowering every mu does not: the first infeasible mu is reported with foot and phase
    let mut problem = common::load_step("flat_slope_BR");
    let mut found = None;
    for k in 0..80 {
        let scale = 0.95f64.powi(k);
        for (f, g) in problem
            .feet
            .iter_mut()
            .zip(common::load_step("flat_slope_BR").feet)
        {
            f.mu = g.mu * scale;
        }
        let (status, p, _) = plan(&problem, PlannerSettings::default());
        assert!(p.x().iter().all(|v| v.is_finite()), "never a NaN plan");
        if let PlanStatus::Infeasible(inf) = status {
            found = Some((scale, inf));
            break;
        }
    }
    let (scale, inf) = found.expect("lower friction makes the step infeasible");
    assert!(scale < 1.0);
    assert!(inf.violation < 0.0 && inf.violation.is_finite());
    assert!(
        inf.phase != Phase::PreSwing && inf.foot != problem.swing_foot
            || inf.phase == Phase::PostSwing
    );
    println!(
        "flat_slope_BR infeasible at mu x {scale:.3}: {} in {}",
        problem.feet[inf.foot].name, inf.phase
    );
}

#[test]
fn alpha_clamp_changes_only_when_active_and_margins_follow() {
    let problem = common::load_step("flat_slope_BR");
    let (_, free, _) = plan(&problem, PlannerSettings::default());
    let alpha = free.alpha();
    assert!(alpha > 0.1);
    let settings = PlannerSettings {
        alpha_max: Some(0.5 * alpha),
        ..PlannerSettings::default()
    };
    let (status, p, _) = plan(&problem, settings);
    assert!(p.alpha_clamped());
    assert!((p.alpha() - 0.5 * alpha).abs() < 1e-12);
    assert!((p.beta() - p.alpha() / p.gamma()).abs() < 1e-12);
    // the clamp shrinks x below the least-norm feasible point: an active row is violated and
    // reported (the authors use the clamped plan anyway)
    assert!(matches!(status, PlanStatus::Infeasible(_)), "{status:?}");
}

#[test]
fn print_scenario_table() {
    // `cargo test -p centroidal-planner --test scenarios print_scenario_table -- --nocapture`
    // prints the numbers recorded in docs/planner.md
    for scenario in ["flat_slope", "hexagonal"] {
        for foot in ORDER {
            let problem = common::load_step(&format!("{scenario}_{foot}"));
            let (status, p, _) = plan(&problem, PlannerSettings::default());
            let margins: Vec<String> = problem
                .feet
                .iter()
                .enumerate()
                .map(|(i, f)| {
                    let m = |ph| {
                        p.margin(i, ph)
                            .map_or("-".to_string(), |v: f64| format!("{v:.2}"))
                    };
                    format!(
                        "{} {}/{}/{}",
                        f.name,
                        m(Phase::PreSwing),
                        m(Phase::Swing),
                        m(Phase::PostSwing)
                    )
                })
                .collect();
            println!(
                "| {scenario} | {foot} | {} | {:.4} | {:.4} | [{:.3}, {:.3}, {:.3}] | {} |",
                if status.is_solved() {
                    "solved".to_string()
                } else {
                    format!("{status:?}")
                },
                p.alpha(),
                p.beta(),
                p.d()[0],
                p.d()[1],
                p.d()[2],
                margins.join("; ")
            );
        }
    }
}

/// Every row of `D_x` of a nominal plan names its block through `Constraints::tag`: the five
/// pyramid rows of each (phase, foot, sample) are those of one force, and that force is the
/// planned contact force at the time the sample stands for (Proposition 1's extremes of `f_s`
/// in swing: an end or the vertex; the post-swing samples `f_f = 0` and `T3^2`: the end and the
/// start of the phase), read from the trajectory by `ClimbPlan::contact_force`.
#[test]
fn row_tags_name_the_blocks_of_the_planned_forces() {
    use std::collections::BTreeMap;
    for scenario in ["flat_slope", "hexagonal"] {
        for foot in ORDER {
            let problem = common::load_step(&format!("{scenario}_{foot}"));
            let mut planner = Planner::new(PlannerSettings::default()).unwrap();
            assert!(planner.plan(&problem).unwrap().is_solved());
            let plan = planner.climb_plan().clone();
            let c = planner.constraints();
            let x = plan.x();
            let mut blocks: BTreeMap<(usize, u8, usize), [Option<f64>; 5]> = BTreeMap::new();
            assert_eq!(c.tags().count(), c.len());
            for (i, (row, off)) in c.d_x_rows.iter().zip(c.d_x).enumerate() {
                let t = c.tag(i).unwrap();
                let v = row[0] * x[0] + row[1] * x[1] + row[2] * x[2] + off;
                let slot = &mut blocks
                    .entry((t.phase.index(), t.sample, t.foot))
                    .or_insert([None; 5])[t.cone_row as usize];
                assert!(slot.is_none(), "row {i}: tag {t:?} given twice");
                *slot = Some(v);
            }
            assert!(c.tag(c.len()).is_none());
            // swing: f_s(t) = gamma (T2 - t)^2 + T3 (T3 + 2 T2 - 2 t), its extremes on [0, T2]
            let d = problem.durations;
            let g = plan.gamma();
            let fs = |t: f64| g * (d.t2 - t).powi(2) + d.t3 * (d.t3 + 2.0 * d.t2 - 2.0 * t);
            let mut cand = vec![0.0, d.t2];
            let vertex = d.t2 + d.t3 / g;
            if vertex > 0.0 && vertex < d.t2 {
                cand.push(vertex);
            }
            let by = |want_max: bool| {
                *cand
                    .iter()
                    .max_by(|a, b| {
                        let (fa, fb) = (fs(**a), fs(**b));
                        if want_max {
                            fa.total_cmp(&fb)
                        } else {
                            fb.total_cmp(&fa)
                        }
                    })
                    .unwrap()
            };
            let times = |phase: usize, sample: u8| match (phase, sample) {
                (1, 0) => d.t1 + by(false),
                (1, _) => d.t1 + by(true),
                (2, 0) => d.t1 + d.t2 + d.t3,
                _ => d.t1 + d.t2,
            };
            assert_eq!(blocks.len(), 3 * 2 + 4 * 2, "{scenario} {foot}");
            for (&(phase, sample, f), rows) in &blocks {
                let v: Vec<f64> = rows.iter().map(|r| r.expect("all five rows")).collect();
                let mt = problem.feet[f].mu * std::f64::consts::FRAC_1_SQRT_2;
                let force = nalgebra::Vector3::new(0.5 * (v[1] - v[2]), 0.5 * (v[3] - v[4]), v[0]);
                let scale = 1.0 + force.norm();
                assert!((v[1] + v[2] - 2.0 * mt * v[0]).abs() < 1e-9 * scale);
                assert!((v[3] + v[4] - 2.0 * mt * v[0]).abs() < 1e-9 * scale);
                let t = times(phase, sample);
                // the post-swing start is shared with the swing end: read it inside the phase
                let t = if phase == 2 && sample == 1 {
                    t + 1e-12
                } else {
                    t
                };
                let planned = plan.contact_force(t, f).expect("foot in contact");
                assert!(
                    (planned - force).norm() < 1e-7 * scale,
                    "{scenario} {foot}: phase {phase} sample {sample} foot {f}: {force} vs {planned}"
                );
            }
        }
    }
}
