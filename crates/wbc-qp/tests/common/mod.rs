//! Closed-loop fixtures: Magneto in `climb-sim` under the WBC.
#![allow(dead_code, non_snake_case)]

use climb_sim::{Command, Controller, Scene, SceneSpec, Sensors, SimError, SimSettings, Simulator};
use magneto_model::{Data, Model, RobotSpec, center_of_mass};
use nalgebra::{DVector, Quaternion, UnitQuaternion, Vector3};
use wbc_qp::{CoMReference, FootContact, SwingReference, TickReport, Wbc, WbcInput, WbcSettings};

/// The authors' gimbal spring (PAPER-NOTES 5), N m/rad, in the simulator and the controller.
pub const GIMBAL_SPRING: f64 = 5.0;

/// The shipped scenarios' gimbal spring, N m/rad (simulator and controller; none on the pad's
/// yaw). 1 N m/rad until session 14; 0.75 lands the pads as flat and shifts the stance pads'
/// centres of pressure less (docs/wbc.md section 6).
pub const CLIMBING_GIMBAL_SPRING: f64 = 0.75;

/// Default controller settings with the gimbal spring modelled.
pub fn settings() -> WbcSettings {
    WbcSettings {
        passive_stiffness: GIMBAL_SPRING,
        ..WbcSettings::default()
    }
}

pub fn model() -> Model {
    Model::from_urdf_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/magneto.urdf"
    ))
    .unwrap()
}

pub fn sim(scene: SceneSpec) -> Simulator {
    sim_with(scene, Rig::Authors)
}

/// The simulated robot and the controller's model of it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rig {
    /// The authors' simulator: gimbal spring 5 N m/rad on every gimbal, the default 3-point
    /// pad and decaying magnet law; the authors' swing and uniform force weights.
    Authors,
    /// The shipped scenarios' robot (assets/scenarios, docs/climbing.md section 11): gimbal
    /// spring [`CLIMBING_GIMBAL_SPRING`], none on the pad's yaw, the pad touching at the corners of the
    /// controller's 40 mm CoP square, the constant magnet law of the authors' simulator; the
    /// landing swing (the last 10 mm at 0.2 m/s, measured from the pad's lowest rim point from
    /// 0.6 of the swing on, the tangential motion as the minimum-jerk step), capacity-normalised
    /// force weights and the moving foot's magnet released at the start of the swing
    /// ([`magnet_release_of`]), the step ending when the landed pad lies flat
    /// ([`seating_of`]): slope-known's controller.
    Climbing,
}

/// The simulator of `rig` on `scene`.
pub fn sim_with(scene: SceneSpec, rig: Rig) -> Simulator {
    let model = model();
    let spec = RobotSpec::magneto(&model).unwrap();
    let settings = match rig {
        Rig::Authors => SimSettings {
            passive_stiffness: GIMBAL_SPRING,
            ..SimSettings::default()
        },
        Rig::Climbing => SimSettings {
            passive_stiffness: CLIMBING_GIMBAL_SPRING,
            pad_yaw_stiffness: Some(0.0),
            rim_points: 4,
            pad_radius: 0.02 * std::f64::consts::SQRT_2,
            rim_phase: std::f64::consts::FRAC_PI_4,
            magnet: climb_sim::MagnetLaw::constant(),
            ..SimSettings::default()
        },
    };
    Simulator::new(model, spec, Scene::try_from_spec(scene).unwrap(), settings).unwrap()
}

/// The controller settings of `rig`.
pub fn settings_with(rig: Rig) -> WbcSettings {
    match rig {
        Rig::Authors => settings(),
        Rig::Climbing => WbcSettings {
            passive_stiffness: CLIMBING_GIMBAL_SPRING,
            pad_yaw_stiffness: Some(0.0),
            weights: wbc_qp::QpWeights {
                capacity_normalised: Some(5.0),
                ..wbc_qp::QpWeights::default()
            },
            ..WbcSettings::default()
        },
    }
}

