//! `slip-bench replay` and `climb --replay` (issue 14): the page's embedded data against the
//! run's CSV files and the model, the page is self-contained, and bad input gives errors that
//! name the file. The browser test is `replay_browser.rs`.

// Monogram names (`X`: a pose), docs/conventions.md.
#![allow(non_snake_case)]

mod replay_support;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use magneto_model::nalgebra::{DVector, Quaternion, UnitQuaternion};
use magneto_model::{Data, Model};
use replay_support::{asset, bench, embedded_data, quick_run_with_replay};
use serde_json::Value;

/// One quick run of the four controllers with its replay, shared by the tests of this file.
fn quick() -> &'static (tempfile::TempDir, PathBuf) {
    static RUN: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    RUN.get_or_init(|| {
        let dir = tempfile::tempdir().expect("tempdir");
        let page = quick_run_with_replay(dir.path());
        (dir, page)
    })
}

fn nums(v: &Value) -> Vec<Option<f64>> {
    v.as_array()
        .expect("an array")
        .iter()
        .map(Value::as_f64)
        .collect()
}

fn f(v: &Value) -> f64 {
    v.as_f64().expect("a number")
}

/// `replay.csv` as header -> column of strings.
struct Csv {
    cols: HashMap<String, Vec<String>>,
    rows: usize,
}

impl Csv {
    fn read(path: &Path) -> Self {
        let mut r = csv::Reader::from_path(path).expect("the CSV opens");
        let headers: Vec<String> = r
            .headers()
            .expect("header")
            .iter()
            .map(String::from)
            .collect();
        let mut cols: HashMap<String, Vec<String>> =
            headers.iter().map(|h| (h.clone(), Vec::new())).collect();
        let mut rows = 0;
        for rec in r.records() {
            let rec = rec.expect("a CSV row");
            for (h, x) in headers.iter().zip(rec.iter()) {
                cols.get_mut(h).expect("column").push(x.to_string());
            }
            rows += 1;
        }
        Self { cols, rows }
    }
    fn s(&self, col: &str, row: usize) -> &str {
        &self
            .cols
            .get(col)
            .unwrap_or_else(|| panic!("no column {col}"))[row]
    }
    fn x(&self, col: &str, row: usize) -> f64 {
        let s = self.s(col, row);
        if s.is_empty() {
            f64::NAN
        } else {
            s.parse().unwrap_or_else(|_| panic!("{col}: {s}"))
        }
    }
}

/// The value of a step track `{t, v}` at `t`.
fn step_at(track: &Value, t: f64) -> Value {
    let ts = nums(&track["t"]);
    let i = ts.iter().rposition(|x| x.expect("time") <= t).unwrap_or(0);
    track["v"][i].clone()
}

fn close(a: Option<f64>, b: f64, tol: f64) -> bool {
    match a {
        Some(a) => (a - b).abs() <= tol,
        None => !b.is_finite(),
    }
}

