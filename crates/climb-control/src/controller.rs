//! The climbing controller: one [`ClimbController::tick`] per control period, from
//! [`SensorReadings`] to [`Commands`].
//!
//! # The tick (issue 12, "The loop")
//!
//! 1. Validate the readings; forward kinematics and CoM of the measured `q`, `v`.
//! 2. First tick only (the **first-tick rule**): latch the start configuration (the posture
//!    reference of every goal IK), the base orientation and each foot's contact frame (its foot
//!    frame: the pads are seated); command every magnet on, hold the measured joint angles and
//!    the measured CoM. The run then waits [`ClimbSettings::initial_hold`] seconds before the
//!    first step, so that the estimator's velocity filters (30 Hz) have data and the robot is
//!    at rest when the first plan reads its state.
//!
//!    Schedule: the phase timer of the step ([`wbc_qp::StepTimer`]) advances by the time
//!    between two readings; with early touchdown ([`ClimbSettings::early_touchdown`]) the
//!    swing ends when the moving foot's sensed normal force passes the threshold, so a step
//!    can be shorter than the script's; with the seating wait ([`ClimbSettings::seating`]) the
//!    post-swing transition lasts until the landed pad lies flat or has stopped turning (the
//!    pad frame's tilt from the swing target and its rate, from the readings' kinematics), so
//!    a step can be longer; with the roll hold ([`ClimbSettings::roll_yield`]) the post-swing
//!    transition starts only once the landed pad has rolled onto its face; the next step
//!    starts on the tick the previous one ends.
//! 3. Estimator ([`contact_estimator`]) on every foot: slip detection, `alpha_s`, the
//!    Kalman-like estimate and its acceptance; the steady-slide rule ([`crate::mode`]).
//! 4. Planner: at the first tick of a step's full support, the goal configuration
//!    ([`crate::goal`]), then the step plan ([`centroidal_planner::Planner::plan`], eq. 15).
//!    When an accepted estimate requests it (modes `estimation`, `both`): re-plan with
//!    eq. 15 in the planner's pre-swing (`T1` = full support) or eqs. 22-24 in its swing
//!    (`T2` = pre-swing transition + swing), from the current CoM reference; none in the
//!    post-swing transition (Table 2, PAPER-NOTES 2.9).
//! 5. Body ([`crate::body`]): the phase's contact set, magnet switches and blends
//!    ([`wbc_qp::StepTimer::write_contacts`]), the CoM and swing references
//!    ([`wbc_qp::SwingTrajectory`]; while a landed pad rolls, [`wbc_qp::RollYield::reference`]
//!    and the pad's F/T wrench as a known load); the backend's torques through the low-level PD
//!    ([`wbc_qp::WbcOutput::joint_torque`]).
//!
//! Nothing in the tick allocates (`tests/allocation.rs`), including the ticks that plan.

use std::collections::BTreeMap;

use centroidal_planner::{
    CoMTrajectory, FootContact, Phase, PhaseDurations, PlanStatus, Planner, PlannerSettings,
    StepProblem,
};
use climb_core::spatial::Se3;
use contact_estimator::{
    ContactEstimator, ContactMode, ContactParameters, Decision, EstimationStatus,
    EstimatorSettings, KalmanStatus, SlipEvent,
};
use magneto_model::{
    Data, Model, ReferenceFrame, RobotSpec, center_of_mass, center_of_mass_velocity_at_kinematics,
    forward_kinematics, forward_kinematics_velocity, frame_velocity,
};
use nalgebra::{DVector, Matrix3, Rotation3, UnitQuaternion, Vector3};
use wbc_qp::{
    CoMReference, EarlyTouchdown, FootContact as WbcFootContact, Landing, MagnetRelease,
    PhaseDurations as WbcDurations, PhaseEvent, RollYield, Seating, StepTimer, SwingReference,
    SwingTrajectory, TickStatus, cosine_blend, smooth_step,
};

use crate::body::{BodyBackend, BodyOutput, BodyRequest, BodySettings, FootWeights};
use crate::error::ControlError;
use crate::mode::{ControllerMode, MuOnlyState, SteadySlide, mu_with_believed_adhesion};
use crate::script::{MotionScript, StepPhase, known_feet};
use crate::sensing::{PadMeasurement, PadSensing, SensorReadings};
use wbc_qp::goal::{GoalIk, GoalSettings, GoalStatus};

/// Settings of the climbing controller. Validated by [`ClimbController::new`].
#[derive(Debug, Clone, PartialEq)]
pub struct ClimbSettings {
    /// Adaptation mode. Default [`ControllerMode::Both`].
    pub mode: ControllerMode,
    /// The motion script. Default [`MotionScript::slope`].
    pub script: MotionScript,
    /// Number of steps to climb; afterwards the controller holds. Default 8.
    pub steps: usize,
    /// Contact parameters the controller assumes for every foot not in `assumed_feet`.
    /// Default `mu = 0.5`, `f_m = 50 N` (section 6.4).
    pub assumed: ContactParameters,
    /// Per-foot assumed parameters by foot name.
    pub assumed_feet: BTreeMap<String, ContactParameters>,
    /// Estimator settings (the prior is replaced by the assumed parameters). Default
    /// [`EstimatorSettings::default`].
    pub estimator: EstimatorSettings,
    /// Planner settings. Default [`PlannerSettings::default`] (the paper's method).
    pub planner: PlannerSettings,
    /// What to do with an unobservable steady slide. Default [`SteadySlide::MuOnly`].
    pub steady_slide: SteadySlide,
    /// Time between the first tick and the start of the first step, s (`>= 0`). Default 0.5:
    /// the scene's initial state is not an equilibrium, and the pads seat under the body
    /// controller before the first plan reads the state.
    pub initial_hold: f64,
    /// Goal IK settings.
    pub goal: GoalSettings,
    /// The body backend. Default [`BodySettings::Wbc`] with [`wbc_qp::WbcSettings::default`]
    /// (its adaptation rule is set by `mode`).
    pub body: BodySettings,
    /// Low-level joint PD gain, N m/rad. Default 20 (PAPER-NOTES 1).
    pub kp: f64,
    /// Low-level joint PD damping, N m s/rad. Default 3.
    pub kd: f64,
    /// Actuator torque limit, N m. Default 5.
    pub torque_limit: f64,
    /// Depth below the surface of the swing target along the normal, m (the authors land 1 cm
    /// "into" the panel so that the pad presses on it; PAPER-NOTES 2.10). Default 0.01.
    pub touchdown_depth: f64,
    /// The swing's set-down ([`Landing`], ours): the tangential motion done before the pad
    /// comes down, slowly, on the panel. `None`: the authors' two Hermite pieces aimed
    /// `touchdown_depth` into the panel. Default `Some(Landing::default())`.
    pub landing: Option<Landing>,
    /// When the moving foot's magnet switches off ([`MagnetRelease`]): at the start of the
    /// pre-swing transition as the authors (default), or at the start of the swing, once the
    /// blends have moved the load off the pad (ours; docs/wbc.md section 3).
    pub magnet_release: MagnetRelease,
    /// Early touchdown: the swing ends when the moving foot's sensed normal force (F/T `z`,
    /// N) exceeds the threshold after a fraction of the swing. Default
    /// `Some(EarlyTouchdown::default())` (half the swing, 5 N); `None` ends it on time only.
    pub early_touchdown: Option<EarlyTouchdown>,
    /// The seating wait (ours, [`Seating`]): a step ends when its landed pad lies within the
    /// tilt of its target orientation (the pad frame's `z` against the swing target's) or has
    /// stopped turning, both from the kinematics of the readings, or after the timeout; until
    /// then the controller holds the end of the post-swing transition. Default `None`: the
    /// step ends with the transition's duration, as the authors.
    pub seating: Option<Seating>,
    /// The landed pad's roll onto its face with its leg yielding (ours, [`RollYield`]): while
    /// the pad is tilted and turning at the start of the post-swing transition, the foot is
    /// out of the contact set with its magnet on, its F/T wrench is a known load of the
    /// whole-body controller and its swing reference is [`RollYield::reference`] of the
    /// readings. Default `None`: the pad is a rigid contact from touchdown, as the authors.
    pub roll_yield: Option<RollYield>,
    /// Rejects estimates from slides that are mostly a spin of the pad about its normal
    /// (default `Some(SpinGate::default())`; `None` accepts every estimate the estimator's
    /// gate accepts, as the authors). See [`SpinGate`].
    pub spin_gate: Option<SpinGate>,
    /// Rejects the moving foot's estimates during its post-swing transition (ours; default
    /// `true`): the landed pad is seating on its panel, often from a corner, and its centre
    /// moves while it rolls flat; that motion is no friction slide, and `f_t = mu (f_z + f_m)`
    /// does not describe it (docs/climbing.md section 11: with it accepted, the estimation
    /// modes' AR estimates drifted from 0.30 to 0.15 in the first landing).
    pub seating_gate: bool,
    /// Holds the moving foot's slippage rate at 1 during its post-swing transition (ours;
    /// default `false`, the authors' adaptation from every stance foot's rate): the landed
    /// pad's seating motion is no slip, and weight adaptation from it shrinks the landing
    /// foot's normal weight as it seats (measured on the column, docs/climbing.md section 11,
    /// "The column's goal": the pad left its panel 0.1 s after touchdown).
    pub seating_alpha_gate: bool,
    /// Rejects estimates from a pad whose measured centre of pressure is near its edge (ours;
    /// default `Some(TipGate::default())`): see [`TipGate`].
    pub tip_gate: Option<TipGate>,
    /// Keep following the current CoM trajectory when a re-plan comes back infeasible (ours;
    /// default `true`): the planner documents such a plan as "not safe" (it is the last QP
    /// iterate; measured in the loop: 210 N outside the pyramids, the poor foot lost 70 ms
    /// later). `false` switches to it, as the authors.
    pub keep_feasible_plan: bool,
    /// What the loop does when the first plan of a step is infeasible ([`InfeasibleStep`]):
    /// execute it as the authors (default) or shorten the step until the plan is feasible.
    pub infeasible_step: InfeasibleStep,
    /// How a step's CoM goal and posture goal are chosen ([`GoalRule`]): the goal IK
    /// (default) or the feet-centroid rule.
    pub goal_rule: GoalRule,
}

