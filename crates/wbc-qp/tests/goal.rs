//! The goal IK on Magneto's start pose on the slope: the moved foot reaches its target, the
//! stance feet stay, nothing is NaN; an unreachable target is a status, not a panic.

mod common;

use climb_core::spatial::Se3;
use magneto_model::{Data, center_of_mass, forward_kinematics, frame_placement};
use nalgebra::Vector3;
use wbc_qp::{GoalIk, GoalSettings};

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
        .solve(&model, &frames, &targets, &r_wb, &q, &q, true)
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
        .solve(&model, &frames, &targets, &r_wb, &q, &q, false)
        .unwrap();
    assert!(!status.converged);
    assert!(status.position_error.is_finite() && status.position_error > 0.5);
    assert!(ik.q().iter().all(|x| x.is_finite()));
    // Wrong sizes are errors.
    assert!(
        ik.solve(&model, &frames, &targets[..2], &r_wb, &q, &q, true)
            .is_err()
    );
    let bad = GoalSettings {
        damping: -1.0,
        ..GoalSettings::default()
    };
    assert!(GoalIk::new(&model, bad).is_err());
}
