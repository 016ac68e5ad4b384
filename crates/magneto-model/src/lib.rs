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
//! use magneto_model::nalgebra::Matrix6xX; // the nalgebra this crate is built with
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/magneto.urdf");
//! let model = Model::from_urdf_file(path).unwrap();
//! let spec = RobotSpec::magneto(&model).unwrap();
//! let mut data = Data::new(&model);
//! let mut q = model.neutral();
//! model.set_joint_position(&mut q, "AL_femur_joint", -0.3).unwrap();
//! magneto_model::crba(&model, &mut data, &q).unwrap();
//! assert_eq!(data.M.nrows(), 30);
//! let mut jac = Matrix6xX::zeros(model.nv);
//! magneto_model::frame_jacobian(&model, &data, spec.feet[0].frame,
//!     ReferenceFrame::LocalWorldAligned, &mut jac).unwrap();
//! ```
//!
//! ## Dependencies re-exported
//! The public API takes and returns [`nalgebra`] vectors and matrices, [`climb_core`] spatial
//! types ([`Se3`], [`Motion`], [`Force`], [`Inertia`]) and a [`rand::Rng`] for [`random`]. They
//! are re-exported (`magneto_model::nalgebra`, `magneto_model::climb_core`,
//! `magneto_model::rand`), so a dependent crate needs no version-matched dependency of its
//! own; [`prelude`] gathers the usual names. `examples/model_tour.rs` is a tour of the API.
#![warn(missing_docs)]

pub use climb_core;
pub use climb_core::spatial::{Force, Inertia, Motion, Se3};
pub use nalgebra;
pub use rand;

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
pub use centroidal::{
    centroidal_map, centroidal_map_bias, centroidal_map_bias_at_kinematics, centroidal_momentum,
};
pub use com::{
    center_of_mass, center_of_mass_velocity, center_of_mass_velocity_at_kinematics,
    jacobian_center_of_mass, jacobian_center_of_mass_at_placements,
    subtree_center_of_mass_at_placements,
};
pub use config::{check_configuration, check_velocity, difference, integrate, neutral, random};
pub use crba::{crba, crba_at_placements};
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
pub use urdf::{InertiaPolicy, UrdfOptions};

/// The names most programs need: the model, its data and spec, the loader options, the error,
/// the algorithms' frame selector, the spatial types and the nalgebra types of the API.
///
/// ```
/// use magneto_model::prelude::*;
/// let q: DVector<f64> = DVector::zeros(7);
/// let X_WB = Se3::from_quaternion(&UnitQuaternion::identity(), Vector3::new(0.0, 0.0, 1.0));
/// # let _ = (q, X_WB);
/// ```
pub mod prelude {
    pub use crate::{
        Data, Force, Inertia, InertiaPolicy, Model, ModelError, Motion, ReferenceFrame, RobotSpec,
        Se3, UrdfOptions,
    };
    pub use nalgebra::{
        DMatrix, DVector, Matrix3, Matrix6, Matrix6xX, Quaternion, UnitQuaternion, Vector3, Vector6,
    };
    pub use rand::{Rng, SeedableRng, rngs::StdRng};
}
