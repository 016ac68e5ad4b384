//! Friction cones: the linearised pyramid of eq. 6/26, its block-diagonal stack, the exact
//! second-order cone, the rectangular contact wrench cone (Caron et al. 2015) and the weighted
//! inverse of appendix 8.2.
//!
//! Every force here is a contact force `f = (f_x, f_y, f_z)` (N) expressed in the contact
//! frame `C` (z along the surface normal, into the robot; docs/conventions.md), and a wrench is
//! `w = [f; tau]` (N, N m) at the pad centre in `C`, force first (the workspace's
//! `[linear; angular]` order). A constraint matrix `U` means `U f >= 0` (or `U f >= rhs` where
//! a right-hand side is returned).
//!
//! ```
//! use climb_core::cone::{cone_weighted_inverse_into, friction_pyramid, pyramid_margin};
//! use nalgebra::{SMatrix, Vector3};
//! let f = Vector3::new(1.0, 0.5, 10.0); // N, in the contact frame
//! assert!((friction_pyramid(0.6).unwrap() * f).min() >= 0.0);
//! assert!(pyramid_margin(0.6, &f) > 0.0);
//!
//! // Three contacts sharing a 6-D wrench: f = A_W^+ b (appendix 8.2), allocation-free.
//! let a = SMatrix::<f64, 6, 9>::from_fn(|i, j| if i == j % 6 { 1.0 } else { 0.1 * (i + j) as f64 });
//! let mut a_inv = SMatrix::<f64, 9, 6>::zeros();
//! cone_weighted_inverse_into(&a, &[0.5, 0.6, 0.7], &mut a_inv).unwrap();
//! assert!((a * a_inv - SMatrix::<f64, 6, 6>::identity()).amax() < 1e-10);
//! ```

// `!(x > 0.0)` is used on purpose: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::CoreError;
use nalgebra::{
    Cholesky, DMatrix, DVector, Dim, Matrix, Matrix6, SMatrix, Storage, StorageMut, U6, Vector3,
    Vector6,
};

/// Rows of the linearised friction pyramid `U_f(mu)` (eq. 6 and eq. 26).
pub const PYRAMID_ROWS: usize = 5;

/// Rows of [`contact_wrench_cone`] without the optional maximum-normal-force row.
pub const CWC_ROWS: usize = 17;

fn check_mu(mu: f64) -> Result<(), CoreError> {
    if mu.is_finite() && mu > 0.0 {
        Ok(())
    } else {
        Err(CoreError::InvalidParameter {
            name: "mu",
            value: mu,
            reason: "friction coefficient must be finite and > 0",
        })
    }
}

/// `mu~ = mu / sqrt(2)`: the half-width of the pyramid inscribed in the cone of slope `mu`.
#[must_use]
pub fn inscribed_mu(mu: f64) -> f64 {
    mu * std::f64::consts::FRAC_1_SQRT_2
}

/// The linearised friction pyramid `U_f(mu)` of eq. 6/26, rows
/// `f_z >= 0`, `f_x + mu~ f_z >= 0`, `-f_x + mu~ f_z >= 0`, `f_y + mu~ f_z >= 0`,
/// `-f_y + mu~ f_z >= 0` with `mu~ = mu / sqrt(2)`, so `U_f f >= 0` (`f` in `C`).
///
/// The pyramid is inscribed in the exact cone `||f_t|| <= mu f_z`: its edges
/// `(+-mu~, +-mu~, 1) f_z` lie on the cone.
///
/// # Errors
/// [`CoreError::InvalidParameter`] (`"mu"`) unless `mu` is finite and `> 0`.
pub fn friction_pyramid(mu: f64) -> Result<SMatrix<f64, 5, 3>, CoreError> {
    check_mu(mu)?;
    let m = inscribed_mu(mu);
    Ok(SMatrix::<f64, 5, 3>::from_row_slice(&[
        0.0, 0.0, 1.0, //
        1.0, 0.0, m, //
        -1.0, 0.0, m, //
        0.0, 1.0, m, //
        0.0, -1.0, m, //
    ]))
}

