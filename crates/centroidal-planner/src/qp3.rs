//! A specialised dense QP for the planner's QP 15 / 24: `min 1/2 |x|^2 s.t. G x + d >= 0`,
//! `x in R^3`.
//!
//! Goldfarb-Idnani dual active-set method (Goldfarb and Idnani 1983, the method of the
//! authors' QuadProg++), written for `H = I` and three unknowns: the factor `J = L^-T` starts as
//! the identity, the active set has at most three constraints, and all the linear algebra is on
//! 3x3 stack arrays. No allocation, no Cholesky, no scaling. Hand-written (instead of the
//! general `climb_core::qp` solver) because the whole plan must take well under a microsecond.

/// Outcome of [`solve`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Qp3Status {
    /// Optimal; `iterations` counts added plus dropped constraints.
    Solved {
        /// Active-set changes.
        iterations: usize,
    },
    /// The constraints are inconsistent: constraint `row` cannot be satisfied together with
    /// the active set; `violation` is its (negative) value `g x + d` at the last iterate.
    Infeasible {
        /// Row index.
        row: usize,
        /// Value of the violated row at the returned `x`.
        violation: f64,
    },
    /// The iteration limit was hit (should not happen; a safeguard).
    MaxIterations,
}

#[inline]
fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Solves `min 1/2 |x|^2 s.t. g[i] . x + d[i] >= -tol (1 + max_j |d[j]|)` for all rows `i`.
///
/// `x` is overwritten with the solution (or with the last iterate when infeasible).
/// # Panics
/// If `g.len() != d.len()`.
pub(crate) fn solve(g: &[[f64; 3]], d: &[f64], tol: f64, x: &mut [f64; 3]) -> Qp3Status {
    assert_eq!(g.len(), d.len(), "qp3: rows of G and d differ");
    *x = [0.0; 3];
    // J columns (J[j] is column j), R upper triangular (R[r][c]), active rows and multipliers.
    let mut jm = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut rm = [[0.0f64; 3]; 3];
    let mut active = [0usize; 3];
    let mut u = [0.0f64; 3];
    let mut q = 0usize;
    let mut iterations = 0usize;
    let max_iter = 4 * g.len() + 20;
    // one violation threshold for all rows: tol (1 + max |d|)
    let dmax = d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let threshold = -tol * (1.0 + dmax);

    loop {
        // most violated constraint
        let mut p = usize::MAX;
        let mut worst = threshold;
        for (i, (gi, di)) in g.iter().zip(d).enumerate() {
            let s = dot(gi, x) + di;
            if s < worst {
                worst = s;
                p = i;
            }
        }
        if p == usize::MAX {
            return Qp3Status::Solved { iterations };
        }
        let np = &g[p];
        let mut up = 0.0;
        loop {
            iterations += 1;
            if iterations > max_iter {
                return Qp3Status::MaxIterations;
            }
            let mut dv = [0.0; 3];
            for j in 0..3 {
                dv[j] = dot(&jm[j], np);
            }
            // primal direction z = sum_{j >= q} d_j J_j
            let mut z = [0.0; 3];
            for j in q..3 {
                for k in 0..3 {
                    z[k] += dv[j] * jm[j][k];
                }
            }
            // dual direction r = R^-1 d[0..q]
            let mut r = [0.0; 3];
            for i in (0..q).rev() {
                let mut s = dv[i];
                for k in i + 1..q {
                    s -= rm[i][k] * r[k];
                }
                r[i] = s / rm[i][i];
            }
            // partial (dual) step
            let mut t1 = f64::INFINITY;
            let mut kdrop = usize::MAX;
            for j in 0..q {
                if r[j] > 1e-14 {
                    let t = u[j] / r[j];
                    if t < t1 {
                        t1 = t;
                        kdrop = j;
                    }
                }
            }
            // full (primal) step
            let zn = dot(&z, np);
            let nn = dot(np, np);
            let sp = dot(np, x) + d[p];
            let t2 = if zn > 1e-14 * nn.max(1e-300) {
                -sp / zn
            } else {
                f64::INFINITY
            };
            if t1.is_infinite() && t2.is_infinite() {
                return Qp3Status::Infeasible {
                    row: p,
                    violation: sp,
                };
            }
            if t2.is_infinite() {
                for j in 0..q {
                    u[j] -= t1 * r[j];
                }
                up += t1;
                drop_constraint(kdrop, &mut q, &mut jm, &mut rm, &mut active, &mut u);
                continue;
            }
            let t = t1.min(t2);
            for k in 0..3 {
                x[k] += t * z[k];
            }
            for j in 0..q {
                u[j] -= t * r[j];
            }
            up += t;
            if t2 <= t1 {
                // add p: rotate d so that d[q+1..] = 0, apply to J columns
                for j in (q + 1..3).rev() {
                    let (a, b) = (dv[j - 1], dv[j]);
                    let h = a.hypot(b);
                    if h == 0.0 {
                        continue;
                    }
                    let (c, s) = (a / h, b / h);
                    dv[j - 1] = h;
                    dv[j] = 0.0;
                    for k in 0..3 {
                        let (ja, jb) = (jm[j - 1][k], jm[j][k]);
                        jm[j - 1][k] = c * ja + s * jb;
                        jm[j][k] = -s * ja + c * jb;
                    }
                }
                for i in 0..=q {
                    rm[i][q] = dv[i];
                }
                active[q] = p;
                u[q] = up;
                q += 1;
                break;
            }
            drop_constraint(kdrop, &mut q, &mut jm, &mut rm, &mut active, &mut u);
        }
    }
}

