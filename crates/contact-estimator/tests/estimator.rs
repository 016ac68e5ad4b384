//! The multi-foot pipeline: names, episode rules (onset, fill, update, acceptance, stop,
//! lift-off, magnet off), bad input, settings validation, any number of feet.

use contact_estimator::{
    AcceptanceSettings, ContactEstimator, ContactMode, ContactParameters, Decision,
    EstimationStatus, EstimatorError, EstimatorSettings, FootInput, KalmanStatus, SlipEndReason,
    SlipEvent,
};
use nalgebra::Vector3;

const TRUTH: ContactParameters = ContactParameters { mu: 0.3, f_m: 20.0 };

/// A foot sliding along x at `speed` with forces on the friction limit of `TRUTH`.
fn sliding(k: usize, speed: f64) -> FootInput {
    let f_z = 10.0 + 10.0 * (2.0 * std::f64::consts::PI * 10.0 * k as f64 * 1e-3).sin();
    let f_t = TRUTH.friction_limit(f_z);
    FootInput {
        v_C: Vector3::new(speed, 0.0, 0.0),
        f_C: Vector3::new(0.6 * f_t, -0.8 * f_t, f_z),
        mode: ContactMode::STANCE,
    }
}

fn still() -> FootInput {
    FootInput {
        v_C: Vector3::zeros(),
        f_C: Vector3::new(1.0, 0.0, 30.0),
        mode: ContactMode::STANCE,
    }
}

#[test]
fn feet_by_name_any_number() {
    let names = ["AL", "AR", "BL", "BR"];
    let est = ContactEstimator::try_new(EstimatorSettings::default(), &names).unwrap();
    assert_eq!(est.num_feet(), 4);
    for (i, n) in names.iter().enumerate() {
        assert_eq!(est.foot_id(n).unwrap(), i);
        assert_eq!(est.foot(i).unwrap().name(), *n);
    }
    assert!(matches!(est.foot_id("CL"), Err(EstimatorError::UnknownFoot { name }) if name == "CL"));
    assert!(matches!(
        est.foot(4),
        Err(EstimatorError::InvalidFootId { index: 4, count: 4 })
    ));
    for n in [
        vec!["a"],
        vec!["a", "b", "c"],
        (0..6)
            .map(|i| ["l0", "l1", "l2", "l3", "l4", "l5"][i])
            .collect(),
    ] {
        assert_eq!(
            ContactEstimator::try_new(EstimatorSettings::default(), &n)
                .unwrap()
                .num_feet(),
            n.len()
        );
    }
    let none: [&str; 0] = [];
    assert_eq!(
        ContactEstimator::try_new(EstimatorSettings::default(), &none)
            .unwrap()
            .num_feet(),
        0
    );
    assert!(matches!(
        ContactEstimator::try_new(EstimatorSettings::default(), &["AL", "AL"]),
        Err(EstimatorError::InvalidFootName {
            reason: "duplicate name",
            ..
        })
    ));
    assert!(matches!(
        ContactEstimator::try_new(EstimatorSettings::default(), &[""]),
        Err(EstimatorError::InvalidFootName { .. })
    ));
}

