//! The composed controller: kinematic hierarchy (eqs. 2-3), then the reduced dynamic QP
//! (eq. 4) with the phase blends and the slip-adapted weights (eq. 25), one call per tick.

// `!(x > y)` is used on purpose: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// Monogram names (`R_WB`, `X_WF`, `p_WG`), docs/conventions.md.
#![allow(non_snake_case)]

use climb_core::qp::{QpConstraint, QpProblem, QpStatus};
use climb_core::spatial::log3;
use magneto_model::{
    Data, Model, ReferenceFrame, RobotSpec, centroidal_map_bias_at_kinematics, crba_at_placements,
    forward_kinematics_acceleration, frame_acceleration, frame_jacobian, integrate,
    jacobian_center_of_mass_at_placements, nonlinear_effects_at_placements,
    subtree_center_of_mass_at_placements,
};
use nalgebra::{DMatrix, DVector, Matrix6xX, UnitQuaternion, Vector3};

use crate::contact::{FootContact, FootWeights, capacity_weights, foot_weights};
use crate::dynamics::{DynFailure, DynamicLevel, PadData};
use crate::error::{WbcError, check_slice};
use crate::hierarchy::{BlockColumns, TaskHierarchy, TaskOutcome};
use crate::settings::{ContactsNotHeldPolicy, FrictionModel, SwingLegCom, WbcSettings};
use crate::swing::SwingReference;

/// The CoM reference of one tick (world frame `W`): the planner's trajectory at `t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoMReference {
    /// Desired CoM position `p_WG`, m.
    pub position: Vector3<f64>,
    /// Desired CoM velocity, m/s.
    pub velocity: Vector3<f64>,
    /// Desired CoM acceleration, m/s^2.
    pub acceleration: Vector3<f64>,
}

impl CoMReference {
    /// A CoM held at rest at `position`.
    #[must_use]
    pub fn hold(position: Vector3<f64>) -> Self {
        Self {
            position,
            velocity: Vector3::zeros(),
            acceleration: Vector3::zeros(),
        }
    }
}

/// Everything the controller reads in one tick.
#[derive(Debug, Clone, Copy)]
pub struct WbcInput<'a> {
    /// Configuration `q` (`nq`, free-flyer `[p_WB; quat_WB xyzw; joints]`).
    pub q: &'a DVector<f64>,
    /// Velocity `v` (`nv`, base twist in `B`, then joint rates).
    pub v: &'a DVector<f64>,
    /// One entry per spec foot, in spec order.
    pub contacts: &'a [FootContact],
    /// CoM task reference (task 2).
    pub com: CoMReference,
    /// Desired base orientation `R_WB` (task 3).
    pub base_orientation: UnitQuaternion<f64>,
    /// Swing-foot reference (task 4); its foot must not be in stance.
    pub swing: Option<SwingReference>,
    /// Joint posture goal of the actuated joints (task 5; spec actuated order, rad); `None`
    /// holds the current posture.
    pub posture: Option<&'a DVector<f64>>,
}

/// Why a tick fell back to the safe command.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum FallbackReason {
    /// The QP's constraints have no common point under the believed parameters.
    Infeasible {
        /// The constraint the dense solver could not satisfy.
        constraint: QpConstraint,
        /// By how much.
        violation: f64,
    },
    /// The QP hit its iteration limit.
    MaxIterations,
    /// The solver or the passive mass block failed numerically.
    NumericalError,
    /// The QP's solution lets a stance pad accelerate: under the believed `mu` / `f_m` no
    /// torque keeps every pad still (for example `mu = 0` everywhere on a slope, or a normal
    /// force limit below what the magnets demand).
    ContactsNotHeld {
        /// The pad (spec foot index).
        foot: usize,
        /// Its linear contact acceleration, m/s^2.
        acceleration: f64,
    },
}

/// Outcome of a tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TickStatus {
    /// The QP was solved and its torques are the command.
    Solved,
    /// The QP was solved and its torques are the command, but its solution lets a stance pad
    /// accelerate by more than [`WbcSettings::max_contact_acceleration`]
    /// ([`crate::ContactsNotHeldPolicy::BestEffort`]).
    ContactsNotHeld {
        /// The pad (spec foot index).
        foot: usize,
        /// Its linear contact acceleration, m/s^2.
        acceleration: f64,
    },
    /// The safe command: the last solved feed-forward torques (zero before the first solved
    /// tick) with the low-level PD holding the last solved joint targets (the current joints
    /// before the first solved tick) at zero desired velocity.
    Fallback(FallbackReason),
}

impl TickStatus {
    /// `true` when the QP's torques are the command ([`TickStatus::Solved`] or
    /// [`TickStatus::ContactsNotHeld`]).
    #[must_use]
    pub fn is_applied(&self) -> bool {
        !matches!(self, TickStatus::Fallback(_))
    }
}

/// Per-tick report, preallocated in [`WbcOutput`].
#[derive(Debug, Clone, PartialEq)]
pub struct TickReport {
    /// Solved or fallback.
    pub status: TickStatus,
    /// Active-set changes of the dense QP solver.
    pub qp_iterations: usize,
    /// Stance pads in the QP.
    pub n_contacts: usize,
    /// QP variables, equality rows and inequality rows this tick.
    pub qp_size: (usize, usize, usize),
    /// Actuated joints whose QP torque was clamped to the limit (rounding-level excess
    /// included).
    pub clamped: usize,
    /// Largest residual of the passive-coordinate dynamics rows at the solution (N or N m).
    pub dynamics_residual: f64,
    /// Per foot: the QP reaction wrench `F_r` (foot frame, `[force N; torque N m]`); zero for
    /// feet not in stance.
    pub reaction: Vec<[f64; 6]>,
    /// Per foot: the contact acceleration `xdd_c` of the solution (foot frame).
    pub contact_acceleration: Vec<[f64; 6]>,
    /// Per foot: the weights used (after blends and eq. 25).
    pub weights: Vec<FootWeights>,
    /// Per task of the hierarchy (contacts, CoM, base orientation, swing-foot position,
    /// swing-foot orientation, posture): rank, dropped rows and null space left; zero for tasks
    /// not pushed.
    pub tasks: [TaskOutcome; 6],
    /// Commanded generalized acceleration `qdd = qdd_ref + dqdd` (`nv`).
    pub qdd: DVector<f64>,
    /// The swing leg's CoM shift `s` the CoM task subtracts from `p_G` this tick (world axes,
    /// m; zero unless [`crate::SwingLegCom::Carried`]).
    pub com_offset: Vector3<f64>,
    /// Stance-leg passive joints the joint-limit task pushed back this tick
    /// ([`crate::WbcSettings::passive_limit_margin`]).
    pub limit_rows: usize,
    /// The joint-limit task's outcome in the hierarchy (between the contacts and the CoM;
    /// zero when it was not pushed): a rank below [`TickReport::limit_rows`] means some of those
    /// joints could not be moved without disturbing the contacts.
    pub limit_task: TaskOutcome,
}

