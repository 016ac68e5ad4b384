//! The goal configuration of a step: inverse kinematics of the whole robot with the moved foot
//! at its target (the authors' "goal planner", PAPER-NOTES 2.1 and 4.5). Its CoM is the
//! planner's goal `p_b`, its actuated joints the posture goal.
//!
//! # Method
//!
//! Weighted damped least squares (Levenberg-Marquardt) on `magneto-model`'s Jacobians, iterated
//! on the configuration manifold. Each iteration solves
//!
//! ```text
//! (sum_k w_f J_k^T J_k + w_o J_o^T J_o + w_p S^T S + lambda I) dv
//!     = sum_k w_f J_k^T e_k + w_o J_o^T e_o + w_p S^T e_p
//! q <- q (+) dv                       (magneto_model::integrate; joints clamped to bounds)
//! ```
//!
//! - `J_k` (6 x nv): the `LocalWorldAligned` Jacobian of foot `k`'s frame, `e_k` its pose error
//!   `[p_target - p; log3(R_target R^T)]` (m, rad, world axes). The stance feet's targets are
//!   their current poses, the moved foot's its landing pose (same orientation, PAPER-NOTES 2.3).
//! - `J_o = [0 R_WB 0]` (base angular velocity in world axes), `e_o = log3(R_goal R_WB^T)`.
//! - `S` selects the joint rates, `e_p = q_ref - q` on the joints: the posture the robot keeps.
//!
//! The weights order the tasks (feet `1e6` >> base orientation `1e3` >> posture `1`), so the
//! feet are met to within about `w_p / w_f` of the posture error (micrometres) and the base
//! position, which only the posture task constrains, settles where the legs stay closest to
//! their reference posture. [`BaseMotion`] removes base columns: all six
//! ([`BaseMotion::Fixed`], only the legs move: the swing-leg solutions of the joint PD hold and
//! the body-shift goal) or the three of the position ([`BaseMotion::Turn`]: the base origin
//! stays and the orientation weight pulls the base towards `R_goal`).
//!
//! # Joint bounds
//!
//! The joints stay within `[lower + m, upper - m]` of their URDF limits, `m` the
//! [`GoalSettings::limit_margin`] (the start configuration is clamped into them first).
//!
//! With [`BaseMotion::Fixed`] and [`BaseMotion::Free`] each iteration's unconstrained step is
//! clamped to the bounds. That stalls on a bound (the step keeps pushing the bound joint, and
//! the others never take its share), which is what [`BaseMotion::Turn`] is for: there each
//! iteration solves its bound-constrained least squares by a primal active set. A joint on a
//! bound whose descent direction `g_j` points out of its range is removed from the system (its
//! row and column replaced by the identity, `g_j = 0`) and the reduced system solved; then a
//! free joint on a bound that the step drives further out is added, or else the held joint
//! whose multiplier `(H dv - g)_j` says the step would move it inwards is released, one at a
//! time, until neither is left.
//!
//! On Magneto's column the stance pads' tilt gimbals (`foot_joint_2`, +-0.419 rad) sit at
//! 0.37-0.40 rad. With a 0.06 rad margin, AR's first step leaves the fixed-base goal's feet up
//! to 1.9 mm and 3.4 deg off; the turned goal meets them to 0.11 mm with a 2.2 deg turn
//! (`tests/goal.rs`; the residual is the orientation weight's pull, about `w_o / w_f` of the
//! turn). The column's step test uses that goal (docs/wbc.md section 6); without the active
//! set it left BR's pad 4.0 deg off.
//!
//! Fixed and Free keep the clamped step because the shipped loops were measured with it. With
//! the active set, the `hexagonal-known` run (body-shift goal, base fixed) slid 19.5 mm in all
//! against 7.1, and `slope-unknown`'s `weights` run AR 56.5 mm against 57.1 (docs/climbing.md
//! section 11).
//!
//! The normal matrix is SPD (`lambda > 0`) and factored in place by a Cholesky decomposition
//! in a workspace sized once: a solve does not allocate, never panics, and reports NaN or a
//! failed factorisation as a status instead of returning it.