/// How [`ClimbController`] chooses a step's CoM goal `p_b` (the planner's) and its posture goal
/// (the whole-body controller's joint task), for a moved-foot displacement `dp` (m, `W`, in
/// the foot's panel).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GoalRule {
    /// The goal configuration of [`crate::goal`]: inverse kinematics with the moved foot at
    /// its target, as the authors' goal planner (PAPER-NOTES 4.5); its CoM and actuated joints.
    /// When the IK does not converge (a joint clamped at a limit), the step uses the
    /// feet-centroid rule. Default.
    #[default]
    Ik,
    /// The feet-centroid rule (ours): the CoM and the base move by `dp / n_feet`, the mean
    /// displacement of the feet, and the posture goal is the joints at the step's start. No IK.
    /// Measured on the hexagonal column, where the IK's goals put stance gimbals on their
    /// limits and most of them do not converge (docs/climbing.md section 11, "The column's
    /// goal"): 8 of 8 steps under `none` against 3 with the IK; on the slope the IK is better.
    FeetCentroid,
    /// The body-shift goal (ours): the base translates by `dp / n_feet` with its orientation
    /// kept, and the legs reach their feet from there (the goal IK with the base fixed,
    /// `wbc_qp::BaseMotion::Fixed`); the CoM and actuated joints of that configuration are the
    /// goals.
    /// The feet-centroid rule's body motion with a CoM goal that matches it: on the column a
    /// base translation moves the CoM by only about 0.28 of it (the legs' mass stays near the
    /// pads), so the feet-centroid rule's `dp / n_feet` CoM goal asks the body for 3.6 times
    /// its share. With [`wbc_qp::SwingLegCom::Carried`] the CoM goal is
    /// [`wbc_qp::goal::carried_com`] of that configuration. A solve that fails numerically
    /// falls back to the feet-centroid rule; one that ends with a joint clamped at its limit
    /// (its feet up to millimetres off) is used as it is.
    BodyShift,
    /// The body-shift goal with the base free to turn (ours; [`wbc_qp::BaseMotion::Turn`]):
    /// the base origin moves by `dp / n_feet`, its orientation is what the legs need to reach
    /// their feet with every joint [`GoalSettings::limit_margin`] inside its limits (pulled
    /// towards the measured orientation by the orientation weight), and that orientation is
    /// the whole-body controller's base orientation reference, blended in from the last
    /// step's by a smooth step over the full support and held from there. On the column the
    /// fixed-base goals put the stance pads' tilt gimbals on their limits, the goals of three
    /// of the four steps did not converge, and BR's landed pad stopped on a gimbal limit 3.9
    /// deg short of flat (docs/wbc.md section 6). Carried and used as [`GoalRule::BodyShift`].
    TurnedBodyShift,
}

/// What [`ClimbController`] does when the planner reports the first plan of a step
/// infeasible (`PlanStatus::Infeasible`: some pyramid is left by the reported violation; the
/// plan is the planner's last iterate, bounded only by `PlannerSettings::alpha_max`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum InfeasibleStep {
    /// Execute the plan, as the authors do (PAPER-NOTES 2.7). Default.
    #[default]
    Execute,
    /// Re-plan the step with its step vector times `factor`, up to `tries` times (the goal IK
    /// and the swing target follow the shorter step), and execute the first feasible plan, or
    /// the shortest one when none is (ours). The next step takes the script's full step
    /// again. Checked: `factor` in `(0, 1)`, `tries >= 1`.
    Shorten {
        /// Scale of the step vector per try, in `(0, 1)`.
        factor: f64,
        /// Largest number of shorter tries after the full step.
        tries: usize,
    },
}

/// The estimator models a translational friction slide, `f_t = mu (f_z + f_m)` at the pad
/// centre (eqs. 16-21). A pad that tips onto its rim and spins about its normal also "slips"
/// at its centre, at up to `|omega_z| r`, while its friction is not exhausted; an estimate
/// from such a slide is wrong (measured in the loop: every accepted estimate of the shipped
/// `slope-unknown` run came from a slide with `|omega_z| r` at or above the slip speed,
/// giving AR `mu` 0.10 with `f_m` 0 N and BR `f_m` 117 N; `docs/climbing.md` section 11).
///
/// Each tick the controller low-passes the measured spin speed `|omega_C,z| r` and the
/// translational pad speed `|v_C,xy|` (`PadMeasurement`, m/s) with the factor
/// [`SpinGate::smoothing`] per tick (0.05: a 20 ms time constant at 1 kHz, about the
/// estimator's window). An estimate accepted by the estimator's gate is rejected, and the
/// estimator's prior restored, when `spin > max_ratio * translation` at that tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpinGate {
    /// Pad radius `r`, m: the lever of the spin's speed at the rim. Default 0.025 (the
    /// simulator's pad). `> 0`.
    pub pad_radius: f64,
    /// Largest accepted ratio of the spin speed to the translational speed. Default 0.5.
    /// `> 0`.
    pub max_ratio: f64,
    /// Low-pass factor per tick in `(0, 1]` (1: no smoothing). Default 0.05.
    pub smoothing: f64,
}

impl Default for SpinGate {
    fn default() -> Self {
        Self {
            pad_radius: 0.025,
            max_ratio: 0.5,
            smoothing: 0.05,
        }
    }
}

impl SpinGate {
    /// Whether a slide with these (smoothed) speeds, m/s, is mostly spin.
    #[must_use]
    pub fn spin_dominated(&self, spin: f64, translation: f64) -> bool {
        spin > self.max_ratio * translation
    }
}

/// The tip gate: a pad whose centre of pressure, measured by its F/T sensor, lies beyond
/// `max_fraction` of the pad's half-size along either axis is on its edge (tipping, or seating
/// from a corner after a landing); its centre moves while it rolls, which is no friction slide,
/// so an estimate from it is rejected. The CoP is `(-tau_y, tau_x) / N` in the foot frame with
/// `N = f_z + f_m` (the F/T normal reaction plus the believed magnet pull when on, N), and a pad
/// with `N <= 0` counts as on its edge.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TipGate {
    /// The pad's half-sizes `[x, y]` in the foot frame, m (`> 0`). Default the authors'
    /// `[0.02, 0.02]` (the whole-body controller's CoP rectangle).
    pub half_size: [f64; 2],
    /// Fraction of the half-size beyond which the pad counts as on its edge, in `(0, 1]`.
    /// Default 0.75.
    pub max_fraction: f64,
}

impl Default for TipGate {
    fn default() -> Self {
        Self {
            half_size: [0.02, 0.02],
            max_fraction: 0.75,
        }
    }
}