#[test]
fn slip_episode_estimates_accepts_and_requests_replan() {
    let mut est =
        ContactEstimator::try_new(EstimatorSettings::default(), &["AL", "AR", "BL", "BR"]).unwrap();
    let ar = est.foot_id("AR").unwrap();
    let others: Vec<usize> = ["AL", "BL", "BR"]
        .iter()
        .map(|n| est.foot_id(n).unwrap())
        .collect();
    let mut accepted = Vec::new();
    for k in 0..300 {
        let out = est.update(ar, &sliding(k, 0.02)).unwrap();
        assert!(out.slip.slipping);
        assert_eq!(
            out.slip.event,
            if k == 0 {
                SlipEvent::Onset
            } else {
                SlipEvent::None
            }
        );
        assert!((out.slip.alpha_s - 4.0).abs() < 1e-9);
        if k < 14 {
            assert_eq!(out.estimation, EstimationStatus::Filling { samples: k + 1 });
            assert!(out.least_squares.is_none() && out.decision.is_none());
        } else {
            assert!(matches!(
                out.estimation,
                EstimationStatus::Kalman(KalmanStatus::Updated { .. })
            ));
            // Noise-free data: least squares over the window is exact.
            let ls = out.least_squares.clone().unwrap().unwrap();
            assert!(
                (ls.parameters.mu - TRUTH.mu).abs() < 1e-9
                    && (ls.parameters.f_m - TRUTH.f_m).abs() < 1e-6
            );
            if let Some(Decision::Accepted { parameters, replan }) = out.decision {
                accepted.push((k, parameters, replan));
                assert_eq!(out.assumed, parameters);
            }
        }
        for &f in &others {
            let o = est.update(f, &still()).unwrap();
            assert!(
                !o.slip.slipping && o.estimation == EstimationStatus::Idle && o.slip.alpha_s == 1.0
            );
        }
    }
    // The first acceptance comes once 10 consecutive updates changed mu by < 0.01, is close to
    // the truth and requests a re-plan (|dmu| > 0.1 and |df_m| > 10 N from the prior 0.5/50).
    let (k0, p0, replan0) = accepted[0];
    assert!(k0 >= 14 + 10, "accepted at {k0}");
    assert!(replan0);
    assert!(
        (p0.mu - TRUTH.mu).abs() < 0.02 && (p0.f_m - TRUTH.f_m).abs() < 3.0,
        "{p0:?}"
    );
    assert!(
        accepted[1..].iter().all(|a| !a.2),
        "later small corrections do not re-plan"
    );
    let foot = est.foot(ar).unwrap();
    assert!((foot.assumed().mu - TRUTH.mu).abs() < 0.01);
    let e = foot.kalman().parameters(&est.settings().bounds);
    assert!(
        (e.mu - TRUTH.mu).abs() < 1e-3 && (e.f_m - TRUTH.f_m).abs() < 0.1,
        "{e:?}"
    );

    // Slip stops: window cleared, estimation idle, estimate kept.
    let mut ended = false;
    for _ in 0..40 {
        let out = est.update(ar, &still()).unwrap();
        if out.slip.event == SlipEvent::Ended(SlipEndReason::Stopped) {
            ended = true;
            assert!(est.foot(ar).unwrap().window().is_empty());
        }
        if !out.slip.slipping {
            assert_eq!(out.estimation, EstimationStatus::Idle);
        }
    }
    assert!(ended);
    // A new onset re-initialises the Kalman estimator at the assumed (accepted) parameters.
    let assumed = est.foot(ar).unwrap().assumed();
    let out = est.update(ar, &sliding(0, 0.05)).unwrap();
    assert_eq!(out.slip.event, SlipEvent::Onset);
    assert!(
        (out.estimate.mu - assumed.mu).abs() < 1e-12
            && (out.estimate.f_m - assumed.f_m).abs() < 1e-9
    );
    assert_eq!(est.foot(ar).unwrap().kalman().updates(), 0);
}

#[test]
fn magnet_off_and_lift_off_rules() {
    let mut est = ContactEstimator::try_new(EstimatorSettings::default(), &["f"]).unwrap();
    let f = est.foot_id("f").unwrap();
    for k in 0..20 {
        est.update(f, &sliding(k, 0.02)).unwrap();
    }
    assert_eq!(est.foot(f).unwrap().window().len(), 15);
    // Magnet switched off while slipping: the slip ends, the window is cleared...
    let off = |k| FootInput {
        mode: ContactMode::Stance { magnet_on: false },
        ..sliding(k, 0.02)
    };
    let out = est.update(f, &off(20)).unwrap();
    assert_eq!(
        out.slip.event,
        SlipEvent::Ended(SlipEndReason::MagnetSwitched)
    );
    assert!(est.foot(f).unwrap().window().is_empty());
    // ...and a slip with the magnet off is detected but not estimated.
    for k in 21..60 {
        let out = est.update(f, &off(k)).unwrap();
        assert!(out.slip.slipping);
        assert_eq!(out.estimation, EstimationStatus::MagnetOff);
        assert!(est.foot(f).unwrap().window().is_empty());
    }
    // Lift-off: slip ends, alpha_s = 1, nothing estimated in swing.
    let swing = FootInput {
        mode: ContactMode::Swing,
        ..sliding(0, 0.3)
    };
    let out = est.update(f, &swing).unwrap();
    assert_eq!(out.slip.event, SlipEvent::Ended(SlipEndReason::LiftOff));
    for _ in 0..10 {
        let out = est.update(f, &swing).unwrap();
        assert!(
            !out.slip.slipping
                && out.slip.alpha_s == 1.0
                && out.estimation == EstimationStatus::Idle
        );
    }
}

#[test]
fn constant_normal_force_episode_is_flagged_and_physical() {
    let mut est = ContactEstimator::try_new(EstimatorSettings::default(), &["f"]).unwrap();
    let f = est.foot_id("f").unwrap();
    let prior = est.settings().prior;
    for k in 0..500 {
        let f_z = 12.0;
        let f_t = TRUTH.friction_limit(f_z) + 0.1 * ((k * 7919) % 13) as f64 / 13.0;
        let input = FootInput {
            v_C: Vector3::new(0.02, 0.0, 0.0),
            f_C: Vector3::new(f_t, 0.0, f_z),
            mode: ContactMode::STANCE,
        };
        let out = est.update(f, &input).unwrap();
        if k >= 14 {
            assert!(matches!(
                out.estimation,
                EstimationStatus::Kalman(KalmanStatus::Unobservable { .. })
            ));
            assert!(matches!(
                out.least_squares,
                Some(Err(EstimatorError::ConstantNormalForce { .. }))
            ));
            assert_eq!(out.decision, None);
        }
        assert_eq!(out.estimate, prior);
        assert_eq!(out.assumed, prior);
    }
}

