//! The simulator: time stepping on the configuration manifold with exact Coulomb contacts,
//! magnets, joint damping, torque limits and joint position limits.
//!
//! # Step (semi-implicit Euler / Moreau-Jean velocity-level time stepping)
//! With `M~ = M(q) + dt D` (`D` the URDF joint damping, applied implicitly),
//!
//! ```text
//! v_0    = v + M~^-1 dt (tau + J_m^T f_magnet - h(q, v) - D v)
//! v_pred = v_0 + M~^-1 J^T lambda_warm        (the last step's impulses)
//! v_free = v + M~^-1 dt (tau + J_m^T f_magnet - h(q, (v + v_pred)/2) - D v)
//! v+     = v_free + M~^-1 J^T lambda          (lambda from the contact solver)
//! q+     = integrate(q, dt v+)                (exponential map on the free-flyer)
//! ```
//!
//! where `h = C(q, v) v + g(q)` (RNEA). With [`SimSettings::midpoint_bias`] (the default) the
//! velocity-product forces are re-evaluated once at the midpoint velocity of the predicted
//! motion (predictor-corrector); without it `v_free = v_0` (plain semi-implicit Euler). `J`
//! stacks the contact-point Jacobians (3 rows per touching rim point, in the panel's contact
//! frame `C`) and the 1-row joint-limit Jacobians.
//! The Delassus matrix `W = J M~^-1 J^T` is built with the tree-sparse `L^T L` factorisation
//! ([`crate::ltl`]) and solved exactly by [`crate::solver`].
//!
//! # Stabilisation
//! Constraints are imposed on the end-of-step velocity with a position bias: for a rim point
//! (or joint limit) at signed gap `phi`, the normal velocity must satisfy
//! `u_n >= -phi / dt` if `phi >= 0` (speculative contact: an approaching point may close the gap
//! exactly, never cross it) and `u_n >= -beta (phi + slop) / dt` if `phi < -slop` (penetration
//! from rotation/linearisation is removed at rate `beta` per step, default 0.2). The rim points
//! of one pad get these biases through one rigid correction twist fitted to them (see
//! `Simulator::pad_biases`), so the bias vector lies in the range of the pad's rigid motion and
//! the contact problem has no component of `b` in the null space of `W`. Nothing is soft: no
//! compliance, no regularisation.
//!
//! # Split step (MuJoCo style)
//! [`Simulator::step1`] computes kinematics, dynamics terms, contacts and the sensors;
//! the controller reads [`Simulator::sensors`]; [`Simulator::step2`] applies the command and
//! integrates. [`Simulator::step_with`] does all three with a [`Controller`].

use climb_core::spatial::{Force, Motion, Se3, quat_exp};
use magneto_model::{
    Data, JointKind, Model, ReferenceFrame, RobotSpec, crba, frame_jacobian,
    nonlinear_effects_at_placements, update_frame_placements,
};
use nalgebra::{DVector, Matrix3, Matrix6xX, UnitQuaternion, Vector2, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::controller::{Command, Controller, JointPdHold};
use crate::error::SimError;
use crate::ltl::{NO_PARENT, TreeCholesky};
use crate::magnet::{MagnetLaw, validate_contact_params};
use crate::panel::nearest_panel;
use crate::scene::Scene;
use crate::sensor::{FootSensor, SensorNoise, Sensors};
use crate::solver::{BlockKind, ContactSolver, SolveStatus, SolverSettings};

/// Simulator settings. Every field documents its default.
#[derive(Debug, Clone, PartialEq)]
pub struct SimSettings {
    /// Time step, s (default 0.001: 1 kHz).
    pub dt: f64,
    /// Magnet law (default [`MagnetLaw::default`]).
    pub magnet: MagnetLaw,
    /// Contact solver settings (default [`SolverSettings::default`]).
    pub solver: SolverSettings,
    /// Pad radius, m (default 0.025): rim points sit on this circle in the foot frame's xy
    /// plane.
    pub pad_radius: f64,
    /// Rim points per pad (default 3: the fewest with which a seated pad resists tipping in
    /// every direction; their triangle's inradius is half the pad radius). 4 gives a square
    /// support polygon at about 20 % more step time.
    pub rim_points: usize,
    /// Angle of the first rim point from `+x_F` about `z_F`, rad (default 0). With 4 rim points
    /// at radius `sqrt(2) a` and phase `pi/4` the pad is the square `[-a, a]^2`: the contact
    /// wrench cone rectangle of a whole-body controller with half-sizes `a`.
    pub rim_phase: f64,
    /// A rim point closer than this to a panel (m) is a contact candidate (default 0.002).
    pub contact_margin: f64,
    /// How deep behind a panel a point still counts as touching it, m (default 0.02).
    pub contact_depth: f64,
    /// Penetration correction rate per step `beta` (default 0.2).
    pub baumgarte: f64,
    /// Penetration depth left uncorrected, m (default 1e-6): the correction velocity
    /// `beta (phi + slop) / dt` starts below it, so rounding-level penetrations do not make a
    /// seated pad rock.
    pub penetration_slop: f64,
    /// Torque limit of the actuated joints, N m (default 5, PAPER-NOTES §1).
    pub torque_limit: f64,
    /// Passive joint spring towards 0, N m/rad (default 0; the authors used 5 on the gimbals).
    pub passive_stiffness: f64,
    /// Spring of the passive joint that carries each foot frame (Magneto's third gimbal, the
    /// pad's rotation about its normal), N m/rad, in place of `passive_stiffness` on that
    /// joint; `None` (default) uses `passive_stiffness`. See docs/climbing.md section 11: in
    /// stance this joint turns with the coxa, so its spring loads the pad in yaw by the
    /// stiffness times the leg's sweep.
    pub pad_yaw_stiffness: Option<f64>,
    /// Enforce joint position limits as constraints (default `true`).
    pub joint_limits: bool,
    /// A joint closer than this to a limit (rad or m) gets a limit row (default 0.02).
    pub limit_margin: f64,
    /// Distance of the pad centre below which a foot reports contact, m (default 0.005).
    pub contact_flag_distance: f64,
    /// A step whose velocity exceeds this (any component) reports divergence (default 1e3).
    pub max_velocity: f64,
    /// Evaluate the velocity-product forces `h(q, v)` at the midpoint velocity of the predicted
    /// motion instead of at the start of the step (default `true`). One predictor-corrector
    /// pass: the prediction is the free motion plus the last step's contact impulses (the warm
    /// start), so a robot at rest predicts rest; it costs one extra RNEA on the step's joint
    /// placements, one impulse scatter and 1.5 tree solves, about 1.8 us. On a free-floating
    /// Magneto it drifts 0.057 % in energy and 0.10 % in momentum over 10 s at 1 kHz, within the
    /// issue's 0.4 % / 0.2 % for semi-implicit Euler, which the `false` setting is and which
    /// drifts 0.46 % / 0.13 % on the same state; both are first order.
    pub midpoint_bias: bool,
    /// Impose the contact rows on the point velocities at the step's midpoint configuration,
    /// `J v+ + dt/2 Jdot v` with the pad's bias acceleration `Jdot v` at the start of the step
    /// (default `true`). Velocity-level rows at the start configuration (`false`, Moreau-Jean
    /// as usual) let a sticking pad drift by `dt^2/2 Jdot v` every step, since
    /// `p(q (+) dt v+) = p(q) + dt J v+ + dt^2/2 Jdot v + O(dt^3)`, and its sensed velocity at
    /// the next step reads `dt Jdot v`: first order in `dt`, quadratic in the body's speed
    /// (measured on the slope with the pads held by friction and the body yawing at 1.1 rad/s:
    /// 85 um of drift in 1 s and 0.42 mm/s of sensed slip, halving with `dt`; with the midpoint
    /// rows 0.04 um, quartering with `dt`, and 0.21 mm/s: the state's `J(q+) v+` is still
    /// `dt/2 Jdot v`, the velocity of a midpoint scheme read at the end point; in the climbing
    /// loop, with the body moving at 0.9 m/s, every pad read 10-15 mm/s with its force at half
    /// its friction limit). The pad's rigid bias field (no centripetal term) keeps `b` in the
    /// range of the pad's rigid motion.
    pub midpoint_contacts: bool,
    /// Sensor noise (default none).
    pub noise: SensorNoise,
    /// Seed of the noise generator (default 0).
    pub seed: u64,
}

impl Default for SimSettings {
    fn default() -> Self {
        Self {
            dt: 1e-3,
            magnet: MagnetLaw::default(),
            solver: SolverSettings::default(),
            pad_radius: 0.025,
            rim_points: 3,
            rim_phase: 0.0,
            contact_margin: 0.002,
            contact_depth: 0.02,
            baumgarte: 0.2,
            penetration_slop: 1e-6,
            torque_limit: 5.0,
            passive_stiffness: 0.0,
            pad_yaw_stiffness: None,
            joint_limits: true,
            limit_margin: 0.02,
            contact_flag_distance: 0.005,
            max_velocity: 1e3,
            midpoint_bias: true,
            midpoint_contacts: true,
            noise: SensorNoise::default(),
            seed: 0,
        }
    }
}

/// Run-time contact parameters of one foot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootParams {
    /// Friction coefficient (>= 0).
    pub mu: f64,
    /// Magnet pull at contact, N (>= 0).
    pub f_m: f64,
    /// Magnet switch.
    pub magnet_on: bool,
}

/// One touching rim point of the current step.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ActivePoint {
    foot: usize,
    rim: usize,
    panel: usize,
    row: usize,
    r_WFP: Vector3<f64>,
    R_WC: Matrix3<f64>,
}

