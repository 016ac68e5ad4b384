//! End-to-end tests of the `slip-bench` command line: the binary is run as a user would run it,
//! and its outputs are checked against physical identities rather than stored answers.

use std::path::PathBuf;

use assert_cmd::Command;
use serde_json::Value;

fn asset(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn bench() -> Command {
    let mut cmd = Command::cargo_bin("slip-bench").expect("the slip-bench binary is built");
    cmd.env_remove("RUST_BACKTRACE");
    cmd
}

fn as_vec(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

fn as_mat(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().expect("rows").iter().map(as_vec).collect()
}

fn stdout_of(cmd: &mut Command) -> String {
    let out = cmd.output().expect("slip-bench runs");
    assert!(
        out.status.success(),
        "slip-bench failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8 output")
}

fn stderr_of_failure(cmd: &mut Command) -> String {
    let out = cmd.output().expect("slip-bench runs");
    assert!(!out.status.success(), "slip-bench should have failed");
    String::from_utf8(out.stderr).expect("utf-8 output")
}

#[test]
fn status_lists_every_crate() {
    let text = stdout_of(bench().arg("status"));
    for name in [
        "climb-core",
        "magneto-model",
        "centroidal-planner",
        "contact-estimator",
        "wbc-qp",
        "climb-sim",
        "slip-bench",
    ] {
        assert!(
            text.contains(name),
            "status does not mention {name}:\n{text}"
        );
    }
}

#[test]
fn model_summary_reports_reference_mass_and_dimensions() {
    let text = stdout_of(
        bench()
            .arg("model")
            .arg("--urdf")
            .arg(asset("assets/magneto.urdf")),
    );
    assert!(text.contains("6.179"), "mass missing:\n{text}");
    assert!(
        text.contains("nq = 31") && text.contains("nv = 30"),
        "{text}"
    );
    for foot in ["AL", "AR", "BL", "BR"] {
        assert!(text.contains(&format!("{foot}_foot_link")), "{text}");
    }
}

/// The JSON dump must satisfy the equation of motion it describes: `M aba + nle = tau`, with
/// a symmetric `M`, for every sample, and carry the documented shapes.
#[test]
fn model_json_satisfies_equation_of_motion() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("model.json");
    stdout_of(
        bench()
            .arg("model")
            .arg("--urdf")
            .arg(asset("assets/magneto.urdf"))
            .args(["--samples", "4", "--seed", "11", "--json"])
            .arg(&out),
    );
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(&out).expect("json written"))
        .expect("valid JSON");
    let joint_names = doc["joint_names"].as_array().expect("joint_names");
    assert_eq!(joint_names.len(), 24);
    let samples = doc["samples"].as_array().expect("samples");
    assert_eq!(samples.len(), 4);
    for s in samples {
        let (q, v, tau) = (as_vec(&s["q"]), as_vec(&s["v"]), as_vec(&s["tau"]));
        let (m, nle, aba) = (as_mat(&s["M"]), as_vec(&s["nle"]), as_vec(&s["aba"]));
        assert_eq!((q.len(), v.len(), tau.len(), m.len()), (31, 30, 30, 30));
        let quat_norm: f64 = q[3..7].iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!((quat_norm - 1.0).abs() < 1e-12);
        let scale = tau.iter().chain(&nle).fold(1.0_f64, |a, x| a.max(x.abs()));
        for i in 0..30 {
            for j in 0..30 {
                assert!((m[i][j] - m[j][i]).abs() <= 1e-12 * (1.0 + m[i][j].abs()));
            }
            let lhs: f64 = (0..30).map(|j| m[i][j] * aba[j]).sum::<f64>() + nle[i];
            assert!(
                (lhs - tau[i]).abs() <= 1e-8 * scale,
                "row {i}: M aba + nle = {lhs}, tau = {}",
                tau[i]
            );
        }
        let feet = s["feet"].as_object().expect("feet");
        assert_eq!(feet.len(), 4);
        for (name, foot) in feet {
            assert_eq!(as_vec(&foot["pos"]).len(), 3, "{name}");
            let jac = as_mat(&foot["jac"]);
            assert_eq!(jac.len(), 6, "{name}");
            assert!(jac.iter().all(|row| row.len() == 30), "{name}");
        }
    }
}

