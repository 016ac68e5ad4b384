//! One whole controller tick for Magneto with 6-D pad contacts and the authors' wrench cone:
//! kinematics, task hierarchy, QP set-up and solve, adaptation. `aba` of the same model is
//! measured in the same run: the target is a ratio (a tick <= 13 aba medians).

use climb_sim::{Scene, SimSettings, Simulator};
use criterion::{Criterion, criterion_group, criterion_main};
use magneto_model::{Data, Model, RobotSpec, aba, center_of_mass};
use nalgebra::{DVector, Quaternion, UnitQuaternion, Vector3};
use std::hint::black_box;
use wbc_qp::{CoMReference, FootContact, SwingTrajectory, Wbc, WbcInput, WbcSettings};

struct Fixture {
    wbc: Wbc,
    q: DVector<f64>,
    v: DVector<f64>,
    com: Vector3<f64>,
    base: UnitQuaternion<f64>,
    posture: DVector<f64>,
    swing: SwingTrajectory,
    model: Model,
}

fn fixture() -> Fixture {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/magneto.urdf");
    let model = Model::from_urdf_file(path).unwrap();
    let spec = RobotSpec::magneto(&model).unwrap();
    let mut sim = Simulator::new(
        model.clone(),
        spec.clone(),
        Scene::try_from_spec(Scene::slope()).unwrap(),
        SimSettings::default(),
    )
    .unwrap();
    let mut hold = sim.pd_hold_here(20.0, 3.0);
    for _ in 0..500 {
        sim.step_with(&mut hold).unwrap();
    }
    let q = sim.q().clone();
    let v = sim.v().clone();
    let mut data = Data::new(&model);
    let com = center_of_mass(&model, &mut data, &q).unwrap();
    let base = UnitQuaternion::from_quaternion(Quaternion::new(q[6], q[3], q[4], q[5]));
    let act: Vec<usize> = spec
        .actuated
        .iter()
        .map(|&j| model.joints[j].idx_q)
        .collect();
    let posture = DVector::from_iterator(act.len(), act.iter().map(|&i| q[i]));
    let ar = spec.foot("AR").unwrap();
    let x = sim.foot_pose(ar);
    let mut target = x;
    target.translation += base * Vector3::new(-0.1, 0.0, 0.0);
    let swing = SwingTrajectory::new(ar, x, target, 0.05, 0.25).unwrap();
    let wbc = Wbc::new(model.clone(), spec, WbcSettings::default()).unwrap();
    Fixture {
        wbc,
        q,
        v,
        com,
        base,
        posture,
        swing,
        model,
    }
}

fn bench(c: &mut Criterion) {
    let mut f = fixture();
    let nf = f.wbc.n_feet();
    let ar = f.swing.foot();
    let full = vec![FootContact::stance(0.5, 70.0); nf];
    let mut swing = full.clone();
    swing[ar].stance = false;
    swing[ar].magnet_on = false;
    swing[ar].blend = 0.0;
    swing[if ar == 0 { 1 } else { 0 }].alpha_s = 1.5; // a slipping stance foot: adaptation active
    let mut g = c.benchmark_group("tick");
    g.bench_function("full_support", |b| {
        b.iter(|| {
            let input = WbcInput {
                q: &f.q,
                v: &f.v,
                contacts: &full,
                com: CoMReference::hold(f.com),
                base_orientation: f.base,
                swing: None,
                posture: Some(&f.posture),
            };
            black_box(f.wbc.compute(black_box(&input)).unwrap().tau_ff[0])
        })
    });
    g.bench_function("swing", |b| {
        b.iter(|| {
            let input = WbcInput {
                q: &f.q,
                v: &f.v,
                contacts: &swing,
                com: CoMReference::hold(f.com),
                base_orientation: f.base,
                swing: Some(f.swing.sample(0.1)),
                posture: Some(&f.posture),
            };
            black_box(f.wbc.compute(black_box(&input)).unwrap().tau_ff[0])
        })
    });
    g.finish();
    let mut data = Data::new(&f.model);
    let tau = DVector::from_element(f.model.nv, 0.1);
    c.bench_function("aba", |b| {
        b.iter(|| {
            black_box(
                aba(
                    &f.model,
                    &mut data,
                    black_box(&f.q),
                    black_box(&f.v),
                    black_box(&tau),
                    None,
                )
                .unwrap()[0],
            );
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