/// The simulator: a constant part (robot model, spec, scene, settings) and the state with
/// every preallocated buffer. Nothing allocates in [`step1`](Self::step1) and
/// [`step2`](Self::step2).
#[derive(Debug, Clone)]
pub struct Simulator {
    model: Model,
    spec: RobotSpec,
    scene: Scene,
    settings: SimSettings,
    act_q: Vec<usize>,
    act_v: Vec<usize>,
    passive_q: Vec<usize>,
    /// Spring of each passive joint (order of `passive_q`), N m/rad.
    passive_k: Vec<f64>,
    passive_v: Vec<usize>,
    /// 1-dof joints with finite limits: (idx_q, idx_v, lower, upper).
    limited: Vec<(usize, usize, f64, f64)>,
    rim_F: Vec<Vector3<f64>>,
    // State.
    q: DVector<f64>,
    v: DVector<f64>,
    time: f64,
    steps: u64,
    feet: Vec<FootParams>,
    // Workspaces.
    data: Data,
    chol: TreeCholesky,
    jac_foot: Vec<Matrix6xX<f64>>,
    x_WF: Vec<Se3>,
    magnet_panel: Vec<Option<(usize, f64)>>,
    magnet_pull: Vec<f64>,
    /// `dt D`: the implicit damping added to the mass matrix's diagonal (`nv`).
    damping_shift: Vec<f64>,
    h: DVector<f64>,
    tau: DVector<f64>,
    v_free: DVector<f64>,
    v_mid: DVector<f64>,
    tmp: DVector<f64>,
    q_next: DVector<f64>,
    /// Packed `Y = L^-T J^T` rows: row `i` holds its values on `paths[row_path[i]]`
    /// (`cap x path_max`, row-major).
    yp: Vec<f64>,
    path_max: usize,
    solver: ContactSolver,
    points: Vec<ActivePoint>,
    /// Active joint-limit rows: (idx_q, idx_v, sign, limit).
    limit_rows: Vec<(usize, usize, f64, f64)>,
    /// Path (index in `paths`) of each constraint row.
    row_path: Vec<usize>,
    /// Root-to-leaf DOF chains, ascending: `paths[k]` for foot `k` supports the foot's body;
    /// `paths[nf + d]` is the chain of DOF `d` (joint-limit rows). A row's Jacobian and its
    /// `L^-T J^T` are non-zero only on its path.
    paths: Vec<Vec<usize>>,
    /// Length of the common prefix of paths `a` and `b` at `a * npaths + b`.
    lcp: Vec<usize>,
    /// Per foot: `L^-T J_F^T` on the foot's path for the pad-centre Jacobian `J_F` rotated into
    /// the contact frame of panel `jc_panel[foot]`, as 6 rows (linear x, y, z, angular x, y, z)
    /// of stride `path_max` (`6 nf x path_max`); a point's `Y` rows combine them.
    zc: Vec<f64>,
    jc_panel: Vec<usize>,
    /// Stabilisation bias of each active point in `C` (m/s): the velocity, at the point, of the
    /// rigid pad correction twist fitted to the per-point gap biases (see
    /// `Simulator::pad_biases`).
    bias_C: Vec<Vector3<f64>>,
    /// Pad-centre twist `(linear, angular)` of each foot under `v_free`, in `W`
    /// (`LocalWorldAligned`), filled on demand by `fill_b`.
    twist_F: Vec<Option<(Vector3<f64>, Vector3<f64>)>>,
    /// Pad-centre bias acceleration `Jdot v` of each foot at the start of the step (classical
    /// linear acceleration of the centre, angular acceleration; `W`), m/s^2 and rad/s^2.
    bias_acc_F: Vec<(Vector3<f64>, Vector3<f64>)>,
    /// Signed gap (m) and own normal bias (m/s) of each active point.
    point_gap: Vec<f64>,
    point_own_bias: Vec<f64>,
    warm_points: Vec<Option<(usize, Vector3<f64>)>>,
    warm_points_next: Vec<Option<(usize, Vector3<f64>)>>,
    warm_limits: Vec<[f64; 2]>,
    point_force_W: Vec<Vector3<f64>>,
    /// Whether `point_force_W` holds the forces of a step from the current trajectory (false
    /// after construction and [`Simulator::set_state`], until the next `step2`).
    forces_valid: bool,
    stepped1: bool,
    last_status: SolveStatus,
    command: Command,
    sensors: Sensors,
    rng: ChaCha8Rng,
}

fn model_err(e: magneto_model::ModelError) -> SimError {
    SimError::Model {
        reason: e.to_string(),
    }
}

