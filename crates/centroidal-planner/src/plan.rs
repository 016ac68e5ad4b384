//! The planner's output: [`ClimbPlan`], the three-piece CoM trajectory of Table 1 (or Table 2
//! after a swing re-plan) with its contact forces and friction margins.

use climb_core::spline::HermitePiece3;
use nalgebra::Vector3;

use crate::phase::{Phase, PhaseSet, compute_sets, friction_pyramid};
use crate::poly::min_on_interval;
use crate::problem::PhaseDurations;

/// A CoM knot: time (s from the start of the step), position (`W`, m), velocity (`W`, m/s).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Knot {
    /// Time from the start of the step, s.
    pub t: f64,
    /// CoM position in `W`, m.
    pub p: Vector3<f64>,
    /// CoM velocity in `W`, m/s.
    pub v: Vector3<f64>,
}

/// The knots of Table 1 (Table 2 after a swing re-plan).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Knots {
    /// Start of the planned motion: `(p_a, 0)` at `t = 0` for a nominal plan, the current
    /// state at `t_now` after a re-plan.
    pub start: Knot,
    /// Start of the swing phase: `(p_1, v_1)` of Table 1 at `t = T1` (for a swing re-plan:
    /// the current state, as `start`).
    pub swing_start: Knot,
    /// Start of the post-swing phase: `(p_2, v_2)` at `t = T1 + T2` (`(p_1, v_1)` of Table 2).
    pub post_swing_start: Knot,
    /// End of the step: `(p_b, 0)` at `t = T1 + T2 + T3`.
    pub end: Knot,
}

/// Which problem produced a plan.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum PlanKind {
    /// Section 3: a whole step from `p_a` at rest.
    #[default]
    Nominal,
    /// Section 4.2, slip in pre-swing: same problem from the current CoM state at `t_now`
    /// (s since the start of the step).
    PreSwingReplan {
        /// Time since the start of the step (= of the pre-swing phase), s.
        t_now: f64,
    },
    /// Section 4.2.1, slip in swing (Table 2, eqs. 22-24): `t_now` s into the swing phase.
    SwingReplan {
        /// Time since the start of the swing phase, s.
        t_now: f64,
    },
}

/// Where an infeasible plan fails: the foot and phase with the worst friction violation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Infeasibility {
    /// Index of the foot (into the problem's `feet`).
    pub foot: usize,
    /// Phase of the violated constraint.
    pub phase: Phase,
    /// Value of the violated pyramid row (eq. 6), N (negative).
    pub violation: f64,
}

/// Outcome of a plan.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum PlanStatus {
    /// The trajectory satisfies the friction pyramid of every contact over the checked phases.
    #[default]
    Solved,
    /// No `x` satisfies the constraints (or the executed trajectory violates them, e.g. after
    /// the optional `alpha` clamp); the plan still holds a finite trajectory (the last
    /// iterate) for inspection but it is not safe.
    Infeasible(Infeasibility),
}

impl PlanStatus {
    /// `true` for [`PlanStatus::Solved`].
    #[must_use]
    pub fn is_solved(&self) -> bool {
        matches!(self, PlanStatus::Solved)
    }
}

/// A planned step: the CoM trajectory (three cubic Hermite pieces), its parameters
/// `alpha, beta, d` and the contact forces of appendix 8.2 along it.
///
/// Times are seconds from the start of the step (`0 .. T1 + T2 + T3`); positions in `W`;
/// contact forces in each foot's contact frame `C` (the contact force `f_c` of eq. 5, without
/// the magnet pull). Filled in place by [`crate::Planner`]; no allocation once sized.
#[derive(Debug, Clone, Default)]
pub struct ClimbPlan {
    pub(crate) status: PlanStatus,
    pub(crate) kind: PlanKind,
    pub(crate) gamma: f64,
    pub(crate) alpha: f64,
    pub(crate) beta: f64,
    pub(crate) d: Vector3<f64>,
    pub(crate) x: Vector3<f64>,
    pub(crate) alpha_clamped: bool,
    pub(crate) knots: Knots,
    pub(crate) durations: PhaseDurations,
    pub(crate) pieces: [HermitePiece3; 3],
    /// Start time of each piece, s from the start of the step.
    pub(crate) piece_starts: [f64; 3],
    pub(crate) phases: [PhaseSet; 3],
    pub(crate) margins: Vec<[Option<f64>; 3]>,
    pub(crate) mass: f64,
    pub(crate) gravity: Vector3<f64>,
    pub(crate) qp_iterations: usize,
}

/// A plan's CoM trajectory ([`ClimbPlan::com_trajectory`]): its three pieces and their timing,
/// `Copy` and allocation-free.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CoMTrajectory {
    pieces: [HermitePiece3; 3],
    piece_starts: [f64; 3],
    durations: PhaseDurations,
    start: f64,
}

impl CoMTrajectory {
    /// CoM position (m), velocity (m/s) and acceleration (m/s^2) in `W` at time `t`, as
    /// [`ClimbPlan::com`] of the plan it was taken from.
    #[must_use]
    pub fn com(&self, t: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        com_at(
            &self.pieces,
            &self.piece_starts,
            &self.durations,
            self.start,
            t,
        )
    }
}

