//! Property tests of the QP layer: the dense Goldfarb-Idnani solver and the clarabel backend
//! agree on random feasible problems, satisfy the KKT conditions, and both report random
//! infeasible problems as infeasible.

use climb_core::qp::{
    ClarabelQpSettings, ClarabelQpSolver, DenseQpSolver, QpConstraint, QpProblem, QpSolver,
    QpStatus,
};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A random strictly convex problem built around a known feasible point `x_f`.
///
/// With `strict`, `x_f` is strictly inside every inequality and bound (Slater's condition,
/// which an interior-point method such as clarabel needs to converge reliably); without it,
/// about 30 % of the rows and the bounds pass exactly through `x_f`, so the feasible set may
/// have an empty interior.
fn random_problem(seed: u64, strict: bool) -> QpProblem {
    random_problem_sized(seed, strict, 1..=8, 3, 0..=20)
}

/// [`random_problem`] with chosen ranges of sizes.
fn random_problem_sized(
    seed: u64,
    strict: bool,
    n_range: std::ops::RangeInclusive<usize>,
    max_eq: usize,
    in_range: std::ops::RangeInclusive<usize>,
) -> QpProblem {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = rng.random_range(n_range);
    let n_eq = rng.random_range(0..=(n - 1).min(max_eq));
    let n_in = rng.random_range(in_range);
    let mut p = QpProblem::new(n, n_eq, n_in);
    let m = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
    p.h = &m * m.transpose() + DMatrix::identity(n, n) * 0.1;
    p.g = DVector::from_fn(n, |_, _| rng.random_range(-3.0..3.0));
    let xf = DVector::from_fn(n, |_, _| rng.random_range(-1.0..1.0));
    p.a_eq = DMatrix::from_fn(n_eq, n, |_, _| rng.random_range(-1.0..1.0));
    p.b_eq = &p.a_eq * &xf;
    p.a_in = DMatrix::from_fn(n_in, n, |_, _| rng.random_range(-1.0..1.0));
    let lo = if strict { 0.02 } else { 0.0 };
    let margin = |rng: &mut ChaCha8Rng| {
        if !strict && rng.random_bool(0.3) {
            0.0
        } else {
            rng.random_range(lo..0.5)
        }
    };
    let slack = DVector::from_fn(n_in, |_, _| margin(&mut rng));
    p.b_in = &p.a_in * &xf - slack;
    for i in 0..n {
        if rng.random_bool(0.3) {
            p.lb[i] = xf[i] - margin(&mut rng);
        }
        if rng.random_bool(0.3) {
            p.ub[i] = xf[i] + margin(&mut rng);
        }
    }
    p
}

/// A random strictly feasible problem (see [`random_problem`]).
fn random_feasible(seed: u64) -> QpProblem {
    random_problem(seed, true)
}

/// A random problem made infeasible by a contradictory pair of rows
/// `a x >= b` and `a x <= b - delta`, hidden among random rows.
fn random_infeasible(seed: u64) -> QpProblem {
    let mut p = random_feasible(seed);
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xdead_beef);
    let n = p.n();
    let a = DVector::from_fn(n, |_, _| rng.random_range(-1.0..1.0)) + DVector::from_element(n, 0.1);
    let b = rng.random_range(-1.0..1.0);
    let delta = rng.random_range(0.05..1.0);
    let n_in = p.n_in() + 2;
    let mut a_in = DMatrix::zeros(n_in, n);
    let mut b_in = DVector::zeros(n_in);
    let k1 = rng.random_range(0..n_in);
    let k2 = (k1 + 1 + rng.random_range(0..n_in - 1)) % n_in;
    let mut src = 0;
    for r in 0..n_in {
        if r == k1 {
            a_in.row_mut(r).copy_from(&a.transpose());
            b_in[r] = b;
        } else if r == k2 {
            a_in.row_mut(r).copy_from(&(-a.transpose()));
            b_in[r] = -(b - delta);
        } else {
            a_in.row_mut(r).copy_from(&p.a_in.row(src));
            b_in[r] = p.b_in[src];
            src += 1;
        }
    }
    p.a_in = a_in;
    p.b_in = b_in;
    p
}

