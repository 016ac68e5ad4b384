//! The goal IK on Magneto's start pose on the slope: the moved foot reaches its target, the
//! stance feet stay, nothing is NaN; an unreachable target is a status, not a panic.

mod common;

use climb_core::spatial::Se3;
use magneto_model::{Data, center_of_mass, forward_kinematics, frame_placement};
use nalgebra::Vector3;
use wbc_qp::{BaseMotion, GoalIk, GoalSettings};

fn start() -> (
    magneto_model::Model,
    Vec<usize>,
    nalgebra::DVector<f64>,
    Vec<Se3>,
) {
    let sim = common::sim(climb_sim::Scene::slope());
    let model = sim.model().clone();
    let frames: Vec<usize> = sim.spec().feet.iter().map(|f| f.frame).collect();
    let q = sim.q().clone();
    let mut data = Data::new(&model);
    forward_kinematics(&model, &mut data, &q).unwrap();
    let poses = frames.iter().map(|&f| *frame_placement(&data, f)).collect();
    (model, frames, q, poses)
}

#[test]
fn moved_foot_reaches_its_target_and_the_stance_feet_stay() {
    let (model, frames, q, poses) = start();
    let mut ik = GoalIk::new(&model, GoalSettings::default()).unwrap();
    let up = Vector3::new(-(1f64.cos()), 0.0, 1f64.sin()); // up the 1 rad slope
    let mut targets = poses.clone();
    targets[1].translation += 0.1 * up; // AR
    let r_wb = *common::base_rotation(&q).to_rotation_matrix().matrix();
    let status = ik
        .solve(&model, &frames, &targets, &r_wb, &q, &q, BaseMotion::Free)
        .unwrap();
    assert!(status.converged, "{status:?}");
    let mut data = Data::new(&model);
    forward_kinematics(&model, &mut data, ik.q()).unwrap();
    for (k, &f) in frames.iter().enumerate() {
        let p = frame_placement(&data, f).translation;
        assert!((p - targets[k].translation).norm() < 1e-4, "foot {k}");
    }
    // The base followed: the CoM moved up the slope by a fraction of the step.
    let c0 = center_of_mass(&model, &mut Data::new(&model), &q).unwrap();
    let c1 = center_of_mass(&model, &mut Data::new(&model), ik.q()).unwrap();
    let along = (c1 - c0).dot(&up);
    assert!(
        along > 0.01 && along < 0.06,
        "CoM moved {along} m up the slope"
    );
    assert!(ik.q().iter().all(|x| x.is_finite()));
}

#[test]
fn unreachable_target_is_reported_not_a_panic() {
    let (model, frames, q, poses) = start();
    let mut ik = GoalIk::new(&model, GoalSettings::default()).unwrap();
    let mut targets = poses;
    targets[0].translation += Vector3::new(0.0, 0.0, 2.0);
    let r_wb = *common::base_rotation(&q).to_rotation_matrix().matrix();
    let status = ik
        .solve(&model, &frames, &targets, &r_wb, &q, &q, BaseMotion::Fixed)
        .unwrap();
    assert!(!status.converged);
    assert!(status.position_error.is_finite() && status.position_error > 0.5);
    assert!(ik.q().iter().all(|x| x.is_finite()));
    // Wrong sizes are errors.
    assert!(
        ik.solve(
            &model,
            &frames,
            &targets[..2],
            &r_wb,
            &q,
            &q,
            BaseMotion::Free
        )
        .is_err()
    );
    let bad = GoalSettings {
        damping: -1.0,
        ..GoalSettings::default()
    };
    assert!(GoalIk::new(&model, bad).is_err());
}

