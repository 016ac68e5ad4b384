//! End-to-end tests of `slip-bench table3` (the paper's Table 3 and Figure 5): the binary is
//! run as a user would run it, in `--quick` mode, and its JSON, markdown and SVG outputs are
//! checked.

use std::path::{Path, PathBuf};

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
    cmd.arg("table3")
        .arg("--urdf")
        .arg(asset("assets/magneto.urdf"));
    cmd
}

fn num(row: &Value, key: &str) -> f64 {
    row[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} is not a number in {row}"))
}

/// The fields the issue asks for, in every row.
const REQUIRED: [&str; 9] = [
    "structure",
    "foot",
    "ours_mean_us",
    "ours_median_us",
    "baseline_10ms_mean_us",
    "baseline_50ms_mean_us",
    "paper_ours_us",
    "paper_ponton_10ms_us",
    "paper_ponton_50ms_us",
];

fn check_svg(path: &Path) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(text.starts_with("<svg"), "{} is not an SVG", path.display());
    assert!(
        text.trim_end().ends_with("</svg>"),
        "{} is truncated",
        path.display()
    );
    assert!(text.contains("Figure 5"), "{}: no title", path.display());
    // 4 steps x (3 CoM components x 2 methods + 4 feet x ...): many curves
    assert!(
        text.matches("<polyline").count() > 100,
        "{}: too few curves",
        path.display()
    );
}

/// `table3 --quick`: eight rows in the paper's order, every row solved, our planner faster
/// than the baseline at both time steps on every row, the paper's numbers where the paper has
/// them (and `null` where it has not), the markdown table with the CPU, and both figures.
#[test]
fn table3_quick_is_solved_and_faster_than_the_baseline_on_every_row() {
    let dir = tempfile::tempdir().expect("temp dir");
    let json = dir.path().join("table3.json");
    let out = dir.path().join("out");
    let run = bench()
        .arg("--quick")
        .arg("--json")
        .arg(&json)
        .arg("--out")
        .arg(&out)
        .output()
        .expect("slip-bench runs");
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "table3 --quick failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&run.stderr)
    );

    let rows: Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("json written")).unwrap();
    let rows = rows.as_array().expect("a JSON array of rows");
    assert_eq!(rows.len(), 8);
    let order = ["AR", "BL", "BR", "AL"];
    for (k, row) in rows.iter().enumerate() {
        for key in REQUIRED {
            assert!(row.get(key).is_some(), "row {k}: missing {key}");
        }
        let structure = if k < 4 { "flat_slope" } else { "hexagonal" };
        let at = format!("{structure}/{}", order[k % 4]);
        assert_eq!(row["structure"], structure, "row {k}");
        assert_eq!(row["foot"], order[k % 4], "row {k}");
        for key in [
            "ours_status",
            "baseline_10ms_status",
            "baseline_50ms_status",
        ] {
            assert_eq!(row[key], "solved", "{at}: {key}");
        }
        assert_eq!(row["tries"], 10, "{at}: --quick takes 10 tries");
        let (mean, median, min) = (
            num(row, "ours_mean_us"),
            num(row, "ours_median_us"),
            num(row, "ours_min_us"),
        );
        assert!(min > 0.0 && min <= median && min <= mean, "{at}: {row}");
        for key in ["baseline_10ms_mean_us", "baseline_50ms_mean_us"] {
            assert!(
                mean < num(row, key),
                "{at}: ours {mean} us is not faster than {key} {} us",
                num(row, key)
            );
        }
        // the finer transcription has about five times the variables
        assert!(num(row, "baseline_10ms_variables") > 4.0 * num(row, "baseline_50ms_variables"));
        assert!(
            (num(row, "ratio_50ms") - num(row, "baseline_50ms_mean_us") / mean).abs()
                < 1e-6 * num(row, "ratio_50ms")
        );
        // the paper's Table 3 (us): proposed 52-59, Ponton dt 50 ms 295-379 ms
        let paper = num(row, "paper_ours_us");
        assert!((52.0..60.0).contains(&paper), "{at}: {paper}");
        assert!(
            (295e3..380e3).contains(&num(row, "paper_ponton_50ms_us")),
            "{at}"
        );
        if structure == "flat_slope" {
            assert!(
                (2.2e6..2.41e6).contains(&num(row, "paper_ponton_10ms_us")),
                "{at}"
            );
        } else {
            assert!(
                row["paper_ponton_10ms_us"].is_null(),
                "{at}: not in the paper"
            );
        }
        // docs/planner.md section 4: only flat-slope BR and the column's bottom steps move
        let moves = matches!(
            at.as_str(),
            "flat_slope/BR" | "hexagonal/AR" | "hexagonal/AL"
        );
        assert_eq!(num(row, "ours_alpha") > 0.1, moves, "{at}: alpha");
    }

    let md = std::fs::read_to_string(out.join("table3.md")).expect("table3.md written");
    assert!(stdout.contains(md.trim()), "the markdown is printed");
    assert!(md.contains("Measured on **"), "{md}");
    if let Some(name) = std::fs::read_to_string("/proc/cpuinfo").ok().and_then(|s| {
        s.lines()
            .find_map(|l| l.strip_prefix("model name").and_then(|v| v.split_once(':')))
            .map(|(_, v)| v.trim().to_string())
    }) {
        assert!(md.contains(&name), "the CPU {name} is not named:\n{md}");
    }
    let table_rows = md
        .lines()
        .filter(|l| l.starts_with("| flat slope") || l.starts_with("| hexagonal"))
        .count();
    assert_eq!(table_rows, 8, "{md}");
    for name in ["figure5_flat_slope.svg", "figure5_hexagonal.svg"] {
        check_svg(&out.join(name));
        assert!(md.contains(name), "{name} is not linked");
    }
}

fn stderr_of_failure(cmd: &mut Command) -> String {
    let out = cmd.output().expect("slip-bench runs");
    assert!(!out.status.success(), "slip-bench should have failed");
    let err = String::from_utf8(out.stderr).expect("utf-8 output");
    assert!(!err.contains("panicked"), "a panic, not an error:\n{err}");
    err
}

#[test]
fn table3_bad_flags_give_clear_errors() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("out");
    let err = stderr_of_failure(bench().args(["--tries", "0"]).arg("--out").arg(&out));
    assert!(err.contains("--tries") && err.contains('0'), "{err}");
    let err = stderr_of_failure(
        bench()
            .args(["--baseline-tries", "many"])
            .arg("--out")
            .arg(&out),
    );
    assert!(
        err.contains("--baseline-tries") && err.contains("many"),
        "{err}"
    );
    let err = stderr_of_failure(bench().arg("--settle=-1").arg("--out").arg(&out));
    assert!(err.contains("--settle"), "{err}");
    assert!(
        !out.exists(),
        "nothing is written before the inputs are checked"
    );
    let err = stderr_of_failure(bench().arg("--no-such-flag"));
    assert!(err.contains("--no-such-flag"), "{err}");
    let missing = dir.path().join("missing.urdf");
    let err = stderr_of_failure(
        Command::cargo_bin("slip-bench")
            .unwrap()
            .arg("table3")
            .arg("--urdf")
            .arg(&missing)
            .arg("--out")
            .arg(&out),
    );
    assert!(err.contains("missing.urdf"), "{err}");
    // --out is an existing file
    let file = dir.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let err = stderr_of_failure(
        bench()
            .args(["--tries", "1", "--baseline-tries", "1", "--out"])
            .arg(&file),
    );
    assert!(
        err.contains("output directory") && err.contains("a-file"),
        "{err}"
    );
}
