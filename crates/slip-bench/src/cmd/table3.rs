//! `slip-bench table3`: the paper's Table 3 (section 6.1) side by side with ours, and Figure 5.
//!
//! For both structures (the 1 rad flat slope and the hexagonal column) and every swing foot in
//! the paper's order (left bottom AR, right top BL, left top BR, right bottom AL), the step
//! problem is built from the state the robot settles into in the simulator, exactly as
//! `slip-bench steps` builds it ([`super::steps::settled_steps`]). Each row then reports:
//! - our planner's computation time (the paper's scope: assembly, QP 15, trajectory and the
//!   swing/post-swing margins, `PreSwingCheck::Skip`), timed with [`Instant`] around each of
//!   `--tries` solves (100, as the paper; 10 with `--quick`) after a warm-up, as mean, median
//!   and minimum;
//! - the direct-transcription baseline (`centroidal_planner::baseline`, the Ponton et al. 2018
//!   peer) at `dt` = 10 ms and 50 ms, timed the same way over `--baseline-tries` solves after
//!   one untimed solve;
//! - the paper's published numbers (Table 3, i7-8700K; PAPER-NOTES 6.1); the paper has no
//!   `dt` = 10 ms number for the hexagonal column, which stays `null`;
//! - the ratios (baseline mean over our mean, the paper's Ponton over the paper's method, and
//!   the paper's method over ours).
//!
//! Every solve of every row must be solved (our status `Solved`, the baseline `Solved`); the
//! table, JSON and figures are written first, then an unsolved row makes the command fail.
//!
//! Figure 5 (one SVG per structure, `figure5_<structure>.svg` in `--out`): for each of the four
//! steps, the planned CoM displacement from `p_a` (ours against the baseline at 10 ms) and, for
//! every foot, the tangential contact force `|f_t|` against its slip limit `mu f_z` (Coulomb
//! cone; both planners enforce the pyramid of eq. 6 inscribed in it, so `|f_t|` stays below).

use std::fmt::Write as _;
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use centroidal_planner::baseline::{self, BaselineOutput, BaselineSettings, BaselineStatus};
use centroidal_planner::{ClimbPlan, Phase, Planner, PlannerSettings, PreSwingCheck, StepProblem};
use clap::Args;
use magneto_model::Model;
use nalgebra::Vector3;
use serde::Serialize;

use super::steps::{PAPER_ORDER, Scenario, settled_steps};

/// Arguments of `slip-bench table3`.
#[derive(Debug, Args)]
pub struct Table3Args {
    /// CI mode: 10 tries per row instead of 100 (unless `--tries` says otherwise).
    #[arg(long)]
    pub quick: bool,
    /// Timed solves of our planner per row (default 100, as the paper; 10 with `--quick`).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub tries: Option<u32>,
    /// Timed solves of the baseline per row and time step (default: the same as `--tries`).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub baseline_tries: Option<u32>,
    /// Write the rows as a JSON array (one object per row) to this file.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Directory for `table3.md` and the Figure 5 SVGs (created if missing).
    #[arg(long, default_value = "results/table3")]
    pub out: PathBuf,
    /// Robot model (URDF with a free-flyer root).
    #[arg(long, default_value = "assets/magneto.urdf")]
    pub urdf: PathBuf,
    /// Settling time in the simulator before the step problems are read, s (as `steps`).
    #[arg(long, default_value_t = 2.0)]
    pub settle: f64,
}

/// The paper's Table 3 for one row, in microseconds (the paper prints milliseconds).
#[derive(Debug, Clone, Copy)]
struct PaperRow {
    ours_us: f64,
    ponton_10ms_us: Option<f64>,
    ponton_50ms_us: f64,
    croc_us: f64,
}