/// On the column (pads seated, the authors' start pose) the tilt gimbals sit at 0.37-0.40 rad
/// against their 0.419 rad limits. A goal whose joints must stay 0.06 rad inside them cannot
/// meet the feet with the base fixed, and does with the base free to turn
/// (`BaseMotion::Turn`): every foot at its target (to 0.2 mm; with the base fixed up to 1.9
/// mm and 3.4 deg off),
/// every joint inside its bounds, the base origin where it was put and its orientation turned
/// (2.2 deg). A negative margin is a typed error.
#[test]
fn a_turning_base_meets_the_feet_with_every_joint_inside_its_margin() {
    let mut scene = climb_sim::Scene::hexagonal_column();
    scene.initial.as_mut().unwrap().seat_pads = true;
    let sim = common::sim_with(scene, common::Rig::Climbing);
    let model = sim.model().clone();
    let spec = sim.spec().clone();
    let frames: Vec<usize> = spec.feet.iter().map(|f| f.frame).collect();
    let q = sim.q().clone();
    let nf = frames.len();
    let poses: Vec<Se3> = (0..nf).map(|k| sim.foot_pose(k)).collect();
    let r_wb = *common::base_rotation(&q).to_rotation_matrix().matrix();
    // AR's first column step: 0.07 m up the column, in AR's face; the base shifts a quarter.
    let ar = sim.foot_index("AR").unwrap();
    let n = common::panel_normal(&sim, ar);
    let up = r_wb * Vector3::new(-0.07, 0.0, 0.0);
    let dp = up - n * n.dot(&up);
    let mut targets = poses.clone();
    targets[ar].translation += dp;
    let mut q_shift = q.clone();
    for i in 0..3 {
        q_shift[i] += dp[i] / nf as f64;
    }
    let margin = 0.06;
    let settings = GoalSettings {
        limit_margin: margin,
        ..GoalSettings::default()
    };
    let inside = |g: &nalgebra::DVector<f64>| {
        (7..model.nq).all(|i| {
            let (lo, hi) = (model.lower_position_limit[i], model.upper_position_limit[i]);
            !(lo.is_finite() && hi.is_finite())
                || (g[i] >= lo + margin - 1e-12 && g[i] <= hi - margin + 1e-12)
        })
    };
    let mut ik = GoalIk::new(&model, settings).unwrap();
    let solve = |ik: &mut GoalIk, base| {
        ik.solve(&model, &frames, &targets, &r_wb, &q_shift, &q, base)
            .unwrap()
    };
    let fixed = solve(&mut ik, BaseMotion::Fixed);
    assert!(!fixed.converged, "{fixed:?}");
    assert!(fixed.orientation_error > 0.03, "{fixed:?}");
    assert!(inside(ik.q()));
    let turned = solve(&mut ik, BaseMotion::Turn);
    // The feet within 0.2 mm: the orientation weight's pull back towards the start
    // orientation leaves `w_o / w_f` of the turn in them (0.11 mm for this 2.2 deg turn).
    assert!(!turned.numerical_failure, "{turned:?}");
    assert!(turned.position_error < 2e-4, "{turned:?}");
    assert!(turned.orientation_error < 1e-4, "{turned:?}");
    let g = ik.q().clone();
    assert!(inside(&g));
    for i in 0..3 {
        assert!((g[i] - q_shift[i]).abs() < 1e-12, "base origin moved");
    }
    let turn = common::base_rotation(&g).angle_to(&common::base_rotation(&q));
    println!(
        "fixed {fixed:?}\nturned {turned:?}, base turned {:.2} deg",
        turn.to_degrees()
    );
    assert!(turn > 0.5f64.to_radians() && turn < 0.2, "turn {turn} rad");
    let mut data = Data::new(&model);
    forward_kinematics(&model, &mut data, &g).unwrap();
    for (k, &f) in frames.iter().enumerate() {
        let p = frame_placement(&data, f).translation;
        assert!((p - targets[k].translation).norm() < 2e-4, "foot {k}");
    }
    // The margin is checked.
    let bad = GoalSettings {
        limit_margin: -0.01,
        ..GoalSettings::default()
    };
    let e = GoalIk::new(&model, bad).unwrap_err();
    assert!(e.to_string().contains("goal.limit_margin"), "{e}");
}
