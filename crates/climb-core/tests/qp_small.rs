//! The fixed-size solver `SmallQpSolver<N>` against the general `DenseQpSolver` and clarabel
//! (same QP, independent code), its KKT conditions, the exactness of its row pruning (same
//! iterates with and without), infeasibility, input errors and no allocation per solve.

#[path = "common/planner_shape.rs"]
mod planner_shape;

use climb_core::CoreError;
use climb_core::qp::{
    ClarabelQpSettings, ClarabelQpSolver, DenseQpSolver, QpProblem, QpSolver, QpStatus,
    SmallQpSolver, SmallQpStatus,
};
use nalgebra::{DVector, SMatrix, SVector};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Rows `g_i . x + d_i >= 0` of a problem in `A_in x >= b_in` form (`g_i = a_i`, `d_i = -b_i`).
fn rows_of<const N: usize>(p: &QpProblem) -> (Vec<[f64; N]>, Vec<f64>) {
    let rows = (0..p.n_in())
        .map(|i| std::array::from_fn(|k| p.a_in[(i, k)]))
        .collect();
    let offs = (0..p.n_in()).map(|i| -p.b_in[i]).collect();
    (rows, offs)
}

/// A random strictly convex problem with `m` rows around a feasible point (`feasible`), or
/// with two contradictory rows added (`!feasible`).
struct Random<const N: usize> {
    h: SMatrix<f64, N, N>,
    g: SVector<f64, N>,
    rows: Vec<[f64; N]>,
    offs: Vec<f64>,
}

fn random<const N: usize>(seed: u64, m: usize, feasible: bool) -> Random<N> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let a = SMatrix::<f64, N, N>::from_fn(|_, _| rng.random_range(-1.0..1.0));
    let h = a * a.transpose() + SMatrix::<f64, N, N>::identity() * 0.1;
    let g = SVector::<f64, N>::from_fn(|_, _| rng.random_range(-3.0..3.0));
    let xf = SVector::<f64, N>::from_fn(|_, _| rng.random_range(-1.0..1.0));
    let mut rows = Vec::new();
    let mut offs = Vec::new();
    for _ in 0..m {
        let r: [f64; N] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
        let at_xf: f64 = (0..N).map(|k| r[k] * xf[k]).sum();
        let slack = if rng.random_bool(0.3) {
            0.0
        } else {
            rng.random_range(0.0..0.5)
        };
        rows.push(r);
        offs.push(slack - at_xf);
    }
    if !feasible {
        // e_0 . x >= 1 and -e_0 . x >= 1
        let mut e = [0.0; N];
        e[0] = 1.0;
        rows.push(e);
        offs.push(-1.0);
        e[0] = -1.0;
        rows.push(e);
        offs.push(-1.0);
    }
    Random { h, g, rows, offs }
}

fn core_problem<const N: usize>(r: &Random<N>) -> QpProblem {
    let mut p = QpProblem::new(N, 0, r.rows.len());
    for i in 0..N {
        for j in 0..N {
            p.h[(i, j)] = r.h[(i, j)];
        }
        p.g[i] = r.g[i];
    }
    for (i, (row, off)) in r.rows.iter().zip(&r.offs).enumerate() {
        for k in 0..N {
            p.a_in[(i, k)] = row[k];
        }
        p.b_in[i] = -off;
    }
    p
}

/// KKT conditions at a solution: feasibility, `H x + g = sum u_k g_k` with `u_k >= 0` and
/// active rows at zero.
fn check_kkt<const N: usize>(
    qp: &SmallQpSolver<N>,
    h: &SMatrix<f64, N, N>,
    g: &SVector<f64, N>,
    rows: &[[f64; N]],
    offs: &[f64],
    x: &[f64; N],
) -> Result<(), TestCaseError> {
    let xv = SVector::<f64, N>::from_fn(|k, _| x[k]);
    let scale = 1.0 + offs.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    for (row, off) in rows.iter().zip(offs) {
        let s: f64 = (0..N).map(|k| row[k] * x[k]).sum::<f64>() + off;
        prop_assert!(s >= -1e-9 * scale, "row violated: {s}");
    }
    let mut grad = h * xv + g;
    for (row, u) in qp.active_set() {
        prop_assert!(u >= -1e-12, "negative multiplier {u}");
        let s: f64 = (0..N).map(|k| rows[row][k] * x[k]).sum::<f64>() + offs[row];
        prop_assert!(s.abs() < 1e-8 * scale, "active row {row} not tight: {s}");
        for k in 0..N {
            grad[k] -= u * rows[row][k];
        }
    }
    prop_assert!(
        grad.amax() < 1e-8 * (1.0 + g.amax()),
        "stationarity {}",
        grad.amax()
    );
    Ok(())
}

