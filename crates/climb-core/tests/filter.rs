//! Low-pass filters: analytic step and ramp responses, DC gain, -3 dB point, parameter
//! validation, NaN rule, generic (vector) filtering, allocation-free updates.

use std::f64::consts::PI;

use climb_core::CoreError;
use climb_core::filter::{
    Discretisation, LowPass, LowPassSettings, SecondOrderLowPass, SecondOrderSettings,
};
use nalgebra::{SVector, Vector3};
use proptest::prelude::*;

fn zoh(fc: f64, dt: f64) -> LowPass<f64> {
    LowPass::try_new(LowPassSettings::new(fc, dt)).unwrap()
}

#[test]
fn alpha_is_exact_zero_order_hold() {
    let s = LowPassSettings::new(30.0, 1e-3);
    let expected = 1.0 - (-2.0 * PI * 30.0 * 1e-3_f64).exp();
    assert!((s.alpha() - expected).abs() < 1e-15);
    assert!((s.time_constant() - 1.0 / (60.0 * PI)).abs() < 1e-15);
}

#[test]
fn step_response_matches_sampled_continuous_response() {
    for &(fc, dt) in &[(30.0, 1e-3), (5.0, 1e-2), (100.0, 1e-4), (200.0, 1e-3)] {
        let mut lp = zoh(fc, dt);
        let tau = 1.0 / (2.0 * PI * fc);
        // Start at rest, then a unit step: y_k = 1 - exp(-(k+1) dt / tau).
        assert_eq!(lp.update(0.0).unwrap(), 0.0);
        for k in 0..2000 {
            let y = lp.update(1.0).unwrap();
            let analytic = 1.0 - (-((k + 1) as f64) * dt / tau).exp();
            assert!(
                (y - analytic).abs() < 1e-12,
                "fc {fc} dt {dt} k {k}: {y} vs {analytic}"
            );
        }
    }
}

#[test]
fn tustin_step_response_matches_its_recursion_closed_form() {
    // y_k = 1 - (1 - b0) a^k ... derived: from rest, step at k = 0 with x_{-1} = 0:
    // y_0 = b0, y_k = a y_{k-1} + b0 + b1 = a y_{k-1} + (1 - a) -> y_k = 1 - (1 - b0) a^k.
    let s = LowPassSettings::new(30.0, 1e-3).with_discretisation(Discretisation::Tustin);
    let (a, b0, b1) = s.coefficients();
    assert!((a + b0 + b1 - 1.0).abs() < 1e-15);
    let mut lp = LowPass::<f64>::try_new(s).unwrap();
    lp.update(0.0).unwrap();
    for k in 0..500 {
        let y = lp.update(1.0).unwrap();
        let analytic = 1.0 - (1.0 - b0) * a.powi(k);
        assert!((y - analytic).abs() < 1e-12, "k {k}: {y} vs {analytic}");
    }
}

#[test]
fn dc_gain_is_one() {
    for disc in [Discretisation::ZeroOrderHold, Discretisation::Tustin] {
        let s = LowPassSettings::new(12.0, 1e-3).with_discretisation(disc);
        assert!((s.gain_at(0.0) - 1.0).abs() < 1e-14);
        let mut lp = LowPass::<f64>::try_new(s).unwrap();
        lp.update(0.0).unwrap();
        let mut y = 0.0;
        for _ in 0..5000 {
            y = lp.update(-3.7).unwrap();
        }
        assert!((y + 3.7).abs() < 1e-12, "{disc:?}: {y}");
    }
    let mut so = SecondOrderLowPass::<f64>::try_new(SecondOrderSettings::default()).unwrap();
    so.update(0.0).unwrap();
    let mut y = 0.0;
    for _ in 0..5000 {
        y = so.update(2.5).unwrap();
    }
    assert!((y - 2.5).abs() < 1e-12, "second order: {y}");
}

/// Steady-state amplitude of the filter's response to `sin(2 pi f t)`, by simulation.
fn simulated_gain(s: LowPassSettings, f: f64) -> f64 {
    let mut lp = LowPass::<f64>::try_new(s).unwrap();
    let n = (20.0 / (f * s.dt)) as usize; // 20 periods
    let mut peak: f64 = 0.0;
    for k in 0..n {
        let y = lp.update((2.0 * PI * f * k as f64 * s.dt).sin()).unwrap();
        if k > n / 2 {
            peak = peak.max(y.abs());
        }
    }
    peak
}

