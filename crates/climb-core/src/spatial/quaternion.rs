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

/// Below this rotation angle (rad) [`exp6_quat`] uses Taylor series: 3 terms leave a truncation
/// error below `1e-17`, and above it the closed form of `(t - sin t) / t^3` loses at most
/// `~6 eps / t^2 < 1.4e-11` relative, which the factor `t^2` it multiplies brings under `1e-15`.
const EXP6_TAYLOR_ANGLE: f64 = 1e-2;

/// `(a, cos(t/2), c)` with `a = sin(t/2) / t` and `c = (t - sin t) / t^3` for `t^2 = t2`; the
/// left-Jacobian coefficient `b = (1 - cos t) / t^2` is `2 a^2` exactly. Taylor series below
/// [`EXP6_TAYLOR_ANGLE`].
#[inline]
fn exp6_coefficients(t2: f64) -> (f64, f64, f64) {
    if t2 < EXP6_TAYLOR_ANGLE * EXP6_TAYLOR_ANGLE {
        let t4 = t2 * t2;
        (
            0.5 - t2 / 48.0 + t4 / 3840.0,
            (0.5 * t2.sqrt()).cos(),
            1.0 / 6.0 - t2 / 120.0 + t4 / 5040.0,
        )
    } else {
        let t = t2.sqrt();
        let (sh, ch) = (0.5 * t).sin_cos();
        (sh / t, ch, (t - 2.0 * sh * ch) / (t2 * t))
    }
}

