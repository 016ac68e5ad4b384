//! `slip-bench sweep` and `sweep merge` as a user (or a cluster) runs them (issue 13):
//! - `--quick`: the CSV is byte-identical for `--jobs 1` and `--jobs 2`, the per-cell success
//!   rates and slip distances are those of the episodes, the report states `both` against
//!   `none` as the episodes have it (the comparison itself is measured and printed, not
//!   asserted: issue 13 asks to report it);
//! - every input and every `climb --json` field is a column, and `climb` with an episode's
//!   inputs reproduces its row;
//! - N shards merged equal the unsharded run byte for byte, also through the shell loop of
//!   `deploy/local/run-shards.sh`; the merge refuses a missing, duplicated, foreign,
//!   truncated or edited shard with a clear error;
//! - bad flags are clean errors;
//! - the deploy recipes only use flags the binary knows.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use assert_cmd::Command;
use serde_json::Value;

fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn bench() -> Command {
    let mut cmd = Command::cargo_bin("slip-bench").expect("the slip-bench binary is built");
    cmd.env_remove("RUST_BACKTRACE");
    cmd
}

fn fails(cmd: &mut Command) -> String {
    let out = cmd.output().expect("slip-bench runs");
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!out.status.success(), "should have failed; stderr: {err}");
    assert!(
        !err.contains("panicked"),
        "a panic is not an error message: {err}"
    );
    err
}

fn succeeds(cmd: &mut Command) -> String {
    let out = cmd.output().expect("slip-bench runs");
    assert!(
        out.status.success(),
        "slip-bench failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8")
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The CSV part of an episode file: header and rows as maps column -> value.
fn episodes(path: &Path) -> Vec<BTreeMap<String, String>> {
    let text = String::from_utf8(read(path)).unwrap();
    let body: String = text
        .lines()
        .skip_while(|l| l.starts_with('#'))
        .map(|l| format!("{l}\n"))
        .collect();
    let mut r = csv::Reader::from_reader(body.as_bytes());
    let cols: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            cols.iter()
                .cloned()
                .zip(rec.iter().map(String::from))
                .collect()
        })
        .collect()
}

fn cells(path: &Path) -> Vec<BTreeMap<String, String>> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let cols: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    r.records()
        .map(|rec| {
            cols.iter()
                .cloned()
                .zip(rec.unwrap().iter().map(String::from))
                .collect()
        })
        .collect()
}

fn num(s: &str) -> f64 {
    s.parse()
        .unwrap_or_else(|_| panic!("{s:?} is not a number"))
}

const CONTROLLERS: [&str; 5] = ["none", "estimation", "weights", "both", "weights-authors"];

