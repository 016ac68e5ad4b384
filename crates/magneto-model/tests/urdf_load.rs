//! Loading the workspace URDFs, the reference files, and the bad-input cases.

use magneto_model::{LoadWarning, Model, ModelError, RobotSpec, UrdfOptions};

fn asset(p: &str) -> String {
    format!("{}/../../assets/{p}", env!("CARGO_MANIFEST_DIR"))
}

const REFERENCE: &str = "magneto-reference.urdf";
const HEXA_REFERENCE: &str = "magneto-hexa-reference.urdf";

/// The reference files live in `shared/reference/` beside the repository (CI lays a copy of
/// `shared/` next to its clone); `/work/shared` is the developers' location.
fn reference_path(name: &str) -> String {
    let beside = format!(
        "{}/../../../shared/reference/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    if std::path::Path::new(&beside).exists() {
        beside
    } else {
        format!("/work/shared/reference/{name}")
    }
}

fn reference_text() -> Option<String> {
    std::fs::read_to_string(reference_path(REFERENCE)).ok()
}

#[test]
fn magneto_matches_reference_mass_and_joints() {
    let m = Model::from_urdf_file(asset("magneto.urdf")).unwrap();
    assert_eq!(m.nv, 30);
    assert_eq!(m.nq, 31);
    assert_eq!(m.njoints(), 25);
    // The reference URDF sums to 6.179 kg (PAPER-NOTES section 1); our file keeps all bodies.
    assert!(
        (m.total_mass() - 6.17893).abs() < 1e-3,
        "{}",
        m.total_mass()
    );
    let spec = RobotSpec::magneto(&m).unwrap();
    let feet: Vec<&str> = spec.feet.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(feet, ["AL", "AR", "BL", "BR"]);
    assert_eq!(spec.actuated.len(), 12);
    assert_eq!(spec.passive.len(), 12);
    for &j in &spec.passive {
        assert!(m.joints[j].name.contains("_foot_joint_"));
        assert_eq!(m.damping[m.joints[j].idx_v], 0.2);
    }
    // Our own assets load cleanly: no warning at all (issue 15, point 8).
    assert!(m.warnings.is_empty(), "{:?}", m.warnings);
    let hexa = Model::from_urdf_file(asset("magneto-hexa.urdf")).unwrap();
    assert!(hexa.warnings.is_empty(), "{:?}", hexa.warnings);
    // Every link is a frame.
    for name in [
        "base_link",
        "AL_foot_link",
        "BR_tibia_link",
        "AR_foot_link_3",
    ] {
        m.frame_id(name).unwrap();
    }
    // Depth-first, lexicographic: AL leg first.
    assert_eq!(m.joints[1].name, "AL_coxa_joint");
    assert_eq!(m.joints[7].name, "AR_coxa_joint");
    // Against the reference file itself (if present on this machine).
    if let Some(text) = reference_text() {
        let opts = UrdfOptions {
            root_link: Some("base_link".into()),
            ..UrdfOptions::default()
        };
        let r = Model::from_urdf_str_with(&text, &opts).unwrap();
        assert_eq!(r.nv, m.nv);
        assert_eq!(r.joint_names(), m.joint_names());
        assert!((r.total_mass() - m.total_mass()).abs() < 1e-12);
        // Same dynamics: identical mass matrices at a random configuration.
        let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(3);
        let q = magneto_model::random(&m, &mut rng);
        let (mut dm, mut dr) = (magneto_model::Data::new(&m), magneto_model::Data::new(&r));
        magneto_model::crba(&m, &mut dm, &q).unwrap();
        magneto_model::crba(&r, &mut dr, &q).unwrap();
        // The asset's one change: the 1e-6 kg foot links' rank-one inertia (all six entries
        // 1e-9) has zero products of inertia, so it is physical; the dynamics differ by the
        // order of 1e-9 kg m^2 only...
        let diff = (&dm.M - &dr.M).amax();
        assert!(diff > 0.0 && diff < 1e-8, "{diff:e}");
        // ... and are identical once the reference gets the same foot inertia.
        let rank_one = r#"ixx="1E-9" ixy="1E-9" ixz="1E-9" iyy="1E-9" iyz="1E-9" izz="1E-9""#;
        assert_eq!(text.matches(rank_one).count(), 4);
        let fixed = text.replace(
            rank_one,
            r#"ixx="1E-9" ixy="0" ixz="0" iyy="1E-9" iyz="0" izz="1E-9""#,
        );
        let rf = Model::from_urdf_str_with(&fixed, &opts).unwrap();
        let mut drf = magneto_model::Data::new(&rf);
        magneto_model::crba(&rf, &mut drf, &q).unwrap();
        assert!((&dm.M - &drf.M).amax() < 1e-15);
        // The reference's own joints: 6 virtual + 24 moving + 4 fixed.
        let raw = urdf_rs::read_from_string(&text).unwrap();
        let moving = raw
            .joints
            .iter()
            .filter(|j| j.joint_type != urdf_rs::JointType::Fixed)
            .count();
        assert_eq!(moving - 6, m.nv - 6);
        let mass: f64 = raw.links.iter().map(|l| l.inertial.mass.value).sum();
        assert!((mass - 6.0 * 1e-8 - m.total_mass()).abs() < 1e-9);
    }
}

