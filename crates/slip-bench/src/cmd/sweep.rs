//! `slip-bench sweep` and `slip-bench sweep merge`: the Monte Carlo robustness map of issue 13
//! (the poor foot's true `mu` x `f_m` grid, every controller, seeded perturbations of the other
//! feet), on all cores with rayon, or as `--shard I/N` slices for a cluster that `merge`
//! joins. Library side in [`crate::sweep`]; method, files and the cluster recipes in
//! `docs/sweep.md`.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use clap::{Args, Subcommand};
use climb_control::ControllerMode;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;

use super::climb::Structure;
use crate::climb::scenario::Scenario;
use crate::sweep::episode::{EpisodeResult, run_episode};
use crate::sweep::maps::Maps;
use crate::sweep::report::markdown;
use crate::sweep::spec::{
    FORMAT, Shard, SweepInputs, check_grid, linspace, parse_grid, scenario_fingerprint,
};
use crate::sweep::table::{EPISODES_CSV, Table, merge, shard_files, write_atomic};

/// Default `mu` grid of the poor foot: 0.15 to 0.6, 10 values (3 with `--quick`).
pub const DEFAULT_MU: (f64, f64) = (0.15, 0.6);
/// Default `f_m` grid of the poor foot: 5 to 70 N, 10 values (3 with `--quick`).
pub const DEFAULT_FM: (f64, f64) = (5.0, 70.0);
/// Values per default grid.
pub const DEFAULT_COUNT: usize = 10;
/// Values per grid with `--quick`.
pub const QUICK_COUNT: usize = 3;
/// Steps per episode (2 with `--quick`).
pub const DEFAULT_STEPS: usize = 8;
/// Relative perturbation of the other feet's true parameters.
pub const DEFAULT_PERTURB: f64 = 0.1;

/// A grid of values given on the command line.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid(pub Vec<f64>);

fn parse_mu(s: &str) -> Result<Grid, String> {
    let v = parse_grid(s)?;
    check_grid("mu", &v, 0.0, true)?;
    Ok(Grid(v))
}

fn parse_fm(s: &str) -> Result<Grid, String> {
    let v = parse_grid(s)?;
    check_grid("f_m", &v, 0.0, false)?;
    Ok(Grid(v))
}

fn parse_mode(s: &str) -> Result<ControllerMode, String> {
    ControllerMode::from_name(s.trim()).ok_or_else(|| {
        format!(
            "unknown controller {s:?} (known: {})",
            ControllerMode::ALL.map(ControllerMode::name).join(", ")
        )
    })
}

/// `slip-bench sweep [FLAGS]` or `slip-bench sweep merge DIR...`.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct SweepArgs {
    /// `merge`.
    #[command(subcommand)]
    pub action: Option<SweepAction>,
    /// The sweep's flags.
    #[command(flatten)]
    pub run: SweepRunArgs,
}

/// Sub-subcommands of `sweep`.
#[derive(Debug, Subcommand)]
pub enum SweepAction {
    /// Join the shards of one sweep (`shard-I-of-N.csv` files) into `episodes.csv`, and write
    /// the maps and the report.
    Merge(MergeArgs),
}