use climb_core::linalg::dot;
use climb_core::spatial::{Se3, log3};
use magneto_model::{
    Data, Model, ReferenceFrame, forward_kinematics, frame_jacobian, frame_placement, integrate,
    subtree_center_of_mass_at_placements,
};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix6xX, Vector6};

use crate::error::WbcError;

/// `WbcError::InvalidParameter` for `name`.
fn invalid(name: &str, value: f64, reason: &'static str) -> WbcError {
    WbcError::InvalidParameter {
        name: name.to_owned(),
        value,
        reason,
    }
}

/// Settings of the goal IK. Validated by [`GoalSettings::validate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoalSettings {
    /// Iteration cap, `>= 1`. Default 100.
    pub max_iterations: usize,
    /// Levenberg-Marquardt damping `lambda > 0` (same units as the weights). Default `1e-6`.
    pub damping: f64,
    /// Foot-task weight `w_f > 0`. Default `1e6`.
    pub foot_weight: f64,
    /// Base-orientation weight `w_o >= 0`. Default `1e3`.
    pub orientation_weight: f64,
    /// Posture weight `w_p > 0`. Default 1.
    pub posture_weight: f64,
    /// Largest step `|dv|_inf` per iteration (m or rad), `> 0`. Default 0.1.
    pub max_step: f64,
    /// Position tolerance of the feet for [`GoalStatus::converged`], m. Default `1e-4`.
    pub position_tolerance: f64,
    /// Orientation tolerance of the feet, rad. Default `1e-3`.
    pub orientation_tolerance: f64,
    /// Margin kept inside every joint's position limits, rad (or m), `>= 0`: the solution's
    /// joints stay within `[lower + margin, upper - margin]` (a joint whose range is narrower
    /// than twice the margin keeps its midpoint). Default 0 (the limits themselves).
    pub limit_margin: f64,
}

impl Default for GoalSettings {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            damping: 1e-6,
            foot_weight: 1e6,
            orientation_weight: 1e3,
            posture_weight: 1.0,
            max_step: 0.1,
            position_tolerance: 1e-4,
            orientation_tolerance: 1e-3,
            limit_margin: 0.0,
        }
    }
}

impl GoalSettings {
    /// Checks every field.
    ///
    /// # Errors
    /// [`WbcError::InvalidParameter`] naming `goal.<field>`.
    pub fn validate(&self) -> Result<(), WbcError> {
        if self.max_iterations == 0 {
            return Err(invalid("goal.max_iterations", 0.0, "must be >= 1"));
        }
        for (name, v, allow_zero) in [
            ("goal.damping", self.damping, false),
            ("goal.foot_weight", self.foot_weight, false),
            ("goal.orientation_weight", self.orientation_weight, true),
            ("goal.limit_margin", self.limit_margin, true),
            ("goal.posture_weight", self.posture_weight, false),
            ("goal.max_step", self.max_step, false),
            ("goal.position_tolerance", self.position_tolerance, false),
            (
                "goal.orientation_tolerance",
                self.orientation_tolerance,
                false,
            ),
        ] {
            let ok = v.is_finite() && (v > 0.0 || (allow_zero && v == 0.0));
            if !ok {
                return Err(invalid(
                    name,
                    v,
                    "must be finite and > 0 (orientation_weight, limit_margin >= 0)",
                ));
            }
        }
        Ok(())
    }
}

/// Which base coordinates [`GoalIk::solve`] may move.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BaseMotion {
    /// The base stays where the start configuration has it: only the joints move (the swing
    /// leg's solutions of the joint PD hold, the body-shift goal).
    Fixed,
    /// The base origin stays, its orientation is free (pulled towards `R_WB_goal` by the
    /// orientation weight): the base turns where the joints' bounds leave the feet no other
    /// way to their targets. Each iteration is solved under the bounds by an active set (see
    /// the [module docs](self)).
    Turn,
    /// Position and orientation free (the loop's goal IK on the slope).
    Free,
}

