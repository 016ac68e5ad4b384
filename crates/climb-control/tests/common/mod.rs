//! Shared test fixtures: Magneto on the paper's slope in `climb-sim`, and the readings a
//! controller gets from the simulator's sensors (the same mapping as slip-bench's adapter).
#![allow(dead_code)]

use climb_control::{BodySettings, ClimbController, ClimbSettings, Commands, SensorReadings};
use climb_sim::{Scene, SimSettings, Simulator};
use magneto_model::{Model, RobotSpec};
use wbc_qp::WbcSettings;

/// The authors' gimbal spring (PAPER-NOTES 5), N m/rad: in the simulator, and modelled by the
/// whole-body controller.
pub const GIMBAL_SPRING: f64 = 5.0;

/// Default controller settings with the gimbal spring modelled by the whole-body controller.
pub fn settings() -> ClimbSettings {
    ClimbSettings {
        body: BodySettings::Wbc(WbcSettings {
            passive_stiffness: GIMBAL_SPRING,
            ..WbcSettings::default()
        }),
        ..ClimbSettings::default()
    }
}

pub fn model() -> (Model, RobotSpec) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/magneto.urdf");
    let model = Model::from_urdf_file(path).expect("magneto.urdf loads");
    let spec = RobotSpec::magneto(&model).expect("magneto spec");
    (model, spec)
}

/// The simulator on the 1 rad slope with the given true `(foot, mu, f_m)` overrides and the
/// gimbal spring.
pub fn slope_sim(overrides: &[(&str, f64, f64)]) -> Simulator {
    slope_sim_with_spring(overrides, GIMBAL_SPRING)
}

/// [`slope_sim`] with the gimbal spring `spring` (N m/rad).
pub fn slope_sim_with_spring(overrides: &[(&str, f64, f64)], spring: f64) -> Simulator {
    let (model, spec) = model();
    let scene = Scene::try_from_spec(Scene::slope()).expect("slope scene");
    let settings = SimSettings {
        passive_stiffness: spring,
        ..SimSettings::default()
    };
    let mut sim = Simulator::new(model, spec, scene, settings).expect("simulator");
    for &(name, mu, f_m) in overrides {
        sim.set_foot_params_by_name(name, mu, f_m)
            .expect("foot params");
    }
    sim
}

/// The simulator on the hexagonal column with its pads seated (the column scenarios' start),
/// mu 0.7 / 80 N on every foot and the gimbal spring `spring` (N m/rad).
pub fn column_sim(spring: f64) -> Simulator {
    let (model, spec) = model();
    let mut spec_scene = Scene::hexagonal_column();
    spec_scene.initial.as_mut().unwrap().seat_pads = true;
    let scene = Scene::try_from_spec(spec_scene).expect("column scene");
    let settings = SimSettings {
        passive_stiffness: spring,
        ..SimSettings::default()
    };
    let mut sim = Simulator::new(model, spec, scene, settings).expect("simulator");
    for name in ["AL", "AR", "BL", "BR"] {
        sim.set_foot_params_by_name(name, 0.7, 80.0)
            .expect("foot params");
    }
    sim
}

/// Copies the sensors the controller may read (never the ground truth).
pub fn fill(sim: &Simulator, readings: &mut SensorReadings) {
    let s = sim.sensors();
    readings.time = s.time;
    readings.q.copy_from(&s.q);
    readings.v.copy_from(&s.v);
    for (r, (f, &on)) in readings
        .feet
        .iter_mut()
        .zip(s.feet.iter().zip(&sim.command().magnet_on))
    {
        r.wrench_F = f.wrench_F;
        r.magnet_on = on;
    }
}

/// Runs `ticks` closed-loop ticks; `on_tick` sees the controller after each tick (its
/// allocations are not inside the closure the allocation test measures).
pub struct Loop {
    pub sim: Simulator,
    pub ctl: ClimbController,
    pub readings: SensorReadings,
    pub commands: Commands,
}

impl Loop {
    pub fn new(sim: Simulator, settings: ClimbSettings) -> Self {
        let ctl = ClimbController::new(sim.model().clone(), sim.spec().clone(), settings)
            .expect("controller");
        let readings = SensorReadings::new(sim.model(), sim.spec());
        let commands = Commands::new(sim.spec());
        Self {
            sim,
            ctl,
            readings,
            commands,
        }
    }

    /// Senses and runs the controller (step1 + tick); [`Loop::integrate`] finishes the step.
    pub fn sense_and_control(&mut self) {
        self.sim.step1().expect("step1");
        fill(&self.sim, &mut self.readings);
        self.ctl
            .tick(&self.readings, &mut self.commands)
            .expect("controller tick");
    }

    pub fn integrate(&mut self) {
        for (k, &on) in self.commands.magnet_on.iter().enumerate() {
            self.sim.set_magnet(k, on).expect("magnet");
        }
        self.sim.step2(&self.commands.tau).expect("step2");
    }

    pub fn step(&mut self) {
        self.sense_and_control();
        self.integrate();
    }
}

/// `R_WB` of a configuration.
pub fn base_rotation(q: &nalgebra::DVector<f64>) -> nalgebra::Matrix3<f64> {
    let quat = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        q[6], q[3], q[4], q[5],
    ));
    *quat.to_rotation_matrix().matrix()
}