#[test]
fn quick_sweep_is_independent_of_the_job_count_and_its_rates_are_the_episodes() {
    let tmp = tempfile::tempdir().unwrap();
    let (d1, d2) = (tmp.path().join("j1"), tmp.path().join("j2"));
    for (d, j) in [(&d1, "1"), (&d2, "2")] {
        succeeds(
            bench()
                .args(["sweep", "--quick", "--jobs", j, "--out"])
                .arg(d),
        );
    }
    for f in ["episodes.csv", "cells.csv", "report.md"] {
        assert!(
            read(&d1.join(f)) == read(&d2.join(f)),
            "{f} differs between --jobs 1 and --jobs 2"
        );
    }
    let rows = episodes(&d1.join("episodes.csv"));
    assert_eq!(
        rows.len(),
        9 * CONTROLLERS.len(),
        "3 x 3 cells x 5 controllers"
    );
    for (e, r) in rows.iter().enumerate() {
        assert_eq!(num(&r["episode"]) as usize, e, "rows in episode order");
        assert_eq!(r["steps_planned"], "2");
        assert_eq!(r["error"], "", "episode {e} failed to run");
        let success = r["steps_completed"] == r["steps_planned"]
            && r["contact_loss_count"] == "0"
            && r["fell"] == "0";
        assert_eq!(r["success"], if success { "1" } else { "0" }, "episode {e}");
        // The poor foot (AR in slope-unknown) carries the cell's values.
        assert_eq!(r["poor_foot"], "AR");
        assert_eq!(r["AR_true_mu"], r["poor_mu"]);
        assert_eq!(r["AR_true_fm_n"], r["poor_fm_n"]);
    }
    // The quick grid: 0.15, 0.375, 0.6 x 5, 37.5, 70 N.
    let mus: std::collections::BTreeSet<&str> =
        rows.iter().map(|r| r["poor_mu"].as_str()).collect();
    assert_eq!(
        mus.into_iter().collect::<Vec<_>>(),
        ["0.150000", "0.375000", "0.600000"]
    );
    // The instances are shared by the controllers of a cell.
    for chunk in rows.chunks(CONTROLLERS.len()) {
        for r in chunk {
            assert_eq!(r["seed"], chunk[0]["seed"]);
            assert_eq!(r["BL_true_mu"], chunk[0]["BL_true_mu"]);
        }
        let ctl: Vec<&str> = chunk.iter().map(|r| r["controller"].as_str()).collect();
        assert_eq!(ctl, CONTROLLERS);
    }
    // cells.csv is the episodes' aggregate.
    let agg = cells(&d1.join("cells.csv"));
    assert_eq!(agg.len(), rows.len());
    let mut rate: BTreeMap<(String, String), f64> = BTreeMap::new();
    for c in &agg {
        let mine: Vec<&BTreeMap<String, String>> = rows
            .iter()
            .filter(|r| r["controller"] == c["controller"] && r["cell"] == c["cell"])
            .collect();
        assert_eq!(mine.len().to_string(), c["episodes"]);
        let ok = mine.iter().filter(|r| r["success"] == "1").count();
        assert_eq!(ok.to_string(), c["successes"]);
        let r_expected = ok as f64 / mine.len() as f64;
        assert!((num(&c["success_rate"]) - r_expected).abs() < 1e-9);
        let slip = mine
            .iter()
            .map(|r| num(&r["AR_slip_distance_m"]))
            .sum::<f64>()
            / mine.len() as f64;
        assert!((num(&c["mean_slip_distance_m"]) - slip).abs() < 1e-9);
        rate.insert((c["controller"].clone(), c["cell"].clone()), r_expected);
    }
    // `both` against `none`: measured and reported, and the report says what the data say.
    let mut lower = Vec::new();
    for cell in 0..9 {
        let k = |c: &str| rate[&(c.to_string(), cell.to_string())];
        eprintln!(
            "cell {cell}: success rate none {:.2}, both {:.2}",
            k("none"),
            k("both")
        );
        if k("both") < k("none") {
            lower.push(cell);
        }
    }
    let report = String::from_utf8(read(&d1.join("report.md"))).unwrap();
    assert!(
        report.contains(&format!("`both` < `none` in {} of 9 cells", lower.len())),
        "the report misstates both vs none ({lower:?}):\n{report}"
    );
    if !lower.is_empty() {
        eprintln!("measured: `both` is below `none` in cells {lower:?} (reported, not asserted)");
    }
    assert!(report.contains("## Success boundaries"));
    for c in CONTROLLERS {
        let svg = String::from_utf8(read(&d1.join(format!("map_{c}.svg")))).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.contains("success rate"),
            "map_{c}.svg"
        );
        assert!(report.contains(&format!("map_{c}.svg")));
        if c != "none" {
            assert!(d1.join(format!("diff_{c}.svg")).is_file(), "diff_{c}.svg");
        }
    }
    assert!(!d1.join("diff_none.svg").exists());
}

/// A small sweep (2 x 2 cells, 1 step, two controllers: 8 episodes).
const SMALL: [&str; 8] = [
    "--mu",
    "0.2,0.5",
    "--fm",
    "10,60",
    "--steps",
    "1",
    "--controllers",
    "none,both",
];

fn small_sweep(out: &Path, extra: &[&str]) -> String {
    succeeds(
        bench()
            .arg("sweep")
            .args(SMALL)
            .args(extra)
            .arg("--out")
            .arg(out),
    )
}