fn general_case<const N: usize>(seed: u64, m: usize, feasible: bool) -> Result<(), TestCaseError> {
    let r = random::<N>(seed, m, feasible);
    let mut qp = SmallQpSolver::<N>::new();
    qp.set_objective(&r.h, &r.g).unwrap();
    let mut x = [0.0; N];
    let out = qp.solve(&r.rows, &r.offs, &mut x).unwrap();
    let p = core_problem(&r);
    let mut dense = DenseQpSolver::new(N, 0, r.rows.len());
    let mut xd = DVector::zeros(N);
    let od = dense.solve(&p, &mut xd).unwrap();
    if feasible {
        prop_assert!(out.status.is_solved(), "{:?}", out.status);
        prop_assert!(od.status.is_solved(), "{:?}", od.status);
        for k in 0..N {
            prop_assert!(
                (x[k] - xd[k]).abs() < 1e-8 * (1.0 + xd.amax()),
                "{x:?} vs {xd}"
            );
        }
        check_kkt(&qp, &r.h, &r.g, &r.rows, &r.offs, &x)?;
    } else {
        match out.status {
            SmallQpStatus::Infeasible { row, violation } => {
                prop_assert!(row < r.rows.len() && violation < 0.0);
                let s: f64 = (0..N).map(|k| r.rows[row][k] * x[k]).sum::<f64>() + r.offs[row];
                prop_assert!((s - violation).abs() < 1e-9 * (1.0 + s.abs()));
            }
            s => prop_assert!(false, "expected infeasible, got {s:?}"),
        }
        prop_assert!(od.status.is_infeasible(), "{:?}", od.status);
    }
    // pruning is exact: the same iterates bit for bit
    let mut plain = qp.clone();
    plain.set_pruning(false);
    let mut xp = [0.0; N];
    let op = plain.solve(&r.rows, &r.offs, &mut xp).unwrap();
    prop_assert_eq!(op, out);
    prop_assert_eq!(xp, x);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn general_problems_match_dense_solver_n2(seed in any::<u64>(), m in 0usize..30, f in any::<bool>()) {
        general_case::<2>(seed, m, f)?;
    }

    #[test]
    fn general_problems_match_dense_solver_n3(seed in any::<u64>(), m in 0usize..80, f in any::<bool>()) {
        general_case::<3>(seed, m, f)?;
    }

    #[test]
    fn general_problems_match_dense_solver_n4(seed in any::<u64>(), m in 0usize..40, f in any::<bool>()) {
        general_case::<4>(seed, m, f)?;
    }

    #[test]
    fn general_problems_match_dense_solver_n6(seed in any::<u64>(), m in 0usize..40, f in any::<bool>()) {
        general_case::<6>(seed, m, f)?;
    }

    /// The planner's shape (3 variables, 70 pyramid rows, `H = I`): equal to the dense solver
    /// and to clarabel, KKT, and pruning exact.
    #[test]
    fn planner_shape_matches_dense_and_clarabel(seed in 0u64..100_000) {
        let p = planner_shape::planner_like_problem(seed);
        let (rows, offs) = rows_of::<3>(&p);
        let mut qp = SmallQpSolver::<3>::with_capacity(rows.len());
        let mut x = [0.0; 3];
        let out = qp.solve(&rows, &offs, &mut x).unwrap();
        let mut xd = DVector::zeros(3);
        let od = DenseQpSolver::new(3, 0, rows.len()).solve(&p, &mut xd).unwrap();
        prop_assert_eq!(out.status.is_solved(), od.status.is_solved(), "{:?} vs {:?}", out.status, od.status);
        if out.status.is_solved() {
            for k in 0..3 {
                prop_assert!((x[k] - xd[k]).abs() < 1e-8 * (1.0 + xd.amax()));
            }
            let eye = SMatrix::<f64, 3, 3>::identity();
            check_kkt(&qp, &eye, &SVector::zeros(), &rows, &offs, &x)?;
            // an interior point approaches a degenerate vertex slowly (objective gap eps leaves
            // x off by about sqrt(eps)): a tight clarabel tolerance, a 1e-5 comparison; the
            // exact check is the KKT one above
            let mut xc = DVector::zeros(3);
            let mut cl = ClarabelQpSolver::with_settings(ClarabelQpSettings {
                tolerance: 1e-11,
                max_iterations: 1000,
                ..ClarabelQpSettings::default()
            });
            let oc = cl.solve(&p, &mut xc).unwrap();
            prop_assert_eq!(oc.status, QpStatus::Solved);
            for k in 0..3 {
                prop_assert!((x[k] - xc[k]).abs() < 1e-5 * (1.0 + xd.amax()), "{x:?} vs {xc}");
            }
        }
        let mut plain = qp.clone();
        plain.set_pruning(false);
        let mut xp = [0.0; 3];
        prop_assert_eq!(plain.solve(&rows, &offs, &mut xp).unwrap(), out);
        prop_assert_eq!(xp, x);
        closed_form_matches_factored(&qp, &rows, &offs, &x, out)?;
    }

    /// `N = 3`, `H = I` with a random linear term (so `x0 != 0` and the per-row radii of the
    /// pruning): the closed-form directions against the factored method, feasible and not.
    #[test]
    fn identity_objective_closed_form_matches_factored(
        seed in any::<u64>(), m in 0usize..80, f in any::<bool>(), linear in any::<bool>()
    ) {
        let r = random::<3>(seed, m, f);
        let mut qp = SmallQpSolver::<3>::with_capacity(r.rows.len());
        let g = if linear { r.g } else { SVector::zeros() };
        qp.set_objective(&SMatrix::identity(), &g).unwrap();
        let mut x = [0.0; 3];
        let out = qp.solve(&r.rows, &r.offs, &mut x).unwrap();
        prop_assert_eq!(out.status.is_solved(), f, "{:?}", out.status);
        if f {
            check_kkt(&qp, &SMatrix::identity(), &g, &r.rows, &r.offs, &x)?;
        }
        closed_form_matches_factored(&qp, &r.rows, &r.offs, &x, out)?;
    }
}

