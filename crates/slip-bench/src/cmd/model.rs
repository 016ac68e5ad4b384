//! `slip-bench model`: inspect a URDF model, or dump random-state reference data as JSON.
//!
//! Without `--json`: a summary (robot name, mass, nq/nv, joints in `q`/`v` order with limits,
//! feet). With `--json OUT`: for `--samples N` random states (seeded by `--seed S`) one JSON
//! object `{"urdf", "joint_names", "conventions", "samples": [{"q", "v", "tau", "M", "nle",
//! "aba", "com", "feet": {NAME: {"pos", "jac"}}}]}`, where `M` is the full mass matrix, `nle`
//! = `C(q, v) v + g`, `aba` the accelerations for `tau`, and each foot's Jacobian is 6 x nv in
//! the local-world-aligned frame (linear rows first).
//!
//! A URDF that still has Magneto's six virtual base joints is reported with a clear error
//! (`ModelError::VirtualBaseJoints`); `--root-link base_link` loads it with the free-flyer at
//! `base_link` instead (see `magneto_model::urdf`).
//!
//! `--inertia reject|warn|repair` is the loader's `InertiaPolicy` for a link whose inertia is
//! not physical (a real-world URDF such as ANYmal C's camera link): refuse the file (default),
//! load it as written (as Pinocchio does), or load the nearest physical inertia. What the
//! loader accepted or changed is printed as `note:` lines (on stderr with `--json`).

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use magneto_model::{
    Data, InertiaPolicy, JointKind, Model, ReferenceFrame, RobotSpec, UrdfOptions, aba,
    center_of_mass, crba, forward_kinematics, frame_jacobian, nonlinear_effects, random,
};
use nalgebra::{DVector, Matrix6xX};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};

/// Arguments of `slip-bench model`.
#[derive(Debug, Args)]
pub struct ModelArgs {
    /// Path to the URDF file.
    #[arg(long)]
    pub urdf: std::path::PathBuf,
    /// Feet: foot names of the robot spec (e.g. `AL,AR`) or any frame (link) names.
    /// Default: the robot spec's feet (every `*_foot_link` of a Magneto-like robot).
    #[arg(long, value_delimiter = ',')]
    pub feet: Option<Vec<String>>,
    /// Number of random states to dump with `--json`.
    #[arg(long, default_value_t = 10)]
    pub samples: usize,
    /// Seed of the random states.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Write the random-state dump to this JSON file instead of printing a summary.
    #[arg(long)]
    pub json: Option<std::path::PathBuf>,
    /// Attach the free-flyer at this link, dropping its ancestors (for URDFs with virtual
    /// base joints, e.g. `--root-link base_link`).
    #[arg(long)]
    pub root_link: Option<String>,
    /// What to do with a link whose inertia is not physical: refuse the file, load it as
    /// written (as Pinocchio does), or load the nearest physical inertia (reported).
    #[arg(long, value_enum, default_value_t = InertiaArg::Reject)]
    pub inertia: InertiaArg,
}

/// `--inertia`: the loader's [`InertiaPolicy`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum InertiaArg {
    /// Refuse the file, naming the link (the default).
    Reject,
    /// Load the inertia as written and report it.
    Warn,
    /// Load the nearest physical inertia and report the change.
    Repair,
}

impl From<InertiaArg> for InertiaPolicy {
    fn from(a: InertiaArg) -> Self {
        match a {
            InertiaArg::Reject => InertiaPolicy::Reject,
            InertiaArg::Warn => InertiaPolicy::Warn,
            InertiaArg::Repair => InertiaPolicy::Repair,
        }
    }
}

/// A foot to report: the name given and its frame index.
fn resolve_feet(model: &Model, args: &ModelArgs) -> Result<Vec<(String, usize)>> {
    let spec = RobotSpec::magneto(model).ok();
    match &args.feet {
        None => Ok(spec
            .map(|s| s.feet.into_iter().map(|f| (f.name, f.frame)).collect())
            .unwrap_or_default()),
        Some(names) => names
            .iter()
            .map(|n| {
                if let Some(f) = spec
                    .as_ref()
                    .and_then(|s| s.feet.iter().find(|f| &f.name == n))
                {
                    return Ok((n.clone(), f.frame));
                }
                let id = model
                    .frame_id(n)
                    .with_context(|| format!("--feet: no foot or frame named `{n}`"))?;
                Ok((n.clone(), id))
            })
            .collect(),
    }
}

fn rows(m: &nalgebra::DMatrix<f64>) -> Value {
    Value::Array(
        (0..m.nrows())
            .map(|i| json!(m.row(i).iter().copied().collect::<Vec<f64>>()))
            .collect(),
    )
}

