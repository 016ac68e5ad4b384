//! Cubic Hermite splines (appendix 8.1): boundary conditions, linear acceleration, consistency
//! of position/velocity/acceleration (finite differences), and piecewise evaluation.

use climb_core::CoreError;
use climb_core::spline::{HermitePiece, HermitePiece3, PiecewiseHermite3};
use nalgebra::{SVector, Vector3};
use proptest::prelude::*;

fn v3() -> impl Strategy<Value = Vector3<f64>> {
    (-2.0..2.0f64, -2.0..2.0f64, -2.0..2.0f64).prop_map(|(a, b, c)| Vector3::new(a, b, c))
}

fn piece() -> impl Strategy<Value = HermitePiece3> {
    (0.05..3.0f64, v3(), v3(), v3(), v3())
        .prop_map(|(t, pi, vi, pg, vg)| HermitePiece::new(t, pi, vi, pg, vg).unwrap())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn boundary_conditions_are_met(h in piece()) {
        let t = h.duration();
        prop_assert!((h.position(0.0) - h.p_i()).amax() < 1e-12);
        prop_assert!((h.position(t) - h.p_g()).amax() < 1e-12);
        prop_assert!((h.velocity(0.0) - h.v_i()).amax() < 1e-12);
        prop_assert!((h.velocity(t) - h.v_g()).amax() < 1e-12);
    }

    #[test]
    fn acceleration_is_linear_in_t(h in piece(), u0 in 0.0..1.0f64, u1 in 0.0..1.0f64, w in 0.0..1.0f64) {
        let t = h.duration();
        let (t0, t1) = (u0 * t, u1 * t);
        let tm = (1.0 - w) * t0 + w * t1;
        let lin = h.acceleration(t0) * (1.0 - w) + h.acceleration(t1) * w;
        let scale = 1.0 + h.acceleration(0.0).amax() + h.acceleration(t).amax();
        prop_assert!((h.acceleration(tm) - lin).amax() < 1e-10 * scale);
    }

    #[test]
    fn derivatives_match_finite_differences(h in piece(), u in 0.05..0.95f64) {
        let t = u * h.duration();
        let e = 1e-6 * h.duration();
        let dv = (h.position(t + e) - h.position(t - e)) / (2.0 * e);
        let da = (h.velocity(t + e) - h.velocity(t - e)) / (2.0 * e);
        let scale = 1.0 + 1.0 / h.duration();
        prop_assert!((dv - h.velocity(t)).amax() < 1e-5 * scale * scale);
        prop_assert!((da - h.acceleration(t)).amax() < 1e-4 * scale * scale * scale);
    }

    #[test]
    fn monomials_reproduce_position_velocity_acceleration(h in piece(), u in 0.0..1.0f64) {
        let t = u * h.duration();
        let c = h.monomials();
        let p = c[0] + c[1] * t + c[2] * (t * t) + c[3] * (t * t * t);
        let v = c[1] + c[2] * (2.0 * t) + c[3] * (3.0 * t * t);
        let a = c[2] * 2.0 + c[3] * (6.0 * t);
        let scale = 1.0 + 1.0 / (h.duration() * h.duration());
        prop_assert!((p - h.position(t)).amax() < 1e-11 * scale);
        prop_assert!((v - h.velocity(t)).amax() < 1e-10 * scale);
        prop_assert!((a - h.acceleration(t)).amax() < 1e-9 * scale * scale);
    }

    #[test]
    fn piecewise_curve_is_c1_and_matches_pieces(
        d in proptest::collection::vec(0.05..1.0f64, 1..5),
        knots in proptest::collection::vec((v3(), v3()), 6),
        u in 0.0..1.0f64,
    ) {
        let n = d.len();
        let p: Vec<_> = knots.iter().take(n + 1).map(|k| k.0).collect();
        let v: Vec<_> = knots.iter().take(n + 1).map(|k| k.1).collect();
        let c = PiecewiseHermite3::from_knots(&d, &p, &v).unwrap();
        prop_assert_eq!(c.max_discontinuity(), 0.0);
        let total: f64 = d.iter().sum();
        prop_assert!((c.duration() - total).abs() < 1e-12);
        // Knots are hit at piece boundaries.
        let mut t = 0.0;
        for k in 0..n {
            prop_assert!((c.position(t) - p[k]).amax() < 1e-9);
            prop_assert!((c.velocity(t) - v[k]).amax() < 1e-9);
            t += d[k];
        }
        prop_assert!((c.position(total) - p[n]).amax() < 1e-12);
        // Global evaluation equals the located piece's local evaluation.
        let tg = u * total;
        let (k, tl) = c.locate(tg);
        prop_assert!((c.start_of(k) + tl - tg).abs() < 1e-12);
        prop_assert_eq!(c.state(tg), c.pieces()[k].state(tl));
        // Clamping outside.
        prop_assert_eq!(c.state(-1.0), c.pieces()[0].state(0.0));
        prop_assert_eq!(c.state(total + 1.0), c.pieces()[n - 1].state(d[n - 1]));
    }
}

#[test]
fn analytic_straight_line() {
    // From rest at 0 to rest at 1 in 1 s: the smoothstep 3t^2 - 2t^3.
    let h = HermitePiece::<1>::new(
        1.0,
        SVector::from([0.0]),
        SVector::from([0.0]),
        SVector::from([1.0]),
        SVector::from([0.0]),
    )
    .unwrap();
    assert!((h.position(0.5)[0] - 0.5).abs() < 1e-15);
    assert!((h.velocity(0.5)[0] - 1.5).abs() < 1e-15);
    assert!((h.acceleration(0.0)[0] - 6.0).abs() < 1e-15);
    assert!((h.acceleration(1.0)[0] + 6.0).abs() < 1e-15);
}

#[test]
fn bad_input_is_rejected() {
    let z = Vector3::zeros();
    assert!(matches!(
        HermitePiece::new(0.0, z, z, z, z),
        Err(CoreError::InvalidParameter {
            name: "duration",
            ..
        })
    ));
    assert!(matches!(
        HermitePiece::new(1.0, z, Vector3::new(0.0, f64::NAN, 0.0), z, z),
        Err(CoreError::NonFinite {
            what: "hermite.v_i",
            index: 1
        })
    ));
    // every knot is checked and named, infinities as well as NaN
    let inf = Vector3::new(f64::INFINITY, 0.0, 0.0);
    assert!(matches!(
        HermitePiece::new(1.0, z, z, z, inf),
        Err(CoreError::NonFinite {
            what: "hermite.v_g",
            index: 0
        })
    ));
    assert!(matches!(
        HermitePiece::new(1.0, z, z, -inf, inf),
        Err(CoreError::NonFinite {
            what: "hermite.p_g",
            index: 0
        })
    ));
    // finite knots whose sum overflows (the fast path's check) are still accepted
    let big = Vector3::new(1e308, 1e308, 1e308);
    assert!(HermitePiece::new(1.0, big, big, big, big).is_ok());
    assert!(PiecewiseHermite3::new(vec![]).is_err());
    assert!(matches!(
        PiecewiseHermite3::from_knots(&[1.0], &[z], &[z, z]),
        Err(CoreError::DimensionMismatch { .. })
    ));
}
