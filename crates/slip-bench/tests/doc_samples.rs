//! The output samples of `docs/step-input.md` are generated from the real output of
//! `slip-bench plan` on `assets/steps/flat_slope_BR.json`, so that they cannot go stale
//! (issue 15, point 10: the document showed alpha 0.8257 after the planner moved to 0.8786).
//!
//! Each sample sits between `<!-- generated: NAME ... -->` and `<!-- end generated: NAME -->`.
//! The test fails when a sample differs from what the binary prints now; run it with
//! `CLIMB_BLESS=1` to rewrite the samples in place (then review the diff).
#![allow(missing_docs)]

use assert_cmd::Command;
use serde_json::Value;
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The planner's summary (stdout) and JSON plan for the documented step.
fn plan_output() -> (String, Value) {
    let dir = tempfile::tempdir().expect("temp dir");
    let json = dir.path().join("plan.json");
    let out = Command::cargo_bin("slip-bench")
        .expect("the slip-bench binary is built")
        .current_dir(root())
        .args([
            "plan",
            "--input",
            "assets/steps/flat_slope_BR.json",
            "--json",
        ])
        .arg(&json)
        .output()
        .expect("slip-bench runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let plan = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    (String::from_utf8(out.stdout).unwrap(), plan)
}

fn num(v: &Value) -> String {
    match v.as_f64() {
        // An active row's margin is zero up to rounding, of either sign: show 0.0000.
        Some(x) if x.abs() < 5e-5 => "0.0000".to_owned(),
        Some(x) => format!("{x:.4}"),
        None => "null".to_owned(),
    }
}

fn nums(v: &Value) -> String {
    let items: Vec<String> = v.as_array().unwrap().iter().map(num).collect();
    format!("[{}]", items.join(", "))
}

/// The summary sample: the command and exactly what it prints.
fn summary_sample(stdout: &str) -> String {
    format!(
        "```\n$ slip-bench plan --input assets/steps/flat_slope_BR.json --json /tmp/plan.json\n{stdout}```\n"
    )
}

/// The JSON sample: every key of the plan, numbers to 4 decimals, the constraint rows elided.
fn json_sample(p: &Value) -> String {
    let mut s = String::from("```json\n{\n");
    s += &format!("  \"status\": {},\n", p["status"]);
    s += &format!(
        "  \"alpha\": {}, \"beta\": {}, \"gamma\": {}, \"alpha_clamped\": {},\n",
        num(&p["alpha"]),
        num(&p["beta"]),
        num(&p["gamma"]),
        p["alpha_clamped"]
    );
    s += &format!("  \"d\": {}, \"x\": {},\n", nums(&p["d"]), nums(&p["x"]));
    s += "  \"knots\": {\n";
    let knots = ["start", "swing_start", "post_swing_start", "end"];
    for (i, k) in knots.iter().enumerate() {
        let kn = &p["knots"][*k];
        s += &format!(
            "    {:<19} {{\"t\": {}, \"p\": {}, \"v\": {}}}{}\n",
            format!("\"{k}\":"),
            num(&kn["t"]),
            nums(&kn["p"]),
            nums(&kn["v"]),
            if i + 1 < knots.len() { "," } else { "" }
        );
    }
    s += "  },\n  \"margins\": {\n";
    let margins = p["margins"].as_object().unwrap();
    for (i, (foot, m)) in margins.iter().enumerate() {
        s += &format!(
            "    \"{foot}\": {{\"pre_swing\": {}, \"swing\": {}, \"post_swing\": {}}}{}\n",
            num(&m["pre_swing"]),
            num(&m["swing"]),
            num(&m["post_swing"]),
            if i + 1 < margins.len() { "," } else { "" }
        );
    }
    let rows = p["D_x"].as_array().unwrap();
    s += "  },\n";
    s += &format!(
        "  \"D_x\": [{}, ... ({} rows of 3)],\n",
        nums(&rows[0]),
        rows.len()
    );
    let d = p["d_x"].as_array().unwrap();
    s += &format!("  \"d_x\": [{}, ... ({} values)]\n", num(&d[0]), d.len());
    s += "}\n```\n";
    s
}

/// Replaces (bless) or checks the body of the generated block `name` of `text`.
fn check_block(text: &mut String, name: &str, want: &str, bless: bool) -> Result<(), String> {
    let open = format!("<!-- generated: {name} ");
    let close = format!("<!-- end generated: {name} -->");
    let start = text
        .find(&open)
        .ok_or_else(|| format!("no `{open}` marker"))?;
    let body = start + text[start..].find("-->\n").ok_or("unclosed marker")? + 4;
    let end = text[body..]
        .find(&close)
        .ok_or_else(|| format!("no `{close}` marker"))?
        + body;
    if text[body..end] == *want {
        return Ok(());
    }
    if bless {
        text.replace_range(body..end, want);
        return Ok(());
    }
    Err(format!(
        "docs/step-input.md sample `{name}` is stale; run with CLIMB_BLESS=1.\n--- in the document:\n{}\n--- slip-bench prints:\n{want}",
        &text[body..end]
    ))
}

#[test]
fn step_input_samples_are_the_real_output() {
    let path = root().join("docs/step-input.md");
    let mut text = std::fs::read_to_string(&path).unwrap();
    let (stdout, plan) = plan_output();
    // Sanity of what is documented: the paper's moving slope step.
    assert_eq!(plan["status"], "solved");
    assert!(stdout.starts_with("step BR: solved\n"), "{stdout}");
    let bless = std::env::var_os("CLIMB_BLESS").is_some();
    let mut errors = Vec::new();
    for (name, want) in [
        ("plan-json", json_sample(&plan)),
        ("plan-summary", summary_sample(&stdout)),
    ] {
        if let Err(e) = check_block(&mut text, name, &want, bless) {
            errors.push(e);
        }
    }
    if bless {
        std::fs::write(&path, &text).unwrap();
    }
    assert!(errors.is_empty(), "{}", errors.join("\n\n"));
}

#[test]
fn check_block_detects_a_stale_sample() {
    let mut doc = "a\n<!-- generated: s (x) -->\nold\n<!-- end generated: s -->\nb\n".to_owned();
    assert!(check_block(&mut doc, "s", "new\n", false).is_err());
    assert!(check_block(&mut doc, "s", "old\n", false).is_ok());
    check_block(&mut doc, "s", "new\n", true).unwrap();
    assert_eq!(
        doc,
        "a\n<!-- generated: s (x) -->\nnew\n<!-- end generated: s -->\nb\n"
    );
    assert!(check_block(&mut doc, "missing", "x", false).is_err());
}