/// The controller's command (actuated joints in spec order).
#[derive(Debug, Clone, PartialEq)]
pub struct WbcOutput {
    /// Feed-forward torques, N m, clamped to the torque limit.
    pub tau_ff: DVector<f64>,
    /// Desired joint positions for the low-level PD, rad.
    pub q_des: DVector<f64>,
    /// Desired joint velocities, rad/s.
    pub qdot_des: DVector<f64>,
    /// What happened.
    pub report: TickReport,
}

impl WbcOutput {
    /// A zeroed output for `na` actuated joints, `nv` velocity coordinates and `nf` feet
    /// (status `Solved`, no contacts): the preallocated value a controller overwrites each
    /// tick, and the output of a backend that does no whole-body control.
    #[must_use]
    pub fn zeros(na: usize, nv: usize, nf: usize) -> Self {
        Self {
            tau_ff: DVector::zeros(na),
            q_des: DVector::zeros(na),
            qdot_des: DVector::zeros(na),
            report: TickReport {
                status: TickStatus::Solved,
                qp_iterations: 0,
                n_contacts: 0,
                qp_size: (0, 0, 0),
                clamped: 0,
                dynamics_residual: 0.0,
                reaction: vec![[0.0; 6]; nf],
                contact_acceleration: vec![[0.0; 6]; nf],
                weights: vec![FootWeights::default(); nf],
                tasks: [TaskOutcome::default(); 6],
                qdd: DVector::zeros(nv),
                com_offset: Vector3::zeros(),
                limit_rows: 0,
                limit_task: TaskOutcome::default(),
            },
        }
    }

    /// The torque a joint-level PD applies on top of the feed-forward (the authors' simulator,
    /// PAPER-NOTES 5): `tau = clamp(tau_ff + kp (q_des - q) + kd (qd_des - qd), +-limit)`, with
    /// `q_act`, `v_act` the actuated joints' positions and rates (spec order). Returns the
    /// number of clamped joints.
    ///
    /// # Panics
    /// If a length differs from the number of actuated joints (a caller bug).
    pub fn joint_torque(
        &self,
        q_act: &[f64],
        v_act: &[f64],
        kp: f64,
        kd: f64,
        limit: f64,
        tau: &mut [f64],
    ) -> usize {
        let n = self.tau_ff.len();
        assert!(
            q_act.len() == n && v_act.len() == n && tau.len() == n,
            "joint_torque sizes"
        );
        let mut clamped = 0;
        for k in 0..n {
            let t = self.tau_ff[k]
                + kp * (self.q_des[k] - q_act[k])
                + kd * (self.qdot_des[k] - v_act[k]);
            let c = t.clamp(-limit, limit);
            if c != t {
                clamped += 1;
            }
            tau[k] = if c.is_finite() { c } else { 0.0 };
        }
        clamped
    }
}

/// The whole-body controller (see the crate documentation).
#[derive(Debug, Clone)]
pub struct Wbc {
    model: Model,
    spec: RobotSpec,
    settings: WbcSettings,
    data: Data,
    nf: usize,
    act_q: Vec<usize>,
    act_v: Vec<usize>,
    /// Per joint of `spec.passive`: a foot frame hangs on it (its spring is
    /// `WbcSettings::pad_yaw_stiffness` when set).
    passive_carries_foot: Vec<bool>,
    hierarchy: TaskHierarchy,
    /// Velocity columns of the joints that carry more than one foot (the floating base's 6):
    /// the contact task's shared columns.
    shared_cols: Vec<usize>,
    /// Per foot, the velocity columns of the joints that carry it and no other foot (its
    /// leg): a stance pad's own columns in the contact task's block structure.
    leg_cols: Vec<Vec<usize>>,
    /// Per tick: the stance pads' leg columns in stance order (the contact task's own
    /// columns).
    own_cols: Vec<usize>,
    dynamic: DynamicLevel,
    // Per-tick scratch.
    foot_jac: Vec<Matrix6xX<f64>>,
    foot_bias: Vec<[f64; 6]>,
    jt: DMatrix<f64>,
    e_pos: Vec<f64>,
    e_vel: Vec<f64>,
    e_acc: Vec<f64>,
    dq: DVector<f64>,
    q_des_full: DVector<f64>,
    qdd_ref: DVector<f64>,
    pads: Vec<PadData>,
    stance_feet: Vec<usize>,
    /// Velocity indices of the passive joints no stance pad supports (this tick).
    unsupported: Vec<usize>,
    /// Per velocity index: the largest contact blend of the stance pads a passive joint
    /// carries (0 when none).
    passive_blend: Vec<f64>,
    weights: Vec<FootWeights>,
    /// Per foot: the net normal reaction `F_r,z` of the last tick's QP solution (foot frame,
    /// N; 0 out of the contact set, after a fallback and after [`Wbc::reset`]), for
    /// [`crate::QpWeights::capacity_normalised`].
    last_normal_reaction: Vec<f64>,
    /// Scratch of `max(6 n_feet, n_a)` and of `n_v` for the outputs.
    scratch: Vec<f64>,
    scratch_nv: Vec<f64>,
    last_tau: DVector<f64>,
    last_q_des: DVector<f64>,
    have_solution: bool,
    last_nc: Option<usize>,
    output: WbcOutput,
    /// Per foot: its leg's first joint (the subtree that carries that foot alone) and the
    /// leg's mass, kg; `None` when the foot hangs on a shared joint or the leg has no mass.
    leg_root: Vec<Option<(usize, f64)>>,
    /// [`SwingLegCom::Carried`]: the swinging foot and its leg's CoM in the base frame at the
    /// swing's first tick.
    carry: Option<(usize, Vector3<f64>)>,
    /// The CoM offset frozen before the current swing (world, m).
    com_offset_frozen: Vector3<f64>,
    /// The CoM offset of the last tick (world, m).
    com_offset: Vector3<f64>,
    /// Per foot: a known wrench on the pad while it is out of the contact set
    /// ([`Wbc::set_external_wrench`]).
    external: Vec<Option<[f64; 6]>>,
    ext_jac: Matrix6xX<f64>,
}

