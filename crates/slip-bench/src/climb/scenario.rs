//! Scenario files (`assets/scenarios/*.toml`): the robot, the structure, the true and assumed
//! contact parameters, the motion script, the number of steps and the controller settings of
//! one climbing run. The format is documented in `docs/climbing.md`.
//!
//! Parsed with serde + `toml` (`deny_unknown_fields`: an unknown or missing key is an error
//! naming the key and its line), then validated: every error names the file, the key and the
//! problem, and nothing panics.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow, bail};
use climb_control::{ControllerMode, MotionScript, SteadySlide};
use climb_sim::{Scene, SensorNoise};
use magneto_model::{Model, RobotSpec};
use serde::{Deserialize, Serialize};

/// `mu` and `f_m` of one contact.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSpec {
    /// Friction coefficient, `> 0`.
    pub mu: f64,
    /// Magnetic adhesion, N, `>= 0`.
    pub f_m: f64,
}

/// `[robot]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSection {
    /// URDF path, relative to the scenario file.
    pub urdf: PathBuf,
    /// Robot spec builder: `"magneto"` (feet `*_foot_link`, actuated coxa/femur/tibia).
    #[serde(default = "default_spec")]
    pub spec: String,
    /// Spring of every passive joint towards 0 (Magneto's gimbals), N m/rad, `>= 0`: in the
    /// simulator (`SimSettings::passive_stiffness`) and modelled by the whole-body controller
    /// (`WbcSettings::passive_stiffness`). Default 5 (the authors' simulator, PAPER-NOTES 5):
    /// without it the swing pad dangles on its gimbal and lands tilted.
    #[serde(default = "default_passive_stiffness")]
    pub passive_stiffness: f64,
    /// Spring of each pad's yaw gimbal (the passive joint that carries the foot frame), N m/rad,
    /// `>= 0`, in place of `passive_stiffness` on it, in the simulator and the whole-body
    /// controller (`SimSettings::pad_yaw_stiffness`, `WbcSettings::pad_yaw_stiffness`).
    /// Absent (default): `passive_stiffness`, as the authors.
    #[serde(default)]
    pub pad_yaw_stiffness: Option<f64>,
}

fn default_spec() -> String {
    "magneto".into()
}

fn default_passive_stiffness() -> f64 {
    5.0
}

/// `[structure]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StructureSection {
    /// Label of the structure in the summaries (`slope`, `hexagonal`, `overhang`).
    pub kind: String,
    /// Scene file in the `assets/scenes` JSON format, relative to the scenario file.
    pub scene: PathBuf,
    /// Seat every pad flat on its panel at the start by turning the legs, the base fixed
    /// (`climb_sim::Simulator::seat_pads`; the scene's `initial.seat_pads`). Default `false`.
    /// For structures whose pads rest on different panels (the column), where the scene's
    /// start pose leaves some pads off their faces and others in them.
    #[serde(default)]
    pub seat_pads: bool,
}

/// `[contact]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSection {
    /// True parameters of every foot not in `true_feet` (the simulator's).
    pub true_default: ContactSpec,
    /// True parameters by foot name.
    #[serde(default)]
    pub true_feet: BTreeMap<String, ContactSpec>,
    /// Parameters the controller assumes for every foot not in `assumed_feet`.
    pub assumed: ContactSpec,
    /// Assumed parameters by foot name.
    #[serde(default)]
    pub assumed_feet: BTreeMap<String, ContactSpec>,
    /// When the feet's true parameters take effect (default: from the start).
    #[serde(default)]
    pub true_from: TrueFrom,
}

/// `[contact] true_from`: when each foot's true parameters (`true_feet`) take effect.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum TrueFrom {
    /// From the first tick (default).
    #[default]
    Start,
    /// From the start of the foot's first step (its full support), as in the authors'
    /// simulator, which overwrites a foot's friction and magnet force with the motion's values
    /// when the foot becomes the moving foot (PAPER-NOTES 5); before that the foot has
    /// `true_default`.
    FirstStep,
}

/// The body backend of a run (`[controller] body`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BodyChoice {
    /// The whole-body controller of `wbc-qp` (default).
    #[default]
    Wbc,
    /// The joint PD hold (no whole-body control; a reference).
    JointPdHold,
}

