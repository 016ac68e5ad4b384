//! Slip detector: threshold crossing of a velocity ramp at the tick predicted from the
//! filter's lag, slippage rate, debounce and reset rules.

use climb_core::filter::{Discretisation, LowPassSettings, SecondOrderSettings};
use contact_estimator::{
    ContactMode, EstimatorError, SlipDetector, SlipEndReason, SlipEvent, SlipSettings,
    SpeedMeasure, VelocityFilter, slippage_rate,
};
use nalgebra::Vector3;
use proptest::prelude::*;

const STANCE: ContactMode = ContactMode::STANCE;

/// First tick `k` at which the filtered ramp `v_k = a k dt` exceeds `thr`, from the
/// closed-form zero-order-hold response `y_k = a dt (k - c (1 - (1 - alpha)^k))`.
fn analytic_crossing(a: f64, dt: f64, thr: f64, s: &LowPassSettings) -> usize {
    let alpha = s.alpha();
    let c = (1.0 - alpha) / alpha;
    (0..100_000)
        .find(|&k| a * dt * (k as f64 - c * (1.0 - (1.0 - alpha).powi(k as i32))) > thr)
        .unwrap()
}

fn run_ramp(det: &mut SlipDetector, a: f64, dir: Vector3<f64>, n: usize) -> Option<usize> {
    let dt = det.settings().filter.dt();
    let mut onset = None;
    for k in 0..n {
        let out = det.update(&(dir * (a * k as f64 * dt)), STANCE).unwrap();
        if out.event == SlipEvent::Onset {
            assert!(onset.is_none());
            onset = Some(k);
        }
    }
    onset
}

#[test]
fn ramp_crosses_threshold_at_the_tick_predicted_by_the_lag() {
    let settings = SlipSettings::default();
    let lp = LowPassSettings::new(30.0, 1e-3);
    assert_eq!(settings.filter, VelocityFilter::FirstOrder(lp));
    for &a in &[0.05, 0.2, 1.0, 3.0] {
        let mut det = SlipDetector::try_new(settings).unwrap();
        let k = run_ramp(&mut det, a, Vector3::x(), 2000).unwrap();
        let expected = analytic_crossing(a, 1e-3, settings.speed_threshold, &lp);
        assert_eq!(k, expected, "ramp {a} m/s^2");
        // The unfiltered ramp crosses at thr / (a dt); the filter delays it by about its lag
        // L = dt (1 - alpha) / alpha (exactly, asymptotically, for slow ramps).
        let unfiltered = settings.speed_threshold / (a * 1e-3);
        let lag_ticks = lp.ramp_lag() / 1e-3;
        if unfiltered > 5.0 * lag_ticks {
            assert!(
                (k as f64 - (unfiltered + lag_ticks)).abs() <= 1.0,
                "ramp {a}: {k} vs {unfiltered} + {lag_ticks}"
            );
        } else {
            assert!(k as f64 >= unfiltered && k as f64 <= unfiltered + lag_ticks + 1.0);
        }
    }
    // Direction in the tangent plane does not matter; onset_ticks = 3 delays onset by 2 ticks.
    let dir = Vector3::new(0.6, -0.8, 0.0);
    let mut det = SlipDetector::try_new(settings).unwrap();
    let k1 = run_ramp(&mut det, 0.2, dir, 2000).unwrap();
    assert_eq!(k1, analytic_crossing(0.2, 1e-3, 0.005, &lp));
    let mut det3 = SlipDetector::try_new(SlipSettings {
        onset_ticks: 3,
        ..settings
    })
    .unwrap();
    assert_eq!(run_ramp(&mut det3, 0.2, dir, 2000).unwrap(), k1 + 2);
}