impl TipGate {
    /// Whether a pad with F/T torque `tau_x`, `tau_y` (N m, foot frame) and normal load `n`
    /// (N) is on its edge.
    #[must_use]
    pub fn on_edge(&self, tau_x: f64, tau_y: f64, n: f64) -> bool {
        if n.is_nan() || n <= 0.0 {
            return true;
        }
        let (cx, cy) = (-tau_y / n, tau_x / n);
        cx.abs() > self.max_fraction * self.half_size[0]
            || cy.abs() > self.max_fraction * self.half_size[1]
    }
}

impl Default for ClimbSettings {
    fn default() -> Self {
        Self {
            mode: ControllerMode::Both,
            script: MotionScript::slope(),
            steps: 8,
            assumed: ContactParameters { mu: 0.5, f_m: 50.0 },
            assumed_feet: BTreeMap::new(),
            estimator: EstimatorSettings::default(),
            planner: PlannerSettings::default(),
            steady_slide: SteadySlide::MuOnly,
            initial_hold: 0.5,
            goal: GoalSettings::default(),
            body: BodySettings::default(),
            kp: 20.0,
            kd: 3.0,
            torque_limit: 5.0,
            touchdown_depth: 0.01,
            landing: Some(Landing::default()),
            magnet_release: MagnetRelease::default(),
            early_touchdown: Some(EarlyTouchdown::default()),
            seating: None,
            roll_yield: None,
            spin_gate: Some(SpinGate::default()),
            seating_gate: true,
            seating_alpha_gate: false,
            tip_gate: Some(TipGate::default()),
            keep_feasible_plan: true,
            infeasible_step: InfeasibleStep::Execute,
            goal_rule: GoalRule::Ik,
        }
    }
}

/// The phase timer of a step of `moving` with the settings' durations, early touchdown,
/// magnet release, seating wait and roll hold.
fn step_timer(s: &ClimbSettings, moving: usize) -> Result<StepTimer, ControlError> {
    let timer = StepTimer::new(
        WbcDurations::from_array(s.script.durations),
        moving,
        s.early_touchdown,
    )?
    .with_magnet_release(s.magnet_release);
    let timer = match s.seating {
        Some(seating) => timer.with_seating(seating)?,
        None => timer,
    };
    Ok(match s.roll_yield {
        Some(roll) => timer.with_roll_yield(roll)?,
        None => timer,
    })
}

/// What the controller commands each tick.
#[derive(Debug, Clone, PartialEq)]
pub struct Commands {
    /// Torques of the actuated joints in the spec's actuated order, N m (clamped to the
    /// torque limit).
    pub tau: DVector<f64>,
    /// Magnet switch per foot (spec order).
    pub magnet_on: Vec<bool>,
}

impl Commands {
    /// Zero torques and magnets on, sized for `spec`.
    #[must_use]
    pub fn new(spec: &RobotSpec) -> Self {
        Self {
            tau: DVector::zeros(spec.actuated.len()),
            magnet_on: vec![true; spec.feet.len()],
        }
    }
}

/// Where the run is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Before the first step (the first-tick rule's hold).
    Settling,
    /// Climbing: a step is under way.
    Stepping,
    /// Every scripted step is done; holding.
    Done,
}

/// A re-plan made this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Replan {
    /// Eq. 15 with the pre-swing piece from the current reference.
    PreSwing(PlanStatus),
    /// Eqs. 22-24.
    Swing(PlanStatus),
    /// The re-plan failed with an error; the nominal plan with the new parameters was restored.
    Failed,
}

/// One foot's part of the tick report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootReport {
    /// The estimator's measurement (pad velocity and force in `C`).
    pub measurement: PadMeasurement,
    /// The contact mode given to the estimator.
    pub mode: ContactMode,
    /// Filtered pad speed, m/s.
    pub speed: f64,
    /// Slippage rate `alpha_s` (section 5.1).
    pub alpha_s: f64,
    /// Whether the estimator's slip detector reports a slip.
    pub slipping: bool,
    /// The Kalman-like estimate `(mu, f_m)` this tick.
    pub kalman: ContactParameters,
    /// Whether the Kalman-like estimate was updated this tick.
    pub kalman_updated: bool,
    /// Whether the Kalman-like estimate has ever been updated.
    pub ever_estimated: bool,
    /// The least-squares fit of the window (eq. 19), when it ran and the window was regular.
    pub least_squares: Option<ContactParameters>,
    /// The steady-slide `mu` estimate with the believed `f_m`, when it ran.
    pub mu_only: Option<f64>,
    /// The parameters the controller believes (and gives the planner and the body).
    pub believed: ContactParameters,
    /// Whether an estimate was accepted this tick.
    pub accepted: bool,
    /// Whether an estimate was rejected this tick by [`ClimbSettings::spin_gate`].
    pub spin_rejected: bool,
    /// Whether an estimate was rejected this tick by [`ClimbSettings::seating_gate`].
    pub seating_rejected: bool,
    /// Whether an estimate was rejected this tick by [`ClimbSettings::tip_gate`].
    pub tip_rejected: bool,
    /// The body backend's adapted weights for this foot, if it has any.
    pub weights: Option<FootWeights>,
    /// The whole-body QP's reaction wrench for this foot, `F_r = F_c + F_m` (foot frame,
    /// `[force N; torque N m]`), when it has one (see [`BodyOutput::reactions`]).
    pub planned_reaction: Option<[f64; 6]>,
    /// Whether the foot is in the contact set.
    pub stance: bool,
    /// The commanded magnet state.
    pub magnet_on: bool,
}

/// What the controller did in the last tick (filled in place).
#[derive(Debug, Clone, PartialEq)]
pub struct TickReport {
    /// Time of the readings, s.
    pub time: f64,
    /// Stage of the run.
    pub stage: Stage,
    /// Index of the current (or last) step, from 0.
    pub step: Option<usize>,
    /// Phase of the current step.
    pub phase: Option<StepPhase>,
    /// The moving foot of the current step (spec index).
    pub moving_foot: Option<usize>,
    /// Whether this tick planned a new step.
    pub planned: bool,
    /// Status of the current plan (`None` before the first plan or when the planner failed).
    pub plan_status: Option<PlanStatus>,
    /// The current plan's smallest friction-pyramid margin over the stance feet in its
    /// pre-swing phase (`ClimbPlan::min_margin(Phase::PreSwing)`), N: negative when a planned
    /// force leaves its pyramid by that much (section 5 of docs/climbing.md, "Pre-swing
    /// failures"). `None` before the first plan, when the planner failed, or with
    /// `PreSwingCheck::Skip`. With `PreSwingCheck::Enforce` a negative margin makes the plan
    /// infeasible, so [`InfeasibleStep::Shorten`] shortens the step.
    pub pre_swing_margin: Option<f64>,
    /// Scale of the current step's step vector: 1 for the script's step, less after
    /// [`InfeasibleStep::Shorten`] shortened it.
    pub step_scale: f64,
    /// A re-plan made this tick.
    pub replan: Option<Replan>,
    /// Re-plans since the start.
    pub replans: usize,
    /// The current step's goal IK outcome (`None` outside a step and under
    /// [`GoalRule::FeetCentroid`]).
    pub goal: Option<GoalStatus>,
    /// Whether the current step's CoM and posture goals come from that goal configuration
    /// (`false` outside a step and when the rule fell back to the feet-centroid goals: see
    /// [`GoalRule`] for which outcomes each rule uses).
    pub goal_used: bool,
    /// CoM reference position, velocity, acceleration (`W`).
    pub com_reference: [Vector3<f64>; 3],
    /// Measured CoM (from the model and the readings), m, `W`.
    pub com: Vector3<f64>,
    /// Measured CoM velocity, m/s, `W`.
    pub com_velocity: Vector3<f64>,
    /// The current step's CoM goal `p_b`, m, `W`.
    pub com_goal: Vector3<f64>,
    /// The current step's goal base position (from the goal configuration), m, `W`.
    pub base_goal: Vector3<f64>,
    /// The base orientation reference sent to the body this tick, `R_WB`: the run's start
    /// orientation, or under [`GoalRule::TurnedBodyShift`] the blend towards the step's goal.
    pub base_orientation_reference: UnitQuaternion<f64>,
    /// The swing foot's reference (swing phase only).
    pub swing: Option<SwingReference>,
    /// The step that ended this tick (its post-swing transition is over).
    pub completed_step: Option<usize>,
    /// Whether the current step's swing was ended by early touchdown.
    pub touched_down_early: bool,
    /// Whether the step waits this tick for its landed pad to seat
    /// ([`ClimbSettings::seating`]).
    pub seating: bool,
    /// Whether the step holds its post-swing start this tick while the landed pad rolls
    /// ([`ClimbSettings::roll_yield`]).
    pub rolling: bool,
    /// On the tick a step completes ([`TickReport::completed_step`]): how long it waited for
    /// its landed pad to seat, s, and whether the wait timed out with the pad still tilted.
    pub seating_wait: f64,
    /// See [`TickReport::seating_wait`].
    pub ended_unseated: bool,
    /// Per foot (spec order).
    pub feet: Vec<FootReport>,
    /// Number of actuated joints whose torque was clamped.
    pub torque_clamped: usize,
    /// The whole-body controller's outcome this tick (`None` with the PD hold):
    /// [`TickStatus::ContactsNotHeld`] when its solution lets a stance pad accelerate (the
    /// torques are applied, best effort), [`TickStatus::Fallback`] for the safe command.
    pub body_status: Option<TickStatus>,
    /// Whether the body backend fell back to a safe command.
    pub fallback: bool,
}

