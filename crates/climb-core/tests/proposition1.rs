//! Proposition 1 (section 3.2, proof in appendix 8.3): if `(f B1 + B2) x + c >= 0` holds at
//! `f_min` and at `f_max`, it holds for every `f` in between. Checked with proptest, combined
//! with the exact quadratic bounds of the planner's phase functions, and counter-checked: with
//! only one bound the conclusion fails, and a deterministic search must find a counterexample.

use climb_core::quadratic::Quadratic;
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Random `B1, B2 (m x n), x` and a `c` that makes the inequality hold at both bounds (with
/// zero slack on some rows, so the premise is tight).
fn instance(
    seed: u64,
    f_min: f64,
    f_max: f64,
) -> (DMatrix<f64>, DMatrix<f64>, DVector<f64>, DVector<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let m = rng.random_range(1..=12usize);
    let n = rng.random_range(1..=4usize);
    let b1 = DMatrix::from_fn(m, n, |_, _| rng.random_range(-5.0..5.0));
    let b2 = DMatrix::from_fn(m, n, |_, _| rng.random_range(-5.0..5.0));
    let x = DVector::from_fn(n, |_, _| rng.random_range(-2.0..2.0));
    let lo = (&b1 * f_min + &b2) * &x;
    let hi = (&b1 * f_max + &b2) * &x;
    let c = DVector::from_fn(m, |i, _| {
        let slack = if rng.random_bool(0.5) {
            0.0
        } else {
            rng.random_range(0.0..1.0)
        };
        -lo[i].min(hi[i]) + slack
    });
    (b1, b2, x, c)
}

fn lhs(
    b1: &DMatrix<f64>,
    b2: &DMatrix<f64>,
    x: &DVector<f64>,
    c: &DVector<f64>,
    f: f64,
) -> DVector<f64> {
    (b1 * f + b2) * x + c
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]

    #[test]
    fn holds_between_the_bounds(seed in any::<u64>(), f0 in -10.0..10.0f64, w in 0.0..10.0f64, s in proptest::collection::vec(0.0..=1.0f64, 16)) {
        let (f_min, f_max) = (f0, f0 + w);
        let (b1, b2, x, c) = instance(seed, f_min, f_max);
        let scale = 1.0 + (b1.amax() * f_min.abs().max(f_max.abs()) + b2.amax()) * x.amax() + c.amax();
        prop_assert!(lhs(&b1, &b2, &x, &c, f_min).min() >= -1e-12 * scale);
        prop_assert!(lhs(&b1, &b2, &x, &c, f_max).min() >= -1e-12 * scale);
        for &si in &s {
            let f = f_min + si * (f_max - f_min);
            prop_assert!(lhs(&b1, &b2, &x, &c, f).min() >= -1e-12 * scale, "violated at f = {f}");
        }
    }

    /// The planner's use: `f(t)` is the swing-phase quadratic
    /// `f_s(t) = gamma (T2 - t)^2 + T3 (T3 + 2 T2 - t)` on `[0, T2]`; its exact bounds from
    /// `Quadratic::bounds` make the inequality hold at every sampled `t`.
    #[test]
    fn holds_along_the_phase_function(seed in any::<u64>(), gamma in -3.0..0.0f64, t2 in 0.05..0.6f64, t3 in 0.05..0.3f64, ts in proptest::collection::vec(0.0..=1.0f64, 16)) {
        // Expand gamma (T2 - t)^2 + T3 (T3 + 2 T2) - T3 t.
        let q = Quadratic::new(gamma, -2.0 * gamma * t2 - t3, gamma * t2 * t2 + t3 * (t3 + 2.0 * t2));
        let bounds = q.bounds(t2).unwrap();
        let (b1, b2, x, c) = instance(seed, bounds.min, bounds.max);
        let scale = 1.0 + (b1.amax() * bounds.min.abs().max(bounds.max.abs()) + b2.amax()) * x.amax() + c.amax();
        for &u in &ts {
            let t = u * t2;
            let f = q.eval(t);
            prop_assert!(f >= bounds.min - 1e-12 && f <= bounds.max + 1e-12);
            prop_assert!(lhs(&b1, &b2, &x, &c, f).min() >= -1e-12 * scale, "violated at t = {t}");
        }
    }
}

/// Counter-check: keeping only the `f_min` bound (the premise at `f_max` dropped), the
/// conclusion is false in general. A deterministic search over seeds must find an instance
/// that holds at `f_min` but is violated somewhere in `(f_min, f_max]`; if Proposition 1 did
/// not need both bounds, this test would fail.
#[test]
fn one_bound_is_not_enough() {
    let (f_min, f_max) = (0.0, 1.0);
    let mut found = 0;
    for seed in 0..200u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let m = 4;
        let b1 = DMatrix::from_fn(m, 2, |_, _| rng.random_range(-5.0..5.0));
        let b2 = DMatrix::from_fn(m, 2, |_, _| rng.random_range(-5.0..5.0));
        let x = DVector::from_fn(2, |_, _| rng.random_range(-2.0..2.0));
        // Tight at f_min only.
        let c = -(&b1 * f_min + &b2) * &x;
        assert!(lhs(&b1, &b2, &x, &c, f_min).min() >= -1e-12);
        let violated = (1..=20).any(|k| {
            let f = f_min + (f_max - f_min) * f64::from(k) / 20.0;
            lhs(&b1, &b2, &x, &c, f).min() < -1e-9
        });
        if violated {
            found += 1;
        }
    }
    assert!(
        found > 0,
        "no counterexample found: the counter-check is broken"
    );
    // With both bounds enforced, the same search finds nothing (Proposition 1).
    for seed in 0..200u64 {
        let (b1, b2, x, c) = instance(seed, f_min, f_max);
        for k in 0..=20 {
            let f = f_min + (f_max - f_min) * f64::from(k) / 20.0;
            assert!(lhs(&b1, &b2, &x, &c, f).min() >= -1e-9);
        }
    }
}