impl Wbc {
    /// A controller for `model` (free-flyer root) and `spec`'s feet and actuated joints; every
    /// buffer is allocated here.
    ///
    /// # Errors
    /// [`WbcError::InvalidParameter`] for bad settings; [`WbcError::InvalidSpec`] when the spec
    /// has no feet or no actuated joints.
    pub fn new(model: Model, spec: RobotSpec, settings: WbcSettings) -> Result<Self, WbcError> {
        settings.validate()?;
        if spec.feet.is_empty() {
            return Err(WbcError::InvalidSpec {
                reason: "the robot spec has no feet".into(),
            });
        }
        if spec.actuated.is_empty() {
            return Err(WbcError::InvalidSpec {
                reason: "the robot spec has no actuated joints".into(),
            });
        }
        if let Some(f) = spec.feet.iter().find(|f| f.frame >= model.frames.len()) {
            return Err(WbcError::InvalidSpec {
                reason: format!("foot `{}` names frame #{} the model lacks", f.name, f.frame),
            });
        }
        let nv = model.nv;
        let nf = spec.feet.len();
        let act_v = spec.actuated_v_indices(&model);
        let act_q = spec
            .actuated
            .iter()
            .map(|&j| model.joints[j].idx_q)
            .collect::<Vec<_>>();
        let mut passive: Vec<usize> = (0..6).collect();
        passive.extend(spec.passive_v_indices(&model));
        let na = act_v.len();
        let max_rows = (6 * nf).max(na).max(6);
        let data = Data::new(&model);
        let damping = model.damping.clone();
        let foot_rows = gimbal_rows(&model, &spec);
        let dynamic = DynamicLevel::new(nv, passive, act_v.clone(), foot_rows, damping);
        let output = WbcOutput::zeros(na, nv, nf);
        let (shared_cols, leg_cols) = leg_columns(&model, &spec);
        let leg_root = (0..nf).map(|k| leg_root_of(&model, &spec, k)).collect();
        Ok(Self {
            last_normal_reaction: vec![0.0; nf],
            leg_root,
            carry: None,
            com_offset_frozen: Vector3::zeros(),
            com_offset: Vector3::zeros(),
            external: vec![None; nf],
            ext_jac: Matrix6xX::zeros(nv),
            hierarchy: TaskHierarchy::new(nv, max_rows, settings.task_rank_tolerance),
            own_cols: Vec::with_capacity(nv),
            shared_cols,
            leg_cols,
            foot_jac: vec![Matrix6xX::zeros(nv); nf],
            foot_bias: vec![[0.0; 6]; nf],
            jt: DMatrix::zeros(max_rows, nv),
            e_pos: vec![0.0; max_rows],
            e_vel: vec![0.0; max_rows],
            e_acc: vec![0.0; max_rows],
            dq: DVector::zeros(nv),
            q_des_full: DVector::zeros(model.nq),
            qdd_ref: DVector::zeros(nv),
            pads: Vec::with_capacity(nf),
            stance_feet: Vec::with_capacity(nf),
            unsupported: Vec::with_capacity(nv),
            passive_blend: vec![0.0; nv],
            weights: vec![FootWeights::default(); nf],
            scratch: vec![0.0; (6 * nf).max(na)],
            scratch_nv: vec![0.0; nv],
            last_tau: DVector::zeros(na),
            last_q_des: DVector::zeros(na),
            have_solution: false,
            last_nc: None,
            output,
            data,
            nf,
            act_q,
            act_v,
            passive_carries_foot: spec.passive_carries_foot(&model),
            dynamic,
            model,
            spec,
            settings,
        })
    }

    /// The model.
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
    pub fn settings(&self) -> &WbcSettings {
        &self.settings
    }

    /// Replaces the settings (weights, gains, adaptation rule...) at run time.
    ///
    /// # Errors
    /// As [`WbcSettings::validate`]; a changed rank tolerance takes effect at once.
    pub fn set_settings(&mut self, settings: WbcSettings) -> Result<(), WbcError> {
        settings.validate()?;
        if settings.task_rank_tolerance != self.settings.task_rank_tolerance {
            let nv = self.model.nv;
            let rows = self.jt.nrows();
            self.hierarchy = TaskHierarchy::new(nv, rows, settings.task_rank_tolerance);
        }
        self.settings = settings;
        Ok(())
    }

    /// Foot index by name.
    ///
    /// # Errors
    /// [`WbcError::UnknownFoot`].
    pub fn foot_index(&self, name: &str) -> Result<usize, WbcError> {
        self.spec
            .feet
            .iter()
            .position(|f| f.name == name)
            .ok_or_else(|| WbcError::UnknownFoot { name: name.into() })
    }

    /// Number of feet.
    #[must_use]
    pub fn n_feet(&self) -> usize {
        self.nf
    }

    /// The output of the last tick.
    #[must_use]
    pub fn output(&self) -> &WbcOutput {
        &self.output
    }

    /// The kinematic level's position increment `dq` of the last tick (`nv`, the tangent of
    /// `q_des = q (+) dq`; base part in the base frame), for diagnostics and tests.
    #[must_use]
    pub fn kinematic_increment(&self) -> &DVector<f64> {
        &self.dq
    }

    /// The QP the dense solver solved in the last tick with `n_c` stance pads and its solution
    /// (for cross-checks against another solver): the reduced QP over `z` of `docs/wbc.md`
    /// section 2 when the tick used it, else the unreduced one over `y = [dqdd; F_r]`. Its
    /// size is [`TickReport::qp_size`].
    #[must_use]
    pub fn last_qp(&self, n_c: usize) -> Option<(&QpProblem, &DVector<f64>)> {
        self.dynamic.spaces.get(n_c).map(|s| s.solved_qp())
    }