/// When the moving foot's magnet switches off with `rig`: the authors' rig at the start of the
/// pre-swing transition, the climbing rig at the start of the swing (`wbc_qp::MagnetRelease`).
pub fn magnet_release_of(rig: Rig) -> wbc_qp::MagnetRelease {
    match rig {
        Rig::Authors => wbc_qp::MagnetRelease::PreSwingStart,
        Rig::Climbing => wbc_qp::MagnetRelease::SwingStart,
    }
}

/// The swing set-down of `rig`.
pub fn landing_of(rig: Rig) -> Option<wbc_qp::Landing> {
    (rig == Rig::Climbing).then_some(wbc_qp::Landing {
        approach_speed: 0.2,
        approach_height: 0.01,
        minimum_jerk: true,
        rim: Some(wbc_qp::RimFollow::new(0.6, [0.02, 0.02])),
        ..wbc_qp::Landing::default()
    })
}

/// The column steps' set-down: the climbing rig's, aimed against the roll at touchdown
/// (`wbc_qp::RimFollow::roll_aim`, blended in over the first half of the swing).
pub fn column_landing() -> Option<wbc_qp::Landing> {
    landing_of(Rig::Climbing).map(|mut l| {
        l.rim = l.rim.map(|r| wbc_qp::RimFollow {
            roll_aim: Some(COLUMN_ROLL_AIM),
            ..r
        });
        l
    })
}

/// `wbc_qp::RimFollow::roll_aim` of the column steps: the aim is fully in by half the swing.
pub const COLUMN_ROLL_AIM: f64 = 0.5;

/// The goal IK's joint-limit margin on the column, rad (`wbc_qp::GoalSettings::limit_margin`).
pub const COLUMN_GOAL_MARGIN: f64 = 0.06;

/// The column steps' goal: the body shift with the base free to turn, every joint
/// [`COLUMN_GOAL_MARGIN`] inside its limits.
pub fn column_goal(sim: &Simulator) -> StepGoal {
    StepGoal::BodyShift {
        ik: Box::new(
            wbc_qp::GoalIk::new(
                sim.model(),
                wbc_qp::GoalSettings {
                    limit_margin: COLUMN_GOAL_MARGIN,
                    ..wbc_qp::GoalSettings::default()
                },
            )
            .unwrap(),
        ),
        base: wbc_qp::BaseMotion::Turn,
    }
}

/// The step timer's seating wait with `rig`: the climbing rig waits for the landed pad to lie
/// within 0.3 deg of its face (`wbc_qp::Seating` with slope-known's tilt), the authors' rig
/// does not.
pub fn seating_of(rig: Rig) -> Option<wbc_qp::Seating> {
    (rig == Rig::Climbing).then(|| wbc_qp::Seating {
        tilt: 0.3f64.to_radians(),
        ..wbc_qp::Seating::default()
    })
}

/// Base orientation of a configuration.
pub fn base_rotation(q: &DVector<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q[6], q[3], q[4], q[5]))
}

/// Per-tick references the test drives.
pub struct Refs {
    pub contacts: Vec<FootContact>,
    pub com: CoMReference,
    pub base: UnitQuaternion<f64>,
    pub swing: Option<SwingReference>,
    pub posture: DVector<f64>,
}

/// The WBC as a simulator controller: references from `refs`, low-level PD kp 20, kd 3.
pub struct WbcDriver {
    pub wbc: Wbc,
    pub refs: Refs,
    pub act_q: Vec<usize>,
    pub act_v: Vec<usize>,
    q_act: Vec<f64>,
    v_act: Vec<f64>,
    /// The last applied torques (feed-forward plus the low-level PD), N m.
    pub tau: Vec<f64>,
    pub last: Option<TickReport>,
    pub keep_report: bool,
    pub fallbacks: usize,
    /// How [`climb_step`] places each step's CoM and posture goal.
    pub goal: StepGoal,
    /// The step timer's seating wait ([`seating_of`]).
    pub seating: Option<wbc_qp::Seating>,
    /// The step timer's roll hold at touchdown (`wbc_qp::RollYield`; the column's steps).
    pub roll: Option<wbc_qp::RollYield>,
}

