//! Quaternion and exponential-map utilities (SO(3) and SE(3)).
//!
//! At the `q` boundary quaternions are `(x, y, z, w)` (Pinocchio's order); nalgebra stores
//! them as `(i, j, k, w)` too, but its constructor `Quaternion::new` takes `w` first, so use
//! [`quat_from_xyzw`] and [`quat_to_xyzw`] rather than building them by hand.

use super::{Motion, Se3, skew, unskew};
use crate::CoreError;
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

/// Builds a unit quaternion from `(x, y, z, w)`, normalising it.
///
/// # Errors
/// [`CoreError::NonFinite`] if a component is not finite, [`CoreError::InvalidParameter`] if
/// the norm is below `1e-12` (no rotation can be recovered).
pub fn quat_from_xyzw(xyzw: &[f64; 4]) -> Result<UnitQuaternion<f64>, CoreError> {
    if let Some(i) = xyzw.iter().position(|x| !x.is_finite()) {
        return Err(CoreError::NonFinite {
            what: "quaternion",
            index: i,
        });
    }
    let q = Quaternion::new(xyzw[3], xyzw[0], xyzw[1], xyzw[2]);
    let n = q.norm();
    if n < 1e-12 {
        return Err(CoreError::InvalidParameter {
            name: "quaternion norm",
            value: n,
            reason: "a quaternion must have non-zero norm",
        });
    }
    Ok(UnitQuaternion::new_unchecked(q / n))
}

/// The `(x, y, z, w)` components of a unit quaternion.
#[must_use]
pub fn quat_to_xyzw(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.i, q.j, q.k, q.w]
}

/// Normalises `(x, y, z, w)` in place; returns the norm before normalisation (0 when the input
/// was zero, in which case it is set to the identity `(0, 0, 0, 1)`).
pub fn normalize_quat(xyzw: &mut [f64; 4]) -> f64 {
    let n = xyzw.iter().map(|x| x * x).sum::<f64>().sqrt();
    if n > 0.0 && n.is_finite() {
        xyzw.iter_mut().for_each(|x| *x /= n);
    } else {
        *xyzw = [0.0, 0.0, 0.0, 1.0];
    }
    n
}

/// The SO(3) exponential (Rodrigues): the rotation by angle `|w|` (rad) about `w / |w|`.
#[must_use]
pub fn exp3(w: &Vector3<f64>) -> Matrix3<f64> {
    let t2 = w.norm_squared();
    let t = t2.sqrt();
    let (a, b) = if t < 1e-4 {
        // Taylor series of sin(t)/t and (1 - cos t)/t^2.
        (
            1.0 - t2 / 6.0 + t2 * t2 / 120.0,
            0.5 - t2 / 24.0 + t2 * t2 / 720.0,
        )
    } else {
        (t.sin() / t, (1.0 - t.cos()) / t2)
    };
    let s = skew(w);
    Matrix3::identity() + s * a + s * s * b
}

/// The SO(3) logarithm: the rotation vector `w` (rad) with `exp3(w) = R`, `|w| <= pi`.
#[must_use]
pub fn log3(r: &Matrix3<f64>) -> Vector3<f64> {
    // s = sin(t) axis, c = cos(t).
    let s = unskew(r);
    let c = 0.5 * (r.trace() - 1.0);
    if c > -0.9 {
        let sn = s.norm();
        let t = sn.atan2(c);
        let k = if t < 1e-4 {
            1.0 + t * t / 6.0
        } else {
            t / t.sin()
        };
        s * k
    } else {
        // Near pi: sin(t) is small, go through the quaternion.
        quat_log(&UnitQuaternion::from_matrix(r))
    }
}

/// The quaternion of `exp3(w)`.
#[must_use]
pub fn quat_exp(w: &Vector3<f64>) -> UnitQuaternion<f64> {
    let t2 = w.norm_squared();
    let t = t2.sqrt();
    let half = 0.5 * t;
    let s = if t < 1e-4 {
        0.5 - t2 / 48.0
    } else {
        half.sin() / t
    };
    UnitQuaternion::new_unchecked(Quaternion::new(half.cos(), w.x * s, w.y * s, w.z * s))
}

/// The rotation vector `w` (rad, `|w| <= pi`) of a unit quaternion (`quat_exp(w) = +-q`).
#[must_use]
pub fn quat_log(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    // Use the hemisphere with w >= 0 so that the angle is in [0, pi].
    let (w, v) = if q.w < 0.0 {
        (-q.w, -q.imag())
    } else {
        (q.w, q.imag())
    };
    let vn = v.norm();
    let angle = 2.0 * vn.atan2(w);
    if vn < 1e-8 {
        // angle ~ 2 vn / w, so angle / vn ~ 2 / w (w ~ 1 here).
        v * (2.0 / w)
    } else {
        v * (angle / vn)
    }
}

/// The left Jacobian `V(w)` of SO(3): `exp6([v; w])` has translation `V(w) v`.
fn so3_left_jacobian(w: &Vector3<f64>) -> Matrix3<f64> {
    let t2 = w.norm_squared();
    let t = t2.sqrt();
    let (b, c) = if t < 1e-4 {
        (0.5 - t2 / 24.0, 1.0 / 6.0 - t2 / 120.0)
    } else {
        ((1.0 - t.cos()) / t2, (t - t.sin()) / (t2 * t))
    };
    let s = skew(w);
    Matrix3::identity() + s * b + s * s * c
}

/// The SE(3) exponential of a twist `[v; w]` (Pinocchio's `exp6`): the pose reached after
/// moving with constant body twist `nu` for one second.
#[must_use]
pub fn exp6(nu: &Motion) -> Se3 {
    Se3::new(
        exp3(&nu.angular),
        so3_left_jacobian(&nu.angular) * nu.linear,
    )
}

/// The SE(3) logarithm (Pinocchio's `log6`): the twist `nu` with `exp6(nu) = X`.
#[must_use]
pub fn log6(x: &Se3) -> Motion {
    let w = log3(&x.rotation);
    let t2 = w.norm_squared();
    let t = t2.sqrt();
    // V^-1 = I - [w]/2 + d [w]^2 with d = (1 - t sin t / (2 (1 - cos t))) / t^2.
    let d = if t < 1e-4 {
        1.0 / 12.0 + t2 / 720.0
    } else {
        (1.0 - t * t.sin() / (2.0 * (1.0 - t.cos()))) / t2
    };
    let s = skew(&w);
    let vinv = Matrix3::identity() - s * 0.5 + s * s * d;
    Motion::new(vinv * x.translation, w)
}
