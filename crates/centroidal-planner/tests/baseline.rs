//! The direct-transcription baseline (Ponton et al. 2018 style) on the paper's scenarios:
//! converged, dynamics exact, the same friction pyramid, the boundary conditions.
#![allow(missing_docs)]

mod common;

use centroidal_planner::baseline::{self, BaselineSettings, BaselineStatus};

#[test]
fn baseline_solves_the_flat_slope_at_both_time_steps() {
    for foot in ["AR", "BR"] {
        let problem = common::load_step(&format!("flat_slope_{foot}"));
        for dt in [0.05, 0.01] {
            let out = baseline::solve(
                &problem,
                &BaselineSettings {
                    dt,
                    ..Default::default()
                },
            )
            .unwrap();
            assert_eq!(out.status, BaselineStatus::Solved, "{foot} dt {dt}");
            assert!(
                out.angular_residual < 1e-6,
                "{foot} dt {dt}: {}",
                out.angular_residual
            );
            assert!(out.min_margin > -1e-6, "{foot} dt {dt}: {}", out.min_margin);
            assert!((out.com[0] - problem.com_initial).norm() < 1e-9);
            assert!((out.com.last().unwrap() - problem.com_goal).norm() < 1e-9);
            // linear momentum: sum of reactions = m (a - g) at an interior step
            let k = out.t.len() / 2;
            let dtk = out.t[1] - out.t[0];
            let a = (out.com[k + 1] - out.com[k] * 2.0 + out.com[k - 1]) / (dtk * dtk);
            let mut f = nalgebra::Vector3::zeros();
            for (i, fc) in &out.forces[k] {
                let foot = &problem.feet[*i];
                f += foot.R_WC * (fc + nalgebra::Vector3::new(0.0, 0.0, -foot.f_m));
            }
            assert!((f - (a - problem.gravity) * problem.mass).norm() < 1e-6);
        }
    }
}

#[test]
fn baseline_rejects_bad_dt() {
    let problem = common::load_step("flat_slope_AR");
    assert!(
        baseline::solve(
            &problem,
            &BaselineSettings {
                dt: 0.0,
                ..Default::default()
            }
        )
        .is_err()
    );
}

#[test]
fn baseline_on_the_hexagonal_column() {
    // the baseline distributes forces freely (no weighted inverse): it also finds the bottom-
    // foot steps that the planner reports infeasible at 6.179 kg (docs/planner.md)
    for foot in ["AR", "BL"] {
        let problem = common::load_step(&format!("hexagonal_{foot}"));
        let out = baseline::solve(
            &problem,
            &BaselineSettings {
                dt: 0.05,
                ..Default::default()
            },
        )
        .unwrap();
        println!(
            "hexagonal {foot}: {:?} after {} linearisations, {} variables, min margin {:.3} N",
            out.status, out.iterations, out.variables, out.min_margin
        );
        assert_eq!(out.status, BaselineStatus::Solved, "{foot}");
        assert!(out.angular_residual < 1e-6);
        assert!(out.min_margin > -1e-6);
    }
}
