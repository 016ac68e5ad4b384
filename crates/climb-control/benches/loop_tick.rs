//! `loop/tick`: one 1 kHz tick of the whole climbing loop (issue 12, "Speed"): the simulator
//! senses (`step1`), the climbing controller ticks (estimator on every foot, planner on the
//! ticks that plan or re-plan, whole-body controller, low-level PD), the simulator integrates
//! (`step2`). Figure 8's setting as `assets/scenarios/slope-unknown.toml` runs it (slope, AR
//! poor and unknown, mode `both`, the climbing rig of docs/climbing.md section 11),
//! averaged over one cycle of the four steps from a snapshot taken at the start of the first
//! step (so the planning ticks and every phase are in the mean). `aba` of the same model is
//! measured in the same run: the target is a tick <= 17 `aba` medians.

mod common;

use std::hint::black_box;
use std::time::{Duration, Instant};

use climb_sim::SolverSettings;
use common::Loop;
use criterion::{Criterion, criterion_group, criterion_main};
use magneto_model::{Data, aba};
use nalgebra::DVector;

fn fixture() -> (Loop, usize) {
    let mut l = Loop::new(SolverSettings::default().tolerance).expect("climbing rig");
    let settings = l.ctl.settings();
    let hold = settings.initial_hold;
    let cycle = settings.script.step_duration() * settings.script.sequence.len() as f64;
    // The initial hold, up to the tick that plans the first step.
    let dt = l.sim.settings().dt;
    for _ in 0..(hold / dt).round() as usize {
        l.tick().expect("tick");
    }
    (l, (cycle / dt).round() as usize)
}

fn bench(c: &mut Criterion) {
    let (snapshot, cycle) = fixture();
    let mut g = c.benchmark_group("loop");
    // The loop state persists across samples: each sample times the next ticks of the cycle,
    // and the state returns to the snapshot (untimed) after every cycle.
    let mut l = snapshot.clone();
    let mut pos = 0;
    g.bench_function("tick", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                if pos == cycle {
                    l = snapshot.clone();
                    pos = 0;
                }
                let t = Instant::now();
                l.tick().expect("tick");
                total += t.elapsed();
                pos += 1;
            }
            black_box(&l.commands.tau);
            total
        })
    });
    g.finish();
    let model = snapshot.sim.model().clone();
    let q = snapshot.sim.q().clone();
    let v = snapshot.sim.v().clone();
    let mut data = Data::new(&model);
    let tau = DVector::from_element(model.nv, 0.1);
    c.bench_function("aba", |b| {
        b.iter(|| {
            black_box(
                aba(
                    &model,
                    &mut data,
                    black_box(&q),
                    black_box(&v),
                    black_box(&tau),
                    None,
                )
                .expect("aba")[0],
            );
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