/// The block-diagonal stack `D = diag(U_f(mu_1), ..., U_f(mu_n))` (appendix 8.2) for `n`
/// contacts, with an optional maximum-normal-force row `-f_z >= -f_max` per contact.
///
/// Returns `(D, d)` with the constraint `D f >= d`, `f = (f_1; ...; f_n)` stacked contact
/// forces (each in its own contact frame). Each contact takes 5 rows (6 with `max_normal`):
/// the rows of [`friction_pyramid`], then the maximum-force row. `d` is zero except `-f_max`
/// on those rows. Use [`friction_pyramid_stack_into`] in hot paths.
///
/// # Errors
/// As [`friction_pyramid_stack_into`].
pub fn friction_pyramid_stack(
    mu: &[f64],
    max_normal: Option<f64>,
) -> Result<(DMatrix<f64>, DVector<f64>), CoreError> {
    let rows = mu.len() * (PYRAMID_ROWS + usize::from(max_normal.is_some()));
    let mut d = DMatrix::zeros(rows, 3 * mu.len());
    let mut rhs = DVector::zeros(rows);
    friction_pyramid_stack_into(mu, max_normal, &mut d, &mut rhs)?;
    Ok((d, rhs))
}

/// Allocation-free [`friction_pyramid_stack`]: fills caller-provided `d`
/// (`n (5 or 6) x 3n`) and `rhs`.
///
/// # Errors
/// [`CoreError::InvalidParameter`] for a bad `mu` (see [`friction_pyramid`]) or a
/// `max_normal` that is not finite and `> 0`; [`CoreError::DimensionMismatch`] when `d` or
/// `rhs` has the wrong shape.
pub fn friction_pyramid_stack_into(
    mu: &[f64],
    max_normal: Option<f64>,
    d: &mut DMatrix<f64>,
    rhs: &mut DVector<f64>,
) -> Result<(), CoreError> {
    let per = PYRAMID_ROWS + usize::from(max_normal.is_some());
    let n = mu.len();
    crate::error::check_dims([
        ("pyramid stack rows", n * per, d.nrows()),
        ("pyramid stack cols", 3 * n, d.ncols()),
        ("pyramid stack rhs", n * per, rhs.len()),
    ])?;
    if let Some(f) = max_normal
        && !(f.is_finite() && f > 0.0)
    {
        return Err(CoreError::InvalidParameter {
            name: "max_normal",
            value: f,
            reason: "maximum normal force must be finite and > 0",
        });
    }
    d.fill(0.0);
    rhs.fill(0.0);
    for (k, &m) in mu.iter().enumerate() {
        let u = friction_pyramid(m)?;
        let (r0, c0) = (k * per, 3 * k);
        d.fixed_view_mut::<5, 3>(r0, c0).copy_from(&u);
        if let Some(f) = max_normal {
            d[(r0 + 5, c0 + 2)] = -1.0;
            rhs[r0 + 5] = -f;
        }
    }
    Ok(())
}

/// Signed margin of `f` (N, in `C`) in the pyramid `U_f(mu)`: `min_i (U_f f)_i / ||U_f,i||`.
///
/// Each term is the signed Euclidean distance from `f` to the plane of face `i`, so for `f`
/// inside the pyramid the margin is its exact distance to the boundary (N); it is negative
/// outside (then a lower bound of minus the distance). `mu` is not validated (hot path): pass a
/// positive finite value.
#[must_use]
pub fn pyramid_margin(mu: f64, f: &Vector3<f64>) -> f64 {
    let m = inscribed_mu(mu);
    let side = 1.0 / (1.0 + m * m).sqrt();
    let fz = f.z;
    let t = m * fz;
    let lateral = (t - f.x.abs()).min(t - f.y.abs()) * side;
    fz.min(lateral)
}