#[test]
fn reference_with_virtual_joints_is_reported() {
    let Some(text) = reference_text() else { return };
    match Model::from_urdf_str(&text) {
        Err(ModelError::VirtualBaseJoints { base_link, joints }) => {
            assert_eq!(base_link, "base_link");
            assert_eq!(joints.len(), 6);
            assert_eq!(joints[5], "_base_joint");
        }
        other => panic!("expected VirtualBaseJoints, got {other:?}"),
    }
}

#[test]
fn hexapod_loads() {
    let m = Model::from_urdf_file(asset("magneto-hexa.urdf")).unwrap();
    assert_eq!(m.nv, 6 + 36);
    let spec = RobotSpec::magneto(&m).unwrap();
    let feet: Vec<&str> = spec.feet.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(feet, ["AL", "AR", "BL", "BR", "CL", "CR"]);
    assert_eq!(spec.actuated.len(), 18);
    if let Ok(text) = std::fs::read_to_string(reference_path(HEXA_REFERENCE)) {
        let opts = UrdfOptions {
            root_link: Some("base_link".into()),
            ..UrdfOptions::default()
        };
        let r = Model::from_urdf_str_with(&text, &opts).unwrap();
        assert_eq!(r.joint_names(), m.joint_names());
        assert!((r.total_mass() - m.total_mass()).abs() < 1e-12);
    }
}

#[test]
fn test_robots_load() {
    let p = Model::from_urdf_file(asset("test/pendulum.urdf")).unwrap();
    assert_eq!(p.nv, 7);
    assert_eq!(p.frames.len(), 3);
    assert_eq!(p.damping[6], 0.05);
    assert_eq!(p.effort_limit[6], 10.0);
    assert_eq!(p.lower_position_limit[7], -3.0);
    let b = Model::from_urdf_file(asset("test/branched_prismatic.urdf")).unwrap();
    assert_eq!(
        b.joint_names(),
        [
            "a_hip",
            "a_knee_slide",
            "a_ankle",
            "b_slide",
            "b_wheel",
            "c_pan"
        ]
    );
    assert!(b.upper_position_limit[b.joints[5].idx_q].is_infinite());
    // Fixed links merged exactly: total mass preserved.
    let mass = 3.0 + 0.8 + 0.4 + 1.2 + 0.6 + 0.3 + 0.1 + 0.2 + 0.25;
    assert!((b.total_mass() - mass).abs() < 1e-12);
    assert_eq!(b.frames[b.frame_id("a_sole").unwrap()].parent, 3);
    assert_eq!(b.frames[b.frame_id("c_mast_link").unwrap()].parent, 0);
}