#[test]
fn model_rejects_virtual_base_joints_with_a_clear_error() {
    let err = stderr_of_failure(
        bench()
            .arg("model")
            .arg("--urdf")
            .arg(asset("../shared/reference/magneto-reference.urdf")),
    );
    // The reference file may be absent on some machines; then the error names the file.
    assert!(
        err.contains("virtual base joints") || err.contains("magneto-reference.urdf"),
        "{err}"
    );
}

#[test]
fn model_missing_file_is_an_error_naming_it() {
    let err = stderr_of_failure(
        bench()
            .arg("model")
            .arg("--urdf")
            .arg("/nonexistent/robot.urdf"),
    );
    assert!(err.contains("/nonexistent/robot.urdf"), "{err}");
}

fn plan_json(input: &std::path::Path) -> Value {
    let text = stdout_of(bench().arg("plan").arg("--input").arg(input));
    serde_json::from_str(&text).expect("plan prints JSON")
}

/// Every scenario step of the paper plans with the structure of eqs. 11-15:
/// `x = beta d`, `alpha = gamma beta`, `|d| = 1` (or zero for the static plan) and, when the
/// status is solved, the constraint `D_x x + d_x >= 0` holds at the returned `x`; when it is
/// infeasible, the output names the worst foot and phase with a negative violation. The
/// flat-slope steps (the paper's Table 3 scenario) must all be feasible.
#[test]
fn plan_scenarios_satisfy_eq_14() {
    for scenario in ["flat_slope", "hexagonal"] {
        for foot in ["AR", "BL", "BR", "AL"] {
            let path = asset(&format!("assets/steps/{scenario}_{foot}.json"));
            let doc = plan_json(&path);
            let status = doc["status"].as_str().expect("status");
            if scenario == "flat_slope" {
                assert_eq!(status, "solved", "{scenario}/{foot}");
            }
            let (alpha, beta, gamma) = (
                doc["alpha"].as_f64().expect("alpha"),
                doc["beta"].as_f64().expect("beta"),
                doc["gamma"].as_f64().expect("gamma"),
            );
            let (d, x) = (as_vec(&doc["d"]), as_vec(&doc["x"]));
            assert!(gamma < 0.0);
            assert!((alpha - gamma * beta).abs() < 1e-9, "{scenario}/{foot}");
            let d_norm = d.iter().map(|a| a * a).sum::<f64>().sqrt();
            assert!(d_norm < 1e-12 || (d_norm - 1.0).abs() < 1e-12);
            for k in 0..3 {
                assert!((x[k] - beta * d[k]).abs() < 1e-9, "{scenario}/{foot}");
            }
            match status {
                "solved" => {
                    let (dx, dd) = (as_mat(&doc["D_x"]), as_vec(&doc["d_x"]));
                    assert_eq!(dx.len(), dd.len());
                    assert!(dx.len() >= 70);
                    for (row, c) in dx.iter().zip(&dd) {
                        let value: f64 = row.iter().zip(&x).map(|(a, b)| a * b).sum::<f64>() + c;
                        assert!(value >= -1e-9, "{scenario}/{foot}: row value {value}");
                    }
                }
                "infeasible" => {
                    let worst = &doc["worst_violation"];
                    assert!(worst["violation"].as_f64().expect("violation") < 0.0);
                    assert!(worst["foot"].is_string() && worst["phase"].is_string());
                }
                other => panic!("unexpected status {other}"),
            }
        }
    }
}

