//! Preallocated results and scratch buffers of the algorithms (Pinocchio's `Data`).

use crate::composite::InertiaO;
use crate::model::Model;
use climb_core::spatial::{Force, Motion, Se3};
use nalgebra::{DMatrix, DVector, Matrix3xX, Matrix6, Matrix6xX, Vector3, Vector6};

/// Everything the algorithms compute, sized once for a [`Model`] by [`Data::new`]; no
/// algorithm allocates afterwards. Each field says which function fills it and in which frame
/// it is expressed (`J_i` is joint `i`'s frame, `W` the world frame).
#[allow(non_snake_case)]
#[derive(Debug, Clone)]
pub struct Data {
    /// `X_{parent(i), i}(q)`, per joint. Filled by [`crate::forward_kinematics`] (and every
    /// algorithm taking `q`).
    pub liMi: Vec<Se3>,
    /// `X_W J_i(q)`: placement of each joint frame in the world. Same filler as `liMi`.
    pub oMi: Vec<Se3>,
    /// `X_WF`: placement of each frame. Filled by the kinematics functions
    /// ([`crate::forward_kinematics`] and its `_velocity`/`_acceleration` variants,
    /// [`crate::compute_joint_jacobians`], [`crate::compute_frame_jacobian`],
    /// [`crate::frame_jacobian_time_variation_times_v`]) and by
    /// [`crate::update_frame_placements`]; the dynamics and centroidal functions do not update
    /// it (frame Jacobians and frame velocities read `oMi`, never a stale `oMf`).
    pub oMf: Vec<Se3>,
    /// `V_W J_i` expressed in `J_i` (spatial velocity, `[linear; angular]`, m/s and rad/s).
    /// Filled by [`crate::forward_kinematics_velocity`], RNEA, ABA,
    /// [`crate::center_of_mass_velocity`] and the centroidal momentum and bias.
    pub v: Vec<Motion>,
    /// Spatial acceleration of each joint frame, in `J_i` (time derivative of `v` in the
    /// moving frame; m/s^2 and rad/s^2), without gravity. Filled by
    /// [`crate::forward_kinematics_acceleration`], RNEA and ABA.
    pub a: Vec<Motion>,
    /// Spatial acceleration minus gravity (`a - X_{J_i W} g`), in `J_i`. Filled by RNEA/ABA.
    pub a_gf: Vec<Motion>,
    /// Spatial force transmitted from the parent to each body through its joint, in `J_i`.
    /// Filled by RNEA.
    pub f: Vec<Force>,
    /// Generalized forces from [`crate::rnea()`] (N m / N; first 6 the base wrench in `B`).
    pub tau: DVector<f64>,
    /// Nonlinear effects `C(q, v) v + g(q)` from [`crate::nonlinear_effects`].
    pub nle: DVector<f64>,
    /// Generalized gravity `g(q)` from [`crate::generalized_gravity`].
    pub g: DVector<f64>,
    /// Joint-space mass matrix `M(q)` (nv x nv, full and symmetric) from [`crate::crba()`].
    pub M: DMatrix<f64>,
    /// Accelerations `dv` from [`crate::aba()`].
    pub ddq: DVector<f64>,
    /// World-frame joint Jacobian columns (6 x nv, `[linear; angular]` at the world origin)
    /// from [`crate::compute_joint_jacobians`].
    pub J: Matrix6xX<f64>,
    /// Centre of mass `p_WG` (m) from [`crate::center_of_mass`].
    pub com: Vector3<f64>,
    /// Centre-of-mass velocity (m/s), from [`crate::center_of_mass_velocity`].
    pub vcom: Vector3<f64>,
    /// CoM Jacobian (3 x nv, world axes) from [`crate::jacobian_center_of_mass`].
    pub Jcom: Matrix3xX<f64>,
    /// Centroidal momentum matrix `A_G` (6 x nv, frame `G`, `[linear; angular]`) from
    /// [`crate::centroidal_map`].
    pub Ag: Matrix6xX<f64>,
    /// Centroidal momentum `h_G = A_G v` (frame `G`) from [`crate::centroidal_momentum`].
    pub hg: Force,
    /// Centroidal bias `dA_G v` (frame `G`, N and N m) from [`crate::centroidal_map_bias`].
    pub dhg_bias: Force,
    /// Total mass (kg), cached at construction (make a new `Data` after
    /// [`Model::set_body_inertia`]).
    pub mass: f64,
    /// Composite inertia of each subtree in `W` (CRBA / CoM / centroidal scratch).
    pub(crate) oYcrb: Vec<InertiaO>,
    /// World-frame motion subspace of each 1-dof joint (scratch).
    pub(crate) oS: Vec<Motion>,
    /// Articulated-body inertia per joint, in `J_i` (ABA scratch).
    pub Ia: Vec<Matrix6<f64>>,
    /// Articulated bias force per joint, in `J_i` (ABA scratch).
    pub pa: Vec<Vector6<f64>>,
    /// `U_i = Ia_i S_i` per 1-dof joint (ABA scratch).
    pub U: Vec<Vector6<f64>>,
    /// `D_i^-1 = (S_i^T U_i)^-1` per 1-dof joint (ABA scratch).
    pub Dinv: Vec<f64>,
    /// `u_i = tau_i - S_i^T pa_i` per 1-dof joint (ABA scratch).
    pub u: Vec<f64>,
    /// Velocity-product bias acceleration `c_i = v_i x S_i qd_i` (ABA scratch).
    pub c: Vec<Motion>,
}

impl Data {
    /// The cached total mass, or [`crate::ModelError::ZeroMass`] when it is not positive (or
    /// NaN): the check of every centre-of-mass and centroidal algorithm.
    pub(crate) fn check_mass(&self) -> Result<f64, crate::error::ModelError> {
        if self.mass > 0.0 {
            Ok(self.mass)
        } else {
            Err(crate::error::ModelError::ZeroMass)
        }
    }

    /// Allocates every buffer for `model`.
    #[must_use]
    pub fn new(model: &Model) -> Data {
        let nj = model.njoints();
        let nv = model.nv;
        Data {
            liMi: vec![Se3::identity(); nj],
            oMi: vec![Se3::identity(); nj],
            oMf: vec![Se3::identity(); model.frames.len()],
            v: vec![Motion::zero(); nj],
            a: vec![Motion::zero(); nj],
            a_gf: vec![Motion::zero(); nj],
            f: vec![Force::zero(); nj],
            tau: DVector::zeros(nv),
            nle: DVector::zeros(nv),
            g: DVector::zeros(nv),
            M: DMatrix::zeros(nv, nv),
            ddq: DVector::zeros(nv),
            J: Matrix6xX::zeros(nv),
            com: Vector3::zeros(),
            vcom: Vector3::zeros(),
            Jcom: Matrix3xX::zeros(nv),
            Ag: Matrix6xX::zeros(nv),
            hg: Force::zero(),
            dhg_bias: Force::zero(),
            mass: model.total_mass(),
            oYcrb: vec![InertiaO::zero(); nj],
            oS: vec![Motion::zero(); nj],
            Ia: vec![Matrix6::zeros(); nj],
            pa: vec![Vector6::zeros(); nj],
            U: vec![Vector6::zeros(); nj],
            Dinv: vec![0.0; nj],
            u: vec![0.0; nj],
            c: vec![Motion::zero(); nj],
        }
    }
}
