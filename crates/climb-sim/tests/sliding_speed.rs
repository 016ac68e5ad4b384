//! The ground-truth sliding speed of a pad (`FootSensor::sliding_speed`): the fastest touching
//! rim point's speed tangential to the panel, against an analytic spin and a finite-difference
//! check of the rim points' motion.

mod common;

use climb_sim::{Scene, SimSettings, Simulator};
use common::magneto_model;
use nalgebra::{DVector, Vector3};

/// Magneto on the 1 rad slope in the authors' initial state (pads on the panel).
fn seated() -> Simulator {
    let (model, spec) = magneto_model();
    let scene = Scene::try_from_spec(Scene::slope()).unwrap();
    Simulator::new(model, spec, scene, SimSettings::default()).unwrap()
}

/// The velocity index of the joint named `name`.
fn v_index(sim: &Simulator, name: &str) -> usize {
    sim.model()
        .joints
        .iter()
        .find(|j| j.name == name)
        .unwrap_or_else(|| panic!("no joint {name}"))
        .idx_v
}

#[test]
fn a_pad_spinning_on_its_yaw_gimbal_slides_at_omega_r_while_its_centre_stays() {
    let mut sim = seated();
    let q = sim.q().clone();
    let k = sim.foot_index("AR").unwrap();
    let mut v = DVector::zeros(sim.model().nv);
    let omega = 0.8;
    v[v_index(&sim, "AR_foot_joint_3")] = omega;
    sim.set_state(&q, &v).unwrap();
    let r = sim.settings().pad_radius;
    for (j, f) in sim.sensors().feet.iter().enumerate() {
        assert!(f.active_points > 0, "foot {j} touches");
        if j == k {
            // The yaw gimbal turns the pad about its own normal through its centre: the centre
            // stays, and the rim moves at omega r in the pad's plane, whose projection on the
            // panel is between omega r cos(tilt) and omega r for the pad's tilt on the panel.
            let n = sim.scene().panels[f.panel.unwrap()].normal();
            let cos_tilt = (sim.foot_pose(j).rotation * Vector3::z()).dot(&n);
            assert!(
                cos_tilt > 0.95,
                "pad {j} lies on its panel: cos tilt {cos_tilt}"
            );
            assert!(f.slip_velocity_C.norm() < 1e-9, "{:?}", f.slip_velocity_C);
            let s = f.sliding_speed;
            assert!(
                s <= omega * r * (1.0 + 1e-12) && s >= omega * r * cos_tilt * (1.0 - 1e-12),
                "{s} vs omega r = {}, cos tilt {cos_tilt}",
                omega * r
            );
        } else {
            assert_eq!(f.sliding_speed, 0.0, "foot {j}");
        }
    }
}

#[test]
fn sliding_speed_is_the_fastest_rim_point_by_finite_differences() {
    let mut sim = seated();
    let q = sim.q().clone();
    let nv = sim.model().nv;
    let np = sim.settings().rim_points;
    let r = sim.settings().pad_radius;
    let phase = sim.settings().rim_phase;
    // A fixed pseudo-random twist of every joint and of the base.
    let v = DVector::from_fn(nv, |i, _| {
        ((i as f64 * 12.9898).sin() * 43_758.545).fract() - 0.5
    });
    sim.set_state(&q, &v).unwrap();
    let got: Vec<f64> = sim.sensors().feet.iter().map(|f| f.sliding_speed).collect();
    let panels: Vec<_> = (0..4)
        .map(|k| sim.scene().panels[sim.sensors().feet[k].panel.unwrap()].clone())
        .collect();
    let (depth, margin) = (sim.settings().contact_depth, sim.settings().contact_margin);
    let before: Vec<_> = (0..4).map(|k| sim.foot_pose(k)).collect();
    let h = 1e-7;
    let mut q1 = q.clone();
    magneto_model::integrate(sim.model(), &q, &(&v * h), &mut q1).unwrap();
    sim.set_state(&q1, &v).unwrap();
    for k in 0..4 {
        let after = sim.foot_pose(k);
        let mut fastest: f64 = 0.0;
        let mut touching = 0;
        for i in 0..np {
            let a = phase + std::f64::consts::TAU * i as f64 / np as f64;
            let rim = Vector3::new(r * a.cos(), r * a.sin(), 0.0);
            let p0 = before[k].act_point(&rim);
            // Before a step, the rim points within the contact margin are the touching ones.
            let d = panels[k].signed_distance(&p0);
            if d < -depth || d > margin {
                continue;
            }
            touching += 1;
            let dp = (after.act_point(&rim) - p0) / h;
            let n = panels[k].normal();
            fastest = fastest.max((dp - n * n.dot(&dp)).norm());
        }
        assert!(touching > 0, "foot {k}");
        assert!(
            (got[k] - fastest).abs() < 1e-5 * (1.0 + fastest),
            "foot {k}: {} vs {fastest}",
            got[k]
        );
    }
}