impl Simulator {
    /// Builds a simulator for `model` (free-flyer root) with `spec`'s feet in `scene`. The
    /// scene's gravity replaces the model's; its per-foot parameters and initial state are
    /// applied (joints not listed start at 0, the base at the origin if there is no initial
    /// state).
    ///
    /// # Errors
    /// [`SimError::InvalidParameter`] for bad settings, [`SimError::UnknownFoot`] for a foot
    /// named in the scene that the spec does not have, [`SimError::Model`] for an unknown joint
    /// in the initial state or a model failure.
    pub fn new(
        mut model: Model,
        spec: RobotSpec,
        scene: Scene,
        settings: SimSettings,
    ) -> Result<Self, SimError> {
        validate_settings(&settings)?;
        model.gravity = scene.gravity;
        let nv = model.nv;
        let nq = model.nq;
        let act_q = spec
            .actuated
            .iter()
            .map(|&j| model.joints[j].idx_q)
            .collect();
        let act_v = spec.actuated_v_indices(&model);
        let passive_q = spec
            .passive
            .iter()
            .map(|&j| model.joints[j].idx_q)
            .collect();
        let passive_v = spec.passive_v_indices(&model);
        let passive_k = spec
            .passive_carries_foot(&model)
            .into_iter()
            .map(|foot| match settings.pad_yaw_stiffness {
                Some(y) if foot => y,
                _ => settings.passive_stiffness,
            })
            .collect();
        let mut limited = Vec::new();
        for j in &model.joints[1..] {
            let finite = matches!(
                j.kind,
                JointKind::Revolute {
                    continuous: false,
                    ..
                } | JointKind::Prismatic { .. }
            );
            let (lo, hi) = (
                model.lower_position_limit[j.idx_q],
                model.upper_position_limit[j.idx_q],
            );
            if finite && lo.is_finite() && hi.is_finite() && lo < hi {
                limited.push((j.idx_q, j.idx_v, lo, hi));
            }
        }
        // DOF parent table for the tree factorisation.
        let mut dof_parent = vec![NO_PARENT; nv];
        for (ji, j) in model.joints.iter().enumerate() {
            for k in 0..j.nv {
                let d = j.idx_v + k;
                dof_parent[d] = if k > 0 {
                    d - 1
                } else if ji == 0 {
                    NO_PARENT
                } else {
                    let p = &model.joints[model.parents[ji]];
                    p.idx_v + p.nv - 1
                };
            }
        }
        let nf = spec.feet.len();
        let np = settings.rim_points;
        let rim_F = (0..np)
            .map(|k| {
                let a = settings.rim_phase + std::f64::consts::TAU * k as f64 / np as f64;
                Vector3::new(
                    settings.pad_radius * a.cos(),
                    settings.pad_radius * a.sin(),
                    0.0,
                )
            })
            .collect();
        let cap = 3 * nf * np + limited.len();
        let mut feet = Vec::with_capacity(nf);
        let default_foot = scene.spec.default_foot;
        for foot in &spec.feet {
            let p = scene
                .spec
                .feet
                .get(&foot.name)
                .copied()
                .or(default_foot)
                .map_or(
                    FootParams {
                        mu: 0.7,
                        f_m: 0.0,
                        magnet_on: false,
                    },
                    |s| FootParams {
                        mu: s.mu,
                        f_m: s.f_m,
                        magnet_on: s.magnet_on,
                    },
                );
            feet.push(p);
        }
        for name in scene.spec.feet.keys() {
            if spec.foot(name).is_err() {
                return Err(SimError::UnknownFoot { name: name.clone() });
            }
        }
        let n_act = spec.actuated.len();
        let data = Data::new(&model);
        // Root-to-leaf DOF chains (ascending) of each foot body and of each DOF.
        let chain = |mut d: usize| {
            let mut s = Vec::new();
            while d != NO_PARENT {
                s.push(d);
                d = dof_parent[d];
            }
            s.reverse();
            s
        };
        let mut paths = Vec::with_capacity(nf + nv);
        for foot in &spec.feet {
            let j = &model.joints[model.frames[foot.frame].parent];
            paths.push(chain(j.idx_v + j.nv - 1));
        }
        for d in 0..nv {
            paths.push(chain(d));
        }
        let npaths = paths.len();
        let mut lcp = vec![0; npaths * npaths];
        for a in 0..npaths {
            for b in 0..npaths {
                lcp[a * npaths + b] = paths[a]
                    .iter()
                    .zip(&paths[b])
                    .take_while(|(x, y)| x == y)
                    .count();
            }
        }
        let path_max = paths.iter().map(Vec::len).max().unwrap_or(1).max(1);
        let sensors = Sensors {
            time: 0.0,
            step: 0,
            q: DVector::zeros(nq),
            v: DVector::zeros(nv),
            base_pose: Se3::identity(),
            base_twist: Motion::zero(),
            feet: vec![
                FootSensor {
                    wrench_F: Force::zero(),
                    contact_wrench_C: Force::zero(),
                    magnet_pull: 0.0,
                    in_contact: false,
                    active_points: 0,
                    gap: f64::INFINITY,
                    panel: None,
                    slip_velocity_C: Vector2::zeros(),
                    sliding_speed: 0.0,
                };
                nf
            ],
        };
        let mut q = magneto_model::neutral(&model);
        if let Some(init) = &scene.spec.initial {
            let [rz, ry, rx] = init.base_zyx;
            let r = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), rz)
                * nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), ry)
                * nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), rx);
            let quat = UnitQuaternion::from_rotation_matrix(&r);
            for k in 0..3 {
                q[k] = init.base_position[k];
            }
            q[3] = quat.i;
            q[4] = quat.j;
            q[5] = quat.k;
            q[6] = quat.w;
            for (name, &val) in &init.joints {
                let j = model.joint_id(name).map_err(model_err)?;
                q[model.joints[j].idx_q] = val;
            }
        }
        let mut sim = Self {
            act_q,
            act_v,
            passive_q,
            passive_k,
            passive_v,
            limited,
            rim_F,
            q,
            v: DVector::zeros(nv),
            time: 0.0,
            steps: 0,
            feet,
            data,
            chol: TreeCholesky::new(&dof_parent),
            jac_foot: vec![Matrix6xX::zeros(nv); nf],
            x_WF: vec![Se3::identity(); nf],
            magnet_panel: vec![None; nf],
            magnet_pull: vec![0.0; nf],
            damping_shift: model.damping.iter().map(|d| settings.dt * d).collect(),
            h: DVector::zeros(nv),
            tau: DVector::zeros(nv),
            v_free: DVector::zeros(nv),
            v_mid: DVector::zeros(nv),
            tmp: DVector::zeros(nv),
            q_next: DVector::zeros(nq),
            yp: vec![0.0; cap.max(1) * path_max],
            path_max,
            solver: ContactSolver::with_capacity(cap),
            points: Vec::with_capacity(nf * np),
            limit_rows: Vec::with_capacity(cap),
            row_path: Vec::with_capacity(cap),
            zc: vec![0.0; 6 * nf * path_max],
            jc_panel: vec![usize::MAX; nf],
            lcp,
            paths,
            bias_C: vec![Vector3::zeros(); nf * np],
            twist_F: vec![None; nf],
            bias_acc_F: vec![(Vector3::zeros(), Vector3::zeros()); nf],
            point_gap: vec![0.0; nf * np],
            point_own_bias: vec![0.0; nf * np],
            warm_points: vec![None; nf * np],
            warm_points_next: vec![None; nf * np],
            warm_limits: vec![[0.0; 2]; model.nv],
            point_force_W: vec![Vector3::zeros(); nf * np],
            forces_valid: false,
            stepped1: false,
            last_status: SolveStatus::Empty,
            command: Command {
                tau: DVector::zeros(n_act),
                magnet_on: vec![false; nf],
            },
            sensors,
            rng: ChaCha8Rng::seed_from_u64(settings.seed),
            model,
            spec,
            scene,
            settings,
        };
        for (k, f) in sim.feet.iter().enumerate() {
            sim.command.magnet_on[k] = f.magnet_on;
        }
        if sim.scene.spec.initial.as_ref().is_some_and(|i| i.seat_feet) {
            sim.seat_feet()?;
        }
        if sim.scene.spec.initial.as_ref().is_some_and(|i| i.seat_pads) {
            sim.seat_pads()?;
        }
        // The state is valid from the start: foot poses, contact geometry and sensors.
        sim.sense(false)?;
        Ok(sim)
    }

    /// Translates the base along the normal of the panel under the first foot so that the
    /// lowest rim point of all feet touches its panel (gap 0).
    ///
    /// # Errors
    /// [`SimError::Model`] if kinematics fail, [`SimError::Geometry`] if no foot is above a
    /// panel.
    pub fn seat_feet(&mut self) -> Result<(), SimError> {
        magneto_model::forward_kinematics(&self.model, &mut self.data, &self.q)
            .map_err(model_err)?;
        let mut best: Option<(f64, Vector3<f64>)> = None;
        for foot in &self.spec.feet {
            let x = self.data.oMf[foot.frame];
            for r in &self.rim_F {
                let p = x.act_point(r);
                if let Some(hit) = nearest_panel(&self.scene.panels, &p, 0.5, 0.5) {
                    if best.is_none_or(|(d, _)| hit.distance < d) {
                        best = Some((hit.distance, hit.normal));
                    }
                }
            }
        }
        let Some((d, n)) = best else {
            return Err(SimError::Geometry {
                item: format!("scene {:?}", self.scene.name),
                reason: "no foot is above a panel".into(),
            });
        };
        for k in 0..3 {
            self.q[k] -= d * n[k];
        }
        self.forces_valid = false;
        self.sense(false)
    }

    /// Turns each leg's joints, the base staying where it is, so that every pad lies flat on
    /// the panel nearest its centre (by [`crate::Panel::distance`], within 0.1 m): the pad's
    /// normal `z_F` along the panel's outward normal (the smallest turn from where it points,
    /// so the pad keeps its yaw) and its centre (the foot frame's origin, the rim points'
    /// plane) projected on the panel's plane. Per leg, Newton's method on the six joints that
    /// carry the foot (actuated and passive), with the frame's Jacobian in world-aligned axes,
    /// to 1e-12 m and rad. Velocities are zeroed.
    ///
    /// # Errors
    /// [`SimError::Geometry`] naming the foot when no panel is within 0.1 m of its pad, when
    /// its leg must move and does not have exactly six joints, or when the leg cannot reach
    /// the seated pose (singular leg Jacobian, or no convergence in 50 iterations);
    /// [`SimError::Model`] if kinematics fail.
    pub fn seat_pads(&mut self) -> Result<(), SimError> {
        const REACH: f64 = 0.1;
        const TOL: f64 = 1e-12;
        let nv = self.model.nv;
        let mut jac = Matrix6xX::zeros(nv);
        let mut dv = DVector::zeros(nv);
        let mut q_next = self.q.clone();
        for k in 0..self.spec.feet.len() {
            let frame = self.spec.feet[k].frame;
            let name = &self.spec.feet[k].name;
            let fail = |reason: String| SimError::Geometry {
                item: format!("foot {name}"),
                reason,
            };
            magneto_model::forward_kinematics(&self.model, &mut self.data, &self.q)
                .map_err(model_err)?;
            let x = self.data.oMf[frame];
            let panel = self
                .scene
                .panels
                .iter()
                .map(|p| (p.distance(&x.translation), p))
                .filter(|(d, _)| *d <= REACH)
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .map(|(_, p)| p)
                .ok_or_else(|| fail(format!("no panel within {REACH} m of its pad")))?;
            let n = panel.normal();
            let z = x.rotation.column(2).into_owned();
            let turn = nalgebra::Rotation3::rotation_between(&z, &n)
                .ok_or_else(|| fail(format!("its pad faces away from panel {:?}", panel.name)))?;
            let r_target = turn.matrix() * x.rotation;
            let p_target = x.translation - n * panel.signed_distance(&x.translation);
            // Newton on the leg's velocity coordinates (the Jacobian's non-zero columns past
            // the base, taken from the first iteration's Jacobian); the kinematics (`data`) are
            // those of the current `q` at the top of every iteration.
            let mut leg: Vec<usize> = Vec::new();
            let mut converged = false;
            for _ in 0..50 {
                let x = self.data.oMf[frame];
                let e_p = p_target - x.translation;
                let e_r = climb_core::spatial::log3(&(r_target * x.rotation.transpose()));
                if e_p.amax().max(e_r.amax()) < TOL {
                    converged = true;
                    break;
                }
                frame_jacobian(
                    &self.model,
                    &self.data,
                    frame,
                    ReferenceFrame::LocalWorldAligned,
                    &mut jac,
                )
                .map_err(model_err)?;
                if leg.is_empty() {
                    leg = (6..nv)
                        .filter(|&c| jac.column(c).iter().any(|v| *v != 0.0))
                        .collect();
                    if leg.len() != 6 {
                        return Err(fail(format!(
                            "its leg has {} joints; seating a pad needs 6",
                            leg.len()
                        )));
                    }
                }
                let j = nalgebra::Matrix6::from_fn(|r, c| jac[(r, leg[c])]);
                let e = nalgebra::Vector6::new(e_p.x, e_p.y, e_p.z, e_r.x, e_r.y, e_r.z);
                let step = j
                    .lu()
                    .solve(&e)
                    .filter(|s| s.iter().all(|v| v.is_finite()))
                    .ok_or_else(|| fail("its leg Jacobian is singular".into()))?;
                dv.fill(0.0);
                for (c, &col) in leg.iter().enumerate() {
                    dv[col] = step[c];
                }
                magneto_model::integrate(&self.model, &self.q, &dv, &mut q_next)
                    .map_err(model_err)?;
                self.q.copy_from(&q_next);
                magneto_model::forward_kinematics(&self.model, &mut self.data, &self.q)
                    .map_err(model_err)?;
            }
            if !converged {
                return Err(fail(
                    "its leg did not reach the seated pose in 50 Newton steps".into(),
                ));
            }
        }
        self.v.fill(0.0);
        self.forces_valid = false;
        self.sense(false)
    }

    /// The robot model (gravity set from the scene).
    #[must_use]
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The robot spec.
    #[must_use]
    pub fn spec(&self) -> &RobotSpec {
        &self.spec
    }

    /// The scene.
    #[must_use]
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The settings.
    #[must_use]
    pub fn settings(&self) -> &SimSettings {
        &self.settings
    }

    /// True configuration `q` (`nq`).
    #[must_use]
    pub fn q(&self) -> &DVector<f64> {
        &self.q
    }

    /// True velocity `v` (`nv`).
    #[must_use]
    pub fn v(&self) -> &DVector<f64> {
        &self.v
    }

    /// Simulation time, s.
    #[must_use]
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Completed steps.
    #[must_use]
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Status of the last contact solve.
    #[must_use]
    pub fn last_solve(&self) -> SolveStatus {
        self.last_status
    }

    /// Sensor readings of the last [`step1`](Self::step1), or of the current state after
    /// [`new`](Self::new), [`set_state`](Self::set_state) and [`seat_feet`](Self::seat_feet)
    /// (before any step: exact, without noise; the F/T wrenches carry the magnet pull only,
    /// since no contact force has acted yet, and a foot counts as in contact when one of its
    /// rim points is within the contact margin of a panel; see [`FootSensor::in_contact`]).
    #[must_use]
    pub fn sensors(&self) -> &Sensors {
        &self.sensors
    }

    /// Residual of the last contact solve against the exact law, m/s
    /// ([`ContactSolver::coulomb_residual`]).
    #[must_use]
    pub fn contact_residual(&self) -> f64 {
        self.solver.coulomb_residual()
    }

    /// Sets the state, then updates the foot poses and the sensors to it (as after
    /// [`new`](Self::new): the contact forces of earlier steps are forgotten).
    ///
    /// # Errors
    /// [`SimError::DimensionMismatch`], [`SimError::NonFinite`], or [`SimError::Model`] for a
    /// zero quaternion.
    pub fn set_state(&mut self, q: &DVector<f64>, v: &DVector<f64>) -> Result<(), SimError> {
        check_vec("q", q, self.model.nq)?;
        check_vec("v", v, self.model.nv)?;
        magneto_model::check_configuration(&self.model, q).map_err(model_err)?;
        self.q.copy_from(q);
        let n: f64 = (3..7).map(|k| q[k] * q[k]).sum::<f64>().sqrt();
        for k in 3..7 {
            self.q[k] /= n;
        }
        self.v.copy_from(v);
        self.warm_points.iter_mut().for_each(|w| *w = None);
        self.stepped1 = false;
        self.forces_valid = false;
        self.sense(false)
    }

    /// Contact parameters of foot `foot`.
    ///
    /// # Errors
    /// [`SimError::FootIndex`].
    pub fn foot_params(&self, foot: usize) -> Result<FootParams, SimError> {
        self.feet.get(foot).copied().ok_or(SimError::FootIndex {
            index: foot,
            count: self.feet.len(),
        })
    }

    /// Index of the foot named `name`.
    ///
    /// # Errors
    /// [`SimError::UnknownFoot`].
    pub fn foot_index(&self, name: &str) -> Result<usize, SimError> {
        self.spec.foot(name).map_err(|_| SimError::UnknownFoot {
            name: name.to_string(),
        })
    }

    /// Changes a foot's friction coefficient and magnet strength at run time.
    ///
    /// # Errors
    /// [`SimError::FootIndex`], [`SimError::InvalidParameter`] for `mu < 0` or `f_m < 0`.
    pub fn set_foot_params(&mut self, foot: usize, mu: f64, f_m: f64) -> Result<(), SimError> {
        validate_contact_params(mu, f_m)?;
        let count = self.feet.len();
        let f = self
            .feet
            .get_mut(foot)
            .ok_or(SimError::FootIndex { index: foot, count })?;
        f.mu = mu;
        f.f_m = f_m;
        Ok(())
    }

    /// As [`set_foot_params`](Self::set_foot_params), by foot name.
    ///
    /// # Errors
    /// [`SimError::UnknownFoot`], [`SimError::InvalidParameter`].
    pub fn set_foot_params_by_name(
        &mut self,
        name: &str,
        mu: f64,
        f_m: f64,
    ) -> Result<(), SimError> {
        let k = self.foot_index(name)?;
        self.set_foot_params(k, mu, f_m)
    }

    /// Switches a foot's magnet.
    ///
    /// # Errors
    /// [`SimError::FootIndex`].
    pub fn set_magnet(&mut self, foot: usize, on: bool) -> Result<(), SimError> {
        let count = self.feet.len();
        let f = self
            .feet
            .get_mut(foot)
            .ok_or(SimError::FootIndex { index: foot, count })?;
        f.magnet_on = on;
        self.command.magnet_on[foot] = on;
        Ok(())
    }

    /// The command that [`step2`](Self::step2) applies when called through
    /// [`step_with`](Self::step_with) (last command by default).
    #[must_use]
    pub fn command(&self) -> &Command {
        &self.command
    }

    /// Stage 1: kinematics, dynamics terms, magnets, contact detection and sensors at the
    /// current state. Does not allocate.
    ///
    /// # Errors
    /// [`SimError::Diverged`] if the state is not finite, [`SimError::Model`] on a model error.
    pub fn step1(&mut self) -> Result<(), SimError> {
        self.sense(true)?;
        self.stepped1 = true;
        Ok(())
    }

    /// Kinematics, dynamics terms, magnets, contact candidates and sensors (with noise if
    /// `noisy`) at the current state: the body of [`step1`](Self::step1), also run at
    /// construction and by [`set_state`](Self::set_state) so that the state is valid before
    /// the first step.
    fn sense(&mut self, noisy: bool) -> Result<(), SimError> {
        let step = self.steps;
        if self.q.iter().chain(self.v.iter()).any(|x| !x.is_finite()) {
            return Err(SimError::Diverged {
                step,
                reason: "non-finite state",
            });
        }
        let model = &self.model;
        // CRBA computes the joint placements; h, the frame placements and the foot Jacobians
        // reuse them.
        crba(model, &mut self.data, &self.q).map_err(model_err)?;
        nonlinear_effects_at_placements(model, &mut self.data, &self.v).map_err(model_err)?;
        self.h.copy_from(&self.data.nle);
        update_frame_placements(model, &mut self.data);
        let panels = &self.scene.panels;
        for (k, foot) in self.spec.feet.iter().enumerate() {
            frame_jacobian(
                model,
                &self.data,
                foot.frame,
                ReferenceFrame::LocalWorldAligned,
                &mut self.jac_foot[k],
            )
            .map_err(model_err)?;
            let x = self.data.oMf[foot.frame];
            self.x_WF[k] = x;
            // Jdot v of the pad from the RNEA pass above (`a_gf` = bias acceleration minus
            // gravity, in the joint frames).
            let f = &model.frames[foot.frame];
            let a = f.placement.inv_act_motion(&self.data.a_gf[f.parent]);
            let w = f.placement.inv_act_motion(&self.data.v[f.parent]);
            self.bias_acc_F[k] = (
                x.rotation * (a.linear + w.angular.cross(&w.linear)) + model.gravity,
                x.rotation * a.angular,
            );
            let hit = nearest_panel(
                panels,
                &x.translation,
                self.settings.contact_depth,
                self.settings.magnet.range.min(1e6),
            );
            self.magnet_panel[k] = hit.map(|h| (h.panel, h.distance));
            let p = self.feet[k];
            self.magnet_pull[k] = hit.map_or(0.0, |h| {
                self.settings.magnet.pull(p.f_m, p.magnet_on, h.distance)
            });
        }
        // Contact candidates.
        self.points.clear();
        let np = self.settings.rim_points;
        for k in 0..self.spec.feet.len() {
            let x = self.x_WF[k];
            for r in 0..np {
                let p = x.act_point(&self.rim_F[r]);
                if let Some(hit) = nearest_panel(
                    panels,
                    &p,
                    self.settings.contact_depth,
                    self.settings.contact_margin,
                ) {
                    self.points.push(ActivePoint {
                        foot: k,
                        rim: r,
                        panel: hit.panel,
                        row: 0,
                        r_WFP: p - x.translation,
                        R_WC: panels[hit.panel].R_WP,
                    });
                }
            }
        }
        self.fill_sensors(noisy);
        Ok(())
    }

    #[inline(never)]
    fn fill_sensors(&mut self, noisy: bool) {
        let noise = if noisy {
            self.settings.noise
        } else {
            SensorNoise::default()
        };
        let nq = self.model.nq;
        let nv = self.model.nv;
        let rng = &mut self.rng;
        let mut gauss = |s: f64| -> f64 {
            if s > 0.0 {
                let z: f64 = StandardNormal.sample(rng);
                s * z
            } else {
                0.0
            }
        };
        let s = &mut self.sensors;
        s.time = self.time;
        s.step = self.steps;
        // Base.
        let quat = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            self.q[6], self.q[3], self.q[4], self.q[5],
        ));
        let mut qn = quat;
        let mut p = Vector3::new(self.q[0], self.q[1], self.q[2]);
        if noise.base_orientation > 0.0 || noise.base_position > 0.0 {
            let w = Vector3::new(
                gauss(noise.base_orientation),
                gauss(noise.base_orientation),
                gauss(noise.base_orientation),
            );
            qn = quat * quat_exp(&w);
            for k in 0..3 {
                p[k] += gauss(noise.base_position);
            }
        }
        s.base_pose = Se3::new(qn.to_rotation_matrix().into_inner(), p);
        for k in 0..3 {
            s.q[k] = p[k];
        }
        s.q[3] = qn.i;
        s.q[4] = qn.j;
        s.q[5] = qn.k;
        s.q[6] = qn.w;
        for k in 7..nq {
            s.q[k] = self.q[k] + gauss(noise.joint_position);
        }
        for k in 0..6 {
            s.v[k] = self.v[k] + gauss(noise.base_twist);
        }
        for k in 6..nv {
            s.v[k] = self.v[k] + gauss(noise.joint_velocity);
        }
        s.base_twist = Motion::new(
            Vector3::new(s.v[0], s.v[1], s.v[2]),
            Vector3::new(s.v[3], s.v[4], s.v[5]),
        );
        // Feet.
        let np = self.settings.rim_points;
        for k in 0..self.spec.feet.len() {
            let x = self.x_WF[k];
            let (panel, gap) =
                self.magnet_panel[k].map_or((None, f64::INFINITY), |(p, d)| (Some(p), d));
            let R_WC = panel.map_or(Matrix3::identity(), |p| self.scene.panels[p].R_WP);
            let mut f_W = Vector3::zeros();
            let mut t_W = Vector3::zeros();
            let mut active = 0;
            if self.forces_valid {
                for rr in 0..np {
                    let fp = self.point_force_W[k * np + rr];
                    if fp != Vector3::zeros() {
                        active += 1;
                    }
                    f_W += fp;
                    t_W += (x.rotation * self.rim_F[rr]).cross(&fp);
                }
            } else {
                // No step yet from this state: the rim points that touch a panel.
                active = self.points.iter().filter(|p| p.foot == k).count();
            }
            // Magnet pull on the pad (applied during the last step).
            let n = R_WC.column(2).into_owned();
            let pull = self.magnet_pull[k];
            let fm_W = -n * pull;
            let fs = &mut s.feet[k];
            fs.contact_wrench_C = Force::new(R_WC.transpose() * f_W, R_WC.transpose() * t_W);
            let f_F = x.rotation.transpose() * (f_W + fm_W);
            let t_F = x.rotation.transpose() * t_W;
            fs.wrench_F = Force::new(
                f_F + Vector3::new(gauss(noise.force), gauss(noise.force), gauss(noise.force)),
                t_F + Vector3::new(
                    gauss(noise.torque),
                    gauss(noise.torque),
                    gauss(noise.torque),
                ),
            );
            fs.magnet_pull = pull;
            fs.active_points = active;
            fs.gap = gap;
            fs.panel = panel;
            fs.in_contact = active > 0 && gap < self.settings.contact_flag_distance;
            // True slip velocity of the pad centre (LocalWorldAligned rows: linear, angular).
            let j = self.jac_foot[k].as_slice();
            let mut vel = Vector3::zeros();
            let mut omega = Vector3::zeros();
            for &c in &self.paths[k] {
                let vc = self.v[c];
                vel += Vector3::new(j[6 * c], j[6 * c + 1], j[6 * c + 2]) * vc;
                omega += Vector3::new(j[6 * c + 3], j[6 * c + 4], j[6 * c + 5]) * vc;
            }
            let v_C = R_WC.transpose() * vel;
            fs.slip_velocity_C = Vector2::new(v_C.x, v_C.y);
            // True sliding speed: the fastest touching rim point, tangential to the panel.
            let mut sliding = 0.0f64;
            for rr in 0..np {
                let touching = if self.forces_valid {
                    self.point_force_W[k * np + rr] != Vector3::zeros()
                } else {
                    self.points.iter().any(|p| p.foot == k && p.rim == rr)
                };
                if touching {
                    let v_P =
                        R_WC.transpose() * (vel + omega.cross(&(x.rotation * self.rim_F[rr])));
                    sliding = sliding.max(v_P.x.hypot(v_P.y));
                }
            }
            fs.sliding_speed = sliding;
        }
    }

    /// Stage 2 with explicit actuated torques `tau` (spec actuated order, N m; clamped to the
    /// torque limit): forces, implicit damping, contact solve, integration. Does not allocate.
    ///
    /// # Errors
    /// [`SimError::StepOrder`] without a preceding [`step1`](Self::step1),
    /// [`SimError::DimensionMismatch`] / [`SimError::NonFinite`] for a bad `tau`,
    /// [`SimError::Diverged`] (with the step index) if the new state is not finite or exceeds
    /// [`SimSettings::max_velocity`], [`SimError::Model`] on a model error.
    pub fn step2(&mut self, tau: &DVector<f64>) -> Result<(), SimError> {
        if !self.stepped1 {
            return Err(SimError::StepOrder);
        }
        check_vec("tau", tau, self.act_v.len())?;
        self.stepped1 = false;
        let step = self.steps;
        let dt = self.settings.dt;
        let nv = self.model.nv;
        let lim = self.settings.torque_limit;
        // Generalised forces.
        self.tau.fill(0.0);
        for (k, &iv) in self.act_v.iter().enumerate() {
            self.tau[iv] = tau[k].clamp(-lim, lim);
        }
        for ((&iq, &iv), &k) in self
            .passive_q
            .iter()
            .zip(&self.passive_v)
            .zip(&self.passive_k)
        {
            if k != 0.0 {
                self.tau[iv] -= k * self.q[iq];
            }
        }
        for k in 0..self.spec.feet.len() {
            let pull = self.magnet_pull[k];
            if pull == 0.0 {
                continue;
            }
            let Some((panel, _)) = self.magnet_panel[k] else {
                continue;
            };
            let f = -self.scene.panels[panel].normal() * pull;
            // The foot Jacobian is non-zero only on the foot's path.
            let j = self.jac_foot[k].as_slice();
            for &c in &self.paths[k] {
                self.tau[c] += j[6 * c] * f.x + j[6 * c + 1] * f.y + j[6 * c + 2] * f.z;
            }
        }
        // M~ = M + dt D; rhs = dt (tau - h - D v).
        for c in 0..nv {
            let d = self.model.damping[c];
            self.tmp[c] = dt * (self.tau[c] - self.h[c] - d * self.v[c]);
        }
        if !self
            .chol
            .factor_shifted(&self.data.M, Some(&self.damping_shift))
        {
            return Err(SimError::Diverged {
                step,
                reason: "mass matrix not positive definite",
            });
        }
        self.chol.solve(&mut self.tmp);
        for c in 0..nv {
            self.v_free[c] = self.v[c] + self.tmp[c];
        }
        // Constraint rows, Y = L^-T J^T, W and the warm start (depend on q only, and on the
        // free motion only through which joint-limit rows are active).
        self.build_constraints();
        if self.settings.midpoint_bias {
            // Predictor-corrector: re-evaluate h at the midpoint velocity of the predicted
            // motion, the free motion plus the warm-start contact impulses (the last step's:
            // for a robot at rest the prediction is its constrained velocity, ~0, rather than
            // the free fall), v_pred = v_free + M~^-1 J^T lambda_warm.
            self.scatter_impulses();
            self.chol.solve_l(self.tmp.as_mut_slice());
            for c in 0..nv {
                self.v_mid[c] = self.v[c] + 0.5 * (self.v_free[c] - self.v[c] + self.tmp[c]);
            }
            // The placements are those of step1's q.
            nonlinear_effects_at_placements(&self.model, &mut self.data, &self.v_mid)
                .map_err(model_err)?;
            for c in 0..nv {
                let d = self.model.damping[c];
                self.tmp[c] = dt * (self.tau[c] - self.data.nle[c] - d * self.v[c]);
            }
            self.chol.solve(&mut self.tmp);
            for c in 0..nv {
                self.v_free[c] = self.v[c] + self.tmp[c];
            }
        }
        self.fill_b();
        self.last_status = self.solver.solve(&self.settings.solver);
        // v+ = v_free + L^-1 (Y lambda), Y scattered from its packed rows.
        self.scatter_impulses();
        self.chol.solve_l(self.tmp.as_mut_slice());
        for c in 0..nv {
            self.v[c] = self.v_free[c] + self.tmp[c];
        }
        // Contact forces for the sensors and the warm start.
        let np = self.settings.rim_points;
        self.point_force_W
            .iter_mut()
            .for_each(|f| *f = Vector3::zeros());
        self.warm_points_next.iter_mut().for_each(|w| *w = None);
        {
            let lam = self.solver.lambda();
            for p in &self.points {
                let l = Vector3::new(lam[p.row], lam[p.row + 1], lam[p.row + 2]);
                let slot = p.foot * np + p.rim;
                self.point_force_W[slot] = p.R_WC * l / dt;
                self.warm_points_next[slot] = Some((p.panel, l));
            }
            self.forces_valid = true;
            for w in self.warm_limits.iter_mut() {
                *w = [0.0; 2];
            }
            for (k, &(_, iv, sign, _)) in self.limit_rows.iter().enumerate() {
                let row = 3 * self.points.len() + k;
                self.warm_limits[iv][usize::from(sign < 0.0)] = lam[row];
            }
        }
        std::mem::swap(&mut self.warm_points, &mut self.warm_points_next);
        // Integrate on the manifold (closed-form quaternion exponential in
        // `magneto_model::integrate`). The velocity is checked first so that the model's own
        // validation can only fail on a state that has already diverged.
        let vmax = self.settings.max_velocity;
        if self.v.iter().any(|x| !x.is_finite() || x.abs() > vmax) {
            return Err(SimError::Diverged {
                step,
                reason: "velocity non-finite or above max_velocity",
            });
        }
        for c in 0..nv {
            self.tmp[c] = self.v[c] * dt;
        }
        if magneto_model::integrate(&self.model, &self.q, &self.tmp, &mut self.q_next).is_err()
            || self.q_next.iter().any(|x| !x.is_finite())
        {
            return Err(SimError::Diverged {
                step,
                reason: "configuration non-finite after integration",
            });
        }
        std::mem::swap(&mut self.q, &mut self.q_next);
        self.time += dt;
        self.steps += 1;
        Ok(())
    }

    /// `tmp <- Y lambda` (`= L^-T J^T lambda`, `nv`) for the solver's current impulses.
    fn scatter_impulses(&mut self) {
        let m = self.solver.rows();
        self.tmp.fill(0.0);
        {
            let lam = self.solver.lambda();
            let pm = self.path_max;
            for p in &self.points {
                let l = [lam[p.row], lam[p.row + 1], lam[p.row + 2]];
                if l != [0.0; 3] {
                    let path = &self.paths[p.foot];
                    let len = path.len();
                    let y = &self.yp[p.row * pm..(p.row + 3) * pm];
                    let (y0, y1, y2) = (&y[..len], &y[pm..pm + len], &y[2 * pm..2 * pm + len]);
                    for (k, &c) in path.iter().enumerate() {
                        self.tmp[c] += y0[k] * l[0] + y1[k] * l[1] + y2[k] * l[2];
                    }
                }
            }
            for r in 3 * self.points.len()..m {
                let l = lam[r];
                if l != 0.0 {
                    let path = &self.paths[self.row_path[r]];
                    let yr = &self.yp[r * pm..r * pm + path.len()];
                    for (&c, &y) in path.iter().zip(yr) {
                        self.tmp[c] += y * l;
                    }
                }
            }
        }
    }

    /// Free constraint velocities `b = J v_free + bias` of the rows of
    /// [`build_constraints`](Self::build_constraints): per foot the pad-centre twist
    /// `J_F v_free` (`LocalWorldAligned`), per point its velocity in `C` plus the rigid pad
    /// bias; per joint-limit row the joint velocity (signed) plus its gap bias.
    #[inline(never)]
    fn fill_b(&mut self) {
        let dt = self.settings.dt;
        let beta = self.settings.baumgarte;
        let nf = self.spec.feet.len();
        let half_dt = if self.settings.midpoint_contacts {
            0.5 * dt
        } else {
            0.0
        };
        for k in 0..nf {
            self.twist_F[k] = None;
        }
        for pi in 0..self.points.len() {
            let p = self.points[pi];
            let (lin, ang) = match self.twist_F[p.foot] {
                Some(t) => t,
                None => {
                    let j = self.jac_foot[p.foot].as_slice();
                    let (mut lin, mut ang) = (Vector3::zeros(), Vector3::zeros());
                    for &c in &self.paths[p.foot] {
                        let col = &j[6 * c..6 * c + 6];
                        let vc = self.v_free[c];
                        lin += Vector3::new(col[0], col[1], col[2]) * vc;
                        ang += Vector3::new(col[3], col[4], col[5]) * vc;
                    }
                    self.twist_F[p.foot] = Some((lin, ang));
                    (lin, ang)
                }
            };
            let (al, aa) = self.bias_acc_F[p.foot];
            let (lin, ang) = (lin + al * half_dt, ang + aa * half_dt);
            let b3 = p.R_WC.transpose() * (lin + ang.cross(&p.r_WFP)) + self.bias_C[pi];
            self.solver.b_mut()[p.row..p.row + 3].copy_from_slice(b3.as_slice());
        }
        let base = 3 * self.points.len();
        for k in 0..self.limit_rows.len() {
            let (iq, iv, sign, limit) = self.limit_rows[k];
            let gap = sign * (self.q[iq] - limit);
            let bias = if gap >= 0.0 {
                gap / dt
            } else {
                beta * gap / dt
            };
            self.solver.b_mut()[base + k] = sign * self.v_free[iv] + bias;
        }
    }

    #[inline(never)]
    fn build_constraints(&mut self) {
        #[cfg(target_arch = "x86_64")]
        if let Some(simd) = pulp::x86::V3::try_new() {
            simd.vectorize(BuildConstraints(self, Some(simd)));
            return;
        }
        self.build_constraints_now(Token::default());
    }

    /// [`Self::build_constraints`]' body (inside `V3::vectorize` when `token` has AVX2).
    #[inline(always)]
    fn build_constraints_now(&mut self, token: Token) {
        let dt = self.settings.dt;
        let np = self.settings.rim_points;
        self.solver.clear();
        self.limit_rows.clear();
        self.row_path.clear();
        for p in self.points.iter_mut() {
            let mu = self.feet[p.foot].mu;
            p.row = self.solver.push(BlockKind::Contact { mu }).unwrap_or(0);
        }
        if self.settings.joint_limits {
            let margin = self.settings.limit_margin;
            for &(iq, iv, lo, hi) in &self.limited {
                let qv = self.q[iq];
                let pred = qv + dt * self.v_free[iv];
                let side = if qv - lo < margin || pred < lo {
                    1.0
                } else if hi - qv < margin || pred > hi {
                    -1.0
                } else {
                    continue;
                };
                if self.solver.push(BlockKind::Unilateral).is_some() {
                    self.limit_rows
                        .push((iq, iv, side, if side > 0.0 { lo } else { hi }));
                }
            }
        }
        let m = self.solver.rows();
        if m == 0 {
            return;
        }
        self.pad_biases();
        // Packed Y rows (L^-T J^T on each row's path) and b = J v_free + bias.
        self.jc_panel.iter_mut().for_each(|v| *v = usize::MAX);
        let nf = self.spec.feet.len();
        let pm = self.path_max;
        for pi in 0..self.points.len() {
            let p = self.points[pi];
            let path = &self.paths[p.foot];
            let len = path.len();
            // The foot's pad-centre Jacobian rotated into C and its L^-T, once per (foot,
            // panel).
            if self.jc_panel[p.foot] != p.panel {
                let jf = self.jac_foot[p.foot].as_slice();
                let rct = p.R_WC.transpose();
                let z = &mut self.zc[6 * p.foot * pm..6 * (p.foot + 1) * pm];
                for (k, &c) in path.iter().enumerate() {
                    let col = &jf[6 * c..6 * c + 6];
                    let l = rct * Vector3::new(col[0], col[1], col[2]);
                    let a = rct * Vector3::new(col[3], col[4], col[5]);
                    for (r, x) in l.iter().chain(a.iter()).enumerate() {
                        z[r * pm + k] = *x;
                    }
                }
                self.chol.solve_lt_path(path, z, 6, pm);
                self.jc_panel[p.foot] = p.panel;
            }
            // Point Jacobian in C: J_lin,C - [r_C]x J_ang,C = J_lin,C + J_ang,C x r_C, and so
            // its L^-T from the foot's (L^-T is linear, acting on the DOF columns).
            let r_C = p.R_WC.transpose() * p.r_WFP;
            let (y0, rest) = self.yp[p.row * pm..(p.row + 3) * pm].split_at_mut(pm);
            let (y1, y2) = rest.split_at_mut(pm);
            let z = &self.zc[6 * p.foot * pm..6 * (p.foot + 1) * pm];
            let zr = |r: usize| &z[r * pm..r * pm + len];
            let (lx, ly, lz, ax, ay, az) = (zr(0), zr(1), zr(2), zr(3), zr(4), zr(5));
            for k in 0..len {
                y0[k] = lx[k] + (ay[k] * r_C.z - az[k] * r_C.y);
                y1[k] = ly[k] + (az[k] * r_C.x - ax[k] * r_C.z);
                y2[k] = lz[k] + (ax[k] * r_C.y - ay[k] * r_C.x);
            }
            for _ in 0..3 {
                self.row_path.push(p.foot);
            }
            // Warm start.
            if let Some((panel_prev, l)) = self.warm_points[p.foot * np + p.rim] {
                if panel_prev == p.panel {
                    self.solver.lambda_mut()[p.row..p.row + 3].copy_from_slice(l.as_slice());
                }
            }
        }
        let base = 3 * self.points.len();
        for k in 0..self.limit_rows.len() {
            let (_, iv, sign, _) = self.limit_rows[k];
            let row = base + k;
            let pid = nf + iv;
            let len = self.paths[pid].len();
            let yr = &mut self.yp[row * pm..(row + 1) * pm];
            yr.fill(0.0);
            yr[len - 1] = sign;
            self.chol.solve_lt_path(&self.paths[pid], yr, 1, pm);
            self.row_path.push(pid);
            self.solver.lambda_mut()[row] = self.warm_limits[iv][usize::from(sign < 0.0)];
        }
        // W = Y^T Y: two rows share only the common prefix of their paths. Contact blocks are
        // done 3 x 3 at a time (9 products per pair of loads), joint-limit rows one by one.
        let npaths = self.paths.len();
        let w = self.solver.w_mut();
        let yp = &self.yp;
        let row_path = &self.row_path;
        for (ai, pa) in self.points.iter().enumerate() {
            let ya = &yp[pa.row * pm..(pa.row + 3) * pm];
            for pb in &self.points[ai..] {
                let l = self.lcp[pa.foot * npaths + pb.foot];
                let yb = &yp[pb.row * pm..(pb.row + 3) * pm];
                let blk = dot3x3_with(ya, yb, pm, l, token);
                for (x, row) in blk.iter().enumerate() {
                    let at = (pa.row + x) * m + pb.row;
                    w[at..at + 3].copy_from_slice(row);
                }
                for y in 0..3 {
                    let at = (pb.row + y) * m + pa.row;
                    w[at..at + 3].copy_from_slice(&[blk[0][y], blk[1][y], blk[2][y]]);
                }
            }
        }
        for i in base..m {
            let pi = row_path[i];
            let yi = &yp[i * pm..(i + 1) * pm];
            for j in 0..=i {
                let l = self.lcp[pi * npaths + row_path[j]];
                let yj = &yp[j * pm..(j + 1) * pm];
                let d = crate::solver::dot(&yi[..l], &yj[..l]);
                w[i * m + j] = d;
                w[j * m + i] = d;
            }
        }
    }

    /// Stabilisation bias of every active point, consistent with a rigid pad.
    ///
    /// Each point first gets its own normal bias from its signed gap `phi` (m):
    /// `beta_i = phi / dt` if `phi >= 0` (speculative contact), `0` if `-slop < phi < 0`,
    /// `beta (phi + slop) / dt` below. Per point these values generally ask the rim points of one
    /// rigid pad for velocities no rigid motion gives (a tilted pad's rim points sit at
    /// different heights, so rotating it to close their gaps also moves them tangentially),
    /// which puts part of `b` in the null space of the pad's singular Delassus block and makes
    /// Gauss-Seidel drift. So, per pad and panel, the normal biases are fitted (least squares)
    /// by an affine field `beta(rho) = a + c . rho` of the in-plane position `rho` of the rim
    /// point relative to the pad centre (exact for up to 3 points, or whenever the points are
    /// on one branch of the law above, since the gaps of a planar pad are affine in `rho`), and
    /// the bias of each point is the velocity at the point of the rigid twist that realises
    /// this field: translation `a` along `z_C` plus rotation `c x z_C` about an axis in the panel
    /// plane below the pad centre. At a point of gap `phi_i` that is `(-phi_i c, a + c . rho_i)`
    /// in `C`: a point touching the panel gets no tangential bias, and the bias vector of the pad
    /// is in the range of its rigid motion. If the fit raises a speculative point's bias above
    /// `phi / dt` (4 or more points straddling the branches) the field is lowered by the excess,
    /// so an approaching point still closes its gap at most exactly.
    #[inline(never)]
    fn pad_biases(&mut self) {
        let dt = self.settings.dt;
        let beta = self.settings.baumgarte;
        let slop = self.settings.penetration_slop;
        let n = self.points.len();
        for pi in 0..n {
            let p = self.points[pi];
            let x = self.x_WF[p.foot];
            let phi = self.scene.panels[p.panel].signed_distance(&(x.translation + p.r_WFP));
            self.point_gap[pi] = phi;
            self.point_own_bias[pi] = if phi >= 0.0 {
                phi / dt
            } else if phi > -slop {
                0.0
            } else {
                beta * (phi + slop) / dt
            };
        }
        for pi in 0..n {
            let key = |p: &ActivePoint| (p.foot, p.panel);
            if self.points[..pi]
                .iter()
                .any(|p| key(p) == key(&self.points[pi]))
            {
                // Group fitted with its first point.
                continue;
            }
            let (foot, panel) = (self.points[pi].foot, self.points[pi].panel);
            let R_CW = self.points[pi].R_WC.transpose();
            let in_group = |p: &ActivePoint| p.foot == foot && p.panel == panel;
            // Centred least squares: c = S^+ g, a = mean(beta) - c . mean(rho).
            let (mut rho_sum, mut own_sum, mut count) = (Vector2::zeros(), 0.0, 0.0);
            for (q, p) in self.points[pi..].iter().enumerate() {
                if in_group(p) {
                    let r = R_CW * p.r_WFP;
                    rho_sum += Vector2::new(r.x, r.y);
                    own_sum += self.point_own_bias[pi + q];
                    count += 1.0;
                }
            }
            let (rho_mean, own_mean) = (rho_sum / count, own_sum / count);
            let mut s = nalgebra::Matrix2::zeros();
            let mut g = Vector2::zeros();
            for (q, p) in self.points[pi..].iter().enumerate() {
                if in_group(p) {
                    let r = R_CW * p.r_WFP;
                    let d = Vector2::new(r.x, r.y) - rho_mean;
                    s += d * d.transpose();
                    g += d * (self.point_own_bias[pi + q] - own_mean);
                }
            }
            let c = pinv2_sym(&s, 1e-12 * self.settings.pad_radius.powi(2)) * g;
            let field = |p: &ActivePoint| {
                let r = R_CW * p.r_WFP;
                own_mean + c.dot(&(Vector2::new(r.x, r.y) - rho_mean))
            };
            // Lower the field if it lets a speculative point cross its gap.
            let mut excess: f64 = 0.0;
            for (q, p) in self.points[pi..].iter().enumerate() {
                let phi = self.point_gap[pi + q];
                if in_group(p) && phi >= 0.0 {
                    excess = excess.max(field(p) - phi / dt);
                }
            }
            for q in pi..n {
                let p = self.points[q];
                if in_group(&p) {
                    let phi = self.point_gap[q];
                    let bn = field(&p) - excess;
                    self.bias_C[q] = Vector3::new(-phi * c.x, -phi * c.y, bn);
                }
            }
        }
    }

    /// One full step: [`step1`](Self::step1), the controller, [`step2`](Self::step2) with its
    /// command (magnet switches applied before integration).
    ///
    /// # Errors
    /// As `step1`, the controller, and `step2`.
    pub fn step_with(&mut self, controller: &mut dyn Controller) -> Result<(), SimError> {
        self.step1()?;
        controller.control(&self.sensors, &mut self.command)?;
        let mut changed = false;
        for k in 0..self.feet.len() {
            if self.feet[k].magnet_on != self.command.magnet_on[k] {
                self.feet[k].magnet_on = self.command.magnet_on[k];
                changed = true;
            }
        }
        if changed {
            // Recompute the pulls with the new switches.
            for k in 0..self.feet.len() {
                let p = self.feet[k];
                self.magnet_pull[k] = self.magnet_panel[k].map_or(0.0, |(_, d)| {
                    self.settings.magnet.pull(p.f_m, p.magnet_on, d)
                });
            }
        }
        let tau = std::mem::replace(&mut self.command.tau, DVector::zeros(0));
        let r = self.step2(&tau);
        self.command.tau = tau;
        r
    }

    /// Kinetic energy `1/2 v^T M(q) v` of the current state, J (runs CRBA).
    ///
    /// # Errors
    /// [`SimError::Model`] on a model error.
    pub fn kinetic_energy(&mut self) -> Result<f64, SimError> {
        crba(&self.model, &mut self.data, &self.q).map_err(model_err)?;
        let nv = self.model.nv;
        let mut e = 0.0;
        for i in 0..nv {
            for j in 0..nv {
                e += self.v[i] * self.data.M[(i, j)] * self.v[j];
            }
        }
        Ok(0.5 * e)
    }

    /// A joint PD hold of the actuated joints at the current configuration (gains in N m/rad
    /// and N m s/rad).
    #[must_use]
    pub fn pd_hold_here(&self, kp: f64, kd: f64) -> JointPdHold {
        JointPdHold {
            q_indices: self.act_q.clone(),
            v_indices: self.act_v.clone(),
            q_des: DVector::from_iterator(self.act_q.len(), self.act_q.iter().map(|&i| self.q[i])),
            kp,
            kd,
        }
    }

    /// Position `p_WF` (m) and rotation `R_WF` of foot `foot`'s frame at the last `step1` (at
    /// the current state after [`new`](Self::new), [`set_state`](Self::set_state) and
    /// [`seat_feet`](Self::seat_feet)).
    ///
    /// # Panics
    /// If `foot` is out of range.
    #[must_use]
    pub fn foot_pose(&self, foot: usize) -> Se3 {
        self.x_WF[foot]
    }
}