    /// The unreduced QP over `y = [dqdd; F_r]` (`n_v + 6 n_c` variables, the `n_p` passive
    /// rows as equalities; `docs/wbc.md` section 2) of the last tick, assembled from that
    /// tick's data, with the tick's solution `y` (recovered from the reduced solution when the
    /// reduced QP was solved). For cross-checks of the reduction; `None` before the first tick
    /// or with [`FrictionModel::SecondOrderCone`]. Not allocation-free on its first call.
    pub fn last_unreduced_qp(&mut self) -> Option<(&QpProblem, &DVector<f64>)> {
        let nc = self.last_nc?;
        if self.settings.friction != FrictionModel::Pyramid {
            return None;
        }
        let st = self.settings;
        self.dynamic.assemble(
            &self.data.M,
            &self.qdd_ref,
            &self.pads,
            st.pad_half_size,
            st.torque_limit,
        );
        let sp = &self.dynamic.spaces[nc];
        Some((&sp.problem, &sp.y))
    }

    /// Number of stance pads of the last tick.
    #[must_use]
    pub fn last_contact_count(&self) -> Option<usize> {
        self.last_nc
    }

    /// Forgets the last solved command (the fallback then starts from zero torques) and the
    /// QP warm starts.
    pub fn reset(&mut self) {
        self.have_solution = false;
        self.last_tau.fill(0.0);
        self.last_normal_reaction.fill(0.0);
        for s in &mut self.dynamic.spaces {
            s.solver.reset();
        }
    }

    /// The swing leg's CoM shift the CoM task subtracted from `p_G` in the last tick
    /// ([`SwingLegCom::Carried`]; world axes, m): frozen at its last value once the swing
    /// ends. A caller that plans the next step from the measured CoM clears it first
    /// ([`Wbc::clear_com_offset`]); one that keeps planning from its own last goal adds it.
    #[must_use]
    pub fn com_offset(&self) -> Vector3<f64> {
        self.com_offset
    }

    /// Sets the CoM offset of [`SwingLegCom::Carried`] to zero (a step planned from the
    /// measured CoM starts here). A swing in progress restarts its shift from the current
    /// state.
    pub fn clear_com_offset(&mut self) {
        self.carry = None;
        self.com_offset_frozen = Vector3::zeros();
        self.com_offset = Vector3::zeros();
    }

    /// Sets (or with `None` clears) a known wrench `w = [force N; torque N m]` on foot `k`'s
    /// pad, at the pad centre in the foot frame `F`, that acts on the robot while the foot is
    /// out of the contact set (`stance == false`): for example the F/T reading of a landed
    /// pad that touches on its rim and rolls under its magnet, whose wrench the contact model
    /// cannot represent. The dynamics rows then include `J_F^T w`. Ignored while the foot is
    /// in stance; kept until changed.
    ///
    /// # Errors
    /// [`WbcError::UnknownFoot`] for a foot index the spec lacks; [`WbcError::NonFinite`] for a
    /// non-finite component.
    pub fn set_external_wrench(&mut self, k: usize, w: Option<[f64; 6]>) -> Result<(), WbcError> {
        if k >= self.nf {
            return Err(WbcError::UnknownFoot {
                name: format!("#{k}"),
            });
        }
        if let Some(w) = w {
            if let Some(index) = w.iter().position(|x| !x.is_finite()) {
                return Err(WbcError::NonFinite {
                    what: "external_wrench",
                    index,
                });
            }
        }
        self.external[k] = w;
        Ok(())
    }

    fn validate_input(&self, input: &WbcInput<'_>) -> Result<(), WbcError> {
        let m = &self.model;
        check_slice("q", input.q.as_slice(), m.nq)?;
        check_slice("v", input.v.as_slice(), m.nv)?;
        if input.contacts.len() != self.nf {
            return Err(WbcError::DimensionMismatch {
                what: "contacts (one per foot)",
                expected: self.nf,
                got: input.contacts.len(),
            });
        }
        for (k, c) in input.contacts.iter().enumerate() {
            c.validate(k)?;
        }
        let c = &input.com;
        for (what, v) in [
            ("com.position", &c.position),
            ("com.velocity", &c.velocity),
            ("com.acceleration", &c.acceleration),
        ] {
            check_slice(what, v.as_slice(), 3)?;
        }
        let bq = input.base_orientation.coords;
        check_slice("base_orientation", bq.as_slice(), 4)?;
        if let Some(s) = &input.swing {
            if s.foot >= self.nf {
                return Err(WbcError::UnknownFoot {
                    name: format!("#{}", s.foot),
                });
            }
            if input.contacts[s.foot].stance {
                return Err(WbcError::InvalidParameter {
                    name: format!("swing.foot (#{})", s.foot),
                    value: s.foot as f64,
                    reason: "the swing foot must not be in stance",
                });
            }
            if !s.pose.is_finite() {
                return Err(WbcError::NonFinite {
                    what: "swing.pose",
                    index: 0,
                });
            }
            for (what, v) in [
                ("swing.linear_velocity", &s.linear_velocity),
                ("swing.angular_velocity", &s.angular_velocity),
                ("swing.linear_acceleration", &s.linear_acceleration),
                ("swing.angular_acceleration", &s.angular_acceleration),
            ] {
                check_slice(what, v.as_slice(), 3)?;
            }
        }
        if let Some(p) = input.posture {
            check_slice("posture", p.as_slice(), self.act_v.len())?;
        }
        Ok(())
    }

