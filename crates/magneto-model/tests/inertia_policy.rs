//! The loader's inertia policy (`UrdfOptions::inertia`, issue 15 point 9): `Reject` names the
//! link and the option, `Warn` loads the inertia exactly as written, `Repair` loads the nearest
//! physical inertia (principal moments raised, axes, mass and CoM kept) and reports the change.
//! On synthetic links and on ANYmal C (`tests/data/anymal_c`), whose front depth camera
//! violates the triangle inequality.
#![allow(missing_docs)]

use magneto_model::climb_core::spatial::Inertia;
use magneto_model::nalgebra::{Matrix3, Rotation3, Vector3};
use magneto_model::{InertiaPolicy, LoadWarning, Model, ModelError, UrdfOptions};
use proptest::prelude::*;

fn options(inertia: InertiaPolicy) -> UrdfOptions {
    UrdfOptions {
        inertia,
        ..UrdfOptions::default()
    }
}

fn anymal_path() -> String {
    format!(
        "{}/tests/data/anymal_c/anymal.urdf",
        env!("CARGO_MANIFEST_DIR")
    )
}

const CAMERA: &str = "depth_camera_front_camera";

/// A root link `a` and a link `bad` with the given `<inertial>` body, on a revolute joint `j`
/// (joint 1 of the model, whose body is exactly `bad`).
fn one_link(inertial: &str) -> String {
    format!(
        r#"<robot name="t">
  <link name="a"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="bad"><inertial>{inertial}</inertial></link>
  <joint name="j" type="revolute"><parent link="a"/><child link="bad"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"#
    )
}

fn diag_inertial(rpy: [f64; 3], moments: [f64; 3]) -> String {
    format!(
        r#"<origin rpy="{} {} {}" xyz="0.1 -0.2 0.3"/><mass value="2"/><inertia ixx="{}" iyy="{}" izz="{}" ixy="0" ixz="0" iyz="0"/>"#,
        rpy[0], rpy[1], rpy[2], moments[0], moments[1], moments[2]
    )
}

fn sorted_moments(m: &Matrix3<f64>) -> [f64; 3] {
    let sym = (m + m.transpose()) * 0.5;
    let mut ev: [f64; 3] = sym.symmetric_eigenvalues().into();
    ev.sort_by(f64::total_cmp);
    ev
}

fn load(text: &str, policy: InertiaPolicy) -> Result<Model, ModelError> {
    Model::from_urdf_str_with(text, &options(policy))
}

#[test]
fn reject_is_the_default_and_names_the_link_and_the_option() {
    assert_eq!(UrdfOptions::default().inertia, InertiaPolicy::Reject);
    let text = one_link(&diag_inertial([0.0; 3], [1.0, 1.0, 3.0]));
    let e = Model::from_urdf_str(&text).unwrap_err();
    assert!(
        matches!(&e, ModelError::NonPhysicalInertia { link, .. } if link == "bad"),
        "{e:?}"
    );
    let msg = e.to_string();
    for needle in [
        "`bad`",
        "triangle inequality",
        "UrdfOptions::inertia",
        "--inertia",
    ] {
        assert!(msg.contains(needle), "{needle} missing in: {msg}");
    }
    // The policy names parse back.
    for p in [
        InertiaPolicy::Reject,
        InertiaPolicy::Warn,
        InertiaPolicy::Repair,
    ] {
        assert_eq!(p.to_string().parse::<InertiaPolicy>(), Ok(p));
    }
    assert!("balance".parse::<InertiaPolicy>().is_err());
}

#[test]
fn warn_loads_the_inertia_exactly_as_written() {
    let text = one_link(&diag_inertial([0.0; 3], [1.0, 1.0, 3.0]));
    let m = load(&text, InertiaPolicy::Warn).unwrap();
    let i = m.inertias[m.joint_id("j").unwrap()];
    assert_eq!(i.mass, 2.0);
    assert_eq!(
        i.rotational,
        Matrix3::from_diagonal(&[1.0, 1.0, 3.0].into())
    );
    assert!(matches!(
        &m.warnings[..],
        [LoadWarning::NonPhysicalInertia { link, mass, .. }] if link == "bad" && *mass == 2.0
    ));
    assert!(m.warnings[0].to_string().contains("`bad`"));
}