/// The paper's Table 3 in [`PAPER_ORDER`] (AR, BL, BR, AL), i7-8700K @ 3.70 GHz.
fn paper_rows(scenario: Scenario) -> [PaperRow; 4] {
    let row = |ours_ms: f64, p10_ms: Option<f64>, p50_ms: f64, croc_ms: f64| PaperRow {
        ours_us: ours_ms * 1e3,
        ponton_10ms_us: p10_ms.map(|v| v * 1e3),
        ponton_50ms_us: p50_ms * 1e3,
        croc_us: croc_ms * 1e3,
    };
    match scenario {
        Scenario::FlatSlope => [
            row(5.22e-2, Some(2400.0), 313.0, 7.51),
            row(5.23e-2, Some(2230.0), 295.0, 7.32),
            row(5.45e-2, Some(2280.0), 303.0, 7.81),
            row(5.67e-2, Some(2330.0), 314.0, 7.35),
        ],
        // The paper gives no dt = 10 ms number for the hexagonal structure.
        Scenario::Hexagonal => [
            row(5.29e-2, None, 365.0, 1.40),
            row(5.78e-2, None, 332.0, 1.58),
            row(5.33e-2, None, 326.0, 1.40),
            row(5.91e-2, None, 379.0, 1.59),
        ],
    }
}

/// The viewer's name of a swing foot (PAPER-NOTES 6: facing the wall).
fn foot_label(foot: &str) -> &'static str {
    match foot {
        "AR" => "left bottom",
        "BL" => "right top",
        "BR" => "left top",
        "AL" => "right bottom",
        _ => "?",
    }
}

/// Mean, median and minimum of a set of timings, us.
#[derive(Debug, Clone, Copy, Serialize)]
struct Timing {
    mean: f64,
    median: f64,
    min: f64,
}

impl Timing {
    fn of(samples: &mut [f64]) -> Self {
        samples.sort_by(f64::total_cmp);
        let n = samples.len();
        let median = if n % 2 == 1 {
            samples[n / 2]
        } else {
            0.5 * (samples[n / 2 - 1] + samples[n / 2])
        };
        Self {
            mean: samples.iter().sum::<f64>() / n as f64,
            median,
            min: samples[0],
        }
    }
}

/// One row of the table (one object of the JSON array).
#[derive(Debug, Clone, Serialize)]
struct Row {
    /// `flat_slope` or `hexagonal`.
    structure: &'static str,
    /// Swing foot (AR, BL, BR, AL).
    foot: String,
    /// The paper's name of the swing foot.
    foot_label: &'static str,
    ours_mean_us: f64,
    ours_median_us: f64,
    ours_min_us: f64,
    /// `"solved"` if every timed solve (and the verified plan of the figure) was solved,
    /// else `"infeasible"`.
    ours_status: &'static str,
    /// `alpha` of our plan, m/s^2 (0 for a static step).
    ours_alpha: f64,
    /// Smallest pre-swing friction margin of our plan, N (the paper assumes the pre-swing
    /// phase safe; `docs/planner.md` 2.6).
    ours_pre_swing_margin_n: Option<f64>,
    baseline_10ms_mean_us: f64,
    baseline_10ms_median_us: f64,
    baseline_10ms_min_us: f64,
    baseline_10ms_status: &'static str,
    baseline_10ms_variables: usize,
    baseline_50ms_mean_us: f64,
    baseline_50ms_median_us: f64,
    baseline_50ms_min_us: f64,
    baseline_50ms_status: &'static str,
    baseline_50ms_variables: usize,
    /// Baseline mean over our mean.
    ratio_10ms: f64,
    ratio_50ms: f64,
    paper_ours_us: f64,
    /// `null` for the hexagonal structure (not in the paper).
    paper_ponton_10ms_us: Option<f64>,
    paper_ponton_50ms_us: f64,
    paper_croc_us: f64,
    /// The paper's Ponton over the paper's method.
    paper_ratio_10ms: Option<f64>,
    paper_ratio_50ms: f64,
    /// The paper's method over our mean.
    paper_over_ours: f64,
    tries: u32,
    baseline_tries: u32,
}

impl Row {
    fn solved(&self) -> bool {
        [
            self.ours_status,
            self.baseline_10ms_status,
            self.baseline_50ms_status,
        ]
        .iter()
        .all(|s| *s == "solved")
    }
}

/// Everything Figure 5 draws for one step.
struct FigureStep {
    foot: String,
    feet: Vec<String>,
    t_phases: [f64; 2],
    ours: Sampled,
    baseline: Sampled,
}

/// A trajectory sampled in time: CoM displacement from `p_a` (mm) and, per foot, the
/// tangential force `|f_t|` and slip limit `mu f_z` (N), `None` while the foot swings.
struct Sampled {
    t: Vec<f64>,
    com_mm: Vec<Vector3<f64>>,
    forces: Vec<Vec<Option<(f64, f64)>>>,
}