/// The sample of [`ClimbPlan::com`]: `t` clamped to `[start, T1 + T2 + T3]`, the piece of its
/// phase.
fn com_at(
    pieces: &[HermitePiece3; 3],
    starts: &[f64; 3],
    durations: &PhaseDurations,
    start: f64,
    t: f64,
) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let t = t.clamp(start, durations.total());
    let k = durations.phase_at(t).index();
    let s = pieces[k].state(t - starts[k]);
    (s.position, s.velocity, s.acceleration)
}

impl Default for PhaseDurations {
    fn default() -> Self {
        Self::new(1.0, 1.0, 1.0)
    }
}

impl ClimbPlan {
    /// Resets the plan for a new solve of `problem` and builds the swing and post-swing
    /// contact sets (and the pre-swing set when `pre_swing`), with moments taken about
    /// `r_swing` (swing) and `r_post` (the others) (m, in `W`).
    ///
    /// # Errors
    /// [`crate::PlannerError::DegenerateContacts`] naming the phase whose contact set cannot
    /// carry a general wrench.
    pub(crate) fn reset_for(
        &mut self,
        kind: PlanKind,
        problem: &crate::StepProblem,
        gamma: f64,
        r_swing: Vector3<f64>,
        r_post: Vector3<f64>,
        pre_swing: bool,
    ) -> Result<(), crate::PlannerError> {
        self.kind = kind;
        self.mass = problem.mass;
        self.gravity = problem.gravity;
        self.durations = problem.durations;
        self.gamma = gamma;
        self.margins.clear();
        self.margins.resize(problem.feet.len(), [None; 3]);
        compute_sets(&mut self.phases, problem, r_swing, r_post, pre_swing)
            .map_err(|phase| crate::PlannerError::DegenerateContacts { phase })
    }

    /// Solved or infeasible (with the foot, phase and violation).
    #[must_use]
    pub fn status(&self) -> PlanStatus {
        self.status
    }
    /// Which problem produced the plan.
    #[must_use]
    pub fn kind(&self) -> PlanKind {
        self.kind
    }
    /// `gamma* = alpha / beta` of eq. 11 (nominal and pre-swing plans; 0 for a swing re-plan).
    #[must_use]
    pub fn gamma(&self) -> f64 {
        self.gamma
    }
    /// `alpha >= 0`: swing-phase acceleration magnitude along `d`, m/s^2.
    #[must_use]
    pub fn alpha(&self) -> f64 {
        self.alpha
    }
    /// `beta = alpha / gamma <= 0`: post-swing acceleration along `d`, m/s^2 (0 for a swing
    /// re-plan, whose post-swing piece is the Hermite of Table 2, not constant-acceleration).
    #[must_use]
    pub fn beta(&self) -> f64 {
        self.beta
    }
    /// `d`: unit direction of the straight-line motion in `W` (zero when `x = 0`).
    #[must_use]
    pub fn d(&self) -> Vector3<f64> {
        self.d
    }
    /// The QP variable: `x = beta d` (QP 15) or `x = alpha d` (QP 24, swing re-plan), m/s^2.
    #[must_use]
    pub fn x(&self) -> Vector3<f64> {
        self.x
    }
    /// Whether the optional `alpha` clamp changed the solution.
    #[must_use]
    pub fn alpha_clamped(&self) -> bool {
        self.alpha_clamped
    }
    /// The knots (Table 1 / Table 2).
    #[must_use]
    pub fn knots(&self) -> &Knots {
        &self.knots
    }
    /// Phase durations of the step.
    #[must_use]
    pub fn durations(&self) -> PhaseDurations {
        self.durations
    }
    /// Active-set changes of the QP solve.
    #[must_use]
    pub fn qp_iterations(&self) -> usize {
        self.qp_iterations
    }
    /// The cubic Hermite piece of `phase` (appendix 8.1, positions in `W`), in local time
    /// `0 ..= duration()` from [`ClimbPlan::piece_start`] (for a swing re-plan the pre-swing
    /// piece is unused).
    #[must_use]
    pub fn piece(&self, phase: Phase) -> &HermitePiece3 {
        &self.pieces[phase.index()]
    }
    /// Start time of the piece of `phase`, s from the start of the step.
    #[must_use]
    pub fn piece_start(&self, phase: Phase) -> f64 {
        self.piece_starts[phase.index()]
    }
    /// Whether `phase` is part of this plan (a swing re-plan has no pre-swing).
    #[must_use]
    pub fn has_phase(&self, phase: Phase) -> bool {
        self.phases[phase.index()].active
    }
    /// Feet (indices into the problem) in contact during `phase`.
    #[must_use]
    pub fn contact_set(&self, phase: Phase) -> &[usize] {
        &self.phases[phase.index()].feet
    }
    /// End time `T1 + T2 + T3`, s.
    #[must_use]
    pub fn end_time(&self) -> f64 {
        self.durations.total()
    }

