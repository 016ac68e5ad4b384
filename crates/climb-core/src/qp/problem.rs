//! The QP problem type shared by every solver.

use super::QpConstraint;
use crate::CoreError;
use crate::linalg::{NullaryFnOnce, vectorized};
use nalgebra::{DMatrix, DVector};

/// A convex quadratic program
///
/// ```text
/// minimise    1/2 x^T H x + g^T x
/// subject to  A_eq x  = b_eq        (n_eq rows)
///             A_in x >= b_in        (n_in rows)
///             lb <= x <= ub         (elementwise; -inf / +inf when absent)
/// ```
///
/// with `n` variables. Matrices are dense and column-major (nalgebra). `H` must be symmetric;
/// the dense solver needs it positive definite, clarabel positive semi-definite.
///
/// Fields are public so that a caller can fill a problem in place once and re-solve it with
/// new data (the planner's and the controller's pattern); call [`QpProblem::validate`] (every
/// solver does) to check it.
#[derive(Debug, Clone, PartialEq)]
pub struct QpProblem {
    /// Hessian `H`, `n x n`, symmetric.
    pub h: DMatrix<f64>,
    /// Linear cost `g`, length `n`.
    pub g: DVector<f64>,
    /// Equality matrix `A_eq`, `n_eq x n`.
    pub a_eq: DMatrix<f64>,
    /// Equality right-hand side `b_eq`, length `n_eq`.
    pub b_eq: DVector<f64>,
    /// Inequality matrix `A_in`, `n_in x n` (constraint `A_in x >= b_in`).
    pub a_in: DMatrix<f64>,
    /// Inequality right-hand side `b_in`, length `n_in`.
    pub b_in: DVector<f64>,
    /// Lower bounds, length `n`; `-inf` where absent.
    pub lb: DVector<f64>,
    /// Upper bounds, length `n`; `+inf` where absent.
    pub ub: DVector<f64>,
}

impl QpProblem {
    /// A problem with `n` variables, `n_eq` equality and `n_in` inequality rows: `H = I`,
    /// everything else zero, no bounds (`lb = -inf`, `ub = +inf`).
    #[must_use]
    pub fn new(n: usize, n_eq: usize, n_in: usize) -> Self {
        Self {
            h: DMatrix::identity(n, n),
            g: DVector::zeros(n),
            a_eq: DMatrix::zeros(n_eq, n),
            b_eq: DVector::zeros(n_eq),
            a_in: DMatrix::zeros(n_in, n),
            b_in: DVector::zeros(n_in),
            lb: DVector::from_element(n, f64::NEG_INFINITY),
            ub: DVector::from_element(n, f64::INFINITY),
        }
    }

    /// Number of variables `n` (the size of `g`).
    #[must_use]
    pub fn n(&self) -> usize {
        self.g.len()
    }

    /// Number of equality rows.
    #[must_use]
    pub fn n_eq(&self) -> usize {
        self.b_eq.len()
    }

    /// Number of inequality rows.
    #[must_use]
    pub fn n_in(&self) -> usize {
        self.b_in.len()
    }

    /// Checks dimensions, finiteness (infinities are allowed only as absent bounds:
    /// `lb = -inf`, `ub = +inf`) and symmetry of `H` (relative tolerance `1e-9`).
    ///
    /// Allocation-free; cost `O(n^2 + (n_eq + n_in) n)`.
    ///
    /// # Errors
    /// - [`CoreError::DimensionMismatch`] naming the mis-sized field (`"qp.h"`, `"qp.a_in"`...),
    ///   with the expected and actual size of the first mismatching dimension;
    /// - [`CoreError::NonFinite`] naming the field and the column-major flat index of the first
    ///   NaN/inf entry (for bounds: NaN, `lb = +inf` or `ub = -inf`);
    /// - [`CoreError::InvalidParameter`] (`name = "qp.h"`) when `H` is not symmetric.
    pub fn validate(&self) -> Result<(), CoreError> {
        self.validate_except_symmetry()?;
        self.check_symmetric()
    }

