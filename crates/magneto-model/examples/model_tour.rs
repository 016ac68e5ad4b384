//! A tour of `magneto-model` through its public API only (and its re-exports, so that a crate
//! depending on `magneto-model` alone can copy it): load a URDF, build a configuration, forward
//! kinematics, foot Jacobians, the mass matrix (CRBA) and forward dynamics (ABA).
//!
//! Run: `cargo run -p magneto-model --example model_tour [-- PATH.urdf]` (default: Magneto,
//! `assets/magneto.urdf`). `tests/examples.rs` runs it and checks what it prints.

use magneto_model::prelude::*;
use magneto_model::{aba, crba, forward_kinematics, frame_jacobian, nonlinear_effects, random};
use std::io::Write;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args().nth(1).unwrap_or_else(|| {
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/magneto.urdf").to_owned()
    });
    run(&path, &mut std::io::stdout().lock())
}

/// The tour on the URDF at `path`, printing `key: value` lines to `out`.
#[allow(non_snake_case)]
pub fn run(path: &str, out: &mut dyn Write) -> Result<(), Box<dyn std::error::Error>> {
    // 1. Load. Errors name the file (missing) or the offending link/joint (bad content).
    let model = Model::from_urdf_file(path)?;
    writeln!(out, "robot: {}", model.name)?;
    writeln!(out, "mass: {:.6} kg", model.total_mass())?;
    writeln!(out, "nq nv: {} {}", model.nq, model.nv)?;
    writeln!(out, "load warnings: {}", model.warnings.len())?;

    // 2. A configuration: base pose and joints by name, no slot arithmetic.
    let mut q = model.neutral();
    let quat_WB = UnitQuaternion::from_euler_angles(0.0, 0.4, 0.1); // roll, pitch, yaw (rad)
    model.set_base_position_quaternion(&mut q, &Vector3::new(0.1, 0.0, 0.3), &quat_WB)?;
    let spec = RobotSpec::magneto(&model).ok();
    if let Some(spec) = &spec {
        // Bend every femur joint (Magneto-like robots; any 1-dof joint name works).
        for foot in &spec.feet {
            model.set_joint_position(&mut q, &format!("{}_femur_joint", foot.name), -0.3)?;
        }
    }
    let X_WB = model.base_pose(&q)?;
    writeln!(
        out,
        "base position: {:.4} {:.4} {:.4}",
        X_WB.translation.x, X_WB.translation.y, X_WB.translation.z
    )?;

    // 3. Forward kinematics: every frame's pose in `data.oMf`.
    let mut data = Data::new(&model);
    forward_kinematics(&model, &mut data, &q)?;
    let feet: Vec<(String, usize)> = match &spec {
        Some(s) => s.feet.iter().map(|f| (f.name.clone(), f.frame)).collect(),
        None => vec![(model.frames[1].name.clone(), 1)],
    };
    for (name, frame) in &feet {
        let p = data.oMf[*frame].translation;
        writeln!(out, "foot {name} p_WF: {:.4} {:.4} {:.4}", p.x, p.y, p.z)?;
    }

    // 4. Jacobians: J v is the foot velocity (LocalWorldAligned: world axes, [linear; angular]).
    //    Check it against a finite difference of the foot position along q (+) h v.
    let mut rng = StdRng::seed_from_u64(7);
    let v = DVector::from_fn(model.nv, |_, _| rng.random_range(-1.0..=1.0));
    let mut jac = Matrix6xX::zeros(model.nv);
    let h = 1e-6;
    let mut q_h = q.clone();
    magneto_model::integrate(&model, &q, &(&v * h), &mut q_h)?;
    let mut data_h = Data::new(&model);
    forward_kinematics(&model, &mut data_h, &q_h)?;
    let mut worst_fd: f64 = 0.0;
    for (_, frame) in &feet {
        frame_jacobian(
            &model,
            &data,
            *frame,
            ReferenceFrame::LocalWorldAligned,
            &mut jac,
        )?;
        let v_WF = (&jac * &v).fixed_rows::<3>(0).into_owned();
        let fd = (data_h.oMf[*frame].translation - data.oMf[*frame].translation) / h;
        worst_fd = worst_fd.max((v_WF - fd).amax());
    }
    writeln!(out, "jacobian vs finite difference: {worst_fd:.3e}")?;

    // 5. CRBA and ABA. Both return a borrow of `data` (zero copy, no allocation). To keep M
    //    while calling another algorithm on the same `data`, copy it into a matrix allocated
    //    once (`copy_from` does not allocate) or use a second `Data`.
    let mut M = DMatrix::zeros(model.nv, model.nv);
    M.copy_from(crba(&model, &mut data, &q)?);
    writeln!(out, "M symmetric: {:.3e}", (&M - M.transpose()).amax())?;
    writeln!(out, "M[0][0] (total mass): {:.6}", M[(0, 0)])?;
    let tau = DVector::from_fn(model.nv, |_, _| rng.random_range(-1.0..=1.0));
    let nle = nonlinear_effects(&model, &mut data, &q, &v)?.clone_owned();
    let ddq = aba(&model, &mut data, &q, &v, &tau, None)?;
    // ABA solves M ddq + nle = tau without forming M.
    let residual = (&M * ddq + &nle - &tau).amax();
    writeln!(out, "aba residual |M ddq + nle - tau|: {residual:.3e}")?;

    // 6. Random configurations for tests and benchmarks (seeded, reproducible).
    let q_rand = random(&model, &mut rng);
    writeln!(
        out,
        "random q within limits: {}",
        (7..model.nq).all(|k| q_rand[k] >= model.lower_position_limit[k]
            && q_rand[k] <= model.upper_position_limit[k])
    )?;
    Ok(())
}