#[test]
fn every_input_and_summary_field_is_a_column_and_climb_reproduces_a_row() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path().join("one");
    succeeds(
        bench()
            .args([
                "sweep",
                "--mu",
                "0.3",
                "--fm",
                "20",
                "--steps",
                "1",
                "--controllers",
                "both",
            ])
            .args(["--seed", "5", "--out"])
            .arg(&d),
    );
    let rows = episodes(&d.join("episodes.csv"));
    assert_eq!(rows.len(), 1);
    let row = &rows[0];
    // climb with the row's inputs.
    let mut cmd = bench();
    cmd.args(["climb", "--controller", "both", "--steps", "1", "--seed"])
        .arg(&row["seed"]);
    for f in ["AL", "AR", "BL", "BR"] {
        cmd.arg("--true-contact").arg(format!(
            "{f}={},{}",
            row[&format!("{f}_true_mu")],
            row[&format!("{f}_true_fm_n")]
        ));
    }
    let json = tmp.path().join("climb.json");
    cmd.arg("--out")
        .arg(tmp.path().join("climb"))
        .arg("--json")
        .arg(&json);
    succeeds(&mut cmd);
    let s: Vec<Value> = serde_json::from_slice(&read(&json)).unwrap();
    let s = &s[0];
    let timing = String::from_utf8(read(&d.join("timing.csv"))).unwrap();
    let timing_cols: Vec<&str> = timing.lines().next().unwrap().split(',').collect();
    let close = |csv: &str, v: &Value, what: &str| {
        let v = v
            .as_f64()
            .unwrap_or_else(|| panic!("{what} is not a number: {v}"));
        assert!(
            (num(csv) - v).abs() <= 1e-9 * v.abs().max(1.0),
            "{what}: CSV {csv} vs climb {v}"
        );
    };
    for (key, v) in s.as_object().unwrap() {
        match key.as_str() {
            "wall_time_s" | "realtime_factor" => {
                assert!(timing_cols.contains(&key.as_str()), "{key} in timing.csv")
            }
            "feet" => {
                for (foot, fields) in v.as_object().unwrap() {
                    for (k, fv) in fields.as_object().unwrap() {
                        let col = format!("{foot}_{k}");
                        let csv = row.get(&col).unwrap_or_else(|| panic!("no column {col}"));
                        if fv.is_null() {
                            assert_eq!(csv, "", "{col}");
                        } else {
                            close(csv, fv, &col);
                        }
                    }
                }
            }
            "contact_loss" => {
                let n = v.as_array().unwrap().len();
                assert_eq!(row["contact_loss_count"], n.to_string());
            }
            "fell" => assert_eq!(row["fell"], if v.as_bool().unwrap() { "1" } else { "0" }),
            "controller" | "structure" => assert_eq!(row[key.as_str()], v.as_str().unwrap()),
            "seed" | "steps_planned" | "steps_completed" => {
                assert_eq!(row[key.as_str()], v.to_string(), "{key}")
            }
            "sim_time_s" => close(&row["sim_time_s"], v, key),
            other => panic!("summary field {other:?} is not in the sweep CSV"),
        }
    }
}