fn robot(body: &str) -> String {
    format!(r#"<robot name="t">{body}</robot>"#)
}

const LINK_A: &str = r#"<link name="a"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>"#;
const LINK_B: &str = r#"<link name="b"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>"#;

fn joint(name: &str, kind: &str, parent: &str, child: &str) -> String {
    format!(
        r#"<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#
    )
}

#[test]
fn bad_inputs_are_typed_errors() {
    // Missing file.
    assert!(matches!(
        Model::from_urdf_file("/nonexistent/robot.urdf"),
        Err(ModelError::Io { path, .. }) if path.contains("nonexistent")
    ));
    // Malformed XML.
    assert!(matches!(
        Model::from_urdf_str("<robot name='x'><link name='a'></robot"),
        Err(ModelError::Parse { .. })
    ));
    // Unknown parent link.
    let t = robot(&format!(
        "{LINK_A}{LINK_B}{}",
        joint("j", "revolute", "ghost", "b")
    ));
    assert!(matches!(
        Model::from_urdf_str(&t),
        Err(ModelError::UnknownLink { joint, role: "parent", link }) if joint == "j" && link == "ghost"
    ));
    // Kinematic loop: b is the child of two joints.
    let t = robot(&format!(
        "{LINK_A}{LINK_B}{}{}",
        joint("j1", "revolute", "a", "b"),
        joint("j2", "revolute", "a", "b")
    ));
    assert!(
        matches!(Model::from_urdf_str(&t), Err(ModelError::KinematicLoop { link, .. }) if link == "b")
    );
    // Kinematic loop: a cycle a -> b -> a.
    let t = robot(&format!(
        "{LINK_A}{LINK_B}{}{}",
        joint("j1", "revolute", "a", "b"),
        joint("j2", "revolute", "b", "a")
    ));
    assert!(matches!(
        Model::from_urdf_str(&t),
        Err(ModelError::KinematicLoop { .. })
    ));
    // Unsupported joint type.
    let t = robot(&format!(
        "{LINK_A}{LINK_B}{}",
        joint("ball", "spherical", "a", "b")
    ));
    assert!(matches!(
        Model::from_urdf_str(&t),
        Err(ModelError::UnsupportedJoint { joint, kind }) if joint == "ball" && kind == "spherical"
    ));
    // Non-physical inertias.
    let cases = [
        (
            r#"<mass value="-1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/>"#,
            "non-positive mass",
        ),
        (
            r#"<mass value="0"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/>"#,
            "non-positive mass",
        ),
        (
            r#"<mass value="1"/><inertia ixx="1" iyy="-1" izz="1" ixy="0" ixz="0" iyz="0"/>"#,
            "not positive definite",
        ),
        (
            r#"<mass value="1"/><inertia ixx="1" iyy="1" izz="3" ixy="0" ixz="0" iyz="0"/>"#,
            "triangle inequality",
        ),
    ];
    for (inertial, what) in cases {
        let t = robot(&format!(
            r#"{LINK_A}<link name="bad"><inertial>{inertial}</inertial></link>{}"#,
            joint("j", "revolute", "a", "bad")
        ));
        match Model::from_urdf_str(&t) {
            Err(e @ ModelError::NonPhysicalInertia { .. }) => {
                let msg = e.to_string();
                assert!(msg.contains("`bad`") && msg.contains(what), "{msg}");
            }
            other => panic!("expected NonPhysicalInertia ({what}), got {other:?}"),
        }
    }
    // Negligible body: accepted with a warning, rejected in strict mode.
    let t = robot(&format!(
        r#"{LINK_A}<link name="tiny"><inertial><mass value="1e-6"/><inertia ixx="1e-9" iyy="1e-9" izz="1e-9" ixy="1e-9" ixz="1e-9" iyz="1e-9"/></inertial></link>{}"#,
        joint("j", "fixed", "a", "tiny")
    ));
    let m = Model::from_urdf_str(&t).unwrap();
    assert!(
        matches!(&m.warnings[..], [LoadWarning::NegligibleBody { link, .. }] if link == "tiny")
    );
    let strict = UrdfOptions {
        strict: true,
        ..UrdfOptions::default()
    };
    assert!(matches!(
        Model::from_urdf_str_with(&t, &strict),
        Err(ModelError::NonPhysicalInertia { link, .. }) if link == "tiny"
    ));
    // Unknown foot frame.
    let m = Model::from_urdf_file(asset("magneto.urdf")).unwrap();
    assert!(matches!(
        RobotSpec::with_feet_frames(&m, &["AL_foot_link", "XX_foot_link"]),
        Err(ModelError::UnknownFrame { name }) if name == "XX_foot_link"
    ));
    assert!(matches!(
        m.joint_id("nope"),
        Err(ModelError::UnknownJoint { .. })
    ));
    // Foot lookups follow the workspace convention: an index, or an error naming the name.
    let spec = RobotSpec::magneto(&m).unwrap();
    for (k, foot) in spec.feet.iter().enumerate() {
        assert_eq!(spec.foot(&foot.name), Ok(k));
    }
    let e = spec.foot("CR").unwrap_err();
    assert!(
        matches!(&e, ModelError::UnknownFoot { name, known } if name == "CR" && known == "AL, AR, BL, BR"),
        "{e}"
    );
    assert!(e.to_string().contains("`CR`"), "{e}");
    // Several roots.
    let t = robot(&format!("{LINK_A}{LINK_B}"));
    assert!(matches!(
        Model::from_urdf_str(&t),
        Err(ModelError::RootCount { .. })
    ));
    // Zero axis.
    let t = robot(&format!(
        r#"{LINK_A}{LINK_B}<joint name="z" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#
    ));
    assert!(matches!(
        Model::from_urdf_str(&t),
        Err(ModelError::InvalidJoint { what: "axis", .. })
    ));
}

mod fuzz {
    use super::asset;
    use magneto_model::{Data, Model, ReferenceFrame, aba, crba, frame_jacobian, random};
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// Truncated or corrupted URDF text never panics: it loads or returns an error.
        #[test]
        fn corrupted_urdf_never_panics(cut in 0usize..4000, len in 0usize..200, junk in "[<>/=\" a-z0-9.-]{0,20}") {
            let text = std::fs::read_to_string(asset("test/branched_prismatic.urdf")).unwrap();
            let cut = cut.min(text.len());
            let end = (cut + len).min(text.len());
            let (a, b) = (text.get(..cut), text.get(end..));
            if let (Some(a), Some(b)) = (a, b) {
                let broken = format!("{a}{junk}{b}");
                if let Ok(model) = Model::from_urdf_str(&broken) {
                    // Whatever loaded must run without NaN.
                    let mut data = Data::new(&model);
                    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(cut as u64);
                    let q = random(&model, &mut rng);
                    if crba(&model, &mut data, &q).is_ok() {
                        prop_assert!(data.M.iter().all(|x| x.is_finite()));
                    }
                    let v = nalgebra::DVector::zeros(model.nv);
                    let _ = aba(&model, &mut data, &q, &v, &v, None);
                    let mut jac = nalgebra::Matrix6xX::zeros(model.nv);
                    let _ = frame_jacobian(&model, &data, model.frames.len() - 1, ReferenceFrame::World, &mut jac);
                }
            }
        }
    }
}

