//! `cargo bench -p centroidal-planner`: one full plan (assembly of `D_x`, `d_x` from the
//! contact set, QP 15, trajectory and margins) for the paper's two scenarios and every swing
//! foot, next to the direct-transcription baseline at `dt` = 50 ms and 10 ms (Table 3).
#![allow(missing_docs)]

use std::hint::black_box;
use std::time::Duration;

use centroidal_planner::baseline::{self, BaselineSettings};
use centroidal_planner::{Planner, PlannerSettings, PreSwingCheck, StepProblem};
use criterion::{Criterion, criterion_group, criterion_main};

const ORDER: [&str; 4] = ["AR", "BL", "BR", "AL"];

fn load(name: &str) -> StepProblem {
    let path = format!(
        "{}/../../assets/steps/{name}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).expect("scenario file");
    StepProblem::from_json(&text).expect("valid scenario")
}

fn bench_plan(c: &mut Criterion) {
    for (label, settings) in [
        // the paper's scope: assembly + QP + trajectory, pre-swing not checked
        (
            "plan",
            PlannerSettings {
                pre_swing: PreSwingCheck::Skip,
                ..PlannerSettings::default()
            },
        ),
        // the default: + exact pre-swing margins (quartic minimisation)
        ("plan_verified", PlannerSettings::default()),
    ] {
        let mut group = c.benchmark_group(label);
        for scenario in ["flat_slope", "hexagonal"] {
            for foot in ORDER {
                let problem = load(&format!("{scenario}_{foot}"));
                let mut planner = Planner::with_capacity(settings, 4).expect("settings");
                group.bench_function(format!("{scenario}/{foot}"), |b| {
                    b.iter(|| black_box(planner.plan(black_box(&problem)).expect("plan")))
                });
            }
        }
        group.finish();
    }
    let mut group = c.benchmark_group("replan_swing");
    for foot in ORDER {
        let problem = load(&format!("flat_slope_{foot}"));
        let mut planner = Planner::with_capacity(PlannerSettings::default(), 4).expect("settings");
        let v = nalgebra::Vector3::new(0.01, 0.0, -0.01);
        group.bench_function(format!("flat_slope/{foot}"), |b| {
            b.iter(|| {
                black_box(
                    planner
                        .replan_swing(black_box(&problem), 0.1, problem.com_goal, v)
                        .expect("replan"),
                )
            })
        });
    }
    group.finish();
}

fn bench_baseline(c: &mut Criterion) {
    let mut group = c.benchmark_group("baseline");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(3));
    group.warm_up_time(Duration::from_millis(500));
    for (scenario, dts) in [
        ("flat_slope", &[0.05, 0.01][..]),
        ("hexagonal", &[0.05][..]),
    ] {
        for &dt in dts {
            for foot in ORDER {
                let problem = load(&format!("{scenario}_{foot}"));
                let settings = BaselineSettings {
                    dt,
                    ..BaselineSettings::default()
                };
                group.bench_function(
                    format!("{scenario}_dt{}ms/{foot}", (dt * 1000.0).round()),
                    |b| {
                        b.iter(|| {
                            black_box(
                                baseline::solve(black_box(&problem), &settings).expect("baseline"),
                            )
                        })
                    },
                );
            }
        }
    }
    group.finish();
}

/// Prints Table 3's ratio: median baseline time over median plan time, per scenario step.
fn print_ratios(_c: &mut Criterion) {
    fn median(mut v: Vec<f64>) -> f64 {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    }
    println!(
        "\nTable 3 ratios (median of quick timings; criterion's numbers above are the reference)"
    );
    for (scenario, dts) in [
        ("flat_slope", &[0.05, 0.01][..]),
        ("hexagonal", &[0.05][..]),
    ] {
        for foot in ORDER {
            let problem = load(&format!("{scenario}_{foot}"));
            let settings = PlannerSettings {
                pre_swing: PreSwingCheck::Skip,
                ..PlannerSettings::default()
            };
            let mut planner = Planner::with_capacity(settings, 4).expect("settings");
            let plan_us = median(
                (0..21)
                    .map(|_| {
                        let t = std::time::Instant::now();
                        for _ in 0..2000 {
                            black_box(planner.plan(black_box(&problem)).expect("plan"));
                        }
                        t.elapsed().as_secs_f64() * 1e6 / 2000.0
                    })
                    .collect(),
            );
            let mut line = format!("  {scenario}/{foot}: plan {plan_us:.2} us");
            for &dt in dts {
                let bs = BaselineSettings {
                    dt,
                    ..BaselineSettings::default()
                };
                let base_us = median(
                    (0..3)
                        .map(|_| {
                            let t = std::time::Instant::now();
                            black_box(baseline::solve(&problem, &bs).expect("baseline"));
                            t.elapsed().as_secs_f64() * 1e6
                        })
                        .collect(),
                );
                line += &format!(
                    ", baseline dt {} ms {:.2} ms (x{:.0})",
                    (dt * 1000.0).round(),
                    base_us / 1000.0,
                    base_us / plan_us
                );
            }
            println!("{line}");
        }
    }
}

criterion_group!(benches, bench_plan, bench_baseline, print_ratios);
criterion_main!(benches);