/// The closed-form kernel of `qp` (`N = 3`, `H = I`) and the factored one take the same
/// steps: the same outcome, iteration count, rows in the active set and (to rounding) `x`.
fn closed_form_matches_factored(
    qp: &SmallQpSolver<3>,
    rows: &[[f64; 3]],
    offs: &[f64],
    x: &[f64; 3],
    out: climb_core::qp::SmallQpOutput,
) -> Result<(), TestCaseError> {
    let mut factored = qp.clone();
    factored.set_closed_form(false);
    let mut xf = [0.0; 3];
    let of = factored.solve(rows, offs, &mut xf).unwrap();
    prop_assert_eq!(of.iterations, out.iterations);
    match (of.status, out.status) {
        (SmallQpStatus::Solved, SmallQpStatus::Solved)
        | (SmallQpStatus::MaxIterations, SmallQpStatus::MaxIterations) => {}
        (
            SmallQpStatus::Infeasible {
                row: a,
                violation: va,
            },
            SmallQpStatus::Infeasible {
                row: b,
                violation: vb,
            },
        ) => {
            prop_assert_eq!(a, b);
            prop_assert!((va - vb).abs() < 1e-9 * (1.0 + va.abs()));
        }
        (a, b) => prop_assert!(false, "factored {a:?}, closed form {b:?}"),
    }
    let mut act_f: Vec<usize> = factored.active_set().map(|(r, _)| r).collect();
    let mut act_c: Vec<usize> = qp.active_set().map(|(r, _)| r).collect();
    act_f.sort_unstable();
    act_c.sort_unstable();
    prop_assert_eq!(act_f, act_c);
    let scale = 1.0 + x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for k in 0..3 {
        prop_assert!((x[k] - xf[k]).abs() < 1e-10 * scale, "{x:?} vs {xf:?}");
    }
    Ok(())
}

#[test]
fn planner_shape_has_active_rows_and_static_cases() {
    // the shape exercises both the x = 0 shortcut and several active rows
    let (mut moving, mut three_active) = (0, 0);
    for seed in 0..200 {
        let (rows, offs) = rows_of::<3>(&planner_shape::planner_like_problem(seed));
        let mut qp = SmallQpSolver::<3>::new();
        let mut x = [0.0; 3];
        if qp.solve(&rows, &offs, &mut x).unwrap().status.is_solved() {
            moving += usize::from(x != [0.0; 3]);
            three_active += usize::from(qp.active_set().count() == 3);
        }
    }
    assert!(moving > 20 && three_active > 0, "{moving} {three_active}");
}

