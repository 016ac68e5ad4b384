//! The climbing loop of Figure 8's setting as `assets/scenarios/slope-unknown.toml` runs it
//! (slope, AR poor and unknown, mode `both`, the climbing rig of docs/climbing.md section 11,
//! the alpha clamp, the swing-start magnet release and shortened infeasible steps), shared by
//! the `loop/tick` bench and the `loop_split` example.
#![allow(dead_code)] // each user (bench, example) calls a part

use centroidal_planner::PlannerSettings;
use climb_control::{
    BodySettings, ClimbController, ClimbSettings, Commands, ControlError, ControllerMode,
    InfeasibleStep, SensorReadings,
};
use climb_sim::{MagnetLaw, Scene, SimError, SimSettings, Simulator, SolverSettings};
use magneto_model::{Model, RobotSpec};
use wbc_qp::{Landing, MagnetRelease, QpWeights, RimFollow, Seating, WbcSettings};

/// The tests' fixtures, for their sensor-to-readings mapping ([`fixtures::fill`]).
#[path = "../../tests/common/mod.rs"]
mod fixtures;

/// The climbing rig's gimbal spring, N m/rad (simulator and controller model; none on the
/// pad's yaw).
pub const GIMBAL_SPRING: f64 = 0.75;

/// Simulator, controller and the preallocated messages between them.
#[derive(Clone)]
pub struct Loop {
    /// The simulator.
    pub sim: Simulator,
    /// The climbing controller.
    pub ctl: ClimbController,
    /// The sensor readings the controller gets.
    pub readings: SensorReadings,
    /// The commands it returns.
    pub commands: Commands,
}

impl Loop {
    /// The rig with the contact solver's convergence `tolerance` (m/s), at the start.
    pub fn new(tolerance: f64) -> Result<Self, Box<dyn std::error::Error>> {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/magneto.urdf");
        let model = Model::from_urdf_file(path)?;
        let spec = RobotSpec::magneto(&model)?;
        let scene = Scene::try_from_spec(Scene::slope())?;
        let sim_settings = SimSettings {
            passive_stiffness: GIMBAL_SPRING,
            pad_yaw_stiffness: Some(0.0),
            rim_points: 4,
            pad_radius: 0.02 * std::f64::consts::SQRT_2,
            rim_phase: std::f64::consts::FRAC_PI_4,
            magnet: MagnetLaw::constant(),
            solver: SolverSettings {
                tolerance,
                ..SolverSettings::default()
            },
            ..SimSettings::default()
        };
        let mut sim = Simulator::new(model.clone(), spec.clone(), scene, sim_settings)?;
        sim.set_foot_params_by_name("AR", 0.3, 20.0)?;
        let settings = ClimbSettings {
            mode: ControllerMode::Both,
            steps: 1000,
            body: BodySettings::Wbc(WbcSettings {
                passive_stiffness: GIMBAL_SPRING,
                pad_yaw_stiffness: Some(0.0),
                weights: QpWeights {
                    capacity_normalised: Some(5.0),
                    ..QpWeights::default()
                },
                ..WbcSettings::default()
            }),
            landing: Some(Landing {
                approach_speed: 0.2,
                approach_height: 0.01,
                minimum_jerk: true,
                rim: Some(RimFollow::new(0.6, [0.02, 0.02])),
                ..Landing::default()
            }),
            magnet_release: MagnetRelease::SwingStart,
            seating: Some(Seating::default()),
            infeasible_step: InfeasibleStep::Shorten {
                factor: 0.5,
                tries: 2,
            },
            planner: PlannerSettings {
                alpha_max: Some(1.2),
                ..PlannerSettings::default()
            },
            ..ClimbSettings::default()
        };
        Ok(Self {
            readings: SensorReadings::new(&model, &spec),
            commands: Commands::new(&spec),
            ctl: ClimbController::new(model, spec, settings)?,
            sim,
        })
    }

    /// The simulator senses (`step1`) and the readings are filled from its sensors.
    pub fn sense(&mut self) -> Result<(), SimError> {
        self.sim.step1()?;
        fixtures::fill(&self.sim, &mut self.readings);
        Ok(())
    }

    /// The controller ticks.
    pub fn control(&mut self) -> Result<(), ControlError> {
        self.ctl
            .tick(&self.readings, &mut self.commands)
            .map(|_| ())
    }

    /// The commands go to the simulator, which integrates (`step2`).
    pub fn integrate(&mut self) -> Result<(), SimError> {
        for (k, &on) in self.commands.magnet_on.iter().enumerate() {
            self.sim.set_magnet(k, on)?;
        }
        self.sim.step2(&self.commands.tau)
    }

    /// One tick: sense, control, integrate.
    pub fn tick(&mut self) -> Result<(), Box<dyn std::error::Error>> {
        self.sense()?;
        self.control()?;
        self.integrate()?;
        Ok(())
    }
}