fn tangential_and_limit(f: &Vector3<f64>, mu: f64) -> (f64, f64) {
    (f.x.hypot(f.y), mu * f.z)
}

fn sample_ours(plan: &ClimbPlan, problem: &StepProblem) -> Sampled {
    let n = 160;
    let end = plan.end_time();
    let t: Vec<f64> = (0..=n).map(|k| end * k as f64 / n as f64).collect();
    let com_mm = t
        .iter()
        .map(|&tk| (plan.com(tk).0 - problem.com_initial) * 1e3)
        .collect();
    let forces = problem
        .feet
        .iter()
        .enumerate()
        .map(|(i, foot)| {
            t.iter()
                .map(|&tk| {
                    plan.contact_force(tk, i)
                        .map(|f| tangential_and_limit(&f, foot.mu))
                })
                .collect()
        })
        .collect();
    Sampled { t, com_mm, forces }
}

fn sample_baseline(out: &BaselineOutput, problem: &StepProblem) -> Sampled {
    let com_mm = out
        .com
        .iter()
        .map(|p| (p - problem.com_initial) * 1e3)
        .collect();
    let forces = problem
        .feet
        .iter()
        .enumerate()
        .map(|(i, foot)| {
            out.forces
                .iter()
                .map(|fk| {
                    fk.iter()
                        .find(|(j, _)| *j == i)
                        .map(|(_, f)| tangential_and_limit(f, foot.mu))
                })
                .collect()
        })
        .collect();
    Sampled {
        t: out.t.clone(),
        com_mm,
        forces,
    }
}

/// Our planner on one problem: warm-up, then `tries` solves each timed with [`Instant`].
fn time_ours(problem: &StepProblem, tries: u32) -> anyhow::Result<(Timing, bool)> {
    let settings = PlannerSettings {
        pre_swing: PreSwingCheck::Skip,
        ..PlannerSettings::default()
    };
    let mut planner = Planner::with_capacity(settings, problem.feet.len())?;
    // warm-up: caches, branch predictors, CPU clock (at least 1000 plans and 20 ms)
    let warm = Instant::now();
    let mut n = 0;
    while n < 1000 || warm.elapsed().as_secs_f64() < 0.02 {
        black_box(planner.plan(black_box(problem))?);
        n += 1;
    }
    let mut samples = Vec::with_capacity(tries as usize);
    let mut solved = true;
    for _ in 0..tries {
        let t0 = Instant::now();
        let status = planner.plan(black_box(problem))?;
        let us = t0.elapsed().as_secs_f64() * 1e6;
        solved &= black_box(status).is_solved();
        samples.push(us);
    }
    Ok((Timing::of(&mut samples), solved))
}

/// The baseline at `dt` on one problem: one untimed solve (kept for the figure), then `tries`
/// timed solves.
fn time_baseline(
    problem: &StepProblem,
    dt: f64,
    tries: u32,
) -> anyhow::Result<(Timing, bool, BaselineOutput)> {
    let settings = BaselineSettings {
        dt,
        ..BaselineSettings::default()
    };
    let first = baseline::solve(problem, &settings)?;
    let mut solved = first.status == BaselineStatus::Solved;
    let mut samples = Vec::with_capacity(tries as usize);
    for _ in 0..tries {
        let t0 = Instant::now();
        let out = baseline::solve(black_box(problem), &settings)?;
        let us = t0.elapsed().as_secs_f64() * 1e6;
        solved &= out.status == BaselineStatus::Solved;
        samples.push(us);
    }
    Ok((Timing::of(&mut samples), solved, first))
}

fn status_word(solved: bool) -> &'static str {
    if solved { "solved" } else { "not solved" }
}

/// The CPU model as `lscpu` names it (falls back to `/proc/cpuinfo`), with the number of
/// logical CPUs available to this process.
fn cpu_description() -> String {
    let from_lscpu = std::process::Command::new("lscpu")
        .env("LC_ALL", "C")
        .output()
        .ok()
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("Model name:").map(|v| v.trim().to_string()))
        });
    let name = from_lscpu
        .or_else(|| {
            std::fs::read_to_string("/proc/cpuinfo").ok().and_then(|s| {
                s.lines().find_map(|l| {
                    l.strip_prefix("model name")
                        .and_then(|v| v.split_once(':'))
                        .map(|(_, v)| v.trim().to_string())
                })
            })
        })
        .unwrap_or_else(|| "unknown CPU".to_string());
    let n = std::thread::available_parallelism().map_or(0, |n| n.get());
    format!("{name}, {n} logical CPUs")
}