/// Outcome of [`GoalIk::solve`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoalStatus {
    /// Every foot within the tolerances.
    pub converged: bool,
    /// Iterations run.
    pub iterations: usize,
    /// Largest foot position error at the end, m.
    pub position_error: f64,
    /// Largest foot orientation error at the end, rad.
    pub orientation_error: f64,
    /// The factorisation failed or a value became non-finite: the configuration is the last
    /// finite iterate (the start configuration at worst).
    pub numerical_failure: bool,
}

impl GoalStatus {
    /// The goal can be used: converged, without a numerical failure.
    #[must_use]
    pub fn usable(&self) -> bool {
        self.converged && !self.numerical_failure
    }
}

/// The goal IK with its workspace (see the [module docs](self)).
#[derive(Debug, Clone)]
pub struct GoalIk {
    settings: GoalSettings,
    data: Data,
    jac: Matrix6xX<f64>,
    h: DMatrix<f64>,
    /// `h` before the held coordinates are removed (each active-set round starts from it).
    h_full: DMatrix<f64>,
    g: DVector<f64>,
    g_free: DVector<f64>,
    /// The velocity coordinates a round holds still: the fixed base ones, joints on a bound.
    held: Vec<bool>,
    dv: DVector<f64>,
    q: DVector<f64>,
    q_next: DVector<f64>,
    lower: DVector<f64>,
    upper: DVector<f64>,
    /// The non-zero columns of a foot Jacobian (capacity `nv`).
    cols: Vec<usize>,
}

impl GoalIk {
    /// A solver for `model` (free-flyer root, every other joint 1-dof).
    ///
    /// # Errors
    /// Invalid settings; [`WbcError::InvalidParameter`] (`model`) if a joint is not 1-dof
    /// (`nq != nv + 1`).
    pub fn new(model: &Model, settings: GoalSettings) -> Result<Self, WbcError> {
        settings.validate()?;
        if model.nq != model.nv + 1 || model.nv < 6 {
            return Err(invalid(
                "model",
                model.nq as f64,
                "the goal IK needs a free-flyer root and 1-dof joints (nq = nv + 1)",
            ));
        }
        let nv = model.nv;
        // The bounds the solution keeps: the finite limits less the margin (infinite ones
        // stay; a range narrower than twice the margin shrinks to its midpoint).
        let (mut lower, mut upper) = (
            DVector::from_element(model.nq, f64::NEG_INFINITY),
            DVector::from_element(model.nq, f64::INFINITY),
        );
        for i in 7..model.nq {
            let (lo, hi) = (model.lower_position_limit[i], model.upper_position_limit[i]);
            if lo.is_finite() && hi.is_finite() && lo < hi {
                let m = settings.limit_margin.min(0.5 * (hi - lo));
                lower[i] = lo + m;
                upper[i] = hi - m;
            }
        }
        Ok(Self {
            settings,
            data: Data::new(model),
            jac: Matrix6xX::zeros(nv),
            h: DMatrix::zeros(nv, nv),
            h_full: DMatrix::zeros(nv, nv),
            g: DVector::zeros(nv),
            g_free: DVector::zeros(nv),
            held: vec![false; nv],
            dv: DVector::zeros(nv),
            q: DVector::zeros(model.nq),
            q_next: DVector::zeros(model.nq),
            lower,
            upper,
            cols: Vec::with_capacity(nv),
        })
    }

    /// The solution of the last [`GoalIk::solve`] (`nq`).
    #[must_use]
    pub fn q(&self) -> &DVector<f64> {
        &self.q
    }

    /// The model data at the solution (placements of [`GoalIk::q`]).
    #[must_use]
    pub fn data(&self) -> &Data {
        &self.data
    }

