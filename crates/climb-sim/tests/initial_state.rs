//! The simulator's state is valid right after `new()` (issue 15, point 7): foot poses are the
//! forward kinematics of the initial configuration and the sensors describe it (feet seated on
//! the slope are in contact), before any step; `set_state` refreshes both.
#![allow(missing_docs)]

use climb_sim::magneto_model::nalgebra::DVector;
use climb_sim::magneto_model::{Data, Model, RobotSpec, forward_kinematics};
use climb_sim::{Scene, SensorNoise, SimSettings, Simulator};

fn magneto() -> (Model, RobotSpec) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/magneto.urdf");
    let model = Model::from_urdf_file(path).unwrap();
    let spec = RobotSpec::magneto(&model).unwrap();
    (model, spec)
}

/// Foot poses from an independent forward-kinematics pass at `q`.
fn fk_feet(sim: &Simulator, q: &DVector<f64>) -> Vec<climb_sim::climb_core::spatial::Se3> {
    let mut data = Data::new(sim.model());
    forward_kinematics(sim.model(), &mut data, q).unwrap();
    sim.spec().feet.iter().map(|f| data.oMf[f.frame]).collect()
}

#[test]
fn foot_poses_and_sensors_are_valid_after_new() {
    let (model, spec) = magneto();
    let settings = SimSettings {
        // Noise is on, but the readings before the first step are exact.
        noise: SensorNoise {
            joint_position: 0.01,
            base_position: 0.01,
            ..SensorNoise::default()
        },
        ..SimSettings::default()
    };
    let scene = Scene::try_from_spec(Scene::slope()).unwrap();
    let sim = Simulator::new(model, spec, scene, settings).unwrap();
    let want = fk_feet(&sim, sim.q());
    for (k, x) in want.iter().enumerate() {
        let got = sim.foot_pose(k);
        assert!((got.translation - x.translation).amax() < 1e-12, "foot {k}");
        assert!((got.rotation - x.rotation).amax() < 1e-12, "foot {k}");
        // Not the origin (the value before issue 15).
        assert!(got.translation.norm() > 0.05, "foot {k}");
    }
    let s = sim.sensors();
    assert_eq!(s.step, 0);
    assert_eq!(&s.q, sim.q(), "exact readings before the first step");
    assert!((s.base_pose.translation.x - sim.q()[0]).abs() < 1e-15);
    // The slope scene seats the feet on the panel: every foot touches it.
    for (k, f) in s.feet.iter().enumerate() {
        assert!(f.in_contact, "foot {k}: {f:?}");
        assert!(f.active_points > 0 && f.panel.is_some(), "foot {k}");
        let flag = SimSettings::default().contact_flag_distance;
        assert!(f.gap.abs() < flag, "foot {k}: gap {}", f.gap);
        // No contact force has acted yet; the magnets of the slope scene are on.
        assert_eq!(f.contact_wrench_C.linear.norm(), 0.0);
        assert!(f.magnet_pull > 0.0, "foot {k}");
    }
}

#[test]
fn the_first_step_sees_the_state_new_reported() {
    let (model, spec) = magneto();
    let scene = Scene::try_from_spec(Scene::slope()).unwrap();
    let mut sim = Simulator::new(model, spec, scene, SimSettings::default()).unwrap();
    let before: Vec<_> = (0..4).map(|k| sim.foot_pose(k)).collect();
    let flags: Vec<bool> = sim.sensors().feet.iter().map(|f| f.in_contact).collect();
    sim.step1().unwrap();
    for (k, x) in before.iter().enumerate() {
        assert_eq!(sim.foot_pose(k), *x, "foot {k}");
        assert_eq!(sim.sensors().feet[k].in_contact, flags[k], "foot {k}");
    }
}

#[test]
fn set_state_refreshes_poses_and_sensors() {
    let (model, spec) = magneto();
    let scene = Scene::try_from_spec(Scene::slope()).unwrap();
    let mut sim = Simulator::new(model, spec, scene, SimSettings::default()).unwrap();
    let mut hold = sim.pd_hold_here(20.0, 3.0);
    for _ in 0..20 {
        sim.step_with(&mut hold).unwrap();
    }
    // Lift the robot 0.2 m off the slope along its normal: no foot touches any more.
    let n = sim.scene().panels[sim.sensors().feet[0].panel.unwrap()].normal();
    let mut q = sim.q().clone();
    for k in 0..3 {
        q[k] += 0.2 * n[k];
    }
    let v = DVector::zeros(sim.model().nv);
    sim.set_state(&q, &v).unwrap();
    let want = fk_feet(&sim, &q);
    for (k, x) in want.iter().enumerate() {
        assert!((sim.foot_pose(k).translation - x.translation).amax() < 1e-12);
        let f = &sim.sensors().feet[k];
        assert!(!f.in_contact && f.active_points == 0, "foot {k}: {f:?}");
        assert_eq!(
            f.contact_wrench_C.linear.norm(),
            0.0,
            "forces of the old state are gone"
        );
    }
}
