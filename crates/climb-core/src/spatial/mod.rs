//! Spatial algebra on nalgebra fixed-size types, in Pinocchio's `[linear; angular]` order.
//!
//! # Frame convention
//!
//! A rigid transform `X_AB: Se3` is the pose of frame `B` in frame `A`: its rotation `R_AB`
//! maps `B` coordinates to `A` coordinates and its translation `p_AB` is the position of `B`'s
//! origin in `A`, so a point maps as `p_A = R_AB p_B + p_AB`. Composition follows the letters:
//! `X_AC = X_AB * X_BC`.
//!
//! A spatial [`Motion`] (twist) `V = [v; w]` and a spatial [`Force`] (wrench) `F = [f; n]` are
//! stored linear part first, then angular part (`docs/conventions.md`). Both are expressed in a
//! frame, at that frame's origin: `V_B = [v_B; w_B]` has `v_B` the velocity of the material point
//! at `B`'s origin, in `B`'s axes. Featherstone's book, the paper's eq. 5, DART and MuJoCo are
//! angular-first: reorder at those boundaries.
//!
//! - `X_AB.act_motion(V_B)` gives `V_A` (Featherstone's `X` acting on motions, Pinocchio's
//!   `act`), `X_AB.act_force(F_B)` gives `F_A` (the dual action `X*`);
//!   [`Se3::action_matrix`] and [`Se3::dual_action_matrix`] are the 6x6 matrices.
//! - `m.cross_motion(m2)` is `m x m2`, `m.cross_force(f)` is `m x* f`; the duality
//!   `<m x m2, f> = -<m2, m x* f>` holds.
//! - [`Inertia`] holds the mass, the centre of mass `c` in the body frame and the rotational
//!   inertia about the centre of mass, in the body frame's axes.
//!
//! Quaternions cross the `q` boundary as `(x, y, z, w)` ([`quat_from_xyzw`], [`quat_to_xyzw`]).

mod force;
mod inertia;
mod motion;
mod quaternion;
mod se3;

pub use force::Force;
pub use inertia::{Inertia, InertiaViolation};
pub use motion::Motion;
pub use quaternion::{
    exp3, exp6, exp6_quat, log3, log6, normalize_quat, quat_exp, quat_from_xyzw, quat_log,
    quat_to_xyzw,
};
pub use se3::Se3;

use nalgebra::{Matrix3, Vector3};

/// The skew-symmetric matrix `[v]x` with `[v]x u = v x u`.
#[must_use]
#[inline]
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The vector `v` of a skew-symmetric matrix `S = [v]x` (takes the antisymmetric part of `S`).
#[must_use]
#[inline]
pub fn unskew(s: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        0.5 * (s[(2, 1)] - s[(1, 2)]),
        0.5 * (s[(0, 2)] - s[(2, 0)]),
        0.5 * (s[(1, 0)] - s[(0, 1)]),
    )
}
