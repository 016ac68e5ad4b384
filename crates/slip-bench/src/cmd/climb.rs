//! `slip-bench climb`, `estimate` and `weights`: closed-loop climbing runs of the four
//! controllers (section 6.4, Figure 8), the estimation study of one slip (section 6.2,
//! Figure 6) and the weight adaptation (section 6.3, Figure 7). See `docs/climbing.md`.

use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use clap::{Args, ValueEnum};
use climb_control::{ControllerMode, StepPhase};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::climb::output::{Summary, summary, write_csv};
use crate::climb::plots::{COLORS, Series, Subplot, draw, runs};
use crate::climb::run::{RunConfig, RunResult, run};
use crate::climb::scenario::{BodyChoice, ContactSpec, Scenario, TrueFrom};

/// `--structure`: which shipped unknown-parameter scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Structure {
    /// `assets/scenarios/slope-unknown.toml`.
    Slope,
    /// `assets/scenarios/hexagonal-unknown.toml`.
    Hexagonal,
}

/// `--controller`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ControllerArg {
    /// No adaptation.
    None,
    /// Estimation and CoM re-planning.
    Estimation,
    /// Weight adaptation (eq. 25).
    Weights,
    /// Both.
    Both,
    /// The authors' weight rule (squared, capped).
    WeightsAuthors,
    /// `none`, `estimation`, `weights`, `both` (the paper's four).
    All,
}

impl ControllerArg {
    fn modes(self) -> Vec<ControllerMode> {
        match self {
            ControllerArg::None => vec![ControllerMode::None],
            ControllerArg::Estimation => vec![ControllerMode::Estimation],
            ControllerArg::Weights => vec![ControllerMode::Weights],
            ControllerArg::Both => vec![ControllerMode::Both],
            ControllerArg::WeightsAuthors => vec![ControllerMode::WeightsAuthors],
            ControllerArg::All => vec![
                ControllerMode::None,
                ControllerMode::Estimation,
                ControllerMode::Weights,
                ControllerMode::Both,
            ],
        }
    }
}

/// `FOOT=MU,FM` of `--true-contact`.
#[derive(Debug, Clone, PartialEq)]
pub struct TrueContact {
    /// Foot name.
    pub foot: String,
    /// Contact parameters.
    pub contact: ContactSpec,
}

fn parse_pair(s: &str) -> Result<ContactSpec, String> {
    let (mu, fm) = s
        .split_once(',')
        .ok_or_else(|| format!("expected MU,FM (for example 0.3,20), got {s:?}"))?;
    let mu: f64 = mu
        .trim()
        .parse()
        .map_err(|_| format!("MU {mu:?} is not a number"))?;
    let f_m: f64 = fm
        .trim()
        .parse()
        .map_err(|_| format!("FM {fm:?} is not a number"))?;
    if !(mu.is_finite() && mu > 0.0) {
        return Err(format!("MU = {mu}: must be a finite number > 0"));
    }
    if !(f_m.is_finite() && f_m >= 0.0) {
        return Err(format!("FM = {f_m}: must be a finite number >= 0 N"));
    }
    Ok(ContactSpec { mu, f_m })
}

fn parse_true_contact(s: &str) -> Result<TrueContact, String> {
    let (foot, rest) = s
        .split_once('=')
        .ok_or_else(|| format!("expected FOOT=MU,FM (for example AR=0.3,20), got {s:?}"))?;
    if foot.trim().is_empty() {
        return Err("empty foot name".into());
    }
    Ok(TrueContact {
        foot: foot.trim().to_string(),
        contact: parse_pair(rest)?,
    })
}

