//! Cross-checks against the shared `climb_core` implementations written independently by
//! another helper: the general dense and clarabel QP solvers on the planner's QP 15 / 24, the
//! weighted inverse of appendix 8.2 on the planned forces, and the friction pyramid.
#![allow(missing_docs)]

mod common;

use centroidal_planner::*;
use climb_core::qp::{ClarabelQpSolver, DenseQpSolver, QpProblem, QpSolver};
use nalgebra::{DMatrix, DVector, Vector3};
use std::ops::AddAssign;

fn core_problem(c: &Constraints<'_>) -> QpProblem {
    let m = c.d_x.len();
    let mut qp = QpProblem::new(3, 0, m);
    for (i, (row, off)) in c.d_x_rows.iter().zip(c.d_x).enumerate() {
        for k in 0..3 {
            qp.a_in[(i, k)] = row[k];
        }
        qp.b_in[i] = -off;
    }
    qp
}

#[test]
fn planner_qp_equals_climb_core_dense_and_clarabel() {
    let mut planner = Planner::new(PlannerSettings::default()).unwrap();
    let mut compared = 0;
    for seed in 0..150u64 {
        let problem = common::random_problem(5000 + seed, 4 + (seed as usize % 3));
        for replan in [false, true] {
            let status = if replan {
                let v = Vector3::new(0.02, 0.0, -0.01);
                planner.replan_swing(&problem, 0.3 * problem.durations.t2, problem.com_goal, v)
            } else {
                planner.plan(&problem)
            }
            .unwrap();
            let qp = core_problem(&planner.constraints());
            let n_in = qp.b_in.len();
            let mut dense = DenseQpSolver::new(3, 0, n_in);
            let mut xd = DVector::zeros(3);
            let od = dense.solve(&qp, &mut xd).unwrap();
            let mut xc = DVector::zeros(3);
            let oc = ClarabelQpSolver::new().solve(&qp, &mut xc).unwrap();
            let x = planner.climb_plan().x();
            let clamped_free = planner.climb_plan().alpha_clamped();
            assert!(!clamped_free);
            if status.is_solved() {
                assert!(
                    od.status.is_solved(),
                    "seed {seed}: core dense {:?}",
                    od.status
                );
                assert!((Vector3::new(xd[0], xd[1], xd[2]) - x).norm() < 1e-8 * (1.0 + x.norm()));
                if oc.status.is_solved() {
                    assert!(
                        (Vector3::new(xc[0], xc[1], xc[2]) - x).norm() < 1e-6 * (1.0 + x.norm())
                    );
                }
                compared += 1;
            } else if matches!(status, PlanStatus::Infeasible(_)) && !replan {
                assert!(
                    !od.status.is_solved(),
                    "seed {seed}: core dense solved an infeasible QP"
                );
            }
        }
    }
    assert!(compared > 100, "{compared}");
}

#[test]
fn planned_forces_equal_climb_core_weighted_inverse() {
    let mut planner = Planner::new(PlannerSettings::default()).unwrap();
    for seed in 0..40u64 {
        let problem = common::random_problem(9000 + seed, 4 + (seed as usize % 3));
        if !planner.plan(&problem).unwrap().is_solved() {
            continue;
        }
        let plan = planner.climb_plan();
        let (m, g) = (problem.mass, problem.gravity);
        for phase in [Phase::Swing, Phase::PostSwing] {
            let feet = plan.contact_set(phase);
            let n = feet.len();
            let mut a = DMatrix::zeros(6, 3 * n);
            let mut mus = Vec::new();
            let mut magnet = DVector::zeros(6);
            for (j, &f) in feet.iter().enumerate() {
                let (p, r) = plan.contact_pose(phase, f).unwrap();
                let px = p.cross_matrix() * r;
                a.view_mut((0, 3 * j), (3, 3)).copy_from(&px);
                a.view_mut((3, 3 * j), (3, 3)).copy_from(&r);
                mus.push(problem.feet[f].mu);
                let fm = r * Vector3::new(0.0, 0.0, -problem.feet[f].f_m);
                magnet.fixed_rows_mut::<3>(0).add_assign(&p.cross(&fm));
                magnet.fixed_rows_mut::<3>(3).add_assign(&fm);
            }
            let k = climb_core::cone::cone_weighted_inverse(&a, &mus).unwrap();
            let piece = plan.piece(phase);
            for s in [0.1, 0.5, 0.9] {
                let t = plan.piece_start(phase) + s * piece.duration();
                let (p, _, acc) = plan.com(t);
                // eq. 5 about the world origin: A f_c = [m p x (a - g) + L_dot; m (a - g)] - A f_m
                let mut b = DVector::zeros(6);
                b.fixed_rows_mut::<3>(0)
                    .copy_from(&(p.cross(&(acc - g)) * m + problem.angular_momentum_rate));
                b.fixed_rows_mut::<3>(3).copy_from(&((acc - g) * m));
                let f = &k * (b - &magnet);
                for (j, &foot) in feet.iter().enumerate() {
                    let mine = plan.contact_force(t, foot).unwrap();
                    let theirs = Vector3::new(f[3 * j], f[3 * j + 1], f[3 * j + 2]);
                    assert!(
                        (mine - theirs).norm() < 1e-8 * (1.0 + theirs.norm()),
                        "seed {seed} {phase} foot {foot}: {mine} vs {theirs}"
                    );
                }
            }
        }
    }
}

#[test]
fn friction_pyramid_equals_climb_core() {
    for mu in [0.1, 0.3, 0.5, 0.9, 1.4] {
        let core = climb_core::cone::friction_pyramid(mu).unwrap();
        let mine = friction_pyramid(mu);
        for r in 0..5 {
            for c in 0..3 {
                assert!((core[(r, c)] - mine[r][c]).abs() < 1e-15);
            }
        }
    }
}