#[test]
fn embedded_data_matches_the_csv_at_sampled_times() {
    let (dir, page) = quick();
    let html = std::fs::read_to_string(page).expect("the page reads");
    let doc = embedded_data(&html);
    assert_eq!(doc["format"], "slip-bench-replay/1");
    let model = Model::from_urdf_file(asset("assets/magneto.urdf")).expect("magneto");
    let mut data = Data::new(&model);
    let runs = doc["runs"].as_array().expect("runs");
    let names: Vec<&str> = runs
        .iter()
        .map(|r| r["controller"].as_str().expect("name"))
        .collect();
    assert_eq!(names, ["none", "estimation", "weights", "both"]);
    let bodies = doc["robot"]["bodies"].as_array().expect("bodies");
    let pads = doc["robot"]["pads"].as_array().expect("pads");
    // The body of each track, by its link name.
    let joint_of: Vec<usize> = bodies
        .iter()
        .map(|b| {
            let link = b["name"].as_str().expect("link");
            model
                .joints
                .iter()
                .position(|j| j.link == link)
                .expect("a body per joint link")
        })
        .collect();
    let mut checked = 0;
    for run in runs {
        let name = run["controller"].as_str().expect("name");
        let csv = Csv::read(&dir.path().join(name).join("replay.csv"));
        assert_eq!(run["rows"].as_u64(), Some(csv.rows as u64), "{name}: rows");
        let t_csv: Vec<f64> = (0..csv.rows).map(|i| csv.x("t_s", i)).collect();
        let t = nums(&run["t"]);
        // Decimated to the display rate: 250 Hz rows, every 4th (62.5 fps) and the last.
        assert_eq!(
            t.len(),
            (csv.rows - 1) / 4 + 1 + usize::from((csv.rows - 1) % 4 != 0),
            "{name}"
        );
        assert_eq!(t.last().copied().flatten(), t_csv.last().copied());
        for (k, tk) in t.iter().enumerate() {
            let tk = tk.expect("time");
            let row = t_csv
                .iter()
                .position(|&x| (x - tk).abs() < 1e-9)
                .expect("a CSV time");
            if k % 5 != 0 && k + 1 != t.len() {
                continue;
            }
            // The configuration of that row, through forward kinematics, is every body's pose.
            let mut q = DVector::zeros(model.nq);
            for (i, c) in [
                "base_x_m", "base_y_m", "base_z_m", "base_qx", "base_qy", "base_qz", "base_qw",
            ]
            .iter()
            .enumerate()
            {
                q[i] = csv.x(c, row);
            }
            for j in model.joints.iter().filter(|j| j.nq == 1) {
                q[j.idx_q] = csv.x(&format!("{}_rad", j.name), row);
            }
            magneto_model::forward_kinematics(&model, &mut data, &q).expect("fk");
            for (b, body) in run["bodies"].as_array().expect("bodies").iter().enumerate() {
                let X = &data.oMi[joint_of[b]];
                let p = nums(&body["p"]);
                let qv = nums(&body["q"]);
                for a in 0..3 {
                    assert!(
                        close(p[3 * k + a], X.translation[a], 6e-5),
                        "{name} t={tk} body {b} p"
                    );
                }
                let qe = UnitQuaternion::from_quaternion(Quaternion::new(
                    qv[4 * k + 3].expect("w"),
                    qv[4 * k].expect("x"),
                    qv[4 * k + 1].expect("y"),
                    qv[4 * k + 2].expect("z"),
                ));
                let dot = qe.coords.dot(&X.quaternion().coords).abs();
                assert!(dot > 1.0 - 1e-8, "{name} t={tk} body {b} q: |dot| = {dot}");
            }
            for (key, prefix) in [("com_ref", "com_ref"), ("com", "com")] {
                let v = nums(&run[key]);
                for (a, ax) in ["x", "y", "z"].iter().enumerate() {
                    let want = csv.x(&format!("{prefix}_{ax}_m"), row);
                    assert!(close(v[3 * k + a], want, 6e-5), "{name} t={tk} {key}");
                }
            }
            for foot in run["feet"].as_array().expect("feet") {
                let fname = foot["foot"].as_str().expect("foot");
                let force = nums(&foot["force"]);
                for (a, ax) in ["x", "y", "z"].iter().enumerate() {
                    let want = csv.x(&format!("{fname}_f_{ax}_N"), row);
                    assert!(
                        close(force[3 * k + a], want, 0.006),
                        "{name} t={tk} {fname} f_{ax}"
                    );
                }
                let slip = nums(&foot["slip"]);
                assert!(close(
                    slip[k],
                    csv.x(&format!("{fname}_slip_speed_mps"), row),
                    6e-5
                ));
            }
            checked += 1;
        }
        // The step tracks hold at every row of the CSV, not only the displayed ones.
        for (row, &tr) in t_csv.iter().enumerate() {
            for foot in run["feet"].as_array().expect("feet") {
                let fname = foot["foot"].as_str().expect("foot");
                assert_eq!(
                    step_at(&foot["state"], tr).as_str(),
                    Some(csv.s(&format!("{fname}_state"), row)),
                    "{name} t={tr} {fname} state"
                );
                for (key, col, tol) in [
                    ("mu_believed", "mu_believed", 6e-5),
                    ("mu_true", "mu_true", 6e-5),
                    ("f_m_believed", "f_m_believed_N", 6e-4),
                    ("f_m_true", "f_m_true_N", 6e-4),
                ] {
                    let want = csv.x(&format!("{fname}_{col}"), row);
                    assert!(
                        close(step_at(&foot[key], tr).as_f64(), want, tol),
                        "{name} t={tr} {fname} {key}"
                    );
                }
            }
            let phase = run["phases"]
                .as_array()
                .expect("phases")
                .iter()
                .rev()
                .find(|p| f(&p["t0"]) <= tr)
                .expect("a phase");
            assert_eq!(
                phase["phase"].as_str(),
                Some(csv.s("phase", row)),
                "{name} t={tr}"
            );
            assert_eq!(
                phase["foot"].as_str(),
                Some(csv.s("moving_foot", row)),
                "{name} t={tr}"
            );
        }
        // Events and summary as written.
        let events = Csv::read(&dir.path().join(name).join("events.csv"));
        let ev = run["events"].as_array().expect("events");
        assert_eq!(ev.len(), events.rows, "{name}: events");
        for (i, e) in ev.iter().enumerate() {
            assert_eq!(f(&e["t"]), events.x("t_s", i));
            assert_eq!(e["event"].as_str(), Some(events.s("event", i)));
        }
        let summary: Value = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join(name).join("summary.json")).expect("summary"),
        )
        .expect("summary JSON");
        assert_eq!(run["summary"], summary);
    }
    assert!(checked >= 4 * 5, "{checked} sampled frames");
    assert_eq!(pads.len(), 4);
    assert_eq!(doc["poor_foot"], "AR");
}