    /// Solves from `q0` for the feet `frames[k]` at `targets[k]` (`X_WF`, world), the base
    /// orientation `R_WB_goal` and the joint posture of `q_ref` (`nq`; its base part is
    /// ignored), moving the base as `base` allows. The joints stay within their limits less
    /// [`GoalSettings::limit_margin`] (`q0`'s are clamped into them first). Allocation-free.
    ///
    /// # Errors
    /// [`WbcError::DimensionMismatch`] for `q0`, `q_ref` or `targets` of the wrong size;
    /// [`WbcError::Model`] for a non-finite `q0` or a bad frame. Non-convergence is a status.
    #[allow(non_snake_case)]
    pub fn solve(
        &mut self,
        model: &Model,
        frames: &[usize],
        targets: &[Se3],
        R_WB_goal: &Matrix3<f64>,
        q0: &DVector<f64>,
        q_ref: &DVector<f64>,
        base: BaseMotion,
    ) -> Result<GoalStatus, WbcError> {
        for (what, len, expected) in [
            ("q0", q0.len(), model.nq),
            ("q_ref", q_ref.len(), model.nq),
            ("targets", targets.len(), frames.len()),
        ] {
            if len != expected {
                return Err(WbcError::DimensionMismatch {
                    what,
                    expected,
                    got: len,
                });
            }
        }
        forward_kinematics(model, &mut self.data, q0)?;
        self.q.copy_from(q0);
        // The start inside the bounds the solution keeps.
        for i in 7..model.nq {
            self.q[i] = self.q[i].clamp(self.lower[i], self.upper[i]);
        }
        let s = self.settings;
        let nv = model.nv;
        let mut status = GoalStatus {
            converged: false,
            iterations: 0,
            position_error: f64::INFINITY,
            orientation_error: f64::INFINITY,
            numerical_failure: false,
        };
        for it in 0..=s.max_iterations {
            forward_kinematics(model, &mut self.data, &self.q)?;
            self.h.fill(0.0);
            self.g.fill(0.0);
            let (mut pos_err, mut rot_err) = (0.0f64, 0.0f64);
            for (&frame, target) in frames.iter().zip(targets) {
                let X = frame_placement(&self.data, frame);
                let e_p = target.translation - X.translation;
                let e_r = log3(&(target.rotation * X.rotation.transpose()));
                pos_err = pos_err.max(e_p.norm());
                rot_err = rot_err.max(e_r.norm());
                frame_jacobian(
                    model,
                    &self.data,
                    frame,
                    ReferenceFrame::LocalWorldAligned,
                    &mut self.jac,
                )?;
                let e = Vector6::new(e_p.x, e_p.y, e_p.z, e_r.x, e_r.y, e_r.z);
                accumulate_normal(
                    &mut self.h,
                    &mut self.g,
                    &mut self.cols,
                    &self.jac,
                    &e,
                    s.foot_weight,
                );
            }
            status.position_error = pos_err;
            status.orientation_error = rot_err;
            status.iterations = it;
            status.converged =
                pos_err <= s.position_tolerance && rot_err <= s.orientation_tolerance;
            if !(pos_err.is_finite() && rot_err.is_finite()) {
                status.numerical_failure = true;
                self.q.copy_from(q0);
                return Ok(status);
            }
            if it == s.max_iterations {
                break;
            }
            // Base orientation: J_o = [0 R_WB 0], e_o = log3(R_goal R_WB^T) (world axes).
            let Some(R_WB) = base_rotation(&self.q) else {
                status.numerical_failure = true;
                return Ok(status);
            };
            let e_o = R_WB.tr_mul(&log3(&(R_WB_goal * R_WB.transpose())));
            for i in 0..3 {
                self.h[(3 + i, 3 + i)] += s.orientation_weight;
                self.g[3 + i] += s.orientation_weight * e_o[i];
            }
            for j in 6..nv {
                self.h[(j, j)] += s.posture_weight;
                self.g[j] += s.posture_weight * (q_ref[j + 1] - self.q[j + 1]);
            }
            // The base coordinates the solve may not move, then the joints held on a bound.
            let fixed_base = match base {
                BaseMotion::Fixed => 0..6,
                BaseMotion::Turn => 0..3,
                BaseMotion::Free => 0..0,
            };
            self.held.fill(false);
            for i in fixed_base {
                self.held[i] = true;
            }
            // The active set (`BaseMotion::Turn` only): a joint at a bound with the descent
            // direction pointing out of the range starts held.
            let active_set = base == BaseMotion::Turn;
            for j in 6..nv {
                let (lo, hi, x) = (self.lower[j + 1], self.upper[j + 1], self.q[j + 1]);
                self.held[j] =
                    active_set && ((x <= lo && self.g[j] < 0.0) || (x >= hi && self.g[j] > 0.0));
            }
            for i in 0..nv {
                self.h[(i, i)] += s.damping;
            }
            let solved = if active_set {
                self.active_set_step()
            } else {
                // Fixed and Free: the unconstrained step, clamped below.
                self.solve_without_held()
            };
            if !solved {
                status.numerical_failure = true;
                return Ok(status);
            }
            let step = self.dv.amax();
            if step > s.max_step {
                self.dv *= s.max_step / step;
            }
            integrate(model, &self.q, &self.dv, &mut self.q_next)?;
            for i in 7..model.nq {
                self.q_next[i] = self.q_next[i].clamp(self.lower[i], self.upper[i]);
            }
            std::mem::swap(&mut self.q, &mut self.q_next);
            if step < 1e-10 {
                forward_kinematics(model, &mut self.data, &self.q)?;
                break;
            }
        }
        // Final errors at the returned configuration.
        forward_kinematics(model, &mut self.data, &self.q)?;
        let (mut pos_err, mut rot_err) = (0.0f64, 0.0f64);
        for (&frame, target) in frames.iter().zip(targets) {
            let X = frame_placement(&self.data, frame);
            pos_err = pos_err.max((target.translation - X.translation).norm());
            rot_err = rot_err.max(log3(&(target.rotation * X.rotation.transpose())).norm());
        }
        status.position_error = pos_err;
        status.orientation_error = rot_err;
        status.converged = pos_err <= s.position_tolerance && rot_err <= s.orientation_tolerance;
        Ok(status)
    }
}

