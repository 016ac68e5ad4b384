//! Magneto on the hexagonal column: non-coplanar footholds (PAPER-NOTES §5).

mod common;

use climb_sim::{Scene, SimSettings, Simulator};
use common::magneto_model;
use nalgebra::Vector3;

fn hexa_sim() -> Simulator {
    let (model, spec) = magneto_model();
    let scene = Scene::try_from_spec(Scene::hexagonal_column()).unwrap();
    Simulator::new(model, spec, scene, SimSettings::default()).unwrap()
}

#[test]
fn initial_pads_face_the_two_climbing_faces() {
    let mut sim = hexa_sim();
    sim.step1().unwrap();
    for k in 0..4 {
        let x = sim.foot_pose(k);
        let z = x.rotation * Vector3::z();
        let best = sim
            .scene()
            .panels
            .iter()
            .map(|p| {
                (
                    p.name.clone(),
                    p.signed_distance(&x.translation),
                    z.dot(&p.normal()),
                )
            })
            .min_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
            .unwrap();
        println!(
            "foot {} at {:?}: nearest {best:?}",
            sim.spec().feet[k].name,
            x.translation
        );
        // The authors' initial state puts each pad within 2 cm of a climbing face (normals
        // (0.866, +-0.5, 0)), nearly parallel to it: L feet on the +y face, R feet on -y.
        let want = if k % 2 == 0 {
            "hexa_face_1"
        } else {
            "hexa_face_0"
        };
        assert_eq!(best.0, want);
        assert!(best.1.abs() < 0.02 && best.2 > 0.95);
    }
}

#[test]
fn magneto_holds_on_two_non_coplanar_faces() {
    let mut sim = hexa_sim();
    let mut pd = sim.pd_hold_here(20.0, 3.0);
    for _ in 0..1000 {
        sim.step_with(&mut pd).unwrap();
    }
    sim.step1().unwrap();
    let p0: Vec<_> = (0..4).map(|k| sim.foot_pose(k).translation).collect();
    let b0 = common::base_p(&sim);
    for _ in 0..2000 {
        sim.step_with(&mut pd).unwrap();
    }
    sim.step1().unwrap();
    let mut faces = Vec::new();
    for (k, f) in sim.sensors().feet.iter().enumerate() {
        let drift = (sim.foot_pose(k).translation - p0[k]).norm();
        println!(
            "foot {k}: panel {:?}, gap {:.2e}, points {}, drift {drift:.2e} m, F/T z {:.1} N",
            f.panel, f.gap, f.active_points, f.wrench_F.linear.z
        );
        assert!(f.in_contact && drift < 1e-3);
        faces.push(f.panel);
    }
    // Left feet on one face, right feet on the adjacent one.
    assert_eq!(faces[0], faces[2]);
    assert_eq!(faces[1], faces[3]);
    assert_ne!(faces[0], faces[1]);
    let drift_base = (common::base_p(&sim) - b0).norm();
    println!("base drift {drift_base:.2e} m");
    assert!(drift_base < 1e-3);
}

/// `seat_pads` turns each leg so that its pad lies flat on its face: every rim point on the
/// panel (gap 0), the pad normal along the face normal, the base and its velocity untouched.
#[test]
fn seat_pads_puts_every_pad_flat_on_its_face_with_the_base_fixed() {
    let (model, spec) = magneto_model();
    let mut scene_spec = Scene::hexagonal_column();
    scene_spec.initial.as_mut().unwrap().seat_pads = true;
    let scene = Scene::try_from_spec(scene_spec).unwrap();
    let settings = SimSettings {
        rim_points: 4,
        ..SimSettings::default()
    };
    let before = hexa_sim();
    let mut sim = Simulator::new(model, spec, scene, settings).unwrap();
    // The base pose is the scene's.
    for i in 0..7 {
        assert_eq!(sim.q()[i], before.q()[i], "base coordinate {i}");
    }
    assert!(sim.v().iter().all(|v| *v == 0.0));
    sim.step1().unwrap();
    for k in 0..4 {
        let name = &sim.spec().feet[k].name;
        let x = sim.foot_pose(k);
        let z = x.rotation * Vector3::z();
        let (d, panel) = sim
            .scene()
            .panels
            .iter()
            .map(|p| (p.distance(&x.translation), p))
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .unwrap();
        println!(
            "{name}: {:.1e} m from {}, normal off by {:.1e} rad, {} rim points",
            d,
            panel.name,
            z.angle(&panel.normal()),
            sim.sensors().feet[k].active_points
        );
        assert!(d < 1e-10, "{name}: pad centre {d} m from {}", panel.name);
        assert!(z.angle(&panel.normal()) < 1e-9, "{name}: pad tilted");
        assert!(sim.sensors().feet[k].gap.abs() < 1e-10, "{name}: gap");
        assert_eq!(sim.sensors().feet[k].active_points, 4, "{name}");
    }
    // Without seating, the scene's pose leaves pads off and in their faces by millimetres.
    let mut before = before;
    before.step1().unwrap();
    let worst = (0..4)
        .map(|k| before.sensors().feet[k].gap.abs())
        .fold(0.0, f64::max);
    assert!(worst > 1e-3, "{worst}");
}

/// A pad with no panel within reach is a typed error naming the foot, not a panic.
#[test]
fn seat_pads_without_a_panel_in_reach_names_the_foot() {
    let (model, spec) = magneto_model();
    let mut scene_spec = Scene::hexagonal_column();
    let init = scene_spec.initial.as_mut().unwrap();
    init.seat_pads = true;
    init.base_position[0] += 0.5;
    let scene = Scene::try_from_spec(scene_spec).unwrap();
    let err = Simulator::new(model, spec, scene, SimSettings::default()).unwrap_err();
    let text = err.to_string();
    println!("{text}");
    assert!(text.contains("foot "), "{text}");
    assert!(text.contains("no panel within"), "{text}");
}
