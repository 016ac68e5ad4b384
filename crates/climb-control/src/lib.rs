//! # climb-control
//!
//! The climbing controller of Lee, Bandyopadhyay and Sentis (2022), composed from the
//! workspace's libraries: the motion script, the step sequencer, CoM planning at the start of
//! each step and re-planning after a slip (section 4.2), contact estimation (sections 4.1, 5.1)
//! and the whole-body controller (sections 2.2, 5). Its input is sensor readings
//! ([`SensorReadings`]), its output commands ([`Commands`]): it does not depend on the
//! simulator, so the same controller can run a real robot.
//!
//! | module | contents |
//! | --- | --- |
//! | [`script`] | [`MotionScript`]: swing sequence, step vector, swing height, `[Tf, Tt1, Ts, Tt2]` |
//! | [`mode`] | [`ControllerMode`] (`none`, `estimation`, `weights`, `both`, `weights-authors`), the steady-slide rule |
//! | [`sensing`] | [`SensorReadings`] and the one sensor-to-estimator conversion ([`PadSensing`]) |
//! | [`goal`] | the goal configuration of a step by inverse kinematics ([`GoalIk`]; re-exported from `wbc-qp`) |
//! | [`body`] | the body command: `wbc-qp`'s whole-body controller or a joint PD hold ([`BodyBackend`]) |
//! | [`controller`] | [`ClimbController::tick`] |
//!
//! Frames and units follow `docs/conventions.md`; the loop, the first-tick rule and every
//! choice are in `docs/climbing.md`.
//!
//! ```
//! use climb_control::{ClimbController, ClimbSettings, Commands, SensorReadings};
//! use magneto_model::{Model, RobotSpec};
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/magneto.urdf");
//! let model = Model::from_urdf_file(path).unwrap();
//! let spec = RobotSpec::magneto(&model).unwrap();
//! let mut readings = SensorReadings::new(&model, &spec);
//! let mut commands = Commands::new(&spec);
//! let mut ctl = ClimbController::new(model, spec, ClimbSettings::default()).unwrap();
//! let report = ctl.tick(&readings, &mut commands).unwrap(); // first tick: hold
//! assert!(commands.magnet_on.iter().all(|&on| on));
//! assert!(commands.tau.iter().all(|t| t.abs() <= 5.0));
//! readings.q[0] = f64::NAN;
//! assert!(ctl.tick(&readings, &mut commands).is_err()); // bad readings are errors
//! ```
#![warn(missing_docs)]
// Monogram names (`R_WC`, `wrench_F`, `v_C`) follow docs/conventions.md.
#![allow(non_snake_case)]

pub mod body;
pub mod controller;
pub mod error;
pub mod mode;
pub mod script;
pub mod sensing;

pub use body::{BodyBackend, BodyOutput, BodyRequest, BodySettings, FootWeights, adaptation_rule};
pub use controller::{
    ClimbController, ClimbSettings, Commands, FootReport, GoalRule, InfeasibleStep, Replan,
    SpinGate, Stage, TickReport, TipGate,
};
pub use error::ControlError;
pub use mode::{ControllerMode, SteadySlide};
pub use script::{MotionScript, StepPhase};
pub use sensing::{FootReading, PadMeasurement, PadSensing, SensorReadings};
pub use wbc_qp::goal;
pub use wbc_qp::goal::{GoalIk, GoalSettings, GoalStatus};
