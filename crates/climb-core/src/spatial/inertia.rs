//! Spatial inertia of a rigid body.

use super::{Force, Motion, Se3, skew};
use crate::CoreError;
use nalgebra::{Matrix3, Matrix6, Vector3};
use std::fmt;
use std::ops::Add;

/// Which physical-validity condition a spatial inertia violates (see [`Inertia::try_new`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum InertiaViolation {
    /// A mass, centre-of-mass or inertia entry is NaN or infinite.
    NonFinite,
    /// The mass (kg) is zero or negative.
    NonPositiveMass {
        /// The offending mass (kg).
        mass: f64,
    },
    /// The rotational inertia is not symmetric (largest asymmetry in kg m^2).
    Asymmetric {
        /// `max |I - I^T|`.
        asymmetry: f64,
    },
    /// The rotational inertia about the CoM is not positive definite.
    NotPositiveDefinite {
        /// Smallest eigenvalue (kg m^2).
        min_eigenvalue: f64,
    },
    /// The principal moments violate the triangle inequality `I_a + I_b >= I_c`.
    TriangleInequality {
        /// The principal moments (kg m^2), ascending.
        principal_moments: [f64; 3],
    },
}

impl fmt::Display for InertiaViolation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite => write!(f, "non-finite mass, centre of mass or inertia entry"),
            Self::NonPositiveMass { mass } => write!(f, "non-positive mass {mass} kg"),
            Self::Asymmetric { asymmetry } => {
                write!(
                    f,
                    "rotational inertia not symmetric (asymmetry {asymmetry:e})"
                )
            }
            Self::NotPositiveDefinite { min_eigenvalue } => write!(
                f,
                "rotational inertia not positive definite (smallest eigenvalue {min_eigenvalue:e} kg m^2)"
            ),
            Self::TriangleInequality {
                principal_moments: p,
            } => write!(
                f,
                "principal moments {:e}, {:e}, {:e} kg m^2 violate the triangle inequality",
                p[0], p[1], p[2]
            ),
        }
    }
}

/// Spatial inertia of a rigid body, expressed in the body frame `B`.
///
/// `mass` (kg), `com` the centre of mass `p_BCm` in `B` (m) and `rotational` the rotational
/// inertia about the centre of mass in `B`'s axes (kg m^2). As a 6x6 matrix (`[linear; angular]`):
/// `[[m I, -m [c]x], [m [c]x, I_c - m [c]x [c]x]]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the body frame (m).
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, body axes (kg m^2).
    pub rotational: Matrix3<f64>,
}

impl Default for Inertia {
    fn default() -> Self {
        Self::zero()
    }
}

impl Inertia {
    /// Builds an inertia without validity checks (use for data already validated, or for
    /// deliberately accepted negligible bodies).
    #[must_use]
    pub fn new(mass: f64, com: Vector3<f64>, rotational: Matrix3<f64>) -> Self {
        Self {
            mass,
            com,
            rotational,
        }
    }

    /// Builds an inertia, checking physical validity: finite entries, `mass > 0`, symmetric
    /// positive-definite rotational inertia whose principal moments satisfy the triangle
    /// inequality (with a relative tolerance of `1e-9`).
    ///
    /// # Errors
    /// [`CoreError::NonPhysicalInertia`] naming the violated condition.
    pub fn try_new(
        mass: f64,
        com: Vector3<f64>,
        rotational: Matrix3<f64>,
    ) -> Result<Self, CoreError> {
        let i = Self::new(mass, com, rotational);
        match i.check() {
            Some(v) => Err(CoreError::NonPhysicalInertia(v)),
            None => Ok(i),
        }
    }

    /// The first violated physical-validity condition, if any (see [`Inertia::try_new`]).
    #[must_use]
    pub fn check(&self) -> Option<InertiaViolation> {
        let all_finite = self.mass.is_finite()
            && self.com.iter().all(|x| x.is_finite())
            && self.rotational.iter().all(|x| x.is_finite());
        if !all_finite {
            return Some(InertiaViolation::NonFinite);
        }
        if self.mass <= 0.0 {
            return Some(InertiaViolation::NonPositiveMass { mass: self.mass });
        }
        let i = &self.rotational;
        let scale = i.amax().max(f64::MIN_POSITIVE);
        let asym = (i - i.transpose()).amax();
        if asym > 1e-9 * scale {
            return Some(InertiaViolation::Asymmetric { asymmetry: asym });
        }
        let sym = (i + i.transpose()) * 0.5;
        let mut ev: [f64; 3] = sym.symmetric_eigenvalues().into();
        ev.sort_by(f64::total_cmp);
        if ev[0] <= 0.0 {
            return Some(InertiaViolation::NotPositiveDefinite {
                min_eigenvalue: ev[0],
            });
        }
        if ev[0] + ev[1] < ev[2] * (1.0 - 1e-9) {
            return Some(InertiaViolation::TriangleInequality {
                principal_moments: ev,
            });
        }
        None
    }

