//! Joint position limits as constraints (in the same impulse solve), torque limits, and magnets
//! switched by a controller through the `Command`.

mod common;

use climb_sim::{Command, Controller, JointPdHold, Scene, SimError, SimSettings, Simulator};
use common::magneto_model;
use nalgebra::DVector;

fn free_sim(settings: SimSettings) -> Simulator {
    let (model, spec) = magneto_model();
    let mut scene = Scene::flat_ground(0.1);
    scene.panels[0].center = [100.0, 100.0, -100.0];
    scene.gravity = [0.0, 0.0, 0.0];
    Simulator::new(model, spec, Scene::try_from_spec(scene).unwrap(), settings).unwrap()
}

#[test]
fn a_joint_driven_into_its_limit_stops_there_without_drift() {
    let mut sim = free_sim(SimSettings::default());
    let model = sim.model().clone();
    let j = model.joint_id("AL_tibia_joint").unwrap();
    let (iq, iv) = (model.joints[j].idx_q, model.joints[j].idx_v);
    let upper = model.upper_position_limit[iq];
    let k = sim.spec().actuated.iter().position(|&a| a == j).unwrap();
    // 100 N m requested: clamped to the 5 N m torque limit.
    let mut tau = DVector::zeros(12);
    tau[k] = 100.0;
    // Start 1 rad away from the limit.
    let mut q0 = sim.q().clone();
    q0[iq] = upper - 1.0;
    sim.set_state(&q0, &DVector::zeros(model.nv)).unwrap();
    let mut worst: f64 = f64::NEG_INFINITY;
    let mut reached = None;
    for step in 0..2000 {
        sim.step1().unwrap();
        sim.step2(&tau).unwrap();
        let q = sim.q()[iq];
        worst = worst.max(q - upper);
        if reached.is_none() && q > upper - 1e-6 {
            reached = Some(step);
        }
    }
    let reached = reached.expect("the joint reaches its upper limit");
    assert!(reached > 10);
    println!(
        "reached the limit at step {reached}; worst overshoot {worst:.2e} rad, final velocity {:.2e}",
        sim.v()[iv]
    );
    assert!(worst < 1e-9, "limit violated by {worst} rad");
    assert!(sim.v()[iv].abs() < 1e-9);
    assert!(sim.contact_residual() < 1e-9);
    // The clamp: from rest, 5 N m (not 100) accelerates the joint; compare one step with 5 N m.
    let mut a = free_sim(SimSettings::default());
    let mut b = free_sim(SimSettings::default());
    a.set_state(&q0, &DVector::zeros(model.nv)).unwrap();
    b.set_state(&q0, &DVector::zeros(model.nv)).unwrap();
    let mut t5 = DVector::zeros(12);
    t5[k] = 5.0;
    a.step1().unwrap();
    a.step2(&tau).unwrap();
    b.step1().unwrap();
    b.step2(&t5).unwrap();
    assert_eq!(a.v(), b.v());
    assert!(a.v()[iv] > 0.0);
}

/// Holds the joints and switches every magnet off at `off_step`.
struct SwitchOff {
    pd: JointPdHold,
    off_step: u64,
}

impl Controller for SwitchOff {
    fn control(
        &mut self,
        sensors: &climb_sim::Sensors,
        command: &mut Command,
    ) -> Result<(), SimError> {
        self.pd.control(sensors, command)?;
        if sensors.step >= self.off_step {
            command.magnet_on.iter_mut().for_each(|m| *m = false);
        }
        Ok(())
    }
}

#[test]
fn magnets_switched_by_the_controller() {
    let (model, spec) = magneto_model();
    let scene = Scene::try_from_spec(Scene::slope()).unwrap();
    let mut sim = Simulator::new(model, spec, scene, SimSettings::default()).unwrap();
    let mut ctrl = SwitchOff {
        pd: sim.pd_hold_here(20.0, 3.0),
        off_step: 300,
    };
    for _ in 0..300 {
        sim.step_with(&mut ctrl).unwrap();
    }
    assert!(sim.sensors().feet.iter().all(|f| f.magnet_pull > 69.0));
    let p0 = common::base_p(&sim);
    for _ in 0..500 {
        if sim.step_with(&mut ctrl).is_err() {
            break;
        }
    }
    assert!(sim.sensors().feet.iter().all(|f| f.magnet_pull == 0.0));
    assert!((0..4).all(|k| !sim.foot_params(k).unwrap().magnet_on));
    assert!(
        (common::base_p(&sim) - p0).norm() > 0.05,
        "slides once the magnets are off"
    );
}