/// `slip-bench sweep merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Directories holding shard files (each contributes its `shard-*.csv`), or shard files.
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// Output directory (default: the first DIR).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// The flags of a sweep run.
#[derive(Debug, Args, Clone, Default)]
pub struct SweepRunArgs {
    /// Scenario file (TOML, `assets/scenarios/`). Default: `slope-unknown.toml`.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Pick a shipped scenario: `slope` = slope-unknown, `hexagonal` = hexagonal-unknown.
    #[arg(long, value_enum, conflicts_with = "scenario")]
    pub structure: Option<Structure>,
    /// The foot whose true parameters the grid sets. Default: the scenario's poor foot (the
    /// smallest true mu).
    #[arg(long)]
    pub poor_foot: Option<String>,
    /// The poor foot's true mu: `LO:HI:N` (N values, both ends) or a list `A,B,C`; > 0,
    /// increasing. Default 0.15:0.6:10 (0.15:0.6:3 with `--quick`).
    #[arg(long, value_parser = parse_mu, allow_hyphen_values = true)]
    pub mu: Option<Grid>,
    /// The poor foot's true f_m, N: `LO:HI:N` or `A,B,C`; >= 0, increasing. Default 5:70:10
    /// (5:70:3 with `--quick`).
    #[arg(long = "fm", value_parser = parse_fm, allow_hyphen_values = true)]
    pub fm: Option<Grid>,
    /// Steps per episode. Default 8 (2 with `--quick`).
    #[arg(long)]
    pub steps: Option<usize>,
    /// Instances per cell (each with its own perturbation and noise seed). Default 1.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub repeats: Option<u32>,
    /// Controllers, comma-separated. Default: all five (none, estimation, weights, both,
    /// weights-authors).
    #[arg(long, value_delimiter = ',', value_parser = parse_mode)]
    pub controllers: Vec<ControllerMode>,
    /// Base seed of the perturbations and the sensor noise. Default: the scenario's.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Relative perturbation of the other feet's true mu and f_m (uniform in +-PERTURB),
    /// in [0, 1). Default 0.1.
    #[arg(long)]
    pub perturb: Option<f64>,
    /// Worker threads. Default: every core.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub jobs: Option<u32>,
    /// Run only the I-th of N disjoint slices (1 <= I <= N) and write `shard-I-of-N.csv`;
    /// join the slices with `slip-bench sweep merge`.
    #[arg(long, value_parser = Shard::parse)]
    pub shard: Option<Shard>,
    /// CI size: a 3 x 3 grid and 2 steps (explicit flags win).
    #[arg(long)]
    pub quick: bool,
    /// Output directory. Default `results/sweep-<scenario>` (`-quick` appended with `--quick`).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// What a sweep, a shard or a merge wrote.
#[derive(Debug, Clone)]
pub struct SweepOutput {
    /// The sweep id.
    pub id: String,
    /// Episodes run or merged.
    pub episodes: usize,
    /// Of which succeeded.
    pub successes: usize,
}

/// Runs `slip-bench sweep` or `slip-bench sweep merge`.
///
/// # Errors
/// Bad flags, scenario or shard files; file system errors; every episode failing to run.
pub fn run(args: &SweepArgs) -> anyhow::Result<()> {
    match &args.action {
        Some(SweepAction::Merge(m)) => run_merge(m).map(|_| ()),
        None => run_sweep(&args.run).map(|_| ()),
    }
}

fn assets_dir() -> PathBuf {
    let local = PathBuf::from("assets");
    if local.join("scenarios").is_dir() {
        local
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets")
    }
}

/// The sweep's inputs from the flags and the scenario.
///
/// # Errors
/// Bad flags (naming them) or scenario.
pub fn inputs(a: &SweepRunArgs) -> anyhow::Result<(Scenario, SweepInputs)> {
    let path = match (&a.scenario, a.structure) {
        (Some(p), _) => p.clone(),
        (None, Some(Structure::Hexagonal)) => assets_dir().join("scenarios/hexagonal-unknown.toml"),
        (None, _) => assets_dir().join("scenarios/slope-unknown.toml"),
    };
    let scenario = Scenario::load(&path)?;
    let feet: Vec<String> = scenario.spec.feet.iter().map(|f| f.name.clone()).collect();
    let poor_foot = match &a.poor_foot {
        Some(p) if feet.contains(p) => p.clone(),
        Some(p) => bail!(
            "--poor-foot {p}: unknown foot (the robot's feet are {})",
            feet.join(", ")
        ),
        None => scenario.poor_foot(),
    };
    let n = if a.quick { QUICK_COUNT } else { DEFAULT_COUNT };
    let mu =
        a.mu.clone()
            .map_or_else(|| linspace(DEFAULT_MU.0, DEFAULT_MU.1, n), |g| g.0);
    let f_m =
        a.fm.clone()
            .map_or_else(|| linspace(DEFAULT_FM.0, DEFAULT_FM.1, n), |g| g.0);
    check_grid("--mu", &mu, 0.0, true).map_err(anyhow::Error::msg)?;
    check_grid("--fm", &f_m, 0.0, false).map_err(anyhow::Error::msg)?;
    let steps = a.steps.unwrap_or(if a.quick { 2 } else { DEFAULT_STEPS });
    if steps == 0 {
        bail!("--steps must be at least 1");
    }
    let perturb = a.perturb.unwrap_or(DEFAULT_PERTURB);
    if !(perturb.is_finite() && (0.0..1.0).contains(&perturb)) {
        bail!("--perturb {perturb}: must be in [0, 1)");
    }
    let modes: Vec<ControllerMode> = if a.controllers.is_empty() {
        ControllerMode::ALL.to_vec()
    } else {
        a.controllers.clone()
    };
    for (i, m) in modes.iter().enumerate() {
        if modes[..i].contains(m) {
            bail!("--controllers names {} twice", m.name());
        }
    }
    let inputs = SweepInputs {
        format: FORMAT,
        scenario: scenario.file.name.clone(),
        scenario_fingerprint: scenario_fingerprint(&scenario)?,
        structure: scenario.file.structure.kind.clone(),
        true_contact: feet.iter().map(|f| scenario.true_contact(f)).collect(),
        feet,
        poor_foot,
        mu,
        f_m,
        controllers: modes.iter().map(|m| m.name().to_string()).collect(),
        steps,
        repeats: a.repeats.unwrap_or(1) as usize,
        seed: a.seed.unwrap_or(scenario.file.sim.seed),
        perturb,
    };
    Ok((scenario, inputs))
}

fn progress(n: u64, what: &str) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::with_draw_target(Some(n), ProgressDrawTarget::hidden());
    }
    let b = ProgressBar::new(n);
    b.set_style(
        ProgressStyle::with_template(
            "{msg} [{bar:30}] {pos}/{len} episodes, {per_sec}, elapsed {elapsed}, ETA {eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    b.set_message(what.to_string());
    b
}

fn timing_csv(results: &[EpisodeResult]) -> anyhow::Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "episode",
        "controller",
        "sim_time_s",
        "wall_time_s",
        "realtime_factor",
    ])?;
    for r in results {
        w.write_record([
            r.index.to_string(),
            r.mode.name().to_string(),
            format!("{:.6}", r.sim_time),
            format!("{:.6}", r.wall_time),
            if r.wall_time > 0.0 {
                format!("{:.3}", r.sim_time / r.wall_time)
            } else {
                String::new()
            },
        ])?;
    }
    w.into_inner()
        .map_err(|e| anyhow::anyhow!("encoding the timing CSV: {e}"))
}