    /// One controller tick (section 2.2): the kinematic hierarchy (contacts, CoM, base
    /// orientation, swing foot, posture), `qdd_ref = qdd_des + kp (q_des - q) + kd (qd_des -
    /// qd)` on the actuated joints, the weights of eq. 25, and the reduced QP of eq. 4. A QP
    /// without usable solution gives the documented fallback ([`TickStatus::Fallback`]), never
    /// an error and never NaN.
    ///
    /// Allocation-free with [`FrictionModel::Pyramid`].
    ///
    /// # Errors
    /// Bad input only: [`WbcError::DimensionMismatch`], [`WbcError::NonFinite`],
    /// [`WbcError::InvalidParameter`] (a contact value out of range, a stance swing foot),
    /// [`WbcError::UnknownFoot`], [`WbcError::Model`].
    pub fn compute(&mut self, input: &WbcInput<'_>) -> Result<&WbcOutput, WbcError> {
        self.validate_input(input)?;
        let (q, v) = (input.q, input.v);
        let nv = self.model.nv;
        let na = self.act_v.len();
        let st = self.settings;
        // --- Kinematics: bias accelerations (qdd = 0), foot Jacobians and biases.
        self.qdd_ref.fill(0.0);
        forward_kinematics_acceleration(&self.model, &mut self.data, q, v, &self.qdd_ref)?;
        self.stance_feet.clear();
        for k in 0..self.nf {
            let frame = self.spec.feet[k].frame;
            let stance = input.contacts[k].stance;
            let swing = input.swing.is_some_and(|s| s.foot == k);
            if stance {
                self.stance_feet.push(k);
                frame_jacobian(
                    &self.model,
                    &self.data,
                    frame,
                    ReferenceFrame::Local,
                    &mut self.foot_jac[k],
                )?;
                let a = frame_acceleration(&self.model, &self.data, frame, ReferenceFrame::Local);
                self.foot_bias[k].copy_from_slice(a.to_vector().as_slice());
            } else if swing {
                frame_jacobian(
                    &self.model,
                    &self.data,
                    frame,
                    ReferenceFrame::LocalWorldAligned,
                    &mut self.foot_jac[k],
                )?;
                let a = frame_acceleration(
                    &self.model,
                    &self.data,
                    frame,
                    ReferenceFrame::LocalWorldAligned,
                );
                self.foot_bias[k].copy_from_slice(a.to_vector().as_slice());
            }
        }
        // Passive joints that no firm stance pad supports (the swing leg's gimbals): neither
        // actuated nor held by a contact, so no task may command them (their Jacobian columns
        // are zeroed when no stance pad supports them at all) and the QP weights their
        // relaxation by the largest contact blend of the pads they carry (low when released).
        self.unsupported.clear();
        for &j in &self.spec.passive {
            let mut blend: f64 = 0.0;
            let mut supported = false;
            for &k in &self.stance_feet {
                let parent = self.model.frames[self.spec.feet[k].frame].parent;
                if j <= parent && parent < self.model.subtree_end[j] {
                    supported = true;
                    blend = blend.max(input.contacts[k].blend);
                }
            }
            let iv = self.model.joints[j].idx_v;
            self.passive_blend[iv] = blend;
            if !supported {
                self.unsupported.push(iv);
            }
        }
        let X_WB = self.data.oMi[0];
        let swing_pose = input
            .swing
            .map(|s| self.data.oMf[self.spec.feet[s.foot].frame]);
        // The placements, velocities and bias accelerations of the pass above serve every
        // later algorithm of the tick (`q` and `v` do not change within it).
        let com_bias =
            centroidal_map_bias_at_kinematics(&self.model, &mut self.data)?.linear / self.data.mass;
        jacobian_center_of_mass_at_placements(&self.model, &mut self.data)?;
        let p_WG = self.data.com;
        // The swing leg's CoM shift (SwingLegCom::Carried).
        let carried = match (
            st.swing_leg_com,
            input.swing.map(|s| (s.foot, self.leg_root[s.foot])),
        ) {
            (SwingLegCom::Carried, Some((k, Some((top, m_leg))))) => {
                let c_leg = subtree_center_of_mass_at_placements(&self.model, &self.data, top)?;
                let c0 = match self.carry {
                    Some((f, c0)) if f == k => c0,
                    _ => {
                        let c0 = X_WB.inv_act_point(&c_leg);
                        self.com_offset_frozen = self.com_offset;
                        self.carry = Some((k, c0));
                        c0
                    }
                };
                let c_fixed = X_WB.act_point(&c0);
                self.com_offset =
                    self.com_offset_frozen + m_leg / self.data.mass * (c_leg - c_fixed);
                Some(k)
            }
            _ => {
                self.carry = None;
                None
            }
        };
        // --- Kinematic level.
        let h = &mut self.hierarchy;
        h.reset();
        let mut tasks = [TaskOutcome::default(); 6];
        // 1. Contacts rigid (6-D per stance pad, foot frames): e = 0, xd = 0, xdd = 0.
        let nc = self.stance_feet.len();
        for (i, &k) in self.stance_feet.iter().enumerate() {
            copy_rows(&self.foot_jac[k], &mut self.jt, 6 * i);
            for r in 0..6 {
                self.e_pos[6 * i + r] = 0.0;
                self.e_vel[6 * i + r] = 0.0;
                self.e_acc[6 * i + r] = -self.foot_bias[k][r];
            }
        }
        let m6 = 6 * nc;
        // Each pad's rows touch only the base and its own leg: with 6 leg columns per stance
        // pad the task is pushed with that block structure (solved by block elimination when
        // every leg block is well conditioned, by the pivoted QR otherwise).
        self.own_cols.clear();
        let mut separable = true;
        for &k in &self.stance_feet {
            separable &= self.leg_cols[k].len() == 6;
            self.own_cols.extend_from_slice(&self.leg_cols[k]);
        }
        tasks[0] = if separable {
            let blocks = BlockColumns {
                shared: &self.shared_cols,
                own: &self.own_cols,
                block_rows: 6,
            };
            h.push_blocks(
                &self.jt,
                0,
                &blocks,
                &self.e_pos[..m6],
                &self.e_vel[..m6],
                &self.e_acc[..m6],
            )
        } else {
            h.push(
                &self.jt,
                0,
                m6,
                &self.e_pos[..m6],
                &self.e_vel[..m6],
                &self.e_acc[..m6],
            )
        };
        // 1b. Passive joints of the stance legs within a margin of a joint limit: back to the
        // margin (ours, `WbcSettings::passive_limit_margin`). A stance leg's gimbals follow the
        // base through the contact task, so this task moves the body.
        let mut limit_rows = 0;
        let mut limit_task = TaskOutcome::default();
        if let Some(margin) = st.passive_limit_margin {
            let rows = self.jt.nrows();
            zero_rows(&mut self.jt, rows.min(self.spec.passive.len()));
            let mut m = 0;
            for &j in &self.spec.passive {
                let jm = &self.model.joints[j];
                let (iq, iv) = (jm.idx_q, jm.idx_v);
                if self.unsupported.contains(&iv) || m >= rows {
                    continue;
                }
                let (lo, hi) = (
                    self.model.lower_position_limit[iq],
                    self.model.upper_position_limit[iq],
                );
                let target = if q[iq] > hi - margin {
                    hi - margin
                } else if q[iq] < lo + margin {
                    lo + margin
                } else {
                    continue;
                };
                self.jt[(m, iv)] = 1.0;
                self.e_pos[m] = target - q[iq];
                self.e_vel[m] = 0.0;
                self.e_acc[m] = 0.0;
                m += 1;
            }
            if m > 0 {
                limit_task = h.push(
                    &self.jt,
                    0,
                    m,
                    &self.e_pos[..m],
                    &self.e_vel[..m],
                    &self.e_acc[..m],
                );
            }
            limit_rows = m;
        }
        // 2. CoM (world).
        {
            let (ld, src) = (self.jt.nrows(), self.data.Jcom.as_slice());
            let dst = self.jt.as_mut_slice();
            for c in 0..nv {
                dst[c * ld..c * ld + 3].copy_from_slice(&src[c * 3..c * 3 + 3]);
            }
        }
        for r in 0..3 {
            self.e_pos[r] = input.com.position[r] - (p_WG[r] - self.com_offset[r]);
            self.e_vel[r] = input.com.velocity[r];
            self.e_acc[r] = input.com.acceleration[r] - com_bias[r];
            for &c in &self.unsupported {
                self.jt[(r, c)] = 0.0;
            }
            if let Some(k) = carried {
                for &c in &self.leg_cols[k] {
                    self.jt[(r, c)] = 0.0;
                }
            }
        }
        tasks[1] = h.push(
            &self.jt,
            0,
            3,
            &self.e_pos[..3],
            &self.e_vel[..3],
            &self.e_acc[..3],
        );
        // 3. Base orientation (world axes): omega_W = R_WB omega_B.
        let R_WB = X_WB.rotation;
        let e_ori =
            log3(&(input.base_orientation.to_rotation_matrix().into_inner() * R_WB.transpose()));
        zero_rows(&mut self.jt, 3);
        for r in 0..3 {
            for c in 0..3 {
                self.jt[(r, 3 + c)] = R_WB[(r, c)];
            }
            self.e_pos[r] = e_ori[r];
            self.e_vel[r] = 0.0;
            self.e_acc[r] = 0.0;
        }
        tasks[2] = h.push(
            &self.jt,
            0,
            3,
            &self.e_pos[..3],
            &self.e_vel[..3],
            &self.e_acc[..3],
        );
        // 4. Swing foot: position and orientation (world axes at the pad centre).
        if let (Some(s), Some(X_WF)) = (&input.swing, swing_pose) {
            let k = s.foot;
            // The free gimbals' share of the pad's motion, which their zeroed columns hide from
            // the task (`WbcSettings::swing_gimbal_feedforward`).
            let feedforward = st.swing_gimbal_feedforward && self.external[k].is_none();
            let e_p = s.pose.translation - X_WF.translation;
            let e_r = log3(&(s.pose.rotation * X_WF.rotation.transpose()));
            copy_rows(&self.foot_jac[k], &mut self.jt, 0);
            for r in 0..6 {
                let (e, vd, ad) = if r < 3 {
                    (e_p[r], s.linear_velocity[r], s.linear_acceleration[r])
                } else {
                    (
                        e_r[r - 3],
                        s.angular_velocity[r - 3],
                        s.angular_acceleration[r - 3],
                    )
                };
                self.e_pos[r] = e;
                self.e_vel[r] = vd;
                self.e_acc[r] = ad - self.foot_bias[k][r];
                for &c in &self.unsupported {
                    if feedforward {
                        self.e_vel[r] -= self.jt[(r, c)] * v[c];
                    }
                    self.jt[(r, c)] = 0.0;
                }
            }
            // Position first, then orientation, as the authors (a pivoted 6-D task could serve
            // orientation rows before position ones when the wrist is passive).
            tasks[3] = h.push(
                &self.jt,
                0,
                3,
                &self.e_pos[..3],
                &self.e_vel[..3],
                &self.e_acc[..3],
            );
            tasks[4] = h.push(
                &self.jt,
                3,
                3,
                &self.e_pos[3..6],
                &self.e_vel[3..6],
                &self.e_acc[3..6],
            );
        }
        // 5. Joint posture of the actuated joints.
        zero_rows(&mut self.jt, na);
        for (i, (&iv, &iq)) in self.act_v.iter().zip(&self.act_q).enumerate() {
            self.jt[(i, iv)] = 1.0;
            self.e_pos[i] = input.posture.map_or(0.0, |p| p[i] - q[iq]);
            self.e_vel[i] = 0.0;
            self.e_acc[i] = 0.0;
        }
        tasks[5] = h.push(
            &self.jt,
            0,
            na,
            &self.e_pos[..na],
            &self.e_vel[..na],
            &self.e_acc[..na],
        );
        // q_des = q (+) dq; qdd_ref = qdd_des + feedback on the actuated joints.
        self.dq.as_mut_slice().copy_from_slice(h.dq());
        integrate(&self.model, q, &self.dq, &mut self.q_des_full)?;
        self.qdd_ref.as_mut_slice().copy_from_slice(h.qdd());
        for &iv in &self.act_v {
            self.qdd_ref[iv] += st.kp * self.dq[iv] + st.kd * (h.qd()[iv] - v[iv]);
        }
        // --- Dynamics.
        crba_at_placements(&self.model, &mut self.data);
        let nle = nonlinear_effects_at_placements(&self.model, &mut self.data, v)?;
        for i in 0..nv {
            self.dynamic.b[i] = nle[i] + self.dynamic.damping[i] * v[i];
            self.dynamic.wq[i] = st.weights.qddot;
        }
        // Passive joints: the modelled spring; the unsupported ones get the low weight.
        for (&j, &carries_foot) in self.spec.passive.iter().zip(&self.passive_carries_foot) {
            let jm = &self.model.joints[j];
            let k = match st.pad_yaw_stiffness {
                Some(y) if carries_foot => y,
                _ => st.passive_stiffness,
            };
            self.dynamic.b[jm.idx_v] += k * q[jm.idx_q];
        }
        // Known loads on feet out of the contact set (a landed pad that has not seated):
        // `M qdd + b = S^T tau + J_c^T F_r + J_k^T w_k`, i.e. `b -= J_k^T w_k`.
        for k in 0..self.nf {
            let Some(w) = self.external[k] else { continue };
            if input.contacts[k].stance {
                continue;
            }
            frame_jacobian(
                &self.model,
                &self.data,
                self.spec.feet[k].frame,
                ReferenceFrame::Local,
                &mut self.ext_jac,
            )?;
            let js = self.ext_jac.as_slice();
            for i in 0..nv {
                let col = &js[6 * i..6 * i + 6];
                self.dynamic.b[i] -= col.iter().zip(&w).map(|(a, b)| a * b).sum::<f64>();
            }
        }
        for &j in &self.spec.passive {
            let iv = self.model.joints[j].idx_v;
            let w = &st.weights;
            // Geometric blend: the weight falls by decades as the pad is released.
            let b = self.passive_blend[iv];
            // The ends of the blend (`x^0 = 1`, `x^1 = x`; `pow` returns them to rounding)
            // without the two `pow` calls: most passive joints sit at one end.
            self.dynamic.wq[iv] = if b == 1.0 {
                w.qddot
            } else if b == 0.0 {
                w.qddot_unsupported_passive
            } else {
                w.qddot_unsupported_passive.powf(1.0 - b) * w.qddot.powf(b)
            };
        }
        foot_weights(
            &st.weights,
            st.adaptation,
            input.contacts,
            &mut self.weights,
        );
        if let Some(floor) = st.weights.capacity_normalised {
            capacity_weights(
                input.contacts,
                &self.last_normal_reaction,
                floor,
                &mut self.weights,
            );
        }
        self.pads.clear();
        {
            let sp = &mut self.dynamic.spaces[nc];
            for (i, &k) in self.stance_feet.iter().enumerate() {
                let c = &input.contacts[k];
                self.pads.push(PadData {
                    mu: c.mu,
                    pull: c.pull(),
                    max_normal: c.max_normal_force(&st),
                    weights: self.weights[k],
                });
                copy_rows(&self.foot_jac[k], &mut sp.jc, 6 * i);
                for r in 0..6 {
                    sp.jdv[6 * i + r] = self.foot_bias[k][r];
                }
            }
        }
        let result = match st.friction {
            FrictionModel::Pyramid => self.dynamic.solve(
                &self.data.M,
                &self.qdd_ref,
                &self.pads,
                &self.stance_feet,
                st.pad_half_size,
                st.torque_limit,
            ),
            FrictionModel::SecondOrderCone => crate::cone_qp::solve_cone(
                &mut self.dynamic,
                &self.data.M,
                &self.qdd_ref,
                &self.pads,
                st.pad_half_size,
                st.torque_limit,
            ),
        };
        self.last_nc = Some(nc);
        // --- Outputs.
        let out = &mut self.output;
        let rep = &mut out.report;
        rep.tasks = tasks;
        rep.n_contacts = nc;
        let sp = &self.dynamic.spaces[nc];
        let solved = sp.solved_qp().0;
        rep.qp_size = (solved.n(), solved.n_eq(), solved.n_in());
        rep.weights.copy_from_slice(&self.weights);
        for k in 0..self.nf {
            rep.reaction[k] = [0.0; 6];
            rep.contact_acceleration[k] = [0.0; 6];
        }
        let mut status = match result {
            Ok(it) => {
                rep.qp_iterations = it;
                TickStatus::Solved
            }
            Err(DynFailure::Qp(QpStatus::Infeasible {
                constraint,
                violation,
            })) => TickStatus::Fallback(FallbackReason::Infeasible {
                constraint,
                violation,
            }),
            Err(DynFailure::Qp(QpStatus::MaxIterations)) => {
                TickStatus::Fallback(FallbackReason::MaxIterations)
            }
            Err(DynFailure::Qp(_)) => TickStatus::Fallback(FallbackReason::NumericalError),
        };
        if status == TickStatus::Solved && sp.y.iter().any(|x| !x.is_finite()) {
            status = TickStatus::Fallback(FallbackReason::NumericalError);
        }
        if status == TickStatus::Solved {
            let y = &sp.y;
            // qdd = qdd_ref + dqdd.
            for i in 0..nv {
                rep.qdd[i] = self.qdd_ref[i] + y[i];
            }
            // Reactions and contact accelerations xdd_c = J_c qdd + Jdot_c v (by columns).
            let m6 = 6 * nc;
            let jcs = sp.jc.as_slice();
            let acc = &mut self.scratch[..m6];
            acc.copy_from_slice(sp.jdv.as_slice());
            for j in 0..nv {
                let qj = rep.qdd[j];
                for (a, &v) in acc.iter_mut().zip(&jcs[j * m6..(j + 1) * m6]) {
                    *a += v * qj;
                }
            }
            for (i, &k) in self.stance_feet.iter().enumerate() {
                for r in 0..6 {
                    let c = 6 * i + r;
                    rep.reaction[k][r] = y[nv + c];
                    rep.contact_acceleration[k][r] = acc[c];
                }
            }
            // Passive dynamics residual M_P. qdd + b_P - J_cP^T F_r (M qdd by columns).
            let ms = self.data.M.as_slice();
            let mq = &mut self.scratch_nv[..nv];
            mq.copy_from_slice(self.dynamic.b.as_slice());
            for j in 0..nv {
                let qj = rep.qdd[j];
                for (a, &v) in mq.iter_mut().zip(&ms[j * nv..(j + 1) * nv]) {
                    *a += v * qj;
                }
            }
            let f = &y.as_slice()[nv..nv + m6];
            let mut res: f64 = 0.0;
            for &i in &self.dynamic.passive {
                let jf: f64 = jcs[i * m6..(i + 1) * m6]
                    .iter()
                    .zip(f)
                    .map(|(a, b)| a * b)
                    .sum();
                res = res.max((mq[i] - jf).abs());
            }
            rep.dynamics_residual = res;
            // Contacts held?
            for &k in &self.stance_feet {
                let a = rep.contact_acceleration[k];
                let lin = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
                if !(lin <= st.max_contact_acceleration) {
                    status = match st.contacts_not_held {
                        ContactsNotHeldPolicy::BestEffort => TickStatus::ContactsNotHeld {
                            foot: k,
                            acceleration: lin,
                        },
                        ContactsNotHeldPolicy::Fallback => {
                            TickStatus::Fallback(FallbackReason::ContactsNotHeld {
                                foot: k,
                                acceleration: lin,
                            })
                        }
                    };
                    break;
                }
            }
        }
        rep.status = status;
        for k in 0..self.nf {
            self.last_normal_reaction[k] = if status.is_applied() {
                rep.reaction[k][2]
            } else {
                0.0
            };
        }
        rep.com_offset = self.com_offset;
        rep.limit_rows = limit_rows;
        rep.limit_task = limit_task;
        if status.is_applied() {
            let mut clamped = 0;
            // tau = tau0 + G y, by columns of G.
            let tau = &mut self.scratch[..na];
            tau.copy_from_slice(sp.tau0.as_slice());
            let gs = sp.g.as_slice();
            for j in 0..sp.ny {
                let yj = sp.y[j];
                for (t, &gv) in tau.iter_mut().zip(&gs[j * na..(j + 1) * na]) {
                    *t += gv * yj;
                }
            }
            for aa in 0..na {
                let t = tau[aa];
                let c = t.clamp(-st.torque_limit, st.torque_limit);
                if c != t {
                    clamped += 1;
                }
                out.tau_ff[aa] = c;
                out.q_des[aa] = self.q_des_full[self.act_q[aa]];
                out.qdot_des[aa] = self.hierarchy.qd()[self.act_v[aa]];
            }
            rep.clamped = clamped;
            self.last_tau.copy_from(&out.tau_ff);
            self.last_q_des.copy_from(&out.q_des);
            self.have_solution = true;
        } else {
            rep.clamped = 0;
            rep.qp_iterations = 0;
            rep.dynamics_residual = 0.0;
            rep.qdd.fill(0.0);
            out.tau_ff.copy_from(&self.last_tau);
            for aa in 0..na {
                out.q_des[aa] = if self.have_solution {
                    self.last_q_des[aa]
                } else {
                    q[self.act_q[aa]]
                };
                out.qdot_des[aa] = 0.0;
            }
        }
        Ok(&self.output)
    }
}

