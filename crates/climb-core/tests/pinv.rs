//! Damped pseudo-inverse and null-space projector: Penrose identities, the damped
//! least-squares normal equations, and projector properties, on random (also rank-deficient)
//! Jacobians.

use climb_core::pinv::{
    PinvSettings, PinvWorkspace, damped_pinv, damped_pinv_and_projector_into,
    null_space_projector_into,
};
use nalgebra::DMatrix;
use proptest::prelude::*;

/// A random `m x n` matrix of rank at most `r`.
fn jacobian() -> impl Strategy<Value = DMatrix<f64>> {
    (1usize..8, 1usize..10, 1usize..8).prop_flat_map(|(m, n, r)| {
        let r = r.min(m).min(n);
        (
            proptest::collection::vec(-1.0..1.0f64, m * r),
            proptest::collection::vec(-1.0..1.0f64, r * n),
        )
            .prop_map(move |(a, b)| DMatrix::from_vec(m, r, a) * DMatrix::from_vec(r, n, b))
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn penrose_identities(j in jacobian()) {
        let p = damped_pinv(&j, &PinvSettings { damping: 0.0, rcond: 1e-9 }).unwrap();
        let tol = 1e-8 * (1.0 + p.amax()) * (1.0 + j.amax());
        prop_assert!((&j * &p * &j - &j).amax() < tol);
        prop_assert!((&p * &j * &p - &p).amax() < tol * (1.0 + p.amax()));
        let jp = &j * &p;
        let pj = &p * &j;
        prop_assert!((&jp - jp.transpose()).amax() < tol);
        prop_assert!((&pj - pj.transpose()).amax() < tol);
    }

    #[test]
    fn damped_pinv_solves_the_regularised_normal_equations(j in jacobian(), lambda in 0.01..1.0f64) {
        let (m, n) = j.shape();
        let p = damped_pinv(&j, &PinvSettings { damping: lambda, rcond: 0.0 }).unwrap();
        // J^+_lambda = (J^T J + lambda^2 I)^-1 J^T
        let lhs = (j.transpose() * &j + DMatrix::<f64>::identity(n, n) * (lambda * lambda)) * &p;
        prop_assert!((lhs - j.transpose()).amax() < 1e-9, "m {m} n {n}");
    }

    #[test]
    fn null_space_projector_properties(j in jacobian()) {
        let (m, n) = j.shape();
        let mut ws = PinvWorkspace::new(m, n);
        let settings = PinvSettings { damping: 0.1, rcond: 1e-9 };
        let mut nn = DMatrix::zeros(n, n);
        null_space_projector_into(&mut ws, &j, &settings, &mut nn).unwrap();
        prop_assert!((&j * &nn).amax() < 1e-9 * (1.0 + j.amax()));
        prop_assert!((&nn * &nn - &nn).amax() < 1e-9);
        prop_assert!((&nn - nn.transpose()).amax() < 1e-12);
        // Rank: trace N = n - rank J.
        let rank = ws.singular_values().filter(|&s| s > 1e-9 * ws.singular_values().next().unwrap_or(0.0)).count();
        prop_assert!((nn.trace() - (n - rank) as f64).abs() < 1e-8);
        // N = I - J^+ J for the undamped J^+.
        let p0 = damped_pinv(&j, &PinvSettings { damping: 0.0, rcond: 1e-9 }).unwrap();
        prop_assert!((DMatrix::<f64>::identity(n, n) - &p0 * &j - &nn).amax() < 1e-8 * (1.0 + p0.amax()));
        // The combined call agrees.
        let mut p = DMatrix::zeros(n, m);
        let mut nn2 = DMatrix::zeros(n, n);
        damped_pinv_and_projector_into(&mut ws, &j, &settings, &mut p, &mut nn2).unwrap();
        prop_assert!((&nn2 - &nn).amax() < 1e-14);
    }
}

#[test]
fn bad_input_is_rejected() {
    let mut ws = PinvWorkspace::new(2, 3);
    let mut out = DMatrix::zeros(3, 2);
    let mut j = DMatrix::zeros(2, 3);
    let s = PinvSettings::default();
    assert!(
        climb_core::pinv::damped_pinv_into(&mut ws, &DMatrix::zeros(3, 3), &s, &mut out).is_err()
    );
    assert!(
        climb_core::pinv::damped_pinv_into(&mut ws, &j, &s, &mut DMatrix::zeros(2, 3)).is_err()
    );
    j[(1, 1)] = f64::NAN;
    assert!(matches!(
        climb_core::pinv::damped_pinv_into(&mut ws, &j, &s, &mut out),
        Err(climb_core::CoreError::NonFinite {
            what: "pinv.j",
            index: 3
        })
    ));
    let bad = PinvSettings { damping: -1.0, ..s };
    assert!(
        climb_core::pinv::damped_pinv_into(&mut ws, &DMatrix::zeros(2, 3), &bad, &mut out).is_err()
    );
}