#[test]
fn minus_3db_near_cutoff() {
    let inv_sqrt2 = 0.5_f64.sqrt();
    // Zero-order hold at 30 Hz / 1 kHz: within 0.2 % of the continuous -3 dB gain.
    let s = LowPassSettings::new(30.0, 1e-3);
    assert!(
        (s.gain_at(30.0) / inv_sqrt2 - 1.0).abs() < 2e-3,
        "{}",
        s.gain_at(30.0)
    );
    // The closed-form response agrees with simulation (the peak of a sampled sine is a bit
    // below the amplitude; 1 kHz / 30 Hz sampling loses < 0.5 %).
    let sim = simulated_gain(s, 30.0);
    assert!((sim / s.gain_at(30.0) - 1.0).abs() < 5e-3, "sim {sim}");
    // The frequency where the discrete gain crosses -3 dB is within 1 % of f_c.
    let (mut lo, mut hi) = (1.0, 200.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if s.gain_at(mid) > inv_sqrt2 {
            lo = mid
        } else {
            hi = mid
        }
    }
    assert!((lo / 30.0 - 1.0).abs() < 1e-2, "-3 dB at {lo} Hz");
    // Tustin with pre-warping: exactly -3 dB at f_c, and the continuous gain 1/sqrt(1+(f/fc)^2)
    // is matched closely well below Nyquist.
    let t = s.with_discretisation(Discretisation::Tustin);
    assert!((t.gain_at(30.0) - inv_sqrt2).abs() < 1e-12);
    for f in [1.0, 10.0, 60.0] {
        let cont = 1.0 / (1.0 + (f / 30.0_f64).powi(2)).sqrt();
        assert!((t.gain_at(f) - cont).abs() < 1e-2, "f {f}");
        assert!((s.gain_at(f) - cont).abs() < 1e-2, "f {f}");
    }
    // Second order, zeta = 1/sqrt(2): Butterworth, exactly -3 dB at f_n (by simulation).
    let so = SecondOrderSettings {
        cutoff_hz: 30.0,
        dt: 1e-3,
        zeta: inv_sqrt2,
    };
    let mut f2 = SecondOrderLowPass::<f64>::try_new(so).unwrap();
    let mut peak: f64 = 0.0;
    for k in 0..4000 {
        let y = f2
            .update((2.0 * PI * 30.0 * k as f64 * 1e-3).sin())
            .unwrap();
        if k > 2000 {
            peak = peak.max(y.abs());
        }
    }
    assert!(
        (peak / inv_sqrt2 - 1.0).abs() < 5e-3,
        "butterworth peak {peak}"
    );
}

#[test]
fn ramp_lag_matches_analytic_transient_and_steady_state() {
    let s = LowPassSettings::new(30.0, 1e-3);
    let alpha = s.alpha();
    let c = (1.0 - alpha) / alpha;
    assert!((s.ramp_lag() - c * 1e-3).abs() < 1e-15);
    // L = dt / (exp(dt/tau) - 1) = tau - dt/2 + dt^2 / (12 tau) + O(dt^4 / tau^3).
    let tau = s.time_constant();
    assert!((s.ramp_lag() - (tau - 0.5e-3 + 1e-6 / (12.0 * tau))).abs() < 2e-8);
    let mut lp = LowPass::<f64>::try_new(s).unwrap();
    let r = 0.7; // m/s^2 say
    for k in 0..400 {
        let y = lp.update(r * k as f64 * 1e-3).unwrap();
        let analytic = r * 1e-3 * (k as f64 - c * (1.0 - (1.0 - alpha).powi(k)));
        assert!((y - analytic).abs() < 1e-12, "k {k}");
    }
    // Tustin steady-state lag, by simulation.
    let t = s.with_discretisation(Discretisation::Tustin);
    let mut lt = LowPass::<f64>::try_new(t).unwrap();
    let mut y = 0.0;
    let n = 2000;
    for k in 0..=n {
        y = lt.update(r * k as f64 * 1e-3).unwrap();
    }
    let lag = (r * n as f64 * 1e-3 - y) / r;
    assert!(
        (lag - t.ramp_lag()).abs() < 1e-12,
        "{lag} vs {}",
        t.ramp_lag()
    );
}

