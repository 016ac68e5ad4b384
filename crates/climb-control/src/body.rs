//! The body command: the whole-body controller of `wbc-qp` (sections 2.2 and 5), or a joint
//! PD hold, behind one seam.
//!
//! Every tick the climbing controller fills a [`BodyRequest`]: the contact set
//! ([`wbc_qp::FootContact`] per foot: stance, believed `mu` / `f_m`, magnet, contact blend,
//! slippage rate, load sharing), the CoM reference, the base orientation, the swing-foot
//! reference ([`wbc_qp::SwingReference`], sampled from a [`wbc_qp::SwingTrajectory`]) and the
//! posture goal. The [`BodyBackend`] turns it into a [`wbc_qp::WbcOutput`] (feed-forward
//! torques and the low-level PD's joint targets) and the commanded torques are
//! [`wbc_qp::WbcOutput::joint_torque`] of it: `tau = clamp(tau_ff + kp (q_des - q) + kd
//! (qdot_des - qdot), +-limit)` (kp 20 N m/rad, kd 3 N m s/rad, 5 N m; PAPER-NOTES 1 and 5).
//! [`BodyOutput`] keeps what the tick report needs.
//!
//! Backends ([`BodySettings`] chooses, [`crate::ClimbController::new`] builds):
//! - [`BodyBackend::Wbc`] (default): [`wbc_qp::Wbc::compute`] with `q`, `v` from the readings
//!   and every field of the request; the adaptation rule of [`wbc_qp::WbcSettings`] is set by
//!   the controller mode ([`adaptation_rule`]).
//! - [`BodyBackend::JointPdHold`]: zero feed-forward torque and `q_des = BodyRequest::joint_hold`,
//!   a joint trajectory the sequencer computes once per step from the goal IK (hold the step's
//!   start posture; swing the moving leg through the lifted mid point to the target; shift to
//!   the goal configuration in the post-swing transition). It reads nothing else of the request
//!   and reports no weights. A reference without whole-body control.

use magneto_model::{Model, RobotSpec};
use nalgebra::{DVector, UnitQuaternion};
use wbc_qp::{
    AdaptationRule, CoMReference, FootContact, SwingReference, TickStatus, Wbc, WbcInput,
    WbcOutput, WbcSettings,
};

use crate::error::ControlError;
use crate::mode::ControllerMode;

/// Everything the body backend is given each tick (the fields of [`wbc_qp::WbcInput`]
/// besides `q` and `v`, which come from the sensor readings).
#[derive(Debug, Clone, PartialEq)]
pub struct BodyRequest {
    /// Per foot (spec order): the phase's contact fields
    /// ([`wbc_qp::StepTimer::write_contacts`]), the believed parameters and `alpha_s`.
    pub feet: Vec<FootContact>,
    /// CoM reference (`W`): the plan at the step's time.
    pub com: CoMReference,
    /// Desired base orientation `R_WB`.
    pub base_orientation: UnitQuaternion<f64>,
    /// The swing foot's reference, during the swing phase.
    pub swing: Option<SwingReference>,
    /// Posture goal of the actuated joints (spec actuated order), rad.
    pub posture_goal: DVector<f64>,
    /// The joint PD hold's target of the actuated joints this tick, rad (read by
    /// [`BodyBackend::JointPdHold`] only).
    pub joint_hold: DVector<f64>,
    /// Per foot (spec order): a known wrench on a pad out of the contact set
    /// ([`wbc_qp::Wbc::set_external_wrench`]: foot frame, `[force N; torque N m]`), the F/T
    /// reading of a landed pad while it rolls ([`crate::ClimbSettings::roll_yield`]); `None`
    /// for the others.
    pub external_wrench: Vec<Option<[f64; 6]>>,
}

impl BodyRequest {
    /// A request sized for `spec` (every foot a firm stance foot, zero references).
    #[must_use]
    pub fn new(spec: &RobotSpec) -> Self {
        let na = spec.actuated.len();
        Self {
            feet: vec![FootContact::stance(0.5, 0.0); spec.feet.len()],
            com: CoMReference::hold(nalgebra::Vector3::zeros()),
            base_orientation: UnitQuaternion::identity(),
            swing: None,
            posture_goal: DVector::zeros(na),
            joint_hold: DVector::zeros(na),
            external_wrench: vec![None; spec.feet.len()],
        }
    }
}