/// Per spec foot, the passive rows (indices into the dynamic level's passive list: the
/// floating base's 6, then `spec.passive` in order) of the 3 passive joints that carry that foot
/// and no other (its gimbals). `None` for every foot unless each passive joint carries exactly
/// one foot and each foot has exactly 3 (the second reduction of `docs/wbc.md` section 2 is then
/// off).
fn gimbal_rows(model: &Model, spec: &RobotSpec) -> Vec<Option<[usize; 3]>> {
    let nf = spec.feet.len();
    let carries = |j: usize, k: usize| {
        let parent = model.frames[spec.feet[k].frame].parent;
        j <= parent && parent < model.subtree_end[j]
    };
    let mut rows: Vec<Vec<usize>> = vec![Vec::new(); nf];
    for (p, &j) in spec.passive.iter().enumerate() {
        let feet: Vec<usize> = (0..nf).filter(|&k| carries(j, k)).collect();
        if feet.len() != 1 {
            return vec![None; nf];
        }
        rows[feet[0]].push(6 + p);
    }
    if rows.iter().any(|r| r.len() != 3) {
        return vec![None; nf];
    }
    rows.iter().map(|r| Some([r[0], r[1], r[2]])).collect()
}

/// The contact task's column structure: the velocity columns of the joints carrying more than
/// one foot (the free-flyer's 6 always among them), and per foot those of the joints carrying
/// it alone.
fn leg_columns(model: &Model, spec: &RobotSpec) -> (Vec<usize>, Vec<Vec<usize>>) {
    let nf = spec.feet.len();
    let carries = |j: usize, k: usize| {
        let parent = model.frames[spec.feet[k].frame].parent;
        j <= parent && parent < model.subtree_end[j]
    };
    let mut shared = Vec::new();
    let mut legs = vec![Vec::new(); nf];
    for (j, joint) in model.joints.iter().enumerate() {
        let cols = joint.idx_v..joint.idx_v + joint.nv;
        let feet: Vec<usize> = (0..nf).filter(|&k| carries(j, k)).collect();
        match feet.as_slice() {
            [k] if j != magneto_model::ROOT_JOINT => legs[*k].extend(cols),
            [] => {}
            _ => shared.extend(cols),
        }
    }
    (shared, legs)
}

