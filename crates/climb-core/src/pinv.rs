//! Damped pseudo-inverse and null-space projector for task hierarchies (eqs. 2-3).
//!
//! For a task Jacobian `J` (`m x n`) with thin SVD `J = U S V^T`,
//!
//! ```text
//! J^+_lambda = sum_i  s_i / (s_i^2 + lambda^2)  v_i u_i^T        (damped least squares)
//! N          = I - sum_{s_i > rcond s_max}  v_i v_i^T             (null-space projector)
//! ```
//!
//! With `lambda = 0` the first is the Moore-Penrose pseudo-inverse with singular values below
//! `rcond s_max` treated as zero. `N` is always the exact orthogonal projector onto the
//! numerical null space of `J` (symmetric, idempotent, `J N = 0`), i.e. `I - J^+ J` for the
//! undamped `J^+`: damping is for the inverse, never for the projector, so lower-priority
//! tasks cannot leak into higher ones.
//!
//! # Backend
//! The SVD is faer's (`faer::linalg::svd::svd`) run on a [`PinvWorkspace`] that owns faer's
//! scratch memory (`MemBuffer`) and the factors, so a call does not touch the heap. faer is
//! used rather than nalgebra's `DMatrix::svd` because the latter allocates its factors and
//! work vectors on every call, which the controller tick must not do. The price is some speed:
//! for a 30x30 matrix the whole pseudo-inverse plus projector through nalgebra's allocating
//! SVD is about 1.2x faster than this faer path (CPU time about 75 us vs 88 us; criterion
//! benches `pinv/*` in `benches/linalg.rs`, numbers in docs/core.md). The products after the SVD
//! (`V diag(g) U^T` and `V_r V_r^T`) are faer matrix products into the caller's matrices.

use crate::CoreError;
use crate::convert::{as_faer, as_faer_mut};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::matmul::matmul;
use faer::linalg::svd::{ComputeSvdVectors, svd, svd_scratch};
use faer::{Accum, Mat, Par};
use nalgebra::DMatrix;

/// Settings of the damped pseudo-inverse.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PinvSettings {
    /// Damping `lambda >= 0` (units of `J`'s singular values). Default `0` (plain
    /// pseudo-inverse).
    pub damping: f64,
    /// Relative threshold: singular values `<= rcond * s_max` count as zero (dropped from the
    /// undamped inverse and from the row space in `N`). Default `1e-10`.
    pub rcond: f64,
}

impl Default for PinvSettings {
    fn default() -> Self {
        Self {
            damping: 0.0,
            rcond: 1e-10,
        }
    }
}

/// Preallocated SVD factors and faer scratch for `m x n` Jacobians: the "Data" of
/// [`damped_pinv_into`] and [`null_space_projector_into`].
pub struct PinvWorkspace {
    m: usize,
    n: usize,
    u: Mat<f64>,
    v: Mat<f64>,
    s: Mat<f64>,
    /// Scratch: `U` or `V` with scaled / selected columns.
    scaled: Mat<f64>,
    buffer: MemBuffer,
}

impl std::fmt::Debug for PinvWorkspace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PinvWorkspace")
            .field("m", &self.m)
            .field("n", &self.n)
            .finish_non_exhaustive()
    }
}

impl PinvWorkspace {
    /// A workspace for `m x n` matrices (allocates once).
    #[must_use]
    pub fn new(m: usize, n: usize) -> Self {
        let k = m.min(n);
        let req = svd_scratch::<f64>(
            m,
            n,
            ComputeSvdVectors::Thin,
            ComputeSvdVectors::Thin,
            Par::Seq,
            Default::default(),
        );
        let mut ws = Self {
            m,
            n,
            u: Mat::zeros(m, k),
            v: Mat::zeros(n, k),
            s: Mat::zeros(k, 1),
            scaled: Mat::zeros(m.max(n), k),
            buffer: MemBuffer::new(req),
        };
        // Warm-up: faer's matrix products allocate a per-thread packing buffer (4 MiB) on
        // their first use in a thread. One SVD here makes later calls on this thread
        // allocation-free (tests/allocation.rs).
        let dummy = DMatrix::from_fn(
            m,
            n,
            |i, j| if i == j { 1.0 } else { 1e-3 * (i + j) as f64 },
        );
        let _ = ws.factor(&dummy);
        ws
    }