fn check_vec(what: &'static str, x: &DVector<f64>, n: usize) -> Result<(), SimError> {
    if x.len() != n {
        return Err(SimError::DimensionMismatch {
            what,
            expected: n,
            got: x.len(),
        });
    }
    if let Some(index) = x.iter().position(|e| !e.is_finite()) {
        return Err(SimError::NonFinite { what, index });
    }
    Ok(())
}

fn validate_settings(s: &SimSettings) -> Result<(), SimError> {
    let pos = |name: &'static str, v: f64| {
        if v > 0.0 && v.is_finite() {
            Ok(())
        } else {
            Err(SimError::InvalidParameter {
                name,
                value: v,
                reason: "must be finite and > 0",
            })
        }
    };
    pos("dt", s.dt)?;
    pos("pad_radius", s.pad_radius)?;
    pos("contact_margin", s.contact_margin)?;
    pos("contact_depth", s.contact_depth)?;
    pos("max_velocity", s.max_velocity)?;
    for (name, v) in [
        ("passive_stiffness", Some(s.passive_stiffness)),
        ("pad_yaw_stiffness", s.pad_yaw_stiffness),
    ] {
        if let Some(v) = v
            && !(v.is_finite() && v >= 0.0)
        {
            return Err(SimError::InvalidParameter {
                name,
                value: v,
                reason: "must be finite and >= 0 N m/rad",
            });
        }
    }
    if s.torque_limit.is_nan() || s.torque_limit < 0.0 {
        return Err(SimError::InvalidParameter {
            name: "torque_limit",
            value: s.torque_limit,
            reason: "must be >= 0",
        });
    }
    if !(0.0..=1.0).contains(&s.baumgarte) {
        return Err(SimError::InvalidParameter {
            name: "baumgarte",
            value: s.baumgarte,
            reason: "must be in [0, 1]",
        });
    }
    if !s.rim_phase.is_finite() {
        return Err(SimError::InvalidParameter {
            name: "rim_phase",
            value: s.rim_phase,
            reason: "must be finite",
        });
    }
    if s.rim_points < 1 {
        return Err(SimError::InvalidParameter {
            name: "rim_points",
            value: s.rim_points as f64,
            reason: "must be >= 1",
        });
    }
    s.magnet.validate()
}