impl GoalIk {
    /// Solves `h dv = g` with the held coordinates removed (their rows and columns replaced by
    /// the identity, their right-hand side zero: `dv = 0` there). `h` is overwritten by its
    /// factor; `false` if the factorisation fails.
    fn solve_without_held(&mut self) -> bool {
        let nv = self.dv.len();
        self.g_free.copy_from(&self.g);
        for i in 0..nv {
            if self.held[i] {
                for j in 0..nv {
                    self.h[(i, j)] = 0.0;
                    self.h[(j, i)] = 0.0;
                }
                self.h[(i, i)] = 1.0;
                self.g_free[i] = 0.0;
            }
        }
        cholesky_solve_in_place(&mut self.h, &self.g_free, &mut self.dv)
    }

    /// The iteration's bound-constrained step ([`BaseMotion::Turn`]), by a primal active set
    /// over the joints on a bound: solve with the held coordinates out; then hold a free joint
    /// on a bound that the step drives further out, or else release the held joint whose
    /// multiplier says the step would rather move it inwards (`(H dv - g)_j < 0` on a lower
    /// bound, `> 0` on an upper one), one at a time; done when neither is left. `false` if a
    /// factorisation fails or the rounds run out.
    fn active_set_step(&mut self) -> bool {
        let nv = self.dv.len();
        self.h_full.copy_from(&self.h);
        for _ in 0..2 * nv {
            self.h.copy_from(&self.h_full);
            if !self.solve_without_held() {
                return false;
            }
            let mut added = false;
            let mut release: Option<(usize, f64)> = None;
            for j in 6..nv {
                let (lo, hi, x) = (self.lower[j + 1], self.upper[j + 1], self.q[j + 1]);
                let (at_lo, at_hi) = (x <= lo, x >= hi);
                if !self.held[j] {
                    if (at_lo && self.dv[j] < 0.0) || (at_hi && self.dv[j] > 0.0) {
                        self.held[j] = true;
                        added = true;
                    }
                    continue;
                }
                if !(at_lo || at_hi) {
                    continue;
                }
                // The held joint's multiplier, signed so that negative means "release".
                let r = dot(
                    &self.h_full.as_slice()[j * nv..(j + 1) * nv],
                    self.dv.as_slice(),
                ) - self.g[j];
                let mu = if at_lo { r } else { -r };
                if mu < 0.0 && release.is_none_or(|(_, m)| mu < m) {
                    release = Some((j, mu));
                }
            }
            if added {
                continue;
            }
            match release {
                Some((j, _)) => self.held[j] = false,
                None => return true,
            }
        }
        false
    }
}