/// Runs the subcommand.
pub fn run(args: &Table3Args) -> anyhow::Result<()> {
    let tries = args.tries.unwrap_or(if args.quick { 10 } else { 100 });
    let baseline_tries = args.baseline_tries.unwrap_or(tries);
    let model = Model::from_urdf_file(&args.urdf)
        .with_context(|| format!("loading {}", args.urdf.display()))?;
    // every input first (cheap: 2 s of simulation per structure), so bad flags fail fast
    let mut scenarios = Vec::new();
    for scenario in [Scenario::FlatSlope, Scenario::Hexagonal] {
        let preset = scenario.preset();
        let steps = settled_steps(&model, &preset, args.settle)
            .with_context(|| format!("building the {} steps", preset.prefix))?;
        let mut problems = Vec::with_capacity(steps.len());
        for input in steps {
            let foot = input.swing_foot.clone();
            problems.push(
                StepProblem::try_from(input)
                    .with_context(|| format!("{} step {foot}", preset.prefix))?,
            );
        }
        scenarios.push((scenario, preset.prefix, problems));
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating the output directory {}", args.out.display()))?;
    let cpu = cpu_description();

    let mut rows = Vec::new();
    let mut figures = Vec::new();
    for (scenario, prefix, problems) in &scenarios {
        let mut fig_steps = Vec::new();
        for (problem, paper) in problems.iter().zip(paper_rows(*scenario)) {
            let foot = problem.feet[problem.swing_foot].name.clone();
            let (ours, ours_solved) = time_ours(problem, tries)?;
            let (b10, b10_solved, out10) = time_baseline(problem, 0.01, baseline_tries)?;
            let (b50, b50_solved, out50) = time_baseline(problem, 0.05, baseline_tries)?;
            // the figure's plan: the same trajectory, with the pre-swing forces and margins
            // (the timed paper scope skips them)
            let mut planner = Planner::new(PlannerSettings::default())?;
            let verified_solved = planner.plan(problem)?.is_solved();
            let plan = planner.climb_plan();
            let row = Row {
                structure: prefix,
                foot_label: foot_label(&foot),
                foot: foot.clone(),
                ours_mean_us: ours.mean,
                ours_median_us: ours.median,
                ours_min_us: ours.min,
                ours_status: if ours_solved && verified_solved {
                    "solved"
                } else {
                    "infeasible"
                },
                ours_alpha: plan.alpha(),
                ours_pre_swing_margin_n: plan.min_margin(Phase::PreSwing),
                baseline_10ms_mean_us: b10.mean,
                baseline_10ms_median_us: b10.median,
                baseline_10ms_min_us: b10.min,
                baseline_10ms_status: status_word(b10_solved),
                baseline_10ms_variables: out10.variables,
                baseline_50ms_mean_us: b50.mean,
                baseline_50ms_median_us: b50.median,
                baseline_50ms_min_us: b50.min,
                baseline_50ms_status: status_word(b50_solved),
                baseline_50ms_variables: out50.variables,
                ratio_10ms: b10.mean / ours.mean,
                ratio_50ms: b50.mean / ours.mean,
                paper_ours_us: paper.ours_us,
                paper_ponton_10ms_us: paper.ponton_10ms_us,
                paper_ponton_50ms_us: paper.ponton_50ms_us,
                paper_croc_us: paper.croc_us,
                paper_ratio_10ms: paper.ponton_10ms_us.map(|p| p / paper.ours_us),
                paper_ratio_50ms: paper.ponton_50ms_us / paper.ours_us,
                paper_over_ours: paper.ours_us / ours.mean,
                tries,
                baseline_tries,
            };
            eprintln!(
                "{}/{}: ours {:.3} us (median {:.3}), baseline 10 ms {:.2} ms, 50 ms {:.2} ms",
                row.structure,
                row.foot,
                row.ours_mean_us,
                row.ours_median_us,
                row.baseline_10ms_mean_us / 1e3,
                row.baseline_50ms_mean_us / 1e3
            );
            rows.push(row);
            let d = problem.durations;
            fig_steps.push(FigureStep {
                foot,
                feet: problem.feet.iter().map(|f| f.name.clone()).collect(),
                t_phases: [d.t1, d.t1 + d.t2],
                ours: sample_ours(plan, problem),
                baseline: sample_baseline(&out10, problem),
            });
        }
        let path = args.out.join(format!("figure5_{prefix}.svg"));
        draw_figure(&path, scenario_title(*scenario), &fig_steps)
            .with_context(|| format!("drawing {}", path.display()))?;
        figures.push((scenario_title(*scenario), path));
    }

    let md = markdown(&rows, &cpu, tries, baseline_tries, &figures);
    let md_path = args.out.join("table3.md");
    std::fs::write(&md_path, &md).with_context(|| format!("writing {}", md_path.display()))?;
    print!("{md}");
    if let Some(path) = &args.json {
        let json = serde_json::to_string_pretty(&rows)?;
        std::fs::write(path, json + "\n").with_context(|| format!("writing {}", path.display()))?;
    }
    let unsolved: Vec<String> = rows
        .iter()
        .filter(|r| !r.solved())
        .map(|r| format!("{}/{}", r.structure, r.foot))
        .collect();
    if !unsolved.is_empty() {
        bail!(
            "not every row is solved (ours, baseline 10 ms, baseline 50 ms): {}",
            unsolved.join(", ")
        );
    }
    Ok(())
}

fn scenario_title(scenario: Scenario) -> &'static str {
    match scenario {
        Scenario::FlatSlope => "flat slope (1 rad, horizon 0.65 s)",
        Scenario::Hexagonal => "hexagonal column (horizon 0.8 s)",
    }
}