/// Whether `f` (N, in `C`) is in the exact friction cone `||(f_x, f_y)|| <= mu f_z`
/// (eqs. 16-17 without the magnet term), with a tolerance `tol >= 0` on
/// [`friction_cone_margin`].
#[must_use]
pub fn in_friction_cone(mu: f64, f: &Vector3<f64>, tol: f64) -> bool {
    friction_cone_margin(mu, f) >= -tol
}

/// Signed margin of the exact second-order cone: `mu f_z - ||(f_x, f_y)||` (N). Non-negative
/// exactly inside the cone, zero on its surface.
#[must_use]
pub fn friction_cone_margin(mu: f64, f: &Vector3<f64>) -> f64 {
    mu * f.z - f.x.hypot(f.y)
}

/// The rectangular contact wrench cone of Caron, Pham and Nakamura (RSS 2015), with the
/// inscribed pyramid's `mu~ = mu / sqrt(2)` in place of `mu` (the pyramid of eq. 6, as in eq. 4
/// of the paper).
///
/// For a flat rectangular pad of half-sizes `x_half = X` (along `x_C`) and `y_half = Y` (m),
/// the wrench `w = [f_x, f_y, f_z, tau_x, tau_y, tau_z]` (N, N m; at the pad centre, in `C`) is
/// realisable by forces in the pyramid `U_f(mu)` at the four corners iff `U w >= 0` with these
/// 17 rows, in order:
///
/// | rows | constraint |
/// | --- | --- |
/// | 0 | `f_z >= 0` (unilateral) |
/// | 1-4 | `+-f_x + mu~ f_z >= 0`, `+-f_y + mu~ f_z >= 0` (friction, as eq. 26) |
/// | 5-8 | `-+tau_x + Y f_z >= 0`, `-+tau_y + X f_z >= 0` (centre of pressure in the pad) |
/// | 9-12 | `tau_z >= -mu~ (X + Y) f_z + |Y f_x - mu~ tau_x| + |X f_y - mu~ tau_y|` (4 sign choices) |
/// | 13-16 | `tau_z <= mu~ (X + Y) f_z - |Y f_x + mu~ tau_x| - |X f_y + mu~ tau_y|` (4 sign choices) |
///
/// With `max_normal = Some(f_max)` an 18th row `-f_z >= -f_max` is appended; the returned
/// right-hand side `rhs` (constraint `U w >= rhs`) is zero except on that row.
///
/// # Errors
/// [`CoreError::InvalidParameter`] for a bad `mu`, non-positive or non-finite half-sizes, or
/// a bad `max_normal`.
pub fn contact_wrench_cone(
    mu: f64,
    x_half: f64,
    y_half: f64,
    max_normal: Option<f64>,
) -> Result<(DMatrix<f64>, DVector<f64>), CoreError> {
    check_mu(mu)?;
    for (name, v) in [("x_half", x_half), ("y_half", y_half)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(CoreError::InvalidParameter {
                name,
                value: v,
                reason: "pad half-size must be finite and > 0 (m)",
            });
        }
    }
    if let Some(f) = max_normal
        && !(f.is_finite() && f > 0.0)
    {
        return Err(CoreError::InvalidParameter {
            name: "max_normal",
            value: f,
            reason: "maximum normal force must be finite and > 0",
        });
    }
    let base = contact_wrench_cone_rows(mu, x_half, y_half);
    let rows = CWC_ROWS + usize::from(max_normal.is_some());
    let mut u = DMatrix::zeros(rows, 6);
    let mut rhs = DVector::zeros(rows);
    let mut set = |r: usize, v: [f64; 6]| {
        for (c, &e) in v.iter().enumerate() {
            u[(r, c)] = e;
        }
    };
    for (r, row) in base.iter().enumerate() {
        set(r, *row);
    }
    if let Some(f) = max_normal {
        set(CWC_ROWS, [0.0, 0.0, -1.0, 0.0, 0.0, 0.0]);
        rhs[CWC_ROWS] = -f;
    }
    Ok((u, rhs))
}