#[test]
fn tustin_filter_option_crosses_later_by_its_lag() {
    let base = SlipSettings::default();
    let tustin = LowPassSettings::new(30.0, 1e-3).with_discretisation(Discretisation::Tustin);
    let t = SlipSettings {
        filter: VelocityFilter::FirstOrder(tustin),
        ..base
    };
    let a = 0.05; // slow ramp: crossing ~ thr/(a dt) + L/dt
    let k_zoh = run_ramp(
        &mut SlipDetector::try_new(base).unwrap(),
        a,
        Vector3::x(),
        2000,
    )
    .unwrap();
    let k_t = run_ramp(
        &mut SlipDetector::try_new(t).unwrap(),
        a,
        Vector3::x(),
        2000,
    )
    .unwrap();
    let predicted = 0.005 / (a * 1e-3) + tustin.ramp_lag() / 1e-3;
    assert!(
        (k_t as f64 - predicted).abs() <= 1.0,
        "{k_t} vs {predicted}"
    );
    assert!(k_t >= k_zoh);
}

#[test]
fn second_order_option_crosses_after_its_ramp_lag() {
    // H(s) = w^2 / (s^2 + 2 zeta w s + w^2) lags a ramp by 2 zeta / w in steady state
    // (Tustin preserves this lag up to O(dt^2)).
    let so = SecondOrderSettings::default();
    let s = SlipSettings {
        filter: VelocityFilter::SecondOrder(so),
        ..SlipSettings::default()
    };
    let a = 0.05;
    let k = run_ramp(
        &mut SlipDetector::try_new(s).unwrap(),
        a,
        Vector3::x(),
        3000,
    )
    .unwrap();
    let w = 2.0 * std::f64::consts::PI * so.cutoff_hz;
    let predicted = 0.005 / (a * 1e-3) + 2.0 * so.zeta / w / 1e-3;
    assert!((k as f64 - predicted).abs() <= 1.0, "{k} vs {predicted}");
}

#[test]
fn slippage_rate_is_continuous_and_at_least_one() {
    let thr = 0.005;
    assert_eq!(slippage_rate(0.0, thr), 1.0);
    assert_eq!(slippage_rate(thr, thr), 1.0);
    assert_eq!(slippage_rate(0.02, thr), 4.0);
    assert_eq!(slippage_rate(f64::NAN, thr), 1.0);
    // Continuity at the threshold.
    assert!((slippage_rate(thr * (1.0 + 1e-12), thr) - 1.0).abs() < 1e-11);
    let mut det = SlipDetector::try_new(SlipSettings::default()).unwrap();
    let mut prev: Option<f64> = None;
    for k in 0..300 {
        let out = det
            .update(&Vector3::new(0.1 * k as f64 * 1e-3, 0.0, 0.0), STANCE)
            .unwrap();
        assert!(out.alpha_s >= 1.0);
        assert!((out.alpha_s - slippage_rate(out.speed, 0.005)).abs() < 1e-15);
        if let Some(p) = prev {
            assert!((out.alpha_s - p).abs() < 0.1, "jump at {k}");
        }
        prev = Some(out.alpha_s);
    }
}

#[test]
fn slippage_rate_does_not_wait_for_the_debounce() {
    // alpha_s follows the filtered speed at once; only the slip flag is debounced.
    let mut det = SlipDetector::try_new(SlipSettings {
        onset_ticks: 5,
        ..SlipSettings::default()
    })
    .unwrap();
    for k in 0..6 {
        let out = det.update(&Vector3::new(0.02, 0.0, 0.0), STANCE).unwrap();
        assert!((out.alpha_s - 4.0).abs() < 1e-12, "k {k}");
        assert_eq!(out.slipping, k >= 4, "k {k}");
    }
}