#[test]
fn static_geometry_is_the_scene_and_the_model() {
    let (_, page) = quick();
    let doc = embedded_data(&std::fs::read_to_string(page).expect("page"));
    let scene = climb_sim::Scene::from_json_file(asset("assets/scenes/slope.json")).expect("scene");
    let panels = doc["scene"]["panels"].as_array().expect("panels");
    assert_eq!(panels.len(), scene.panels.len());
    for (p, want) in panels.iter().zip(&scene.panels) {
        assert_eq!(p["name"].as_str(), Some(want.name.as_str()));
        for (c, wc) in p["corners"]
            .as_array()
            .expect("corners")
            .iter()
            .zip(want.corners())
        {
            for a in 0..3 {
                assert!((f(&c[a]) - wc[a]).abs() < 1e-12);
            }
        }
        let n = want.normal();
        for a in 0..3 {
            assert!((f(&p["normal"][a]) - n[a]).abs() < 1e-12);
        }
    }
    let bodies = doc["robot"]["bodies"].as_array().expect("bodies");
    let links = bodies.iter().filter(|b| b["role"] == "link").count();
    // Per leg: coxa -> femur, femur -> tibia, tibia -> gimbal, gimbal -> pad.
    assert_eq!(links, 16);
    assert_eq!(bodies[0]["role"], "base");
    assert_eq!(bodies[0]["shapes"][0]["kind"], "box");
    for pad in doc["robot"]["pads"].as_array().expect("pads") {
        assert_eq!(f(&pad["radius"]), 0.025);
        let body = &bodies[pad["body"].as_u64().expect("index") as usize];
        assert!(
            body["name"]
                .as_str()
                .expect("name")
                .ends_with("_foot_link_3")
        );
    }
}

#[test]
fn the_page_is_one_self_contained_file() {
    let (_, page) = quick();
    let html = std::fs::read_to_string(page).expect("page");
    // Every script is inline: data, the three.js modules as text, the page's module.
    let tags: Vec<&str> = html
        .match_indices("<script")
        .map(|(i, _)| &html[i..i + html[i..].find('>').expect("tag end") + 1])
        .collect();
    assert_eq!(
        tags,
        [
            "<script>",
            r#"<script type="application/json" id="replay-data">"#,
            r#"<script type="text/plain" id="three-core">"#,
            r#"<script type="text/plain" id="three-module">"#,
            r#"<script type="text/plain" id="three-orbit">"#,
            r#"<script type="module">"#,
        ]
    );
    assert!(!html.contains("<link"), "no linked resources");
    assert!(!html.contains(" src=\""), "no src attributes");
    // The vendored three.js, byte for byte, with its version.
    let core = std::fs::read_to_string(asset("crates/slip-bench/vendor/three/three.core.min.js"))
        .expect("vendored");
    assert!(html.contains(&core));
    assert!(html.contains("three.js 0.185.0"));
    // Small: three.js (0.79 MB) plus the data of four 2-step runs.
    assert!(html.len() < 2_500_000, "{} bytes", html.len());
}

#[test]
fn replay_of_one_run_and_the_out_flag() {
    let (dir, _) = quick();
    let out = dir.path().join("weights-only.html");
    let o = bench()
        .args(["replay"])
        .arg(dir.path().join("weights"))
        .arg("--out")
        .arg(&out)
        .output()
        .expect("runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("weights-only.html") && stdout.contains("slope-unknown.toml"),
        "{stdout}"
    );
    let doc = embedded_data(&std::fs::read_to_string(&out).expect("page"));
    let runs = doc["runs"].as_array().expect("runs");
    assert_eq!(runs.len(), 1);
    assert_eq!(runs[0]["controller"], "weights");
}