/// Moore-Penrose pseudo-inverse of a symmetric positive semi-definite 2x2 matrix (eigenvalues
/// at or below `eps` are treated as zero).
fn pinv2_sym(s: &nalgebra::Matrix2<f64>, eps: f64) -> nalgebra::Matrix2<f64> {
    let (a, b, d) = (s[(0, 0)], s[(0, 1)], s[(1, 1)]);
    let mean = 0.5 * (a + d);
    let rad = (0.25 * (a - d) * (a - d) + b * b).sqrt();
    let (l1, l2) = (mean + rad, mean - rad);
    if l1 <= eps {
        return nalgebra::Matrix2::zeros();
    }
    if l2 > eps {
        let det = a * d - b * b;
        return nalgebra::Matrix2::new(d, -b, -b, a) / det;
    }
    // Rank one: s ~ l1 e e^T, pinv = e e^T / l1.
    let e = if rad > 0.0 {
        // Eigenvector of l1: (b, l1 - a) or (l1 - d, b), whichever is better conditioned.
        let v1 = Vector2::new(b, l1 - a);
        let v2 = Vector2::new(l1 - d, b);
        let v = if v1.norm_squared() >= v2.norm_squared() {
            v1
        } else {
            v2
        };
        v / v.norm()
    } else {
        Vector2::new(1.0, 0.0)
    };
    e * e.transpose() / l1
}