/// QP weights of one stance foot's reaction force after the phase blends and adaptation
/// (eq. 25): the diagonal of `W_f` in the foot frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootWeights {
    /// Weight of the tangential reaction components (`W_f,x`; `W_f,y` is equal).
    pub tangential: f64,
    /// Weight of the normal reaction component (`W_f,z`).
    pub normal: f64,
}

/// What the body backend returned this tick, for the tick report.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyOutput {
    /// Feed-forward torques of the actuated joints, N m.
    pub tau_ff: DVector<f64>,
    /// Desired actuated joint positions for the low-level PD, rad.
    pub q_des: DVector<f64>,
    /// Desired actuated joint velocities, rad/s.
    pub qdot_des: DVector<f64>,
    /// Per foot, the adapted reaction weights (`None` with the PD hold, or for a foot out of
    /// the contact set).
    pub weights: Vec<Option<FootWeights>>,
    /// Per foot, the whole-body QP's reaction wrench `F_r = F_c + F_m` (foot frame,
    /// `[force N; torque N m]`; `None` with the PD hold, or for a foot out of the contact set).
    pub reactions: Vec<Option<[f64; 6]>>,
    /// The whole-body controller's outcome (`None` with the PD hold).
    pub status: Option<TickStatus>,
    /// Whether the backend fell back to a safe command this tick
    /// ([`TickStatus::Fallback`]).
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
            reactions: vec![None; spec.feet.len()],
            status: None,
            fallback: false,
        }
    }
}

/// Which body backend the controller builds ([`crate::ClimbSettings::body`]).
// Settings are built once per controller and kept `Copy`: boxing the large variant would buy
// nothing on any hot path.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BodySettings {
    /// The whole-body controller with these settings (its `adaptation` is replaced by the
    /// mode's, see [`adaptation_rule`]). Set `passive_stiffness` to the robot's gimbal spring
    /// (the simulator's `SimSettings::passive_stiffness`). Default
    /// `Wbc(WbcSettings::default())`.
    Wbc(WbcSettings),
    /// The joint PD hold (no whole-body control; see the [module docs](self)).
    JointPdHold,
}

impl Default for BodySettings {
    fn default() -> Self {
        Self::Wbc(WbcSettings::default())
    }
}

/// The weight-adaptation rule of a controller mode: `none` and `estimation` ->
/// [`AdaptationRule::Off`], `weights` and `both` -> [`AdaptationRule::Paper`] (eq. 25),
/// `weights-authors` -> `configured` if it is an [`AdaptationRule::Authors`] rule, else
/// [`AdaptationRule::authors`] (cap 400).
#[must_use]
pub fn adaptation_rule(mode: ControllerMode, configured: AdaptationRule) -> AdaptationRule {
    match mode {
        ControllerMode::None | ControllerMode::Estimation => AdaptationRule::Off,
        ControllerMode::Weights | ControllerMode::Both => AdaptationRule::Paper,
        ControllerMode::WeightsAuthors => match configured {
            a @ AdaptationRule::Authors { .. } => a,
            _ => AdaptationRule::authors(),
        },
    }
}

/// The body backend of a running controller.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub enum BodyBackend {
    /// The whole-body controller of `wbc-qp`.
    Wbc(Box<Wbc>),
    /// The joint PD hold; holds its command in the WBC's output form, so that one low-level
    /// PD ([`WbcOutput::joint_torque`]) serves both backends.
    JointPdHold(Box<WbcOutput>),
}

impl BodyBackend {
    /// Builds the backend chosen by `settings` for `model` and `spec` in `mode`.
    ///
    /// # Errors
    /// [`ControlError::Wbc`] for bad whole-body controller settings or spec.
    pub fn new(
        model: &Model,
        spec: &RobotSpec,
        settings: &BodySettings,
        mode: ControllerMode,
    ) -> Result<Self, ControlError> {
        Ok(match settings {
            BodySettings::Wbc(ws) => {
                let ws = WbcSettings {
                    adaptation: adaptation_rule(mode, ws.adaptation),
                    ..*ws
                };
                Self::Wbc(Box::new(Wbc::new(model.clone(), spec.clone(), ws)?))
            }
            BodySettings::JointPdHold => {
                let (na, nf) = (spec.actuated.len(), spec.feet.len());
                Self::JointPdHold(Box::new(WbcOutput::zeros(na, model.nv, nf)))
            }
        })
    }