/// A copy of the quick run's `none` directory with `edit` applied to its replay.csv.
fn broken_run(name: &str, edit: impl Fn(String) -> String) -> (tempfile::TempDir, PathBuf) {
    let (dir, _) = quick();
    let tmp = tempfile::tempdir().expect("tempdir");
    let run = tmp.path().join(name);
    std::fs::create_dir(&run).expect("mkdir");
    for file in ["replay.csv", "events.csv", "summary.json"] {
        std::fs::copy(dir.path().join("none").join(file), run.join(file)).expect("copy");
    }
    let text = std::fs::read_to_string(run.join("replay.csv")).expect("csv");
    std::fs::write(run.join("replay.csv"), edit(text)).expect("write");
    (tmp, run)
}

/// `csv` with the cell of data row `row` (0-based line index, the header is 0) in column
/// `col` replaced by `value`.
fn set_cell(csv: &str, row: usize, col: &str, value: &str) -> String {
    let mut lines: Vec<String> = csv.lines().map(String::from).collect();
    let c = lines[0]
        .split(',')
        .position(|h| h == col)
        .expect("the column");
    let mut cells: Vec<String> = lines[row].split(',').map(String::from).collect();
    cells[c] = value.into();
    lines[row] = cells.join(",");
    lines.join("\n") + "\n"
}

fn fails_with(args: &[&std::ffi::OsStr], needles: &[&str]) {
    let o = bench().args(args).output().expect("runs");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "expected a failure, got success");
    assert!(!err.contains("panicked"), "a panic: {err}");
    for n in needles {
        assert!(err.contains(n), "{n:?} not in: {err}");
    }
}

#[test]
fn bad_run_directories_are_errors_naming_the_file() {
    let os = |s: &str| std::ffi::OsString::from(s);
    let r = os("replay");
    // Missing directory.
    fails_with(
        &[&r, &os("/nonexistent/run")],
        &["/nonexistent/run", "does not exist"],
    );
    // A directory without replay.csv.
    let empty = tempfile::tempdir().expect("tempdir");
    fails_with(&[&r, empty.path().as_os_str()], &["no replay.csv"]);
    // A bad number: file, line and column.
    let (_t, run) = broken_run("bad-number", |s| set_cell(&s, 3, "base_x_m", "abc"));
    fails_with(
        &[&r, run.as_os_str()],
        &[
            "replay.csv",
            "line 4",
            "base_x_m",
            "\"abc\" is not a number",
        ],
    );
    // A missing column.
    let (_t, run) = broken_run("no-column", |s| {
        s.replacen("AR_femur_joint_rad", "AR_femur_rad", 1)
    });
    fails_with(
        &[&r, run.as_os_str()],
        &["replay.csv", "AR_femur_joint_rad"],
    );
    // An unknown state.
    let (_t, run) = broken_run("bad-state", |s| set_cell(&s, 2, "AL_state", "standing"));
    fails_with(
        &[&r, run.as_os_str()],
        &["replay.csv", "line 3", "unknown pad state \"standing\""],
    );
    // A ragged row.
    let (_t, run) = broken_run("ragged", |s| s + "0.5,hold\n");
    fails_with(&[&r, run.as_os_str()], &["replay.csv"]);
    // Only a header.
    let (_t, run) = broken_run("header-only", |s| {
        s.lines().next().expect("header").to_string() + "\n"
    });
    fails_with(&[&r, run.as_os_str()], &["replay.csv", "no data rows"]);
    // Times that go back.
    let (_t, run) = broken_run("time", |s| {
        let mut lines: Vec<String> = s.lines().map(String::from).collect();
        lines[3] = format!("0{}", &lines[3][lines[3].find(',').expect("comma")..]);
        lines.join("\n") + "\n"
    });
    fails_with(
        &[&r, run.as_os_str()],
        &["replay.csv", "line 4", "does not increase"],
    );
    // Malformed summary.json.
    let (_t, run) = broken_run("summary", |s| s);
    std::fs::write(run.join("summary.json"), "{ not json").expect("write");
    fails_with(
        &[
            &r,
            run.as_os_str(),
            &os("--scenario"),
            asset("assets/scenarios/slope-unknown.toml").as_os_str(),
        ],
        &["summary.json", "not valid JSON"],
    );
    // No way to tell the scenario.
    std::fs::remove_file(run.join("summary.json")).expect("rm");
    fails_with(&[&r, run.as_os_str()], &["--scenario"]);
    // A bad display rate.
    let (dir, _) = quick();
    fails_with(
        &[&r, dir.path().as_os_str(), &os("--fps"), &os("0")],
        &["--fps"],
    );
}
