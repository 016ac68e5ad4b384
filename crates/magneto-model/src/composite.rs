//! Spatial inertia stored about the frame origin, for fast composite-inertia sums.
//!
//! `climb_core::spatial::Inertia` stores the rotational inertia about the CoM, which makes
//! sums cost a parallel-axis shift each; here the inertia is kept as `(m, h = m c, I_O)` with
//! `I_O` about the frame origin, so summing is ten additions and a rigid transform needs no
//! shift (used by CRBA, the CoM Jacobian and the centroidal map). Hand-written because it is
//! the inner loop of those algorithms.

use climb_core::spatial::{Force, Inertia, Motion, Se3, skew};
use nalgebra::{Matrix3, Vector3};
use std::ops::AddAssign;

/// `(mass, first moment, rotational inertia about the origin)` of a body in some frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct InertiaO {
    /// Mass (kg).
    pub m: f64,
    /// First moment `m c` (kg m).
    pub h: Vector3<f64>,
    /// Rotational inertia about the frame origin (kg m^2).
    pub io: Matrix3<f64>,
}

impl InertiaO {
    pub(crate) fn zero() -> Self {
        Self {
            m: 0.0,
            h: Vector3::zeros(),
            io: Matrix3::zeros(),
        }
    }

    pub(crate) fn from_inertia(i: &Inertia) -> Self {
        Self {
            m: i.mass,
            h: i.com * i.mass,
            io: i.rotational_at_origin(),
        }
    }

    /// The same body expressed in frame `A`, given `X_AB` (this inertia is in `B`):
    /// `h_A = R h + m t`, `I_OA = R I_O R^T - [Rh]x[t]x - [t]x[Rh]x - m [t]x^2`, using
    /// `[a]x[b]x = b a^T - (a.b) I` and the symmetry of `I_O` (45 multiplications for the
    /// rotation, 6 symmetric entries for the shift).
    #[inline(always)]
    pub(crate) fn transformed(&self, x: &Se3) -> Self {
        let r = &x.rotation;
        let t = &x.translation;
        let m = self.m;
        let rh = r * self.h;
        // A = R I_O.
        let a = r * self.io;
        let th2 = 2.0 * t.dot(&rh) + m * t.norm_squared();
        let mut io = Matrix3::zeros();
        for i in 0..3 {
            for j in i..3 {
                // (R I_O R^T)_ij - t_i rh_j - rh_i t_j - m t_i t_j.
                let mut v = a[(i, 0)] * r[(j, 0)] + a[(i, 1)] * r[(j, 1)] + a[(i, 2)] * r[(j, 2)]
                    - t[i] * rh[j]
                    - rh[i] * t[j]
                    - m * t[i] * t[j];
                if i == j {
                    v += th2;
                }
                io[(i, j)] = v;
                io[(j, i)] = v;
            }
        }
        Self {
            m,
            h: rh + t * m,
            io,
        }
    }

    /// Momentum `[m v - h x w; I_O w + h x v]`.
    #[inline(always)]
    pub(crate) fn mul_motion(&self, v: &Motion) -> Force {
        Force::new(
            v.linear * self.m - self.h.cross(&v.angular),
            self.io * v.angular + self.h.cross(&v.linear),
        )
    }

    /// The 6x6 matrix `[[m I, -[h]x], [[h]x, I_O]]` (`[linear; angular]`).
    pub(crate) fn matrix(&self) -> nalgebra::Matrix6<f64> {
        let mut out = nalgebra::Matrix6::zeros();
        let hx = skew(&self.h);
        out.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * self.m));
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-hx));
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&hx);
        out.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.io);
        out
    }

    /// Back to CoM form (for `m > 0`; a massless body maps to zero).
    #[allow(dead_code)]
    pub(crate) fn to_inertia(self) -> Inertia {
        if self.m <= 0.0 {
            return Inertia::new(0.0, Vector3::zeros(), self.io);
        }
        let c = self.h / self.m;
        let s = skew(&c);
        Inertia::new(self.m, c, self.io + s * s * self.m)
    }
}

impl AddAssign for InertiaO {
    #[inline]
    fn add_assign(&mut self, o: Self) {
        self.m += o.m;
        self.h += o.h;
        self.io += o.io;
    }
}