    /// Rows `m` and columns `n` this workspace is sized for.
    #[must_use]
    pub fn shape(&self) -> (usize, usize) {
        (self.m, self.n)
    }

    /// The singular values of the last factorised matrix, non-increasing.
    pub fn singular_values(&self) -> impl Iterator<Item = f64> + '_ {
        (0..self.m.min(self.n)).map(|i| self.s[(i, 0)])
    }

    /// Thin SVD of `j` into the workspace.
    fn factor(&mut self, j: &DMatrix<f64>) -> Result<(), CoreError> {
        crate::error::check_dims([
            ("pinv: J rows", self.m, j.nrows()),
            ("pinv: J cols", self.n, j.ncols()),
        ])?;
        if let Some(index) = j.iter().position(|v| !v.is_finite()) {
            return Err(CoreError::NonFinite {
                what: "pinv.j",
                index,
            });
        }
        let stack = MemStack::new(&mut self.buffer);
        let s = self.s.as_mut().col_mut(0).as_diagonal_mut();
        svd(
            as_faer(j),
            s,
            Some(self.u.as_mut()),
            Some(self.v.as_mut()),
            Par::Seq,
            stack,
            Default::default(),
        )
        .map_err(|_| CoreError::Singular {
            what: "pinv: SVD did not converge",
        })
    }
}

fn check_settings(settings: &PinvSettings) -> Result<(), CoreError> {
    if !(settings.damping.is_finite() && settings.damping >= 0.0) {
        return Err(CoreError::InvalidParameter {
            name: "damping",
            value: settings.damping,
            reason: "must be finite and >= 0",
        });
    }
    if !(settings.rcond.is_finite() && settings.rcond >= 0.0) {
        return Err(CoreError::InvalidParameter {
            name: "rcond",
            value: settings.rcond,
            reason: "must be finite and >= 0",
        });
    }
    Ok(())
}

/// `out` of the null-space projector must be `n x n`.
fn check_projector_out(ws: &PinvWorkspace, out: &DMatrix<f64>) -> Result<(), CoreError> {
    crate::error::check_dims([
        ("null-space projector: out rows (n)", ws.n, out.nrows()),
        ("null-space projector: out cols (n)", ws.n, out.ncols()),
    ])
}

/// Damped pseudo-inverse `J^+_lambda` (`n x m`) of `j` (`m x n`) into `out`, allocation-free.
///
/// # Errors
/// [`CoreError::DimensionMismatch`] if `j` does not match the workspace or `out` is not
/// `n x m`; [`CoreError::NonFinite`] for NaN/inf in `j`; [`CoreError::InvalidParameter`] for
/// bad settings; [`CoreError::Singular`] if the SVD fails to converge.
pub fn damped_pinv_into(
    ws: &mut PinvWorkspace,
    j: &DMatrix<f64>,
    settings: &PinvSettings,
    out: &mut DMatrix<f64>,
) -> Result<(), CoreError> {
    check_settings(settings)?;
    crate::error::check_dims([
        ("pinv: out rows (n)", ws.n, out.nrows()),
        ("pinv: out cols (m)", ws.m, out.ncols()),
    ])?;
    ws.factor(j)?;
    let k = ws.m.min(ws.n);
    let smax = if k > 0 { ws.s[(0, 0)] } else { 0.0 };
    let lam2 = settings.damping * settings.damping;
    // out = V diag(gain) U^T, as one matrix product of V with the gain-scaled U.
    let m = ws.m;
    for i in 0..k {
        let si = ws.s[(i, 0)];
        let gain = if lam2 > 0.0 {
            si / (si * si + lam2)
        } else if si > settings.rcond * smax && si > 0.0 {
            1.0 / si
        } else {
            0.0
        };
        for r in 0..m {
            ws.scaled[(r, i)] = gain * ws.u[(r, i)];
        }
    }
    matmul(
        as_faer_mut(out),
        Accum::Replace,
        ws.v.as_ref(),
        ws.scaled.as_ref().subrows(0, m).transpose(),
        1.0,
        Par::Seq,
    );
    Ok(())
}

