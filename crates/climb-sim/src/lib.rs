//! # climb-sim
//!
//! A rigid-body simulator of magnetic-footed climbing robots: free-flyer dynamics from
//! `magneto-model`, exact Coulomb friction cones, switchable magnetic adhesion, panels, slopes
//! and non-coplanar structures, and the sensors a controller may read.
//!
//! Each step (default 1 kHz) solves, for the end-of-step velocity `v+`,
//!
//! ```text
//! (M(q) + dt D) (v+ - v) = dt (tau + J_m^T f_magnet - h(q, v) - D v) + J^T lambda
//! ```
//!
//! with `lambda` satisfying, per touching pad rim point, Coulomb's law on the exact cone
//! `||lambda_t|| <= mu lambda_n` (stick with zero velocity, or slide with maximal dissipation) and
//! normal complementarity, and per joint at a limit `0 <= lambda ⟂ u >= 0`; then
//! `q+ = q (+) dt v+` on the free-flyer manifold. See `docs/simulator.md` for the model, the
//! stabilisation, the solver and its measured error.
//!
//! | module | contents |
//! | --- | --- |
//! | [`scene`], [`panel`] | panels, the paper's slope and hexagonal column, scenario files |
//! | [`magnet`] | the adhesion law |
//! | [`solver`] | exact Coulomb blocked Gauss-Seidel on the Delassus matrix |
//! | [`ltl`] | branch-sparse `L^T L` factorisation of the mass matrix |
//! | [`sim`] | [`Simulator`]: `step1` / controller / `step2` |
//! | [`sensor`], [`controller`] | what a controller reads and the [`Controller`] trait |
//!
//! ```
//! use climb_sim::{Scene, SimSettings, Simulator};
//! use magneto_model::{Model, RobotSpec};
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/magneto.urdf");
//! let model = Model::from_urdf_file(path).unwrap();
//! let spec = RobotSpec::magneto(&model).unwrap();
//! let scene = Scene::try_from_spec(Scene::slope()).unwrap();
//! let mut sim = Simulator::new(model, spec, scene, SimSettings::default()).unwrap();
//! let mut hold = sim.pd_hold_here(20.0, 3.0);
//! for _ in 0..100 {
//!     sim.step_with(&mut hold).unwrap();
//! }
//! let ar = sim.foot_index("AR").unwrap();
//! let foot = &sim.sensors().feet[ar];
//! assert!(foot.in_contact && foot.slip_velocity_C.norm() < 1e-5);
//! sim.set_foot_params(ar, 0.3, 20.0).unwrap(); // a worse foot, as in the paper's section 6.4
//! ```
//!
//! The state is valid from construction on: [`Simulator::foot_pose`] and
//! [`Simulator::sensors`] describe the initial state before the first step.
//!
//! ## Dependencies re-exported
//! The API takes a [`magneto_model::Model`] and [`magneto_model::RobotSpec`] and returns
//! [`nalgebra`] vectors and [`climb_core`] spatial types, all re-exported
//! (`climb_sim::magneto_model`, `climb_sim::nalgebra`, `climb_sim::climb_core`) so that a
//! dependent crate needs no version-matched dependency of its own. `examples/slope_hold.rs` is
//! a tour: the slope scene, a PD hold, foot drift.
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

pub use climb_core;
pub use magneto_model;
pub use nalgebra;

pub use controller::{Command, Controller, JointPdHold};
pub use error::SimError;
pub use magnet::MagnetLaw;
pub use panel::Panel;
pub use scene::{Scene, SceneSpec};
pub use sensor::{FootSensor, SensorNoise, Sensors};
pub use sim::{FootParams, SimSettings, Simulator};
pub use solver::{ContactSolver, SolveStatus, SolverSettings};