/// `[controller]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSection {
    /// Mode when the command line does not choose one. Default `both`.
    #[serde(default = "default_mode")]
    pub mode: ControllerMode,
    /// Steady-slide rule (`mu-only` or `excite`). Default `mu-only`.
    #[serde(default)]
    pub steady_slide: SteadySlide,
    /// Hold before the first step, s. Default 0.5.
    #[serde(default = "default_hold")]
    pub initial_hold: f64,
    /// Body backend: `wbc` (default) or `joint-pd-hold`.
    #[serde(default)]
    pub body: BodyChoice,
    /// Half-sizes `[x, y]` of the rectangle the whole-body controller's contact wrench cone
    /// keeps the centre of pressure in (`WbcSettings::pad_half_size`), m. Default the
    /// authors' `[0.02, 0.02]`.
    #[serde(default = "default_cop")]
    pub cop_half_size: [f64; 2],
    /// Friction-normalised tangential weights of the whole-body QP
    /// (`QpWeights::friction_normalised`): the reference `mu`, or absent for the authors'
    /// uniform weights (default).
    #[serde(default)]
    pub friction_normalised: Option<f64>,
    /// Capacity-normalised tangential weights of the whole-body QP
    /// (`QpWeights::capacity_normalised`, ours): the floor on the contact normal force, N, or
    /// absent (default) for none. Each stance pad's tangential weight then grows as the
    /// square of its friction capacity's shortfall from the mean (docs/climbing.md section 11).
    #[serde(default)]
    pub capacity_normalised: Option<f64>,
    /// The swing's set-down (`[controller.landing]`, `wbc_qp::Landing`, ours): the tangential
    /// motion done first, then a slow approach onto the panel. Absent: the authors' swing,
    /// aimed 0.01 m into the panel.
    #[serde(default)]
    pub landing: Option<LandingSpec>,
    /// When the moving foot's magnet switches off (`wbc_qp::MagnetRelease`):
    /// `"pre-swing-start"` (the authors', default) or `"swing-start"` (ours).
    #[serde(default)]
    pub magnet_release: MagnetReleaseSpec,
    /// The planner's clamp `alpha <= alpha_max` (m/s^2, `PlannerSettings::alpha_max`, the
    /// authors' 1.2): bounds the CoM acceleration of every plan, infeasible ones included.
    /// Absent: no clamp (the paper; default).
    #[serde(default)]
    pub alpha_max: Option<f64>,
    /// What the planner does with a plan whose pre-swing phase leaves the pyramids
    /// (`centroidal_planner::PreSwingCheck`): `"report"` (default: the margin is reported and
    /// the plan executed) or `"enforce"` (the plan counts as infeasible, so
    /// `[controller.shorten_infeasible]` shortens the step; docs/climbing.md section 5).
    #[serde(default)]
    pub pre_swing_check: PreSwingCheckSpec,
    /// `[controller.shorten_infeasible]` (`climb_control::InfeasibleStep::Shorten`, ours): a
    /// step whose first plan is infeasible is re-planned shorter. Absent: the plan is executed
    /// as the authors do (default).
    #[serde(default)]
    pub shorten_infeasible: Option<ShortenSpec>,
    /// How a step's CoM goal and posture goal are chosen (`climb_control::GoalRule`):
    /// `"ik"` (the goal IK, default), `"feet-centroid"`, `"body-shift"` or
    /// `"turned-body-shift"` (ours).
    #[serde(default)]
    pub goal: GoalRuleSpec,
    /// How far inside its limits the goal IK keeps every joint, rad, `>= 0`
    /// (`wbc_qp::GoalSettings::limit_margin`). Default 0.
    #[serde(default)]
    pub goal_limit_margin: f64,
    /// What the whole-body controller's CoM task holds while a foot swings
    /// (`wbc_qp::SwingLegCom`): `"compensated"` (the paper's whole-robot CoM, default) or
    /// `"carried"` (ours: the swing leg carries its own CoM shift).
    #[serde(default)]
    pub swing_leg_com: SwingLegComSpec,
    /// The whole-body controller's joint-limit task (`WbcSettings::passive_limit_margin`,
    /// ours): a stance leg's passive joint closer than this to a joint limit (rad, `> 0`) is
    /// driven back to it. Absent: off (default).
    #[serde(default)]
    pub passive_limit_margin: Option<f64>,
    /// Hold the moving foot's slippage rate at 1 while it seats in its post-swing transition
    /// (`climb_control::ClimbSettings::seating_alpha_gate`, ours). Default `false`.
    #[serde(default)]
    pub seating_alpha_gate: bool,
    /// `[controller.seating]` (`climb_control::ClimbSettings::seating`, `wbc_qp::Seating`,
    /// ours): a step ends only once its landed pad lies flat. Absent: the step ends with the
    /// post-swing transition's duration, as the authors (default).
    #[serde(default)]
    pub seating: Option<SeatingSpec>,
    /// `[controller.roll_yield]` (`climb_control::ClimbSettings::roll_yield`,
    /// `wbc_qp::RollYield`, ours): while the landed pad rolls onto its face at the start of the
    /// post-swing transition, its leg yields along the pad's sensed force. Absent: the pad is a
    /// rigid contact from touchdown, as the authors (default).
    #[serde(default)]
    pub roll_yield: Option<RollYieldSpec>,
    /// The swing task's feed-forward of the swing leg's free gimbal rates
    /// (`wbc_qp::WbcSettings::swing_gimbal_feedforward`, ours). Default `false`.
    #[serde(default)]
    pub swing_gimbal_feedforward: bool,
}

