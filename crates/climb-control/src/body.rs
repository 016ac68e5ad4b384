//! The seam where the whole-body controller (`wbc-qp`, sections 2.2 and 5) plugs in.
//!
//! Every tick the climbing controller fills a [`BodyRequest`]: the contact set with the
//! believed parameters, magnet states, force-limit blends and slippage rates; the CoM
//! reference; the base orientation; the swing-foot reference and the posture goal. The body
//! backend turns it into a [`BodyOutput`]: feed-forward torques and the joint targets of the
//! low-level PD, which [`low_level_pd`] turns into the commanded torques (kp 20 N m/rad,
//! kd 3 N m s/rad, clamp 5 N m; PAPER-NOTES 1).
//!
//! Until `wbc-qp` lands the only backend is [`BodyBackend::JointPdHold`]: zero feed-forward
//! torque and `q_des = BodyRequest::joint_hold`, a joint trajectory the sequencer computes
//! once per step from the goal IK (hold the step's start posture; swing the moving leg through
//! the lifted mid point to the target; shift to the goal configuration in the post-swing
//! transition). It reports no weights. The whole-body controller replaces it here and reads
//! every other field of the request.

use magneto_model::RobotSpec;
use nalgebra::{DVector, Matrix3, Vector3};

use crate::mode::ControllerMode;

/// One foot's contact command for the whole-body controller (mirrors `wbc_qp::FootContact`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootCommand {
    /// Whether the foot is in the contact set.
    pub stance: bool,
    /// Believed friction coefficient `mu`.
    pub mu: f64,
    /// Believed magnetic adhesion `f_m`, N (along `-z_C`).
    pub f_m: f64,
    /// Commanded magnet state.
    pub magnet_on: bool,
    /// Maximum normal reaction force, N (250 N in contact, 1 N lifted, ramped; PAPER-NOTES 4.3).
    pub max_normal_force: f64,
    /// Phase blend: 1 = contact weights, 0 = no-contact weights (PAPER-NOTES 4.5).
    pub contact_blend: f64,
    /// Slippage rate `alpha_s = speed / threshold` from the estimator (section 5.1), `>= 0`.
    pub alpha_s: f64,
}

/// The swing foot's reference, in world axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwingReference {
    /// Foot index (spec order).
    pub foot: usize,
    /// Position of the pad centre `p_WF`, m.
    pub position: Vector3<f64>,
    /// Orientation `R_WF` (held from the start of the swing).
    pub rotation: Matrix3<f64>,
    /// Linear velocity, m/s (the angular velocity is zero).
    pub velocity: Vector3<f64>,
    /// Linear acceleration, m/s^2.
    pub acceleration: Vector3<f64>,
}

/// Everything the whole-body controller is given each tick (the fields of `wbc_qp::WbcInput`
/// besides `q` and `v`, which it takes from the sensor readings).
#[derive(Debug, Clone, PartialEq)]
pub struct BodyRequest {
    /// The adaptation mode (weights adapt only in the weight modes).
    pub mode: ControllerMode,
    /// Per foot (spec order).
    pub feet: Vec<FootCommand>,
    /// CoM reference position `p_WG`, m.
    pub com_position: Vector3<f64>,
    /// CoM reference velocity, m/s (world).
    pub com_velocity: Vector3<f64>,
    /// CoM reference acceleration, m/s^2 (world).
    pub com_acceleration: Vector3<f64>,
    /// Desired base orientation `R_WB`.
    pub base_rotation: Matrix3<f64>,
    /// The swing foot's reference, during the swing phase.
    pub swing: Option<SwingReference>,
    /// Posture goal of the actuated joints (spec actuated order), rad: the goal configuration.
    pub posture_goal: DVector<f64>,
    /// The joint PD hold's target of the actuated joints this tick, rad (used by
    /// [`BodyBackend::JointPdHold`] only).
    pub joint_hold: DVector<f64>,
}

