//! Where the climbing loop's time goes: the `loop/tick` bench's setting (Figure 8's, as
//! `assets/scenarios/slope-unknown.toml` runs it, mode `both`) run from the start for `N`
//! ticks (default 3000), timing the simulator's sensing (`step1`), the controller tick and the
//! simulator's integration (`step2`) separately, with the dense QP's active-set changes and the
//! contact solver's sweeps per tick, and `aba` of the same model at the end.
//!
//! ```sh
//! cargo run --release -p climb-control --example loop_split [N] [SOLVER_TOLERANCE]
//! valgrind --tool=callgrind target/release/examples/loop_split 1500   # instruction counts
//! ```

#[path = "../benches/common/mod.rs"]
mod common;

use std::hint::black_box;
use std::time::{Duration, Instant};

use climb_sim::{SolveStatus, SolverSettings};
use common::Loop;
use magneto_model::{Data, aba};
use nalgebra::DVector;

/// A histogram of counts in bins of 5, the last bin open.
fn histogram(counts: &[usize]) -> [usize; 12] {
    let mut h = [0; 12];
    for &c in counts {
        h[(c / 5).min(11)] += 1;
    }
    h
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let n: usize = args.next().map_or(Ok(3000), |s| s.parse())?;
    let tolerance: f64 = args
        .next()
        .map_or(Ok(SolverSettings::default().tolerance), |s| s.parse())?;
    let mut l = Loop::new(tolerance)?;
    let mut time = [Duration::ZERO; 3];
    let (mut qp_iterations, mut sweeps) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for _ in 0..n {
        let t0 = Instant::now();
        l.sense()?;
        let t1 = Instant::now();
        l.control()?;
        let t2 = Instant::now();
        l.integrate()?;
        let t3 = Instant::now();
        time[0] += t1 - t0;
        time[1] += t2 - t1;
        time[2] += t3 - t2;
        qp_iterations.push(
            l.ctl
                .body_backend()
                .wbc()
                .map_or(0, |w| w.output().report.qp_iterations),
        );
        sweeps.push(match l.sim.last_solve() {
            SolveStatus::Converged { iterations }
            | SolveStatus::MaxIterations { iterations, .. } => iterations,
            SolveStatus::Empty => 0,
        });
    }
    let model = l.sim.model();
    let mut data = Data::new(model);
    let tau = DVector::from_element(model.nv, 0.1);
    let t = Instant::now();
    for _ in 0..n {
        black_box(aba(model, &mut data, l.sim.q(), l.sim.v(), &tau, None)?[0]);
    }
    let aba_us = t.elapsed().as_secs_f64() / n as f64 * 1e6;
    let us = |d: Duration| d.as_secs_f64() / n as f64 * 1e6;
    let mean = |v: &[usize]| v.iter().sum::<usize>() as f64 / v.len().max(1) as f64;
    println!(
        "per tick: step1 {:.1} us, controller {:.1} us, step2 {:.1} us; aba {aba_us:.2} us; total {:.1} aba",
        us(time[0]),
        us(time[1]),
        us(time[2]),
        (us(time[0]) + us(time[1]) + us(time[2])) / aba_us
    );
    println!(
        "dense QP active-set changes: mean {:.2}, histogram (bins of 5) {:?}",
        mean(&qp_iterations),
        histogram(&qp_iterations)
    );
    println!(
        "contact solver sweeps (tolerance {tolerance:e} m/s): mean {:.2}, histogram (bins of 5) {:?}",
        mean(&sweeps),
        histogram(&sweeps)
    );
    Ok(())
}