#[test]
fn repair_raises_the_smallest_moment_and_reports_it() {
    // Moments 1, 2, 4 about rotated axes: 1 + 2 < 4, so the smallest becomes 4 - 2 = 2.
    let rpy = [0.3, -0.7, 1.1];
    let text = one_link(&diag_inertial(rpy, [1.0, 2.0, 4.0]));
    let m = load(&text, InertiaPolicy::Repair).unwrap();
    let i = m.inertias[m.joint_id("j").unwrap()];
    let r = Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]).into_inner();
    let want = r * Matrix3::from_diagonal(&[2.0, 2.0, 4.0].into()) * r.transpose();
    assert!((i.rotational - want).amax() < 1e-12, "{}", i.rotational);
    assert!(i.check().is_none());
    assert_eq!(i.mass, 2.0);
    assert!((i.com - Vector3::new(0.1, -0.2, 0.3)).amax() < 1e-15);
    match &m.warnings[..] {
        [
            w @ LoadWarning::RepairedInertia {
                link,
                principal_moments_before: b,
                principal_moments_after: a,
                ..
            },
        ] => {
            assert_eq!(link, "bad");
            for (got, want) in b.iter().zip([1.0, 2.0, 4.0]) {
                assert!((got - want).abs() < 1e-12, "{b:?}");
            }
            for (got, want) in a.iter().zip([2.0, 2.0, 4.0]) {
                assert!((got - want).abs() < 1e-12, "{a:?}");
            }
            let text = w.to_string();
            assert!(text.contains("`bad`") && text.contains("->"), "{text}");
        }
        other => panic!("expected one RepairedInertia, got {other:?}"),
    }
}

#[test]
fn repair_of_two_equal_smallest_moments_does_not_pick_an_axis() {
    // Moments 1, 1, 3 about z: either small axis could be raised; both go to 3 / 2, so the
    // result stays symmetric about z.
    let text = one_link(&diag_inertial([0.0; 3], [1.0, 1.0, 3.0]));
    let m = load(&text, InertiaPolicy::Repair).unwrap();
    let i = m.inertias[m.joint_id("j").unwrap()];
    let want = Matrix3::from_diagonal(&[1.5, 1.5, 3.0].into());
    assert!((i.rotational - want).amax() < 1e-12, "{}", i.rotational);
}

