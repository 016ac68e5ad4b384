//! Shared fixtures of the simulator tests.
#![allow(dead_code)]

use climb_sim::{Scene, SceneSpec, SimSettings, Simulator};
use magneto_model::{Model, RobotSpec, UrdfOptions};
use nalgebra::{DVector, UnitQuaternion, Vector3};

pub fn box_model() -> (Model, RobotSpec) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/box.urdf");
    let model = Model::from_urdf_file_with(path, &UrdfOptions::default()).unwrap();
    let spec = RobotSpec::new(&model, &[], &[("pad", "pad")]).unwrap();
    (model, spec)
}

pub fn magneto_model() -> (Model, RobotSpec) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/magneto.urdf");
    let model = Model::from_urdf_file(path).unwrap();
    let spec = RobotSpec::magneto(&model).unwrap();
    (model, spec)
}

/// A box simulator in `scene`, its pad seated on panel 0 with the box rotated by `rot`.
pub fn box_sim(scene: SceneSpec, rot: UnitQuaternion<f64>, mu: f64, f_m: f64) -> Simulator {
    let (model, spec) = box_model();
    let scene = Scene::try_from_spec(scene).unwrap();
    let settings = SimSettings {
        pad_radius: 0.08,
        ..SimSettings::default()
    };
    let panel = scene.panels[0].clone();
    let mut sim = Simulator::new(model, spec, scene, settings).unwrap();
    sim.set_foot_params(0, mu, f_m).unwrap();
    sim.set_magnet(0, f_m > 0.0).unwrap();
    // Pad centre on the panel centre: box centre 0.1 m along the pad normal.
    let z_pad = rot * Vector3::z();
    let p = panel.p_WP + z_pad * 0.1;
    let mut q = DVector::zeros(7);
    q[0] = p.x;
    q[1] = p.y;
    q[2] = p.z;
    q[3] = rot.i;
    q[4] = rot.j;
    q[5] = rot.k;
    q[6] = rot.w;
    sim.set_state(&q, &DVector::zeros(6)).unwrap();
    sim
}

/// Runs `n` steps with zero torque.
pub fn run_passive(sim: &mut Simulator, n: usize) {
    let tau = DVector::zeros(sim.spec().actuated.len());
    for _ in 0..n {
        sim.step1().unwrap();
        sim.step2(&tau).unwrap();
    }
}

/// Base position.
pub fn base_p(sim: &Simulator) -> Vector3<f64> {
    Vector3::new(sim.q()[0], sim.q()[1], sim.q()[2])
}