#[test]
fn invalid_parameters_are_typed_errors() {
    let bad = [
        (0.0, 1e-3, "cutoff_hz"),
        (-1.0, 1e-3, "cutoff_hz"),
        (f64::NAN, 1e-3, "cutoff_hz"),
        (f64::INFINITY, 1e-3, "cutoff_hz"),
        (500.0, 1e-3, "cutoff_hz"), // at Nyquist
        (30.0, 0.0, "dt"),
        (30.0, -1e-3, "dt"),
        (30.0, f64::NAN, "dt"),
    ];
    for (fc, dt, which) in bad {
        match LowPass::<f64>::try_new(LowPassSettings::new(fc, dt)) {
            Err(CoreError::InvalidParameter { name, .. }) => assert_eq!(name, which),
            other => panic!("fc {fc} dt {dt}: {other:?}"),
        }
    }
    let bad_zeta = SecondOrderSettings {
        zeta: 0.0,
        ..Default::default()
    };
    assert!(matches!(
        SecondOrderLowPass::<f64>::try_new(bad_zeta),
        Err(CoreError::InvalidParameter { name: "zeta", .. })
    ));
    assert!(
        SecondOrderLowPass::<f64>::try_new(SecondOrderSettings {
            dt: f64::NAN,
            ..Default::default()
        })
        .is_err()
    );
}

#[test]
fn non_finite_input_is_rejected_and_state_kept() {
    let mut lp = LowPass::<Vector3<f64>>::try_new(LowPassSettings::default()).unwrap();
    assert!(lp.output().is_none());
    lp.update(Vector3::new(1.0, 2.0, 3.0)).unwrap();
    let y = lp.update(Vector3::new(1.5, 2.0, 3.0)).unwrap();
    let err = lp.update(Vector3::new(0.0, f64::NAN, 0.0)).unwrap_err();
    assert_eq!(
        err,
        CoreError::NonFinite {
            what: "low-pass input",
            index: 1
        }
    );
    assert!(lp.update(Vector3::new(f64::INFINITY, 0.0, 0.0)).is_err());
    assert_eq!(lp.output(), Some(y));
    assert!(lp.reset_to(Vector3::new(f64::NAN, 0.0, 0.0)).is_err());
    assert_eq!(lp.output(), Some(y));
    let mut so = SecondOrderLowPass::<f64>::try_new(SecondOrderSettings::default()).unwrap();
    assert!(so.update(f64::NEG_INFINITY).is_err());
    assert!(so.output().is_none());
}

#[test]
fn reset_rules() {
    let mut lp = zoh(30.0, 1e-3);
    lp.update(0.0).unwrap();
    lp.update(1.0).unwrap();
    lp.reset();
    assert!(!lp.is_initialised());
    assert_eq!(
        lp.update(5.0).unwrap(),
        5.0,
        "first sample after reset passes through"
    );
    lp.reset_to(2.0).unwrap();
    let alpha = lp.settings().alpha();
    assert!((lp.update(3.0).unwrap() - (2.0 + alpha)).abs() < 1e-15);
}

#[test]
fn update_does_not_allocate() {
    let mut lp = LowPass::<SVector<f64, 6>>::try_new(LowPassSettings::default()).unwrap();
    let mut so =
        SecondOrderLowPass::<Vector3<f64>>::try_new(SecondOrderSettings::default()).unwrap();
    let info = allocation_counter::measure(|| {
        for k in 0..100 {
            let x = k as f64 * 1e-3;
            lp.update(SVector::<f64, 6>::repeat(x)).unwrap();
            so.update(Vector3::new(x, -x, 0.5)).unwrap();
        }
    });
    assert_eq!(info.count_total, 0);
}

