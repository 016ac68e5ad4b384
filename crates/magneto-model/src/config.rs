//! Configuration-space operations on the manifold `R^3 x S^3 x R^(nv-6)`.
//!
//! The free-flyer part moves on SE(3) with the body twist: `integrate` is
//! `X_WB' = X_WB exp6(v_B)` (Pinocchio's convention), `difference` its inverse
//! `v_B = log6(X_WB0^-1 X_WB1)`. Joint coordinates are Euclidean.

use crate::error::ModelError;
use crate::kinematics::base_transform;
use crate::model::{JointKind, Model, check_vec};
use climb_core::spatial::{Motion, Se3, exp6_quat, log6};
use nalgebra::{DVector, Quaternion, UnitQuaternion, Vector3};
use rand::Rng;

/// `q_out = q (+) v`: the configuration reached from `q` moving with velocity `v` for one
/// second (scale `v` by `dt` for a time step). The quaternion of `q` need not be normalised;
/// the output quaternion is unit, in the same hemisphere as the input one.
///
/// The free-flyer part is `X_WB' = X_WB exp6(v_B)` computed in closed form on the quaternion
/// ([`climb_core::spatial::exp6_quat`]): `quat' = quat exp(w)`, `p' = p + R V(w) v`, with no
/// rotation matrix and no matrix-to-quaternion conversion; joints `q' = q + v`. Allocation-free.
///
/// # Errors
/// Size and finiteness of `q`, `v`, `q_out` ([`ModelError::DimensionMismatch`],
/// [`ModelError::NonFinite`], [`ModelError::ZeroQuaternion`]).
pub fn integrate(
    model: &Model,
    q: &DVector<f64>,
    v: &DVector<f64>,
    q_out: &mut DVector<f64>,
) -> Result<(), ModelError> {
    model.check_q(q)?;
    check_vec("v", v, model.nv)?;
    if q_out.len() != model.nq {
        return Err(ModelError::DimensionMismatch {
            what: "q_out",
            expected: model.nq,
            got: q_out.len(),
        });
    }
    let quat0 = UnitQuaternion::from_quaternion(Quaternion::new(q[6], q[3], q[4], q[5]));
    let (dquat, dp) = exp6_quat(&Motion::new(
        Vector3::new(v[0], v[1], v[2]),
        Vector3::new(v[3], v[4], v[5]),
    ));
    let p1 = Vector3::new(q[0], q[1], q[2]) + quat0 * dp;
    // The product of two unit quaternions drifts from unit by rounding only; renormalise so
    // that repeated integration cannot accumulate it.
    let quat1 = (quat0 * dquat).into_inner();
    let mut xyzw = [quat1.i, quat1.j, quat1.k, quat1.w];
    let n = xyzw.iter().map(|x| x * x).sum::<f64>().sqrt();
    // Keep the quaternion in the hemisphere of the input (as Pinocchio does).
    let dot: f64 = (0..4).map(|k| q[3 + k] * xyzw[k]).sum();
    let scale = if dot < 0.0 { -1.0 / n } else { 1.0 / n };
    xyzw.iter_mut().for_each(|x| *x *= scale);
    for k in 0..3 {
        q_out[k] = p1[k];
    }
    for k in 0..4 {
        q_out[3 + k] = xyzw[k];
    }
    for i in 0..model.nv - 6 {
        q_out[7 + i] = q[7 + i] + v[6 + i];
    }
    Ok(())
}

/// `v_out = q1 (-) q0`: the velocity with `integrate(q0, v_out) = q1` (continuous joints:
/// the shortest signed angle, in `(-pi, pi]`; `integrate` does not wrap angles).
///
/// # Errors
/// Size and finiteness of `q0`, `q1`, `v_out`.
pub fn difference(
    model: &Model,
    q0: &DVector<f64>,
    q1: &DVector<f64>,
    v_out: &mut DVector<f64>,
) -> Result<(), ModelError> {
    model.check_q(q0)?;
    model.check_q(q1)?;
    if v_out.len() != model.nv {
        return Err(ModelError::DimensionMismatch {
            what: "v_out",
            expected: model.nv,
            got: v_out.len(),
        });
    }
    let x0 = base_transform(q0);
    let x1 = base_transform(q1);
    let nu = log6(&x0.inverse_compose(&x1));
    for k in 0..3 {
        v_out[k] = nu.linear[k];
        v_out[3 + k] = nu.angular[k];
    }
    for j in &model.joints[1..] {
        let d = q1[j.idx_q] - q0[j.idx_q];
        v_out[j.idx_v] = match j.kind {
            // On the circle: the shortest signed angle, in (-pi, pi].
            JointKind::Revolute {
                continuous: true, ..
            } => {
                let w = d.rem_euclid(std::f64::consts::TAU);
                if w > std::f64::consts::PI {
                    w - std::f64::consts::TAU
                } else {
                    w
                }
            }
            _ => d,
        };
    }
    Ok(())
}