#[test]
fn slip_stops_after_release_ticks() {
    let settings = SlipSettings {
        release_ticks: 5,
        ..SlipSettings::default()
    };
    let mut det = SlipDetector::try_new(settings).unwrap();
    let fast = Vector3::new(0.05, 0.0, 0.0);
    for _ in 0..50 {
        det.update(&fast, STANCE).unwrap();
    }
    assert!(det.is_slipping());
    // Stop: the filtered speed decays below 5 mm/s after ln(10)/(2 pi 30 dt) ~ 12.2 ticks,
    // then 5 more ticks of release.
    let mut end = None;
    for k in 0..100 {
        let out = det.update(&Vector3::zeros(), STANCE).unwrap();
        if let SlipEvent::Ended(r) = out.event {
            assert_eq!(r, SlipEndReason::Stopped);
            end = Some(k);
        }
    }
    let alpha = LowPassSettings::new(30.0, 1e-3).alpha();
    // y_k = 0.05 (1 - alpha)^(k+1) <= 0.005 first at k0; slip ends at k0 + release_ticks - 1.
    let k0 = (0..)
        .find(|&k| 0.05 * (1.0 - alpha).powi(k + 1) <= 0.005)
        .unwrap() as usize;
    assert_eq!(end, Some(k0 + 4));
    // A spike above the threshold during release restarts the release count.
    let mut det = SlipDetector::try_new(settings).unwrap();
    for _ in 0..50 {
        det.update(&fast, STANCE).unwrap();
    }
    let mut ended = false;
    for k in 0..200 {
        let v = if k % 4 == 3 {
            Vector3::new(1.0, 0.0, 0.0)
        } else {
            Vector3::zeros()
        };
        ended |= matches!(det.update(&v, STANCE).unwrap().event, SlipEvent::Ended(_));
    }
    assert!(
        !ended,
        "intermittent spikes keep the slip alive with release_ticks = 5"
    );
}

#[test]
fn lift_off_resets_everything() {
    let mut det = SlipDetector::try_new(SlipSettings::default()).unwrap();
    for _ in 0..20 {
        det.update(&Vector3::new(0.05, 0.0, 0.0), STANCE).unwrap();
    }
    assert!(det.is_slipping());
    let out = det
        .update(&Vector3::new(0.3, 0.0, 0.1), ContactMode::Swing)
        .unwrap();
    assert_eq!(out.event, SlipEvent::Ended(SlipEndReason::LiftOff));
    assert!(!out.slipping && out.alpha_s == 1.0 && out.speed == 0.0);
    // During swing: never slipping, whatever the velocity.
    for _ in 0..10 {
        let out = det
            .update(&Vector3::new(1.0, 0.0, 0.0), ContactMode::Swing)
            .unwrap();
        assert!(!out.slipping && out.event == SlipEvent::None);
    }
    // Touchdown: the filter restarts from the first stance sample (no swing transient).
    let out = det.update(&Vector3::new(0.001, 0.0, 0.0), STANCE).unwrap();
    assert!((out.speed - 0.001).abs() < 1e-15 && !out.slipping);
    // Blanking after touchdown.
    let mut det = SlipDetector::try_new(SlipSettings {
        touchdown_blank_ticks: 3,
        ..SlipSettings::default()
    })
    .unwrap();
    let fast = Vector3::new(0.05, 0.0, 0.0);
    let onsets: Vec<bool> = (0..6)
        .map(|_| det.update(&fast, STANCE).unwrap().slipping)
        .collect();
    assert_eq!(onsets, vec![false, false, false, true, true, true]);
}

#[test]
fn magnet_switch_ends_slip_and_requires_fresh_onset() {
    let mut det = SlipDetector::try_new(SlipSettings::default()).unwrap();
    let fast = Vector3::new(0.05, 0.0, 0.0);
    for _ in 0..20 {
        det.update(&fast, STANCE).unwrap();
    }
    let off = ContactMode::Stance { magnet_on: false };
    let out = det.update(&fast, off).unwrap();
    assert_eq!(out.event, SlipEvent::Ended(SlipEndReason::MagnetSwitched));
    assert!(!out.slipping);
    // The filter kept running: the speed is still the filtered 5 cm/s, not reset.
    assert!((out.speed - 0.05).abs() < 1e-9);
    let out = det.update(&fast, off).unwrap();
    assert_eq!(out.event, SlipEvent::Onset);
    // Switching while not slipping produces no event.
    let mut det = SlipDetector::try_new(SlipSettings::default()).unwrap();
    det.update(&Vector3::zeros(), STANCE).unwrap();
    assert_eq!(
        det.update(&Vector3::zeros(), off).unwrap().event,
        SlipEvent::None
    );
}

