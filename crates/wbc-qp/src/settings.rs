//! Controller settings: QP weights, gains, limits, the friction model and the adaptation rule.
//! Every field documents its default, which is the authors' `CLIMBING_PARAMS.yaml`
//! (PAPER-NOTES 4.3) unless said otherwise.

use crate::error::{WbcError, check_at_least};

/// Nominal diagonal weights of the dynamic QP (eq. 4), before the phase blends and the slip
/// adaptation of eq. 25. The cost is
/// `1/2 (dqdd^T W_q dqdd + F_r^T W_f F_r + xdd_c^T W_x xdd_c)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QpWeights {
    /// `W_q` on every joint-acceleration relaxation `dqdd` (base and joints). Default `1000`.
    pub qddot: f64,
    /// `W_q` on the relaxation of a passive joint that no stance pad supports (the gimbals of
    /// the swing leg); a joint that carries a pad in transition gets the geometric blend
    /// `qddot_unsupported_passive^(1 - blend) qddot^blend`. Such a joint is neither actuated nor held by a contact: its motion is
    /// whatever its own dynamics (inertia, damping) make it, so the QP must not fight it with
    /// the other joints. With the nominal `1000` the swing leg's heavily damped, light gimbals
    /// demand contact accelerations of 20 m/s^2 from the stance pads (measured, slope, AR
    /// swing). Ours; the authors weight every coordinate alike. Default `0.01`.
    pub qddot_unsupported_passive: f64,
    /// `W_x` on every component of a stance pad's contact acceleration `xdd_c` (foot frame,
    /// `[linear; angular]`) while in contact. Default `100`.
    pub xddot: f64,
    /// `W_x` on the normal (`z`) and angular contact accelerations of a foot in no-contact
    /// state (the end of the pre-swing blend; the authors blend the normal one only, see
    /// `docs/wbc.md`). Default `0.001`.
    pub xddot_normal_released: f64,
    /// `W_f` on the tangential reaction forces `F_r,x`, `F_r,y`. Default `1`.
    pub rf_tangential: f64,
    /// `W_f` on the reaction moments `F_r,tau`. Default `1`.
    pub rf_moment: f64,
    /// `W_f` on the normal reaction `F_r,z` in contact. Default `0.1`.
    pub rf_normal: f64,
    /// `W_f` on the normal reaction of a foot in no-contact state. Default `0.5`.
    pub rf_normal_released: f64,
    /// Friction-normalised tangential weights (ours; `None`, the authors' uniform `W_f`, is
    /// the default). With `Some(mu_ref)` a stance foot of believed friction `mu` gets
    /// `W_f,xy = rf_tangential (mu_ref / mu)^2`: the cost then weighs each pad's friction
    /// *usage* `f_t / mu` instead of its force, so the minimum-norm distribution loads the
    /// feet in proportion to their friction (a pad of `mu` 0.3 beside three of 0.5 carries
    /// 0.6x their tangential load instead of the same, which puts it on its cone). Applied
    /// before the slip adaptation of eq. 25, which scales on top of it. `mu_ref > 0`; the ratio
    /// `mu_ref / mu` is capped at 100 (a foot believed frictionless).
    pub friction_normalised: Option<f64>,
    /// Capacity-normalised tangential weights (ours; `None`, the default, leaves them
    /// alone). With `Some(floor)` ([`crate::capacity_weights`]) each stance foot's `W_f,xy`
    /// is scaled by `(c_mean / c_k)^2`, where `c_k = mu_k max(F_c,z, floor)` is the foot's
    /// friction capacity, N: its believed `mu` times its contact normal force
    /// `F_c,z = F_r,z + f_m` (foot frame `z`, N) from the previous tick's QP solution, and
    /// `c_mean` is the mean capacity over the stance feet. The cost then weighs each pad's
    /// friction usage `f_t / c_k`, so a pad pulled in tension (`F_c,z` well below `f_m`) or
    /// of low `mu` is given less tangential load. `floor > 0`, N (a pad the last tick did not
    /// load, or one that just entered the contact set, has `F_c,z = f_m`); the ratio is
    /// capped at 100. Composes multiplicatively with `friction_normalised` and eq. 25.
    pub capacity_normalised: Option<f64>,
}