/// The CoM and posture goal of a step.
#[derive(Debug, Clone)]
pub enum StepGoal {
    /// The feet-centroid rule: the CoM moves `dp / n_feet`, the posture is held.
    FeetCentroid,
    /// The climbing loop's goal IK (`wbc_qp::GoalIk`, as `climb_control::GoalRule::Ik`): every
    /// foot where it is, the moved one at its target, the base orientation and joint posture of
    /// the start of the run; the goal's CoM and actuated joints become the step's goals. A goal
    /// that does not converge falls back to the feet-centroid rule, as in the loop.
    Ik {
        ik: Box<wbc_qp::GoalIk>,
        q_start: DVector<f64>,
        R_WB0: nalgebra::Matrix3<f64>,
    },
    /// The column scenarios' body-shift rule (`climb_control::GoalRule::BodyShift`): the base
    /// origin moves `dp / n_feet`, the legs reach their feet from there (the goal IK with the
    /// base fixed, or free to turn with `BaseMotion::Turn`); that configuration's CoM
    /// (carried: `wbc_qp::goal::carried_com`) and actuated joints are the goals, and a turned
    /// goal's base orientation is the base orientation task's reference, blended in over the
    /// full support.
    BodyShift {
        ik: Box<wbc_qp::GoalIk>,
        base: wbc_qp::BaseMotion,
    },
}

impl StepGoal {
    /// The goal IK with the simulator's current state as the run's start.
    pub fn ik(sim: &Simulator) -> Self {
        let q = sim.q().clone();
        Self::Ik {
            ik: Box::new(
                wbc_qp::GoalIk::new(sim.model(), wbc_qp::GoalSettings::default()).unwrap(),
            ),
            R_WB0: *base_rotation(&q).to_rotation_matrix().matrix(),
            q_start: q,
        }
    }
}

impl WbcDriver {
    pub fn new(sim: &Simulator, settings: WbcSettings, mu: f64, f_m: f64) -> Self {
        let model = sim.model().clone();
        let spec = sim.spec().clone();
        let act_v = spec.actuated_v_indices(&model);
        let act_q: Vec<usize> = spec
            .actuated
            .iter()
            .map(|&j| model.joints[j].idx_q)
            .collect();
        let q = sim.q().clone();
        let mut data = Data::new(&model);
        let com = center_of_mass(&model, &mut data, &q).unwrap();
        let posture = DVector::from_iterator(act_q.len(), act_q.iter().map(|&i| q[i]));
        let nf = spec.feet.len();
        let n = act_q.len();
        Self {
            wbc: Wbc::new(model, spec, settings).unwrap(),
            refs: Refs {
                contacts: vec![FootContact::stance(mu, f_m); nf],
                com: CoMReference::hold(com),
                base: base_rotation(&q),
                swing: None,
                posture,
            },
            act_q,
            act_v,
            q_act: vec![0.0; n],
            v_act: vec![0.0; n],
            tau: vec![0.0; n],
            last: None,
            keep_report: false,
            fallbacks: 0,
            goal: StepGoal::FeetCentroid,
            seating: None,
            roll: None,
        }
    }
}

impl Controller for WbcDriver {
    fn control(&mut self, s: &Sensors, command: &mut Command) -> Result<(), SimError> {
        let input = WbcInput {
            q: &s.q,
            v: &s.v,
            contacts: &self.refs.contacts,
            com: self.refs.com,
            base_orientation: self.refs.base,
            swing: self.refs.swing,
            posture: Some(&self.refs.posture),
        };
        let out = self
            .wbc
            .compute(&input)
            .map_err(|e| SimError::InvalidParameter {
                name: "wbc",
                value: f64::NAN,
                reason: Box::leak(e.to_string().into_boxed_str()),
            })?;
        if !matches!(out.report.status, wbc_qp::TickStatus::Solved) {
            self.fallbacks += 1;
        }
        for (k, (&iq, &iv)) in self.act_q.iter().zip(&self.act_v).enumerate() {
            self.q_act[k] = s.q[iq];
            self.v_act[k] = s.v[iv];
        }
        out.joint_torque(&self.q_act, &self.v_act, 20.0, 3.0, 5.0, &mut self.tau);
        command.tau.as_mut_slice().copy_from_slice(&self.tau);
        for (k, c) in self.refs.contacts.iter().enumerate() {
            command.magnet_on[k] = c.magnet_on;
        }
        if self.keep_report {
            self.last = Some(out.report.clone());
        }
        Ok(())
    }
}