/// Null-space projector `N = I - V_r V_r^T` (`n x n`) of `j` into `out`, allocation-free
/// (see the module documentation; `settings.damping` is ignored, `settings.rcond` sets the
/// rank).
///
/// # Errors
/// As [`damped_pinv_into`], with `out` required to be `n x n`.
pub fn null_space_projector_into(
    ws: &mut PinvWorkspace,
    j: &DMatrix<f64>,
    settings: &PinvSettings,
    out: &mut DMatrix<f64>,
) -> Result<(), CoreError> {
    check_settings(settings)?;
    check_projector_out(ws, out)?;
    ws.factor(j)?;
    projector_from_factors(ws, settings, out);
    Ok(())
}

fn projector_from_factors(ws: &mut PinvWorkspace, settings: &PinvSettings, out: &mut DMatrix<f64>) {
    let k = ws.m.min(ws.n);
    let n = ws.n;
    let smax = if k > 0 { ws.s[(0, 0)] } else { 0.0 };
    // The kept right singular vectors V_r, then N = I - V_r V_r^T (one matrix product).
    let mut r = 0;
    for i in 0..k {
        let si = ws.s[(i, 0)];
        if si > settings.rcond * smax && si > 0.0 {
            for row in 0..n {
                ws.scaled[(row, r)] = ws.v[(row, i)];
            }
            r += 1;
        }
    }
    out.fill_with_identity();
    let vr = ws.scaled.as_ref().subrows(0, n).subcols(0, r);
    matmul(
        as_faer_mut(out),
        Accum::Add,
        vr,
        vr.transpose(),
        -1.0,
        Par::Seq,
    );
}

/// Both [`damped_pinv_into`] and [`null_space_projector_into`] from a single SVD.
///
/// # Errors
/// As those two functions.
pub fn damped_pinv_and_projector_into(
    ws: &mut PinvWorkspace,
    j: &DMatrix<f64>,
    settings: &PinvSettings,
    pinv_out: &mut DMatrix<f64>,
    projector_out: &mut DMatrix<f64>,
) -> Result<(), CoreError> {
    check_projector_out(ws, projector_out)?;
    damped_pinv_into(ws, j, settings, pinv_out)?;
    projector_from_factors(ws, settings, projector_out);
    Ok(())
}

/// Allocating convenience form of [`damped_pinv_into`].
///
/// # Errors
/// As [`damped_pinv_into`].
pub fn damped_pinv(j: &DMatrix<f64>, settings: &PinvSettings) -> Result<DMatrix<f64>, CoreError> {
    let mut ws = PinvWorkspace::new(j.nrows(), j.ncols());
    let mut out = DMatrix::zeros(j.ncols(), j.nrows());
    damped_pinv_into(&mut ws, j, settings, &mut out)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pinv_of_full_rank_square_is_inverse() {
        let j = DMatrix::from_row_slice(3, 3, &[2.0, 1.0, 0.0, 0.0, 3.0, 1.0, 1.0, 0.0, 4.0]);
        let p = damped_pinv(&j, &PinvSettings::default()).unwrap();
        assert!((&j * &p - DMatrix::identity(3, 3)).amax() < 1e-12);
    }

    #[test]
    fn a_wrong_output_shape_names_the_wrong_dimension() {
        let j = DMatrix::from_row_slice(2, 3, &[1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
        let mut ws = PinvWorkspace::new(2, 3);
        let settings = PinvSettings::default();
        // pinv out is n x m = 3 x 2: right rows, wrong columns
        let err = damped_pinv_into(&mut ws, &j, &settings, &mut DMatrix::zeros(3, 3)).unwrap_err();
        assert_eq!(
            err,
            CoreError::DimensionMismatch {
                what: "pinv: out cols (m)",
                expected: 2,
                got: 3
            }
        );
        // projector out is n x n = 3 x 3: wrong rows
        let err = null_space_projector_into(&mut ws, &j, &settings, &mut DMatrix::zeros(2, 3))
            .unwrap_err();
        assert_eq!(
            err,
            CoreError::DimensionMismatch {
                what: "null-space projector: out rows (n)",
                expected: 3,
                got: 2
            }
        );
    }
}