/// Arguments shared by `climb`, `estimate` and `weights`.
#[derive(Debug, Args, Clone)]
pub struct ClimbArgs {
    /// Scenario file (TOML, `assets/scenarios/`). Default: `slope-unknown.toml`.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Pick a shipped scenario: `slope` = slope-unknown, `hexagonal` = hexagonal-unknown.
    #[arg(long, value_enum, conflicts_with = "scenario")]
    pub structure: Option<Structure>,
    /// Controller mode, or `all` for the paper's four. Default: `all` for `climb` without a
    /// scenario, else the scenario's mode; `estimation` for `estimate`, `weights` for
    /// `weights`.
    #[arg(long, value_enum)]
    pub controller: Option<ControllerArg>,
    /// Number of steps (default: the scenario's; 2 with `--quick`).
    #[arg(long)]
    pub steps: Option<usize>,
    /// Override a foot's true contact parameters: `FOOT=MU,FM` (N), repeatable.
    #[arg(long = "true-contact", value_parser = parse_true_contact)]
    pub true_contact: Vec<TrueContact>,
    /// Override the parameters the controller assumes on every foot: `MU,FM` (N).
    #[arg(long = "assumed-contact", value_parser = parse_pair)]
    pub assumed_contact: Option<ContactSpec>,
    /// When the true contact parameters take effect (default: the scenario's
    /// `[contact] true_from`): `start`, or `first-step`, each foot's from the start of its
    /// first step, as in the authors' simulator (before it the foot has `true_default`).
    #[arg(long, value_enum)]
    pub true_from: Option<TrueFrom>,
    /// Seed of the sensor noise (default: the scenario's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// A short run: 2 steps unless `--steps` says otherwise.
    #[arg(long)]
    pub quick: bool,
    /// Output directory (default `results/<scenario>-<controller>/`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write the summaries (a JSON array, one object per run) to this file, `-` for stdout.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Load and validate the scenario and the flags, print what would run, and stop.
    #[arg(long)]
    pub validate_only: bool,
}

/// Which subcommand runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Study {
    /// `climb`: Figure 8.
    Climb,
    /// `estimate`: Figure 6.
    Estimate,
    /// `weights`: Figure 7.
    Weights,
}

fn assets_dir() -> PathBuf {
    let local = PathBuf::from("assets");
    if local.join("scenarios").is_dir() {
        local
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets")
    }
}

/// `slip-bench climb`: the shared arguments and `--replay`.
#[derive(Debug, Args, Clone)]
pub struct ClimbCmd {
    /// The arguments shared with `estimate` and `weights`.
    #[command(flatten)]
    pub args: ClimbArgs,
    /// Also write `replay.html` (`slip-bench replay`, docs/replay.md): beside the CSV files of
    /// a single run, or in the output directory with every controller of `--controller all`.
    #[arg(long)]
    pub replay: bool,
}

/// Runs the subcommand.
///
/// # Errors
/// Bad input (scenario, flags) or a failed run. A fall is a result, not an error.
pub fn run_study(args: &ClimbArgs, study: Study) -> anyhow::Result<()> {
    run_study_with(args, study, false)
}