impl Default for QpWeights {
    fn default() -> Self {
        Self {
            qddot: 1000.0,
            qddot_unsupported_passive: 0.01,
            xddot: 100.0,
            xddot_normal_released: 0.001,
            rf_tangential: 1.0,
            rf_moment: 1.0,
            rf_normal: 0.1,
            rf_normal_released: 0.5,
            friction_normalised: None,
            capacity_normalised: None,
        }
    }
}

/// Which friction constraint bounds the contact part `F_c = F_r - F_m` of each stance wrench.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FrictionModel {
    /// The paper's rectangular contact wrench cone (Caron et al. 2015, 17 rows with the
    /// inscribed pyramid `mu~ = mu / sqrt 2`) plus the maximum normal force: linear rows, solved
    /// by the dense Goldfarb-Idnani solver. Default.
    #[default]
    Pyramid,
    /// The exact second-order friction cone `||(f_x, f_y)|| <= mu f_z` in place of the four
    /// pyramid rows, with the centre-of-pressure, yaw-torque and maximum-force rows kept; solved
    /// by clarabel (allocates per tick: a reference and study variant, not the fast path).
    SecondOrderCone,
}

/// Online weight adaptation from the slippage rate (section 5, eq. 25).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum AdaptationRule {
    /// No adaptation: the nominal (phase-blended) weights.
    Off,
    /// The paper's linear rule with `a = alpha_s`: the slipping foot's tangential reaction
    /// weights times `a`, its normal weight divided by `a`; the other load-sharing stance
    /// feet the inverse. Default.
    #[default]
    Paper,
    /// The authors' implementation (PAPER-NOTES 4.4): `a = min(alpha_s^2, cap)`, and the
    /// tangential contact-acceleration weights `W_x,xy` scaled like the tangential force
    /// weights.
    Authors {
        /// Upper bound of `a` (the authors use `400`).
        cap: f64,
    },
}

impl AdaptationRule {
    /// The authors' variant with their cap of 400.
    #[must_use]
    pub fn authors() -> Self {
        Self::Authors { cap: 400.0 }
    }
}

/// What a tick does when its QP solution lets a stance pad accelerate
/// ([`WbcSettings::max_contact_acceleration`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ContactsNotHeldPolicy {
    /// Apply the QP's torques (the best the limits allow) and report
    /// [`crate::TickStatus::ContactsNotHeld`]. Default: with soft contacts the QP always has a
    /// solution, and the last solved torques are no safer than the current best effort (on
    /// the slope a one-tick spike at a phase boundary turned into 20 fallback ticks and a
    /// 5 cm/s slide).
    #[default]
    BestEffort,
    /// Fall back to the safe command ([`crate::TickStatus::Fallback`] with
    /// [`crate::FallbackReason::ContactsNotHeld`]).
    Fallback,
}

/// What the CoM task (task 2) holds while a foot swings.
///
/// The planner plans the CoM of the whole robot as a point mass, and the swing leg's own
/// motion moves it: on Magneto a leg is a fifth of the mass, its tibia and pad near the foot.
/// Holding the whole-robot CoM to the plan makes the body cancel the leg's motion. Where the
/// CoM follows the body weakly (on the hexagonal column a base translation with the feet fixed
/// moves the CoM by about 0.28 of it, the stance legs' mass staying near their pads), that
/// cancellation is a large body motion: 65 mm in a 70 mm column step, which turns the stance
/// pads' gimbals by up to 0.8 rad (docs/wbc.md section 6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SwingLegCom {
    /// The paper's task: the whole robot's CoM `p_G` tracks the reference. Default.
    #[default]
    Compensated,
    /// Ours: from the first tick of a swing the task holds `p_G - s` to the reference, where
    /// `s` is the CoM shift the swing leg's joints have made since then
    /// (`s = m_leg / m (c_leg - X_WB c_leg,0^B)`, world axes, m; `c_leg,0^B` its CoM in the
    /// base frame at the swing's start), and the task's Jacobian omits the swing leg's
    /// columns. The body then moves as the plan says and the leg carries its own mass. After
    /// the swing `s` stays frozen ([`crate::Wbc::com_offset`]) until the caller clears it
    /// ([`crate::Wbc::clear_com_offset`]) when it plans the next step from the measured CoM.
    Carried,
}