/// The 17 rows of [`contact_wrench_cone`] as a fixed-size array (no allocation, no checks):
/// row `i` is `U_i` with `U_i w >= 0`, in the order of that table. `mu >= 0` (with `mu = 0`
/// the friction and yaw rows forbid any tangential force and yaw torque); the half-sizes must
/// be positive. The whole-body controller writes these rows into its QP every tick.
#[must_use]
pub fn contact_wrench_cone_rows(mu: f64, x_half: f64, y_half: f64) -> [[f64; 6]; CWC_ROWS] {
    let m = inscribed_mu(mu);
    let (x, y) = (x_half, y_half);
    let mut u = [[0.0; 6]; CWC_ROWS];
    u[0] = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
    u[1] = [1.0, 0.0, m, 0.0, 0.0, 0.0];
    u[2] = [-1.0, 0.0, m, 0.0, 0.0, 0.0];
    u[3] = [0.0, 1.0, m, 0.0, 0.0, 0.0];
    u[4] = [0.0, -1.0, m, 0.0, 0.0, 0.0];
    u[5] = [0.0, 0.0, y, -1.0, 0.0, 0.0];
    u[6] = [0.0, 0.0, y, 1.0, 0.0, 0.0];
    u[7] = [0.0, 0.0, x, 0.0, -1.0, 0.0];
    u[8] = [0.0, 0.0, x, 0.0, 1.0, 0.0];
    let mut r = 9;
    // tau_z + mu~(X+Y) f_z - s1 (Y f_x - mu~ tau_x) - s2 (X f_y - mu~ tau_y) >= 0
    for s1 in [1.0, -1.0] {
        for s2 in [1.0, -1.0] {
            u[r] = [-s1 * y, -s2 * x, m * (x + y), s1 * m, s2 * m, 1.0];
            r += 1;
        }
    }
    // -tau_z + mu~(X+Y) f_z - s1 (Y f_x + mu~ tau_x) - s2 (X f_y + mu~ tau_y) >= 0
    for s1 in [1.0, -1.0] {
        for s2 in [1.0, -1.0] {
            u[r] = [-s1 * y, -s2 * x, m * (x + y), -s1 * m, -s2 * m, -1.0];
            r += 1;
        }
    }
    u
}

/// Signed margin of a wrench in the contact wrench cone: `min_i (U w)_i / ||U_i||` over the 17
/// rows of [`contact_wrench_cone`] (non-negative inside).
///
/// # Errors
/// As [`contact_wrench_cone`].
pub fn wrench_cone_margin(
    mu: f64,
    x_half: f64,
    y_half: f64,
    w: &Vector6<f64>,
) -> Result<f64, CoreError> {
    let (u, _) = contact_wrench_cone(mu, x_half, y_half, None)?;
    Ok((0..CWC_ROWS)
        .map(|i| u.row(i).dot(&w.transpose()) / u.row(i).norm())
        .fold(f64::INFINITY, f64::min))
}

/// The diagonal of `W^-1` for the cone-centring weight of appendix 8.2,
/// `W = blockdiag(diag(1/mu_k^2, 1/mu_k^2, 1))`: writes `(mu_k^2, mu_k^2, 1)` for contact `k`.
///
/// # Errors
/// [`CoreError::InvalidParameter`] for a bad `mu`; [`CoreError::DimensionMismatch`] unless
/// `out.len() == 3 mu.len()`.
pub fn cone_weight_inverse_into(mu: &[f64], out: &mut [f64]) -> Result<(), CoreError> {
    if out.len() != 3 * mu.len() {
        return Err(CoreError::DimensionMismatch {
            what: "cone weight diagonal",
            expected: 3 * mu.len(),
            got: out.len(),
        });
    }
    for (k, &m) in mu.iter().enumerate() {
        check_mu(m)?;
        out[3 * k] = m * m;
        out[3 * k + 1] = m * m;
        out[3 * k + 2] = 1.0;
    }
    Ok(())
}

/// Pivot threshold of the 6x6 Cholesky factor, relative to the largest diagonal entry of
/// `A W^-1 A^T`: a smaller pivot means `A` does not have full row rank (numerically).
const WEIGHTED_INVERSE_RCOND: f64 = 1e-12;