/// The first joint of foot `k`'s leg (its subtree holds the joints that carry foot `k` and no
/// other foot, as [`leg_columns`], the root excluded) and the leg's mass, kg; `None` when the
/// foot hangs on a shared joint or the leg has no mass. Allocation-free.
pub(crate) fn leg_root_of(model: &Model, spec: &RobotSpec, k: usize) -> Option<(usize, f64)> {
    let parent_of = |f: usize| model.frames[spec.feet[f].frame].parent;
    let carries = |j: usize, f: usize| j <= parent_of(f) && parent_of(f) < model.subtree_end[j];
    let only_k = |j: usize| (0..spec.feet.len()).all(|f| f == k || !carries(j, f));
    let mut j = parent_of(k);
    if j == magneto_model::ROOT_JOINT || !only_k(j) {
        return None;
    }
    // Walk up while the parent still carries foot `k` alone.
    loop {
        let p = model.parents[j];
        if p == magneto_model::ROOT_JOINT || !only_k(p) {
            break;
        }
        j = p;
    }
    let mass: f64 = (j..model.subtree_end[j])
        .map(|i| model.inertias[i].mass)
        .sum();
    (mass > 0.0).then_some((j, mass))
}

/// Copies the 6 rows of `src` (`6 x n`) into rows `row0..row0 + 6` of `dst` (same columns),
/// one contiguous 6-run per column.
fn copy_rows(src: &Matrix6xX<f64>, dst: &mut DMatrix<f64>, row0: usize) {
    let n = src.ncols();
    let ld = dst.nrows();
    let (s, d) = (src.as_slice(), dst.as_mut_slice());
    for c in 0..n {
        d[c * ld + row0..c * ld + row0 + 6].copy_from_slice(&s[c * 6..c * 6 + 6]);
    }
}

/// Zeroes rows `0..m` of `dst` (a contiguous run per column).
fn zero_rows(dst: &mut DMatrix<f64>, m: usize) {
    let ld = dst.nrows();
    for col in dst.as_mut_slice().chunks_exact_mut(ld) {
        col[..m].fill(0.0);
    }
}