#[test]
fn massless_robot_loads_but_has_no_centre_of_mass() {
    let t = r#"<robot name="m"><link name="a"/><link name="b"/><joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#;
    let model = Model::from_urdf_str(t).unwrap();
    let mut data = magneto_model::Data::new(&model);
    let q = magneto_model::neutral(&model);
    let v = nalgebra::DVector::zeros(model.nv);
    assert_eq!(
        magneto_model::center_of_mass(&model, &mut data, &q),
        Err(ModelError::ZeroMass)
    );
    assert_eq!(
        magneto_model::centroidal_map(&model, &mut data, &q),
        Err(ModelError::ZeroMass)
    );
    assert!(matches!(
        magneto_model::aba(&model, &mut data, &q, &v, &v, None),
        Err(ModelError::SingularInertia { .. })
    ));
}

#[test]
fn public_style_urdf_loads() {
    let m = Model::from_urdf_file(asset("test/public_style_arm.urdf")).unwrap();
    assert_eq!(
        m.joint_names(),
        [
            "shoulder_pan_joint",
            "shoulder_lift_joint",
            "finger_left_joint",
            "finger_right_joint"
        ]
    );
    assert_eq!(m.joints[0].link, "world");
    assert!((m.total_mass() - (4.0 + 3.7 + 8.393 + 0.1)).abs() < 1e-12);
    for f in ["world", "base_link", "tool0", "finger_right"] {
        m.frame_id(f).unwrap();
    }
    assert_eq!(m.effort_limit[6], 150.0);
    assert!(m.warnings.is_empty());
    let mut data = magneto_model::Data::new(&m);
    let q = magneto_model::neutral(&m);
    magneto_model::crba(&m, &mut data, &q).unwrap();
    assert!(data.M.clone().cholesky().is_some());
}