/// CoM of the simulator's current state.
pub fn com_of(sim: &Simulator) -> Vector3<f64> {
    let mut data = Data::new(sim.model());
    center_of_mass(sim.model(), &mut data, sim.q()).unwrap()
}

use centroidal_planner::{PhaseDurations as PlanDurations, Planner, PlannerSettings, StepProblem};
use climb_core::filter::{SecondOrderLowPass, SecondOrderSettings};
use climb_core::spatial::Se3;
use nalgebra::{Matrix3, Rotation3, Vector2};
use wbc_qp::{PhaseDurations, StepPhase, StepTimer, SwingTrajectory};

/// The smallest rotation taking unit `a` onto unit `b`.
pub fn smallest_turn(a: &Vector3<f64>, b: &Vector3<f64>) -> Matrix3<f64> {
    let axis = a.cross(b);
    let s = axis.norm();
    if s < 1e-12 {
        return Matrix3::identity();
    }
    Rotation3::from_axis_angle(&nalgebra::Unit::new_unchecked(axis / s), s.atan2(a.dot(b)))
        .into_inner()
}

/// The panel normal under foot `k` (must be in contact).
pub fn panel_normal(sim: &Simulator, k: usize) -> Vector3<f64> {
    let p = sim.sensors().feet[k].panel.expect("foot on a panel");
    sim.scene().panels[p].normal()
}

/// What one step did.
#[derive(Debug, Default)]
pub struct StepStats {
    /// Landing position error of the swing pad, m.
    pub landing_error: f64,
    /// Angle between the landed pad normal and the panel normal, rad.
    pub normal_error: f64,
    /// Largest filtered stance-pad speed, m/s.
    pub max_stance_speed: f64,
    /// Largest filtered sliding speed of a stance pad's touching rim points
    /// (`climb_sim::FootSensor::sliding_speed`, ground truth: zero for a pad that rolls, the
    /// rim speed for one that spins; the same filter as the slip speed), m/s.
    pub max_stance_sliding: f64,
    /// Largest passive dynamics residual of the QP.
    pub max_residual: f64,
    /// Largest violation of a wrench-cone row by the QP solution (N).
    pub max_cone_violation: f64,
    /// Solved ticks, fallback ticks.
    pub solved: usize,
    pub fallbacks: usize,
    pub not_held: usize,
    /// Where the largest stance speed happened (foot, phase, time in phase).
    pub worst: (usize, usize, f64),
    /// Ticks per phase.
    pub ticks: [usize; 4],
    /// Largest filtered speed of each foot (spec order) in each phase of the step and in the
    /// hold after it (index 4), m/s; the moving foot's filter is held reset in its swing (0 there)
    /// and restarts at touchdown, as the estimator's.
    pub peaks: Vec<[f64; 5]>,
    /// The planner solved the step (else its returned plan is used anyway).
    pub plan_solved: bool,
}

/// Runs one planned climbing step of `foot` (spec index): plan from the current state, then the
/// four phases under the WBC, then `hold` s of full support. `mu`, `f_m` per foot are believed
/// exactly; `step` is the step length along `-x_B`; `height` the swing height.
pub fn climb_step(
    sim: &mut Simulator,
    driver: &mut WbcDriver,
    foot: usize,
    params: &[(f64, f64)],
    step: f64,
    height: f64,
    durations: [f64; 4],
    hold: f64,
    landing: Option<wbc_qp::Landing>,
    magnet_release: wbc_qp::MagnetRelease,
) -> StepStats {
    climb_step_observed(
        sim,
        driver,
        foot,
        params,
        step,
        height,
        durations,
        hold,
        landing,
        magnet_release,
        &mut |_| {},
    )
}