/// The 3 x 3 block `Y_a Y_b^T` over the first `l` columns of two row triples (rows of stride
/// `pm`): 9 products per pair of loaded columns, each entry accumulated in two lanes (even and
/// odd columns, so that the nine sums vectorise two columns at a time), summed at the end, then
/// the odd tail.
#[inline]
fn dot3x3(ya: &[f64], yb: &[f64], pm: usize, l: usize) -> [[f64; 3]; 3] {
    let (a0, a1, a2) = (&ya[..l], &ya[pm..pm + l], &ya[2 * pm..2 * pm + l]);
    let (b0, b1, b2) = (&yb[..l], &yb[pm..pm + l], &yb[2 * pm..2 * pm + l]);
    let l2 = l - l % 2;
    fn pairs(v: &[f64], n: usize) -> std::slice::ChunksExact<'_, f64> {
        v[..n].chunks_exact(2)
    }
    let mut acc = [[[0.0; 2]; 3]; 3];
    for (((x0, x1), x2), ((z0, z1), z2)) in pairs(a0, l2)
        .zip(pairs(a1, l2))
        .zip(pairs(a2, l2))
        .zip(pairs(b0, l2).zip(pairs(b1, l2)).zip(pairs(b2, l2)))
    {
        for (accr, x) in acc.iter_mut().zip([x0, x1, x2]) {
            for (a, z) in accr.iter_mut().zip([z0, z1, z2]) {
                a[0] += x[0] * z[0];
                a[1] += x[1] * z[1];
            }
        }
    }
    // Opaque to the vectoriser: otherwise it pairs neighbouring entries (for the row stores of
    // the caller) and then their lanes, with shuffles in the loop.
    let acc = std::hint::black_box(acc);
    let mut out = [[0.0; 3]; 3];
    for (i, (outr, accr)) in out.iter_mut().zip(&acc).enumerate() {
        for (j, (o, a)) in outr.iter_mut().zip(accr).enumerate() {
            *o = a[0] + a[1];
            if l2 < l {
                *o += [a0, a1, a2][i][l2] * [b0, b1, b2][j][l2];
            }
        }
    }
    out
}