/// `h += w J^T J`, `g += w J^T e` over the non-zero columns of `J` only: a foot's Jacobian
/// touches the base and its own leg, 12 of Magneto's 30 columns, so this does a sixth of the
/// dense product's work (written by hand: nalgebra's `gemm_tr` on dynamic sizes was most of
/// the goal IK's cost, 1.7 % of a loop tick on average). `cols` is scratch of capacity `nv`.
fn accumulate_normal(
    h: &mut DMatrix<f64>,
    g: &mut DVector<f64>,
    cols: &mut Vec<usize>,
    jac: &Matrix6xX<f64>,
    e: &Vector6<f64>,
    w: f64,
) {
    let col = |c: usize| -> &[f64] { &jac.as_slice()[6 * c..6 * c + 6] };
    cols.clear();
    cols.extend((0..jac.ncols()).filter(|&c| col(c).iter().any(|&x| x != 0.0)));
    for (i, &a) in cols.iter().enumerate() {
        let ja = col(a);
        g[a] += w * dot(ja, e.as_slice());
        for &b in &cols[i..] {
            let v = w * dot(ja, col(b));
            h[(a, b)] += v;
            if a != b {
                h[(b, a)] += v;
            }
        }
    }
}

/// `R_WB` from the quaternion of `q` (`None` for a zero quaternion).
fn base_rotation(q: &DVector<f64>) -> Option<Matrix3<f64>> {
    let quat = nalgebra::Quaternion::new(q[6], q[3], q[4], q[5]);
    (quat.norm() > 0.0).then(|| {
        *nalgebra::UnitQuaternion::from_quaternion(quat)
            .to_rotation_matrix()
            .matrix()
    })
}