/// [`run_study`], and with `replay` the replay page of the runs (`climb --replay`).
///
/// # Errors
/// As [`run_study`], or the replay cannot be written.
pub fn run_study_with(args: &ClimbArgs, study: Study, replay: bool) -> anyhow::Result<()> {
    let path = match (&args.scenario, args.structure) {
        (Some(p), _) => p.clone(),
        (None, Some(Structure::Hexagonal)) => assets_dir().join("scenarios/hexagonal-unknown.toml"),
        (None, _) => assets_dir().join("scenarios/slope-unknown.toml"),
    };
    let scenario = Scenario::load(&path)?;
    let f = &scenario.file;
    let controller = args.controller.unwrap_or(match study {
        Study::Estimate => ControllerArg::Estimation,
        Study::Weights => ControllerArg::Weights,
        Study::Climb if args.scenario.is_none() => ControllerArg::All,
        Study::Climb => mode_arg(f.controller.mode),
    });
    let modes = controller.modes();
    let steps = args.steps.unwrap_or(if args.quick { 2 } else { f.steps });
    if steps == 0 {
        bail!("--steps must be at least 1");
    }
    let mut true_contact: Vec<ContactSpec> = scenario
        .spec
        .feet
        .iter()
        .map(|x| scenario.true_contact(&x.name))
        .collect();
    for tc in &args.true_contact {
        let k = scenario.spec.foot(&tc.foot).with_context(|| {
            format!(
                "--true-contact {}={},{}",
                tc.foot, tc.contact.mu, tc.contact.f_m
            )
        })?;
        true_contact[k] = tc.contact;
    }
    let seed = args.seed.unwrap_or(f.sim.seed);
    if args.validate_only {
        println!(
            "{}: scenario {:?} ({}), {} steps, controllers {}, seed {seed}, feet {}",
            scenario.path.display(),
            f.name,
            f.structure.kind,
            steps,
            modes
                .iter()
                .map(|m| m.name())
                .collect::<Vec<_>>()
                .join(", "),
            scenario
                .spec
                .feet
                .iter()
                .zip(&true_contact)
                .map(|(x, c)| format!("{} {}/{} N", x.name, c.mu, c.f_m))
                .collect::<Vec<_>>()
                .join(", ")
        );
        return Ok(());
    }
    let ctl_name = match controller {
        ControllerArg::All => "all".to_string(),
        _ => modes[0].name().to_string(),
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(format!("{}-{ctl_name}", f.name)));
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let json_stdout = args.json.as_deref() == Some(Path::new("-"));
    let quiet = json_stdout || !std::io::stderr().is_terminal();
    let mut results = Vec::new();
    let mut summaries: Vec<Summary> = Vec::new();
    for &mode in &modes {
        let dir = if modes.len() > 1 {
            out.join(mode.name())
        } else {
            out.clone()
        };
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        let bar = if quiet {
            ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden())
        } else {
            let b = ProgressBar::new(0);
            b.set_style(
                ProgressStyle::with_template("{msg:>16} [{bar:40}] {pos}/{len} ticks ({eta})")
                    .unwrap_or_else(|_| ProgressStyle::default_bar())
                    .progress_chars("=> "),
            );
            b.set_message(mode.name());
            b
        };
        let cfg = RunConfig {
            mode,
            steps,
            seed,
            true_contact: true_contact.clone(),
            assumed_override: args.assumed_contact,
            true_from: args.true_from.unwrap_or(f.contact.true_from),
        };
        let r = run(&scenario, &cfg, &bar)?;
        bar.finish_and_clear();
        write_csv(&dir, &r)?;
        let s = summary(&r, &f.structure.kind, seed);
        std::fs::write(
            dir.join("summary.json"),
            serde_json::to_string_pretty(&s)? + "\n",
        )
        .with_context(|| format!("writing {}", dir.join("summary.json").display()))?;
        let poor = scenario.poor_foot();
        draw_slip(
            &dir.join("slip.svg"),
            &r,
            &[&r],
            &poor,
            &format!("{} ({})", f.name, mode.name()),
        )?;
        std::fs::write(
            dir.join("report.md"),
            run_report(&scenario, &r, &s, &poor, study),
        )
        .with_context(|| format!("writing {}", dir.join("report.md").display()))?;
        match study {
            Study::Estimate => draw_estimates(&dir.join("figure6.svg"), &r, &poor)?,
            Study::Weights => draw_weights(&dir.join("figure7.svg"), &r, &poor)?,
            Study::Climb => {}
        }
        if !json_stdout {
            println!(
                "{:>16}: {}/{} steps, contact loss {}, fell {}, {} slid {:.4} m (max {:.3} m/s), {:.1}x real time -> {}",
                mode.name(),
                s.steps_completed,
                s.steps_planned,
                if r.contact_loss.is_empty() {
                    "none".to_string()
                } else {
                    format!("{:?}", r.contact_loss)
                },
                s.fell,
                poor,
                r.stats[scenario.spec.foot(&poor).unwrap_or(0)].slip_distance,
                r.stats[scenario.spec.foot(&poor).unwrap_or(0)].max_slip_speed,
                s.realtime_factor,
                dir.display()
            );
        }
        summaries.push(s);
        results.push(r);
    }
    if study == Study::Climb {
        let poor = scenario.poor_foot();
        let refs: Vec<&RunResult> = results.iter().collect();
        draw_slip(
            &out.join("figure8.svg"),
            &results[0],
            &refs,
            &poor,
            &format!("Figure 8, {}: slip speed of {poor}", f.name),
        )?;
        std::fs::write(
            out.join("report.md"),
            comparison_report(&scenario, &results, &summaries, &poor, modes.len() > 1),
        )
        .with_context(|| format!("writing {}", out.join("report.md").display()))?;
    }
    if replay {
        let dirs: Vec<PathBuf> = if modes.len() > 1 {
            modes.iter().map(|m| out.join(m.name())).collect()
        } else {
            vec![out.clone()]
        };
        crate::cmd::replay::write_for_climb(&scenario, &dirs, &out.join("replay.html"))?;
    }
    if let Some(j) = &args.json {
        let text = serde_json::to_string_pretty(&summaries)? + "\n";
        if json_stdout {
            print!("{text}");
        } else {
            std::fs::write(j, text).with_context(|| format!("writing {}", j.display()))?;
        }
    }
    Ok(())
}