/// State of the current step.
#[derive(Debug, Clone)]
struct StepState {
    index: usize,
    moving: usize,
    timer: StepTimer,
    plan_valid: bool,
    goal: Option<GoalStatus>,
    goal_used: bool,
    com_goal: Vector3<f64>,
    base_goal: Vector3<f64>,
    /// The swing pad's target (aimed `touchdown_depth` into the panel), `X_WF`.
    swing_target: Se3,
    /// The swing trajectory, built on the first tick of the swing from the measured pad pose.
    swing: Option<SwingTrajectory>,
    /// Actuated joints held during full support and pre-swing.
    q_hold: DVector<f64>,
    /// Actuated joints with the moving leg at the lifted mid point.
    q_mid: DVector<f64>,
    /// Actuated joints with the moving leg at the target.
    q_land: DVector<f64>,
    /// Actuated joints of the goal configuration.
    q_goal: DVector<f64>,
    /// The base orientation reference at the step's start and at its goal
    /// ([`GoalRule::TurnedBodyShift`]; the same otherwise), `R_WB`.
    base_from: UnitQuaternion<f64>,
    base_to: UnitQuaternion<f64>,
    /// The CoM trajectory the body follows (the step's plan, or its last feasible re-plan).
    track: CoMTrajectory,
}

/// The climbing controller (see the [module docs](self)).
#[derive(Debug, Clone)]
pub struct ClimbController {
    model: Model,
    spec: RobotSpec,
    settings: ClimbSettings,
    sequence: Vec<usize>,
    act_q: Vec<usize>,
    act_v: Vec<usize>,
    /// `leg[a]`: the foot whose leg actuated joint `a` moves.
    leg: Vec<Option<usize>>,
    frames: Vec<usize>,
    data: Data,
    data_goal: Data,
    /// Start configuration of the body-shift goal's IK ([`GoalRule::BodyShift`]).
    q_shift: DVector<f64>,
    sensing: PadSensing,
    estimator: ContactEstimator,
    /// Estimator foot index of each spec foot.
    est_ids: Vec<usize>,
    planner: Planner,
    problem: StepProblem,
    ik: GoalIk,
    targets: Vec<Se3>,
    poses: Vec<Se3>,
    body_backend: BodyBackend,
    q_act: Vec<f64>,
    v_act: Vec<f64>,
    // run state
    started: bool,
    t0: f64,
    t_prev: f64,
    stage: Stage,
    steps_done: usize,
    q_start: DVector<f64>,
    R_WB0: Matrix3<f64>,
    /// The base orientation reference (`R_WB`): the run's start orientation, except under
    /// [`GoalRule::TurnedBodyShift`], whose steps turn it.
    base_ref: UnitQuaternion<f64>,
    com_hold: Vector3<f64>,
    R_WC: Vec<Matrix3<f64>>,
    believed: Vec<ContactParameters>,
    mu_only: Vec<MuOnlyState>,
    /// Per foot, the smoothed `(|omega_z| r, |v_xy|)`, m/s (see [`SpinGate`]).
    slide_speeds: Vec<(f64, f64)>,
    step: StepState,
    request: BodyRequest,
    body: BodyOutput,
    report: TickReport,
}