#[test]
fn shards_merged_equal_the_unsharded_run_and_bad_merges_are_clear_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("whole");
    small_sweep(&whole, &["--jobs", "2"]);
    let shards = tmp.path().join("shards");
    for i in 1..=3 {
        small_sweep(&shards, &["--jobs", "1", "--shard", &format!("{i}/3")]);
    }
    for i in 1..=3 {
        let text = String::from_utf8(read(&shards.join(format!("shard-{i}-of-3.csv")))).unwrap();
        assert!(text.contains(&format!("# shard: {i}/3")));
        assert!(text.lines().nth(1).unwrap().starts_with("# sweep_id: "));
    }
    let merged = tmp.path().join("merged");
    succeeds(
        bench()
            .args(["sweep", "merge"])
            .arg(&shards)
            .arg("--out")
            .arg(&merged),
    );
    for f in [
        "episodes.csv",
        "cells.csv",
        "report.md",
        "map_none.svg",
        "map_both.svg",
        "diff_both.svg",
    ] {
        assert!(
            read(&whole.join(f)) == read(&merged.join(f)),
            "{f}: merged shards differ from the unsharded run"
        );
    }

    // A missing shard.
    let partial = tmp.path().join("partial");
    std::fs::create_dir_all(&partial).unwrap();
    for i in [1, 3] {
        let f = format!("shard-{i}-of-3.csv");
        std::fs::copy(shards.join(&f), partial.join(&f)).unwrap();
    }
    let err = fails(bench().args(["sweep", "merge"]).arg(&partial));
    assert!(err.contains("missing shard 2/3"), "{err}");

    // A duplicated shard (the same slice in two directories).
    let again = tmp.path().join("again");
    std::fs::create_dir_all(&again).unwrap();
    std::fs::copy(
        shards.join("shard-2-of-3.csv"),
        again.join("shard-2-of-3.csv"),
    )
    .unwrap();
    let err = fails(bench().args(["sweep", "merge"]).arg(&shards).arg(&again));
    assert!(err.contains("shard 2/3 is given twice"), "{err}");

    // A shard of another sweep (a 1 x 1 grid of one controller: its shard 3/3 holds none of
    // its single episode, so this runs nothing).
    let other = tmp.path().join("other");
    succeeds(
        bench()
            .args([
                "sweep",
                "--mu",
                "0.2",
                "--fm",
                "10",
                "--steps",
                "1",
                "--controllers",
                "none",
            ])
            .args(["--shard", "3/3", "--out"])
            .arg(&other),
    );
    let err = fails(
        bench()
            .args(["sweep", "merge"])
            .arg(shards.join("shard-1-of-3.csv"))
            .arg(shards.join("shard-2-of-3.csv"))
            .arg(other.join("shard-3-of-3.csv")),
    );
    assert!(
        err.contains("from another sweep") && err.contains("controllers"),
        "{err}"
    );

    // A truncated shard (the last row lost).
    let cut = tmp.path().join("cut");
    std::fs::create_dir_all(&cut).unwrap();
    let text = String::from_utf8(read(&shards.join("shard-1-of-3.csv"))).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines.pop();
    std::fs::write(cut.join("shard-1-of-3.csv"), lines.join("\n") + "\n").unwrap();
    let err = fails(bench().args(["sweep", "merge"]).arg(&cut));
    assert!(err.contains("truncated"), "{err}");

    // An edited header, a file that is not a sweep CSV, an empty directory, no such path.
    let edited = tmp.path().join("edited.csv");
    std::fs::write(&edited, text.replace("\"seed\":", "\"seed\":1")).unwrap();
    let err = fails(bench().args(["sweep", "merge"]).arg(&edited));
    assert!(err.contains("does not match its inputs"), "{err}");
    let stranger = tmp.path().join("stranger.csv");
    std::fs::write(&stranger, "a,b\n1,2\n").unwrap();
    let err = fails(bench().args(["sweep", "merge"]).arg(&stranger));
    assert!(err.contains("not a sweep episode CSV"), "{err}");
    let empty = tmp.path().join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let err = fails(bench().args(["sweep", "merge"]).arg(&empty));
    assert!(err.contains("no shard files"), "{err}");
    let err = fails(
        bench()
            .args(["sweep", "merge"])
            .arg(tmp.path().join("nowhere")),
    );
    assert!(err.contains("no such file or directory"), "{err}");
}

#[test]
fn the_shell_loop_of_deploy_runs_the_shards_and_merges_them() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("whole");
    small_sweep(&whole, &[]);
    let out = tmp.path().join("loop");
    let bin = assert_cmd::cargo::cargo_bin("slip-bench");
    let status = std::process::Command::new("bash")
        .arg(repo("deploy/local/run-shards.sh"))
        .arg("4")
        .arg(&out)
        .args(SMALL)
        .env("SLIP_BENCH", &bin)
        .env("PARALLEL", "2")
        .current_dir(repo(""))
        .output()
        .expect("bash runs");
    assert!(
        status.status.success(),
        "run-shards.sh failed: {}{}",
        String::from_utf8_lossy(&status.stdout),
        String::from_utf8_lossy(&status.stderr)
    );
    for i in 1..=4 {
        assert!(out.join(format!("shards/shard-{i}-of-4.csv")).is_file());
    }
    assert!(read(&whole.join("episodes.csv")) == read(&out.join("episodes.csv")));
    assert!(read(&whole.join("report.md")) == read(&out.join("report.md")));
}