/// The weighted inverse `A_W^+ = W^-1 A^T (A W^-1 A^T)^-1` (appendix 8.2), allocation-free.
///
/// `a` is `6 x m` (the centroidal map of eq. 7/9, rows `[linear; angular]` or whatever the
/// caller uses; columns the stacked contact forces), `w_inv` the `m` diagonal entries of
/// `W^-1` (e.g. from [`cone_weight_inverse_into`]) and `out` the `m x 6` result. Then
/// `f = A_W^+ b` is, among all `f` with `A f = b`, the one minimising `f^T W f`.
///
/// Method: `M = A W^-1 A^T` (6x6, stack), its Cholesky factor (nalgebra fixed-size, stack),
/// then row `k` of `out` is `w_k (M^-1 a_k)^T` for column `a_k` of `A`. Cost
/// `O(36 m)`; no heap allocation.
///
/// # Errors
/// [`CoreError::DimensionMismatch`] if `w_inv.len()` or `out`'s shape does not match `a`;
/// [`CoreError::InvalidParameter`] (`"w_inv"`) for a weight that is not finite and `> 0`;
/// [`CoreError::NonFinite`] (`"weighted_inverse.a"`) for a NaN/inf in `a`;
/// [`CoreError::Singular`] (`"A W^-1 A^T"`) when `A` does not have full row rank.
pub fn weighted_inverse_into<C, S, S2>(
    a: &Matrix<f64, U6, C, S>,
    w_inv: &[f64],
    out: &mut Matrix<f64, C, U6, S2>,
) -> Result<(), CoreError>
where
    C: Dim,
    S: Storage<f64, U6, C>,
    S2: StorageMut<f64, C, U6>,
{
    let m = a.ncols();
    crate::error::check_dims([
        ("weighted_inverse.w_inv", m, w_inv.len()),
        ("weighted_inverse.out rows", m, out.nrows()),
    ])?;
    for &w in w_inv {
        if !(w.is_finite() && w > 0.0) {
            return Err(CoreError::InvalidParameter {
                name: "w_inv",
                value: w,
                reason: "weights must be finite and > 0",
            });
        }
    }
    if let Some(index) = a.iter().position(|v| !v.is_finite()) {
        return Err(CoreError::NonFinite {
            what: "weighted_inverse.a",
            index,
        });
    }
    let mut mm = Matrix6::<f64>::zeros();
    for k in 0..m {
        let col = a.column(k);
        let w = w_inv[k];
        for j in 0..6 {
            let wa = w * col[j];
            for i in j..6 {
                mm[(i, j)] += col[i] * wa;
            }
        }
    }
    for j in 0..6 {
        for i in (j + 1)..6 {
            mm[(j, i)] = mm[(i, j)];
        }
    }
    let scale = (0..6).fold(0.0_f64, |s, i| s.max(mm[(i, i)]));
    let singular = CoreError::Singular { what: "A W^-1 A^T" };
    let Some(chol) = Cholesky::new(mm) else {
        return Err(singular);
    };
    let l = chol.l_dirty();
    for i in 0..6 {
        let p = l[(i, i)];
        if !(p * p > WEIGHTED_INVERSE_RCOND * scale) {
            return Err(singular);
        }
    }
    for k in 0..m {
        let y = chol.solve(&a.column(k).into_owned());
        let w = w_inv[k];
        for j in 0..6 {
            out[(k, j)] = w * y[j];
        }
    }
    Ok(())
}