/// Settings of [`crate::Wbc`]. Every field documents its default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WbcSettings {
    /// Nominal QP weights (default [`QpWeights::default`]).
    pub weights: QpWeights,
    /// Acceleration feedback gain on the actuated joints in
    /// `qdd_ref = qdd_des + kp (q_des - q) + kd (qd_des - qd)`, 1/s^2. Default `20`.
    pub kp: f64,
    /// Acceleration feedback gain on the actuated joints, 1/s. Default `3`.
    pub kd: f64,
    /// Torque limit of every actuated joint, N m (QP rows and output clamp). Default `5`.
    pub torque_limit: f64,
    /// Half-sizes of the rectangular pad area of the wrench cone (foot-frame x and y), m.
    /// Default `[0.02, 0.02]`.
    pub pad_half_size: [f64; 2],
    /// Maximum normal contact force `F_c,z` of a pad in contact, N. Default `250`.
    pub max_normal_force: f64,
    /// Maximum normal contact force of a pad in no-contact state (end of the pre-swing blend),
    /// N. Default `1`.
    pub max_normal_force_released: f64,
    /// Friction model (default [`FrictionModel::Pyramid`]).
    pub friction: FrictionModel,
    /// Weight adaptation rule (default [`AdaptationRule::Paper`]).
    pub adaptation: AdaptationRule,
    /// Rank threshold of the kinematic task hierarchy: a task direction whose pivot in the
    /// rank-revealing QR of the projected Jacobian is below this is dropped (the authors'
    /// pseudo-inverse threshold; units of the Jacobian). Default `0.005`.
    pub task_rank_tolerance: f64,
    /// Spring of every passive 1-dof joint towards 0, N m/rad, modelled in the dynamics
    /// (`b += k q` on those rows). The authors' simulator has 5 on Magneto's gimbals and their
    /// controller ignores it; set it to the simulator's `passive_stiffness`. Default `0`.
    pub passive_stiffness: f64,
    /// Spring of the passive joint that carries each foot frame (Magneto's pad yaw gimbal), in
    /// place of `passive_stiffness` on it, N m/rad; `None` (default) uses `passive_stiffness`.
    /// Set it to the simulator's `pad_yaw_stiffness`.
    pub pad_yaw_stiffness: Option<f64>,
    /// A solved tick whose contact accelerations `xdd_c` exceed this on any stance pad (norm of
    /// the linear part, m/s^2) does not hold its contacts under the believed parameters (see
    /// [`WbcSettings::contacts_not_held`]). The acceleration references are
    /// only C1 at phase boundaries (the CoM pieces of Table 1), where a single tick measured
    /// 2.7 m/s^2 on a slope step that held; `mu = 0` on the slope demands about 8. Default `5`.
    pub max_contact_acceleration: f64,
    /// What to do then (default [`ContactsNotHeldPolicy::BestEffort`]).
    pub contacts_not_held: ContactsNotHeldPolicy,
    /// What the CoM task holds while a foot swings (default [`SwingLegCom::Compensated`]).
    pub swing_leg_com: SwingLegCom,
    /// Joint-limit task (ours; default `None`, off): a passive joint of a stance leg closer
    /// than this to a joint limit (rad, `> 0`) is driven back to this distance from it by a
    /// task between the contacts and the CoM. A limit stop carries a moment the QP does not
    /// model, and the pad then tips onto its rim: measured on the hexagonal column, where the
    /// stance pads' tilt gimbals sit at 0.37-0.47 rad against their 0.419 rad limits
    /// (`docs/wbc.md` section 6).
    pub passive_limit_margin: Option<f64>,
    /// Swing-task rate feed-forward of the free gimbals (ours; default `false`, off). The swing
    /// foot's task leaves out the columns of the passive joints no stance pad supports (the
    /// swing leg's gimbals, which no torque moves), so its velocity reference `v_ref` is met
    /// by the actuated joints and the base as if those gimbals stood still, and the pad
    /// centre moves at `v_ref + J_p v_p` while a released gimbal turns (`J_p` those columns
    /// of the pad's Jacobian, world axes at the pad centre; `v_p` their measured rates,
    /// rad/s). With the acceleration feedback `kp`, `kd` that leaves a tracking error of
    /// about `kd / kp |J_p v_p|`: 3-6 mm at touchdown on the hexagonal column, where a pad
    /// lifted from a 0.4 rad stance tilt turns back on its spring all through the swing.
    /// With `true` the task's velocity reference is `v_ref - J_p v_p` (position and
    /// orientation rows), so the leg carries the pad centre along its reference whatever its
    /// gimbals do; a foot with a known load ([`crate::Wbc::set_external_wrench`], a landed
    /// pad rolling flat: [`crate::RollYield`]) keeps the plain reference, so that its leg
    /// follows the roll (`docs/wbc.md` section 3).
    pub swing_gimbal_feedforward: bool,
}