/// A feasible problem made degenerate: duplicated rows, positively scaled copies, redundant
/// copies with slack and all-zero rows with a non-positive right-hand side.
fn random_degenerate(seed: u64) -> QpProblem {
    let p = random_feasible(seed);
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
    let n = p.n();
    let extra = rng.random_range(1..=6usize);
    let n_in = p.n_in() + extra;
    let mut a_in = DMatrix::zeros(n_in, n);
    let mut b_in = DVector::zeros(n_in);
    a_in.rows_mut(0, p.n_in()).copy_from(&p.a_in);
    b_in.rows_mut(0, p.n_in()).copy_from(&p.b_in);
    for r in p.n_in()..n_in {
        if p.n_in() == 0 || rng.random_bool(0.2) {
            b_in[r] = -rng.random_range(0.0..1.0); // zero row, always satisfied
            continue;
        }
        let src = rng.random_range(0..p.n_in());
        let scale = if rng.random_bool(0.5) {
            1.0
        } else {
            rng.random_range(0.1..10.0)
        };
        let slack = if rng.random_bool(0.5) {
            0.0
        } else {
            rng.random_range(0.0..0.3)
        };
        a_in.row_mut(r).copy_from(&(p.a_in.row(src) * scale));
        b_in[r] = p.b_in[src] * scale - slack;
    }
    QpProblem { a_in, b_in, ..p }
}