    /// Clears the whole-body controller's carried swing-leg CoM offset
    /// ([`wbc_qp::Wbc::clear_com_offset`]); nothing for the joint PD hold.
    pub fn clear_com_offset(&mut self) {
        if let Self::Wbc(w) = self {
            w.clear_com_offset();
        }
    }

    /// The whole-body controller, if that is the backend.
    #[must_use]
    pub fn wbc(&self) -> Option<&Wbc> {
        match self {
            Self::Wbc(w) => Some(w),
            Self::JointPdHold(_) => None,
        }
    }

    /// Computes the command of `req` at the measured `q`, `v` (allocation-free): fills `out`
    /// and returns the backend's output, whose [`WbcOutput::joint_torque`] gives the torques.
    ///
    /// # Errors
    /// [`ControlError::Wbc`] for a request the whole-body controller rejects (sizes,
    /// non-finite values, a contact value out of range).
    pub(crate) fn compute(
        &mut self,
        q: &DVector<f64>,
        v: &DVector<f64>,
        req: &BodyRequest,
        out: &mut BodyOutput,
    ) -> Result<&WbcOutput, ControlError> {
        match self {
            Self::Wbc(wbc) => {
                for (k, w) in req.external_wrench.iter().enumerate() {
                    wbc.set_external_wrench(k, *w)?;
                }
                let input = WbcInput {
                    q,
                    v,
                    contacts: &req.feet,
                    com: req.com,
                    base_orientation: req.base_orientation,
                    swing: req.swing,
                    posture: Some(&req.posture_goal),
                };
                let o = wbc.compute(&input)?;
                out.tau_ff.copy_from(&o.tau_ff);
                out.q_des.copy_from(&o.q_des);
                out.qdot_des.copy_from(&o.qdot_des);
                for ((w, f), c) in out.weights.iter_mut().zip(&o.report.weights).zip(&req.feet) {
                    *w = c.stance.then_some(FootWeights {
                        tangential: f.w_f[0],
                        normal: f.w_f[2],
                    });
                }
                let applied = o.report.status.is_applied();
                for ((r, f), c) in out
                    .reactions
                    .iter_mut()
                    .zip(&o.report.reaction)
                    .zip(&req.feet)
                {
                    *r = (c.stance && applied).then_some(*f);
                }
                out.status = Some(o.report.status);
                out.fallback = !o.report.status.is_applied();
                Ok(o)
            }
            Self::JointPdHold(o) => {
                o.tau_ff.fill(0.0);
                o.q_des.copy_from(&req.joint_hold);
                o.qdot_des.fill(0.0);
                out.tau_ff.fill(0.0);
                out.q_des.copy_from(&req.joint_hold);
                out.qdot_des.fill(0.0);
                out.weights.iter_mut().for_each(|w| *w = None);
                out.reactions.iter_mut().for_each(|r| *r = None);
                out.status = None;
                out.fallback = false;
                Ok(o)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn modes_map_to_the_adaptation_rules() {
        let paper = AdaptationRule::Paper;
        assert_eq!(
            adaptation_rule(ControllerMode::None, paper),
            AdaptationRule::Off
        );
        assert_eq!(
            adaptation_rule(ControllerMode::Estimation, paper),
            AdaptationRule::Off
        );
        assert_eq!(
            adaptation_rule(ControllerMode::Weights, AdaptationRule::Off),
            paper
        );
        assert_eq!(adaptation_rule(ControllerMode::Both, paper), paper);
        assert_eq!(
            adaptation_rule(ControllerMode::WeightsAuthors, paper),
            AdaptationRule::authors()
        );
        let capped = AdaptationRule::Authors { cap: 50.0 };
        assert_eq!(
            adaptation_rule(ControllerMode::WeightsAuthors, capped),
            capped
        );
    }
}
