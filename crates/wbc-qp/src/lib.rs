//! # wbc-qp
//!
//! The whole-body locomotion controller of Lee et al. 2022 (section 2.2), extended to magnetic
//! climbing: a kinematic task hierarchy (eqs. 2-3), a dynamic QP (eq. 4) over the joint
//! acceleration relaxation and the stance pads' reaction wrenches `F_r = F_c + F_m`, the
//! four-phase state machine of one step (section 2.2.4), a swing-foot trajectory generator,
//! and online QP-weight adaptation from the slippage rate (section 5, eq. 25).
//!
//! ```text
//!            q, v, contacts (mu, f_m, magnet, blend, alpha_s), CoM / base / swing / posture refs
//!              |
//!  kinematic   |  tasks: 1 contacts (6-D per stance pad)  2 CoM  3 base orientation
//!  level       |         4 swing foot (6-D)  5 joint posture          -> q_des, qd_des, qdd_des
//!              v
//!  dynamic     |  qdd_ref = qdd_des + kp (q_des - q) + kd (qd_des - qd)   (actuated joints)
//!  level       |  min dqdd' W_q dqdd + F_r' W_f F_r + xdd_c' W_x xdd_c
//!              |  s.t. passive dynamics rows, U (F_r - F_m) >= 0, |tau| <= tau_max
//!              v
//!            tau_ff, q_des, qd_des (actuated joints) + TickReport
//! ```
//!
//! | module | contents |
//! | --- | --- |
//! | [`goal`] | the goal configuration of a step by whole-body inverse kinematics ([`GoalIk`], the authors' goal planner) |
//! | [`hierarchy`] | eqs. 2-3 by an orthonormal null-space basis and pivoted QR (no SVD) |
//! | [`dynamics`] | eq. 4 reduced to `n_v - 6 + 3 n_c` variables (stance gimbal rows solved for the pad moments, base rows for the base acceleration; the swing legs' gimbal rows stay equalities), dense solve |
//! | [`contact`] | per-foot input, phase blends of the weights, eq. 25 |
//! | [`phase`] | the four phases, the authors' cosine blends, early touchdown, the seating wait |
//! | [`swing`] | swing-foot trajectory: two Hermite pieces through a raised mid point |
//! | [`settings`] | weights, gains, limits, friction model, adaptation rule |
//! | [`wbc`] | [`Wbc::compute`], one tick |
//!
//! Frames: stance wrenches, Jacobians and contact accelerations are in each foot frame `F_k`
//! (`[linear; angular]`, z along the pad normal into the robot, as the paper's "local body
//! frame"); CoM, base and swing references are in the world frame `W`. Units SI. See
//! `docs/wbc.md` for every equation, the differences between the paper and the authors'
//! code, the reduced sizes and the measured tick.
//!
//! One tick needs no allocation (pyramid friction model), and bad input is a [`WbcError`];
//! a QP without usable solution is a documented fallback ([`TickStatus::Fallback`]), never NaN.
//!
//! ```
//! use magneto_model::{Model, RobotSpec};
//! use wbc_qp::{CoMReference, FootContact, Wbc, WbcInput, WbcSettings};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/magneto.urdf");
//! let model = Model::from_urdf_file(path)?;
//! let spec = RobotSpec::magneto(&model)?;
//! let mut q = magneto_model::neutral(&model);
//! q[2] = 0.3;
//! let v = nalgebra::DVector::zeros(model.nv);
//! let mut wbc = Wbc::new(model, spec, WbcSettings::default())?;
//! let contacts = vec![FootContact::stance(0.5, 70.0); wbc.n_feet()];
//! let input = WbcInput {
//!     q: &q,
//!     v: &v,
//!     contacts: &contacts,
//!     com: CoMReference::hold(nalgebra::Vector3::new(0.0, 0.0, 0.3)),
//!     base_orientation: nalgebra::UnitQuaternion::identity(),
//!     swing: None,
//!     posture: None,
//! };
//! let out = wbc.compute(&input)?;
//! assert_eq!(out.tau_ff.len(), 12);
//! assert!(out.tau_ff.iter().all(|t| t.is_finite() && t.abs() <= 5.0));
//! # Ok(())
//! # }
//! ```
#![warn(missing_docs)]

mod cone_qp;
pub mod contact;
pub mod dynamics;
pub mod error;
pub mod goal;
pub mod hierarchy;
pub mod phase;
pub mod settings;
pub mod swing;
pub mod wbc;

pub use contact::{FootContact, FootWeights, adaptation_factor, capacity_weights, foot_weights};
pub use dynamics::ROWS_PER_PAD;
pub use error::WbcError;
pub use goal::{BaseMotion, GoalIk, GoalSettings, GoalStatus};
pub use hierarchy::{BlockColumns, TaskHierarchy, TaskOutcome};
pub use phase::{
    EarlyTouchdown, MagnetRelease, PhaseDurations, PhaseEvent, RollYield, Seating, StepPhase,
    StepTimer, cosine_blend, smooth_step,
};
pub use settings::{
    AdaptationRule, ContactsNotHeldPolicy, FrictionModel, QpWeights, SwingLegCom, WbcSettings,
};
pub use swing::{Landing, RimFollow, SwingReference, SwingTrajectory};
pub use wbc::{CoMReference, FallbackReason, TickReport, TickStatus, Wbc, WbcInput, WbcOutput};
