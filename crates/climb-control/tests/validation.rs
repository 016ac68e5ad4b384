//! Bad settings and bad readings are typed errors naming the item; nothing panics.

mod common;

use climb_control::{
    BodySettings, ClimbController, ClimbSettings, Commands, ControlError, MotionScript,
    SensorReadings, SpinGate, TipGate,
};
use contact_estimator::ContactParameters;
use wbc_qp::{EarlyTouchdown, WbcSettings};

fn build(settings: ClimbSettings) -> Result<ClimbController, ControlError> {
    let (model, spec) = common::model();
    ClimbController::new(model, spec, settings)
}

fn err_text(settings: ClimbSettings) -> String {
    build(settings).expect_err("must be rejected").to_string()
}

#[test]
fn script_errors_name_the_key() {
    let mut s = ClimbSettings::default();
    s.script.sequence = vec!["AR".into(), "XX".into()];
    let e = err_text(s);
    assert!(e.contains("XX") && e.contains("script.sequence[1]"), "{e}");

    let mut s = ClimbSettings::default();
    s.script.durations[2] = -0.25;
    assert!(err_text(s).contains("script.durations[2]"));

    let mut s = ClimbSettings::default();
    s.script.swing_height = f64::NAN;
    assert!(err_text(s).contains("script.swing_height"));

    let mut s = ClimbSettings::default();
    s.script.step_base[0] = f64::INFINITY;
    assert!(err_text(s).contains("script.step_base[0]"));

    let s = ClimbSettings {
        script: MotionScript {
            sequence: vec![],
            ..MotionScript::slope()
        },
        ..ClimbSettings::default()
    };
    assert!(err_text(s).contains("script.sequence"));
}

#[test]
fn assumed_parameter_errors_name_the_foot() {
    let mut s = ClimbSettings::default();
    s.assumed_feet
        .insert("ZZ".into(), ContactParameters { mu: 0.5, f_m: 50.0 });
    assert!(err_text(s).contains("ZZ"));

    let mut s = ClimbSettings::default();
    s.assumed_feet.insert(
        "AR".into(),
        ContactParameters {
            mu: -0.1,
            f_m: 50.0,
        },
    );
    assert!(err_text(s).contains("assumed_feet.AR.mu"));

    let s = ClimbSettings {
        assumed: ContactParameters {
            mu: 0.5,
            f_m: f64::NAN,
        },
        ..ClimbSettings::default()
    };
    assert!(err_text(s).contains("settings.assumed.f_m"));

    let s = ClimbSettings {
        initial_hold: -1.0,
        ..ClimbSettings::default()
    };
    assert!(err_text(s).contains("initial_hold"));
}

#[test]
fn bad_readings_are_errors_and_leave_the_commands_alone() {
    let (model, spec) = common::model();
    let mut ctl = ClimbController::new(model.clone(), spec.clone(), ClimbSettings::default())
        .expect("default settings are valid");
    let mut commands = Commands::new(&spec);
    commands.tau.fill(1.25);

    let mut r = SensorReadings::new(&model, &spec);
    r.v[7] = f64::NAN;
    let e = ctl.tick(&r, &mut commands).unwrap_err();
    assert!(
        matches!(
            e,
            ControlError::NonFinite {
                what: "v",
                index: 7
            }
        ),
        "{e}"
    );

    let mut r = SensorReadings::new(&model, &spec);
    r.feet.pop();
    let e = ctl.tick(&r, &mut commands).unwrap_err();
    assert!(
        matches!(e, ControlError::DimensionMismatch { what: "feet", .. }),
        "{e}"
    );

    let mut r = SensorReadings::new(&model, &spec);
    r.feet[2].wrench_F.linear.y = f64::INFINITY;
    assert!(ctl.tick(&r, &mut commands).is_err());

    let mut r = SensorReadings::new(&model, &spec);
    r.time = f64::NAN;
    assert!(ctl.tick(&r, &mut commands).is_err());
    assert!(
        commands.tau.iter().all(|&t| t == 1.25),
        "commands unchanged"
    );
}