/// Runs a sweep (or one shard of it) and writes its files.
///
/// # Errors
/// Bad flags or scenario; file system errors; every episode failing to run.
pub fn run_sweep(a: &SweepRunArgs) -> anyhow::Result<SweepOutput> {
    let (scenario, inputs) = inputs(a)?;
    let id = inputs.id()?;
    let episodes = inputs.episodes()?;
    let members = a.shard.map(|s| s.episodes(episodes.len()));
    let mine: Vec<_> = episodes
        .into_iter()
        .filter(|e| {
            members
                .as_ref()
                .is_none_or(|m| m.binary_search(&e.index).is_ok())
        })
        .collect();
    let dir = a.out.clone().unwrap_or_else(|| {
        PathBuf::from("results").join(format!(
            "sweep-{}{}",
            inputs.scenario,
            if a.quick { "-quick" } else { "" }
        ))
    });
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let pool = super::worker_pool(a.jobs)?;
    let jobs = pool.current_num_threads();
    let what = a
        .shard
        .map_or_else(|| "sweep".to_string(), |s| format!("shard {s}"));
    let bar = progress(mine.len() as u64, &what);
    let wall = Instant::now();
    let results: Vec<EpisodeResult> = pool.install(|| {
        mine.par_iter()
            .map(|ep| {
                let r = run_episode(&scenario, &inputs, ep);
                bar.inc(1);
                r
            })
            .collect()
    });
    bar.finish_and_clear();
    let elapsed = wall.elapsed().as_secs_f64();
    let errors: Vec<&EpisodeResult> = results.iter().filter(|r| r.error.is_some()).collect();
    let rows = results.iter().map(|r| r.row.clone()).collect();
    let table = Table::new(inputs, a.shard, rows)?;
    let (csv_name, timing_name) = match a.shard {
        Some(s) => (s.file_name(), format!("timing-{}", s.file_name())),
        None => (EPISODES_CSV.to_string(), "timing.csv".to_string()),
    };
    table.write(&dir.join(&csv_name))?;
    write_atomic(&dir.join(&timing_name), &timing_csv(&results)?)?;
    let sim = results.iter().fold(0.0, |a, r| a + r.sim_time);
    println!(
        "sweep {id}, {what}: {} episodes ({} failed to run) in {elapsed:.1} s on {jobs} thread{} \
         ({:.1} s simulated, {:.2} episodes/s) -> {}",
        results.len(),
        errors.len(),
        if jobs == 1 { "" } else { "s" },
        sim,
        results.len() as f64 / elapsed.max(1e-9),
        dir.join(&csv_name).display()
    );
    if let (Some(first), true) = (errors.first(), errors.len() == results.len()) {
        bail!(
            "every episode failed to run; the first (episode {}): {}",
            first.index,
            first.error.as_deref().unwrap_or("?")
        );
    }
    if a.shard.is_none() {
        finish(&dir, &table)?;
    }
    Ok(SweepOutput {
        id,
        episodes: results.len(),
        successes: results.iter().filter(|r| r.success).count(),
    })
}