fn mode_arg(m: ControllerMode) -> ControllerArg {
    match m {
        ControllerMode::None => ControllerArg::None,
        ControllerMode::Estimation => ControllerArg::Estimation,
        ControllerMode::Weights => ControllerArg::Weights,
        ControllerMode::Both => ControllerArg::Both,
        ControllerMode::WeightsAuthors => ControllerArg::WeightsAuthors,
    }
}

/// Swing intervals (pre-swing transition to post-swing end of the moving foot), for shading.
fn swing_intervals(r: &RunResult) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut start = None;
    for t in &r.ticks {
        let in_swing = t.phase == Some(StepPhase::Swing);
        match (in_swing, start) {
            (true, None) => start = Some(t.t),
            (false, Some(s)) => {
                out.push((s, t.t));
                start = None;
            }
            _ => {}
        }
    }
    if let (Some(s), Some(last)) = (start, r.ticks.last()) {
        out.push((s, last.t));
    }
    out
}

fn foot_index(r: &RunResult, name: &str) -> usize {
    r.feet.iter().position(|f| f == name).unwrap_or(0)
}

fn t_end(r: &[&RunResult]) -> f64 {
    r.iter()
        .filter_map(|x| x.ticks.last().map(|t| t.t))
        .fold(0.0, f64::max)
}

fn draw_slip(
    path: &Path,
    shade_from: &RunResult,
    runs_: &[&RunResult],
    poor: &str,
    title: &str,
) -> anyhow::Result<()> {
    let series = runs_
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let k = foot_index(r, poor);
            Series {
                name: format!("{} ({poor})", r.mode.name()),
                color: COLORS[i % COLORS.len()],
                dashed: false,
                runs: runs(r.ticks.iter().map(|t| {
                    let f = &t.feet[k];
                    (t.t, (f.stance).then_some(f.slip_speed))
                })),
            }
        })
        .collect();
    let sp = Subplot {
        title: "true tangential pad speed in stance (swing phases shaded)".into(),
        y_desc: "slip speed (m/s)".into(),
        series,
        shade: swing_intervals(shade_from),
    };
    draw(path, title, 0.0, t_end(runs_), &[sp])
}

/// The slip event of Figure 6: the first contiguous slip of `foot` with an estimate.
fn slip_event(r: &RunResult, k: usize) -> Option<(usize, usize)> {
    let mut best = None;
    let mut i = 0;
    let n = r.ticks.len();
    while i < n {
        if r.ticks[i].feet[k].slipping {
            let s = i;
            while i < n && r.ticks[i].feet[k].slipping {
                i += 1;
            }
            let estimated = (s..i).any(|j| {
                let f = &r.ticks[j].feet[k];
                f.least_squares.is_some() || f.mu_only.is_some()
            });
            if estimated {
                return Some((s, i));
            }
            if best.is_none_or(|(a, b)| i - s > b - a) {
                best = Some((s, i));
            }
        }
        i += 1;
    }
    best
}