#[test]
fn body_and_touchdown_settings_errors_name_the_field() {
    let s = ClimbSettings {
        body: BodySettings::Wbc(WbcSettings {
            passive_stiffness: -5.0,
            ..WbcSettings::default()
        }),
        ..ClimbSettings::default()
    };
    let e = err_text(s);
    assert!(
        e.contains("whole-body") && e.contains("passive_stiffness"),
        "{e}"
    );
    let s = ClimbSettings {
        early_touchdown: Some(EarlyTouchdown {
            after_fraction: 1.5,
            force_threshold: 5.0,
        }),
        ..ClimbSettings::default()
    };
    assert!(err_text(s).contains("after_fraction"));
    let s = ClimbSettings {
        early_touchdown: Some(EarlyTouchdown {
            after_fraction: 0.5,
            force_threshold: f64::NAN,
        }),
        ..ClimbSettings::default()
    };
    assert!(err_text(s).contains("force_threshold"));
    // The PD hold and no early touchdown are valid choices.
    let s = ClimbSettings {
        body: BodySettings::JointPdHold,
        early_touchdown: None,
        ..ClimbSettings::default()
    };
    assert!(build(s).is_ok());
}

#[test]
fn time_going_backwards_is_an_error_and_leaves_the_commands_alone() {
    let (model, spec) = common::model();
    let mut ctl = ClimbController::new(model.clone(), spec.clone(), ClimbSettings::default())
        .expect("default settings are valid");
    let mut commands = Commands::new(&spec);
    let mut r = SensorReadings::new(&model, &spec);
    r.q[2] = 0.3;
    r.time = 1.0;
    ctl.tick(&r, &mut commands).expect("first tick");
    commands.tau.fill(1.25);
    r.time = 0.999;
    let e = ctl.tick(&r, &mut commands).unwrap_err();
    assert!(e.to_string().contains("readings.time"), "{e}");
    assert!(
        commands.tau.iter().all(|&t| t == 1.25),
        "commands unchanged"
    );
}

/// The spin gate: a slide whose smoothed spin speed `|omega_z| r` exceeds `max_ratio` times
/// its translational speed is spin-dominated; bad gate settings name the field.
#[test]
fn spin_gate_classifies_slides_and_rejects_bad_settings() {
    let g = SpinGate::default();
    assert_eq!((g.pad_radius, g.max_ratio, g.smoothing), (0.025, 0.5, 0.05));
    // AR in the shipped slope-unknown run: 1.49 rad/s x 25 mm = 37 mm/s of spin against
    // 34 mm/s of translation: spin. A plain slide at 30 mm/s with 0.2 rad/s: friction.
    assert!(g.spin_dominated(1.49 * g.pad_radius, 0.034));
    assert!(!g.spin_dominated(0.2 * g.pad_radius, 0.030));
    assert!(!g.spin_dominated(0.0, 0.0), "at rest: nothing to reject");
    for (field, gate) in [
        (
            "settings.spin_gate.pad_radius",
            SpinGate {
                pad_radius: 0.0,
                ..g
            },
        ),
        (
            "settings.spin_gate.max_ratio",
            SpinGate {
                max_ratio: f64::NAN,
                ..g
            },
        ),
        (
            "settings.spin_gate.smoothing",
            SpinGate {
                smoothing: 1.5,
                ..g
            },
        ),
    ] {
        let e = err_text(ClimbSettings {
            spin_gate: Some(gate),
            ..ClimbSettings::default()
        });
        assert!(e.contains(field), "{field}: {e}");
    }
    assert!(
        build(ClimbSettings {
            spin_gate: None,
            ..ClimbSettings::default()
        })
        .is_ok()
    );
}

