//! # magneto-model
//!
//! URDF floating-base robot model (free-flyer root) and allocation-free rigid-body algorithms in
//! Pinocchio's Model/Data style: forward kinematics, frame Jacobians, `Jdot v`, centre of mass,
//! centroidal momentum matrix, RNEA, CRBA, ABA and configuration-space operations.
//!
//! Work in progress: see issue "magneto-model".
#![warn(missing_docs)]