/// What the observer of [`climb_step_observed`] sees after each tick (before the timer
/// advances): the simulator after the step, the driver with the tick's report, the timer of the
/// tick, the filtered slip velocities of every foot.
pub struct TickView<'a> {
    pub sim: &'a Simulator,
    pub driver: &'a WbcDriver,
    pub timer: &'a StepTimer,
    pub foot: usize,
    pub filtered: &'a [Vector2<f64>],
}

/// [`climb_step`] with a per-tick observer (diagnostics).
///
/// Study switches (environment, off by default): `XE=0` turns early touchdown off; `TDPRINT`
/// prints the moving pad's offset from its target and its tilt at every change of
/// phase, roll hold or completion (session 17); `GOALPRINT` the body-shift goal's status.
pub fn climb_step_observed(
    sim: &mut Simulator,
    driver: &mut WbcDriver,
    foot: usize,
    params: &[(f64, f64)],
    step: f64,
    height: f64,
    durations: [f64; 4],
    hold: f64,
    landing: Option<wbc_qp::Landing>,
    magnet_release: wbc_qp::MagnetRelease,
    observer: &mut dyn FnMut(&TickView<'_>),
) -> StepStats {
    let model = sim.model().clone();
    let spec = sim.spec().clone();
    let nf = spec.feet.len();
    let dt = sim.settings().dt;
    sim.step1().unwrap();
    let q = sim.q().clone();
    let mut data = Data::new(&model);
    let p_a = center_of_mass(&model, &mut data, &q).unwrap();
    let R_WB = base_rotation(&q);
    // Contact set from the current state.
    let mut feet = Vec::with_capacity(nf);
    for k in 0..nf {
        let X = sim.foot_pose(k);
        let n = panel_normal(sim, k);
        let R_WC = smallest_turn(&X.rotation.column(2).into_owned(), &n) * X.rotation;
        feet.push(centroidal_planner::FootContact {
            name: spec.feet[k].name.clone(),
            p_WC: X.translation,
            R_WC,
            mu: params[k].0,
            f_m: params[k].1,
        });
    }
    let n_swing = panel_normal(sim, foot);
    let dpos = R_WB * Vector3::new(-step, 0.0, 0.0);
    let dp = dpos - n_swing * dpos.dot(&n_swing);
    let mut p_b = p_a + dp / nf as f64;
    let carried = driver.wbc.settings().swing_leg_com == wbc_qp::SwingLegCom::Carried;
    let frames: Vec<usize> = spec.feet.iter().map(|f| f.frame).collect();
    let mut targets: Vec<Se3> = (0..nf).map(|k| sim.foot_pose(k)).collect();
    targets[foot].translation += dp;
    // The goal IK of the step's rule and whether its configuration is used.
    let solved = match &mut driver.goal {
        StepGoal::FeetCentroid => None,
        StepGoal::BodyShift { ik, base } => {
            let mut q_shift = q.clone();
            for i in 0..3 {
                q_shift[i] += dp[i] / nf as f64;
            }
            let R = *R_WB.to_rotation_matrix().matrix();
            let status = ik
                .solve(&model, &frames, &targets, &R, &q_shift, &q, *base)
                .unwrap();
            if std::env::var("GOALPRINT").is_ok() {
                println!("goal {status:?}");
            }
            Some((ik.q().clone(), !status.numerical_failure))
        }
        StepGoal::Ik { ik, q_start, R_WB0 } => {
            let status = ik
                .solve(
                    &model,
                    &frames,
                    &targets,
                    R_WB0,
                    &q,
                    q_start,
                    wbc_qp::BaseMotion::Free,
                )
                .unwrap();
            if !status.usable() {
                println!("goal IK did not converge: {status:?}");
            }
            Some((ik.q().clone(), status.usable()))
        }
    };
    if let Some((q_goal, true)) = &solved {
        p_b = if carried {
            wbc_qp::goal::carried_com(&model, &spec, foot, &q, q_goal, &mut data).unwrap()
        } else {
            center_of_mass(&model, &mut data, q_goal).unwrap()
        };
        for (a, &iq) in driver.act_q.iter().enumerate() {
            driver.refs.posture[a] = q_goal[iq];
        }
    }
    // The step is planned from the measured CoM (a carried swing leg's last shift is in it).
    driver.wbc.clear_com_offset();
    let plan_d =
        PlanDurations::from_state_machine(durations[0], durations[1], durations[2], durations[3]);
    let problem = StepProblem::new(data.mass, feet.clone(), foot, dp, p_a, p_b, plan_d);
    let mut planner = Planner::new(PlannerSettings::default()).unwrap();
    let status = planner.plan(&problem).unwrap();
    // As the authors, an infeasible plan is still executed (PAPER-NOTES 2.7); the tests count it.
    let plan_solved = status.is_solved();
    let plan = planner.climb_plan().clone();
    let target = Se3::new(feet[foot].R_WC, feet[foot].p_WC + dp);
    let early = std::env::var("XE").map_or(true, |v| v != "0");
    let mut timer = StepTimer::new(
        PhaseDurations::from_array(durations),
        foot,
        early.then(wbc_qp::EarlyTouchdown::default),
    )
    .unwrap()
    .with_magnet_release(magnet_release);
    if let Some(seating) = driver.seating {
        timer = timer.with_seating(seating).unwrap();
    }
    if let Some(roll) = driver.roll {
        timer = timer.with_roll_yield(roll).unwrap();
    }
    for (k, c) in driver.refs.contacts.iter_mut().enumerate() {
        c.mu = params[k].0;
        c.f_m = params[k].1;
    }
    driver.refs.base = R_WB;
    // A turned goal's base orientation, blended in over the full support.
    let R_goal = match (&solved, &driver.goal) {
        (
            Some((q_goal, true)),
            StepGoal::BodyShift {
                base: wbc_qp::BaseMotion::Turn,
                ..
            },
        ) => base_rotation(q_goal),
        _ => R_WB,
    };
    driver.keep_report = true;
    let mut swing: Option<SwingTrajectory> = None;
    let mut filters: Vec<SecondOrderLowPass<nalgebra::SVector<f64, 2>>> = (0..nf)
        .map(|_| SecondOrderLowPass::try_new(SecondOrderSettings::default()).unwrap())
        .collect();
    let mut sliding_filters: Vec<SecondOrderLowPass<f64>> = (0..nf)
        .map(|_| SecondOrderLowPass::try_new(SecondOrderSettings::default()).unwrap())
        .collect();
    let mut stats = StepStats {
        plan_solved,
        peaks: vec![[0.0; 5]; nf],
        ..StepStats::default()
    };
    let total = ((durations.iter().sum::<f64>() + hold) / dt).round() as usize;
    let start_pads: Vec<Vector3<f64>> = (0..nf).map(|k| sim.foot_pose(k).translation).collect();
    let mut peak_t = (0usize, 0.0f64, 0usize);
    let mut filtered = vec![Vector2::zeros(); nf];
    let mut data_v = Data::new(&model);
    let mut td_prev = (StepPhase::FullSupport, false, false);
    for _ in 0..total {
        driver.refs.base = R_WB.slerp(
            &R_goal,
            wbc_qp::smooth_step(timer.time_in_step() / durations[0]),
        );
        timer.write_contacts(&mut driver.refs.contacts).unwrap();
        let (p, v, a) = plan.com(timer.time_in_step());
        driver.refs.com = CoMReference {
            position: p,
            velocity: v,
            acceleration: a,
        };
        if timer.phase() == StepPhase::Swing
            && !timer.is_done()
            && timer.time_in_phase() + 1.5 * dt > durations[2]
        {
            let e = sim.foot_pose(foot).translation - target.translation;
            println!("end of swing: foot error {:?} mm", (e * 1e3).as_slice());
        }
        if timer.phase() == StepPhase::Swing && !timer.is_done() {
            let traj = swing.get_or_insert_with(|| {
                // The authors aim 1 cm into the surface so that the pad touches before the swing ends.
                let press = 0.01;
                let aim = Se3::new(target.rotation, target.translation - press * n_swing);
                match landing {
                    Some(l) => SwingTrajectory::with_landing(
                        foot,
                        sim.foot_pose(foot),
                        target,
                        height,
                        durations[2],
                        l,
                    ),
                    None => {
                        SwingTrajectory::new(foot, sim.foot_pose(foot), aim, height, durations[2])
                    }
                }
                .unwrap()
            });
            // With `Landing::rim` the set-down follows the pad's lowest rim point.
            let R_WF = sim.foot_pose(foot).rotation;
            driver.refs.swing = Some(traj.sample_following_rim(timer.time_in_phase(), &R_WF));
        } else {
            driver.refs.swing = None;
        }
        // The landed pad's roll (`RollYield`, as `climb_control`): its sensed wrench is a known
        // load, and its leg yields along the sensed force.
        if timer.is_rolling()
            && let Some(roll) = timer.roll_yield()
        {
            let w = &sim.sensors().feet[foot].wrench_F;
            driver.refs.swing = Some(roll.reference(foot, &sim.foot_pose(foot), &w.linear));
        }
        let ext = timer
            .is_rolling()
            .then(|| sim.sensors().feet[foot].wrench_F.to_vector().into());
        driver.wbc.set_external_wrench(foot, ext).unwrap();
        if !timer.is_done() {
            stats.ticks[timer.phase().index()] += 1;
        }
        sim.step_with(driver).unwrap();
        let rep = driver.last.as_ref().unwrap();
        if rep.status.is_applied() {
            if rep.status != wbc_qp::TickStatus::Solved {
                stats.not_held += 1;
                if stats.not_held < 4 {
                    println!(
                        "not held in {} at {:.3}: {:?}",
                        timer.phase(),
                        timer.time_in_phase(),
                        rep.status
                    );
                }
            }
            stats.solved += 1;
            stats.max_residual = stats.max_residual.max(rep.dynamics_residual);
            for k in 0..nf {
                let c = &driver.refs.contacts[k];
                if !c.stance {
                    continue;
                }
                let mut w = rep.reaction[k];
                w[2] += c.pull();
                let half = driver.wbc.settings().pad_half_size;
                let rows = climb_core::cone::contact_wrench_cone_rows(c.mu, half[0], half[1]);
                for row in rows.iter() {
                    let s: f64 = row.iter().zip(&w).map(|(a, b)| a * b).sum();
                    stats.max_cone_violation = stats.max_cone_violation.max(-s);
                }
                stats.max_cone_violation = stats
                    .max_cone_violation
                    .max(rep.reaction[k][2] - c.max_normal_force(driver.wbc.settings()));
            }
        } else {
            if stats.fallbacks < 3 {
                let nc = driver.wbc.last_contact_count().unwrap();
                let (pr, y) = driver.wbc.last_qp(nc).unwrap();
                let mut act = Vec::new();
                for i in 0..pr.n_in() {
                    let r = pr.residual(climb_core::qp::QpConstraint::Ineq(i), y);
                    if r.abs() < 1e-7 {
                        act.push(i);
                    }
                }
                println!(
                    "  nc {nc} active rows {:?} (torque rows start at {})",
                    act,
                    18 * nc
                );
                println!(
                    "  xdd {:?}",
                    rep.contact_acceleration
                        .iter()
                        .map(|a| a
                            .iter()
                            .map(|x| (x * 10.0).round() / 10.0)
                            .collect::<Vec<_>>())
                        .collect::<Vec<_>>()
                );
                println!(
                    "  Fr {:?}",
                    rep.reaction
                        .iter()
                        .map(|a| a
                            .iter()
                            .map(|x| (x * 10.0).round() / 10.0)
                            .collect::<Vec<_>>())
                        .collect::<Vec<_>>()
                );
                println!(
                    "  contacts {:?}",
                    driver
                        .refs
                        .contacts
                        .iter()
                        .map(|c| (c.stance, c.magnet_on, (c.blend * 1000.0).round() / 1000.0))
                        .collect::<Vec<_>>()
                );
            }
            if stats.fallbacks % 25 == 0 {
                println!(
                    "fallback in {} at {:.3}: {:?}",
                    timer.phase(),
                    timer.time_in_phase(),
                    rep.status
                );
            }
            stats.fallbacks += 1;
        }
        for k in 0..nf {
            let vs: Vector2<f64> = sim.sensors().feet[k].slip_velocity_C;
            if k == foot && timer.phase() == StepPhase::Swing && !timer.is_done() {
                // As the estimator's slip filter (`contact_estimator::slip`): held reset in the
                // swing, re-initialised by the first sample after touchdown.
                filters[k].reset();
                sliding_filters[k].reset();
                filtered[k] = Vector2::zeros();
                continue;
            }
            let f = filters[k].update(vs).unwrap();
            filtered[k] = f;
            let slot = if timer.is_done() {
                4
            } else {
                timer.phase().index()
            };
            stats.peaks[k][slot] = stats.peaks[k][slot].max(f.norm());
            // The moving foot is a stance foot too in its full support and once its step is
            // done (in its transitions it is being released or seated).
            let stance_now =
                k != foot || timer.is_done() || timer.phase() == StepPhase::FullSupport;
            if stance_now && vs.norm() > peak_t.1 {
                peak_t = (k, vs.norm(), sim.sensors().feet[k].active_points);
            }
            let sliding = sliding_filters[k]
                .update(sim.sensors().feet[k].sliding_speed)
                .unwrap();
            if stance_now {
                stats.max_stance_sliding = stats.max_stance_sliding.max(sliding);
            }
            if stance_now && f.norm() > stats.max_stance_speed {
                stats.max_stance_speed = f.norm();
                stats.worst = (k, timer.phase().index(), timer.time_in_phase());
            }
        }
        if std::env::var("TDPRINT").is_ok() {
            let ev = (timer.phase(), timer.is_rolling(), timer.is_done());
            if ev != td_prev {
                let X = sim.foot_pose(foot);
                let e = X.translation - target.translation;
                let n = target.rotation.column(2).into_owned();
                println!(
                    "   {:?} rolling {} done {} at tick {}: pad {:.2} mm off ({:.2} along the normal, in-plane {:.2?}), tilt {:.2} deg",
                    ev.0,
                    ev.1,
                    ev.2,
                    stats.solved,
                    e.norm() * 1e3,
                    e.dot(&n) * 1e3,
                    ((e - n * e.dot(&n)) * 1e3).as_slice(),
                    X.rotation.column(2).angle(&n).to_degrees()
                );
                td_prev = ev;
            }
        }
        observer(&TickView {
            sim,
            driver,
            timer: &timer,
            foot,
            filtered: &filtered,
        });
        let tilt = sim
            .foot_pose(foot)
            .rotation
            .column(2)
            .angle(&target.rotation.column(2));
        magneto_model::forward_kinematics_velocity(&model, &mut data_v, sim.q(), sim.v()).unwrap();
        let w = magneto_model::frame_velocity(
            &model,
            &data_v,
            spec.feet[foot].frame,
            magneto_model::ReferenceFrame::Local,
        )
        .angular;
        let rate = w.x.hypot(w.y);
        timer
            .advance_with_tilt(dt, sim.sensors().feet[foot].wrench_F.linear.z, tilt, rate)
            .unwrap();
    }
    sim.step1().unwrap();
    let drift: Vec<f64> = (0..nf)
        .filter(|&k| k != foot)
        .map(|k| (sim.foot_pose(k).translation - start_pads[k]).norm() * 1e3)
        .collect();
    println!(
        "   stance pad drift over the step (mm): {drift:?}; peak raw slip speed {:.1} mm/s at foot {} ({} rim points)",
        peak_t.1 * 1e3,
        peak_t.0,
        peak_t.2
    );
    let X = sim.foot_pose(foot);
    stats.landing_error = (X.translation - target.translation).norm();
    let n = panel_normal(sim, foot);
    stats.normal_error = X.rotation.column(2).into_owned().angle(&n);
    driver.refs.com = CoMReference::hold(plan.com(plan.end_time()).0);
    stats
}

/// `X_WF` of foot `k` at configuration `q`.
pub fn foot_pose_of(wbc: &Wbc, q: &DVector<f64>, k: usize) -> Se3 {
    let model = wbc.model();
    let mut data = Data::new(model);
    magneto_model::forward_kinematics(model, &mut data, q).unwrap();
    data.oMf[wbc.spec().feet[k].frame]
}