#[test]
fn bad_input_changes_nothing_and_names_the_foot() {
    let mut est = ContactEstimator::try_new(EstimatorSettings::default(), &["AL", "BR"]).unwrap();
    let br = est.foot_id("BR").unwrap();
    for k in 0..20 {
        est.update(br, &sliding(k, 0.02)).unwrap();
    }
    let before = est.clone();
    let mut bad = sliding(20, 0.02);
    bad.f_C.y = f64::NAN;
    assert_eq!(
        est.update(br, &bad),
        Err(EstimatorError::NonFinite {
            foot: "BR".into(),
            what: "f_C",
            index: 1
        })
    );
    let mut bad = sliding(20, 0.02);
    bad.v_C.z = f64::INFINITY;
    assert!(matches!(
        est.update(br, &bad),
        Err(EstimatorError::NonFinite {
            what: "v_C",
            index: 2,
            ..
        })
    ));
    let mut bad = sliding(20, 0.02);
    bad.f_C.z = -2e5;
    assert!(matches!(
        est.update(br, &bad),
        Err(EstimatorError::OutOfRange { what: "f_C", .. })
    ));
    assert!(matches!(
        est.update(9, &still()),
        Err(EstimatorError::InvalidFootId { index: 9, count: 2 })
    ));
    assert_eq!(est, before);
    assert!(matches!(
        est.set_assumed(br, ContactParameters { mu: -0.1, f_m: 3.0 }),
        Err(EstimatorError::InvalidSetting { name: "mu", .. })
    ));
    est.set_assumed(br, ContactParameters { mu: 0.4, f_m: 3.0 })
        .unwrap();
    assert_eq!(
        est.foot(br).unwrap().assumed(),
        ContactParameters { mu: 0.4, f_m: 3.0 }
    );
}

#[test]
fn settings_validation() {
    let d = EstimatorSettings::default();
    let bad = [
        (EstimatorSettings { window_len: 1, ..d }, "window_len"),
        (
            EstimatorSettings {
                min_samples: Some(16),
                ..d
            },
            "min_samples",
        ),
        (
            EstimatorSettings {
                min_samples: Some(1),
                ..d
            },
            "min_samples",
        ),
        (
            EstimatorSettings {
                min_f_z_std: -1.0,
                ..d
            },
            "min_f_z_std",
        ),
        (
            EstimatorSettings {
                max_abs_force: f64::NAN,
                ..d
            },
            "max_abs_force",
        ),
        (
            EstimatorSettings {
                prior: ContactParameters { mu: 5.0, f_m: 1.0 },
                ..d
            },
            "prior",
        ),
        (
            EstimatorSettings {
                prior: ContactParameters { mu: 0.5, f_m: -1.0 },
                ..d
            },
            "f_m",
        ),
        (
            EstimatorSettings {
                acceptance: Some(AcceptanceSettings {
                    consistency_updates: 0,
                    ..Default::default()
                }),
                ..d
            },
            "acceptance.consistency_updates",
        ),
        (
            EstimatorSettings {
                acceptance: Some(AcceptanceSettings {
                    mu_accept_max: 0.05,
                    ..Default::default()
                }),
                ..d
            },
            "acceptance.mu_accept_max",
        ),
    ];
    for (s, which) in bad {
        match ContactEstimator::try_new(s, &["a"]) {
            Err(EstimatorError::InvalidSetting { name, .. }) => assert_eq!(name, which),
            other => panic!("{which}: {other:?}"),
        }
    }
}

#[test]
fn authors_preset_converges_but_its_gate_accepts_early() {
    let s = EstimatorSettings::authors_implementation();
    assert_eq!(s.window_len, 10);
    assert_eq!(s.kalman.p0, s.kalman.q);
    let mut est = ContactEstimator::try_new(s, &["AR"]).unwrap();
    let f = 0;
    let mut accepts = Vec::new();
    for k in 0..2000 {
        let out = est.update(f, &sliding(k, 0.02)).unwrap();
        assert!(out.slip.slipping, "k {k}");
        if let Some(Decision::Accepted { parameters, replan }) = out.decision {
            accepts.push((k, parameters, replan));
        }
    }
    let e = est.foot(f).unwrap().kalman().parameters(&s.bounds);
    assert!(
        (e.mu - TRUTH.mu).abs() < 0.01 && (e.f_m - TRUTH.f_m).abs() < 1.0,
        "{e:?}"
    );
    // With P0 = Q the estimate moves slowly, so the consistency rule (10 updates with
    // |dmu| < 0.01) is met long before convergence: the first accepted value is still far
    // from the truth and the gate then writes a sequence of intermediate values.
    let (k0, p0, _) = accepts[0];
    assert!(k0 < 30, "first acceptance at {k0}");
    assert!((p0.mu - TRUTH.mu).abs() > 0.05, "{p0:?}");
    assert!(accepts.len() > 3);
    // The authors' detector ignores motion along the normal.
    let mut est = ContactEstimator::try_new(s, &["AR"]).unwrap();
    for k in 0..50 {
        let input = FootInput {
            v_C: Vector3::new(0.0, 0.0, 0.05),
            ..sliding(k, 0.0)
        };
        assert!(!est.update(f, &input).unwrap().slip.slipping);
    }
}

