//! `loop/tick`: one 1 kHz tick of the whole climbing loop (issue 12, "Speed"): the simulator
//! senses (`step1`), the climbing controller ticks (estimator on every foot, planner on the
//! ticks that plan or re-plan, whole-body controller, low-level PD), the simulator integrates
//! (`step2`). Figure 8's setting as `assets/scenarios/slope-unknown.toml` runs it (slope, AR
//! poor and unknown, mode `both`, the climbing rig of docs/climbing.md section 11),
//! averaged over one cycle of the four steps from a snapshot taken at the start of the first
//! step (so the planning ticks and every phase are in the mean). `aba` of the same model is
//! measured in the same run: the target is a tick <= 17 `aba` medians.

use std::hint::black_box;
use std::time::{Duration, Instant};

use climb_control::{
    BodySettings, ClimbController, ClimbSettings, Commands, ControllerMode, SensorReadings,
};
use climb_sim::{MagnetLaw, Scene, SimSettings, Simulator};
use criterion::{Criterion, criterion_group, criterion_main};
use magneto_model::{Data, Model, RobotSpec, aba};
use nalgebra::DVector;
use wbc_qp::{Landing, WbcSettings};

/// The climbing rig's gimbal spring, N m/rad (simulator and controller model; none on the
/// pad's yaw).
const GIMBAL_SPRING: f64 = 1.0;

#[derive(Clone)]
struct Loop {
    sim: Simulator,
    ctl: ClimbController,
    readings: SensorReadings,
    commands: Commands,
}

impl Loop {
    /// One tick: sense, control, integrate.
    fn tick(&mut self) {
        self.sim.step1().expect("step1");
        let s = self.sim.sensors();
        let r = &mut self.readings;
        r.time = s.time;
        r.q.copy_from(&s.q);
        r.v.copy_from(&s.v);
        for (f, (sf, &on)) in r
            .feet
            .iter_mut()
            .zip(s.feet.iter().zip(&self.sim.command().magnet_on))
        {
            f.wrench_F = sf.wrench_F;
            f.magnet_on = on;
        }
        self.ctl
            .tick(&self.readings, &mut self.commands)
            .expect("controller tick");
        for (k, &on) in self.commands.magnet_on.iter().enumerate() {
            self.sim.set_magnet(k, on).expect("magnet");
        }
        self.sim.step2(&self.commands.tau).expect("step2");
    }
}

fn fixture() -> (Loop, usize) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/magneto.urdf");
    let model = Model::from_urdf_file(path).expect("magneto.urdf");
    let spec = RobotSpec::magneto(&model).expect("spec");
    let scene = Scene::try_from_spec(Scene::slope()).expect("slope");
    let sim_settings = SimSettings {
        passive_stiffness: GIMBAL_SPRING,
        pad_yaw_stiffness: Some(0.0),
        rim_points: 4,
        pad_radius: 0.02 * std::f64::consts::SQRT_2,
        rim_phase: std::f64::consts::FRAC_PI_4,
        magnet: MagnetLaw::constant(),
        ..SimSettings::default()
    };
    let mut sim = Simulator::new(model.clone(), spec.clone(), scene, sim_settings).expect("sim");
    sim.set_foot_params_by_name("AR", 0.3, 20.0).expect("AR");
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
    let hold = settings.initial_hold;
    let cycle = settings.script.step_duration() * settings.script.sequence.len() as f64;
    let ctl = ClimbController::new(model.clone(), spec.clone(), settings).expect("controller");
    let mut l = Loop {
        readings: SensorReadings::new(&model, &spec),
        commands: Commands::new(&spec),
        sim,
        ctl,
    };
    // The initial hold, up to the tick that plans the first step.
    let dt = l.sim.settings().dt;
    for _ in 0..(hold / dt).round() as usize {
        l.tick();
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
                l.tick();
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