/// The neutral configuration: base at the origin with identity orientation, joints at 0.
#[must_use]
pub fn neutral(model: &Model) -> DVector<f64> {
    let mut q = DVector::zeros(model.nq);
    q[6] = 1.0;
    q
}

/// A random configuration: base position uniform in `[-1, 1]^3` m, orientation uniform on
/// SO(3), each joint uniform within its limits (`[-pi, pi]` for continuous or unlimited
/// revolute joints, `[-1, 1]` m for unlimited prismatic joints).
#[must_use]
pub fn random<R: Rng + ?Sized>(model: &Model, rng: &mut R) -> DVector<f64> {
    let mut q = DVector::zeros(model.nq);
    for k in 0..3 {
        q[k] = rng.random_range(-1.0..=1.0);
    }
    // Uniform unit quaternion (Shoemake).
    let (u1, u2, u3): (f64, f64, f64) = (rng.random(), rng.random(), rng.random());
    let tau = std::f64::consts::TAU;
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    let xyzw = [
        a * (tau * u2).sin(),
        a * (tau * u2).cos(),
        b * (tau * u3).sin(),
        b * (tau * u3).cos(),
    ];
    for k in 0..4 {
        q[3 + k] = xyzw[k];
    }
    for j in &model.joints[1..] {
        let (lo, hi) = (
            model.lower_position_limit[j.idx_q],
            model.upper_position_limit[j.idx_q],
        );
        let (lo, hi) = if lo.is_finite() && hi.is_finite() {
            (lo, hi)
        } else {
            match j.kind {
                JointKind::Prismatic { .. } => (-1.0, 1.0),
                _ => (-std::f64::consts::PI, std::f64::consts::PI),
            }
        };
        q[j.idx_q] = if hi > lo {
            rng.random_range(lo..=hi)
        } else {
            lo
        };
    }
    q
}

/// Checks that `q` is a valid configuration (size, finite, non-zero quaternion).
///
/// # Errors
/// [`ModelError::DimensionMismatch`], [`ModelError::NonFinite`] naming the index,
/// [`ModelError::ZeroQuaternion`].
pub fn check_configuration(model: &Model, q: &DVector<f64>) -> Result<(), ModelError> {
    model.check_q(q)
}

/// Checks that `v` is a valid velocity (size, finite).
///
/// # Errors
/// [`ModelError::DimensionMismatch`], [`ModelError::NonFinite`] naming the index.
pub fn check_velocity(model: &Model, v: &DVector<f64>) -> Result<(), ModelError> {
    check_vec("v", v, model.nv)
}

/// Tolerance on `max |R^T R - I|` of a base rotation given to [`Model::set_base_pose`].
const ROTATION_TOLERANCE: f64 = 1e-6;

/// Configuration helpers: the base pose and the 1-dof joints of `q` by name, so that no caller
/// needs the slot layout `q = [p_WB (3); quat_WB (x, y, z, w) (4); joints]` (note that
/// [`nalgebra::Quaternion::new`] takes `w` first).
///
/// ```
/// use magneto_model::Model;
/// use magneto_model::nalgebra::{UnitQuaternion, Vector3};
/// # let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/test/pendulum.urdf");
/// let model = Model::from_urdf_file(path)?;
/// let mut q = model.neutral();
/// let quat_WB = UnitQuaternion::from_euler_angles(0.0, 0.3, 0.0); // pitch 0.3 rad
/// model.set_base_position_quaternion(&mut q, &Vector3::new(0.0, 0.0, 0.5), &quat_WB)?;
/// model.set_joint_position(&mut q, "hinge", 0.2)?;
/// assert_eq!(model.joint_position(&q, "hinge")?, 0.2);
/// let X_WB = model.base_pose(&q)?;
/// assert!((X_WB.translation.z - 0.5).abs() < 1e-15);
/// assert!(X_WB.quaternion().angle_to(&quat_WB) < 1e-12);
/// # Ok::<(), magneto_model::ModelError>(())
/// ```
impl Model {
    /// The neutral configuration (as [`neutral`]): base at the origin with identity
    /// orientation, joints at 0.
    #[must_use]
    pub fn neutral(&self) -> DVector<f64> {
        neutral(self)
    }