/// `[controller.roll_yield]`: while the landed pad is tilted by more than `tilt_deg` and turns
/// faster than `rate_deg_s`, for at most `timeout` s, its gimbal centre yields at `admittance`
/// (m/s)/N along its sensed force. The three hold fields and their defaults are those of
/// `[controller.seating]` (`wbc_qp::RollYield::until` is a `wbc_qp::Seating`); they are
/// spelled out rather than a flattened [`SeatingSpec`] because serde's `flatten` cannot be
/// combined with `deny_unknown_fields`, which names a misspelt key.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RollYieldSpec {
    /// (m/s)/N, `> 0`. Default 0.002.
    #[serde(default = "default_roll_admittance")]
    pub admittance: f64,
    /// Degrees, `> 0`. Default 1.
    #[serde(default = "default_seating_tilt")]
    pub tilt_deg: f64,
    /// Degrees per second, `>= 0`. Default about 2.9 (0.05 rad/s).
    #[serde(default = "default_seating_rate")]
    pub rate_deg_s: f64,
    /// Longest hold, s, `>= 0`. Default 0.3.
    #[serde(default = "default_seating_timeout")]
    pub timeout: f64,
}

fn default_roll_admittance() -> f64 {
    wbc_qp::RollYield::default().admittance
}

impl RollYieldSpec {
    /// The controller's roll hold.
    #[must_use]
    pub fn to_roll_yield(self) -> wbc_qp::RollYield {
        wbc_qp::RollYield {
            admittance: self.admittance,
            until: SeatingSpec {
                tilt_deg: self.tilt_deg,
                rate_deg_s: self.rate_deg_s,
                timeout: self.timeout,
            }
            .to_seating(),
        }
    }
}

/// `[controller.seating]`: the landed pad counts as seated within `tilt_deg` of its face; the
/// wait ends after `timeout` s regardless.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeatingSpec {
    /// Largest tilt of the pad's normal from its target's that counts as seated, degrees,
    /// `> 0`. Default 1.
    #[serde(default = "default_seating_tilt")]
    pub tilt_deg: f64,
    /// Rate at or below which the pad's normal counts as no longer turning, degrees per
    /// second, `>= 0` (with 0 only a pad exactly at rest). Default about 2.9 (0.05 rad/s).
    #[serde(default = "default_seating_rate")]
    pub rate_deg_s: f64,
    /// Longest wait after the post-swing transition's end, s, `>= 0`. Default 0.3.
    #[serde(default = "default_seating_timeout")]
    pub timeout: f64,
}

fn default_seating_tilt() -> f64 {
    wbc_qp::Seating::default().tilt.to_degrees()
}
fn default_seating_rate() -> f64 {
    wbc_qp::Seating::default().rate.to_degrees()
}
fn default_seating_timeout() -> f64 {
    wbc_qp::Seating::default().timeout
}

impl SeatingSpec {
    /// The controller's seating wait.
    #[must_use]
    pub fn to_seating(self) -> wbc_qp::Seating {
        wbc_qp::Seating {
            tilt: self.tilt_deg.to_radians(),
            rate: self.rate_deg_s.to_radians(),
            timeout: self.timeout,
        }
    }
}

/// `[controller.shorten_infeasible]`: the step vector times `factor` per try, up to `tries`
/// tries.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShortenSpec {
    /// Scale per try, in `(0, 1)`. Default 0.5.
    #[serde(default = "default_shorten_factor")]
    pub factor: f64,
    /// Tries after the full step, `>= 1`. Default 2.
    #[serde(default = "default_shorten_tries")]
    pub tries: usize,
}

