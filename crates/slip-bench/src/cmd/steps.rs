//! `slip-bench steps`: the paper's step problems (section 6.1) from the state the robot settles
//! into in the simulator.
//!
//! The authors' planner reads its contact set and initial CoM from the running simulation, not
//! from the nominal joint angles of the start pose. We do the same: load the scene, set each
//! foot's true `mu` and `f_m`, hold the initial joint angles with a joint PD for `--settle`
//! seconds with the magnets on (the passive gimbals seat the pads on their panels), and read
//! from the settled state:
//! - each foot's pad centre `p_WF` (m, world frame `W`) and contact-frame orientation: the foot
//!   frame turned by the smallest rotation that makes its `z` the panel normal (into the robot);
//! - the whole-body CoM `p_a` (m, `W`) and the base orientation `R_WB`.
//!
//! For every swing foot, in the paper's order (left-bottom AR, right-top BL, left-top BR,
//! right-bottom AL), the swing displacement is the part of `R_WB (-step, 0, 0)` tangent to the
//! swing foot's panel (the robot climbs along `-x_B`) and the goal CoM is
//! `p_b = p_a + dp / n_feet` (the body follows the centroid of the feet). The files are the
//! input of `slip-bench plan` (`docs/step-input.md`); `docs/planner.md` section 4 records what
//! the planner makes of them.

// Monogram frame names (`R_WB`, `X_WF`), docs/conventions.md.
#![allow(non_snake_case)]

use std::path::PathBuf;

use anyhow::{Context, anyhow, bail};
use centroidal_planner::{
    FootInput, Phase, PlanStatus, Planner, PlannerSettings, StepInput, StepProblem,
};
use clap::{Args, ValueEnum};
use climb_sim::{Scene, SceneSpec, SimSettings, Simulator};
use magneto_model::{Data, Model, RobotSpec, center_of_mass};
use nalgebra::{Quaternion, Rotation3, UnitQuaternion, Vector3};

/// The paper's swing order: left-bottom, right-top, left-top, right-bottom (PAPER-NOTES 6).
pub const PAPER_ORDER: [&str; 4] = ["AR", "BL", "BR", "AL"];

/// The two scenarios of section 6.1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Scenario {
    /// The 1 rad slope; the poor AR foot has `mu = 0.3, f_m = 30 N`, the others `0.5 / 70 N`;
    /// step 0.1 m; durations `[0.25, 0.30, 0.10]` s (Table 3's 0.65 s horizon).
    FlatSlope,
    /// The hexagonal column (non-coplanar faces); all feet `mu = 0.5, f_m = 70 N`; step
    /// 0.07 m; durations `[0.30, 0.35, 0.15]` s (Table 3's 0.8 s horizon).
    Hexagonal,
}