    /// Writes the base pose `X_WB` (position `p_WB` in m, rotation `R_WB`) into `q[0..7]`; the
    /// joints of `q` are left unchanged. The quaternion is stored as `(x, y, z, w)`.
    ///
    /// # Errors
    /// [`ModelError::DimensionMismatch`] if `q.len() != nq`, [`ModelError::InvalidBasePose`]
    /// if an entry is not finite or `R_WB` is not a rotation (`max |R^T R - I| > 1e-6`).
    #[allow(non_snake_case)]
    pub fn set_base_pose(&self, q: &mut DVector<f64>, X_WB: &Se3) -> Result<(), ModelError> {
        self.check_q_len(q)?;
        if !X_WB.is_finite() {
            return Err(ModelError::InvalidBasePose {
                reason: "non-finite entry".into(),
            });
        }
        let e = X_WB.orthonormality_error();
        if e > ROTATION_TOLERANCE || X_WB.rotation.determinant() < 0.0 {
            return Err(ModelError::InvalidBasePose {
                reason: format!(
                    "the rotation is not a proper rotation (max |R^T R - I| = {e:e}, det = {:.3})",
                    X_WB.rotation.determinant()
                ),
            });
        }
        let quat_WB = UnitQuaternion::from_matrix(&X_WB.rotation);
        write_base(q, &X_WB.translation, &quat_WB);
        Ok(())
    }

    /// Writes the base position `p_WB` (m, in `W`) and orientation `quat_WB` into `q[0..7]`
    /// (quaternion slots `x, y, z, w`); the joints of `q` are left unchanged.
    ///
    /// # Errors
    /// [`ModelError::DimensionMismatch`] if `q.len() != nq`, [`ModelError::InvalidBasePose`]
    /// for a non-finite entry.
    #[allow(non_snake_case)]
    pub fn set_base_position_quaternion(
        &self,
        q: &mut DVector<f64>,
        p_WB: &Vector3<f64>,
        quat_WB: &UnitQuaternion<f64>,
    ) -> Result<(), ModelError> {
        self.check_q_len(q)?;
        let c = quat_WB.coords;
        if !(p_WB.iter().chain(c.iter()).all(|x| x.is_finite())) {
            return Err(ModelError::InvalidBasePose {
                reason: "non-finite entry".into(),
            });
        }
        write_base(q, p_WB, quat_WB);
        Ok(())
    }

    /// The base pose `X_WB` stored in `q[0..7]` (the quaternion normalised).
    ///
    /// # Errors
    /// As [`check_configuration`].
    pub fn base_pose(&self, q: &DVector<f64>) -> Result<Se3, ModelError> {
        self.check_q(q)?;
        Ok(crate::kinematics::base_transform(q))
    }

    /// Sets the coordinate of the 1-dof joint `name` (rad or m) in `q`.
    ///
    /// # Errors
    /// [`ModelError::UnknownJoint`] naming `name`, [`ModelError::MultiDofJoint`] for the
    /// free-flyer, [`ModelError::DimensionMismatch`] if `q.len() != nq`,
    /// [`ModelError::NonFinite`] (`what = "value"`) for a NaN or infinite value.
    pub fn set_joint_position(
        &self,
        q: &mut DVector<f64>,
        name: &str,
        value: f64,
    ) -> Result<(), ModelError> {
        let k = self.scalar_joint_q_index(q, name)?;
        if !value.is_finite() {
            return Err(ModelError::NonFinite {
                what: "value",
                index: 0,
            });
        }
        q[k] = value;
        Ok(())
    }

    /// The coordinate of the 1-dof joint `name` in `q` (rad or m).
    ///
    /// # Errors
    /// [`ModelError::UnknownJoint`], [`ModelError::MultiDofJoint`],
    /// [`ModelError::DimensionMismatch`] as [`Model::set_joint_position`].
    pub fn joint_position(&self, q: &DVector<f64>, name: &str) -> Result<f64, ModelError> {
        let k = self.scalar_joint_q_index(q, name)?;
        Ok(q[k])
    }

    fn scalar_joint_q_index(&self, q: &DVector<f64>, name: &str) -> Result<usize, ModelError> {
        let j = &self.joints[self.joint_id(name)?];
        if j.nq != 1 {
            return Err(ModelError::MultiDofJoint {
                joint: j.name.clone(),
                nq: j.nq,
            });
        }
        self.check_q_len(q)?;
        Ok(j.idx_q)
    }

    fn check_q_len(&self, q: &DVector<f64>) -> Result<(), ModelError> {
        if q.len() != self.nq {
            return Err(ModelError::DimensionMismatch {
                what: "q",
                expected: self.nq,
                got: q.len(),
            });
        }
        Ok(())
    }
}

#[allow(non_snake_case)]
fn write_base(q: &mut DVector<f64>, p_WB: &Vector3<f64>, quat_WB: &UnitQuaternion<f64>) {
    for k in 0..3 {
        q[k] = p_WB[k];
    }
    let xyzw = climb_core::spatial::quat_to_xyzw(quat_WB);
    for k in 0..4 {
        q[3 + k] = xyzw[k];
    }
}