#[test]
fn bad_flags_are_clean_errors() {
    for (args, needle) in [
        (vec!["--mu", ""], "empty grid"),
        (vec!["--mu", "0.1:0.5:0"], "empty grid"),
        (vec!["--mu=-0.1,0.2"], "out of range"),
        (vec!["--mu", "0"], "out of range"),
        (vec!["--mu", "0.3,0.2"], "increase"),
        (vec!["--mu", "a,b"], "not a number"),
        (vec!["--fm=-5,10"], "out of range"),
        (vec!["--shard", "3/2"], "between 1 and N"),
        (vec!["--shard", "0/2"], "between 1 and N"),
        (vec!["--shard", "2"], "expected I/N"),
        (vec!["--shard", "1/0"], "at least 1"),
        (vec!["--poor-foot", "XX"], "unknown foot"),
        (vec!["--controllers", "none,foo"], "unknown controller"),
        (vec!["--controllers", "none,none"], "twice"),
        (vec!["--jobs", "0"], "jobs"),
        (vec!["--steps", "0"], "at least 1"),
        (vec!["--perturb", "1.5"], "[0, 1)"),
        (vec!["--scenario", "no/such.toml"], "cannot read"),
    ] {
        let err = fails(bench().arg("sweep").args(&args));
        assert!(
            err.contains(needle),
            "{args:?}: expected {needle:?} in {err}"
        );
    }
    let err = fails(bench().args(["sweep", "merge"]));
    assert!(err.contains("DIR"), "{err}");
}

/// The flags of every `slip-bench sweep` invocation in `deploy/` and `docs/sweep.md`: a line
/// with `sweep` after `slip-bench`, `$SLIP_BENCH` or `$bin`; `(file, is merge, flags)`.
fn invocations() -> Vec<(PathBuf, bool, Vec<String>)> {
    let mut files = vec![repo("docs/sweep.md")];
    for d in ["deploy/local", "deploy/slurm", "deploy/k8s"] {
        for e in std::fs::read_dir(repo(d)).unwrap() {
            files.push(e.unwrap().path());
        }
    }
    let mut out = Vec::new();
    for f in files {
        let text = String::from_utf8(read(&f)).unwrap().replace("\\\n", " ");
        for line in text.lines() {
            let tokens: Vec<&str> = line
                .split(|c: char| c.is_whitespace() || "\"',[]`".contains(c))
                .filter(|t| !t.is_empty())
                .collect();
            let Some(i) = (1..tokens.len()).find(|&i| {
                tokens[i] == "sweep"
                    && (tokens[i - 1].ends_with("slip-bench")
                        || ["$SLIP_BENCH", "$bin"].contains(&tokens[i - 1]))
            }) else {
                continue;
            };
            let merge = tokens.get(i + 1) == Some(&"merge");
            let flags = tokens[i..]
                .iter()
                .filter(|t| t.starts_with("--"))
                .map(|t| {
                    t.split('=')
                        .next()
                        .unwrap_or(t)
                        .trim_end_matches([')', ';', '.', ':'])
                        .to_string()
                })
                .collect();
            out.push((f.clone(), merge, flags));
        }
    }
    out
}

#[test]
fn the_deploy_recipes_use_only_flags_the_binary_knows() {
    let help = succeeds(bench().args(["sweep", "--help"]));
    let merge_help = succeeds(bench().args(["sweep", "merge", "--help"]));
    let found = invocations();
    assert!(found.len() >= 5, "invocations found: {found:?}");
    for (f, merge, flags) in found {
        for flag in flags {
            let h = if merge { &merge_help } else { &help };
            assert!(
                h.contains(&format!("{flag} ")) || h.contains(&format!("{flag}\n")),
                "{}: `slip-bench sweep{}` has no flag {flag}",
                f.display(),
                if merge { " merge" } else { "" }
            );
        }
    }
    for script in [
        "deploy/local/run-shards.sh",
        "deploy/slurm/submit.sh",
        "deploy/slurm/sweep.sbatch",
        "deploy/slurm/merge.sbatch",
        "deploy/k8s/run.sh",
    ] {
        let out = std::process::Command::new("bash")
            .arg("-n")
            .arg(repo(script))
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{script}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}