#[test]
fn massless_links_and_point_masses_under_each_policy() {
    // Zero mass with a non-zero inertia: rejected, as written, or zeroed.
    let text =
        one_link(r#"<mass value="0"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/>"#);
    assert!(matches!(
        load(&text, InertiaPolicy::Reject),
        Err(ModelError::NonPhysicalInertia { link, .. }) if link == "bad"
    ));
    let warn = load(&text, InertiaPolicy::Warn).unwrap();
    assert_eq!(warn.inertias[1].rotational, Matrix3::identity());
    let repair = load(&text, InertiaPolicy::Repair).unwrap();
    assert_eq!(repair.inertias[1], Inertia::zero());
    assert!(matches!(
        &repair.warnings[..],
        [LoadWarning::RepairedInertia { principal_moments_after, .. }] if *principal_moments_after == [0.0; 3]
    ));
    // A point mass (no rotational inertia) has no scale to repair from: kept as written.
    let text =
        one_link(r#"<mass value="1"/><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/>"#);
    assert!(load(&text, InertiaPolicy::Reject).is_err());
    let repair = load(&text, InertiaPolicy::Repair).unwrap();
    assert_eq!(repair.inertias[1].rotational, Matrix3::zeros());
    assert!(matches!(
        &repair.warnings[..],
        [LoadWarning::NonPhysicalInertia { link, .. }] if link == "bad"
    ));
    // Negative mass and NaN can be neither loaded nor repaired.
    for inertial in [
        r#"<mass value="-1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/>"#,
        r#"<mass value="1"/><inertia ixx="NaN" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/>"#,
    ] {
        for p in [InertiaPolicy::Warn, InertiaPolicy::Repair] {
            assert!(
                matches!(
                    load(&one_link(inertial), p),
                    Err(ModelError::NonPhysicalInertia { .. })
                ),
                "{inertial} {p}"
            );
        }
    }
}

/// The links of ANYmal C whose inertia is not physical: the four depth cameras (triangle
/// inequality) and the docking hatch (a rank-one inertia, all six entries 0.001).
const ANYMAL_BAD: [&str; 5] = [
    "depth_camera_front_camera",
    "depth_camera_left_camera",
    "depth_camera_rear_camera",
    "depth_camera_right_camera",
    "hatch",
];

fn warned_links(m: &Model) -> Vec<String> {
    let mut links: Vec<String> = m
        .warnings
        .iter()
        .map(|w| match w {
            LoadWarning::NonPhysicalInertia { link, .. }
            | LoadWarning::RepairedInertia { link, .. } => link.clone(),
            other => panic!("unexpected warning {other:?}"),
        })
        .collect();
    links.sort();
    links
}

#[test]
fn anymal_c_under_the_three_policies() {
    let path = anymal_path();
    // Reject (the default): the first bad link and the option are named.
    let e = Model::from_urdf_file(&path).unwrap_err();
    assert!(
        matches!(&e, ModelError::NonPhysicalInertia { link, .. } if ANYMAL_BAD.contains(&link.as_str())),
        "{e}"
    );
    assert!(e.to_string().contains("InertiaPolicy::Warn"), "{e}");

    // Warn: one NonPhysicalInertia per bad link.
    let warn = Model::from_urdf_file_with(&path, &options(InertiaPolicy::Warn)).unwrap();
    assert_eq!(warn.nv, 18);
    assert!(
        warn.warnings
            .iter()
            .all(|w| matches!(w, LoadWarning::NonPhysicalInertia { .. }))
    );
    assert_eq!(warned_links(&warn), ANYMAL_BAD);

    // The front camera's moments as written, from its own <inertial> on a one-link robot.
    let text = std::fs::read_to_string(&path).unwrap();
    let start = text
        .find(&format!(r#"<link name="{CAMERA}">"#))
        .expect("camera link");
    let body = &text[start..];
    let inertial = &body
        [body.find("<inertial>").unwrap() + "<inertial>".len()..body.find("</inertial>").unwrap()];
    let alone = load(&one_link(inertial), InertiaPolicy::Warn).unwrap();
    let written = sorted_moments(&alone.inertias[1].rotational);
    assert!(written[0] + written[1] < written[2], "{written:?}");

    // Repair: one report per bad link, naming it, with the moments before and after.
    let repair = Model::from_urdf_file_with(&path, &options(InertiaPolicy::Repair)).unwrap();
    assert_eq!(warned_links(&repair), ANYMAL_BAD);
    let mut total_raise = 0.0;
    for w in &repair.warnings {
        let LoadWarning::RepairedInertia {
            link,
            principal_moments_before: before,
            principal_moments_after: after,
            ..
        } = w
        else {
            panic!("expected RepairedInertia, got {w:?}");
        };
        let shown = w.to_string();
        assert!(
            shown.contains(&format!("`{link}`")) && shown.contains("->"),
            "{shown}"
        );
        assert!(
            after[0] + after[1] >= after[2] * (1.0 - 1e-12) && after[0] > 0.0,
            "{after:?}"
        );
        total_raise += after.iter().sum::<f64>() - before.iter().sum::<f64>();
        if link == CAMERA {
            for k in 0..3 {
                assert!(
                    (before[k] - written[k]).abs() < 1e-12 * written[2],
                    "{before:?}"
                );
            }
            // The smallest moment rose to I_2 - I_1; the other two are unchanged.
            let mut want = [written[2] - written[1], written[1], written[2]];
            want.sort_by(f64::total_cmp);
            for k in 0..3 {
                assert!((after[k] - want[k]).abs() < 1e-12 * written[2], "{after:?}");
            }
        }
        if link == "hatch" {
            // Rank one (0, 0, 0.003): the two equal zero moments both rise to 0.0015.
            for (got, want) in after.iter().zip([0.0015, 0.0015, 0.003]) {
                assert!((got - want).abs() < 1e-12, "{after:?}");
            }
        }
    }
    // The bodies the bad links are merged into changed by a positive semi-definite rotational
    // term whose trace is the sum of the raised moments; masses and CoMs are unchanged.
    let mut trace = 0.0;
    for (a, b) in warn.inertias.iter().zip(&repair.inertias) {
        assert_eq!(a.mass, b.mass);
        assert!((a.com - b.com).amax() < 1e-15);
        let d = b.rotational - a.rotational;
        assert!(sorted_moments(&d)[0] > -1e-12, "{d}");
        trace += d.trace();
    }
    assert!(
        (trace - total_raise).abs() < 1e-12,
        "{trace} vs {total_raise}"
    );
    assert!(total_raise > 0.0);
    assert_eq!(repair.total_mass(), warn.total_mass());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Over random principal moments and axes: a physical inertia is never touched; a repaired
    /// one is physical, keeps its mass, CoM and principal axes, and no moment decreases.
    #[test]
    fn repair_is_physical_and_only_raises_moments(
        a in 1e-4f64..1.0, b in 1e-4f64..1.0, c in 1e-4f64..3.0,
        roll in -3.0f64..3.0, pitch in -1.5f64..1.5, yaw in -3.0f64..3.0,
    ) {
        let rpy = [roll, pitch, yaw];
        let text = one_link(&diag_inertial(rpy, [a, b, c]));
        let as_written = load(&text, InertiaPolicy::Warn).unwrap().inertias[1];
        let repaired_model = load(&text, InertiaPolicy::Repair).unwrap();
        let repaired = repaired_model.inertias[1];
        prop_assert!(repaired.check().is_none());
        prop_assert_eq!(repaired.mass, as_written.mass);
        prop_assert_eq!(repaired.com, as_written.com);
        if as_written.check().is_none() {
            prop_assert!(repaired_model.warnings.is_empty());
            prop_assert_eq!(repaired, as_written);
        } else {
            prop_assert_eq!(repaired_model.warnings.len(), 1);
            let before = sorted_moments(&as_written.rotational);
            let after = sorted_moments(&repaired.rotational);
            for k in 0..3 {
                prop_assert!(after[k] >= before[k] - 1e-12 * before[2], "{:?} {:?}", before, after);
            }
            prop_assert!((after[2] - before[2]).abs() < 1e-12 * before[2]);
            // Principal axes kept: diagonal in the inertial frame.
            let r = Rotation3::from_euler_angles(roll, pitch, yaw).into_inner();
            let local = r.transpose() * repaired.rotational * r;
            let off = local - Matrix3::from_diagonal(&local.diagonal());
            prop_assert!(off.amax() < 1e-6 * before[2], "{}", local);
        }
    }
}
