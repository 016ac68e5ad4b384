//! The crates as a new user sees them (issue 15): a scratch crate outside the workspace, with
//! path dependencies on the four library crates and on nothing else (no nalgebra, no rand),
//! must compile against their public API and re-exports only. A missing re-export, a type
//! that is not exported, or a path argument that does not take `&str` fails this test.
//!
//! It runs `cargo check --offline` on the scratch crate with the workspace's target directory
//! (artefacts are shared across runs: about 25 s on a cold cache on the project's 2-core
//! machine, a few seconds warm) and the workspace's `Cargo.lock` (the same dependency versions,
//! no network). `cargo check` is enough: what it guards is the API surface, and the examples'
//! tests (`tests/examples.rs` of each crate) run the same calls.
#![allow(missing_docs)]

use std::path::{Path, PathBuf};
use std::process::Command;

fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

/// What a user writes: every crate through its own name and its re-exports.
const MAIN_RS: &str = r#"//! A user's program: only the four crates, no direct nalgebra or rand.
use centroidal_planner::{PlanStatus, Planner, PlannerSettings, StepProblem};
use climb_sim::{Scene, SimSettings, Simulator};
use contact_estimator::{ContactEstimator, ContactMode, EstimatorSettings, FootInput};
use magneto_model::prelude::*;
use magneto_model::{InertiaPolicy, UrdfOptions, aba, crba, random};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = std::env::args().nth(1).unwrap_or_else(|| ".".into());
    // magneto-model: paths as &str, options, configuration helpers, rand and nalgebra types.
    let urdf = format!("{root}/assets/magneto.urdf");
    let options = UrdfOptions { inertia: InertiaPolicy::Warn, ..UrdfOptions::default() };
    let model = Model::from_urdf_file_with(urdf.as_str(), &options)?;
    let spec = RobotSpec::magneto(&model)?;
    let ar: usize = spec.foot("AR")?;
    let mut q = model.neutral();
    let quat: UnitQuaternion<f64> = UnitQuaternion::from_euler_angles(0.0, 1.0, 0.0);
    model.set_base_position_quaternion(&mut q, &Vector3::new(-0.3, 0.0, 0.55), &quat)?;
    model.set_base_pose(&mut q, &Se3::from_quaternion(&quat, Vector3::new(-0.3, 0.0, 0.55)))?;
    model.set_joint_position(&mut q, "AR_femur_joint", -0.2)?;
    let mut rng = StdRng::seed_from_u64(3);
    let q_rand: DVector<f64> = random(&model, &mut rng);
    let mut data = Data::new(&model);
    let mut m: DMatrix<f64> = DMatrix::zeros(model.nv, model.nv);
    m.copy_from(crba(&model, &mut data, &q_rand)?);
    let v = DVector::zeros(model.nv);
    let ddq = aba(&model, &mut data, &q_rand, &v, &v, None)?;
    let _: &magneto_model::nalgebra::DVector<f64> = ddq;
    let _: magneto_model::climb_core::spatial::Motion = magneto_model::Motion::zero();

    // climb-sim: scene file by &str, state valid after new, nalgebra through the re-export.
    let scene = Scene::from_json_file(format!("{root}/assets/scenes/slope.json").as_str())?;
    let mut sim = Simulator::new(model.clone(), spec.clone(), scene, SimSettings::default())?;
    let _p: climb_sim::nalgebra::Vector3<f64> = sim.foot_pose(ar).translation;
    let _: &climb_sim::magneto_model::Model = sim.model();
    let mut hold = sim.pd_hold_here(20.0, 3.0);
    sim.step_with(&mut hold)?;
    let _: usize = sim.foot_index("AR")?;

    // centroidal-planner: step file by &str, lookups by name.
    let problem = StepProblem::from_file(format!("{root}/assets/steps/flat_slope_BR.json"))?;
    let br: usize = problem.foot_index("BR")?;
    let mut planner = Planner::new(PlannerSettings::default())?;
    let solved = planner.plan(&problem)? == PlanStatus::Solved;
    let (p, _, _): (centroidal_planner::nalgebra::Vector3<f64>, _, _) =
        planner.climb_plan().com(0.1);

    // contact-estimator: usize foot indices, nalgebra through the re-export.
    let mut est = ContactEstimator::try_new(EstimatorSettings::default(), &["AR", "BR"])?;
    let f: usize = est.foot_id("BR")?;
    let out = est.update(f, &FootInput {
        v_C: contact_estimator::nalgebra::Vector3::new(0.02, 0.0, 0.0),
        f_C: contact_estimator::nalgebra::Vector3::new(3.0, 0.0, 10.0),
        mode: ContactMode::STANCE,
    })?;
    println!("{} {br} {solved} {} {}", m[(0, 0)], p.x, out.slip.alpha_s);
    Ok(())
}
"#;

fn manifest(ws: &Path) -> String {
    let dep = |name: &str| {
        format!(
            "{name} = {{ path = {:?} }}\n",
            ws.join("crates").join(name).display().to_string()
        )
    };
    format!(
        "[package]\nname = \"climb-scratch-user\"\nversion = \"0.0.0\"\nedition = \"2024\"\n\
         publish = false\n\n[dependencies]\n{}{}{}{}\n\
         # Not part of any enclosing workspace.\n[workspace]\n\n\
         # As the workspace, so that the dependencies' artefacts can be shared.\n\
         [profile.dev.package.\"*\"]\nopt-level = 2\n",
        dep("magneto-model"),
        dep("climb-sim"),
        dep("centroidal-planner"),
        dep("contact-estimator"),
    )
}

#[test]
fn a_scratch_crate_outside_the_workspace_compiles_with_path_dependencies() {
    let ws = workspace();
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::create_dir_all(dir.path().join("src")).unwrap();
    std::fs::write(dir.path().join("Cargo.toml"), manifest(&ws)).unwrap();
    std::fs::write(dir.path().join("src/main.rs"), MAIN_RS).unwrap();
    std::fs::copy(ws.join("Cargo.lock"), dir.path().join("Cargo.lock")).unwrap();
    // The workspace's target directory (CARGO_TARGET_TMPDIR is `<target>/tmp`).
    let target = Path::new(env!("CARGO_TARGET_TMPDIR")).parent().unwrap();
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let start = std::time::Instant::now();
    let out = Command::new(cargo)
        .current_dir(dir.path())
        .args(["check", "--offline", "--quiet", "--message-format", "short"])
        .env("CARGO_TARGET_DIR", target)
        .env_remove("RUSTFLAGS")
        .env_remove("CARGO_ENCODED_RUSTFLAGS")
        .output()
        .expect("cargo runs");
    assert!(
        out.status.success(),
        "the scratch crate does not compile against the public API:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    println!(
        "scratch crate checked in {:.1} s",
        start.elapsed().as_secs_f64()
    );
}