/// The tip gate's edge test: the centre of pressure `(-tau_y, tau_x) / N` against
/// `max_fraction` of the half-sizes; a pad without normal load counts as on its edge. Bad
/// settings name their field.
#[test]
fn tip_gate_flags_a_pad_on_its_edge_and_validates_its_settings() {
    let g = TipGate::default();
    // N = 50 N: the CoP limit is 0.75 x 0.02 = 15 mm, a moment of 0.75 N m.
    assert!(!g.on_edge(0.0, 0.0, 50.0));
    assert!(!g.on_edge(0.74, -0.74, 50.0));
    assert!(g.on_edge(0.76, 0.0, 50.0));
    assert!(g.on_edge(0.0, -0.76, 50.0));
    assert!(g.on_edge(0.0, 0.0, 0.0));
    assert!(g.on_edge(0.0, 0.0, -1.0));
    assert!(g.on_edge(0.0, 0.0, f64::NAN));
    let narrow = TipGate {
        half_size: [0.02, 0.01],
        max_fraction: 1.0,
    };
    assert!(!narrow.on_edge(0.49, 0.99, 50.0) && narrow.on_edge(0.51, 0.0, 50.0));
    for (field, gate) in [
        (
            "settings.tip_gate.half_size[1]",
            TipGate {
                half_size: [0.02, -0.01],
                ..g
            },
        ),
        (
            "settings.tip_gate.max_fraction",
            TipGate {
                max_fraction: 0.0,
                ..g
            },
        ),
    ] {
        let e = err_text(ClimbSettings {
            tip_gate: Some(gate),
            ..ClimbSettings::default()
        });
        assert!(e.contains(field), "{field}: {e}");
    }
}

/// A roll hold is validated when the controller is built, and the run's scripted duration
/// bounds every step's hold at its timeout, on top of the seating wait's.
#[test]
fn roll_hold_settings_are_checked_and_bound_the_scripted_duration() {
    let seating = wbc_qp::Seating {
        timeout: 0.25,
        ..wbc_qp::Seating::default()
    };
    let base = ClimbSettings {
        seating: Some(seating),
        ..ClimbSettings::default()
    };
    let steps = base.steps as f64;
    let plain = build(base.clone()).unwrap().scripted_duration();
    let roll = wbc_qp::RollYield {
        until: wbc_qp::Seating {
            timeout: 0.2,
            ..wbc_qp::Seating::default()
        },
        ..wbc_qp::RollYield::default()
    };
    let with = build(ClimbSettings {
        roll_yield: Some(roll),
        ..base.clone()
    })
    .unwrap()
    .scripted_duration();
    assert!(
        (with - plain - steps * 0.2).abs() < 1e-9,
        "{with} vs {plain}"
    );
    let e = err_text(ClimbSettings {
        roll_yield: Some(wbc_qp::RollYield {
            admittance: -0.002,
            ..roll
        }),
        ..base
    });
    assert!(e.contains("roll_yield.admittance"), "{e}");
}

/// A seating wait is validated when the controller is built, and the run's scripted duration
/// bounds every step's wait at its timeout.
#[test]
fn seating_settings_are_checked_and_bound_the_scripted_duration() {
    let plain = build(ClimbSettings::default()).unwrap().scripted_duration();
    let seating = wbc_qp::Seating {
        tilt: 0.02,
        rate: 0.1,
        timeout: 0.25,
    };
    let s = ClimbSettings {
        seating: Some(seating),
        ..ClimbSettings::default()
    };
    let steps = s.steps as f64;
    let with = build(s).unwrap().scripted_duration();
    assert!(
        (with - plain - steps * 0.25).abs() < 1e-9,
        "{with} vs {plain}"
    );
    for bad in [
        wbc_qp::Seating {
            tilt: -0.1,
            ..seating
        },
        wbc_qp::Seating {
            timeout: f64::INFINITY,
            ..seating
        },
    ] {
        let e = err_text(ClimbSettings {
            seating: Some(bad),
            ..ClimbSettings::default()
        });
        assert!(e.contains("seating."), "{e}");
    }
}