#[test]
fn normal_velocity_condition_and_tangential_measure() {
    // Foot moving along the normal only (e.g. lifting): the full norm says slip, the
    // authors' normal-velocity condition and the tangential measure do not.
    let v = Vector3::new(0.0, 0.0, 0.02);
    let full = SlipSettings::default();
    let authors = SlipSettings {
        max_normal_speed: Some(0.001),
        ..full
    };
    let tangential = SlipSettings {
        speed_measure: SpeedMeasure::Tangential,
        ..full
    };
    let mut d = [full, authors, tangential].map(|s| SlipDetector::try_new(s).unwrap());
    for _ in 0..20 {
        for det in &mut d {
            det.update(&v, STANCE).unwrap();
        }
    }
    assert_eq!(d.each_ref().map(|x| x.is_slipping()), [true, false, false]);
    // Pure tangential slip: all three detect it.
    let mut d = [full, authors, tangential].map(|s| SlipDetector::try_new(s).unwrap());
    for _ in 0..20 {
        for det in &mut d {
            det.update(&Vector3::new(0.01, 0.01, 0.0), STANCE).unwrap();
        }
    }
    assert_eq!(d.each_ref().map(|x| x.is_slipping()), [true, true, true]);
}

#[test]
fn bad_input_and_settings() {
    let mut det = SlipDetector::try_new(SlipSettings::default()).unwrap();
    det.update(&Vector3::new(0.05, 0.0, 0.0), STANCE).unwrap();
    let before = det.clone();
    assert!(matches!(
        det.update(&Vector3::new(0.0, f64::NAN, 0.0), STANCE),
        Err(EstimatorError::NonFinite {
            what: "v_C",
            index: 1,
            ..
        })
    ));
    assert_eq!(det, before);
    let bad = [
        SlipSettings {
            speed_threshold: 0.0,
            ..Default::default()
        },
        SlipSettings {
            speed_threshold: f64::NAN,
            ..Default::default()
        },
        SlipSettings {
            max_normal_speed: Some(-1.0),
            ..Default::default()
        },
        SlipSettings {
            onset_ticks: 0,
            ..Default::default()
        },
        SlipSettings {
            release_ticks: 0,
            ..Default::default()
        },
    ];
    for s in bad {
        assert!(
            matches!(
                SlipDetector::try_new(s),
                Err(EstimatorError::InvalidSetting { .. })
            ),
            "{s:?}"
        );
    }
    let s = SlipSettings {
        filter: VelocityFilter::FirstOrder(LowPassSettings::new(-3.0, 1e-3)),
        ..Default::default()
    };
    assert!(matches!(
        SlipDetector::try_new(s),
        Err(EstimatorError::Core(_))
    ));
    let s = SlipSettings {
        filter: VelocityFilter::SecondOrder(SecondOrderSettings {
            zeta: -1.0,
            ..Default::default()
        }),
        ..Default::default()
    };
    assert!(matches!(
        SlipDetector::try_new(s),
        Err(EstimatorError::Core(_))
    ));
}

proptest! {
    /// On arbitrary finite velocities and mode sequences: never NaN, alpha_s >= 1, events
    /// consistent with the slipping flag.
    #[test]
    fn consistent_on_arbitrary_input(
        steps in prop::collection::vec((prop::array::uniform3(-10.0..10.0f64), 0u8..3), 1..200),
        onset in 1u32..4,
        release in 1u32..4,
    ) {
        let mut det = SlipDetector::try_new(SlipSettings { onset_ticks: onset, release_ticks: release, ..Default::default() }).unwrap();
        let mut slipping = false;
        for (v, m) in steps {
            let mode = match m { 0 => ContactMode::Swing, 1 => STANCE, _ => ContactMode::Stance { magnet_on: false } };
            let out = det.update(&Vector3::from(v), mode).unwrap();
            prop_assert!(out.speed.is_finite() && out.alpha_s >= 1.0);
            match out.event {
                SlipEvent::Onset => prop_assert!(!slipping && out.slipping),
                SlipEvent::Ended(_) => prop_assert!(slipping && !out.slipping),
                SlipEvent::None => prop_assert_eq!(slipping, out.slipping),
            }
            if mode == ContactMode::Swing { prop_assert!(!out.slipping); }
            slipping = out.slipping;
        }
    }
}