/// The SE(3) exponential of a twist `nu = [v; w]` in quaternion form: `(quat, p)` with `quat`
/// the rotation of [`exp6`] (`quat_exp(w)`, to rounding) and `p = V(w) v` its translation (m),
/// where `V(w) = I + b [w]x + c [w]x^2` is the left Jacobian of SO(3), `b = (1 - cos t) / t^2`,
/// `c = (t - sin t) / t^3`, `t = |w|`.
///
/// Closed form, no rotation matrix and no matrix-to-quaternion conversion, no allocation: with
/// `a = sin(t/2) / t` the quaternion is `(cos(t/2), a w)` and `b = 2 a^2` exactly; `a` and `c`
/// switch to their Taylor series below `t = 1e-2` (no cancellation near `t = 0`).
#[must_use]
pub fn exp6_quat(nu: &Motion) -> (UnitQuaternion<f64>, Vector3<f64>) {
    let w = &nu.angular;
    let v = &nu.linear;
    let (a, ch, c) = exp6_coefficients(w.norm_squared());
    let wv = w.cross(v);
    let p = v + wv * (2.0 * a * a) + w.cross(&wv) * c;
    let quat = UnitQuaternion::new_unchecked(Quaternion::new(ch, w.x * a, w.y * a, w.z * a));
    (quat, p)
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

/// The left Jacobian `V(w)` of SO(3): `exp6([v; w])` has translation `V(w) v`
/// (coefficients from [`exp6_coefficients`], free of cancellation near `t = 0`).
fn so3_left_jacobian(w: &Vector3<f64>) -> Matrix3<f64> {
    let (a, _, c) = exp6_coefficients(w.norm_squared());
    let s = skew(w);
    Matrix3::identity() + s * (2.0 * a * a) + s * s * c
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Twists spanning the regimes: zero, tiny, both sides of the Taylor switch, generic,
    /// and rotation angles near and at `pi`.
    fn twists() -> Vec<Motion> {
        let dir = Vector3::new(0.36, -0.48, 0.8); // unit
        let lin = Vector3::new(0.7, -1.3, 0.4);
        let mut out = vec![Motion::new(lin, Vector3::zeros())];
        for t in [
            1e-12,
            1e-7,
            1e-4,
            EXP6_TAYLOR_ANGLE * (1.0 - 1e-9),
            EXP6_TAYLOR_ANGLE * (1.0 + 1e-9),
            0.3,
            1.0,
            2.5,
            std::f64::consts::PI - 1e-6,
            std::f64::consts::PI,
            4.0,
        ] {
            out.push(Motion::new(lin, dir * t));
            out.push(Motion::new(-lin * 0.1, Vector3::new(-0.6, 0.0, 0.8) * t));
        }
        out
    }

    #[test]
    fn exp6_quat_matches_the_matrix_exponential() {
        for nu in twists() {
            let (quat, p) = exp6_quat(&nu);
            let x = exp6(&nu);
            let r = quat.to_rotation_matrix().into_inner();
            let scale = 1.0 + nu.linear.norm() * (1.0 + nu.angular.norm());
            assert!((r - x.rotation).amax() < 1e-14, "{nu:?}");
            assert!((p - x.translation).amax() < 1e-14 * scale, "{nu:?}");
            assert!((quat.into_inner().norm() - 1.0).abs() < 1e-15, "{nu:?}");
            // Same quaternion as `quat_exp` (not merely the same rotation).
            let qe = quat_exp(&nu.angular);
            assert!((quat.coords - qe.coords).amax() < 1e-15, "{nu:?}");
        }
    }

    /// Independent check of the translation: `V(w) v = int_0^1 exp3(s w) v ds` (Simpson's
    /// rule on 4000 intervals, through the Rodrigues matrix).
    #[test]
    fn exp6_quat_translation_is_the_integral_of_the_rotating_velocity() {
        let n = 4000;
        for nu in twists() {
            let f = |s: f64| exp3(&(nu.angular * s)) * nu.linear;
            let mut sum = f(0.0) + f(1.0);
            for i in 1..n {
                let s = i as f64 / n as f64;
                sum += f(s) * if i % 2 == 1 { 4.0 } else { 2.0 };
            }
            let want = sum / (3.0 * n as f64);
            let (_, p) = exp6_quat(&nu);
            assert!((p - want).amax() < 1e-13, "{nu:?}: {p:?} vs {want:?}");
        }
    }

    #[test]
    fn exp6_quat_is_continuous_across_the_taylor_switch() {
        let lin = Vector3::new(1.0, 2.0, -3.0);
        let at = |f: f64| exp6_quat(&Motion::new(lin, Vector3::new(0.0, 0.0, f)));
        let below = at(EXP6_TAYLOR_ANGLE * (1.0 - 1e-14));
        let above = at(EXP6_TAYLOR_ANGLE * (1.0 + 1e-14));
        assert!((below.0.coords - above.0.coords).amax() < 2e-15);
        assert!((below.1 - above.1).amax() < 2e-15);
    }

    #[test]
    fn exp6_quat_translation_analytic_cases() {
        // Pure translation: p = v.
        let v = Vector3::new(0.3, -0.2, 0.1);
        let (q, p) = exp6_quat(&Motion::new(v, Vector3::zeros()));
        assert_eq!(q.coords, UnitQuaternion::identity().coords);
        assert_eq!(p, v);
        // Screw about z with pitch: v = (0, 0, h) along the axis is unchanged; v = (r, 0, 0)
        // perpendicular with t = pi/2 maps to r (sin t / t, (1 - cos t) / t, 0).
        let t = std::f64::consts::FRAC_PI_2;
        let w = Vector3::new(0.0, 0.0, t);
        let (_, p) = exp6_quat(&Motion::new(Vector3::new(0.0, 0.0, 0.7), w));
        assert!((p - Vector3::new(0.0, 0.0, 0.7)).amax() < 1e-16);
        let (_, p) = exp6_quat(&Motion::new(Vector3::new(2.0, 0.0, 0.0), w));
        let want = Vector3::new(2.0 * t.sin() / t, 2.0 * (1.0 - t.cos()) / t, 0.0);
        assert!((p - want).amax() < 1e-15, "{p:?} vs {want:?}");
    }
}
