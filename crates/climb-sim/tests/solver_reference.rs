//! The Gauss-Seidel Coulomb solver against exact references: clarabel on the equivalent SOCP
//! fixed point, and the natural-map residual of the exact law.
#![allow(non_snake_case)]

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT::SecondOrderConeT,
};
use climb_sim::solver::{BlockKind, ContactSolver, SolveStatus, SolverSettings};
use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// min 1/2 l^T W l + q^T l  s.t.  l_i in {||l_t|| <= mu_i l_n}, with clarabel.
fn clarabel_socp(W: &DMatrix<f64>, q: &DVector<f64>, mu: &[f64]) -> DVector<f64> {
    let m = W.nrows();
    // P upper triangle, CSC.
    let mut colptr = vec![0usize];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for j in 0..m {
        for i in 0..=j {
            rowval.push(i);
            nzval.push(W[(i, j)]);
        }
        colptr.push(rowval.len());
    }
    let P = CscMatrix::new(m, m, colptr, rowval, nzval);
    // s = -A l in SOC: (mu l_n, l_t1, l_t2).
    let mut A = DMatrix::<f64>::zeros(m, m);
    for (c, &mu_c) in mu.iter().enumerate() {
        let s = 3 * c;
        A[(s, s + 2)] = -mu_c;
        A[(s + 1, s)] = -1.0;
        A[(s + 2, s + 1)] = -1.0;
    }
    let mut colptr = vec![0usize];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for j in 0..m {
        for i in 0..m {
            if A[(i, j)] != 0.0 {
                rowval.push(i);
                nzval.push(A[(i, j)]);
            }
        }
        colptr.push(rowval.len());
    }
    let Acsc = CscMatrix::new(m, m, colptr, rowval, nzval);
    let cones: Vec<_> = mu.iter().map(|_| SecondOrderConeT(3)).collect();
    let settings = DefaultSettings {
        verbose: false,
        tol_gap_abs: 1e-12,
        tol_gap_rel: 1e-12,
        tol_feas: 1e-12,
        ..DefaultSettings::default()
    };
    let qv: Vec<f64> = q.iter().copied().collect();
    let b = vec![0.0; m];
    let mut solver = DefaultSolver::new(&P, &qv, &Acsc, &b, &cones, settings).unwrap();
    solver.solve();
    assert!(matches!(
        solver.solution.status,
        SolverStatus::Solved | SolverStatus::AlmostSolved
    ));
    DVector::from_vec(solver.solution.x.clone())
}

fn random_problem(
    rng: &mut ChaCha8Rng,
    nc: usize,
    ndof: usize,
) -> (DMatrix<f64>, DVector<f64>, Vec<f64>) {
    let m = 3 * nc;
    let J = DMatrix::from_fn(m, ndof, |_, _| rng.random_range(-1.0..1.0));
    let W = &J * J.transpose();
    let b = DVector::from_fn(m, |i, _| {
        if i % 3 == 2 {
            rng.random_range(-1.0..0.3)
        } else {
            rng.random_range(-1.0..1.0)
        }
    });
    let mu = (0..nc).map(|_| rng.random_range(0.1..1.0)).collect();
    (W, b, mu)
}

fn gauss_seidel(W: &DMatrix<f64>, b: &DVector<f64>, mu: &[f64]) -> (ContactSolver, SolveStatus) {
    let m = W.nrows();
    let mut solver = ContactSolver::with_capacity(m);
    solver.clear();
    for &mu_c in mu {
        solver.push(BlockKind::Contact { mu: mu_c }).unwrap();
    }
    for i in 0..m {
        for j in 0..m {
            solver.w_mut()[i * m + j] = W[(i, j)];
        }
        solver.b_mut()[i] = b[i];
    }
    let status = solver.solve(&SolverSettings {
        max_iterations: 20_000,
        tolerance: 1e-13,
        ..SolverSettings::default()
    });
    (solver, status)
}

#[test]
fn gauss_seidel_matches_clarabel_on_the_socp_fixed_point() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut worst_l: f64 = 0.0;
    let mut worst_res: f64 = 0.0;
    let mut sliding = 0;
    let mut sticking = 0;
    for _ in 0..40 {
        let nc = rng.random_range(1..=4);
        // Full-rank W (ndof >= m) so the impulses are unique.
        let (W, b, mu) = random_problem(&mut rng, nc, 3 * nc + 3);
        let (gs, status) = gauss_seidel(&W, &b, &mu);
        assert!(
            matches!(status, SolveStatus::Converged { .. }),
            "{status:?}"
        );
        let l = DVector::from_column_slice(gs.lambda());
        let u = &W * &l + &b;
        worst_res = worst_res.max(gs.coulomb_residual());
        // s_i = mu_i ||u_t,i|| e_n: the Coulomb solution solves the SOCP with q = b + s.
        let mut q = b.clone();
        for c in 0..nc {
            let ut = (u[3 * c].powi(2) + u[3 * c + 1].powi(2)).sqrt();
            q[3 * c + 2] += mu[c] * ut;
            let lt = (l[3 * c].powi(2) + l[3 * c + 1].powi(2)).sqrt();
            if l[3 * c + 2] > 1e-9 && lt > mu[c] * l[3 * c + 2] * (1.0 - 1e-9) {
                sliding += 1;
            } else if l[3 * c + 2] > 1e-9 {
                sticking += 1;
            }
        }
        let l_ref = clarabel_socp(&W, &q, &mu);
        let scale = l_ref.amax().max(1.0);
        worst_l = worst_l.max((&l - &l_ref).amax() / scale);
    }
    println!(
        "worst |lambda - lambda_clarabel| / scale = {worst_l:.2e}, worst residual {worst_res:.2e} m/s, {sliding} sliding / {sticking} sticking contacts"
    );
    assert!(sliding > 5 && sticking > 5, "both regimes exercised");
    // Clarabel is an interior-point method (tolerances 1e-12 on gap and feasibility): its
    // impulses agree to ~1e-6 relative; the exact-law residual of ours is ~1e-13.
    assert!(worst_l < 2e-5, "{worst_l}");
    assert!(worst_res < 1e-10, "{worst_res}");
}