impl Default for WbcSettings {
    fn default() -> Self {
        Self {
            weights: QpWeights::default(),
            kp: 20.0,
            kd: 3.0,
            torque_limit: 5.0,
            pad_half_size: [0.02, 0.02],
            max_normal_force: 250.0,
            max_normal_force_released: 1.0,
            friction: FrictionModel::Pyramid,
            adaptation: AdaptationRule::Paper,
            task_rank_tolerance: 0.005,
            passive_stiffness: 0.0,
            pad_yaw_stiffness: None,
            max_contact_acceleration: 5.0,
            contacts_not_held: ContactsNotHeldPolicy::BestEffort,
            swing_leg_com: SwingLegCom::Compensated,
            passive_limit_margin: None,
            swing_gimbal_feedforward: false,
        }
    }
}

impl WbcSettings {
    /// Checks every field.
    ///
    /// # Errors
    /// [`WbcError::InvalidParameter`] naming the first bad field.
    pub fn validate(&self) -> Result<(), WbcError> {
        let w = &self.weights;
        for (name, v) in [
            ("weights.qddot", w.qddot),
            (
                "weights.qddot_unsupported_passive",
                w.qddot_unsupported_passive,
            ),
            ("weights.xddot", w.xddot),
            ("weights.xddot_normal_released", w.xddot_normal_released),
            ("weights.rf_tangential", w.rf_tangential),
            ("weights.rf_moment", w.rf_moment),
            ("weights.rf_normal", w.rf_normal),
            ("weights.rf_normal_released", w.rf_normal_released),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(WbcError::InvalidParameter {
                    name: name.into(),
                    value: v,
                    reason: "QP weights must be finite and > 0",
                });
            }
        }
        for (name, value, reason) in [
            (
                "weights.friction_normalised",
                w.friction_normalised,
                "the reference friction coefficient must be finite and > 0",
            ),
            (
                "weights.capacity_normalised",
                w.capacity_normalised,
                "the normal-force floor must be finite and > 0 N",
            ),
        ] {
            if let Some(v) = value.filter(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(WbcError::InvalidParameter {
                    name: name.into(),
                    value: v,
                    reason,
                });
            }
        }
        check_at_least("kp", self.kp, 0.0, "gain must be finite and >= 0")?;
        check_at_least("kd", self.kd, 0.0, "gain must be finite and >= 0")?;
        check_at_least(
            "passive_stiffness",
            self.passive_stiffness,
            0.0,
            "stiffness must be finite and >= 0 N m/rad",
        )?;
        if let Some(y) = self.pad_yaw_stiffness {
            check_at_least(
                "pad_yaw_stiffness",
                y,
                0.0,
                "stiffness must be finite and >= 0 N m/rad",
            )?;
        }
        for (name, v) in [
            ("torque_limit", self.torque_limit),
            ("pad_half_size[0]", self.pad_half_size[0]),
            ("pad_half_size[1]", self.pad_half_size[1]),
            ("max_normal_force", self.max_normal_force),
            ("max_normal_force_released", self.max_normal_force_released),
            ("task_rank_tolerance", self.task_rank_tolerance),
            ("max_contact_acceleration", self.max_contact_acceleration),
        ]
        .into_iter()
        .chain(
            self.passive_limit_margin
                .map(|m| ("passive_limit_margin", m)),
        ) {
            if !(v.is_finite() && v > 0.0) {
                return Err(WbcError::InvalidParameter {
                    name: name.into(),
                    value: v,
                    reason: "must be finite and > 0",
                });
            }
        }
        if let AdaptationRule::Authors { cap } = self.adaptation {
            check_at_least("adaptation.cap", cap, 1.0, "cap must be finite and >= 1")?;
        }
        Ok(())
    }
}
