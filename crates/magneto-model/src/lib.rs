//! # magneto-model
//!
//! URDF floating-base robot model (free-flyer root) and allocation-free rigid-body algorithms
//! in Pinocchio's Model/Data style: a constant [`Model`] loaded from URDF
//! ([`Model::from_urdf_file`]), a [`Data`] holding every result and scratch buffer, and free
//! functions over `(&Model, &mut Data, ...)`.
//!
//! Conventions (`docs/conventions.md`): `q = [p_WB; quat_WB (x, y, z, w); joints]`,
//! `v = [linear; angular velocity of B in B; joint rates]`, spatial vectors `[linear; angular]`,
//! gravity `(0, 0, -9.81)` in `W`, joints depth-first with children in lexicographic
//! joint-name order. Every algorithm checks the sizes and finiteness of its inputs and returns
//! a [`ModelError`] instead of panicking or propagating NaN; none allocates.
//!
//! | algorithm | fills |
//! | --- | --- |
//! | [`forward_kinematics`] (+ `_velocity`, `_acceleration`) | `oMi`, `oMf`, `v`, `a` |
//! | [`compute_joint_jacobians`], [`frame_jacobian`] | `J`, a 6 x nv frame Jacobian |
//! | [`frame_jacobian_time_variation_times_v`] | `Jdot v` of a frame |
//! | [`center_of_mass`], [`jacobian_center_of_mass`] | `com`, `Jcom` |
//! | [`centroidal_map`], [`centroidal_momentum`], [`centroidal_map_bias`] | `Ag`, `hg`, `dhg_bias` |
//! | [`rnea()`], [`nonlinear_effects`], [`generalized_gravity`] | `tau`, `nle`, `g` |
//! | [`crba()`] | `M` |
//! | [`aba()`] | `ddq` |
//! | [`integrate`], [`difference`], [`neutral`], [`random`] | configurations |
//!
//! ```
//! use magneto_model::{Data, Model, RobotSpec, ReferenceFrame};
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/magneto.urdf");
//! let model = Model::from_urdf_file(path).unwrap();
//! let spec = RobotSpec::magneto(&model).unwrap();
//! let mut data = Data::new(&model);
//! let q = magneto_model::neutral(&model);
//! magneto_model::crba(&model, &mut data, &q).unwrap();
//! assert_eq!(data.M.nrows(), 30);
//! let mut jac = nalgebra::Matrix6xX::zeros(model.nv);
//! magneto_model::frame_jacobian(&model, &data, spec.feet[0].frame,
//!     ReferenceFrame::LocalWorldAligned, &mut jac).unwrap();
//! ```
#![warn(missing_docs)]

pub mod aba;
pub mod bias;
pub mod centroidal;
pub mod com;
mod composite;
pub mod config;
pub mod crba;
pub mod data;
pub mod error;
pub mod jacobian;
pub mod kinematics;
pub mod model;
pub mod rnea;
pub mod spec;
pub mod urdf;

pub use aba::aba;
pub use bias::nonlinear_effects_at_placements;
pub use centroidal::{centroidal_map, centroidal_map_bias, centroidal_momentum};
pub use com::{center_of_mass, center_of_mass_velocity, jacobian_center_of_mass};
pub use config::{check_configuration, check_velocity, difference, integrate, neutral, random};
pub use crba::crba;
pub use data::Data;
pub use error::ModelError;
pub use jacobian::{
    ReferenceFrame, compute_frame_jacobian, compute_joint_jacobians, frame_jacobian,
};
pub use kinematics::{
    forward_kinematics, forward_kinematics_acceleration, forward_kinematics_velocity,
    frame_acceleration, frame_classical_acceleration, frame_jacobian_time_variation_times_v,
    frame_placement, frame_velocity, update_frame_placements,
};
pub use model::{Frame, JointKind, JointModel, LoadWarning, Model, ROOT_JOINT};
pub use rnea::{generalized_gravity, nonlinear_effects, rnea, rnea_no_gravity};
pub use spec::{Foot, RobotSpec};
pub use urdf::UrdfOptions;