fn default_shorten_factor() -> f64 {
    0.5
}
fn default_shorten_tries() -> usize {
    2
}

impl ShortenSpec {
    /// The controller's policy.
    #[must_use]
    pub fn to_policy(self) -> climb_control::InfeasibleStep {
        climb_control::InfeasibleStep::Shorten {
            factor: self.factor,
            tries: self.tries,
        }
    }
}

/// `[controller] goal`: `climb_control::GoalRule` in the scenario format.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GoalRuleSpec {
    /// The goal IK (default).
    #[default]
    Ik,
    /// The CoM and base move by the feet's mean displacement, the posture is held (ours).
    FeetCentroid,
    /// The base moves by the feet's mean displacement, the legs reach their feet from there;
    /// that configuration's CoM and joints are the goals (ours).
    BodyShift,
    /// The body shift with the base free to turn where the joints' limits need it; the turn is
    /// the base orientation reference (ours).
    TurnedBodyShift,
}

/// `[controller] swing_leg_com`: `wbc_qp::SwingLegCom` in the scenario format.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SwingLegComSpec {
    /// The whole robot's CoM follows the plan (the paper; default).
    #[default]
    Compensated,
    /// The CoM task omits the swing leg's own motion (ours).
    Carried,
}

impl From<SwingLegComSpec> for wbc_qp::SwingLegCom {
    fn from(g: SwingLegComSpec) -> Self {
        match g {
            SwingLegComSpec::Compensated => Self::Compensated,
            SwingLegComSpec::Carried => Self::Carried,
        }
    }
}

impl From<GoalRuleSpec> for climb_control::GoalRule {
    fn from(g: GoalRuleSpec) -> Self {
        match g {
            GoalRuleSpec::Ik => Self::Ik,
            GoalRuleSpec::FeetCentroid => Self::FeetCentroid,
            GoalRuleSpec::BodyShift => Self::BodyShift,
            GoalRuleSpec::TurnedBodyShift => Self::TurnedBodyShift,
        }
    }
}

/// `[controller] pre_swing_check`: `centroidal_planner::PreSwingCheck` in the scenario format
/// (`Skip` is not offered: the loop reports the margin).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PreSwingCheckSpec {
    /// Report the pre-swing margin and execute the plan (default).
    #[default]
    Report,
    /// A negative pre-swing margin makes the plan infeasible.
    Enforce,
}

impl From<PreSwingCheckSpec> for centroidal_planner::PreSwingCheck {
    fn from(p: PreSwingCheckSpec) -> Self {
        match p {
            PreSwingCheckSpec::Report => Self::Report,
            PreSwingCheckSpec::Enforce => Self::Enforce,
        }
    }
}

/// `[controller] magnet_release`: `wbc_qp::MagnetRelease` in the scenario format.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MagnetReleaseSpec {
    /// At the start of the pre-swing transition (the authors').
    #[default]
    PreSwingStart,
    /// At the start of the swing (ours).
    SwingStart,
}

impl From<MagnetReleaseSpec> for wbc_qp::MagnetRelease {
    fn from(m: MagnetReleaseSpec) -> Self {
        match m {
            MagnetReleaseSpec::PreSwingStart => Self::PreSwingStart,
            MagnetReleaseSpec::SwingStart => Self::SwingStart,
        }
    }
}

/// `[controller.landing]`: the fields of `wbc_qp::Landing`, each defaulting to its default.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LandingSpec {
    /// Fraction of the swing by which the tangential motion is done, in `(0, 1]`. Default 0.8.
    #[serde(default = "default_landing_fraction")]
    pub tangential_fraction: f64,
    /// Normal speed at which the pad reaches the panel, m/s, `>= 0`. Default 0.05.
    #[serde(default = "default_landing_speed")]
    pub approach_speed: f64,
    /// How far behind the panel the pressing stops, m, `>= 0`. Default 0.01.
    #[serde(default = "default_landing_depth")]
    pub press_depth: f64,
    /// Height above the panel from which the pad descends at `approach_speed`, m, `>= 0`
    /// (shorter than half the swing at that speed). Default 0.
    #[serde(default)]
    pub approach_height: f64,
    /// The tangential motion as the minimum-jerk step (`wbc_qp::Landing::minimum_jerk`,
    /// ours). Default `false`.
    #[serde(default)]
    pub minimum_jerk: bool,
    /// The set-down follows the pad's lowest rim point from this fraction of the swing on
    /// (`wbc_qp::RimFollow`, ours; the rim is the corners of `controller.cop_half_size`), in
    /// `[0, 1)` and before the approach starts. Absent (default): the pad centre's profile.
    #[serde(default)]
    pub rim_from: Option<f64>,
    /// The swing aimed against the roll at touchdown, blended in by this fraction of the
    /// swing, in `(0, 1]` (`wbc_qp::RimFollow::roll_aim`, ours; needs `rim_from`). Absent
    /// (default): no aim.
    #[serde(default)]
    pub roll_aim: Option<f64>,
}