/// Lowering every friction coefficient far below what holds the robot on a 1 rad slope
/// must give a typed infeasible answer, not a plan.
#[test]
fn plan_reports_infeasible_step() {
    let text = std::fs::read_to_string(asset("assets/steps/flat_slope_AR.json")).expect("step");
    let mut doc: Value = serde_json::from_str(&text).expect("json");
    for foot in doc["feet"].as_array_mut().expect("feet") {
        foot["mu"] = Value::from(0.05);
        foot["f_m"] = Value::from(1.0);
    }
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("slippery.json");
    std::fs::write(&path, doc.to_string()).expect("write");
    let out = plan_json(&path);
    assert_eq!(out["status"], "infeasible", "{out}");
}

#[test]
fn plan_unknown_key_is_an_error_naming_the_key() {
    let text = std::fs::read_to_string(asset("assets/steps/flat_slope_AR.json")).expect("step");
    let mut doc: Value = serde_json::from_str(&text).expect("json");
    doc["swing_foot_typo"] = Value::from("AR");
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("typo.json");
    std::fs::write(&path, doc.to_string()).expect("write");
    let err = stderr_of_failure(bench().arg("plan").arg("--input").arg(&path));
    assert!(err.contains("swing_foot_typo"), "{err}");
}

/// Recursively compares two JSON documents, numbers to `tol` (absolute).
fn assert_json_close(a: &Value, b: &Value, tol: f64, at: &str) {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().expect("f64"), y.as_f64().expect("f64"));
            assert!((x - y).abs() <= tol, "{at}: {x} vs {y}");
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{at}: lengths");
            for (k, (u, v)) in x.iter().zip(y).enumerate() {
                assert_json_close(u, v, tol, &format!("{at}[{k}]"));
            }
        }
        (Value::Object(x), Value::Object(y)) => {
            let keys = |m: &serde_json::Map<String, Value>| m.keys().cloned().collect::<Vec<_>>();
            assert_eq!(keys(x), keys(y), "{at}: keys");
            for (k, u) in x {
                assert_json_close(u, &y[k], tol, &format!("{at}.{k}"));
            }
        }
        _ => assert_eq!(a, b, "{at}"),
    }
}

/// The committed step problems (`assets/steps/*.json`, read by the planner's scenario tests)
/// are exactly what `slip-bench steps` writes from the simulator's settled state: the fixtures
/// are reproducible, not hand-edited. Regenerate them with
/// `cargo run --release -p slip-bench -- steps --scenario <flat-slope|hexagonal>`.
#[test]
fn steps_regenerates_the_committed_step_problems() {
    let dir = tempfile::tempdir().expect("temp dir");
    for (scenario, prefix) in [("flat-slope", "flat_slope"), ("hexagonal", "hexagonal")] {
        let text = stdout_of(
            bench()
                .arg("steps")
                .arg("--scenario")
                .arg(scenario)
                .arg("--urdf")
                .arg(asset("assets/magneto.urdf"))
                .arg("--out-dir")
                .arg(dir.path()),
        );
        // every paper step is feasible for the paper's planner
        assert_eq!(text.matches(": solved").count(), 4, "{text}");
        for foot in ["AR", "BL", "BR", "AL"] {
            let name = format!("{prefix}_{foot}.json");
            let read = |p: PathBuf| -> Value {
                serde_json::from_str(&std::fs::read_to_string(&p).expect("step file"))
                    .expect("json")
            };
            let ours = read(dir.path().join(&name));
            let committed = read(asset(&format!("assets/steps/{name}")));
            assert_json_close(&ours, &committed, 1e-9, &name);
        }
    }
}

#[test]
fn steps_rejects_a_bad_settle_time() {
    let err = stderr_of_failure(
        bench()
            .arg("steps")
            .arg("--scenario")
            .arg("hexagonal")
            .arg("--urdf")
            .arg(asset("assets/magneto.urdf"))
            .arg("--settle")
            .arg("NaN")
            .arg("--out-dir")
            .arg(std::env::temp_dir()),
    );
    assert!(err.contains("--settle"), "{err}");
}