/// Runs the subcommand.
pub fn run(args: &ModelArgs) -> Result<()> {
    let options = UrdfOptions {
        root_link: args.root_link.clone(),
        inertia: args.inertia.into(),
        ..UrdfOptions::default()
    };
    let model = Model::from_urdf_file_with(&args.urdf, &options)
        .with_context(|| format!("loading {}", args.urdf.display()))?;
    let feet = resolve_feet(&model, args)?;
    match &args.json {
        None => {
            let stdout = std::io::stdout();
            match print_summary(&model, &feet, &mut stdout.lock()) {
                // `slip-bench model ... | head` closes the pipe early: not an error.
                Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
                other => other.context("writing the summary"),
            }
        }
        Some(out) => {
            for w in &model.warnings {
                eprintln!("note: {w}");
            }
            let dump = dump(&model, &feet, args)?;
            std::fs::write(out, serde_json::to_string(&dump)?)
                .with_context(|| format!("writing {}", out.display()))?;
            eprintln!(
                "wrote {} samples of {} (nv = {}) to {}",
                args.samples,
                args.urdf.display(),
                model.nv,
                out.display()
            );
            Ok(())
        }
    }
}

fn print_summary(
    model: &Model,
    feet: &[(String, usize)],
    out: &mut impl std::io::Write,
) -> std::io::Result<()> {
    let spec = RobotSpec::magneto(model).ok();
    writeln!(
        out,
        "robot {}: mass {:.5} kg, nq = {}, nv = {}",
        model.name,
        model.total_mass(),
        model.nq,
        model.nv
    )?;
    writeln!(
        out,
        "free-flyer at link `{}` (q[0..7], v[0..6])",
        model.joints[0].link
    )?;
    writeln!(out, "joints in q/v order:")?;
    writeln!(
        out,
        "  {:>3} {:<20} {:<10} {:>20} {:>10} {:>10} {:>8} role",
        "v", "name", "type", "limits", "vel", "effort", "damping"
    )?;
    for (k, j) in model.joints.iter().enumerate().skip(1) {
        let (lo, hi) = (
            model.lower_position_limit[j.idx_q],
            model.upper_position_limit[j.idx_q],
        );
        let (kind, limits) = match j.kind {
            JointKind::Revolute { .. } if lo.is_finite() => (
                "revolute",
                format!("[{:.1}, {:.1}] deg", lo.to_degrees(), hi.to_degrees()),
            ),
            JointKind::Revolute { .. } => ("continuous", "none".to_owned()),
            JointKind::Prismatic { .. } => ("prismatic", format!("[{lo:.3}, {hi:.3}] m")),
            JointKind::FreeFlyer => ("free-flyer", String::new()),
        };
        let role = match &spec {
            Some(s) if s.actuated.contains(&k) => "actuated",
            Some(_) => "passive",
            None => "",
        };
        writeln!(
            out,
            "  {:>3} {:<20} {:<10} {:>20} {:>10.3} {:>10.3} {:>8.3} {}",
            j.idx_v,
            j.name,
            kind,
            limits,
            model.velocity_limit[j.idx_v],
            model.effort_limit[j.idx_v],
            model.damping[j.idx_v],
            role
        )?;
    }
    if feet.is_empty() {
        writeln!(out, "feet: none (no *_foot_link frames; use --feet)")?;
    } else {
        let names: Vec<String> = feet
            .iter()
            .map(|(n, f)| format!("{n} ({})", model.frames[*f].name))
            .collect();
        writeln!(out, "feet: {}", names.join(", "))?;
    }
    for w in &model.warnings {
        writeln!(out, "note: {w}")?;
    }
    Ok(())
}