#[test]
fn early_updates_and_ungated_option() {
    let s = EstimatorSettings {
        min_samples: Some(3),
        acceptance: None,
        ..Default::default()
    };
    let mut est = ContactEstimator::try_new(s, &["f"]).unwrap();
    let f = 0;
    for k in 0..100 {
        let out = est.update(f, &sliding(k, 0.02)).unwrap();
        if k >= 2 {
            assert!(matches!(out.estimation, EstimationStatus::Kalman(_)));
        }
        assert_eq!(out.decision, None);
        assert_eq!(out.assumed, s.prior, "without a policy nothing is accepted");
    }
    let e = est.foot(f).unwrap().kalman().parameters(&s.bounds);
    assert!((e.mu - TRUTH.mu).abs() < 0.01, "{e:?}");
}

mod arbitrary_input {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(128))]

        /// Any finite input sequence: every output is finite and physical, or the input is
        /// rejected with an error; nothing ever NaN.
        #[test]
        fn pipeline_never_nan(
            steps in prop::collection::vec(
                (prop::array::uniform3(-1.0..1.0f64), prop::array::uniform3(-2e5..2e5f64), 0u8..4),
                1..300,
            ),
            min_samples in 2usize..16,
        ) {
            let s = EstimatorSettings { min_samples: Some(min_samples), ..Default::default() };
            let mut est = ContactEstimator::try_new(s, &["a", "b"]).unwrap();
            let b = s.bounds;
            for (i, (v, f, m)) in steps.into_iter().enumerate() {
                let mode = match m {
                    0 => ContactMode::Swing,
                    3 => ContactMode::Stance { magnet_on: false },
                    _ => ContactMode::STANCE,
                };
                // Scale the velocity so that slips are frequent.
                let input = FootInput { v_C: Vector3::from(v) * 0.05, f_C: Vector3::from(f), mode };
                match est.update(i % 2, &input) {
                    Ok(out) => {
                        prop_assert!(out.slip.speed.is_finite() && out.slip.alpha_s >= 1.0);
                        for p in [out.estimate, out.assumed] {
                            prop_assert!(p.mu >= b.mu_min && p.mu <= b.mu_max, "{p:?}");
                            prop_assert!(p.f_m >= 0.0 && p.f_m <= b.f_m_max, "{p:?}");
                        }
                        if let Some(Ok(ls)) = out.least_squares {
                            prop_assert!(ls.theta.0.iter().all(|x| x.is_finite()));
                        }
                        let c = est.foot(i % 2).unwrap().kalman().covariance();
                        prop_assert!(c.iter().all(|x| x.is_finite()) && c[(0, 0)] > 0.0 && c[(1, 1)] > 0.0);
                    }
                    Err(e) => prop_assert!(matches!(e, EstimatorError::OutOfRange { .. }), "{e:?}"),
                }
            }
        }
    }
}

#[test]
fn pipeline_matches_the_bare_estimator() {
    // A foot slipping from its first stance tick: the pipeline's Kalman estimate equals a bare
    // KalmanEstimator fed the same window, tick for tick.
    use contact_estimator::{ForceSample, ForceWindow, KalmanEstimator};
    let s = EstimatorSettings {
        acceptance: None,
        ..Default::default()
    };
    let mut est = ContactEstimator::try_new(s, &["f"]).unwrap();
    let mut kf = KalmanEstimator::try_new(s.kalman, s.prior).unwrap();
    let mut w = ForceWindow::try_new(s.window_len).unwrap();
    for k in 0..300 {
        let mut input = sliding(k, 0.03);
        input.f_C.x += 0.2 * ((k * 37 % 11) as f64 - 5.0) / 5.0; // some noise
        let out = est.update(0, &input).unwrap();
        w.push(ForceSample::from_force(&input.f_C)).unwrap();
        if w.is_full() {
            let _ = kf.update(&w.stats(), s.min_f_z_std, &s.bounds);
        }
        assert_eq!(out.estimate, kf.parameters(&s.bounds), "k {k}");
    }
}