impl ClimbController {
    /// A controller for `model` and `spec` (feet, actuated joints) with validated settings.
    ///
    /// # Errors
    /// [`ControlError::InvalidSetting`] naming the setting, [`ControlError::UnknownFoot`] for
    /// a script or assumed-parameter foot the robot lacks, estimator and planner setting
    /// errors.
    #[allow(non_snake_case)]
    pub fn new(
        model: Model,
        spec: RobotSpec,
        settings: ClimbSettings,
    ) -> Result<Self, ControlError> {
        let sequence = settings.script.validate(&spec)?;
        if spec.feet.len() < 3 {
            return Err(ControlError::invalid(
                "spec.feet",
                spec.feet.len() as f64,
                "climbing needs at least three feet",
            ));
        }
        for (name, v, lo) in [
            ("settings.initial_hold", settings.initial_hold, 0.0),
            ("settings.kp", settings.kp, 0.0),
            ("settings.kd", settings.kd, 0.0),
            ("settings.touchdown_depth", settings.touchdown_depth, 0.0),
        ] {
            if !(v.is_finite() && v >= lo) {
                return Err(ControlError::invalid(name, v, "must be finite and >= 0"));
            }
        }
        if let Some(l) = settings.landing {
            l.validate_for(settings.script.durations[2])?;
        }
        if let Some(g) = settings.tip_gate {
            ControlError::check_positive(&[
                ("settings.tip_gate.half_size[0]", g.half_size[0]),
                ("settings.tip_gate.half_size[1]", g.half_size[1]),
            ])?;
            ControlError::check_fraction("settings.tip_gate.max_fraction", g.max_fraction)?;
        }
        if let Some(g) = settings.spin_gate {
            ControlError::check_positive(&[
                ("settings.spin_gate.pad_radius", g.pad_radius),
                ("settings.spin_gate.max_ratio", g.max_ratio),
            ])?;
            ControlError::check_fraction("settings.spin_gate.smoothing", g.smoothing)?;
        }
        ControlError::check_positive(&[("settings.torque_limit", settings.torque_limit)])?;
        if let InfeasibleStep::Shorten { factor, tries } = settings.infeasible_step {
            if !(factor > 0.0 && factor < 1.0) {
                return Err(ControlError::invalid(
                    "settings.infeasible_step.factor",
                    factor,
                    "must lie in (0, 1)",
                ));
            }
            if tries == 0 {
                return Err(ControlError::invalid(
                    "settings.infeasible_step.tries",
                    0.0,
                    "must be >= 1",
                ));
            }
        }
        // The phase timer checks the durations, the early-touchdown and the seating values.
        let timer = step_timer(&settings, 0)?;
        let check = |name: String, p: ContactParameters| -> Result<(), ControlError> {
            if !(p.mu.is_finite() && p.mu > 0.0) {
                return Err(ControlError::invalid(
                    format!("{name}.mu"),
                    p.mu,
                    "must be finite and > 0",
                ));
            }
            if !(p.f_m.is_finite() && p.f_m >= 0.0) {
                return Err(ControlError::invalid(
                    format!("{name}.f_m"),
                    p.f_m,
                    "must be finite and >= 0 N",
                ));
            }
            Ok(())
        };
        check("settings.assumed".into(), settings.assumed)?;
        for (name, p) in &settings.assumed_feet {
            if spec.foot(name).is_err() {
                return Err(ControlError::UnknownFoot {
                    name: name.clone(),
                    context: "settings.assumed_feet".into(),
                    known: known_feet(&spec),
                });
            }
            check(format!("settings.assumed_feet.{name}"), *p)?;
        }
        let believed: Vec<ContactParameters> = spec
            .feet
            .iter()
            .map(|f| {
                settings
                    .assumed_feet
                    .get(&f.name)
                    .copied()
                    .unwrap_or(settings.assumed)
            })
            .collect();
        let mut est_settings = settings.estimator;
        est_settings.prior = settings.assumed;
        let names: Vec<&str> = spec.feet.iter().map(|f| f.name.as_str()).collect();
        let mut estimator = ContactEstimator::try_new(est_settings, &names)?;
        let est_ids = names
            .iter()
            .map(|n| estimator.foot_id(n))
            .collect::<Result<Vec<_>, _>>()?;
        for (id, p) in est_ids.iter().zip(&believed) {
            estimator.set_assumed(*id, *p)?;
        }
        let planner = Planner::with_capacity(settings.planner, spec.feet.len())?;
        let ik = GoalIk::new(&model, settings.goal)?;
        let act_q = spec
            .actuated
            .iter()
            .map(|&j| model.joints[j].idx_q)
            .collect();
        let act_v = spec.actuated_v_indices(&model);
        let frames: Vec<usize> = spec.feet.iter().map(|f| f.frame).collect();
        let leg = spec
            .actuated
            .iter()
            .map(|&a| {
                frames.iter().position(|&fr| {
                    let mut j = model.frames[fr].parent;
                    while j != 0 {
                        if j == a {
                            return true;
                        }
                        j = model.parents[j];
                    }
                    false
                })
            })
            .collect();
        let feet = spec
            .feet
            .iter()
            .zip(&believed)
            .map(|(f, p)| FootContact {
                name: f.name.clone(),
                p_WC: Vector3::zeros(),
                R_WC: Matrix3::identity(),
                mu: p.mu,
                f_m: p.f_m,
            })
            .collect();
        let d = settings.script.planner_durations();
        let problem = StepProblem {
            gravity: model.gravity,
            ..StepProblem::new(
                model.total_mass(),
                feet,
                0,
                Vector3::zeros(),
                Vector3::zeros(),
                Vector3::zeros(),
                PhaseDurations::new(d.t1, d.t2, d.t3),
            )
        };
        let nf = spec.feet.len();
        let na = spec.actuated.len();
        let body_backend = BodyBackend::new(&model, &spec, &settings.body, settings.mode)?;
        let foot_report = FootReport {
            measurement: PadMeasurement {
                v_C: Vector3::zeros(),
                omega_C: Vector3::zeros(),
                f_C: Vector3::zeros(),
            },
            mode: ContactMode::STANCE,
            speed: 0.0,
            alpha_s: 0.0,
            slipping: false,
            kalman: settings.assumed,
            kalman_updated: false,
            ever_estimated: false,
            least_squares: None,
            mu_only: None,
            believed: settings.assumed,
            accepted: false,
            spin_rejected: false,
            seating_rejected: false,
            tip_rejected: false,
            weights: None,
            planned_reaction: None,
            stance: true,
            magnet_on: true,
        };
        let mut report = TickReport {
            time: 0.0,
            stage: Stage::Settling,
            step: None,
            phase: None,
            moving_foot: None,
            planned: false,
            plan_status: None,
            pre_swing_margin: None,
            step_scale: 1.0,
            replan: None,
            replans: 0,
            goal: None,
            goal_used: false,
            com_reference: [Vector3::zeros(); 3],
            com: Vector3::zeros(),
            com_velocity: Vector3::zeros(),
            com_goal: Vector3::zeros(),
            base_goal: Vector3::zeros(),
            base_orientation_reference: UnitQuaternion::identity(),
            swing: None,
            completed_step: None,
            touched_down_early: false,
            seating: false,
            rolling: false,
            seating_wait: 0.0,
            ended_unseated: false,
            feet: vec![foot_report; nf],
            torque_clamped: 0,
            body_status: None,
            fallback: false,
        };
        for (r, p) in report.feet.iter_mut().zip(&believed) {
            r.believed = *p;
            r.kalman = *p;
        }
        Ok(Self {
            data: Data::new(&model),
            data_goal: Data::new(&model),
            q_shift: DVector::zeros(model.nq),
            sensing: PadSensing::new(&model),
            request: BodyRequest::new(&spec),
            body: BodyOutput::new(&spec),
            q_start: DVector::zeros(model.nq),
            step: StepState {
                index: 0,
                moving: 0,
                timer,
                plan_valid: false,
                goal: None,
                goal_used: false,
                com_goal: Vector3::zeros(),
                base_goal: Vector3::zeros(),
                swing_target: Se3::identity(),
                swing: None,
                q_hold: DVector::zeros(na),
                q_mid: DVector::zeros(na),
                q_land: DVector::zeros(na),
                q_goal: DVector::zeros(na),
                base_from: UnitQuaternion::identity(),
                base_to: UnitQuaternion::identity(),
                track: CoMTrajectory::default(),
            },
            targets: vec![Se3::identity(); nf],
            poses: vec![Se3::identity(); nf],
            R_WC: vec![Matrix3::identity(); nf],
            mu_only: vec![MuOnlyState::default(); nf],
            slide_speeds: vec![(0.0, 0.0); nf],
            believed,
            model,
            spec,
            settings,
            sequence,
            act_q,
            act_v,
            leg,
            frames,
            estimator,
            est_ids,
            planner,
            problem,
            ik,
            body_backend,
            q_act: vec![0.0; na],
            v_act: vec![0.0; na],
            started: false,
            t0: 0.0,
            t_prev: 0.0,
            stage: Stage::Settling,
            steps_done: 0,
            R_WB0: Matrix3::identity(),
            base_ref: UnitQuaternion::identity(),
            com_hold: Vector3::zeros(),
            report,
        })
    }

    /// The robot model.
    #[must_use]
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The robot spec.
    #[must_use]
    pub fn spec(&self) -> &RobotSpec {
        &self.spec
    }

    /// The settings.
    #[must_use]
    pub fn settings(&self) -> &ClimbSettings {
        &self.settings
    }

    /// The report of the last tick.
    #[must_use]
    pub fn report(&self) -> &TickReport {
        &self.report
    }

    /// The planner (its last plan: [`Planner::climb_plan`]).
    #[must_use]
    pub fn planner(&self) -> &Planner {
        &self.planner
    }

    /// The contact estimator.
    #[must_use]
    pub fn estimator(&self) -> &ContactEstimator {
        &self.estimator
    }

    /// The body request of the last tick (what the whole-body controller was given).
    #[must_use]
    pub fn body_request(&self) -> &BodyRequest {
        &self.request
    }

    /// The body backend (the whole-body controller: [`BodyBackend::wbc`]).
    #[must_use]
    pub fn body_backend(&self) -> &BodyBackend {
        &self.body_backend
    }

    /// Start time of step `index` relative to the first tick when every phase runs its
    /// scripted duration, s (an upper bound with early touchdown).
    #[must_use]
    pub fn step_start_time(&self, index: usize) -> f64 {
        self.settings.initial_hold + index as f64 * self.settings.script.step_duration()
    }

    /// Total scripted duration from the first tick to the end of the last step, s: an upper
    /// bound, with every seating wait ([`ClimbSettings::seating`]) and every roll hold
    /// ([`ClimbSettings::roll_yield`]) at its timeout and no early touchdown
    /// ([`TickReport::stage`] says when the steps are done).
    #[must_use]
    pub fn scripted_duration(&self) -> f64 {
        let s = &self.settings;
        let waits =
            s.seating.map_or(0.0, |w| w.timeout) + s.roll_yield.map_or(0.0, |r| r.until.timeout);
        self.step_start_time(s.steps) + s.steps as f64 * waits
    }

    /// One control tick: reads `readings`, writes `commands` and returns the report.
    /// Allocation-free.
    ///
    /// # Errors
    /// Bad readings ([`ControlError::DimensionMismatch`], [`ControlError::NonFinite`]), a model
    /// failure or an estimator input error. The commands are then unchanged.
    #[allow(non_snake_case)]
    pub fn tick(
        &mut self,
        readings: &SensorReadings,
        commands: &mut Commands,
    ) -> Result<&TickReport, ControlError> {
        let nf = self.spec.feet.len();
        readings.validate(&self.model, nf)?;
        if commands.tau.len() != self.act_q.len() || commands.magnet_on.len() != nf {
            return Err(ControlError::DimensionMismatch {
                what: "commands",
                expected: self.act_q.len(),
                got: commands.tau.len(),
            });
        }
        let q = &readings.q;
        let v = &readings.v;
        forward_kinematics_velocity(&self.model, &mut self.data, q, v)?;
        center_of_mass_velocity_at_kinematics(&self.model, &mut self.data)?;
        let com = self.data.com;
        let vcom = self.data.vcom;
        let R_WB = base_rotation(q);

        // 2. First-tick rule.
        if !self.started {
            self.started = true;
            self.t0 = readings.time;
            self.q_start.copy_from(q);
            self.R_WB0 = R_WB;
            self.base_ref =
                UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(R_WB));
            self.com_hold = com;
            self.t_prev = readings.time;
            for k in 0..nf {
                self.R_WC[k] = self.data.oMf[self.frames[k]].rotation;
            }
            let st = &mut self.step;
            for (a, &iq) in self.act_q.iter().enumerate() {
                st.q_hold[a] = q[iq];
                st.q_land[a] = q[iq];
                st.q_goal[a] = q[iq];
            }
            st.com_goal = com;
            st.base_goal = Vector3::new(q[0], q[1], q[2]);
        }

