//! Golden fixtures from Pinocchio 4.1 (`tools/pinocchio_fixtures.py`): every algorithm agrees
//! with an independent trusted implementation to 1e-9 relative, on our assets and on ANYmal C
//! (`tests/data/anymal_c`, loaded with the fixture's inertia policy).

use climb_core::spatial::Force;
use magneto_model::*;
use nalgebra::{DMatrix, DVector, Matrix6xX, Vector6};
use serde_json::Value;

fn load(name: &str) -> Value {
    let p = format!("{}/tests/fixtures/{name}.json", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn vecf(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn dvec(v: &Value) -> DVector<f64> {
    DVector::from_vec(vecf(v))
}

fn mat(v: &Value) -> DMatrix<f64> {
    let rows: Vec<Vec<f64>> = v.as_array().unwrap().iter().map(vecf).collect();
    DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

/// `|a - b|_inf <= 1e-9 (1 + |b|_inf)`.
fn check(what: &str, robot: &str, k: usize, got: &[f64], want: &[f64]) {
    assert_eq!(got.len(), want.len(), "{robot} #{k} {what}: size");
    let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let err = got
        .iter()
        .zip(want)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(
        err <= 1e-9 * (1.0 + scale),
        "{robot} sample {k}: {what} differs by {err:e} (scale {scale:e})"
    );
}

fn run(robot: &str) {
    let fx = load(robot);
    let urdf = format!(
        "{}/../../{}",
        env!("CARGO_MANIFEST_DIR"),
        fx["urdf"].as_str().unwrap()
    );
    // The loader's inertia policy the fixture was made for (ANYmal C: `warn`, as Pinocchio).
    let policy: InertiaPolicy = fx["inertia"].as_str().unwrap_or("reject").parse().unwrap();
    let options = UrdfOptions {
        inertia: policy,
        ..UrdfOptions::default()
    };
    let model = Model::from_urdf_file_with(&urdf, &options).unwrap();
    let names: Vec<String> = fx["joint_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap().to_owned())
        .collect();
    assert_eq!(model.joint_names(), names, "{robot}: joint order");
    assert_eq!(model.nv, fx["nv"].as_u64().unwrap() as usize);
    assert_eq!(model.nq, fx["nq"].as_u64().unwrap() as usize);
    let mass = fx["total_mass"].as_f64().unwrap();
    assert!((model.total_mass() - mass).abs() < 1e-12 * mass);
    let mut data = Data::new(&model);
    let mut jac = Matrix6xX::zeros(model.nv);
    for (k, s) in fx["samples"].as_array().unwrap().iter().enumerate() {
        let q = dvec(&s["q"]);
        let v = dvec(&s["v"]);
        let a = dvec(&s["a"]);
        let tau = dvec(&s["tau"]);
        let fext: Vec<Force> = std::iter::once(Force::zero())
            .chain(
                s["fext"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|f| Force::from_vector(&Vector6::from_column_slice(&vecf(f)))),
            )
            .skip(1)
            .collect();
        assert_eq!(fext.len(), model.njoints());
        let c = |what: &str, got: &[f64], want: &Value| check(what, robot, k, got, &vecf(want));

        crba(&model, &mut data, &q).unwrap();
        let m_ref = mat(&s["M"]);
        check("M", robot, k, data.M.as_slice(), m_ref.as_slice());
        c(
            "nle",
            nonlinear_effects(&model, &mut data, &q, &v)
                .unwrap()
                .as_slice(),
            &s["nle"],
        );
        c(
            "g",
            generalized_gravity(&model, &mut data, &q)
                .unwrap()
                .as_slice(),
            &s["g"],
        );
        c(
            "rnea",
            rnea(&model, &mut data, &q, &v, &a, None)
                .unwrap()
                .as_slice(),
            &s["rnea"],
        );
        c(
            "rnea_fext",
            rnea(&model, &mut data, &q, &v, &a, Some(&fext))
                .unwrap()
                .as_slice(),
            &s["rnea_fext"],
        );
        c(
            "aba",
            aba(&model, &mut data, &q, &v, &tau, None)
                .unwrap()
                .as_slice(),
            &s["aba"],
        );
        c(
            "aba_fext",
            aba(&model, &mut data, &q, &v, &tau, Some(&fext))
                .unwrap()
                .as_slice(),
            &s["aba_fext"],
        );
        c(
            "com",
            center_of_mass(&model, &mut data, &q).unwrap().as_slice(),
            &s["com"],
        );
        jacobian_center_of_mass(&model, &mut data, &q).unwrap();
        let jc = mat(&s["Jcom"]);
        check("Jcom", robot, k, data.Jcom.as_slice(), jc.as_slice());
        centroidal_map(&model, &mut data, &q).unwrap();
        let ag = mat(&s["Ag"]);
        check("Ag", robot, k, data.Ag.as_slice(), ag.as_slice());
        let hg = centroidal_momentum(&model, &mut data, &q, &v).unwrap();
        c("hg", hg.to_vector().as_slice(), &s["hg"]);
        let dh = centroidal_map_bias(&model, &mut data, &q, &v).unwrap();
        c("dhg_bias", dh.to_vector().as_slice(), &s["dhg_bias"]);
        c("hg (bias pass)", data.hg.to_vector().as_slice(), &s["hg"]);

        forward_kinematics(&model, &mut data, &q).unwrap();
        for (name, x) in s["placements"].as_object().unwrap() {
            let f = model.frame_id(name).unwrap();
            let rot = mat(&x["rotation"]);
            check(
                &format!("R_W{name}"),
                robot,
                k,
                data.oMf[f].rotation.as_slice(),
                rot.as_slice(),
            );
            c(
                &format!("p_W{name}"),
                data.oMf[f].translation.as_slice(),
                &x["translation"],
            );
        }
        for (name, per_rf) in s["jacobians"].as_object().unwrap() {
            let f = model.frame_id(name).unwrap();
            for (key, rf) in [
                ("local", ReferenceFrame::Local),
                ("world", ReferenceFrame::World),
                ("local_world_aligned", ReferenceFrame::LocalWorldAligned),
            ] {
                forward_kinematics(&model, &mut data, &q).unwrap();
                frame_jacobian(&model, &data, f, rf, &mut jac).unwrap();
                let jr = mat(&per_rf[key]);
                check(
                    &format!("J {name} {key}"),
                    robot,
                    k,
                    jac.as_slice(),
                    jr.as_slice(),
                );
                let jdv = frame_jacobian_time_variation_times_v(&model, &mut data, &q, &v, f, rf)
                    .unwrap();
                c(
                    &format!("Jdot v {name} {key}"),
                    jdv.to_vector().as_slice(),
                    &s["jdot_v"][name][key],
                );
                let fv = frame_velocity(&model, &data, f, rf);
                c(
                    &format!("V {name} {key}"),
                    fv.to_vector().as_slice(),
                    &s["frame_velocity"][name][key],
                );
            }
        }
        let dt = s["integrate_dt"].as_f64().unwrap();
        let mut q_out = DVector::zeros(model.nq);
        integrate(&model, &q, &(&v * dt), &mut q_out).unwrap();
        // Compare on the manifold (continuous joints may differ by 2 pi).
        let mut gap = DVector::zeros(model.nv);
        difference(&model, &q_out, &dvec(&s["integrate"]), &mut gap).unwrap();
        check("integrate", robot, k, gap.as_slice(), &vec![0.0; model.nv]);
        let q2 = dvec(&s["q2"]);
        let mut dv = DVector::zeros(model.nv);
        difference(&model, &q, &q2, &mut dv).unwrap();
        c("difference", dv.as_slice(), &s["difference"]);
    }
}

#[test]
fn magneto_matches_pinocchio() {
    run("magneto");
}

#[test]
fn magneto_hexa_matches_pinocchio() {
    run("magneto_hexa");
}

#[test]
fn pendulum_matches_pinocchio() {
    run("pendulum");
}

#[test]
fn branched_prismatic_matches_pinocchio() {
    run("branched_prismatic");
}

#[test]
fn public_style_arm_matches_pinocchio() {
    run("public_style_arm");
}

/// ANYmal C (example-robot-data), whose front depth camera's inertia violates the triangle
/// inequality, loads with `InertiaPolicy::Warn` and has Pinocchio's dynamics to 1e-9.
#[test]
fn anymal_c_with_inertia_warn_matches_pinocchio() {
    run("anymal_c");
}
