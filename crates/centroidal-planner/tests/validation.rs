//! Bad input never panics and never yields NaN: typed errors naming the offending item.
#![allow(missing_docs)]

mod common;

use centroidal_planner::*;

fn err(problem: &StepProblem) -> PlannerError {
    let mut planner = Planner::new(PlannerSettings::default()).unwrap();
    planner.plan(problem).expect_err("must be rejected")
}

#[test]
fn non_physical_inputs_are_rejected_with_the_name() {
    let base = common::load_step("flat_slope_AR");
    let mut p = base.clone();
    p.mass = 0.0;
    assert!(matches!(err(&p), PlannerError::InvalidParameter { ref name, .. } if name == "mass"));
    let mut p = base.clone();
    p.feet[2].mu = 0.0;
    assert!(
        matches!(err(&p), PlannerError::InvalidParameter { ref name, .. } if name == "feet[2].mu")
    );
    let mut p = base.clone();
    p.feet[1].mu = -0.3;
    assert!(
        matches!(err(&p), PlannerError::InvalidParameter { ref name, .. } if name == "feet[1].mu")
    );
    let mut p = base.clone();
    p.feet[0].f_m = -1.0;
    assert!(
        matches!(err(&p), PlannerError::InvalidParameter { ref name, .. } if name == "feet[0].f_m")
    );
    let mut p = base.clone();
    p.durations.t2 = -0.1;
    assert!(
        matches!(err(&p), PlannerError::InvalidParameter { ref name, .. } if name == "durations[1]")
    );
    let mut p = base.clone();
    p.durations.t3 = 0.0;
    assert!(
        matches!(err(&p), PlannerError::InvalidParameter { ref name, .. } if name == "durations[2]")
    );
    let mut p = base.clone();
    p.feet[3].R_WC *= 2.0;
    assert!(
        matches!(err(&p), PlannerError::InvalidParameter { ref name, .. } if name == "feet[3].orientation")
    );
    let mut p = base.clone();
    p.swing_foot = 7;
    assert!(matches!(err(&p), PlannerError::UnknownSwingFoot { .. }));
    let mut p = base.clone();
    p.feet[1].name = p.feet[0].name.clone();
    assert!(matches!(err(&p), PlannerError::DuplicateFoot { .. }));
}

#[test]
fn foot_lookup_by_name_returns_an_index_or_names_the_foot() {
    let p = common::load_step("flat_slope_AR");
    for (k, f) in p.feet.iter().enumerate() {
        assert_eq!(p.foot_index(&f.name), Ok(k));
    }
    let e = p.foot_index("CR").unwrap_err();
    assert!(
        matches!(&e, PlannerError::UnknownFoot { name, known } if name == "CR" && known.contains("AR")),
        "{e}"
    );
    assert!(e.to_string().contains("\"CR\""), "{e}");
}

type Edit = Box<dyn Fn(&mut StepProblem)>;

#[test]
fn nan_anywhere_is_rejected() {
    let base = common::load_step("flat_slope_AR");
    let cases: Vec<(&str, Edit)> = vec![
        ("mass", Box::new(|p| p.mass = f64::NAN)),
        ("gravity", Box::new(|p| p.gravity.x = f64::NAN)),
        ("com_initial", Box::new(|p| p.com_initial.y = f64::INFINITY)),
        ("com_goal", Box::new(|p| p.com_goal.z = f64::NAN)),
        (
            "swing_displacement",
            Box::new(|p| p.swing_displacement.x = f64::NAN),
        ),
        (
            "angular_momentum_rate",
            Box::new(|p| p.angular_momentum_rate.x = f64::NAN),
        ),
        (
            "feet[1].position",
            Box::new(|p| p.feet[1].p_WC.x = f64::NAN),
        ),
        ("feet[2].mu", Box::new(|p| p.feet[2].mu = f64::NAN)),
        ("feet[0].f_m", Box::new(|p| p.feet[0].f_m = f64::NAN)),
        ("durations[0]", Box::new(|p| p.durations.t1 = f64::NAN)),
    ];
    for (what, edit) in cases {
        let mut p = base.clone();
        edit(&mut p);
        match err(&p) {
            PlannerError::NonFinite { what: w } => assert_eq!(w, what),
            e => panic!("{what}: {e:?}"),
        }
    }
}

#[test]
fn degenerate_contact_sets_are_errors() {
    let mut p = common::load_step("flat_slope_AR");
    p.feet.truncate(3); // swing set of two feet cannot balance a moment about their line
    p.swing_foot = 0;
    assert!(matches!(
        err(&p),
        PlannerError::DegenerateContacts {
            phase: Phase::Swing
        }
    ));
    let mut p = common::load_step("flat_slope_AR");
    p.feet.truncate(1);
    p.swing_foot = 0;
    assert!(matches!(err(&p), PlannerError::TooFewFeet { got: 1 }));
}

