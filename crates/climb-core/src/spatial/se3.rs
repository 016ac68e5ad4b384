//! Rigid transforms `X_AB` (elements of SE(3)).

use super::{Force, Motion, skew};
use nalgebra::{Matrix3, Matrix6, Rotation3, UnitQuaternion, Vector3};
use std::ops::Mul;

/// A rigid transform `X_AB`: the pose of frame `B` in frame `A`.
///
/// `rotation` is `R_AB` (maps `B` coordinates to `A`), `translation` is `p_AB` (m), the
/// position of `B`'s origin in `A`. Points map as `p_A = R_AB p_B + p_AB`; composition
/// `X_AC = X_AB * X_BC`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Se3 {
    /// Rotation `R_AB` (orthonormal, determinant +1).
    pub rotation: Matrix3<f64>,
    /// Translation `p_AB` (m).
    pub translation: Vector3<f64>,
}

impl Default for Se3 {
    fn default() -> Self {
        Self::identity()
    }
}

impl Se3 {
    /// Builds a transform from `R_AB` and `p_AB`. The rotation is not re-orthonormalised.
    #[must_use]
    #[inline]
    pub fn new(rotation: Matrix3<f64>, translation: Vector3<f64>) -> Self {
        Self {
            rotation,
            translation,
        }
    }

    /// The identity transform.
    #[must_use]
    #[inline]
    pub fn identity() -> Self {
        Self::new(Matrix3::identity(), Vector3::zeros())
    }

    /// A pure translation.
    #[must_use]
    pub fn from_translation(translation: Vector3<f64>) -> Self {
        Self::new(Matrix3::identity(), translation)
    }

    /// From a unit quaternion `quat_AB` and a translation `p_AB`.
    #[must_use]
    pub fn from_quaternion(q: &UnitQuaternion<f64>, translation: Vector3<f64>) -> Self {
        Self::new(q.to_rotation_matrix().into_inner(), translation)
    }

    /// From URDF-style roll-pitch-yaw angles (rad; `R = Rz(yaw) Ry(pitch) Rx(roll)`) and a
    /// translation (m).
    #[must_use]
    pub fn from_rpy_xyz(rpy: [f64; 3], xyz: [f64; 3]) -> Self {
        let r = Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]);
        Self::new(r.into_inner(), Vector3::new(xyz[0], xyz[1], xyz[2]))
    }

    /// The rotation as a unit quaternion.
    #[must_use]
    pub fn quaternion(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_matrix(&self.rotation)
    }

    /// The inverse `X_BA`.
    #[must_use]
    #[inline]
    pub fn inverse(&self) -> Se3 {
        let rt = self.rotation.transpose();
        Se3::new(rt, -(rt * self.translation))
    }

    /// Composition `self * other` (`X_AB * X_BC = X_AC`).
    #[must_use]
    #[inline]
    pub fn compose(&self, other: &Se3) -> Se3 {
        Se3::new(
            self.rotation * other.rotation,
            self.rotation * other.translation + self.translation,
        )
    }

    /// `self^-1 * other` without forming the inverse (`X_BA * X_AC = X_BC` for `self = X_AB`).
    #[must_use]
    #[inline]
    pub fn inverse_compose(&self, other: &Se3) -> Se3 {
        let rt = self.rotation.transpose();
        Se3::new(
            rt * other.rotation,
            rt * (other.translation - self.translation),
        )
    }

    /// Maps a point: `p_A = R_AB p_B + p_AB`.
    #[must_use]
    #[inline]
    pub fn act_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * p + self.translation
    }

    /// Inverse map of a point: `p_B = R_AB^T (p_A - p_AB)`.
    #[must_use]
    #[inline]
    pub fn inv_act_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation.transpose() * (p - self.translation)
    }

    /// Motion transform `V_A = X_AB V_B`: `w_A = R w_B`, `v_A = R v_B + p_AB x w_A`.
    #[must_use]
    #[inline]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let w = self.rotation * m.angular;
        Motion::new(self.rotation * m.linear + self.translation.cross(&w), w)
    }

    /// Inverse motion transform `V_B = X_AB^-1 V_A`.
    #[must_use]
    #[inline]
    pub fn inv_act_motion(&self, m: &Motion) -> Motion {
        let rt = self.rotation.transpose();
        Motion::new(
            rt * (m.linear - self.translation.cross(&m.angular)),
            rt * m.angular,
        )
    }

    /// Force transform `F_A = X_AB* F_B`: `f_A = R f_B`, `n_A = R n_B + p_AB x f_A`.
    #[must_use]
    #[inline]
    pub fn act_force(&self, f: &Force) -> Force {
        let lin = self.rotation * f.linear;
        Force::new(
            lin,
            self.rotation * f.angular + self.translation.cross(&lin),
        )
    }

    /// Inverse force transform `F_B = (X_AB*)^-1 F_A`.
    #[must_use]
    #[inline]
    pub fn inv_act_force(&self, f: &Force) -> Force {
        let rt = self.rotation.transpose();
        Force::new(
            rt * f.linear,
            rt * (f.angular - self.translation.cross(&f.linear)),
        )
    }

    /// The 6x6 motion action matrix `[[R, [p]x R], [0, R]]` (`[linear; angular]` order),
    /// Pinocchio's `toActionMatrix`.
    #[must_use]
    pub fn action_matrix(&self) -> Matrix6<f64> {
        let mut a = Matrix6::zeros();
        let pr = skew(&self.translation) * self.rotation;
        a.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rotation);
        a.fixed_view_mut::<3, 3>(0, 3).copy_from(&pr);
        a.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.rotation);
        a
    }

    /// The 6x6 matrix of [`Se3::inv_act_motion`], the inverse of [`Se3::action_matrix`].
    #[must_use]
    pub fn action_matrix_inverse(&self) -> Matrix6<f64> {
        self.inverse().action_matrix()
    }

    /// The 6x6 force action matrix `[[R, 0], [[p]x R, R]]`, equal to the inverse transpose
    /// of [`Se3::action_matrix`].
    #[must_use]
    pub fn dual_action_matrix(&self) -> Matrix6<f64> {
        let mut a = Matrix6::zeros();
        let pr = skew(&self.translation) * self.rotation;
        a.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rotation);
        a.fixed_view_mut::<3, 3>(3, 0).copy_from(&pr);
        a.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.rotation);
        a
    }

    /// True when every entry is finite.
    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.rotation
            .iter()
            .chain(self.translation.iter())
            .all(|x| x.is_finite())
    }

    /// Largest deviation of `R^T R` from the identity (orthonormality check).
    #[must_use]
    pub fn orthonormality_error(&self) -> f64 {
        (self.rotation.transpose() * self.rotation - Matrix3::identity()).amax()
    }
}

impl Mul for Se3 {
    type Output = Se3;
    #[inline]
    fn mul(self, o: Se3) -> Se3 {
        self.compose(&o)
    }
}
impl Mul<&Se3> for &Se3 {
    type Output = Se3;
    #[inline]
    fn mul(self, o: &Se3) -> Se3 {
        self.compose(o)
    }
}
