//! `slip-bench all`: every study of the bench in one go, with one `report.md` index linking
//! every sub-report: `table3`; `climb` (the paper's four controllers), `estimate` and
//! `weights` for every shipped scenario (`assets/scenarios/*.toml`); and a `--quick` sweep.
//! With `--quick` (the CI run): `table3 --quick` and 2-step climbs.
//!
//! A part that fails does not stop the others: the index marks it failed with its error, and
//! the command then exits non-zero naming every failed part.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use clap::{Args, Parser};
use rayon::prelude::*;

use super::climb::{ClimbArgs, Study, run_study};
use super::sweep::{SweepRunArgs, run_sweep};
use super::table3::Table3Args;

/// Arguments of `slip-bench all`.
#[derive(Debug, Args)]
pub struct AllArgs {
    /// CI size: `table3 --quick`, 2-step climbs (the sweep is `--quick` either way).
    #[arg(long)]
    pub quick: bool,
    /// Output directory. Default `results/all` (`results/all-quick` with `--quick`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads of the climbs and the sweep (table3 runs alone). Default: every core.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub jobs: Option<u32>,
}

fn assets_dir() -> PathBuf {
    let local = PathBuf::from("assets");
    if local.join("scenarios").is_dir() {
        local
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets")
    }
}

/// The shipped scenarios, sorted by file name.
///
/// # Errors
/// The scenario directory cannot be read or holds no scenario.
pub fn shipped_scenarios() -> anyhow::Result<Vec<PathBuf>> {
    let dir = assets_dir().join("scenarios");
    let mut out: Vec<PathBuf> = std::fs::read_dir(&dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    out.sort();
    if out.is_empty() {
        bail!("{}: no scenario files", dir.display());
    }
    Ok(out)
}

/// One part of the run and how it went.
struct Part {
    /// Section of the index.
    section: String,
    /// What ran.
    name: String,
    /// The sub-report, relative to the index.
    report: PathBuf,
    /// Wall time, s.
    wall: f64,
    /// The error, if it failed.
    error: Option<String>,
    /// Extra lines for the index.
    notes: Vec<String>,
}

impl Part {
    fn of(
        section: &str,
        name: String,
        report: PathBuf,
        wall: f64,
        r: anyhow::Result<Vec<String>>,
    ) -> Self {
        let (error, notes) = match r {
            Ok(n) => (None, n),
            Err(e) => {
                eprintln!("slip-bench all: {name} failed: {e:#}");
                (Some(format!("{e:#}")), Vec::new())
            }
        };
        Self {
            section: section.into(),
            name,
            report,
            wall,
            error,
            notes,
        }
    }
}

/// The sub-commands' arguments are built by their own parsers, so their defaults stay theirs.
#[derive(Debug, Parser)]
struct Sub<T: clap::Args> {
    #[command(flatten)]
    args: T,
}

fn parse<T: clap::Args>(argv: &[std::ffi::OsString]) -> anyhow::Result<T> {
    let argv = std::iter::once(std::ffi::OsString::from("slip-bench")).chain(argv.iter().cloned());
    Ok(Sub::<T>::try_parse_from(argv)
        .context("building the arguments of a part")?
        .args)
}

fn table3_args(dir: &Path, quick: bool) -> anyhow::Result<Table3Args> {
    let mut a: Vec<std::ffi::OsString> = vec![
        "--out".into(),
        dir.into(),
        "--json".into(),
        dir.join("table3.json").into(),
        "--urdf".into(),
        assets_dir().join("magneto.urdf").into(),
    ];
    if quick {
        a.push("--quick".into());
    }
    parse(&a)
}

fn climb_args(
    scenario: &Path,
    dir: &Path,
    json: &Path,
    study: Study,
    quick: bool,
) -> anyhow::Result<ClimbArgs> {
    let mut a: Vec<std::ffi::OsString> = vec![
        "--scenario".into(),
        scenario.into(),
        "--out".into(),
        dir.into(),
        "--json".into(),
        json.into(),
    ];
    if study == Study::Climb {
        // The paper's four controllers.
        a.extend(["--controller".into(), "all".into()]);
    }
    if quick {
        a.push("--quick".into());
    }
    parse(&a)
}

fn rel(out: &Path, p: &Path) -> PathBuf {
    p.strip_prefix(out)
        .map_or_else(|_| p.to_path_buf(), Path::to_path_buf)
}

/// Runs `slip-bench all`.
///
/// # Errors
/// No shipped scenario, file system errors, or a failed part (after every part ran).
pub fn run(args: &AllArgs) -> anyhow::Result<()> {
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from(if args.quick {
            "results/all-quick"
        } else {
            "results/all"
        })
    });
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let total = Instant::now();
    let mut parts: Vec<Part> = Vec::new();

    // table3 alone: it times the planner, nothing else may run beside it.
    let t3 = out.join("table3");
    println!("== slip-bench all: table3");
    let t = Instant::now();
    let r = table3_args(&t3, args.quick).and_then(|a| super::table3::run(&a));
    parts.push(Part::of(
        "Table 3 and Figure 5",
        format!("table3{}", if args.quick { " --quick" } else { "" }),
        rel(&out, &t3.join("table3.md")),
        t.elapsed().as_secs_f64(),
        r.map(|()| Vec::new()),
    ));

    // climb, estimate, weights of every scenario: independent runs into their own
    // directories, on the worker threads.
    let mut runs = Vec::new();
    for path in shipped_scenarios()? {
        let name = path
            .file_stem()
            .map_or_else(|| "scenario".into(), |s| s.to_string_lossy().to_string());
        for (study, what) in [
            (Study::Climb, "climb"),
            (Study::Estimate, "estimate"),
            (Study::Weights, "weights"),
        ] {
            let dir = out.join(&name).join(what);
            runs.push((name.clone(), what, study, path.clone(), dir));
        }
    }
    let pool = super::worker_pool(args.jobs)?;
    let outcomes: Vec<(f64, anyhow::Result<Vec<String>>)> = pool.install(|| {
        runs.par_iter()
            .map(|(name, what, study, path, dir)| {
                println!("== slip-bench all: {what} {name}");
                let t = Instant::now();
                let json = dir.join("summaries.json");
                let r = climb_args(path, dir, &json, *study, args.quick)
                    .and_then(|a| run_study(&a, *study))
                    .and_then(|()| summary_notes(&json));
                (t.elapsed().as_secs_f64(), r)
            })
            .collect()
    });
    for ((name, what, _, _, dir), (wall, r)) in runs.iter().zip(outcomes) {
        parts.push(Part::of(
            &format!("Scenario `{name}`"),
            format!("{what} {name}{}", if args.quick { " --quick" } else { "" }),
            rel(&out, &dir.join("report.md")),
            wall,
            r,
        ));
    }

    let sw = out.join("sweep");
    println!("== slip-bench all: sweep --quick");
    let t = Instant::now();
    let r = run_sweep(&SweepRunArgs {
        quick: true,
        jobs: args.jobs,
        out: Some(sw.clone()),
        ..SweepRunArgs::default()
    })
    .map(|o| {
        vec![format!(
            "sweep `{}`: {} of {} episodes succeeded",
            o.id, o.successes, o.episodes
        )]
    });
    parts.push(Part::of(
        "Robustness map",
        "sweep --quick".into(),
        rel(&out, &sw.join("report.md")),
        t.elapsed().as_secs_f64(),
        r,
    ));

    let md = index(&parts, args.quick, total.elapsed().as_secs_f64());
    let index_path = out.join("report.md");
    std::fs::write(&index_path, md).with_context(|| format!("writing {}", index_path.display()))?;
    println!("slip-bench all: index -> {}", index_path.display());
    let failed: Vec<&str> = parts
        .iter()
        .filter(|p| p.error.is_some())
        .map(|p| p.name.as_str())
        .collect();
    if !failed.is_empty() {
        bail!(
            "{} of {} parts failed: {} (see {})",
            failed.len(),
            parts.len(),
            failed.join("; "),
            index_path.display()
        );
    }
    Ok(())
}