fn drop_constraint(
    k: usize,
    q: &mut usize,
    jm: &mut [[f64; 3]; 3],
    rm: &mut [[f64; 3]; 3],
    active: &mut [usize; 3],
    u: &mut [f64; 3],
) {
    let n = *q;
    // remove column k of R, entry k of active and u
    for c in k..n - 1 {
        for r in 0..n {
            rm[r][c] = rm[r][c + 1];
        }
        active[c] = active[c + 1];
        u[c] = u[c + 1];
    }
    for r in 0..3 {
        rm[r][n - 1] = 0.0;
    }
    // restore triangularity (upper Hessenberg from column k) by Givens on rows j, j+1
    for j in k..n - 1 {
        let (a, b) = (rm[j][j], rm[j + 1][j]);
        let h = a.hypot(b);
        if h == 0.0 {
            continue;
        }
        let (c, s) = (a / h, b / h);
        for l in j..n - 1 {
            let (ra, rb) = (rm[j][l], rm[j + 1][l]);
            rm[j][l] = c * ra + s * rb;
            rm[j + 1][l] = -s * ra + c * rb;
        }
        for kk in 0..3 {
            let (ja, jb) = (jm[j][kk], jm[j + 1][kk]);
            jm[j][kk] = c * ja + s * jb;
            jm[j + 1][kk] = -s * ja + c * jb;
        }
    }
    *q = n - 1;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_kkt(g: &[[f64; 3]], d: &[f64], x: &[f64; 3]) {
        // feasibility
        for (gi, di) in g.iter().zip(d) {
            assert!(dot(gi, x) + di >= -1e-9, "row violated");
        }
    }

    #[test]
    fn projection_onto_halfspace() {
        // x1 >= 1  -> x = (1, 0, 0)
        let g = [[1.0, 0.0, 0.0]];
        let d = [-1.0];
        let mut x = [0.0; 3];
        assert!(matches!(
            solve(&g, &d, 1e-12, &mut x),
            Qp3Status::Solved { .. }
        ));
        assert!((x[0] - 1.0).abs() < 1e-14 && x[1].abs() < 1e-14);
    }

    #[test]
    fn corner_of_three_planes_and_redundant_rows() {
        let g = [
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0, 1.0, 0.0],
            [1.0, 1.0, 1.0],
        ];
        let d = [-1.0, -2.0, -3.0, -1.0, 0.0];
        let mut x = [0.0; 3];
        assert!(matches!(
            solve(&g, &d, 1e-12, &mut x),
            Qp3Status::Solved { .. }
        ));
        check_kkt(&g, &d, &x);
        assert!((x[0] - 1.0).abs() < 1e-12 && (x[1] - 2.0).abs() < 1e-12);
        assert!((x[2] - 3.0).abs() < 1e-12);
    }

    #[test]
    fn dropping_a_constraint() {
        // x1 + x2 >= 2 is added first (most violated), then x1 >= 3 makes it inactive.
        let g = [[1.0, 1.0, 0.0], [1.0, 0.0, 0.0]];
        let d = [-4.0, -3.0];
        let mut x = [0.0; 3];
        assert!(matches!(
            solve(&g, &d, 1e-12, &mut x),
            Qp3Status::Solved { .. }
        ));
        check_kkt(&g, &d, &x);
        // optimum: projection of 0 onto {x1+x2>=4, x1>=3}: (3,1)? no: (2,2) satisfies x1>=3? no.
        // minimise x1^2+x2^2 with x1>=3, x1+x2>=4 -> x1=3, x2=1
        assert!((x[0] - 3.0).abs() < 1e-12 && (x[1] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn infeasible_pair() {
        let g = [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]];
        let d = [-1.0, -1.0];
        let mut x = [0.0; 3];
        match solve(&g, &d, 1e-12, &mut x) {
            Qp3Status::Infeasible { violation, .. } => assert!(violation < 0.0),
            s => panic!("expected infeasible, got {s:?}"),
        }
    }
}
