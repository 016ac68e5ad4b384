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

use std::hint::black_box;
use std::time::{Duration, Instant};

use climb_control::{
    BodySettings, ClimbController, ClimbSettings, Commands, ControllerMode, SensorReadings,
};
use climb_sim::{MagnetLaw, Scene, SimSettings, Simulator, SolveStatus, SolverSettings};
use magneto_model::{Data, Model, RobotSpec, aba};
use nalgebra::DVector;
use wbc_qp::{Landing, WbcSettings};

/// The climbing rig's gimbal spring, N m/rad (none on the pad's yaw).
const GIMBAL_SPRING: f64 = 1.0;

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
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/magneto.urdf");
    let model = Model::from_urdf_file(path)?;
    let spec = RobotSpec::magneto(&model)?;
    let scene = Scene::try_from_spec(Scene::slope())?;
    let sim_settings = SimSettings {
        passive_stiffness: GIMBAL_SPRING,
        pad_yaw_stiffness: Some(0.0),
        rim_points: 4,
        pad_radius: 0.02 * std::f64::consts::SQRT_2,
        rim_phase: std::f64::consts::FRAC_PI_4,
        magnet: MagnetLaw::constant(),
        solver: SolverSettings {
            tolerance,
            ..SolverSettings::default()
        },
        ..SimSettings::default()
    };
    let mut sim = Simulator::new(model.clone(), spec.clone(), scene, sim_settings)?;
    sim.set_foot_params_by_name("AR", 0.3, 20.0)?;
    let settings = ClimbSettings {
        mode: ControllerMode::Both,
        steps: 1000,
        body: BodySettings::Wbc(WbcSettings {
            passive_stiffness: GIMBAL_SPRING,
            pad_yaw_stiffness: Some(0.0),
            ..WbcSettings::default()
        }),
        landing: Some(Landing {
            approach_speed: 0.1,
            ..Landing::default()
        }),
        ..ClimbSettings::default()
    };
    let mut ctl = ClimbController::new(model.clone(), spec.clone(), settings)?;
    let mut readings = SensorReadings::new(&model, &spec);
    let mut commands = Commands::new(&spec);
    let mut time = [Duration::ZERO; 3];
    let (mut qp_iterations, mut sweeps) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for _ in 0..n {
        let t0 = Instant::now();
        sim.step1()?;
        let s = sim.sensors();
        readings.time = s.time;
        readings.q.copy_from(&s.q);
        readings.v.copy_from(&s.v);
        for (f, (sf, &on)) in readings
            .feet
            .iter_mut()
            .zip(s.feet.iter().zip(&sim.command().magnet_on))
        {
            f.wrench_F = sf.wrench_F;
            f.magnet_on = on;
        }
        let t1 = Instant::now();
        ctl.tick(&readings, &mut commands)?;
        let t2 = Instant::now();
        for (k, &on) in commands.magnet_on.iter().enumerate() {
            sim.set_magnet(k, on)?;
        }
        sim.step2(&commands.tau)?;
        let t3 = Instant::now();
        time[0] += t1 - t0;
        time[1] += t2 - t1;
        time[2] += t3 - t2;
        qp_iterations.push(
            ctl.body_backend()
                .wbc()
                .map_or(0, |w| w.output().report.qp_iterations),
        );
        sweeps.push(match sim.last_solve() {
            SolveStatus::Converged { iterations }
            | SolveStatus::MaxIterations { iterations, .. } => iterations,
            SolveStatus::Empty => 0,
        });
    }
    let mut data = Data::new(&model);
    let tau = DVector::from_element(model.nv, 0.1);
    let t = Instant::now();
    for _ in 0..n {
        black_box(aba(&model, &mut data, sim.q(), sim.v(), &tau, None)?[0]);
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