impl BodyRequest {
    /// A request sized for `spec` (every foot in stance, zero references).
    #[must_use]
    pub fn new(spec: &RobotSpec) -> Self {
        let na = spec.actuated.len();
        Self {
            mode: ControllerMode::None,
            feet: vec![
                FootCommand {
                    stance: true,
                    mu: 0.5,
                    f_m: 0.0,
                    magnet_on: true,
                    max_normal_force: 250.0,
                    contact_blend: 1.0,
                    alpha_s: 0.0,
                };
                spec.feet.len()
            ],
            com_position: Vector3::zeros(),
            com_velocity: Vector3::zeros(),
            com_acceleration: Vector3::zeros(),
            base_rotation: Matrix3::identity(),
            swing: None,
            posture_goal: DVector::zeros(na),
            joint_hold: DVector::zeros(na),
        }
    }
}

/// QP weights of one stance foot's reaction force after adaptation (eq. 25).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootWeights {
    /// Weight of the tangential reaction components.
    pub tangential: f64,
    /// Weight of the normal reaction component.
    pub normal: f64,
}

/// What the body backend returns each tick.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyOutput {
    /// Feed-forward torques of the actuated joints, N m.
    pub tau_ff: DVector<f64>,
    /// Desired actuated joint positions for the low-level PD, rad.
    pub q_des: DVector<f64>,
    /// Desired actuated joint velocities, rad/s.
    pub qdot_des: DVector<f64>,
    /// Per foot, the adapted reaction weights (`None` when the backend has none: the PD hold,
    /// or a foot out of the contact set).
    pub weights: Vec<Option<FootWeights>>,
    /// Whether the backend fell back to a safe command this tick.
    pub fallback: bool,
}

impl BodyOutput {
    /// An output sized for `spec`.
    #[must_use]
    pub fn new(spec: &RobotSpec) -> Self {
        let na = spec.actuated.len();
        Self {
            tau_ff: DVector::zeros(na),
            q_des: DVector::zeros(na),
            qdot_des: DVector::zeros(na),
            weights: vec![None; spec.feet.len()],
            fallback: false,
        }
    }
}

/// Which backend computes the body command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum BodyBackend {
    /// The joint PD hold (placeholder until `wbc-qp`'s whole-body controller lands).
    #[default]
    JointPdHold,
}

impl BodyBackend {
    /// Fills `out` from `req` (allocation-free).
    pub(crate) fn compute(&self, req: &BodyRequest, out: &mut BodyOutput) {
        match self {
            BodyBackend::JointPdHold => {
                out.tau_ff.fill(0.0);
                out.q_des.copy_from(&req.joint_hold);
                out.qdot_des.fill(0.0);
                out.weights.iter_mut().for_each(|w| *w = None);
                out.fallback = false;
            }
        }
    }
}

/// The low-level joint PD on top of the feed-forward torque, clamped (PAPER-NOTES 1 and 5):
/// `tau = clamp(tau_ff + kp (q_des - q) + kd (qdot_des - qdot), -limit, limit)` per actuated
/// joint. `q_act`, `v_act` are the actuated joints' positions and rates in the order of `out`.
/// Returns how many joints were clamped.
///
/// # Panics
/// If the vectors differ in length (a caller bug; sizes are fixed at construction).
pub fn low_level_pd(
    body: &BodyOutput,
    q_act: impl Iterator<Item = f64>,
    v_act: impl Iterator<Item = f64>,
    kp: f64,
    kd: f64,
    limit: f64,
    out: &mut DVector<f64>,
) -> usize {
    assert_eq!(out.len(), body.tau_ff.len(), "torque output size");
    let mut clamped = 0;
    for (k, (q, v)) in q_act.zip(v_act).enumerate() {
        let tau = body.tau_ff[k] + kp * (body.q_des[k] - q) + kd * (body.qdot_des[k] - v);
        let c = tau.clamp(-limit, limit);
        if c != tau {
            clamped += 1;
        }
        out[k] = if c.is_finite() { c } else { 0.0 };
    }
    clamped
}
