//! Spatial force vectors (wrenches, spatial momenta).

use super::Motion;
use nalgebra::{Vector3, Vector6};
use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

/// A spatial force vector `[f; n]` (linear part first), expressed in some frame, the moment
/// `n` taken about that frame's origin.
///
/// Units: `linear` in N (or kg m/s for momenta), `angular` in N m (kg m^2/s).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Force {
    /// Linear part `f` (force, or linear momentum).
    pub linear: Vector3<f64>,
    /// Angular part `n` (moment about the frame origin, or angular momentum).
    pub angular: Vector3<f64>,
}

impl Force {
    /// Builds a force from its linear and angular parts.
    #[must_use]
    #[inline]
    pub fn new(linear: Vector3<f64>, angular: Vector3<f64>) -> Self {
        Self { linear, angular }
    }

    /// The zero force.
    #[must_use]
    #[inline]
    pub fn zero() -> Self {
        Self::default()
    }

    /// From a 6-vector `[linear; angular]`.
    #[must_use]
    #[inline]
    pub fn from_vector(v: &Vector6<f64>) -> Self {
        Self::new(v.fixed_rows::<3>(0).into(), v.fixed_rows::<3>(3).into())
    }

    /// As a 6-vector `[linear; angular]`.
    #[must_use]
    #[inline]
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(
            self.linear.x,
            self.linear.y,
            self.linear.z,
            self.angular.x,
            self.angular.y,
            self.angular.z,
        )
    }

    /// The power pairing `<m, self>`.
    #[must_use]
    #[inline]
    pub fn dot(&self, m: &Motion) -> f64 {
        m.dot(self)
    }

    /// True when every component is finite.
    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.linear
            .iter()
            .chain(self.angular.iter())
            .all(|x| x.is_finite())
    }
}

impl Add for Force {
    type Output = Force;
    #[inline]
    fn add(self, o: Force) -> Force {
        Force::new(self.linear + o.linear, self.angular + o.angular)
    }
}
impl Sub for Force {
    type Output = Force;
    #[inline]
    fn sub(self, o: Force) -> Force {
        Force::new(self.linear - o.linear, self.angular - o.angular)
    }
}
impl AddAssign for Force {
    #[inline]
    fn add_assign(&mut self, o: Force) {
        self.linear += o.linear;
        self.angular += o.angular;
    }
}
impl SubAssign for Force {
    #[inline]
    fn sub_assign(&mut self, o: Force) {
        self.linear -= o.linear;
        self.angular -= o.angular;
    }
}
impl Neg for Force {
    type Output = Force;
    #[inline]
    fn neg(self) -> Force {
        Force::new(-self.linear, -self.angular)
    }
}
impl Mul<f64> for Force {
    type Output = Force;
    #[inline]
    fn mul(self, s: f64) -> Force {
        Force::new(self.linear * s, self.angular * s)
    }
}