fn markdown(
    rows: &[Row],
    cpu: &str,
    tries: u32,
    baseline_tries: u32,
    figures: &[(&str, PathBuf)],
) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Table 3: CoM planner computation time (`slip-bench table3`)\n"
    );
    let _ = writeln!(
        s,
        "Measured on **{cpu}** (timings are machine-dependent; the paper's: Intel Core \
         i7-8700K @ 3.70 GHz). Step problems from the simulator's settled state \
         (`slip-bench steps`). Ours: the paper's scope (assembly, QP 15, trajectory, swing and \
         post-swing margins), {tries} timed solves per row after a warm-up, `Instant` around \
         each. Baseline: direct transcription (`centroidal_planner::baseline`, Ponton et al. \
         2018 style, clarabel), {baseline_tries} timed solves per row and `dt` after one \
         untimed solve. Ratio = baseline mean / our mean; paper ratio = Ponton / proposed; \
         `-`: not in the paper.\n"
    );
    let _ = writeln!(
        s,
        "| structure | swing foot | ours mean / median / min (us) | baseline dt 10 ms (ms) | \
         baseline dt 50 ms (ms) | ratio 10 ms / 50 ms | paper proposed (us) | paper Ponton \
         10 ms / 50 ms (ms) | paper ratio 10 ms / 50 ms | paper / ours | status |"
    );
    let _ = writeln!(
        s,
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
    );
    for r in rows {
        let opt_ms = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{:.0}", v / 1e3));
        let opt_x = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("x{v:.0}"));
        let status = if r.solved() {
            "solved".to_string()
        } else {
            format!(
                "ours {}, 10 ms {}, 50 ms {}",
                r.ours_status, r.baseline_10ms_status, r.baseline_50ms_status
            )
        };
        let _ = writeln!(
            s,
            "| {} | {} ({}) | {:.3} / {:.3} / {:.3} | {:.2} | {:.2} | x{:.0} / x{:.0} | {:.1} | {} / {} | {} / x{:.0} | x{:.0} | {} |",
            r.structure.replace('_', " "),
            r.foot_label,
            r.foot,
            r.ours_mean_us,
            r.ours_median_us,
            r.ours_min_us,
            r.baseline_10ms_mean_us / 1e3,
            r.baseline_50ms_mean_us / 1e3,
            r.ratio_10ms,
            r.ratio_50ms,
            r.paper_ours_us,
            opt_ms(r.paper_ponton_10ms_us),
            opt_ms(Some(r.paper_ponton_50ms_us)),
            opt_x(r.paper_ratio_10ms),
            r.paper_ratio_50ms,
            r.paper_over_ours,
            status
        );
    }
    let _ = writeln!(
        s,
        "\nFigure 5 (per structure, one column per step in the order {}): CoM displacement \
         from `p_a` (ours solid, baseline at dt = 10 ms dashed) and every foot's tangential \
         force `|f_t|` against its slip limit `mu f_z` (both planners keep the inscribed \
         pyramid of eq. 6); grey lines: start and end of the swing.\n",
        PAPER_ORDER.join(", ")
    );
    for (title, path) in figures {
        let name = path.file_name().map_or_else(
            || path.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        let _ = writeln!(s, "![{title}]({name})\n");
    }
    s
}