#[test]
fn json_errors_name_the_key() {
    let text = std::fs::read_to_string(format!(
        "{}/../../assets/steps/flat_slope_AR.json",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    // unknown key
    let mut w = v.clone();
    w["masss"] = serde_json::json!(1.0);
    let e = StepProblem::from_json(&w.to_string())
        .unwrap_err()
        .to_string();
    assert!(e.contains("masss"), "{e}");
    // missing key
    let mut w = v.clone();
    w.as_object_mut().unwrap().remove("com_goal");
    let e = StepProblem::from_json(&w.to_string())
        .unwrap_err()
        .to_string();
    assert!(e.contains("com_goal"), "{e}");
    // unknown key inside a foot
    let mut w = v.clone();
    w["feet"][0]["mu_s"] = serde_json::json!(0.5);
    let e = StepProblem::from_json(&w.to_string())
        .unwrap_err()
        .to_string();
    assert!(e.contains("mu_s"), "{e}");
    // unknown swing foot
    let mut w = v.clone();
    w["swing_foot"] = serde_json::json!("XX");
    let e = StepProblem::from_json(&w.to_string())
        .unwrap_err()
        .to_string();
    assert!(e.contains("XX"), "{e}");
    // defaults: gravity and angular_momentum_rate may be omitted
    let mut w = v.clone();
    w.as_object_mut().unwrap().remove("gravity");
    w.as_object_mut().unwrap().remove("angular_momentum_rate");
    let p = StepProblem::from_json(&w.to_string()).unwrap();
    assert_eq!(p.gravity, nalgebra::Vector3::new(0.0, 0.0, -9.81));
    // non-unit quaternion, negative mu through JSON
    let mut w = v.clone();
    w["feet"][1]["orientation_xyzw"] = serde_json::json!([0.0, 0.0, 0.0, 2.0]);
    assert!(StepProblem::from_json(&w.to_string()).is_err());
    let mut w = v.clone();
    w["feet"][1]["mu"] = serde_json::json!(-0.5);
    let e = StepProblem::from_json(&w.to_string())
        .unwrap_err()
        .to_string();
    assert!(e.contains("feet[1].mu"), "{e}");
    // round trip
    let p = StepProblem::from_json(&text).unwrap();
    let back = serde_json::to_string(&p.to_input()).unwrap();
    let q = StepProblem::from_json(&back).unwrap();
    assert_eq!(p.feet.len(), q.feet.len());
    assert!((p.feet[2].R_WC - q.feet[2].R_WC).amax() < 1e-12);
}

#[test]
fn invalid_settings_are_rejected() {
    for s in [
        PlannerSettings {
            alpha_max: Some(0.0),
            ..PlannerSettings::default()
        },
        PlannerSettings {
            alpha_max: Some(f64::NAN),
            ..PlannerSettings::default()
        },
        PlannerSettings {
            replan_subdivisions: 0,
            ..PlannerSettings::default()
        },
        PlannerSettings {
            qp_tolerance: -1.0,
            ..PlannerSettings::default()
        },
    ] {
        assert!(Planner::new(s).is_err());
    }
}

#[test]
fn step_files_load_from_any_path_type_and_errors_name_the_path() {
    let path = format!(
        "{}/../../assets/steps/flat_slope_BR.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let from_text = StepProblem::from_json(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(StepProblem::from_file(&path).unwrap(), from_text);
    assert_eq!(
        StepProblem::from_file(std::path::PathBuf::from(&path)).unwrap(),
        from_text
    );
    let missing = "no/such/dir/step.json";
    let e = StepProblem::from_file(missing).unwrap_err();
    assert!(
        matches!(&e, PlannerError::Io { path, .. } if path == missing),
        "{e:?}"
    );
    assert!(e.to_string().contains(missing), "{e}");
    // A file that is not a step description: the JSON error names the file and the key.
    let dir = std::env::temp_dir().join(format!("climb-step-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.json");
    std::fs::write(&bad, r#"{"masss": 1}"#).unwrap();
    let e = StepProblem::from_file(&bad).unwrap_err();
    std::fs::remove_dir_all(&dir).unwrap();
    let msg = e.to_string();
    assert!(
        matches!(e, PlannerError::Json(_)) && msg.contains("bad.json") && msg.contains("masss"),
        "{msg}"
    );
}