/// KKT conditions from the dense solver's active set and multipliers.
fn check_kkt(p: &QpProblem, x: &DVector<f64>, solver: &DenseQpSolver) -> Result<(), TestCaseError> {
    let n = p.n();
    let mut grad = &p.h * x + &p.g;
    for (c, u) in solver.active_set() {
        let (normal, residual) = match c {
            QpConstraint::Eq(i) => (p.a_eq.row(i).transpose(), p.residual(c, x)),
            QpConstraint::Ineq(i) => {
                prop_assert!(u >= -1e-9, "negative multiplier {u} on {c:?}");
                (p.a_in.row(i).transpose(), p.residual(c, x))
            }
            QpConstraint::Lower(i) => {
                prop_assert!(u >= -1e-9, "negative multiplier {u} on {c:?}");
                (
                    DVector::from_fn(n, |k, _| if k == i { 1.0 } else { 0.0 }),
                    p.residual(c, x),
                )
            }
            QpConstraint::Upper(i) => {
                prop_assert!(u >= -1e-9, "negative multiplier {u} on {c:?}");
                (
                    DVector::from_fn(n, |k, _| if k == i { -1.0 } else { 0.0 }),
                    p.residual(c, x),
                )
            }
        };
        // Complementarity: active constraints hold with equality.
        prop_assert!(
            residual.abs() < 1e-8,
            "active {c:?} has residual {residual}"
        );
        grad -= normal * u;
    }
    prop_assert!(
        grad.norm() < 1e-8 * (1.0 + p.g.norm()),
        "stationarity residual {}",
        grad.norm()
    );
    let (worst, v) = p.max_violation(x);
    prop_assert!(v < 1e-8, "primal infeasible at {worst:?} by {v}");
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn dense_and_clarabel_agree_on_feasible_problems(seed in any::<u64>()) {
        let p = random_feasible(seed);
        let mut dense = DenseQpSolver::new(p.n(), p.n_eq(), p.n_in());
        let mut xd = DVector::zeros(p.n());
        let od = dense.solve(&p, &mut xd).unwrap();
        prop_assert_eq!(od.status, QpStatus::Solved);
        check_kkt(&p, &xd, &dense)?;

        // An interior-point solution approaches a degenerate vertex slowly: an objective gap
        // `eps` leaves `x` off by about `sqrt(eps / lambda_min(H))`. A tight tolerance makes
        // clarabel's answer accurate enough for a 1e-6 comparison.
        let mut cl = ClarabelQpSolver::with_settings(ClarabelQpSettings {
            tolerance: 1e-11,
            max_iterations: 1000,
            ..ClarabelQpSettings::default()
        });
        let mut xc = DVector::zeros(p.n());
        let oc = cl.solve(&p, &mut xc).unwrap();
        prop_assert_eq!(oc.status, QpStatus::Solved);
        prop_assert!((&xd - &xc).amax() < 1e-6, "dense {xd} vs clarabel {xc}");
        prop_assert!((od.objective - oc.objective).abs() < 1e-6 * (1.0 + od.objective.abs()));

        // A re-solve (warm start, cached factorisation) gives the same answer.
        let mut xw = DVector::zeros(p.n());
        let ow = dense.solve(&p, &mut xw).unwrap();
        prop_assert_eq!(ow.status, QpStatus::Solved);
        prop_assert!((&xw - &xd).amax() < 1e-9);
    }

    /// Controller-sized problems (20-40 variables, up to 12 equalities, 40-80 rows).
    #[test]
    fn larger_problems_agree(seed in any::<u64>()) {
        let p = random_problem_sized(seed, true, 20..=40, 12, 40..=80);
        let mut dense = DenseQpSolver::new(p.n(), p.n_eq(), p.n_in());
        let mut xd = DVector::zeros(p.n());
        let od = dense.solve(&p, &mut xd).unwrap();
        prop_assert_eq!(od.status, QpStatus::Solved);
        check_kkt(&p, &xd, &dense)?;
        let mut cl = ClarabelQpSolver::with_settings(ClarabelQpSettings {
            tolerance: 1e-11,
            max_iterations: 1000,
            ..ClarabelQpSettings::default()
        });
        let mut xc = DVector::zeros(p.n());
        let oc = cl.solve(&p, &mut xc).unwrap();
        prop_assert_eq!(oc.status, QpStatus::Solved);
        // The dense answer is already certified by KKT above. clarabel's interior-point answer
        // sits `sqrt(eps / lambda_min(H))` off a degenerate vertex: with eps = 1e-11 and
        // lambda_min(H) >= 0.1 that is up to 1e-5 (seen: 1.006e-6 at seed
        // 18340151316653374867), while its objective is off by about eps.
        prop_assert!((&xd - &xc).amax() < 1e-5, "max diff {}", (&xd - &xc).amax());
        prop_assert!(
            (od.objective - oc.objective).abs() < 1e-8 * (1.0 + od.objective.abs()),
            "objective dense {} vs clarabel {}", od.objective, oc.objective
        );
    }

    /// Feasible sets with empty interior (rows and bounds through the feasible point): the
    /// dense solver still solves them and satisfies KKT.
    #[test]
    fn dense_solves_problems_without_interior(seed in any::<u64>()) {
        let p = random_problem(seed, false);
        let mut dense = DenseQpSolver::new(p.n(), p.n_eq(), p.n_in());
        let mut xd = DVector::zeros(p.n());
        let od = dense.solve(&p, &mut xd).unwrap();
        prop_assert_eq!(od.status, QpStatus::Solved);
        check_kkt(&p, &xd, &dense)?;
    }

    #[test]
    fn degenerate_problems_are_solved_consistently(seed in any::<u64>()) {
        let p = random_degenerate(seed);
        let mut dense = DenseQpSolver::new(p.n(), p.n_eq(), p.n_in());
        let mut xd = DVector::zeros(p.n());
        let od = dense.solve(&p, &mut xd).unwrap();
        prop_assert_eq!(od.status, QpStatus::Solved);
        check_kkt(&p, &xd, &dense)?;
        let mut cl = ClarabelQpSolver::with_settings(ClarabelQpSettings {
            tolerance: 1e-11,
            max_iterations: 1000,
            ..ClarabelQpSettings::default()
        });
        let mut xc = DVector::zeros(p.n());
        let oc = cl.solve(&p, &mut xc).unwrap();
        prop_assert_eq!(oc.status, QpStatus::Solved);
        // Duplicated rows make the multipliers non-unique; an interior-point method then stops
        // a little further from the vertex (about 1e-6 here), while the dense solution is
        // certified by the KKT check above. Hence a looser comparison.
        prop_assert!((&xd - &xc).amax() < 1e-5, "dense {xd} vs clarabel {xc}");
    }

    #[test]
    fn infeasible_problems_are_reported_by_both(seed in any::<u64>()) {
        let p = random_infeasible(seed);
        let mut dense = DenseQpSolver::new(p.n(), p.n_eq(), p.n_in());
        let mut x = DVector::zeros(p.n());
        let od = dense.solve(&p, &mut x).unwrap();
        match od.status {
            QpStatus::Infeasible { violation, .. } => prop_assert!(violation > 0.0),
            s => prop_assert!(false, "dense reported {s:?}"),
        }
        let mut cl = ClarabelQpSolver::new();
        let oc = cl.solve(&p, &mut x).unwrap();
        match oc.status {
            QpStatus::Infeasible { violation, .. } => prop_assert!(violation > 0.0),
            s => prop_assert!(false, "clarabel reported {s:?}"),
        }
    }
}