// ---- Figure 5 ----------------------------------------------------------------------------

use plotters::prelude::*;

const OURS: RGBColor = RGBColor(31, 119, 180);
const BASE: RGBColor = RGBColor(214, 39, 40);
const AXES: [RGBColor; 3] = [
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(31, 119, 180),
];
const PHASE: RGBColor = RGBColor(90, 90, 90);

/// Contiguous runs of `(t, value)` where `value` is `Some` (a swinging foot breaks the line).
fn runs(t: &[f64], v: impl Iterator<Item = Option<f64>>) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut open = false;
    for (&tk, vk) in t.iter().zip(v) {
        match vk {
            Some(y) if y.is_finite() => {
                if !open {
                    out.push(Vec::new());
                    open = true;
                }
                if let Some(run) = out.last_mut() {
                    run.push((tk, y));
                }
            }
            _ => open = false,
        }
    }
    out
}

fn range_of(values: impl Iterator<Item = f64>, include_zero: bool) -> (f64, f64) {
    let (mut lo, mut hi) = if include_zero {
        (0.0f64, 0.0f64)
    } else {
        (f64::INFINITY, f64::NEG_INFINITY)
    };
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(1e-3);
    (lo - pad, hi + pad)
}

fn plot_err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow::anyhow!("plotting: {e:?}")
}

