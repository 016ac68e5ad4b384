//! `step/magneto_slope`: Magneto standing on the 1 rad slope with its four magnets on and a
//! joint PD hold, 1 kHz, default settings: median step time; the throughput (steps/s) is printed
//! after the run. `step/magneto_slope_midpoint_off` (or `_on`) benches the other setting of
//! `SimSettings::midpoint_bias`.
//!
//! Reproduce: `CARGO_TARGET_DIR=/work/targets/sim cargo bench -p climb-sim --bench step`
//! (`CLIMB_SIM_RIM_POINTS=4` to bench four rim points per pad instead of the default three).

use std::hint::black_box;
use std::time::Instant;

use climb_sim::{Scene, SimSettings, Simulator};
use criterion::{Criterion, criterion_group};
use magneto_model::{Model, RobotSpec};

fn slope_sim(rim_points: usize, midpoint_bias: bool) -> Simulator {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/magneto.urdf");
    let model = Model::from_urdf_file(path).expect("assets/magneto.urdf");
    let spec = RobotSpec::magneto(&model).expect("magneto spec");
    let scene = Scene::try_from_spec(Scene::slope()).expect("slope scene");
    let settings = SimSettings {
        rim_points,
        midpoint_bias,
        ..SimSettings::default()
    };
    Simulator::new(model, spec, scene, settings).expect("simulator")
}

fn rim_points() -> usize {
    std::env::var("CLIMB_SIM_RIM_POINTS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(SimSettings::default().rim_points)
}

fn bench_step(c: &mut Criterion) {
    let rim_points = rim_points();
    let default_midpoint = SimSettings::default().midpoint_bias;
    let mut group = c.benchmark_group("step");
    // The other midpoint setting first, then the default (whose state the throughput run below
    // continues).
    let other = format!(
        "magneto_slope_midpoint_{}",
        if default_midpoint { "off" } else { "on" }
    );
    let mut sim = slope_sim(rim_points, !default_midpoint);
    let mut pd = sim.pd_hold_here(20.0, 3.0);
    for _ in 0..500 {
        sim.step_with(&mut pd).expect("settle");
    }
    group.bench_function(other.as_str(), |b| {
        b.iter(|| {
            sim.step_with(&mut pd).expect("step");
            black_box(sim.q()[0]);
        });
    });
    let mut sim = slope_sim(rim_points, default_midpoint);
    let mut pd = sim.pd_hold_here(20.0, 3.0);
    // Settle so that all four pads are seated (4 feet x 3 rim points in contact).
    for _ in 0..500 {
        sim.step_with(&mut pd).expect("settle");
    }
    let points: usize = sim.sensors().feet.iter().map(|f| f.active_points).sum();
    group.bench_function("magneto_slope", |b| {
        b.iter(|| {
            sim.step_with(&mut pd).expect("step");
            black_box(sim.q()[0]);
        });
    });
    group.finish();
    // Throughput over 100 000 steps (100 s of simulated time): wall clock, and this thread's
    // CPU time (Linux /proc; insensitive to other processes competing for the cores).
    let n = 100_000;
    let c0 = thread_cpu_seconds();
    let t0 = Instant::now();
    for _ in 0..n {
        sim.step_with(&mut pd).expect("step");
    }
    let el = t0.elapsed().as_secs_f64();
    let cpu = thread_cpu_seconds().zip(c0).map(|(a, b)| a - b);
    println!(
        "step/magneto_slope: {points} rim points in contact; wall {:.2} us/step = {:.0} steps/s over {n} steps",
        el / n as f64 * 1e6,
        n as f64 / el
    );
    if let Some(cpu) = cpu {
        println!(
            "step/magneto_slope: thread CPU time {:.2} us/step = {:.0} steps/s",
            cpu / n as f64 * 1e6,
            n as f64 / cpu
        );
    }
}

criterion_group!(benches, bench_step);

/// `CLIMB_SIM_PROFILE_STEPS=n` skips criterion and runs 5000 settling steps, then `n` steps
/// (`CLIMB_SIM_MIDPOINT=1` or `0` sets `midpoint_bias`; for
/// `valgrind --tool=callgrind` or `perf`; instruction counts per step are then comparable
/// between revisions on a loaded machine).
fn main() {
    if let Some(n) = std::env::var("CLIMB_SIM_PROFILE_STEPS")
        .ok()
        .and_then(|s| s.parse::<usize>().ok())
    {
        let midpoint = std::env::var("CLIMB_SIM_MIDPOINT")
            .map_or(SimSettings::default().midpoint_bias, |s| s == "1");
        let mut sim = slope_sim(rim_points(), midpoint);
        let mut pd = sim.pd_hold_here(20.0, 3.0);
        // Settle as criterion's warm-up does (the robot converges to rest over the first
        // seconds; the contact solve then takes 1 sweep).
        for _ in 0..5000 {
            sim.step_with(&mut pd).expect("settle");
        }
        profiled_steps(&mut sim, &mut pd, n);
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}

/// The measured loop of the profile mode (`valgrind --tool=callgrind
/// --toggle-collect='*profiled_steps*'` counts only it).
#[inline(never)]
fn profiled_steps(sim: &mut Simulator, pd: &mut climb_sim::JointPdHold, n: usize) {
    for _ in 0..n {
        sim.step_with(pd).expect("step");
    }
    black_box(sim.q()[0]);
}

/// User + system CPU time of the current thread, s (Linux only; 10 ms resolution).
fn thread_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let rest = stat.rsplit_once(')')?.1;
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let utime: f64 = fields.get(11)?.parse().ok()?;
    let stime: f64 = fields.get(12)?.parse().ok()?;
    Some((utime + stime) / 100.0)
}
