//! `slip-bench plan`: one climbing step with the centroidal planner (section 3 of the paper).
//!
//! Reads a step description (JSON, `docs/step-input.md`), plans it, and writes the plan as
//! JSON (`--json OUT`, or stdout) plus a one-screen summary.

use std::path::PathBuf;

use anyhow::Context;
use centroidal_planner::{Phase, PlanOutput, PlanStatus, Planner, PlannerSettings, StepProblem};
use clap::{Args, ValueEnum};

/// Which variant of the planner to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Variant {
    /// The paper's method (exact swing bounds, 70 rows for four feet, corrected moment arm).
    Paper,
    /// The authors' implementation (three swing samples, printed moment arm, alpha <= 1.2).
    Authors,
}

/// Arguments of `slip-bench plan`.
#[derive(Debug, Args)]
pub struct PlanArgs {
    /// Path to the step description (JSON, see `docs/step-input.md`).
    #[arg(long)]
    pub input: PathBuf,
    /// Write the plan as JSON to this file (default: JSON on stdout).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Planner variant.
    #[arg(long, value_enum, default_value_t = Variant::Paper)]
    pub variant: Variant,
}

/// Runs the subcommand.
pub fn run(args: &PlanArgs) -> anyhow::Result<()> {
    let text = std::fs::read_to_string(&args.input)
        .with_context(|| format!("reading {}", args.input.display()))?;
    let problem =
        StepProblem::from_json(&text).with_context(|| format!("in {}", args.input.display()))?;
    let settings = match args.variant {
        Variant::Paper => PlannerSettings::default(),
        Variant::Authors => PlannerSettings::authors(),
    };
    let mut planner = Planner::new(settings)?;
    let status = planner.plan(&problem)?;
    let out = PlanOutput::new(&planner, &problem);
    let json = out.to_json();
    match &args.json {
        Some(path) => {
            std::fs::write(path, json + "\n")
                .with_context(|| format!("writing {}", path.display()))?;
            print_summary(&planner, &problem, status);
        }
        None => println!("{json}"),
    }
    Ok(())
}

fn print_summary(planner: &Planner, problem: &StepProblem, status: PlanStatus) {
    let plan = planner.climb_plan();
    let swing = &problem.feet[problem.swing_foot].name;
    match status {
        PlanStatus::Solved => println!("step {swing}: solved"),
        PlanStatus::Infeasible(inf) => println!(
            "step {swing}: INFEASIBLE, worst violation {:.3} N at foot {} in {}",
            inf.violation, problem.feet[inf.foot].name, inf.phase
        ),
    }
    let d = plan.d();
    println!(
        "  gamma {:.4}  alpha {:.4} m/s^2  beta {:.4} m/s^2  d [{:.4}, {:.4}, {:.4}]  ({} rows)",
        plan.gamma(),
        plan.alpha(),
        plan.beta(),
        d[0],
        d[1],
        d[2],
        planner.constraints().d_x.len()
    );
    println!("  friction margins (N)   pre-swing      swing  post-swing");
    let fmt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.3}"));
    for (i, f) in problem.feet.iter().enumerate() {
        println!(
            "  {:<20} {:>10} {:>10} {:>11}",
            f.name,
            fmt(plan.margin(i, Phase::PreSwing)),
            fmt(plan.margin(i, Phase::Swing)),
            fmt(plan.margin(i, Phase::PostSwing))
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn asset(name: &str) -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../../assets/steps/{name}.json"))
    }

    #[test]
    fn writes_the_documented_json_schema() {
        let out = std::env::temp_dir().join(format!("slip-bench-plan-{}.json", std::process::id()));
        // an infeasible variant of a paper step: every mu lowered to 0.1
        let slippery =
            std::env::temp_dir().join(format!("slip-bench-slippery-{}.json", std::process::id()));
        let mut doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(asset("hexagonal_AR")).unwrap()).unwrap();
        for foot in doc["feet"].as_array_mut().unwrap() {
            foot["mu"] = serde_json::Value::from(0.1);
        }
        std::fs::write(&slippery, doc.to_string()).unwrap();
        for (input, status) in [
            (asset("flat_slope_BR"), "solved"),
            (slippery.clone(), "infeasible"),
        ] {
            let name = input.display().to_string();
            let args = PlanArgs {
                input,
                json: Some(out.clone()),
                variant: Variant::Paper,
            };
            run(&args).unwrap();
            let v: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
            for key in [
                "status", "alpha", "beta", "d", "x", "gamma", "knots", "margins", "D_x", "d_x",
            ] {
                assert!(v.get(key).is_some(), "{name}: missing {key}");
            }
            assert_eq!(v["status"], status);
            assert_eq!(v["D_x"].as_array().unwrap().len(), 70);
            assert_eq!(v["d_x"].as_array().unwrap().len(), 70);
            assert_eq!(v.get("worst_violation").is_some(), status == "infeasible");
            for k in ["start", "swing_start", "post_swing_start", "end"] {
                assert!(v["knots"][k]["p"].is_array(), "{name}: knot {k}");
            }
            assert!(v["margins"]["AL"]["post_swing"].is_number());
        }
        let _ = std::fs::remove_file(&out);
        let _ = std::fs::remove_file(&slippery);
    }

    #[test]
    fn bad_input_is_an_error_naming_the_key() {
        let path = std::env::temp_dir().join(format!("slip-bench-bad-{}.json", std::process::id()));
        std::fs::write(&path, r#"{"mass": 1.0, "feet": []}"#).unwrap();
        let args = PlanArgs {
            input: path.clone(),
            json: None,
            variant: Variant::Paper,
        };
        let e = format!("{:#}", run(&args).unwrap_err());
        assert!(e.contains("swing_foot"), "{e}");
        let _ = std::fs::remove_file(&path);
    }
}