/// Solves `h x = g` for SPD `h` by an in-place Cholesky factorisation (`h` is overwritten by
/// its lower factor); `false` if a pivot is not positive or a value not finite.
fn cholesky_solve_in_place(h: &mut DMatrix<f64>, g: &DVector<f64>, x: &mut DVector<f64>) -> bool {
    let n = h.nrows();
    for j in 0..n {
        let mut d = h[(j, j)];
        for k in 0..j {
            d -= h[(j, k)] * h[(j, k)];
        }
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        let d = d.sqrt();
        h[(j, j)] = d;
        for i in j + 1..n {
            let mut s = h[(i, j)];
            for k in 0..j {
                s -= h[(i, k)] * h[(j, k)];
            }
            h[(i, j)] = s / d;
        }
    }
    // Forward substitution L y = g, then L^T x = y.
    for i in 0..n {
        let mut s = g[i];
        for k in 0..i {
            s -= h[(i, k)] * x[k];
        }
        x[i] = s / h[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = x[i];
        for k in i + 1..n {
            s -= h[(k, i)] * x[k];
        }
        x[i] = s / h[(i, i)];
    }
    x.iter().all(|v| v.is_finite())
}

/// The goal of the CoM task under [`crate::SwingLegCom::Carried`] for a step of foot `foot`
/// from `q_start` to the goal configuration `q_goal` (both `nq`): the goal's CoM less the
/// shift its leg makes relative to the base,
/// `p_G(q_goal) - m_leg / m (c_leg(q_goal) - X_WB(q_goal) c_leg^B(q_start))` (world, m), where
/// `c_leg^B(q_start)` is the leg's CoM in the base frame at the start. The planner's `p_b` for a
/// controller that carries the swing leg: its CoM task reaches this when the robot reaches
/// `q_goal`.
///
/// Allocation-free.
///
/// # Errors
/// [`WbcError::UnknownFoot`] for a foot the spec lacks; [`WbcError::DimensionMismatch`] for
/// configurations of the wrong size; [`WbcError::Model`] for non-finite ones.
#[allow(non_snake_case)]
pub fn carried_com(
    model: &Model,
    spec: &magneto_model::RobotSpec,
    foot: usize,
    q_start: &DVector<f64>,
    q_goal: &DVector<f64>,
    data: &mut Data,
) -> Result<nalgebra::Vector3<f64>, WbcError> {
    if foot >= spec.feet.len() {
        return Err(WbcError::UnknownFoot {
            name: format!("#{foot}"),
        });
    }
    for (what, len) in [("q_start", q_start.len()), ("q_goal", q_goal.len())] {
        if len != model.nq {
            return Err(WbcError::DimensionMismatch {
                what,
                expected: model.nq,
                got: len,
            });
        }
    }
    let Some((top, m_leg)) = crate::wbc::leg_root_of(model, spec, foot) else {
        // A foot on a shared joint or a massless leg carries nothing.
        return Ok(magneto_model::center_of_mass(model, data, q_goal)?);
    };
    // The leg's CoM in the base frame at the start, then where the goal's base takes it.
    forward_kinematics(model, data, q_start)?;
    let c0_B = data.oMi[0].inv_act_point(&subtree_center_of_mass_at_placements(model, data, top)?);
    let p_G = magneto_model::center_of_mass(model, data, q_goal)?;
    let shift =
        subtree_center_of_mass_at_placements(model, data, top)? - data.oMi[0].act_point(&c0_B);
    Ok(p_G - m_leg / data.mass * shift)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_an_spd_system() {
        let a = DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0]);
        let b = DVector::from_vec(vec![1.0, -2.0, 0.5]);
        let mut h = a.clone();
        let mut x = DVector::zeros(3);
        assert!(cholesky_solve_in_place(&mut h, &b, &mut x));
        assert!((a * &x - b).amax() < 1e-12);
        let mut bad = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        let mut y = DVector::zeros(2);
        assert!(!cholesky_solve_in_place(
            &mut bad,
            &DVector::from_vec(vec![1.0, 1.0]),
            &mut y
        ));
    }

    #[test]
    fn sparse_normal_equations_match_the_dense_product() {
        let n = 30;
        // A foot-like Jacobian: the base and one leg's six columns, the rest exactly zero.
        let mut jac = Matrix6xX::zeros(n);
        for c in (0..6).chain(12..18) {
            for r in 0..6 {
                jac[(r, c)] = ((r * 7 + c * 13) % 11) as f64 / 3.0 - 1.5;
            }
        }
        let e = Vector6::new(0.3, -0.2, 0.1, 0.05, -0.4, 0.7);
        let h0 = DMatrix::from_fn(n, n, |i, j| if i == j { 2.0 } else { 0.1 });
        let g0 = DVector::from_fn(n, |i, _| i as f64);
        let (mut h, mut g, mut cols) = (h0.clone(), g0.clone(), Vec::with_capacity(n));
        accumulate_normal(&mut h, &mut g, &mut cols, &jac, &e, 1e6);
        let mut h_ref = h0;
        let mut g_ref = g0;
        h_ref.gemm_tr(1e6, &jac, &jac, 1.0);
        g_ref.gemv_tr(1e6, &jac, &e, 1.0);
        assert_eq!(cols.len(), 12);
        assert!((h - h_ref).amax() < 1e-12 * 1e6);
        assert!((g - g_ref).amax() < 1e-12 * 1e6);
    }
}