fn draw_figure(path: &Path, title: &str, steps: &[FigureStep]) -> anyhow::Result<()> {
    let n_feet = steps.first().map_or(0, |s| s.feet.len());
    let cols = steps.len().max(1);
    let rows = 1 + n_feet;
    let (w, h) = (400 * cols as u32, 60 + 250 * rows as u32);
    let root = SVGBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let root = root
        .titled(
            &format!("Figure 5, {title}: ours (solid) vs direct transcription dt = 10 ms (dashed)"),
            ("sans-serif", 22),
        )
        .map_err(plot_err)?;
    let panels = root.split_evenly((rows, cols));
    for (c, step) in steps.iter().enumerate() {
        let end = step.ours.t.last().copied().unwrap_or(1.0);
        // CoM displacement
        let area = &panels[c];
        let all = step
            .ours
            .com_mm
            .iter()
            .chain(&step.baseline.com_mm)
            .flat_map(|p| p.iter().copied());
        let (lo, hi) = range_of(all, true);
        let mut chart = ChartBuilder::on(area)
            .caption(
                format!("step {} ({}): CoM - p_a", step.foot, foot_label(&step.foot)),
                ("sans-serif", 15),
            )
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(45)
            .build_cartesian_2d(0.0..end, lo..hi)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .y_desc("mm")
            .max_light_lines(0)
            .draw()
            .map_err(plot_err)?;
        for tp in step.t_phases {
            chart
                .draw_series(LineSeries::new([(tp, lo), (tp, hi)], PHASE))
                .map_err(plot_err)?;
        }
        for (axis, color) in AXES.iter().enumerate() {
            let name = ["x", "y", "z"][axis];
            let ours = step.ours.t.iter().zip(&step.ours.com_mm);
            let s = chart
                .draw_series(LineSeries::new(
                    ours.map(|(&t, p)| (t, p[axis])),
                    color.stroke_width(2),
                ))
                .map_err(plot_err)?;
            if c == 0 {
                s.label(format!("{name} ours")).legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 18, y)], color.stroke_width(2))
                });
            }
            let base = step.baseline.t.iter().zip(&step.baseline.com_mm);
            let s = chart
                .draw_series(DashedLineSeries::new(
                    base.map(|(&t, p)| (t, p[axis])),
                    6,
                    4,
                    color.stroke_width(1),
                ))
                .map_err(plot_err)?;
            if c == 0 {
                s.label(format!("{name} baseline")).legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 8, y)], color.stroke_width(1))
                });
            }
        }
        if c == 0 {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font(("sans-serif", 11))
                .draw()
                .map_err(plot_err)?;
        }

        // forces of every foot
        for (i, name) in step.feet.iter().enumerate() {
            let area = &panels[(1 + i) * cols + c];
            let vals = |s: &Sampled| {
                s.forces[i]
                    .iter()
                    .flatten()
                    .flat_map(|(a, b)| [*a, *b])
                    .collect::<Vec<_>>()
            };
            let (_, hi) = range_of(
                vals(&step.ours).into_iter().chain(vals(&step.baseline)),
                true,
            );
            let caption = if *name == step.foot {
                format!("foot {name} (swings): |f_t| vs mu f_z")
            } else {
                format!("foot {name}: |f_t| vs mu f_z")
            };
            let mut chart = ChartBuilder::on(area)
                .caption(caption, ("sans-serif", 15))
                .margin(8)
                .x_label_area_size(30)
                .y_label_area_size(45)
                .build_cartesian_2d(0.0..end, 0.0..hi)
                .map_err(plot_err)?;
            chart
                .configure_mesh()
                .x_desc("t (s)")
                .y_desc("N")
                .max_light_lines(0)
                .draw()
                .map_err(plot_err)?;
            for tp in step.t_phases {
                chart
                    .draw_series(LineSeries::new([(tp, 0.0), (tp, hi)], PHASE))
                    .map_err(plot_err)?;
            }
            for (who, s, color) in [
                ("ours", &step.ours, OURS),
                ("baseline", &step.baseline, BASE),
            ] {
                let ft = runs(&s.t, s.forces[i].iter().map(|v| v.map(|(a, _)| a)));
                let lim = runs(&s.t, s.forces[i].iter().map(|v| v.map(|(_, b)| b)));
                for (k, run) in ft.into_iter().enumerate() {
                    let series = chart
                        .draw_series(LineSeries::new(run, color.stroke_width(2)))
                        .map_err(plot_err)?;
                    if c == 0 && i == 0 && k == 0 {
                        series.label(format!("|f_t| {who}")).legend(move |(x, y)| {
                            PathElement::new([(x, y), (x + 18, y)], color.stroke_width(2))
                        });
                    }
                }
                for (k, run) in lim.into_iter().enumerate() {
                    let series = chart
                        .draw_series(DashedLineSeries::new(run, 6, 4, color.stroke_width(1)))
                        .map_err(plot_err)?;
                    if c == 0 && i == 0 && k == 0 {
                        series.label(format!("mu f_z {who}")).legend(move |(x, y)| {
                            PathElement::new([(x, y), (x + 8, y)], color.stroke_width(1))
                        });
                    }
                }
            }
            if c == 0 && i == 0 {
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.8))
                    .border_style(BLACK)
                    .label_font(("sans-serif", 11))
                    .draw()
                    .map_err(plot_err)?;
            }
        }
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timing_statistics() {
        let t = Timing::of(&mut [3.0, 1.0, 2.0, 10.0]);
        assert_eq!((t.mean, t.median, t.min), (4.0, 2.5, 1.0));
        let t = Timing::of(&mut [5.0, 1.0, 2.0]);
        assert_eq!((t.mean, t.median, t.min), (8.0 / 3.0, 2.0, 1.0));
    }

    #[test]
    fn runs_break_where_the_foot_swings() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0];
        let v = [Some(1.0), Some(2.0), None, Some(3.0), Some(f64::NAN)];
        let r = runs(&t, v.into_iter());
        assert_eq!(r, vec![vec![(0.0, 1.0), (1.0, 2.0)], vec![(3.0, 3.0)]]);
    }

    #[test]
    fn paper_numbers_are_table_3_in_microseconds() {
        let flat = paper_rows(Scenario::FlatSlope);
        assert!((flat[0].ours_us - 52.2).abs() < 1e-9);
        assert_eq!(flat[3].ponton_10ms_us, Some(2_330_000.0));
        let hex = paper_rows(Scenario::Hexagonal);
        assert!(hex.iter().all(|r| r.ponton_10ms_us.is_none()));
        assert_eq!(hex[3].ponton_50ms_us, 379_000.0);
        assert_eq!(PAPER_ORDER.map(foot_label)[0], "left bottom");
    }
}