proptest! {
    /// A vector filter is the scalar filter applied per component.
    #[test]
    fn vector_filter_is_componentwise(
        xs in prop::collection::vec(prop::array::uniform3(-1e3..1e3f64), 1..50),
        fc in 0.5..400.0f64,
        tustin in any::<bool>(),
    ) {
        let disc = if tustin { Discretisation::Tustin } else { Discretisation::ZeroOrderHold };
        let s = LowPassSettings::new(fc, 1e-3).with_discretisation(disc);
        let mut v = LowPass::<Vector3<f64>>::try_new(s).unwrap();
        let mut c: Vec<LowPass<f64>> = (0..3).map(|_| LowPass::try_new(s).unwrap()).collect();
        for x in &xs {
            let y = v.update(Vector3::from(*x)).unwrap();
            for i in 0..3 {
                let yi = c[i].update(x[i]).unwrap();
                prop_assert!((y[i] - yi).abs() <= 1e-12 * (1.0 + yi.abs()));
            }
        }
    }

    /// Linear and time-invariant: filtering `a x + b w` gives `a y(x) + b y(w)` (the
    /// first-sample initialisation rule is linear too), for both first-order discretisations.
    #[test]
    fn filter_is_linear(
        xw in prop::collection::vec((-1e3..1e3f64, -1e3..1e3f64), 1..60),
        a in -3.0..3.0f64,
        b in -3.0..3.0f64,
        tustin in any::<bool>(),
    ) {
        let disc = if tustin { Discretisation::Tustin } else { Discretisation::ZeroOrderHold };
        let s = LowPassSettings::new(30.0, 1e-3).with_discretisation(disc);
        let mut fx = LowPass::<f64>::try_new(s).unwrap();
        let mut fw = LowPass::<f64>::try_new(s).unwrap();
        let mut fs = LowPass::<f64>::try_new(s).unwrap();
        for &(x, w) in &xw {
            let (yx, yw) = (fx.update(x).unwrap(), fw.update(w).unwrap());
            let ys = fs.update(a * x + b * w).unwrap();
            prop_assert!((ys - (a * yx + b * yw)).abs() <= 1e-9 * (1.0 + ys.abs()));
        }
    }

    /// The output stays within the range of the inputs seen (both first-order discretisations
    /// are convex combinations with non-negative coefficients; Tustin needs `f_c dt < 1/4`).
    #[test]
    fn output_is_bounded_by_input_range(
        xs in prop::collection::vec(-1e6..1e6f64, 1..100),
        fc in 0.5..240.0f64,
        tustin in any::<bool>(),
    ) {
        let disc = if tustin { Discretisation::Tustin } else { Discretisation::ZeroOrderHold };
        let mut lp = LowPass::<f64>::try_new(LowPassSettings::new(fc, 1e-3).with_discretisation(disc)).unwrap();
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for &x in &xs {
            lo = lo.min(x);
            hi = hi.max(x);
            let y = lp.update(x).unwrap();
            prop_assert!(y.is_finite());
            prop_assert!(y >= lo - 1e-9 * hi.abs().max(1.0) && y <= hi + 1e-9 * hi.abs().max(1.0));
        }
    }
}

#[test]
fn second_order_step_follows_the_continuous_response() {
    // Tustin (trapezoidal) sampling centres the discrete step half a sample early: compare
    // with the continuous underdamped step response at t = (k + 1/2) dt.
    let s = SecondOrderSettings::default(); // 30 Hz, zeta 0.9, 1 kHz
    let (b, a) = s.coefficients();
    assert!(
        (b.iter().sum::<f64>() / (1.0 + a[0] + a[1]) - 1.0).abs() < 1e-12,
        "DC gain"
    );
    let mut f = SecondOrderLowPass::<f64>::try_new(s).unwrap();
    f.update(0.0).unwrap();
    let w = 2.0 * PI * s.cutoff_hz;
    let z = s.zeta;
    let wd = w * (1.0 - z * z).sqrt();
    let mut max_err: f64 = 0.0;
    for k in 0..300 {
        let y = f.update(1.0).unwrap();
        let t = (k as f64 + 0.5) * s.dt;
        let yc =
            1.0 - (-z * w * t).exp() * ((wd * t).cos() + z / (1.0 - z * z).sqrt() * (wd * t).sin());
        max_err = max_err.max((y - yc).abs());
    }
    assert!(max_err < 5e-3, "max error {max_err}");
}