/// Time from the slip onset until the Kalman `mu` is within 20 % of the truth and stays so
/// to the end of the event, s.
fn convergence_time(r: &RunResult, k: usize, ev: (usize, usize)) -> Option<f64> {
    let mut since = None;
    for j in ev.0..ev.1 {
        let mu = r.true_at(k, r.ticks[j].t).mu;
        let ok = (r.ticks[j].feet[k].kalman.mu - mu).abs() <= 0.2 * mu;
        since = match (ok, since) {
            (true, None) => Some(j),
            (true, s) => s,
            (false, _) => None,
        };
    }
    since.map(|j| r.ticks[j].t - r.ticks[ev.0].t)
}

fn draw_estimates(path: &Path, r: &RunResult, poor: &str) -> anyhow::Result<()> {
    let k = foot_index(r, poor);
    let (t0, t1, a, b) = match slip_event(r, k) {
        Some((a, b)) => (
            (r.ticks[a].t - 0.05).max(0.0),
            r.ticks[b.saturating_sub(1)].t + 0.05,
            a.saturating_sub(50),
            (b + 50).min(r.ticks.len()),
        ),
        None => (0.0, t_end(&[r]), 0, r.ticks.len()),
    };
    let ticks = &r.ticks[a..b];
    let line = |name: &str,
                color: usize,
                dashed: bool,
                f: &dyn Fn(&crate::climb::run::FootSample) -> Option<f64>| Series {
        name: name.into(),
        color: COLORS[color],
        dashed,
        runs: runs(ticks.iter().map(|t| (t.t, f(&t.feet[k])))),
    };
    // The truth over time (`true_from = "first-step"` changes it at the foot's first step).
    let truth = |which: usize| Series {
        name: "truth".into(),
        color: COLORS[5],
        dashed: true,
        runs: runs(ticks.iter().map(|t| {
            let c = r.true_at(k, t.t);
            (t.t, Some(if which == 0 { c.mu } else { c.f_m }))
        })),
    };
    let mu = Subplot {
        title: format!("{poor}: friction coefficient"),
        y_desc: "mu".into(),
        series: vec![
            line("Kalman-like (eqs. 20-21)", 0, false, &|f| Some(f.kalman.mu)),
            line("least squares (eq. 19)", 1, false, &|f| {
                f.least_squares.map(|p| p.mu)
            }),
            line("mu with believed f_m (steady slide)", 3, false, &|f| {
                f.mu_only
            }),
            line("believed", 4, false, &|f| Some(f.believed.mu)),
            truth(0),
        ],
        shade: Vec::new(),
    };
    let fm = Subplot {
        title: format!("{poor}: magnetic adhesion"),
        y_desc: "f_m (N)".into(),
        series: vec![
            line("Kalman-like", 0, false, &|f| Some(f.kalman.f_m)),
            line("least squares", 1, false, &|f| {
                f.least_squares.map(|p| p.f_m)
            }),
            line("believed", 4, false, &|f| Some(f.believed.f_m)),
            truth(1),
        ],
        shade: Vec::new(),
    };
    draw(
        path,
        &format!("Figure 6: estimates of {poor} over one slip"),
        t0,
        t1,
        &[mu, fm],
    )
}

