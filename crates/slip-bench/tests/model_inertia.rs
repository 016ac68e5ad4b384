//! `slip-bench model --inertia reject|warn|repair` on ANYmal C (issue 15, point 9): the default
//! refuses it naming the link and the option, `warn` loads it as written and says so, `repair`
//! loads the nearest physical inertias and reports each changed link and the change. Our own
//! Magneto asset loads with no note at all (point 8).
#![allow(missing_docs)]

use assert_cmd::Command;
use std::path::PathBuf;

fn path(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn anymal() -> PathBuf {
    path("crates/magneto-model/tests/data/anymal_c/anymal.urdf")
}

fn model(args: &[&str]) -> std::process::Output {
    Command::cargo_bin("slip-bench")
        .expect("the slip-bench binary is built")
        .env_remove("RUST_BACKTRACE")
        .arg("model")
        .args(args)
        .output()
        .expect("slip-bench runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn reject_is_the_default_and_names_the_link_and_the_option() {
    let urdf = anymal();
    for extra in [&[][..], &["--inertia", "reject"][..]] {
        let mut args = vec!["--urdf", urdf.to_str().unwrap()];
        args.extend_from_slice(extra);
        let out = model(&args);
        assert!(!out.status.success());
        let err = text(&out.stderr);
        assert!(
            err.contains("non-physical inertia of link `depth_camera_")
                && err.contains("--inertia warn|repair"),
            "{err}"
        );
    }
}

#[test]
fn warn_loads_anymal_as_written_and_says_so() {
    let out = model(&["--urdf", anymal().to_str().unwrap(), "--inertia", "warn"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    assert!(
        stdout.contains("robot anymal") && stdout.contains("nv = 18"),
        "{stdout}"
    );
    let notes: Vec<&str> = stdout.lines().filter(|l| l.starts_with("note: ")).collect();
    assert_eq!(notes.len(), 5, "four depth cameras and the hatch: {stdout}");
    assert!(
        notes
            .iter()
            .any(|l| l.contains("`depth_camera_front_camera`") && l.contains("as written")),
        "{stdout}"
    );
}

#[test]
fn repair_loads_anymal_and_reports_each_change() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("anymal.json");
    let out = model(&[
        "--urdf",
        anymal().to_str().unwrap(),
        "--inertia",
        "repair",
        "--samples",
        "1",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    // With --json the notes go to stderr.
    let err = text(&out.stderr);
    let front = err
        .lines()
        .find(|l| l.contains("`depth_camera_front_camera`"))
        .unwrap_or_else(|| panic!("{err}"));
    assert!(
        front.contains("repaired") && front.contains(" -> "),
        "{front}"
    );
    // The change (the last "principal moments a, b, c -> a', b', c' kg m^2" of the note): the
    // smallest principal moment rises, the others are kept.
    let moments: Vec<f64> = front
        .rsplit("principal moments ")
        .next()
        .unwrap()
        .replace("->", ",")
        .replace("kg m^2", "")
        .split(',')
        .map(|x| x.trim().parse().unwrap())
        .collect();
    let (before, after) = (&moments[..3], &moments[3..]);
    assert!(before[0] + before[1] < before[2], "{front}");
    assert!(after[0] + after[1] >= after[2] * (1.0 - 1e-9), "{front}");
    assert!(
        after[1] > before[0] && after.contains(&before[1]),
        "{front}"
    );
    assert_eq!(err.matches("repaired").count(), 5, "{err}");
    assert!(json.exists());
}

#[test]
fn magneto_loads_without_notes() {
    for asset in ["assets/magneto.urdf", "assets/magneto-hexa.urdf"] {
        let out = model(&["--urdf", path(asset).to_str().unwrap()]);
        assert!(out.status.success());
        let stdout = text(&out.stdout);
        assert!(!stdout.contains("note:"), "{asset}: {stdout}");
        assert!(text(&out.stderr).is_empty(), "{asset}");
    }
}

#[test]
fn an_unknown_policy_is_a_usage_error() {
    let out = model(&["--urdf", anymal().to_str().unwrap(), "--inertia", "balance"]);
    assert!(!out.status.success());
    let err = text(&out.stderr);
    assert!(err.contains("--inertia") && err.contains("repair"), "{err}");
}