fn default_landing_fraction() -> f64 {
    wbc_qp::Landing::default().tangential_fraction
}
fn default_landing_speed() -> f64 {
    wbc_qp::Landing::default().approach_speed
}
fn default_landing_depth() -> f64 {
    wbc_qp::Landing::default().press_depth
}

impl LandingSpec {
    /// The controller's landing, for a pad whose rim is the corners of the `half_size`
    /// rectangle (m).
    #[must_use]
    pub fn to_landing(self, half_size: [f64; 2]) -> wbc_qp::Landing {
        wbc_qp::Landing {
            tangential_fraction: self.tangential_fraction,
            approach_speed: self.approach_speed,
            press_depth: self.press_depth,
            approach_height: self.approach_height,
            minimum_jerk: self.minimum_jerk,
            rim: self.rim_from.map(|from| wbc_qp::RimFollow {
                roll_aim: self.roll_aim,
                ..wbc_qp::RimFollow::new(from, half_size)
            }),
        }
    }
}

fn default_cop() -> [f64; 2] {
    [0.02, 0.02]
}

fn default_mode() -> ControllerMode {
    ControllerMode::Both
}

fn default_hold() -> f64 {
    0.5
}

impl Default for ControllerSection {
    fn default() -> Self {
        Self {
            mode: default_mode(),
            steady_slide: SteadySlide::default(),
            initial_hold: default_hold(),
            body: BodyChoice::default(),
            cop_half_size: default_cop(),
            friction_normalised: None,
            capacity_normalised: None,
            landing: None,
            magnet_release: MagnetReleaseSpec::default(),
            alpha_max: None,
            pre_swing_check: PreSwingCheckSpec::default(),
            shorten_infeasible: None,
            goal: GoalRuleSpec::default(),
            goal_limit_margin: 0.0,
            swing_leg_com: SwingLegComSpec::default(),
            passive_limit_margin: None,
            seating_alpha_gate: false,
            seating: None,
            roll_yield: None,
            swing_gimbal_feedforward: false,
        }
    }
}

/// `[sim]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimSection {
    /// Seed of the sensor noise (overridden by `--seed`). Default 0.
    #[serde(default)]
    pub seed: u64,
    /// Sensor noise standard deviations (`climb_sim::SensorNoise` fields). Default none.
    #[serde(default)]
    pub noise: NoiseSpec,
    /// Contact loss: a pad farther than this from its panel (m, along the normal) while it
    /// should be in stance. Default 0.01.
    #[serde(default = "default_loss")]
    pub contact_loss_distance: f64,
    /// Fall: the base farther than this from every panel (m, to the nearest point of the
    /// panel's rectangle: [`climb_sim::Panel::distance`]). Default 0.3.
    #[serde(default = "default_fall")]
    pub fall_distance: f64,
    /// Extra simulated time after the last step, s. Default 0.2.
    #[serde(default = "default_tail")]
    pub tail: f64,
    /// Rim points per pad in the simulator's contact model (`SimSettings::rim_points`),
    /// `>= 3`. Default 3.
    #[serde(default = "default_rim_points")]
    pub rim_points: usize,
    /// Pad radius of the simulator's contact model, m (`SimSettings::pad_radius`). Default
    /// 0.025.
    #[serde(default = "default_pad_radius")]
    pub pad_radius: f64,
    /// Angle of the first rim point from the foot frame's `x` axis, rad
    /// (`SimSettings::rim_phase`). Default 0.
    #[serde(default)]
    pub rim_phase: f64,
    /// Magnet law of the simulator: `"decaying"` (default, `climb_sim::MagnetLaw::default`: the
    /// pull falls off with the gap) or `"constant"` (the authors' simulator: the full `f_m`
    /// while on, whatever the gap; `MagnetLaw::constant`).
    #[serde(default)]
    pub magnet: MagnetChoice,
    /// Contact rows at the step's midpoint configuration (`SimSettings::midpoint_contacts`:
    /// sticking pads do not drift under a fast body motion). Default `true`; `false` gives the
    /// plain velocity-level rows of the simulator before session 8.
    #[serde(default = "default_true")]
    pub midpoint_contacts: bool,
}

