//! Friction cones and the weighted inverse: the pyramid of eq. 26 is inscribed in the exact
//! cone, its faces are exactly on their planes, the contact wrench cone (Caron et al. 2015)
//! equals the set of wrenches of corner forces in the pyramid (checked both ways, the hard way
//! with the QP solver), and the weighted inverse of appendix 8.2 solves `A f = b` with the
//! minimum weighted cost.

use climb_core::cone::{
    CWC_ROWS, cone_weighted_inverse, cone_weighted_inverse_into, contact_wrench_cone,
    friction_cone_margin, friction_pyramid, in_friction_cone, inscribed_mu, pyramid_margin,
    weighted_inverse_into,
};
use climb_core::qp::{DenseQpSolver, QpProblem, QpSolver, QpStatus};
use nalgebra::{DMatrix, DVector, SMatrix, Vector3, Vector6};
use proptest::prelude::*;

fn force() -> impl Strategy<Value = Vector3<f64>> {
    (-10.0..10.0f64, -10.0..10.0f64, -2.0..20.0f64).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

/// Corner forces in the pyramid: `f_z >= 0`, `|f_x|, |f_y| <= mu~ f_z`.
fn pyramid_force(mu: f64) -> impl Strategy<Value = Vector3<f64>> {
    let m = inscribed_mu(mu);
    (0.0..20.0f64, -1.0..=1.0f64, -1.0..=1.0f64)
        .prop_map(move |(fz, a, b)| Vector3::new(a * m * fz, b * m * fz, fz))
}

/// The wrench at the pad centre of corner forces at `(+-X, +-Y, 0)`, `[force; torque]`.
fn corner_wrench(x: f64, y: f64, f: &[Vector3<f64>; 4]) -> Vector6<f64> {
    let corners = [
        Vector3::new(x, y, 0.0),
        Vector3::new(-x, y, 0.0),
        Vector3::new(-x, -y, 0.0),
        Vector3::new(x, -y, 0.0),
    ];
    let mut w = Vector6::zeros();
    for (p, fi) in corners.iter().zip(f) {
        let tau = p.cross(fi);
        for k in 0..3 {
            w[k] += fi[k];
            w[3 + k] += tau[k];
        }
    }
    w
}

/// Whether corner forces in the pyramid produce `w`: a feasibility QP (12 variables,
/// 6 equalities, 20 pyramid rows) solved by the dense solver.
fn realisable(mu: f64, x: f64, y: f64, w: &Vector6<f64>) -> bool {
    let mut p = QpProblem::new(12, 6, 20);
    p.h *= 1e-3;
    let corners = [(x, y), (-x, y), (-x, -y), (x, -y)];
    let u = friction_pyramid(mu).unwrap();
    for (k, &(cx, cy)) in corners.iter().enumerate() {
        let c = 3 * k;
        // force rows
        for i in 0..3 {
            p.a_eq[(i, c + i)] = 1.0;
        }
        // torque = p x f with p = (cx, cy, 0): (cy fz, -cx fz, cx fy - cy fx)
        p.a_eq[(3, c + 2)] = cy;
        p.a_eq[(4, c + 2)] = -cx;
        p.a_eq[(5, c + 1)] = cx;
        p.a_eq[(5, c)] = -cy;
        p.a_in.view_mut((5 * k, c), (5, 3)).copy_from(&u);
    }
    p.b_eq.copy_from(w);
    let mut s = DenseQpSolver::new(12, 6, 20);
    let mut f = DVector::zeros(12);
    matches!(s.solve(&p, &mut f).unwrap().status, QpStatus::Solved)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn pyramid_is_inscribed_in_the_exact_cone(mu in 0.05..1.5f64, f in force()) {
        let u = friction_pyramid(mu).unwrap();
        if (u * f).min() >= 0.0 {
            prop_assert!(friction_cone_margin(mu, &f) >= -1e-12);
            prop_assert!(in_friction_cone(mu, &f, 1e-12));
            prop_assert!(pyramid_margin(mu, &f) >= 0.0);
        } else {
            prop_assert!(pyramid_margin(mu, &f) < 0.0);
        }
    }

    #[test]
    fn pyramid_faces_are_exactly_on_the_boundary(mu in 0.05..1.5f64, fz in 0.0..20.0f64, a in -1.0..=1.0f64, face in 0usize..4) {
        let m = inscribed_mu(mu);
        // A point on lateral face `face` (|f_x| = mu~ f_z or |f_y| = mu~ f_z).
        let f = match face {
            0 => Vector3::new(-m * fz, a * m * fz, fz),
            1 => Vector3::new(m * fz, a * m * fz, fz),
            2 => Vector3::new(a * m * fz, -m * fz, fz),
            _ => Vector3::new(a * m * fz, m * fz, fz),
        };
        let uf = friction_pyramid(mu).unwrap() * f;
        prop_assert!(uf.min().abs() <= 1e-12 * (1.0 + fz), "min row {}", uf.min());
        prop_assert!(uf[face + 1].abs() <= 1e-12 * (1.0 + fz));
        prop_assert!(pyramid_margin(mu, &f).abs() <= 1e-12 * (1.0 + fz));
        // The edges (|a| = 1) touch the exact cone.
        if a.abs() == 1.0 {
            prop_assert!(friction_cone_margin(mu, &f).abs() <= 1e-12 * (1.0 + fz));
        }
    }

    #[test]
    fn cwc_contains_corner_force_wrenches(mu in 0.1..1.2f64, x in 0.005..0.1f64, y in 0.005..0.1f64,
        f0 in pyramid_force(1.0), f1 in pyramid_force(1.0), f2 in pyramid_force(1.0), f3 in pyramid_force(1.0)) {
        // Rescale the mu = 1 samples to this mu (tangential part scales with mu~).
        let s = |f: Vector3<f64>| Vector3::new(f.x * mu, f.y * mu, f.z);
        let w = corner_wrench(x, y, &[s(f0), s(f1), s(f2), s(f3)]);
        let (u, _) = contact_wrench_cone(mu, x, y, None).unwrap();
        prop_assert_eq!(u.nrows(), CWC_ROWS);
        let uw = &u * DVector::from_column_slice(w.as_slice());
        prop_assert!(uw.min() >= -1e-9 * (1.0 + w.amax()), "row {} = {}", uw.imin(), uw.min());
    }

    #[test]
    fn cwc_wrenches_are_realisable_by_corner_forces(mu in 0.2..1.0f64, x in 0.01..0.05f64, y in 0.01..0.05f64,
        w in proptest::collection::vec(-1.0..1.0f64, 6)) {
        let (u, _) = contact_wrench_cone(mu, x, y, None).unwrap();
        // A random wrench around a pure 10 N push; keep it if it is inside the CWC with margin
        // (or clearly outside), then the QP must agree.
        let w = Vector6::new(3.0 * w[0], 3.0 * w[1], 10.0 + 5.0 * w[2], 0.3 * w[3], 0.3 * w[4], 0.2 * w[5]);
        let uw = &u * DVector::from_column_slice(w.as_slice());
        let rel = uw.min() / u.row(uw.imin()).norm();
        prop_assume!(rel.abs() > 1e-6);
        prop_assert_eq!(realisable(mu, x, y, &w), rel > 0.0, "margin {}", rel);
    }

    #[test]
    fn weighted_inverse_solves_and_minimises(seed_a in proptest::collection::vec(-1.0..1.0f64, 54),
        mu in proptest::collection::vec(0.1..1.5f64, 3),
        b in proptest::collection::vec(-20.0..20.0f64, 6),
        delta in proptest::collection::vec(-1.0..1.0f64, 9)) {
        let a = DMatrix::from_column_slice(6, 9, &seed_a);
        let ainv = match cone_weighted_inverse(&a, &mu) {
            Ok(m) => m,
            Err(e) => return Err(TestCaseError::reject(format!("{e}"))),
        };
        let b = DVector::from_column_slice(&b);
        let f = &ainv * &b;
        // A f = b (A A_W^+ = I).
        prop_assert!((&a * &ainv - DMatrix::<f64>::identity(6, 6)).amax() < 1e-8 * (1.0 + ainv.amax()));
        prop_assert!((&a * &f - &b).amax() < 1e-8 * (1.0 + b.amax()) * (1.0 + ainv.amax()));
        // Minimal f^T W f among solutions: perturb along the null space of A.
        let w = DVector::from_fn(9, |i, _| if i % 3 == 2 { 1.0 } else { 1.0 / (mu[i / 3] * mu[i / 3]) });
        let cost = |f: &DVector<f64>| f.iter().zip(w.iter()).map(|(fi, wi)| wi * fi * fi).sum::<f64>();
        let d = DVector::from_column_slice(&delta);
        let null = &d - &ainv * (&a * &d);
        prop_assert!((&a * &null).amax() < 1e-8 * (1.0 + ainv.amax()));
        for s in [1e-3, 0.1, 1.0, 10.0] {
            let g = &f + &null * s;
            prop_assert!(cost(&g) >= cost(&f) - 1e-9 * (1.0 + cost(&f)));
        }
    }
}

#[test]
fn weighted_inverse_fixed_size_matches_dynamic() {
    let a = SMatrix::<f64, 6, 12>::from_fn(|i, j| {
        ((i * 7 + j * 3) % 11) as f64 - 5.0 + if i == j % 6 { 4.0 } else { 0.0 }
    });
    let mu = [0.3, 0.5, 0.7, 0.9];
    let mut out = SMatrix::<f64, 12, 6>::zeros();
    cone_weighted_inverse_into(&a, &mu, &mut out).unwrap();
    let dynamic =
        cone_weighted_inverse(&DMatrix::from_column_slice(6, 12, a.as_slice()), &mu).unwrap();
    assert!((DMatrix::from_column_slice(12, 6, out.as_slice()) - dynamic).amax() < 1e-12);
    // The weights mu^2 make the slippery contact (mu = 0.3) carry less tangential force.
    let mut w = [0.0; 12];
    climb_core::cone::cone_weight_inverse_into(&mu, &mut w).unwrap();
    assert_eq!(&w[..3], &[0.09, 0.09, 1.0]);
    let mut out2 = SMatrix::<f64, 12, 6>::zeros();
    weighted_inverse_into(&a, &w, &mut out2).unwrap();
    assert_eq!(out, out2);
}

#[test]
fn cone_inputs_are_validated() {
    assert!(contact_wrench_cone(0.5, 0.0, 0.02, None).is_err());
    assert!(contact_wrench_cone(0.5, 0.02, 0.02, Some(-1.0)).is_err());
    let a = SMatrix::<f64, 6, 9>::zeros();
    let mut out = SMatrix::<f64, 9, 6>::zeros();
    assert!(cone_weighted_inverse_into(&a, &[0.5, 0.5], &mut out).is_err());
    assert!(cone_weighted_inverse_into(&a, &[0.5, f64::NAN, 0.5], &mut out).is_err());
    let mut a = SMatrix::<f64, 6, 9>::identity();
    a[(0, 8)] = f64::NAN;
    assert!(matches!(
        cone_weighted_inverse_into(&a, &[0.5; 3], &mut out),
        Err(climb_core::CoreError::NonFinite { .. })
    ));
}