    /// The phase at time `t` (s from the start of the step): pre-swing on `[0, T1)`, swing on
    /// `[T1, T1 + T2)`, post-swing after.
    #[must_use]
    pub fn phase_at(&self, t: f64) -> Phase {
        self.durations.phase_at(t)
    }

    /// The CoM trajectory alone, a fixed-size copy (for a caller that keeps following it while
    /// the planner's plan is replaced, e.g. by an infeasible re-plan).
    #[must_use]
    pub fn com_trajectory(&self) -> CoMTrajectory {
        CoMTrajectory {
            pieces: self.pieces,
            piece_starts: self.piece_starts,
            durations: self.durations,
            start: self.knots.start.t,
        }
    }

    /// CoM position (m), velocity (m/s) and acceleration (m/s^2) in `W` at time `t` (s from the
    /// start of the step; clamped to the planned interval).
    #[must_use]
    pub fn com(&self, t: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        com_at(
            &self.pieces,
            &self.piece_starts,
            &self.durations,
            self.knots.start.t,
            t,
        )
    }

    /// Planned contact force `f_c` of foot `foot` at time `t`, in its contact frame `C`, N
    /// (appendix 8.2 applied to the centroidal dynamics of eq. 5 on the planned trajectory);
    /// `None` if the foot is not in contact at `t`.
    #[must_use]
    pub fn contact_force(&self, t: f64, foot: usize) -> Option<Vector3<f64>> {
        let t = t.clamp(self.knots.start.t, self.end_time());
        let phase = self.phase_at(t);
        let set = &self.phases[phase.index()];
        let j = set.feet.iter().position(|&f| f == foot)?;
        let (p, _, a) = self.com(t);
        Some(set.force(j, self.mass, &self.gravity, &p, &a))
    }

    /// Contact position (`W`, m) and orientation `R_WC` of `foot` during `phase`, if in contact.
    #[must_use]
    pub fn contact_pose(
        &self,
        phase: Phase,
        foot: usize,
    ) -> Option<(Vector3<f64>, nalgebra::Matrix3<f64>)> {
        let set = &self.phases[phase.index()];
        let j = set.feet.iter().position(|&f| f == foot)?;
        Some((set.p[j], set.r_wc[j]))
    }

    /// Minimum over `phase` of the smallest friction-pyramid row (eq. 6) of `foot`'s planned
    /// force, N; `None` when the foot is not in contact in that phase, the phase is not part of
    /// the plan or was not checked. Exact (minimum of the polynomial along the true
    /// trajectory). Positive means inside the pyramid.
    #[must_use]
    pub fn margin(&self, foot: usize, phase: Phase) -> Option<f64> {
        self.margins.get(foot).and_then(|m| m[phase.index()])
    }

    /// Smallest margin of `phase` over all feet, N.
    #[must_use]
    pub fn min_margin(&self, phase: Phase) -> Option<f64> {
        self.margins
            .iter()
            .filter_map(|m| m[phase.index()])
            .reduce(f64::min)
    }

    /// Number of feet of the problem.
    #[must_use]
    pub fn foot_count(&self) -> usize {
        self.margins.len()
    }
}

/// Exact per-foot minimum of the pyramid rows of the forces along `piece` (any cubic Hermite)
/// with the contact set `set`; writes `out[foot] = Some(min)` for its feet.
pub(crate) fn piece_margins(
    set: &PhaseSet,
    piece: &HermitePiece3,
    mass: f64,
    gravity: &Vector3<f64>,
    phase: Phase,
    out: &mut [[Option<f64>; 3]],
) {
    let c = piece.monomials();
    let p0 = c[0] - set.r;
    let pc = [p0, c[1], c[2], c[3]];
    let acc = [c[2] * 2.0 - gravity, c[3] * 6.0];
    // moment polynomial m (p - r) x (a - g), degree 4; force m a, degree 1
    let mut mom = [Vector3::zeros(); 5];
    for (i, pi) in pc.iter().enumerate() {
        for (j, aj) in acc.iter().enumerate() {
            mom[i + j] += pi.cross(aj) * mass;
        }
    }
    let force = [c[2] * (2.0 * mass), c[3] * (6.0 * mass)];
    for (j, &foot) in set.feet.iter().enumerate() {
        let (k1, k2) = set.k_blocks(j);
        let mut fc = [Vector3::zeros(); 5];
        for (deg, fcd) in fc.iter_mut().enumerate() {
            *fcd = k1 * mom[deg];
            if deg < 2 {
                *fcd += k2 * force[deg];
            }
        }
        fc[0] += set.kc[j];
        let mut best = f64::INFINITY;
        for u in friction_pyramid(set.mu[j]) {
            let uv = Vector3::from(u);
            let poly = [
                uv.dot(&fc[0]),
                uv.dot(&fc[1]),
                uv.dot(&fc[2]),
                uv.dot(&fc[3]),
                uv.dot(&fc[4]),
            ];
            best = best.min(min_on_interval(&poly, piece.duration()));
        }
        out[foot][phase.index()] = Some(best);
    }
}