fn draw_weights(path: &Path, r: &RunResult, poor: &str) -> anyhow::Result<()> {
    let k = foot_index(r, poor);
    let has_weights = r.ticks.iter().any(|t| t.feet[k].weights.is_some());
    let w = Subplot {
        title: if has_weights {
            format!("{poor}: adapted reaction weights (eq. 25)")
        } else {
            format!("{poor}: adapted weights not available (joint PD hold body backend)")
        },
        y_desc: "weight".into(),
        series: vec![
            Series {
                name: "tangential".into(),
                color: COLORS[0],
                dashed: false,
                runs: runs(
                    r.ticks
                        .iter()
                        .map(|t| (t.t, t.feet[k].weights.map(|w| w.0))),
                ),
            },
            Series {
                name: "normal".into(),
                color: COLORS[1],
                dashed: false,
                runs: runs(
                    r.ticks
                        .iter()
                        .map(|t| (t.t, t.feet[k].weights.map(|w| w.1))),
                ),
            },
        ],
        shade: swing_intervals(r),
    };
    let stance = |t: &crate::climb::run::TickSample| t.feet[k].stance;
    let forces = Subplot {
        title: format!("{poor}: reaction force against the friction limit"),
        y_desc: "N".into(),
        series: vec![
            Series {
                name: "|f_t| measured".into(),
                color: COLORS[0],
                dashed: false,
                runs: runs(r.ticks.iter().map(|t| {
                    let f = t.feet[k].f_C;
                    (t.t, stance(t).then_some(f[0].hypot(f[1])))
                })),
            },
            Series {
                name: "f_z measured (net)".into(),
                color: COLORS[2],
                dashed: false,
                runs: runs(
                    r.ticks
                        .iter()
                        .map(|t| (t.t, stance(t).then_some(t.feet[k].f_C[2]))),
                ),
            },
            Series {
                name: "true limit mu (f_z + f_m)".into(),
                color: COLORS[1],
                dashed: true,
                runs: runs(r.ticks.iter().map(|t| {
                    (
                        t.t,
                        stance(t).then(|| {
                            let tc = r.true_at(k, t.t);
                            tc.mu * (t.feet[k].f_C[2] + tc.f_m)
                        }),
                    )
                })),
            },
            Series {
                name: "believed limit".into(),
                color: COLORS[4],
                dashed: true,
                runs: runs(r.ticks.iter().map(|t| {
                    let b = t.feet[k].believed;
                    (t.t, stance(t).then_some(b.mu * (t.feet[k].f_C[2] + b.f_m)))
                })),
            },
        ],
        shade: swing_intervals(r),
    };
    draw(
        path,
        &format!("Figure 7: weights and reaction forces of {poor}"),
        0.0,
        t_end(&[r]),
        &[w, forces],
    )
}

fn run_report(sc: &Scenario, r: &RunResult, s: &Summary, poor: &str, study: Study) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# {} with controller `{}`\n",
        sc.file.name,
        r.mode.name()
    );
    let _ = writeln!(
        md,
        "Scenario `{}`, structure `{}`, seed {}. Body backend: {}.{}\n",
        sc.path.display(),
        s.structure,
        s.seed,
        body_backend(sc),
        if matches!(sc.file.controller.body, BodyChoice::Wbc) {
            format!(
                " Whole-body QP ticks with a stance pad let accelerate (`not-held`, torques \
                 applied): {}; on the fallback command: {}; early touchdowns: {}; simulator \
                 contact solves stopped at the sweep cap: {}.",
                r.contacts_not_held_ticks,
                r.fallback_ticks,
                r.early_touchdowns,
                r.solver_capped_ticks
            )
        } else {
            String::new()
        }
    );
    let _ = writeln!(
        md,
        "Steps completed {}/{}; contact loss: {}; fell: {}; simulated {:.2} s in {:.2} s ({:.1}x real time).\n",
        s.steps_completed,
        s.steps_planned,
        if r.contact_loss.is_empty() {
            "none".into()
        } else {
            r.contact_loss
                .iter()
                .map(|(f, t)| format!("{f} at {t:.3} s"))
                .collect::<Vec<_>>()
                .join(", ")
        },
        s.fell,
        s.sim_time_s,
        s.wall_time_s,
        s.realtime_factor
    );
    let _ = writeln!(
        md,
        "| foot | true mu | true f_m (N) | max slip speed (m/s) | max filtered slip speed (m/s) | slip distance (m) | slip time (s) | final mu estimate | final f_m estimate (N) | final believed mu, f_m (N) |"
    );
    let _ = writeln!(
        md,
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
    );
    for (k, name) in r.feet.iter().enumerate() {
        let st = r.stats[k];
        let last = r.ticks.last().map(|t| t.feet[k]);
        let (m, f) = match last.filter(|x| x.ever_estimated) {
            Some(x) => (
                format!("{:.3}", x.kalman.mu),
                format!("{:.1}", x.kalman.f_m),
            ),
            None => ("-".into(), "-".into()),
        };
        let b = last.map_or_else(
            || "-".into(),
            |x| format!("{:.3}, {:.1}", x.believed.mu, x.believed.f_m),
        );
        let _ = writeln!(
            md,
            "| {name} | {} | {} | {:.4} | {:.4} | {:.4} | {:.3} | {m} | {f} | {b} |",
            r.true_contact[k].mu,
            r.true_contact[k].f_m,
            st.max_slip_speed,
            st.max_filtered_slip_speed,
            st.slip_distance,
            st.slip_time
        );
    }
    let _ = writeln!(md, "\n![slip speed of {poor}](slip.svg)\n");
    match study {
        Study::Estimate => {
            let k = foot_index(r, poor);
            let conv = slip_event(r, k).and_then(|ev| convergence_time(r, k, ev));
            let _ = writeln!(
                md,
                "Figure 6: estimates of {poor} over its first estimated slip. Convergence time \
                 (Kalman-like `mu` within 20 % of the truth until the slip ends): {}.\n\n![Figure 6](figure6.svg)\n",
                conv.map_or("not reached".into(), |c| format!("{:.0} ms", c * 1e3))
            );
        }
        Study::Weights => {
            let _ = writeln!(md, "![Figure 7](figure7.svg)\n");
        }
        Study::Climb => {}
    }
    let _ = writeln!(
        md,
        "Data: `timeseries.csv`, `feet.csv`, `replay.csv`, `events.csv`, `summary.json` (layout in `docs/climbing.md`)."
    );
    md
}