/// `slip-bench sweep merge`: joins the shards and writes what an unsharded run writes.
///
/// # Errors
/// Missing, duplicated or foreign shards ([`merge`]), unreadable files.
pub fn run_merge(m: &MergeArgs) -> anyhow::Result<SweepOutput> {
    let files = shard_files(&m.dirs)?;
    let table = merge(&files)?;
    let dir = m
        .out
        .clone()
        .or_else(|| m.dirs.first().filter(|d| d.is_dir()).cloned())
        .or_else(|| {
            m.dirs
                .first()
                .and_then(|f| f.parent())
                .map(Path::to_path_buf)
        })
        .unwrap_or_else(|| PathBuf::from("."));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    table.write(&dir.join(EPISODES_CSV))?;
    let report = finish(&dir, &table)?;
    println!(
        "sweep {}: merged {} shard file{} ({} episodes) -> {}",
        table.id,
        files.len(),
        if files.len() == 1 { "" } else { "s" },
        table.rows.len(),
        report.display()
    );
    let maps = Maps::from_table(&table)?;
    Ok(SweepOutput {
        id: table.id,
        episodes: table.rows.len(),
        successes: maps.cells.iter().flatten().map(|c| c.successes).sum(),
    })
}

/// The aggregation, the maps and the report of a whole sweep's table; returns `report.md`.
fn finish(dir: &Path, table: &Table) -> anyhow::Result<PathBuf> {
    let maps = Maps::from_table(table)?;
    maps.write_cells_csv(&dir.join("cells.csv"))?;
    let files = maps.draw(dir)?;
    let report = dir.join("report.md");
    std::fs::write(&report, markdown(table, &maps, &files))
        .with_context(|| format!("writing {}", report.display()))?;
    Ok(report)
}