/// Everything that defines one scenario's step problems.
#[derive(Debug, Clone)]
pub struct Preset {
    /// File prefix (`<prefix>_<foot>.json`).
    pub prefix: &'static str,
    /// The simulator scene.
    pub scene: SceneSpec,
    /// Per-foot `(name, mu, f_m [N])`, true in the simulator and known to the planner.
    pub feet: [(&'static str, f64, f64); 4],
    /// Step length along `-x_B`, m.
    pub step: f64,
    /// `[T1, T2, T3]`, s.
    pub durations: [f64; 3],
}

impl Scenario {
    /// The scenario's parameters (PAPER-NOTES sections 5 and 6).
    pub fn preset(self) -> Preset {
        match self {
            Scenario::FlatSlope => Preset {
                prefix: "flat_slope",
                scene: Scene::slope(),
                feet: [
                    ("AL", 0.5, 70.0),
                    ("AR", 0.3, 30.0),
                    ("BL", 0.5, 70.0),
                    ("BR", 0.5, 70.0),
                ],
                step: 0.1,
                durations: [0.25, 0.30, 0.10],
            },
            Scenario::Hexagonal => Preset {
                prefix: "hexagonal",
                scene: Scene::hexagonal_column(),
                feet: [
                    ("AL", 0.5, 70.0),
                    ("AR", 0.5, 70.0),
                    ("BL", 0.5, 70.0),
                    ("BR", 0.5, 70.0),
                ],
                step: 0.07,
                // The logged runs used [0.30, 0.05 + 0.25, 0.10] = 0.70 s; the paper's
                // horizon is 0.8 s: the extra 0.1 s is split between swing and post-swing.
                durations: [0.30, 0.35, 0.15],
            },
        }
    }
}

/// Arguments of `slip-bench steps`.
#[derive(Debug, Args)]
pub struct StepsArgs {
    /// Which scenario of section 6.1.
    #[arg(long, value_enum)]
    pub scenario: Scenario,
    /// Directory the four step files are written to (created if missing).
    #[arg(long, default_value = "assets/steps")]
    pub out_dir: PathBuf,
    /// Robot model (URDF with a free-flyer root).
    #[arg(long, default_value = "assets/magneto.urdf")]
    pub urdf: PathBuf,
    /// Settling time in the simulator before the state is read, s.
    #[arg(long, default_value_t = 2.0)]
    pub settle: f64,
}

/// Runs the subcommand: writes `<prefix>_<foot>.json` for the four swing feet and prints what
/// the planner makes of each.
pub fn run(args: &StepsArgs) -> anyhow::Result<()> {
    let model = Model::from_urdf_file(&args.urdf)
        .with_context(|| format!("loading {}", args.urdf.display()))?;
    let preset = args.scenario.preset();
    let steps = settled_steps(&model, &preset, args.settle)?;
    std::fs::create_dir_all(&args.out_dir)
        .with_context(|| format!("creating {}", args.out_dir.display()))?;
    let mut planner = Planner::new(PlannerSettings::default())?;
    for input in &steps {
        let path = args
            .out_dir
            .join(format!("{}_{}.json", preset.prefix, input.swing_foot));
        let json = serde_json::to_string_pretty(input)?;
        std::fs::write(&path, json + "\n")
            .with_context(|| format!("writing {}", path.display()))?;
        let problem = StepProblem::try_from(input.clone())?;
        let status = planner.plan(&problem)?;
        let plan = planner.climb_plan();
        let margin = |phase| plan.min_margin(phase).unwrap_or(f64::NAN);
        match status {
            PlanStatus::Solved => println!(
                "{}: solved, alpha {:.4} m/s^2, min margins pre/swing/post {:.2}/{:.2}/{:.2} N",
                path.display(),
                plan.alpha(),
                margin(Phase::PreSwing),
                margin(Phase::Swing),
                margin(Phase::PostSwing)
            ),
            PlanStatus::Infeasible(inf) => println!(
                "{}: INFEASIBLE, {:.3} N at foot {} in {}",
                path.display(),
                inf.violation,
                problem.feet[inf.foot].name,
                inf.phase
            ),
        }
    }
    Ok(())
}

/// Settles the robot in the preset's scene and builds one step problem per swing foot, in
/// [`PAPER_ORDER`].
///
/// # Errors
/// Simulator errors (bad scene, divergence while settling), a foot of the preset missing
/// from the robot, or a foot not touching a panel after settling.
pub fn settled_steps(
    model: &Model,
    preset: &Preset,
    settle: f64,
) -> anyhow::Result<Vec<StepInput>> {
    if !(settle.is_finite() && settle >= 0.0) {
        bail!("--settle must be a finite non-negative time, got {settle}");
    }
    let spec = RobotSpec::magneto(model)?;
    let scene = Scene::try_from_spec(preset.scene.clone())?;
    let mut sim = Simulator::new(model.clone(), spec, scene, SimSettings::default())?;
    for &(name, mu, f_m) in &preset.feet {
        sim.set_foot_params_by_name(name, mu, f_m)
            .with_context(|| format!("foot {name} of the preset"))?;
    }
    let mut hold = sim.pd_hold_here(20.0, 3.0);
    let n = (settle / sim.settings().dt).round() as usize;
    for _ in 0..n {
        sim.step_with(&mut hold)?;
    }
    sim.step1()?;

    let mut data = Data::new(model);
    let p_a = center_of_mass(model, &mut data, sim.q())?;
    let q = sim.q();
    let R_WB = UnitQuaternion::from_quaternion(Quaternion::new(q[6], q[3], q[4], q[5]));
    let mut feet = Vec::with_capacity(preset.feet.len());
    let mut normals = Vec::with_capacity(preset.feet.len());
    for &(name, mu, f_m) in &preset.feet {
        let k = sim.foot_index(name)?;
        let sensor = &sim.sensors().feet[k];
        let panel = sensor
            .panel
            .filter(|_| sensor.in_contact)
            .ok_or_else(|| anyhow!("foot {name} is not on a panel after {settle} s"))?;
        let n = sim.scene().panels[panel].normal();
        let X_WF = sim.foot_pose(k);
        let z = X_WF.rotation * Vector3::z();
        let turn = smallest_turn(&z, &n);
        let R_WC = UnitQuaternion::from_rotation_matrix(
            &(turn * Rotation3::from_matrix_unchecked(X_WF.rotation)),
        );
        let c = R_WC.quaternion();
        feet.push(FootInput {
            name: name.to_string(),
            position: X_WF.translation.into(),
            orientation_xyzw: [c.i, c.j, c.k, c.w],
            mu,
            f_m,
        });
        normals.push(n);
    }
    let dpos = R_WB * Vector3::new(-preset.step, 0.0, 0.0);
    let mut steps = Vec::with_capacity(PAPER_ORDER.len());
    for swing in PAPER_ORDER {
        let k = feet
            .iter()
            .position(|f| f.name == swing)
            .ok_or_else(|| anyhow!("swing foot {swing} is not in the preset"))?;
        let n = normals[k];
        let dp = dpos - n * dpos.dot(&n);
        let p_b = p_a + dp / feet.len() as f64;
        steps.push(StepInput {
            mass: data.mass,
            gravity: sim.scene().gravity.into(),
            feet: feet.clone(),
            swing_foot: swing.to_string(),
            swing_displacement: dp.into(),
            com_initial: p_a.into(),
            com_initial_velocity: None,
            com_goal: p_b.into(),
            durations: preset.durations,
            angular_momentum_rate: [0.0; 3],
        });
    }
    Ok(steps)
}

/// The smallest rotation taking unit vector `a` onto unit vector `b` (identity when they are
/// parallel to rounding; the seated pads are within 1e-5 rad of their panel normals).
fn smallest_turn(a: &Vector3<f64>, b: &Vector3<f64>) -> Rotation3<f64> {
    let axis = a.cross(b);
    let s = axis.norm();
    if s < 1e-12 {
        return Rotation3::identity();
    }
    Rotation3::from_axis_angle(&nalgebra::Unit::new_unchecked(axis / s), s.atan2(a.dot(b)))
}
