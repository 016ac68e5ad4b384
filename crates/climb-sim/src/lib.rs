//! # climb-sim
//!
//! A rigid-body simulator of magnetic-footed climbing robots: free-flyer dynamics from
//! `magneto-model`, exact Coulomb friction cones, switchable magnetic adhesion, panels, slopes
//! and non-coplanar structures, and the sensors a controller may read.
//!
//! See `docs/simulator.md` for the model, the solver and its measured error.
#![warn(missing_docs)]
// Monogram names (`R_WC`, `p_WP`, `wrench_F`) follow docs/conventions.md.
#![allow(non_snake_case)]

pub mod controller;
pub mod error;
pub mod ltl;
pub mod magnet;
pub mod panel;
pub mod scene;
pub mod sensor;
pub mod sim;
pub mod solver;

pub use controller::{Command, Controller, JointPdHold};
pub use error::SimError;
pub use magnet::MagnetLaw;
pub use panel::Panel;
pub use scene::{Scene, SceneSpec};
pub use sensor::{FootSensor, SensorNoise, Sensors};
pub use sim::{FootParams, SimSettings, Simulator};
pub use solver::{ContactSolver, SolveStatus, SolverSettings};