    /// [`QpProblem::validate`] without the symmetry check of `H`: dimensions and finiteness
    /// only, cost `O(n^2 + (n_eq + n_in) n)` sequential reads.
    ///
    /// For a builder that makes `H` exactly symmetric by construction (it writes one triangle
    /// and mirrors it), as [`DenseQpSolver::solve_symmetric`](crate::qp::DenseQpSolver::solve_symmetric)
    /// expects; input from elsewhere goes through [`QpProblem::validate`].
    ///
    /// # Errors
    /// As [`QpProblem::validate`], less the symmetry error.
    pub fn validate_except_symmetry(&self) -> Result<(), CoreError> {
        let n = self.n();
        let dims: [(&'static str, usize, usize); 9] = [
            ("qp.h.rows", n, self.h.nrows()),
            ("qp.h.cols", n, self.h.ncols()),
            ("qp.a_eq.rows", self.n_eq(), self.a_eq.nrows()),
            ("qp.a_eq.cols", n, self.a_eq.ncols()),
            ("qp.a_in.rows", self.n_in(), self.a_in.nrows()),
            ("qp.a_in.cols", n, self.a_in.ncols()),
            ("qp.lb", n, self.lb.len()),
            ("qp.ub", n, self.ub.len()),
            ("qp.g", n, self.g.len()),
        ];
        for (what, expected, got) in dims {
            if expected != got {
                return Err(CoreError::DimensionMismatch {
                    what,
                    expected,
                    got,
                });
            }
        }
        let finite = [
            ("qp.h", self.h.as_slice()),
            ("qp.g", self.g.as_slice()),
            ("qp.a_eq", self.a_eq.as_slice()),
            ("qp.b_eq", self.b_eq.as_slice()),
            ("qp.a_in", self.a_in.as_slice()),
            ("qp.b_in", self.b_in.as_slice()),
        ];
        if !vectorized(SumsFinite(&finite)) {
            for (what, data) in finite {
                check_finite(what, data)?;
            }
        }
        for (i, &l) in self.lb.as_slice().iter().enumerate() {
            if l.is_nan() || l == f64::INFINITY {
                return Err(CoreError::NonFinite {
                    what: "qp.lb",
                    index: i,
                });
            }
        }
        for (i, &u) in self.ub.as_slice().iter().enumerate() {
            if u.is_nan() || u == f64::NEG_INFINITY {
                return Err(CoreError::NonFinite {
                    what: "qp.ub",
                    index: i,
                });
            }
        }
        Ok(())
    }

    /// The symmetry part of [`QpProblem::validate`] (dimensions already checked).
    fn check_symmetric(&self) -> Result<(), CoreError> {
        let n = self.n();
        // Fast pass over the column-major data (no early exit): an exactly symmetric H (the
        // usual case: callers mirror one triangle) passes at once; otherwise the pairs are
        // checked against the tolerance below.
        let hs = self.h.as_slice();
        let mut differs = false;
        for j in 0..n {
            let col = &hs[j * n..(j + 1) * n];
            for (i, &a) in col.iter().enumerate().skip(j + 1) {
                differs |= a != hs[i * n + j];
            }
        }
        if !differs {
            return Ok(());
        }
        for j in 0..n {
            for i in (j + 1)..n {
                let a = self.h[(i, j)];
                let b = self.h[(j, i)];
                let asym = (a - b).abs();
                if asym > 1e-9 * (1.0 + a.abs().max(b.abs())) {
                    return Err(CoreError::InvalidParameter {
                        name: "qp.h",
                        value: asym,
                        reason: "H must be symmetric (|H_ij - H_ji| is shown)",
                    });
                }
            }
        }
        Ok(())
    }

    /// The objective `1/2 x^T H x + g^T x`.
    ///
    /// # Panics
    /// If `x.len() != self.n()` (a caller bug).
    #[must_use]
    pub fn objective(&self, x: &DVector<f64>) -> f64 {
        assert_eq!(
            x.len(),
            self.n(),
            "QpProblem::objective: x has the wrong length"
        );
        let mut f = 0.0;
        let n = self.n();
        for j in 0..n {
            let mut hx = 0.0;
            for i in 0..n {
                hx += self.h[(i, j)] * x[i];
            }
            f += x[j] * (0.5 * hx + self.g[j]);
        }
        f
    }

    /// Signed residual of one constraint at `x`, positive or zero when it holds:
    /// `A_in[i] x - b_in[i]`, `x[i] - lb[i]`, `ub[i] - x[i]`, and `-|A_eq[i] x - b_eq[i]|` for
    /// an equality (never positive). `+inf` for an absent bound.
    ///
    /// # Panics
    /// If the index is out of range or `x.len() != self.n()` (caller bugs).
    #[must_use]
    pub fn residual(&self, constraint: QpConstraint, x: &DVector<f64>) -> f64 {
        assert_eq!(
            x.len(),
            self.n(),
            "QpProblem::residual: x has the wrong length"
        );
        match constraint {
            QpConstraint::Eq(i) => -(self.a_eq.row(i).dot(&x.transpose()) - self.b_eq[i]).abs(),
            QpConstraint::Ineq(i) => self.a_in.row(i).dot(&x.transpose()) - self.b_in[i],
            QpConstraint::Lower(i) => x[i] - self.lb[i],
            QpConstraint::Upper(i) => self.ub[i] - x[i],
        }
    }

    /// The most violated constraint at `x` and its violation (`>= 0`; `0` and `None` when every
    /// constraint holds exactly or with slack).
    ///
    /// # Panics
    /// If `x.len() != self.n()` (a caller bug).
    #[must_use]
    pub fn max_violation(&self, x: &DVector<f64>) -> (Option<QpConstraint>, f64) {
        let mut worst = (None, 0.0);
        let all = (0..self.n_eq())
            .map(QpConstraint::Eq)
            .chain((0..self.n_in()).map(QpConstraint::Ineq))
            .chain((0..self.n()).map(QpConstraint::Lower))
            .chain((0..self.n()).map(QpConstraint::Upper));
        for c in all {
            let v = -self.residual(c, x);
            if v > worst.1 {
                worst = (Some(c), v);
            }
        }
        worst
    }
}

/// Whether the sum of every slice is finite (8 partial sums, one add per value; compiled
/// for AVX2 where the CPU has it). A NaN or infinite value makes its slice's sum NaN or
/// infinite, so `true` proves every value finite; `false` may also be an overflow of finite
/// values, which [`check_finite`] then tells apart.
struct SumsFinite<'a>(&'a [(&'static str, &'a [f64]); 6]);

