//! `slip-bench all --quick` (issue 13): every study runs, in under 3 minutes, and its
//! `report.md` index links every sub-report (each link resolves to a file it wrote). Alone in
//! its binary so the time is not shared with other tests of this crate.

use std::path::PathBuf;
use std::time::Instant;

use assert_cmd::Command;

#[test]
fn all_quick_links_every_sub_report_in_under_three_minutes() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("all");
    let t = Instant::now();
    let run = Command::cargo_bin("slip-bench")
        .expect("the slip-bench binary is built")
        .args(["all", "--quick", "--out"])
        .arg(&out)
        .output()
        .expect("slip-bench runs");
    let wall = t.elapsed().as_secs_f64();
    assert!(
        run.status.success(),
        "slip-bench all --quick failed: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    eprintln!("slip-bench all --quick: {wall:.1} s");
    assert!(
        wall < 180.0,
        "slip-bench all --quick took {wall:.0} s (limit 180 s)"
    );
    let index = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(!index.contains("**failed**"), "{index}");
    let links: Vec<PathBuf> = index
        .split("](")
        .skip(1)
        .filter_map(|s| s.split(')').next())
        .map(|l| out.join(l))
        .collect();
    let scenarios: Vec<String> =
        std::fs::read_dir(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenarios"))
            .unwrap()
            .filter_map(|e| {
                let p = e.ok()?.path();
                if p.extension()? != "toml" {
                    return None;
                }
                Some(p.file_stem()?.to_string_lossy().to_string())
            })
            .collect();
    assert!(scenarios.len() >= 4);
    // table3, climb + estimate + weights per scenario, the sweep.
    assert_eq!(links.len(), 1 + 3 * scenarios.len() + 1, "{index}");
    for l in &links {
        assert!(
            l.is_file(),
            "the index links {} which does not exist",
            l.display()
        );
    }
    for s in &scenarios {
        for what in ["climb", "estimate", "weights"] {
            assert!(
                links.contains(&out.join(s).join(what).join("report.md")),
                "no link to {s}/{what}"
            );
        }
    }
    assert!(links.contains(&out.join("table3/table3.md")));
    assert!(links.contains(&out.join("sweep/report.md")));
}