fn dump(model: &Model, feet: &[(String, usize)], args: &ModelArgs) -> Result<Value> {
    let mut data = Data::new(model);
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let mut jac = Matrix6xX::zeros(model.nv);
    let mut samples = Vec::with_capacity(args.samples);
    for _ in 0..args.samples {
        let q = random(model, &mut rng);
        let v = DVector::from_fn(model.nv, |_, _| rng.random_range(-1.0..=1.0));
        let tau = DVector::from_fn(model.nv, |_, _| rng.random_range(-1.0..=1.0));
        crba(model, &mut data, &q)?;
        let m = rows(&data.M);
        let nle = nonlinear_effects(model, &mut data, &q, &v)?
            .as_slice()
            .to_vec();
        let acc = aba(model, &mut data, &q, &v, &tau, None)?
            .as_slice()
            .to_vec();
        let com = center_of_mass(model, &mut data, &q)?;
        forward_kinematics(model, &mut data, &q)?;
        let mut fj = serde_json::Map::new();
        for (name, f) in feet {
            frame_jacobian(
                model,
                &data,
                *f,
                ReferenceFrame::LocalWorldAligned,
                &mut jac,
            )?;
            let j = nalgebra::DMatrix::from_column_slice(6, model.nv, jac.as_slice());
            fj.insert(
                name.clone(),
                json!({"pos": data.oMf[*f].translation.as_slice(), "jac": rows(&j)}),
            );
        }
        samples.push(json!({
            "q": q.as_slice(), "v": v.as_slice(), "tau": tau.as_slice(), "M": m, "nle": nle,
            "aba": acc, "com": com.as_slice(), "feet": fj,
        }));
    }
    Ok(json!({
        "urdf": args.urdf.display().to_string(),
        "joint_names": model.joint_names(),
        "conventions": {
            "q": "[p_WB (3), quat_WB as x, y, z, w (4), joints]",
            "v": "[linear velocity of B in B (3), angular velocity of B in B (3), joint rates]",
            "gravity": model.gravity.as_slice(),
            "spatial_order": "[linear; angular]",
            "M": "full symmetric nv x nv joint-space mass matrix",
            "nle": "C(q, v) v + g(q)",
            "aba": "accelerations for tau (base: spatial acceleration of B in B)",
            "feet.pos": "world position of the foot frame origin (m)",
            "feet.jac": "6 x nv local-world-aligned Jacobian: J v = [velocity of the frame origin; angular velocity], world axes",
            "joint_order": "depth-first, children in lexicographic joint-name order",
        },
        "samples": samples,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(urdf: &str, feet: Option<Vec<String>>) -> ModelArgs {
        ModelArgs {
            urdf: format!("{}/../../assets/{urdf}", env!("CARGO_MANIFEST_DIR")).into(),
            feet,
            samples: 3,
            seed: 5,
            json: None,
            root_link: None,
            inertia: InertiaArg::Reject,
        }
    }

    fn mat(v: &Value) -> nalgebra::DMatrix<f64> {
        let rows: Vec<Vec<f64>> = serde_json::from_value(v.clone()).unwrap();
        nalgebra::DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
    }

    fn vec(v: &Value) -> DVector<f64> {
        DVector::from_vec(serde_json::from_value(v.clone()).unwrap())
    }

    #[test]
    fn dump_is_consistent() {
        let a = args("magneto.urdf", None);
        let model = Model::from_urdf_file(&a.urdf).unwrap();
        let feet = resolve_feet(&model, &a).unwrap();
        let d = dump(&model, &feet, &a).unwrap();
        assert_eq!(d["joint_names"].as_array().unwrap().len(), 24);
        let samples = d["samples"].as_array().unwrap();
        assert_eq!(samples.len(), 3);
        for s in samples {
            // M aba + nle = tau, M symmetric.
            let m = mat(&s["M"]);
            assert!((&m - m.transpose()).amax() < 1e-12);
            let r = &m * vec(&s["aba"]) + vec(&s["nle"]) - vec(&s["tau"]);
            assert!(r.amax() < 1e-8, "{}", r.amax());
            let f = s["feet"].as_object().unwrap();
            let names: Vec<&String> = f.keys().collect();
            assert_eq!(names, ["AL", "AR", "BL", "BR"]);
            let jac = mat(&f["AL"]["jac"]);
            assert_eq!((jac.nrows(), jac.ncols()), (6, 30));
            // The base's linear columns of a LWA Jacobian are the base rotation.
            let q = vec(&s["q"]);
            let rot = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                q[6], q[3], q[4], q[5],
            ));
            let r = rot.to_rotation_matrix().into_inner();
            assert!((jac.view((0, 0), (3, 3)) - r).amax() < 1e-12);
        }
        // Same seed, same dump.
        assert_eq!(d, dump(&model, &feet, &a).unwrap());
    }

    #[test]
    fn feet_by_frame_name_and_errors() {
        let a = args("test/pendulum.urdf", Some(vec!["tip".into()]));
        let model = Model::from_urdf_file(&a.urdf).unwrap();
        let feet = resolve_feet(&model, &a).unwrap();
        assert_eq!(feet, [("tip".to_string(), model.frame_id("tip").unwrap())]);
        let bad = args("test/pendulum.urdf", Some(vec!["nope".into()]));
        assert!(resolve_feet(&model, &bad).is_err());
        // No spec feet on a non-Magneto robot: empty by default, and the summary still prints.
        assert!(
            resolve_feet(&model, &args("test/pendulum.urdf", None))
                .unwrap()
                .is_empty()
        );
        let mut out = Vec::new();
        print_summary(&model, &feet, &mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert!(text.contains("hinge") && text.contains("nv = 7"), "{text}");
    }
}