#[test]
fn unilateral_rows_are_complementary() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..20 {
        let m = 5;
        let J = DMatrix::from_fn(m, 7, |_, _| rng.random_range(-1.0..1.0));
        let W = &J * J.transpose();
        let b = DVector::from_fn(m, |_, _| rng.random_range(-1.0..1.0));
        let mut s = ContactSolver::with_capacity(m);
        for _ in 0..m {
            s.push(BlockKind::Unilateral).unwrap();
        }
        for i in 0..m {
            for j in 0..m {
                s.w_mut()[i * m + j] = W[(i, j)];
            }
            s.b_mut()[i] = b[i];
        }
        let st = s.solve(&SolverSettings {
            max_iterations: 10_000,
            tolerance: 1e-14,
            ..SolverSettings::default()
        });
        assert!(matches!(st, SolveStatus::Converged { .. }));
        for i in 0..m {
            let (l, u) = (s.lambda()[i], s.velocity()[i]);
            assert!(l >= 0.0 && u >= -1e-12 && (l * u).abs() < 1e-12, "{l} {u}");
        }
    }
}

#[test]
fn solve_does_not_allocate() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (W, b, mu) = random_problem(&mut rng, 4, 15);
    let (mut gs, _) = gauss_seidel(&W, &b, &mu);
    let settings = SolverSettings::default();
    let info = allocation_counter::measure(|| {
        gs.clear();
        for &mu_c in &mu {
            gs.push(BlockKind::Contact { mu: mu_c });
        }
        let _ = gs.solve(&settings);
    });
    assert_eq!(info.count_total, 0);
}

/// Two rim points of one rigid pad (`W` of rank 5) whose free velocity `b` has a component in
/// the null space of `W` (a tilted pad whose gap bias asks the two points to close different
/// gaps, which no rigid motion does exactly): plain Gauss-Seidel drifts along the null space
/// (an internal force between the points growing by the same increment every sweep) and
/// stalls at the sweep cap; with the drift extrapolation and Anderson acceleration it reaches
/// the exact law.
#[test]
fn null_space_drift_of_a_rigid_pad_converges() {
    let mass = 2.0;
    let inertia = [0.01, 0.02, 0.015];
    let points = [[0.025, 0.0, -0.05], [-0.025, 0.0, -0.048]];
    // J_i = [I3 | -[p_i]x] (point velocity v + w x p_i, world frame = contact frame).
    let mut J = DMatrix::<f64>::zeros(6, 6);
    for (i, p) in points.iter().enumerate() {
        for a in 0..3 {
            J[(3 * i + a, a)] = 1.0;
        }
        let skew = [[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]];
        for a in 0..3 {
            for c in 0..3 {
                J[(3 * i + a, 3 + c)] = -skew[a][c];
            }
        }
    }
    let Minv = DMatrix::from_diagonal(&DVector::from_vec(vec![
        1.0 / mass,
        1.0 / mass,
        1.0 / mass,
        1.0 / inertia[0],
        1.0 / inertia[1],
        1.0 / inertia[2],
    ]));
    let W = &J * &Minv * J.transpose();
    let v0 = DVector::from_vec(vec![0.02, -0.01, -0.3, 0.1, -0.2, 0.05]);
    let dt = 1e-3;
    let mut b = &J * &v0;
    b[5] += 2e-6 / dt; // the second point is 2 um above the panel
    let mu = [0.8, 0.8];
    let eig = W.clone().symmetric_eigen();
    let (k0, _) = eig
        .eigenvalues
        .iter()
        .enumerate()
        .min_by(|a, c| a.1.total_cmp(c.1))
        .unwrap();
    let null_b = eig.eigenvectors.column(k0).dot(&b);
    assert!(
        eig.eigenvalues[k0].abs() < 1e-12 && null_b.abs() > 1e-6,
        "{null_b}"
    );
    let run = |settings: SolverSettings| {
        let mut s = ContactSolver::with_capacity(6);
        for &mu_c in &mu {
            s.push(BlockKind::Contact { mu: mu_c }).unwrap();
        }
        for i in 0..6 {
            for j in 0..6 {
                s.w_mut()[i * 6 + j] = W[(i, j)];
            }
            s.b_mut()[i] = b[i];
        }
        let st = s.solve(&settings);
        (st, s.coulomb_residual())
    };
    let tight = SolverSettings {
        tolerance: 1e-10,
        ..SolverSettings::default()
    };
    let plain = run(SolverSettings {
        drift_after: 0,
        anderson_after: 0,
        ..tight
    });
    let accelerated = run(tight);
    println!(
        "null-space part of b {null_b:.2e} m/s; plain GS {plain:?}; accelerated {accelerated:?}"
    );
    // The scenario exercises the stall ...
    assert!(
        matches!(plain.0, SolveStatus::MaxIterations { .. }) && plain.1 > 1e-6,
        "{plain:?}"
    );
    // ... which the accelerated solver resolves.
    assert!(
        matches!(accelerated.0, SolveStatus::Converged { .. }),
        "{accelerated:?}"
    );
    assert!(accelerated.1 < 1e-9, "{accelerated:?}");
}