/// [`weighted_inverse_into`] with the cone-centring weight of appendix 8.2 built from the
/// per-contact friction coefficients (`a` has `3 mu.len()` columns, contact `k` in columns
/// `3k..3k+3`, each force in its contact frame). Allocation-free.
///
/// # Errors
/// [`CoreError::DimensionMismatch`] unless `a.ncols() == 3 mu.len()`; otherwise as
/// [`weighted_inverse_into`] and [`cone_weight_inverse_into`].
pub fn cone_weighted_inverse_into<C, S, S2>(
    a: &Matrix<f64, U6, C, S>,
    mu: &[f64],
    out: &mut Matrix<f64, C, U6, S2>,
) -> Result<(), CoreError>
where
    C: Dim,
    S: Storage<f64, U6, C>,
    S2: StorageMut<f64, C, U6>,
{
    const MAX_CONTACTS: usize = 16;
    if a.ncols() != 3 * mu.len() {
        return Err(CoreError::DimensionMismatch {
            what: "cone_weighted_inverse columns",
            expected: 3 * mu.len(),
            got: a.ncols(),
        });
    }
    if mu.len() > MAX_CONTACTS {
        return Err(CoreError::DimensionMismatch {
            what: "cone_weighted_inverse contacts (at most 16)",
            expected: MAX_CONTACTS,
            got: mu.len(),
        });
    }
    let mut w = [0.0; 3 * MAX_CONTACTS];
    let w = &mut w[..3 * mu.len()];
    cone_weight_inverse_into(mu, w)?;
    weighted_inverse_into(a, w, out)
}

/// Allocating convenience form of [`cone_weighted_inverse_into`] for a dynamic `6 x 3n` matrix.
///
/// # Errors
/// [`CoreError::DimensionMismatch`] unless `a` has 6 rows; otherwise as
/// [`cone_weighted_inverse_into`].
pub fn cone_weighted_inverse(a: &DMatrix<f64>, mu: &[f64]) -> Result<DMatrix<f64>, CoreError> {
    if a.nrows() != 6 {
        return Err(CoreError::DimensionMismatch {
            what: "weighted_inverse rows",
            expected: 6,
            got: a.nrows(),
        });
    }
    let a6 = a.fixed_rows::<6>(0);
    let mut out = DMatrix::zeros(a.ncols(), 6);
    let mut out_view = out.fixed_columns_mut::<6>(0);
    cone_weighted_inverse_into(&a6, mu, &mut out_view)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pyramid_rows_match_eq_26() {
        let u = friction_pyramid(2f64.sqrt()).unwrap();
        assert_eq!(u.row(0), SMatrix::<f64, 1, 3>::new(0.0, 0.0, 1.0));
        assert!((u[(1, 2)] - 1.0).abs() < 1e-15);
        assert_eq!(u[(2, 0)], -1.0);
        assert!(friction_pyramid(0.0).is_err());
        assert!(friction_pyramid(f64::NAN).is_err());
    }

    #[test]
    fn stack_layout() {
        let (d, rhs) = friction_pyramid_stack(&[0.5, 0.8], Some(100.0)).unwrap();
        assert_eq!((d.nrows(), d.ncols()), (12, 6));
        assert_eq!(d[(11, 5)], -1.0);
        assert_eq!(rhs[11], -100.0);
        assert_eq!(d[(7, 3)], 1.0);
        assert!((d[(7, 5)] - inscribed_mu(0.8)).abs() < 1e-15);
        assert_eq!(d.fixed_view::<6, 3>(0, 3).amax(), 0.0);
    }

    #[test]
    fn cwc_has_documented_rows() {
        let (u, rhs) = contact_wrench_cone(0.6, 0.02, 0.03, Some(50.0)).unwrap();
        assert_eq!(u.nrows(), CWC_ROWS + 1);
        assert_eq!(rhs[CWC_ROWS], -50.0);
        // A pure normal force at the centre is strictly inside every row.
        let w = DVector::from_row_slice(&[0.0, 0.0, 10.0, 0.0, 0.0, 0.0]);
        assert!((u.rows(0, CWC_ROWS) * w).min() > 0.0);
    }

    #[test]
    fn weighted_inverse_rank_deficiency_is_an_error() {
        let a = DMatrix::<f64>::zeros(6, 9);
        assert_eq!(
            cone_weighted_inverse(&a, &[0.5; 3]),
            Err(CoreError::Singular { what: "A W^-1 A^T" })
        );
    }
}