        // Schedule: the step's phase timer advances by the time since the last readings.
        let dt = readings.time - self.t_prev;
        if dt.is_nan() || dt < 0.0 {
            return Err(ControlError::invalid(
                "readings.time",
                readings.time,
                "time went backwards",
            ));
        }
        self.t_prev = readings.time;
        let t = readings.time - self.t0;
        self.report.planned = false;
        self.report.replan = None;
        self.report.completed_step = None;
        self.report.seating_wait = 0.0;
        self.report.ended_unseated = false;
        let mut start = None;
        match self.stage {
            // Half a microsecond of slack: sampled times are multiples of the period.
            Stage::Settling if t + 5e-7 >= self.settings.initial_hold => start = Some(0),
            Stage::Stepping => {
                let moving = self.step.moving;
                let f_z = readings.feet[moving].wrench_F.linear.z;
                // The landed pad's tilt from its target orientation and the rate at which its
                // normal turns (its angular velocity in its own frame, orthogonal to `z`):
                // the seating wait reads them in the post-swing transition only.
                let (tilt, rate) = if self.step.timer.phase() == wbc_qp::StepPhase::PostSwing {
                    let n_pad = self.data.oMf[self.frames[moving]].rotation.column(2);
                    let n_target = self.step.swing_target.rotation.column(2);
                    let w = frame_velocity(
                        &self.model,
                        &self.data,
                        self.frames[moving],
                        ReferenceFrame::Local,
                    )
                    .angular;
                    (n_pad.angle(&n_target), w.x.hypot(w.y))
                } else {
                    (0.0, 0.0)
                };
                let event = self.step.timer.advance_with_tilt(dt, f_z, tilt, rate)?;
                if event == PhaseEvent::StepDone {
                    self.report.completed_step = Some(self.step.index);
                    self.report.seating_wait = self.step.timer.seating_wait();
                    self.report.ended_unseated = self.step.timer.ended_unseated();
                    self.steps_done += 1;
                    start = Some(self.steps_done);
                }
            }
            _ => {}
        }
        if let Some(i) = start {
            if i < self.settings.steps {
                // 4a. A new step: goal configuration and plan (before the estimator, so that
                // this tick's contact frames are the step's).
                self.stage = Stage::Stepping;
                self.start_step(i, q, com, R_WB)?;
                self.report.planned = true;
            } else {
                self.stage = Stage::Done;
            }
        }
        let stage = self.stage;
        let stepping = stage == Stage::Stepping;
        let index = stepping.then_some(self.step.index);
        let moving = stepping.then_some(self.step.moving);
        let phase = stepping.then(|| StepPhase::from(self.step.timer.phase()));
        let t_phase = self.step.timer.time_in_phase();
        let t_step = self.step.timer.time_in_step();
        // The swing trajectory starts from the measured pad pose on the swing's first tick.
        if phase == Some(StepPhase::Swing) && self.step.swing.is_none() {
            let st = &mut self.step;
            let X_WF = self.data.oMf[self.frames[st.moving]];
            let (h, ts) = (
                self.settings.script.swing_height,
                self.settings.script.durations[2],
            );
            st.swing = Some(match self.settings.landing {
                Some(l) => {
                    SwingTrajectory::with_landing(st.moving, X_WF, st.swing_target, h, ts, l)?
                }
                None => SwingTrajectory::new(st.moving, X_WF, st.swing_target, h, ts)?,
            });
        }

        // 3. Estimator on every foot. It runs from the first tick (its filters converge during
        // the hold), but its estimates count from the first step: in the hold the pads seat
        // (the scene's start is not an equilibrium), and that motion is no friction slide.
        let mut replan_request = false;
        let estimates = self.settings.mode.estimates() && stage != Stage::Settling;
        let acc = self.settings.estimator.acceptance;
        for k in 0..nf {
            let is_moving = moving == Some(k);
            let swinging = is_moving && phase == Some(StepPhase::Swing);
            let mode = if swinging {
                ContactMode::Swing
            } else {
                ContactMode::Stance {
                    magnet_on: readings.feet[k].magnet_on,
                }
            };
            // The contact frame is the foot frame now: the passive gimbal keeps the pad flat
            // on its surface (docs/climbing.md, "From sensors to the estimator").
            let R_WF = self.data.oMf[self.frames[k]].rotation;
            let m = self.sensing.measure(
                &self.model,
                &self.data,
                self.frames[k],
                v,
                &R_WF,
                &readings.feet[k].wrench_F,
            )?;
            let out = self
                .estimator
                .update(self.est_ids[k], &m.to_estimator_input(mode))?;
            let r = &mut self.report.feet[k];
            r.measurement = m;
            r.mode = mode;
            r.speed = out.slip.speed;
            r.alpha_s = out.slip.alpha_s;
            r.slipping = out.slip.slipping;
            r.kalman = out.estimate;
            r.kalman_updated = matches!(
                out.estimation,
                EstimationStatus::Kalman(KalmanStatus::Updated { .. })
            );
            r.ever_estimated |= r.kalman_updated;
            r.least_squares = match out.least_squares {
                Some(Ok(ls)) => Some(ls.parameters),
                _ => None,
            };
            r.accepted = false;
            r.spin_rejected = false;
            r.seating_rejected = false;
            r.tip_rejected = false;
            r.mu_only = None;
            if out.slip.event != SlipEvent::None || !out.slip.slipping {
                self.mu_only[k].reset();
            }
            let mut spin_dominated = false;
            if let Some(g) = self.settings.spin_gate {
                let sp = &mut self.slide_speeds[k];
                let spin = m.omega_C.z.abs() * g.pad_radius;
                let trans = m.v_C.x.hypot(m.v_C.y);
                // The readings are checked finite at the top of the tick.
                sp.0 += g.smoothing * (spin - sp.0);
                sp.1 += g.smoothing * (trans - sp.1);
                spin_dominated = g.spin_dominated(sp.0, sp.1);
            }
            // A spinning pad's slide is no friction slide: its estimate is rejected like one
            // outside the estimating modes (below, the gate's prior is undone).
            r.spin_rejected = estimates
                && spin_dominated
                && matches!(out.decision, Some(Decision::Accepted { .. }));
            let tipping = self.settings.tip_gate.is_some_and(|g| {
                let w = &readings.feet[k].wrench_F;
                let pull = if readings.feet[k].magnet_on {
                    self.believed[k].f_m
                } else {
                    0.0
                };
                g.on_edge(w.angular.x, w.angular.y, w.linear.z + pull)
            });
            r.tip_rejected = estimates
                && tipping
                && !spin_dominated
                && matches!(out.decision, Some(Decision::Accepted { .. }));
            let seating =
                self.settings.seating_gate && is_moving && phase == Some(StepPhase::PostSwing);
            r.seating_rejected = estimates
                && seating
                && !spin_dominated
                && matches!(out.decision, Some(Decision::Accepted { .. }));
            if !estimates || spin_dominated || seating || tipping {
                if let Some(Decision::Accepted { .. }) = out.decision {
                    // The acceptance gate wrote its estimate into the estimator's prior: undo.
                    self.estimator
                        .set_assumed(self.est_ids[k], self.believed[k])?;
                }
                continue;
            }
            if let Some(Decision::Accepted { parameters, replan }) = out.decision {
                self.believed[k] = parameters;
                r.accepted = true;
                replan_request |= replan;
            } else if self.settings.steady_slide == SteadySlide::MuOnly
                && matches!(
                    out.estimation,
                    EstimationStatus::Kalman(KalmanStatus::Unobservable { .. })
                )
            {
                let stats = self.estimator.foot(self.est_ids[k])?.window().stats();
                let b = self.believed[k];
                if let (Some(mu), Some(a)) = (mu_with_believed_adhesion(&stats, b.f_m), acc) {
                    r.mu_only = Some(mu);
                    let run = self.mu_only[k].push(mu, a.consistency_tol_mu);
                    if run >= a.consistency_updates
                        && mu > a.mu_accept_min
                        && mu < a.mu_accept_max
                        && (mu - b.mu).abs() > a.min_change_mu
                    {
                        let p = ContactParameters { mu, f_m: b.f_m };
                        self.believed[k] = p;
                        self.estimator.set_assumed(self.est_ids[k], p)?;
                        r.accepted = true;
                        replan_request |= (mu - b.mu).abs() > a.replan_mu;
                        self.mu_only[k].reset();
                    }
                }
            }
        }
        for k in 0..nf {
            self.report.feet[k].believed = self.believed[k];
            self.problem.feet[k].mu = self.believed[k].mu;
            self.problem.feet[k].f_m = self.believed[k].f_m;
        }

