//! The single place where matrices cross library boundaries: nalgebra <-> faer <-> clarabel.
//!
//! Conventions (docs/conventions.md, "Linear algebra"): nalgebra holds fixed-size and
//! model-sized data, faer does dense factorisations, clarabel takes compressed sparse column
//! (`CscMatrix`) data. nalgebra and faer are both column-major, so the view functions here are
//! zero-copy; conversions to clarabel copy.

use clarabel::algebra::CscMatrix;
use faer::{Mat, MatMut, MatRef};
use nalgebra::{DMatrix, DVector};

/// Zero-copy faer view of a nalgebra matrix (both column-major).
#[must_use]
pub fn as_faer(m: &DMatrix<f64>) -> MatRef<'_, f64> {
    MatRef::from_column_major_slice(m.as_slice(), m.nrows(), m.ncols())
}

/// Zero-copy mutable faer view of a nalgebra matrix.
pub fn as_faer_mut(m: &mut DMatrix<f64>) -> MatMut<'_, f64> {
    let (r, c) = (m.nrows(), m.ncols());
    MatMut::from_column_major_slice_mut(m.as_mut_slice(), r, c)
}

/// Owned faer copy of a nalgebra matrix.
#[must_use]
pub fn to_faer(m: &DMatrix<f64>) -> Mat<f64> {
    as_faer(m).to_owned()
}

/// Owned nalgebra copy of a faer matrix (any strides).
#[must_use]
pub fn from_faer(m: MatRef<'_, f64>) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// Copies a faer matrix into an existing nalgebra matrix of the same shape (allocation-free).
///
/// # Panics
/// If the shapes differ (a caller bug).
pub fn copy_from_faer(dst: &mut DMatrix<f64>, src: MatRef<'_, f64>) {
    assert_eq!(
        (dst.nrows(), dst.ncols()),
        (src.nrows(), src.ncols()),
        "copy_from_faer: shape mismatch"
    );
    for j in 0..src.ncols() {
        for i in 0..src.nrows() {
            dst[(i, j)] = src[(i, j)];
        }
    }
}

/// Clarabel CSC copy of a dense matrix, keeping only the non-zero entries.
#[must_use]
pub fn to_csc(m: &DMatrix<f64>) -> CscMatrix<f64> {
    csc_filtered(m, |_, _| true)
}

/// Clarabel CSC copy of the upper triangle (diagonal included) of a square dense matrix: the
/// form clarabel expects for the quadratic cost `P`.
#[must_use]
pub fn to_csc_upper(m: &DMatrix<f64>) -> CscMatrix<f64> {
    csc_filtered(m, |i, j| i <= j)
}

fn csc_filtered(m: &DMatrix<f64>, keep: impl Fn(usize, usize) -> bool) -> CscMatrix<f64> {
    let (nr, nc) = (m.nrows(), m.ncols());
    let mut colptr = Vec::with_capacity(nc + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    for j in 0..nc {
        for i in 0..nr {
            let v = m[(i, j)];
            if v != 0.0 && keep(i, j) {
                rowval.push(i);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(nr, nc, colptr, rowval, nzval)
}

/// Dense nalgebra copy of a clarabel CSC matrix (duplicates are summed).
#[must_use]
pub fn from_csc(m: &CscMatrix<f64>) -> DMatrix<f64> {
    let mut out = DMatrix::zeros(m.m, m.n);
    for j in 0..m.n {
        for k in m.colptr[j]..m.colptr[j + 1] {
            out[(m.rowval[k], j)] += m.nzval[k];
        }
    }
    out
}

/// A nalgebra vector as the `&[f64]` clarabel takes (zero-copy).
#[must_use]
pub fn as_slice(v: &DVector<f64>) -> &[f64] {
    v.as_slice()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips() {
        let m = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 2.0, 3.0, -4.0]);
        assert_eq!(from_faer(as_faer(&m)), m);
        assert_eq!(from_faer(to_faer(&m).as_ref()), m);
        let c = to_csc(&m);
        assert_eq!(c.nzval.len(), 4);
        assert_eq!(from_csc(&c), m);
        let s = DMatrix::from_row_slice(2, 2, &[2.0, 1.0, 1.0, 3.0]);
        let u = from_csc(&to_csc_upper(&s));
        assert_eq!(u, DMatrix::from_row_slice(2, 2, &[2.0, 1.0, 0.0, 3.0]));
        let mut d = DMatrix::zeros(3, 2);
        copy_from_faer(&mut d, as_faer(&m));
        assert_eq!(d, m);
    }
}