/// One line per run of a `--json` summary file: controller, steps, contact losses, fall.
fn summary_notes(json: &Path) -> anyhow::Result<Vec<String>> {
    let text =
        std::fs::read_to_string(json).with_context(|| format!("reading {}", json.display()))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", json.display()))?;
    Ok(v.as_array()
        .map(|a| {
            a.iter()
                .map(|s| {
                    format!(
                        "`{}`: {}/{} steps, {} contact loss(es), fell {}",
                        s["controller"].as_str().unwrap_or("?"),
                        s["steps_completed"],
                        s["steps_planned"],
                        s["contact_loss"].as_array().map_or(0, Vec::len),
                        s["fell"]
                    )
                })
                .collect()
        })
        .unwrap_or_default())
}

fn index(parts: &[Part], quick: bool, wall: f64) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# slip-bench all{}\n\nEvery study of the bench; each link is the sub-report of one \
         part. Wall time {wall:.0} s.\n",
        if quick { " --quick" } else { "" }
    );
    let mut section = "";
    for p in parts {
        if p.section != section {
            section = &p.section;
            let _ = writeln!(md, "\n## {section}\n");
        }
        let status = match &p.error {
            None => format!("{:.1} s", p.wall),
            Some(e) => format!("**failed**: {e}"),
        };
        let _ = writeln!(md, "- [{}]({}) ({status})", p.name, p.report.display());
        for n in &p.notes {
            let _ = writeln!(md, "  - {n}");
        }
    }
    md
}
