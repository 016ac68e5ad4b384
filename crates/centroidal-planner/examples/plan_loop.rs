//! Plans every scenario step N times in a loop (for `perf stat` cycle counts, which do not
//! depend on how loaded the machine is):
//! `perf stat -e cycles:u,instructions:u target/release/examples/plan_loop 100000`
//! or `valgrind --tool=callgrind target/release/examples/plan_loop 20000` (instruction counts).
//! Arguments: `N [verified|paper] [STEP]`: `verified` also checks the pre-swing phase, `STEP`
//! (e.g. `hexagonal_AR`) plans only that scenario step.
#![allow(missing_docs)]

use centroidal_planner::{Planner, PlannerSettings, PreSwingCheck, StepProblem};

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(100_000);
    let verify = std::env::args().nth(2).is_some_and(|s| s == "verified");
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/steps");
    let only = std::env::args().nth(3);
    let problems: Vec<StepProblem> = ["flat_slope", "hexagonal"]
        .iter()
        .flat_map(|s| ["AR", "BL", "BR", "AL"].map(|f| format!("{s}_{f}")))
        .filter(|name| only.as_ref().is_none_or(|o| o == name))
        .map(|name| format!("{dir}/{name}.json"))
        .map(|p| StepProblem::from_json(&std::fs::read_to_string(p).expect("file")).expect("json"))
        .collect();
    let settings = PlannerSettings {
        pre_swing: if verify {
            PreSwingCheck::Report
        } else {
            PreSwingCheck::Skip
        },
        ..PlannerSettings::default()
    };
    let mut planner = Planner::with_capacity(settings, 4).expect("settings");
    let start = std::time::Instant::now();
    let mut solved = 0usize;
    for i in 0..n {
        let p = &problems[i % problems.len()];
        solved += usize::from(
            planner
                .plan(std::hint::black_box(p))
                .expect("plan")
                .is_solved(),
        );
    }
    let el = start.elapsed();
    println!(
        "{n} plans, {solved} solved, {:.3} us per plan (wall clock)",
        el.as_secs_f64() * 1e6 / n as f64
    );
}
