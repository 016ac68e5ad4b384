//! Shared by the replay tests: a short run of the four controllers with its replay page, and
//! reading the page's embedded data.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use serde_json::Value;

/// A workspace path.
pub fn asset(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

/// The `slip-bench` binary.
pub fn bench() -> Command {
    let mut cmd = Command::cargo_bin("slip-bench").expect("the slip-bench binary is built");
    cmd.env_remove("RUST_BACKTRACE");
    cmd
}

/// Runs `slip-bench climb --quick --replay --out DIR` (the default scenario, slope-unknown,
/// all four controllers, two steps) and returns `DIR/replay.html`.
pub fn quick_run_with_replay(dir: &Path) -> PathBuf {
    let out = bench()
        .args(["climb", "--quick", "--replay", "--out"])
        .arg(dir)
        .output()
        .expect("slip-bench runs");
    assert!(
        out.status.success(),
        "climb --quick --replay failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let page = dir.join("replay.html");
    assert!(page.is_file(), "climb --replay wrote no {}", page.display());
    page
}

/// The JSON document embedded in a replay page.
pub fn embedded_data(html: &str) -> Value {
    let open = r#"<script type="application/json" id="replay-data">"#;
    let start = html.find(open).expect("the page has the data element") + open.len();
    let len = html[start..]
        .find("</script>")
        .expect("the data element ends");
    serde_json::from_str(&html[start..start + len]).expect("the embedded data is JSON")
}