fn default_true() -> bool {
    true
}

/// `[sim] magnet`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MagnetChoice {
    /// `climb_sim::MagnetLaw::default()`.
    #[default]
    Decaying,
    /// `climb_sim::MagnetLaw::constant()`.
    Constant,
}

fn default_rim_points() -> usize {
    3
}
fn default_pad_radius() -> f64 {
    0.025
}

fn default_loss() -> f64 {
    0.01
}
fn default_fall() -> f64 {
    0.3
}
fn default_tail() -> f64 {
    0.2
}

impl Default for SimSection {
    fn default() -> Self {
        Self {
            seed: 0,
            noise: NoiseSpec::default(),
            contact_loss_distance: default_loss(),
            fall_distance: default_fall(),
            tail: default_tail(),
            rim_points: default_rim_points(),
            pad_radius: default_pad_radius(),
            rim_phase: 0.0,
            magnet: MagnetChoice::default(),
            midpoint_contacts: true,
        }
    }
}

/// Sensor noise (standard deviations, SI units), `[sim.noise]`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NoiseSpec {
    /// Joint positions, rad.
    pub joint_position: f64,
    /// Joint velocities, rad/s.
    pub joint_velocity: f64,
    /// Base position, m.
    pub base_position: f64,
    /// Base orientation, rad.
    pub base_orientation: f64,
    /// Base twist, m/s and rad/s.
    pub base_twist: f64,
    /// F/T forces, N.
    pub force: f64,
    /// F/T torques, N m.
    pub torque: f64,
}

impl NoiseSpec {
    /// The simulator's noise settings.
    pub fn to_sensor_noise(self) -> SensorNoise {
        SensorNoise {
            joint_position: self.joint_position,
            joint_velocity: self.joint_velocity,
            base_position: self.base_position,
            base_orientation: self.base_orientation,
            base_twist: self.base_twist,
            force: self.force,
            torque: self.torque,
        }
    }
}

/// A scenario file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Scenario name (the default output directory is `results/<name>-<controller>`).
    pub name: String,
    /// Number of steps. Default 8.
    #[serde(default = "default_steps")]
    pub steps: usize,
    /// The robot.
    pub robot: RobotSection,
    /// The structure.
    pub structure: StructureSection,
    /// True and assumed contact parameters.
    pub contact: ContactSection,
    /// The motion script (`climb_control::MotionScript`).
    pub motion: MotionScript,
    /// Controller settings.
    #[serde(default)]
    pub controller: ControllerSection,
    /// Simulation settings.
    #[serde(default)]
    pub sim: SimSection,
}

fn default_steps() -> usize {
    8
}

/// A loaded and validated scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The file it came from.
    pub path: PathBuf,
    /// Its content.
    pub file: ScenarioFile,
    /// The robot model.
    pub model: Model,
    /// The robot spec.
    pub spec: RobotSpec,
    /// The structure.
    pub scene: Scene,
}

fn check_contact(path: &Path, key: &str, c: ContactSpec) -> anyhow::Result<()> {
    if !(c.mu.is_finite() && c.mu > 0.0) {
        bail!(
            "{}: {key}.mu = {}: must be a finite number > 0",
            path.display(),
            c.mu
        );
    }
    if !(c.f_m.is_finite() && c.f_m >= 0.0) {
        bail!(
            "{}: {key}.f_m = {}: must be a finite number >= 0 N",
            path.display(),
            c.f_m
        );
    }
    Ok(())
}