        // 4b. CoM reference and re-planning: eq. 15 in full support (the planner's `T1`),
        // eqs. 22-24 in the pre-swing transition and the swing (`T2`), none in the post-swing
        // transition (Table 2).
        let mut com_ref = CoMReference::hold(self.com_hold);
        let st = &self.step;
        if stepping {
            if st.plan_valid {
                com_ref = com_reference(&st.track, t_step);
                if replan_request {
                    let (p, vv) = (com_ref.position, com_ref.velocity);
                    let t1 = self.problem.durations.t1;
                    let result = match phase {
                        Some(StepPhase::FullSupport) => Some(
                            self.planner
                                .replan_pre_swing(&self.problem, t_step, p, vv)
                                .map(Replan::PreSwing),
                        ),
                        Some(StepPhase::PreSwing | StepPhase::Swing) => Some(
                            self.planner
                                .replan_swing(&self.problem, (t_step - t1).max(0.0), p, vv)
                                .map(Replan::Swing),
                        ),
                        _ => None,
                    };
                    if let Some(result) = result {
                        let r = match result {
                            Ok(r) => r,
                            Err(_) => {
                                // Restore a consistent plan with the new parameters.
                                let _ = self.planner.plan(&self.problem);
                                Replan::Failed
                            }
                        };
                        self.report.replan = Some(r);
                        self.report.replans += 1;
                        // An infeasible re-plan "is not safe" (PlanStatus::Infeasible): with
                        // `keep_feasible_plan` the body stays on the trajectory it follows.
                        let feasible = matches!(
                            r,
                            Replan::PreSwing(PlanStatus::Solved)
                                | Replan::Swing(PlanStatus::Solved)
                        );
                        if feasible || !self.settings.keep_feasible_plan {
                            self.step.track = self.planner.climb_plan().com_trajectory();
                        }
                        com_ref = com_reference(&self.step.track, t_step);
                    }
                }
                self.report.plan_status = Some(self.planner.climb_plan().status());
                self.report.pre_swing_margin =
                    self.planner.climb_plan().min_margin(Phase::PreSwing);
            } else {
                com_ref.position = st.com_goal;
            }
        } else if stage == Stage::Done && self.report.step.is_some() {
            com_ref.position = st.com_goal;
        }

        // 5. Body request.
        let s = &self.settings;
        let req = &mut self.request;
        req.com = com_ref;
        if stepping && s.goal_rule == GoalRule::TurnedBodyShift {
            let st = &self.step;
            self.base_ref = st
                .base_from
                .slerp(&st.base_to, smooth_step(t_step / s.script.durations[0]));
        }
        req.base_orientation = self.base_ref;
        req.swing = None;
        let st = &self.step;
        if stepping {
            st.timer.write_contacts(&mut req.feet)?;
        } else {
            for f in &mut req.feet {
                *f = WbcFootContact::stance(0.0, 0.0);
            }
        }
        for k in 0..nf {
            let f = &mut req.feet[k];
            f.mu = self.believed[k].mu;
            f.f_m = self.believed[k].f_m;
            let a = self.report.feet[k].alpha_s;
            let seating =
                s.seating_alpha_gate && k == st.moving && phase == Some(StepPhase::PostSwing);
            f.alpha_s = if a.is_finite() && !seating {
                a.max(1.0)
            } else {
                1.0
            };
            self.report.feet[k].stance = f.stance;
            self.report.feet[k].magnet_on = f.magnet_on;
        }
        // Posture: cosine from the step's start posture to the goal configuration's over the
        // full support (the authors' joint task), then the goal.
        match (stage, phase) {
            (Stage::Stepping, Some(StepPhase::FullSupport)) => {
                let b = cosine_blend(t_phase / s.script.durations[0]);
                for a in 0..req.posture_goal.len() {
                    req.posture_goal[a] = st.q_hold[a] + (st.q_goal[a] - st.q_hold[a]) * b;
                }
            }
            (Stage::Settling, _) => req.posture_goal.copy_from(&st.q_hold),
            _ => req.posture_goal.copy_from(&st.q_goal),
        }
        // The swing reference and the joint PD hold's trajectory.
        match (stage, phase) {
            (Stage::Stepping, Some(StepPhase::Swing)) => {
                let ts = s.script.durations[2];
                let (tl, from, to) = if t_phase < 0.5 * ts {
                    (t_phase, &st.q_hold, &st.q_mid)
                } else {
                    (t_phase - 0.5 * ts, &st.q_mid, &st.q_land)
                };
                let b = cosine_blend(tl / (0.5 * ts));
                for a in 0..req.joint_hold.len() {
                    req.joint_hold[a] = if self.leg[a] == moving {
                        from[a] + (to[a] - from[a]) * b
                    } else {
                        st.q_hold[a]
                    };
                }
                // With `Landing::rim` the set-down follows the measured pad's lowest rim point.
                let R_WF = self.data.oMf[self.frames[st.moving]].rotation;
                req.swing = st
                    .swing
                    .as_ref()
                    .map(|tr| tr.sample_following_rim(t_phase, &R_WF));
            }
            (Stage::Stepping, Some(StepPhase::PostSwing)) => {
                let b = cosine_blend(t_phase / s.script.durations[3]);
                for a in 0..req.joint_hold.len() {
                    req.joint_hold[a] = st.q_land[a] + (st.q_goal[a] - st.q_land[a]) * b;
                }
            }
            (Stage::Stepping, _) | (Stage::Settling, _) => req.joint_hold.copy_from(&st.q_hold),
            (Stage::Done, _) => req.joint_hold.copy_from(&st.q_goal),
        }
        // The landed pad's roll (`RollYield`): its F/T wrench is a known load and its leg
        // yields along the sensed force.
        req.external_wrench.iter_mut().for_each(|w| *w = None);
        if stepping
            && st.timer.is_rolling()
            && let Some(roll) = st.timer.roll_yield()
        {
            let w = &readings.feet[st.moving].wrench_F;
            let X_WF = &self.data.oMf[self.frames[st.moving]];
            req.swing = Some(roll.reference(st.moving, X_WF, &w.linear));
            req.external_wrench[st.moving] = Some(w.to_vector().into());
        }
        for (a, (&iq, &iv)) in self.act_q.iter().zip(&self.act_v).enumerate() {
            self.q_act[a] = q[iq];
            self.v_act[a] = v[iv];
        }
        let out = self
            .body_backend
            .compute(q, v, &self.request, &mut self.body)?;
        let clamped = out.joint_torque(
            &self.q_act,
            &self.v_act,
            self.settings.kp,
            self.settings.kd,
            self.settings.torque_limit,
            commands.tau.as_mut_slice(),
        );
        for (m, f) in commands.magnet_on.iter_mut().zip(&self.request.feet) {
            *m = f.magnet_on;
        }