    /// The zero inertia (a massless body).
    #[must_use]
    pub fn zero() -> Self {
        Self::new(0.0, Vector3::zeros(), Matrix3::zeros())
    }

    /// A point mass `mass` (kg) at `com` (m).
    #[must_use]
    pub fn point_mass(mass: f64, com: Vector3<f64>) -> Self {
        Self::new(mass, com, Matrix3::zeros())
    }

    /// Rotational inertia about the body frame origin: `I_c - m [c]x [c]x` (kg m^2).
    #[must_use]
    pub fn rotational_at_origin(&self) -> Matrix3<f64> {
        let c = skew(&self.com);
        self.rotational - c * c * self.mass
    }

    /// The 6x6 matrix `[[m I, -m [c]x], [m [c]x, I_c - m [c]x [c]x]]`.
    #[must_use]
    pub fn matrix(&self) -> Matrix6<f64> {
        let mut m = Matrix6::zeros();
        let mc = skew(&self.com) * self.mass;
        m.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * self.mass));
        m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-mc));
        m.fixed_view_mut::<3, 3>(3, 0).copy_from(&mc);
        m.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&self.rotational_at_origin());
        m
    }

    /// Momentum `h = I V`: `h_lin = m (v - c x w)`, `h_ang = I_c w + c x h_lin`.
    #[must_use]
    #[inline]
    pub fn mul_motion(&self, m: &Motion) -> Force {
        let lin = (m.linear - self.com.cross(&m.angular)) * self.mass;
        Force::new(lin, self.rotational * m.angular + self.com.cross(&lin))
    }

    /// The same body's inertia expressed in frame `A`, given `X_AB` (the body frame is `B`).
    #[must_use]
    #[inline]
    pub fn transformed(&self, x_ab: &Se3) -> Inertia {
        Inertia::new(
            self.mass,
            x_ab.act_point(&self.com),
            x_ab.rotation * self.rotational * x_ab.rotation.transpose(),
        )
    }

    /// The same body's inertia in frame `A` given `X_BA` (inverse action).
    #[must_use]
    #[inline]
    pub fn inv_transformed(&self, x_ba: &Se3) -> Inertia {
        let rt = x_ba.rotation.transpose();
        Inertia::new(
            self.mass,
            x_ba.inv_act_point(&self.com),
            rt * self.rotational * x_ba.rotation,
        )
    }

    /// The same body with its reference frame translated by `-d`: the inertia expressed in a
    /// frame with the same axes whose origin is at `d` (m) in the current frame (parallel
    /// axis theorem applied by [`Inertia::rotational_at_origin`]).
    #[must_use]
    pub fn shifted(&self, d: &Vector3<f64>) -> Inertia {
        Inertia::new(self.mass, self.com - d, self.rotational)
    }

    /// Kinetic energy `1/2 V^T I V` (J).
    #[must_use]
    pub fn kinetic_energy(&self, v: &Motion) -> f64 {
        0.5 * v.dot(&self.mul_motion(v))
    }
}

impl Add for Inertia {
    type Output = Inertia;
    /// Sum of two inertias expressed in the same frame (rigidly attached bodies); exact,
    /// including the parallel-axis terms.
    fn add(self, o: Inertia) -> Inertia {
        let m = self.mass + o.mass;
        if m == 0.0 {
            return Inertia::new(0.0, Vector3::zeros(), self.rotational + o.rotational);
        }
        let c = (self.com * self.mass + o.com * o.mass) / m;
        let d = skew(&(self.com - o.com));
        let rot = self.rotational + o.rotational - d * d * (self.mass * o.mass / m);
        Inertia::new(m, c, rot)
    }
}