impl Scenario {
    /// Reads, parses and validates a scenario file.
    ///
    /// # Errors
    /// A message naming the file, the key and the problem: unreadable file, TOML syntax,
    /// unknown or missing key, a negative or NaN value, an unknown foot (in the contact
    /// tables or the swing sequence), a missing URDF or scene.
    pub fn load(path: impl AsRef<Path>) -> anyhow::Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("{}: cannot read the scenario file", path.display()))?;
        let file: ScenarioFile =
            toml::from_str(&text).map_err(|e| anyhow!("{}: {e}", path.display()))?;
        Self::from_file(path, file)
    }

    /// Validates a parsed scenario (`path` locates the relative paths and names errors).
    ///
    /// # Errors
    /// As [`Scenario::load`].
    pub fn from_file(path: &Path, file: ScenarioFile) -> anyhow::Result<Self> {
        let dir = path.parent().unwrap_or(Path::new("."));
        let urdf = dir.join(&file.robot.urdf);
        if !urdf.is_file() {
            bail!(
                "{}: robot.urdf = {:?}: no such file ({})",
                path.display(),
                file.robot.urdf.display().to_string(),
                urdf.display()
            );
        }
        let model = Model::from_urdf_file(&urdf)
            .with_context(|| format!("{}: robot.urdf = {}", path.display(), urdf.display()))?;
        let spec = match file.robot.spec.as_str() {
            "magneto" => RobotSpec::magneto(&model)
                .with_context(|| format!("{}: robot.spec = \"magneto\"", path.display()))?,
            other => bail!(
                "{}: robot.spec = {other:?}: unknown spec (known: \"magneto\")",
                path.display()
            ),
        };
        let scene_path = dir.join(&file.structure.scene);
        if !scene_path.is_file() {
            bail!(
                "{}: structure.scene = {:?}: no such file ({})",
                path.display(),
                file.structure.scene.display().to_string(),
                scene_path.display()
            );
        }
        let mut scene = Scene::from_json_file(&scene_path).with_context(|| {
            format!(
                "{}: structure.scene = {}",
                path.display(),
                scene_path.display()
            )
        })?;
        if file.structure.seat_pads {
            match scene.spec.initial.as_mut() {
                Some(init) => init.seat_pads = true,
                None => bail!(
                    "{}: structure.seat_pads: the scene {} has no initial state to seat",
                    path.display(),
                    scene_path.display()
                ),
            }
        }
        let known = spec
            .feet
            .iter()
            .map(|f| f.name.as_str())
            .collect::<Vec<_>>()
            .join(", ");
        check_contact(path, "contact.true_default", file.contact.true_default)?;
        check_contact(path, "contact.assumed", file.contact.assumed)?;
        for (table, map) in [
            ("contact.true_feet", &file.contact.true_feet),
            ("contact.assumed_feet", &file.contact.assumed_feet),
        ] {
            for (foot, c) in map {
                if spec.foot(foot).is_err() {
                    bail!(
                        "{}: {table}.{foot}: unknown foot (the robot's feet are {known})",
                        path.display()
                    );
                }
                check_contact(path, &format!("{table}.{foot}"), *c)?;
            }
        }
        for (i, foot) in file.motion.sequence.iter().enumerate() {
            if spec.foot(foot).is_err() {
                bail!(
                    "{}: motion.sequence[{i}] = {foot:?}: unknown foot (the robot's feet are {known})",
                    path.display()
                );
            }
        }
        file.motion
            .validate(&spec)
            .map_err(|e| anyhow!("{}: motion: {e}", path.display()))?;
        if let Some(y) = file.robot.pad_yaw_stiffness
            && !(y.is_finite() && y >= 0.0)
        {
            bail!(
                "{}: robot.pad_yaw_stiffness = {y}: must be a finite stiffness >= 0 N m/rad",
                path.display()
            );
        }
        if let Some(w) = file.controller.seating {
            w.to_seating().validate().map_err(|e| {
                anyhow!(
                    "{}: controller.seating: {e} (tilt_deg = {}, rate_deg_s = {}, timeout = {})",
                    path.display(),
                    w.tilt_deg,
                    w.rate_deg_s,
                    w.timeout
                )
            })?;
        }
        if let Some(r) = file.controller.roll_yield {
            r.to_roll_yield().validate().map_err(|e| {
                anyhow!(
                    "{}: controller.roll_yield: {e} (admittance = {}, tilt_deg = {}, \
                     rate_deg_s = {}, timeout = {})",
                    path.display(),
                    r.admittance,
                    r.tilt_deg,
                    r.rate_deg_s,
                    r.timeout
                )
            })?;
        }
        let k = file.robot.passive_stiffness;
        if !(k.is_finite() && k >= 0.0) {
            bail!(
                "{}: robot.passive_stiffness = {k}: must be a finite stiffness >= 0 N m/rad",
                path.display()
            );
        }
        if file.sim.rim_points < 3 {
            bail!(
                "{}: sim.rim_points = {}: a pad needs at least 3 rim points to stand",
                path.display(),
                file.sim.rim_points
            );
        }
        let r = file.sim.pad_radius;
        if !(r.is_finite() && r > 0.0) {
            bail!(
                "{}: sim.pad_radius = {r}: must be a finite radius > 0 m",
                path.display()
            );
        }
        if !file.sim.rim_phase.is_finite() {
            bail!(
                "{}: sim.rim_phase = {}: must be a finite angle (rad)",
                path.display(),
                file.sim.rim_phase
            );
        }
        // The optional positive values of the controller table.
        let c = &file.controller;
        for (key, value, what) in [
            ("alpha_max", c.alpha_max, "a finite acceleration > 0 m/s^2"),
            (
                "passive_limit_margin",
                c.passive_limit_margin,
                "a finite angle > 0 rad",
            ),
            (
                "friction_normalised",
                c.friction_normalised,
                "a finite friction coefficient > 0",
            ),
            (
                "capacity_normalised",
                c.capacity_normalised,
                "a finite normal-force floor > 0 N",
            ),
        ] {
            if let Some(v) = value.filter(|v| !(v.is_finite() && *v > 0.0)) {
                bail!("{}: controller.{key} = {v}: must be {what}", path.display());
            }
        }
        if let Some(sh) = file.controller.shorten_infeasible {
            if !(sh.factor > 0.0 && sh.factor < 1.0) {
                bail!(
                    "{}: controller.shorten_infeasible.factor = {}: must lie in (0, 1)",
                    path.display(),
                    sh.factor
                );
            }
            if sh.tries == 0 {
                bail!(
                    "{}: controller.shorten_infeasible.tries = 0: must be >= 1",
                    path.display()
                );
            }
        }
        for (i, v) in file.controller.cop_half_size.iter().enumerate() {
            if !(v.is_finite() && *v > 0.0) {
                bail!(
                    "{}: controller.cop_half_size[{i}] = {v}: must be a finite half-size > 0 m",
                    path.display()
                );
            }
        }
        // After the CoP square: the rim-following set-down takes its corners.
        if let Some(l) = file.controller.landing {
            if let (Some(f), None) = (l.roll_aim, l.rim_from) {
                bail!(
                    "{}: controller.landing.roll_aim = {f}: needs controller.landing.rim_from (the aim is the rim's roll)",
                    path.display()
                );
            }
            l.to_landing(file.controller.cop_half_size)
                .validate_for(file.motion.durations[2])
                .map_err(|e| anyhow!("{}: controller.landing: {e}", path.display()))?;
        }
        let m = file.controller.goal_limit_margin;
        if !(m.is_finite() && m >= 0.0) {
            bail!(
                "{}: controller.goal_limit_margin = {m}: must be a finite angle >= 0 rad",
                path.display()
            );
        }
        let h = file.controller.initial_hold;
        if !(h.is_finite() && h >= 0.0) {
            bail!(
                "{}: controller.initial_hold = {h}: must be a finite time >= 0 s",
                path.display()
            );
        }
        for (key, v) in [
            ("sim.contact_loss_distance", file.sim.contact_loss_distance),
            ("sim.fall_distance", file.sim.fall_distance),
            ("sim.tail", file.sim.tail),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                bail!("{}: {key} = {v}: must be finite and >= 0", path.display());
            }
        }
        let n = file.sim.noise;
        for (key, v) in [
            ("joint_position", n.joint_position),
            ("joint_velocity", n.joint_velocity),
            ("base_position", n.base_position),
            ("base_orientation", n.base_orientation),
            ("base_twist", n.base_twist),
            ("force", n.force),
            ("torque", n.torque),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                bail!(
                    "{}: sim.noise.{key} = {v}: must be finite and >= 0",
                    path.display()
                );
            }
        }
        if file.steps == 0 {
            bail!("{}: steps = 0: must be at least 1", path.display());
        }
        Ok(Self {
            path: path.to_path_buf(),
            file,
            model,
            spec,
            scene,
        })
    }

    /// True parameters of foot `name`.
    pub fn true_contact(&self, name: &str) -> ContactSpec {
        self.file
            .contact
            .true_feet
            .get(name)
            .copied()
            .unwrap_or(self.file.contact.true_default)
    }

    /// The poor foot: the foot with the smallest true `mu` (ties: smallest `f_m`, then the
    /// first in the swing sequence); the one whose slip the figures show.
    pub fn poor_foot(&self) -> String {
        let mut best: Option<(f64, f64, &str)> = None;
        for f in &self.spec.feet {
            let c = self.true_contact(&f.name);
            if best.is_none_or(|(mu, fm, _)| (c.mu, c.f_m) < (mu, fm)) {
                best = Some((c.mu, c.f_m, &f.name));
            }
        }
        best.map_or_else(|| "AR".into(), |(_, _, n)| n.to_string())
    }
}