        // Report.
        let rep = &mut self.report;
        rep.time = readings.time;
        rep.stage = stage;
        if index.is_some() {
            rep.step = index;
        }
        rep.phase = phase;
        rep.moving_foot = moving;
        rep.com_reference = [com_ref.position, com_ref.velocity, com_ref.acceleration];
        rep.com = com;
        rep.com_velocity = vcom;
        rep.swing = self.request.swing;
        rep.touched_down_early = stepping && self.step.timer.touched_down_early();
        rep.seating = stepping && self.step.timer.is_seating();
        rep.rolling = stepping && self.step.timer.is_rolling();
        rep.torque_clamped = clamped;
        rep.body_status = self.body.status;
        rep.fallback = self.body.fallback;
        rep.goal = rep.step.and(self.step.goal);
        rep.goal_used = rep.step.is_some() && self.step.goal_used;
        rep.com_goal = self.step.com_goal;
        rep.base_goal = self.step.base_goal;
        rep.base_orientation_reference = self.base_ref;
        for k in 0..nf {
            rep.feet[k].weights = self.body.weights[k];
            rep.feet[k].planned_reaction = self.body.reactions[k];
        }
        Ok(&self.report)
    }

    /// Plans step `index` (starting this tick): contact frames from the foot frames, the phase
    /// timer, then the step at the script's length and, with [`InfeasibleStep::Shorten`] and
    /// an infeasible plan, shorter ([`Self::plan_step`]).
    #[allow(non_snake_case)]
    fn start_step(
        &mut self,
        index: usize,
        q: &DVector<f64>,
        com: Vector3<f64>,
        R_WB: Matrix3<f64>,
    ) -> Result<(), ControlError> {
        let nf = self.spec.feet.len();
        let moving = self.sequence[index % self.sequence.len()];
        for k in 0..nf {
            let X = self.data.oMf[self.frames[k]];
            self.poses[k] = X;
            self.R_WC[k] = X.rotation;
        }
        let s = &self.settings;
        let st = &mut self.step;
        st.index = index;
        st.moving = moving;
        st.timer = step_timer(s, moving)?;
        st.base_from = self.base_ref;
        for (a, &iq) in self.act_q.iter().enumerate() {
            st.q_hold[a] = q[iq];
        }
        let (factor, tries) = match s.infeasible_step {
            InfeasibleStep::Execute => (1.0, 0),
            InfeasibleStep::Shorten { factor, tries } => (factor, tries),
        };
        // A step planned from the measured CoM: the swing leg's carried CoM shift of the last
        // step is in that CoM now (wbc_qp::SwingLegCom::Carried).
        self.body_backend.clear_com_offset();
        let mut scale = 1.0;
        for attempt in 0..=tries {
            self.plan_step(scale, q, com, R_WB)?;
            let solved = self.report.plan_status == Some(PlanStatus::Solved);
            if solved || attempt == tries {
                break;
            }
            scale *= factor;
        }
        self.report.step_scale = scale;
        // Restore the controller's kinematics at the measured q (the IK used its own data).
        forward_kinematics(&self.model, &mut self.data, q)?;
        Ok(())
    }

    /// The current step with its step vector times `scale`: goal IK, swing target, the joint
    /// PD hold's leg solutions, step problem and plan (sets `report.plan_status`).
    #[allow(non_snake_case)]
    fn plan_step(
        &mut self,
        scale: f64,
        q: &DVector<f64>,
        com: Vector3<f64>,
        R_WB: Matrix3<f64>,
    ) -> Result<(), ControlError> {
        let nf = self.spec.feet.len();
        let moving = self.step.moving;
        let s = &self.settings;
        let step_W = scale * (R_WB * Vector3::from(s.script.step_base));
        let n = self.R_WC[moving].column(2).into_owned();
        let dp = step_W - n * n.dot(&step_W);
        let p0 = self.poses[moving].translation;
        let p1 = p0 + dp;
        // Goal configuration: every foot where it is, the moving one at its target.
        self.targets.copy_from_slice(&self.poses);
        self.targets[moving].translation = p1;
        let goal = match s.goal_rule {
            GoalRule::Ik => Some(self.ik.solve(
                &self.model,
                &self.frames,
                &self.targets,
                &self.R_WB0,
                q,
                &self.q_start,
                wbc_qp::BaseMotion::Free,
            )?),
            GoalRule::FeetCentroid => None,
            GoalRule::BodyShift | GoalRule::TurnedBodyShift => {
                self.q_shift.copy_from(q);
                for i in 0..3 {
                    self.q_shift[i] += dp[i] / nf as f64;
                }
                Some(self.ik.solve(
                    &self.model,
                    &self.frames,
                    &self.targets,
                    &R_WB,
                    &self.q_shift,
                    q,
                    if s.goal_rule == GoalRule::TurnedBodyShift {
                        wbc_qp::BaseMotion::Turn
                    } else {
                        wbc_qp::BaseMotion::Fixed
                    },
                )?)
            }
        };
        let st = &mut self.step;
        st.goal = goal;
        let usable = goal.is_some_and(|g| match s.goal_rule {
            GoalRule::BodyShift | GoalRule::TurnedBodyShift => !g.numerical_failure,
            _ => g.usable(),
        });
        st.goal_used = usable;
        let carried = matches!(
            &s.body,
            BodySettings::Wbc(w) if w.swing_leg_com == wbc_qp::SwingLegCom::Carried
        );
        if usable {
            let q_goal = self.ik.q();
            st.com_goal = if carried {
                wbc_qp::goal::carried_com(
                    &self.model,
                    &self.spec,
                    moving,
                    q,
                    q_goal,
                    &mut self.data_goal,
                )?
            } else {
                center_of_mass(&self.model, &mut self.data_goal, q_goal)?
            };
            st.base_goal = Vector3::new(q_goal[0], q_goal[1], q_goal[2]);
            for (a, &iq) in self.act_q.iter().enumerate() {
                st.q_goal[a] = q_goal[iq];
            }
            st.base_to = if s.goal_rule == GoalRule::TurnedBodyShift {
                base_orientation_of(q_goal)
            } else {
                st.base_from
            };
        } else {
            // The feet-centroid rule ([`GoalRule::FeetCentroid`]), also the IK's fallback.
            st.com_goal = com + dp / nf as f64;
            st.base_goal = Vector3::new(q[0], q[1], q[2]) + dp / nf as f64;
            st.base_to = st.base_from;
            for (a, &iq) in self.act_q.iter().enumerate() {
                st.q_goal[a] = q[iq];
            }
        }
        // The swing target: the pad at its step, orientation unchanged (PAPER-NOTES 2.3), on the
        // panel with a [`Landing`], else aimed `touchdown_depth` into it as the authors
        // (PAPER-NOTES 2.10).
        let h = s.script.swing_height;
        let p_mid = 0.5 * (p0 + p1) + n * h;
        let p_land = p1 - n * s.touchdown_depth;
        st.swing_target = Se3::new(
            self.poses[moving].rotation,
            if s.landing.is_some() { p1 } else { p_land },
        );
        st.swing = None;
        // The joint PD hold's swing-leg solutions (base fixed): lifted mid point and target.
        for (target, out) in [(p_mid, 0usize), (p_land, 1usize)] {
            self.targets.copy_from_slice(&self.poses);
            self.targets[moving].translation = target;
            let r = self.ik.solve(
                &self.model,
                &self.frames,
                &self.targets,
                &R_WB,
                q,
                q,
                wbc_qp::BaseMotion::Fixed,
            )?;
            let dst = if out == 0 {
                &mut st.q_mid
            } else {
                &mut st.q_land
            };
            let ok = !r.numerical_failure;
            for (a, &iq) in self.act_q.iter().enumerate() {
                dst[a] = if ok { self.ik.q()[iq] } else { q[iq] };
            }
        }
        // The step problem, from the readings.
        for k in 0..nf {
            let f = &mut self.problem.feet[k];
            f.p_WC = self.poses[k].translation;
            f.R_WC = self.R_WC[k];
            f.mu = self.believed[k].mu;
            f.f_m = self.believed[k].f_m;
        }
        self.problem.mass = self.data.mass;
        self.problem.gravity = self.model.gravity;
        self.problem.swing_foot = moving;
        self.problem.swing_displacement = dp;
        self.problem.com_initial = com;
        self.problem.com_initial_velocity = Vector3::zeros();
        self.problem.com_goal = st.com_goal;
        st.plan_valid = self.planner.plan(&self.problem).is_ok();
        st.track = self.planner.climb_plan().com_trajectory();
        self.report.plan_status = st.plan_valid.then(|| self.planner.climb_plan().status());
        self.report.pre_swing_margin = st
            .plan_valid
            .then(|| self.planner.climb_plan().min_margin(Phase::PreSwing))
            .flatten();
        Ok(())
    }
}

/// The body's CoM reference at `t` s into the step.
fn com_reference(track: &CoMTrajectory, t: f64) -> CoMReference {
    let (position, velocity, acceleration) = track.com(t);
    CoMReference {
        position,
        velocity,
        acceleration,
    }
}

/// `R_WB` from the (normalised) quaternion of `q`.
fn base_orientation_of(q: &DVector<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[6], q[3], q[4], q[5]))
}

/// `R_WB` of a configuration.
fn base_rotation(q: &DVector<f64>) -> Matrix3<f64> {
    *base_orientation_of(q).to_rotation_matrix().matrix()
}