fn comparison_report(
    sc: &Scenario,
    results: &[RunResult],
    s: &[Summary],
    poor: &str,
    nested: bool,
) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Figure 8: {} ({} controllers)\n",
        sc.file.name,
        results.len()
    );
    let _ = writeln!(
        md,
        "True contact: {}. Body backend: {} (see `docs/climbing.md`).\n",
        results[0]
            .feet
            .iter()
            .zip(&results[0].true_contact)
            .map(|(f, c)| format!("{f} {} / {} N", c.mu, c.f_m))
            .collect::<Vec<_>>()
            .join(", "),
        body_backend(sc)
    );
    let _ = writeln!(md, "![Figure 8](figure8.svg)\n");
    let _ = writeln!(
        md,
        "| controller | steps completed | contact losses | fell | {poor} slip distance (m) | {poor} max slip speed (m/s) | realtime factor | report |"
    );
    let _ = writeln!(md, "| --- | --- | --- | --- | --- | --- | --- | --- |");
    for (r, s) in results.iter().zip(s) {
        let k = foot_index(r, poor);
        let link = if nested {
            format!("[{0}]({0}/report.md)", r.mode.name())
        } else {
            "[report](report.md)".into()
        };
        let _ = writeln!(
            md,
            "| {} | {}/{} | {} | {} | {:.4} | {:.3} | {:.1} | {link} |",
            r.mode.name(),
            s.steps_completed,
            s.steps_planned,
            r.contact_loss.len(),
            s.fell,
            r.stats[k].slip_distance,
            r.stats[k].max_slip_speed,
            s.realtime_factor
        );
    }
    md
}

/// The report's one-line description of the scenario's body backend.
fn body_backend(sc: &Scenario) -> String {
    match sc.file.controller.body {
        BodyChoice::Wbc => format!(
            "the whole-body controller of `wbc-qp` (gimbal spring {} N m/rad modelled, CoP \
             half-sizes {:?} m)",
            sc.file.robot.passive_stiffness, sc.file.controller.cop_half_size
        ),
        BodyChoice::JointPdHold => "the joint PD hold (no whole-body control)".into(),
    }
}