impl NullaryFnOnce for SumsFinite<'_> {
    type Output = bool;
    #[inline(always)]
    fn call(self) -> bool {
        let mut finite = true;
        for &(_, data) in self.0 {
            let mut acc = [0.0_f64; 8];
            let chunks = data.chunks_exact(8);
            let rest = chunks.remainder();
            for c in chunks {
                for k in 0..8 {
                    acc[k] += c[k];
                }
            }
            for (a, &v) in acc.iter_mut().zip(rest) {
                *a += v;
            }
            let sum =
                ((acc[0] + acc[4]) + (acc[2] + acc[6])) + ((acc[1] + acc[5]) + (acc[3] + acc[7]));
            finite &= sum.is_finite();
        }
        finite
    }
}

/// First non-finite entry of `data`, as a [`CoreError::NonFinite`].
fn check_finite(what: &'static str, data: &[f64]) -> Result<(), CoreError> {
    // Fast path: `v * 0` is NaN exactly when `v` is NaN or infinite (a signed zero otherwise),
    // and NaN survives the sum, so four partial sums of `v * 0` over the slice (two SSE2
    // vectors, one multiply and one add per two values) tell whether any value is.
    let mut acc = [0.0_f64; 4];
    let chunks = data.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for k in 0..4 {
            acc[k] += c[k] * 0.0;
        }
    }
    let mut sum = (acc[0] + acc[2]) + (acc[1] + acc[3]);
    for &v in rest {
        sum += v * 0.0;
    }
    if !sum.is_nan() {
        return Ok(());
    }
    match data.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(CoreError::NonFinite { what, index }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Finite entries whose sum overflows pass; one NaN or infinity anywhere is reported with
    /// its matrix and index.
    #[test]
    fn validation_tells_overflow_from_non_finite() {
        let mut p = QpProblem::new(3, 1, 9);
        p.h.fill_with_identity();
        p.a_in.fill(f64::MAX);
        assert!(p.validate_except_symmetry().is_ok());
        p.a_in[(7, 2)] = f64::NAN;
        assert!(matches!(
            p.validate_except_symmetry(),
            Err(CoreError::NonFinite {
                what: "qp.a_in",
                index: 25
            })
        ));
        p.a_in[(7, 2)] = 0.0;
        p.b_eq[0] = f64::NEG_INFINITY;
        assert!(matches!(
            p.validate_except_symmetry(),
            Err(CoreError::NonFinite {
                what: "qp.b_eq",
                index: 0
            })
        ));
    }

    #[test]
    fn check_finite_finds_every_non_finite_value_and_only_those() {
        let finite = [
            0.0,
            -0.0,
            1.0,
            -3.5,
            f64::MAX,
            f64::MIN,
            f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
        ];
        assert!(check_finite("x", &finite).is_ok());
        for bad in [f64::NAN, -f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for at in [0, 4, 8] {
                let mut v = finite;
                v[at] = bad;
                assert!(matches!(
                    check_finite("x", &v),
                    Err(CoreError::NonFinite { what: "x", index }) if index == at
                ));
            }
        }
    }
}