#[test]
fn analytic_cases() {
    let mut qp = SmallQpSolver::<2>::new();
    let mut x = [0.0; 2];
    // no rows: the unconstrained minimum
    let out = qp.solve(&[], &[], &mut x).unwrap();
    assert_eq!(out.status, SmallQpStatus::Solved);
    assert_eq!(x, [0.0, 0.0]);
    // min 1/2 |x - (1, 2)|^2 s.t. x0 + x1 <= 1: projection onto the half-plane
    qp.set_objective(&SMatrix::identity(), &SVector::<f64, 2>::new(-1.0, -2.0))
        .unwrap();
    assert_eq!(qp.unconstrained_minimum(), [1.0, 2.0]);
    let out = qp.solve(&[[-1.0, -1.0]], &[1.0], &mut x).unwrap();
    assert!(out.status.is_solved());
    assert!(
        (x[0] - 0.0).abs() < 1e-14 && (x[1] - 1.0).abs() < 1e-14,
        "{x:?}"
    );
    let (row, u) = qp.active_set().next().unwrap();
    assert_eq!(row, 0);
    assert!((u - 1.0).abs() < 1e-14);
    // a drop: x0 + x1 >= 4 is added first (most violated), x0 >= 3 then frees it
    let mut qp = SmallQpSolver::<2>::new();
    let out = qp
        .solve(&[[1.0, 1.0], [1.0, 0.0]], &[-4.0, -3.0], &mut x)
        .unwrap();
    assert!(out.status.is_solved());
    assert!(
        (x[0] - 3.0).abs() < 1e-12 && (x[1] - 1.0).abs() < 1e-12,
        "{x:?}"
    );
}

#[test]
fn bad_input_is_a_typed_error() {
    let mut qp = SmallQpSolver::<3>::new();
    let mut x = [0.0; 3];
    let rows = [[1.0, 0.0, 0.0], [0.0, f64::NAN, 0.0]];
    assert_eq!(
        qp.solve(&rows, &[0.0, 0.0], &mut x),
        Err(CoreError::NonFinite {
            what: "small_qp.rows",
            index: 4
        })
    );
    assert_eq!(
        qp.solve(&rows[..1], &[f64::INFINITY], &mut x),
        Err(CoreError::NonFinite {
            what: "small_qp.offsets",
            index: 0
        })
    );
    assert!(matches!(
        qp.solve(&rows[..1], &[0.0, 1.0], &mut x),
        Err(CoreError::DimensionMismatch { .. })
    ));
    let indefinite = SMatrix::<f64, 3, 3>::from_diagonal(&SVector::<f64, 3>::new(1.0, -1.0, 1.0));
    assert!(matches!(
        qp.set_objective(&indefinite, &SVector::zeros()),
        Err(CoreError::Singular { .. })
    ));
    assert!(matches!(
        qp.set_objective(
            &SMatrix::identity(),
            &SVector::<f64, 3>::new(0.0, f64::NAN, 0.0)
        ),
        Err(CoreError::NonFinite {
            what: "small_qp.g",
            index: 1
        })
    ));
    // the failed calls kept H = I, g = 0
    assert_eq!(qp.unconstrained_minimum(), [0.0; 3]);
    assert!(qp.set_tolerance(-1.0).is_err() && qp.set_tolerance(f64::NAN).is_err());
    assert!(qp.set_tolerance(1e-9).is_ok() && qp.tolerance() == 1e-9);
}

#[test]
fn solves_do_not_allocate() {
    let problems: Vec<_> = (0..20)
        .map(|s| rows_of::<3>(&planner_shape::planner_like_problem(s)))
        .collect();
    let mut qp = SmallQpSolver::<3>::with_capacity(70);
    let mut x = [0.0; 3];
    let mut solved = 0;
    let info = allocation_counter::measure(|| {
        for (rows, offs) in &problems {
            solved += usize::from(qp.solve_unchecked(rows, offs, &mut x).status.is_solved());
        }
    });
    assert_eq!(info.count_total, 0);
    assert!(solved > 5);
}