/// The AVX2 token of [`Simulator::build_constraints`] (`None`: plain loops).
#[cfg(target_arch = "x86_64")]
type Token = Option<pulp::x86::V3>;
#[cfg(not(target_arch = "x86_64"))]
type Token = ();

/// [`Simulator::build_constraints`] as an operation for `V3::vectorize` (its `call` forced
/// inline).
struct BuildConstraints<'a>(&'a mut Simulator, Token);

impl pulp::NullaryFnOnce for BuildConstraints<'_> {
    type Output = ();
    #[inline(always)]
    fn call(self) {
        self.0.build_constraints_now(self.1);
    }
}

/// [`dot3x3`] bitwise, with AVX2 where `token` has it (the caller then runs inside
/// `V3::vectorize`): per row of `Y_a`, the entries with rows 0 and 1 of `Y_b` share one 4-lane
/// vector (their even and odd lanes side by side, each lane the same sequence of multiplies and
/// adds), the entry with row 2 keeps its 2-lane one.
#[inline(always)]
fn dot3x3_with(ya: &[f64], yb: &[f64], pm: usize, l: usize, token: Token) -> [[f64; 3]; 3] {
    #[cfg(target_arch = "x86_64")]
    if let Some(simd) = token {
        use pulp::{Simd, f64x4};
        let (a0, a1, a2) = (&ya[..l], &ya[pm..pm + l], &ya[2 * pm..2 * pm + l]);
        let (b0, b1, b2) = (&yb[..l], &yb[pm..pm + l], &yb[2 * pm..2 * pm + l]);
        let l2 = l - l % 2;
        fn pairs(v: &[f64], n: usize) -> std::slice::ChunksExact<'_, f64> {
            v[..n].chunks_exact(2)
        }
        let mut acc01 = [simd.splat_f64s(0.0); 3];
        let mut acc2 = [[0.0; 2]; 3];
        for (((x0, x1), x2), ((z0, z1), z2)) in pairs(a0, l2)
            .zip(pairs(a1, l2))
            .zip(pairs(a2, l2))
            .zip(pairs(b0, l2).zip(pairs(b1, l2)).zip(pairs(b2, l2)))
        {
            let z01 = f64x4(z0[0], z0[1], z1[0], z1[1]);
            for ((a01, a2), x) in acc01.iter_mut().zip(acc2.iter_mut()).zip([x0, x1, x2]) {
                let xx = f64x4(x[0], x[1], x[0], x[1]);
                *a01 = simd.add_f64s(*a01, simd.mul_f64s(xx, z01));
                a2[0] += x[0] * z2[0];
                a2[1] += x[1] * z2[1];
            }
        }
        let mut out = [[0.0; 3]; 3];
        for (i, outr) in out.iter_mut().enumerate() {
            let v = acc01[i];
            let acc = [[v.0, v.1], [v.2, v.3], acc2[i]];
            for (j, (o, a)) in outr.iter_mut().zip(&acc).enumerate() {
                *o = a[0] + a[1];
                if l2 < l {
                    *o += [a0, a1, a2][i][l2] * [b0, b1, b2][j][l2];
                }
            }
        }
        return out;
    }
    let _ = token;
    dot3x3(ya, yb, pm, l)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;
    use rand::{Rng, SeedableRng};

    /// The AVX2 3 x 3 block product equals the plain one bitwise (even and odd lengths).
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn vector_block_products_equal_the_plain_ones_bitwise() {
        struct Blocks<'a>(&'a [f64], &'a [f64], usize, pulp::x86::V3);
        impl pulp::NullaryFnOnce for Blocks<'_> {
            type Output = Vec<[[f64; 3]; 3]>;
            #[inline(always)]
            fn call(self) -> Self::Output {
                (0..=self.2)
                    .map(|l| dot3x3_with(self.0, self.1, self.2, l, Some(self.3)))
                    .collect()
            }
        }
        let Some(simd) = pulp::x86::V3::try_new() else {
            return;
        };
        let pm = 11;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let ya: Vec<f64> = (0..3 * pm).map(|_| rng.random_range(-1.0..1.0)).collect();
        let yb: Vec<f64> = (0..3 * pm).map(|_| rng.random_range(-1.0..1.0)).collect();
        let fast = simd.vectorize(Blocks(&ya, &yb, pm, simd));
        for (l, blk) in fast.iter().enumerate() {
            assert_eq!(*blk, dot3x3(&ya, &yb, pm, l), "l = {l}");
        }
    }

    /// `rim_phase` turns the rim: 4 points at radius `sqrt(2) a` and phase `pi/4` are the
    /// corners of the square `[-a, a]^2`; a phase that is not finite is rejected by name.
    #[test]
    fn rim_phase_places_a_square_pad() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/magneto.urdf");
        let model = Model::from_urdf_file(path).unwrap();
        let spec = RobotSpec::magneto(&model).unwrap();
        let a = 0.02;
        let settings = SimSettings {
            rim_points: 4,
            pad_radius: a * std::f64::consts::SQRT_2,
            rim_phase: std::f64::consts::FRAC_PI_4,
            ..SimSettings::default()
        };
        let scene = Scene::try_from_spec(Scene::slope()).unwrap();
        let sim = Simulator::new(model.clone(), spec.clone(), scene.clone(), settings).unwrap();
        let mut corners: Vec<[i8; 2]> = sim
            .rim_F
            .iter()
            .map(|p| {
                assert!(
                    p.z == 0.0 && (p.x.abs() - a).abs() < 1e-15 && (p.y.abs() - a).abs() < 1e-15
                );
                [p.x.signum() as i8, p.y.signum() as i8]
            })
            .collect();
        corners.sort_unstable();
        assert_eq!(corners, [[-1, -1], [-1, 1], [1, -1], [1, 1]]);
        let bad = SimSettings {
            rim_phase: f64::NAN,
            ..SimSettings::default()
        };
        assert!(matches!(
            Simulator::new(model, spec, scene, bad),
            Err(SimError::InvalidParameter {
                name: "rim_phase",
                ..
            })
        ));
    }

    /// `pad_yaw_stiffness` replaces `passive_stiffness` on exactly the passive joints that carry
    /// a foot frame (Magneto's `*_foot_joint_3`, the pad's yaw about its normal), and the step
    /// applies `-k q` on each passive joint with its own `k`; a negative or NaN stiffness is
    /// rejected by name.
    #[test]
    fn pad_yaw_stiffness_springs_only_the_pad_yaw_joints() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/magneto.urdf");
        let model = Model::from_urdf_file(path).unwrap();
        let spec = RobotSpec::magneto(&model).unwrap();
        let scene = Scene::try_from_spec(Scene::slope()).unwrap();
        let settings = SimSettings {
            passive_stiffness: 1.5,
            pad_yaw_stiffness: Some(0.25),
            ..SimSettings::default()
        };
        let mut sim = Simulator::new(model.clone(), spec.clone(), scene.clone(), settings).unwrap();
        let mut yaw = 0;
        for (&j, &k) in spec.passive.iter().zip(&sim.passive_k) {
            let name = &model.joints[j].name;
            if name.ends_with("foot_joint_3") {
                yaw += 1;
                assert_eq!(k, 0.25, "{name}");
            } else {
                assert_eq!(k, 1.5, "{name}");
            }
        }
        assert_eq!(yaw, 4);
        // Deflect every gimbal, switch the magnets off: the passive generalised forces of the
        // step are the springs alone.
        let mut q = sim.q().clone();
        for (i, &iq) in sim.passive_q.clone().iter().enumerate() {
            q[iq] = 0.01 * (i as f64 + 1.0);
        }
        let v = DVector::zeros(model.nv);
        sim.set_state(&q, &v).unwrap();
        for k in 0..spec.feet.len() {
            sim.set_magnet(k, false).unwrap();
        }
        sim.step1().unwrap();
        sim.step2(&DVector::zeros(spec.actuated.len())).unwrap();
        for ((&iq, &iv), &k) in sim.passive_q.iter().zip(&sim.passive_v).zip(&sim.passive_k) {
            assert!((sim.tau[iv] + k * q[iq]).abs() < 1e-15, "joint v {iv}");
        }
        for bad in [-1.0, f64::NAN] {
            let s = SimSettings {
                pad_yaw_stiffness: Some(bad),
                ..SimSettings::default()
            };
            assert!(matches!(
                Simulator::new(model.clone(), spec.clone(), scene.clone(), s),
                Err(SimError::InvalidParameter {
                    name: "pad_yaw_stiffness",
                    ..
                })
            ));
        }
        let s = SimSettings {
            passive_stiffness: -2.0,
            ..SimSettings::default()
        };
        assert!(matches!(
            Simulator::new(model, spec, scene, s),
            Err(SimError::InvalidParameter {
                name: "passive_stiffness",
                ..
            })
        ));
    }

    /// The stabilisation bias of each pad is the velocity field of one rigid twist (so it lies
    /// in the range of the pad's rigid motion), its normal part reproduces the per-point gap
    /// law exactly for up to three points (and a point touching the panel gets no tangential
    /// bias), and no speculative point may approach faster than `phi / dt`. Checked over random
    /// tilted, penetrating pads with 3 and 4 rim points.
    #[test]
    fn pad_biases_are_rigid_and_keep_the_gap_law() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/magneto.urdf");
        let model = Model::from_urdf_file(path).unwrap();
        let spec = RobotSpec::magneto(&model).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let (mut groups, mut mixed) = (0, 0);
        for rim_points in [3, 4] {
            let settings = SimSettings {
                rim_points,
                ..SimSettings::default()
            };
            let (dt, beta, slop) = (settings.dt, settings.baumgarte, settings.penetration_slop);
            let scene = Scene::try_from_spec(Scene::slope()).unwrap();
            let mut sim = Simulator::new(model.clone(), spec.clone(), scene, settings).unwrap();
            let q0 = sim.q().clone();
            for _ in 0..200 {
                let mut q = q0.clone();
                for k in 0..3 {
                    q[k] += rng.random_range(-0.01..0.01);
                }
                for k in 7..q.len() {
                    q[k] += rng.random_range(-0.3..0.3);
                }
                sim.set_state(&q, &DVector::zeros(model.nv)).unwrap();
                sim.step1().unwrap();
                sim.pad_biases();
                let pts = sim.points.clone();
                for (i, p) in pts.iter().enumerate() {
                    if pts[..i]
                        .iter()
                        .any(|o| (o.foot, o.panel) == (p.foot, p.panel))
                    {
                        continue;
                    }
                    let idx: Vec<usize> = (i..pts.len())
                        .filter(|&k| (pts[k].foot, pts[k].panel) == (p.foot, p.panel))
                        .collect();
                    groups += 1;
                    // Least-squares twist (v, w) in C with bias_k = v + w x r_k.
                    let mut a = DMatrix::zeros(3 * idx.len(), 6);
                    let mut b = DVector::zeros(3 * idx.len());
                    let mut scale: f64 = 1e-12;
                    let (mut any_pos, mut any_neg) = (false, false);
                    for (row, &k) in idx.iter().enumerate() {
                        let r = pts[k].R_WC.transpose() * pts[k].r_WFP;
                        let cross = r.cross_matrix();
                        for x in 0..3 {
                            a[(3 * row + x, x)] = 1.0;
                            for y in 0..3 {
                                a[(3 * row + x, 3 + y)] = -cross[(x, y)];
                            }
                            b[3 * row + x] = sim.bias_C[k][x];
                        }
                        scale = scale.max(sim.bias_C[k].amax());
                        let (phi, own, bn) =
                            (sim.point_gap[k], sim.point_own_bias[k], sim.bias_C[k].z);
                        let expect = if phi >= 0.0 {
                            phi / dt
                        } else if phi > -slop {
                            0.0
                        } else {
                            beta * (phi + slop) / dt
                        };
                        assert_eq!(own, expect);
                        any_pos |= phi >= 0.0;
                        any_neg |= phi < -slop;
                        if phi >= 0.0 {
                            assert!(
                                bn <= phi / dt + 1e-12,
                                "speculative point may cross: {bn} > {}",
                                phi / dt
                            );
                        }
                        if idx.len() <= 3 {
                            assert!(
                                (bn - own).abs() <= 1e-9 * scale.max(own.abs()),
                                "{bn} vs {own}"
                            );
                        }
                        // Tangential bias vanishes with the point's gap.
                        let t = sim.bias_C[k].xy().norm();
                        assert!(t <= 1e-9 * scale || phi != 0.0);
                    }
                    mixed += usize::from(any_pos && any_neg);
                    // Twist by the normal equations, regularised for 1- and 2-point pads
                    // (whose twist is not unique); the residual is what no twist explains.
                    let ata = a.transpose() * &a + DMatrix::identity(6, 6) * 1e-14;
                    let x = ata.cholesky().unwrap().solve(&(a.transpose() * &b));
                    let res = (&a * x - &b).amax();
                    assert!(
                        res <= 1e-10 * scale,
                        "bias not rigid: residual {res:e} of {scale:e} ({} points)",
                        idx.len()
                    );
                }
            }
        }
        // The random poses exercise many pads, some straddling the gap law's branches.
        assert!(groups > 500 && mixed > 20, "{groups} pads, {mixed} mixed");
    }

    /// The position update is semi-implicit Euler on the manifold: after every step,
    /// `q' = magneto_model::integrate(q, v' dt)` with the *new* velocity, bit for bit; over
    /// many steps with a tumbling base the quaternion stays unit and never flips hemisphere.
    #[test]
    fn integration_is_the_models_with_the_new_velocity() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/magneto.urdf");
        let model = Model::from_urdf_file(path).unwrap();
        let spec = RobotSpec::magneto(&model).unwrap();
        let mut scene = Scene::flat_ground(0.1);
        scene.panels[0].center = [100.0, 100.0, -100.0];
        let scene = Scene::try_from_spec(scene).unwrap();
        let settings = SimSettings {
            joint_limits: false,
            ..SimSettings::default()
        };
        let dt = settings.dt;
        let mut sim = Simulator::new(model.clone(), spec, scene, settings).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut q = magneto_model::random(&model, &mut rng);
        for k in 7..model.nq {
            q[k] *= 0.3;
        }
        // A fast tumble (up to 6 rad/s about each axis) so that the rotation part matters.
        let v = DVector::from_fn(model.nv, |i, _| {
            let r: f64 = rng.random_range(-1.0..1.0);
            if (3..6).contains(&i) { 6.0 * r } else { r }
        });
        sim.set_state(&q, &v).unwrap();
        let mut hold = sim.pd_hold_here(5.0, 0.5);
        let mut expected = DVector::zeros(model.nq);
        for n in 0..1000 {
            let q0 = sim.q().clone();
            sim.step_with(&mut hold).unwrap();
            if n % 50 == 0 {
                let dv = sim.v() * dt;
                magneto_model::integrate(&model, &q0, &dv, &mut expected).unwrap();
                assert_eq!(sim.q(), &expected, "step {n}");
            }
            let (a, b) = (q0.rows(3, 4), sim.q().rows(3, 4));
            assert!(
                (b.norm() - 1.0).abs() < 1e-14,
                "step {n}: |quat| = {}",
                b.norm()
            );
            assert!(a.dot(&b) > 0.99, "step {n}: quaternion jumped");
        }
    }
}
