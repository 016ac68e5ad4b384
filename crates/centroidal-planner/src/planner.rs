//! The planner: assembly of `D_x, d_x` (eq. 14 / eq. 24) and the QP (15 / 24), with the
//! workspace that makes a plan allocation-free.

use nalgebra::{Matrix3, Vector3};

use crate::error::PlannerError;
use crate::phase::{Phase, PhaseSet, friction_pyramid};
use crate::plan::{ClimbPlan, Infeasibility, Knot, Knots, PlanKind, PlanStatus, piece_margins};
use crate::problem::StepProblem;
use climb_core::qp::{SmallQpSolver, SmallQpStatus};
use climb_core::quadratic::Quadratic;
use climb_core::spline::HermitePiece3;
use wide::f64x4;

/// `gamma* = alpha / beta` of eq. 11: the negative root of
/// `1/2 T2^2 g^2 + T3 (T2 + T3) g - 1/2 T3^2 = 0`, which minimises the largest distance between
/// the swing-phase CoM and `p_b` (section 3.4.1).
///
/// ```
/// # use centroidal_planner::gamma_star;
/// assert!((gamma_star(0.30, 0.10) + 1.0).abs() < 1e-12); // the paper's benchmark timing
/// ```
#[must_use]
pub fn gamma_star(t2: f64, t3: f64) -> f64 {
    -(t3 * (t2 + t3) + t3 * ((t2 + t3) * (t2 + t3) + t2 * t2).sqrt()) / (t2 * t2)
}

/// `f_s(t) = gamma (T2 - t)^2 + T3 (T3 + 2 T2 - k t)` as `(a, b, c)` of `a t^2 + b t + c`,
/// with `k = 2` (correct, `2 g_gamma(t)`) or `k = 1` (the paper's eq. 7 / section 3.4.3).
fn swing_quadratic(gamma: f64, t2: f64, t3: f64, k: f64) -> (f64, f64, f64) {
    (
        gamma,
        -2.0 * gamma * t2 - k * t3,
        gamma * t2 * t2 + t3 * t3 + 2.0 * t2 * t3,
    )
}

/// Exact bounds `(min, max)` of `a t^2 + b t + c` on `[0, T]` (Proposition 1's `f_min`,
/// `f_max`), by `climb_core::quadratic` (ends and interior vertex, allocation-free).
fn quadratic_bounds(a: f64, b: f64, c: f64, t_end: f64) -> Result<(f64, f64), PlannerError> {
    match Quadratic::new(a, b, c).bounds(t_end) {
        Ok(q) => Ok((q.min, q.max)),
        Err(_) => Err(PlannerError::NonFinite {
            what: "the swing function f_s(t) (durations)".to_string(),
        }),
    }
}

/// How the swing-phase LMI 12 is reduced to finitely many rows (PAPER-NOTES 2.6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SwingBounds {
    /// The paper's eq. 14: the rows at the exact minimum and maximum of `f_s` on `[0, T2]`
    /// (Proposition 1). 70 rows for four feet, `10 (2 n - 1)` for `n` feet.
    #[default]
    Exact,
    /// The authors' implementation: rows at `t = 0`, `t = T2` and the vertex of `f_s` when it
    /// is inside `(0, T2)` (same feasible set, one redundant block). 85 rows for four feet.
    ThreeSamples,
}

/// The moment-arm factor of the swing phase (eq. 7's `B_sb`, section 3.4.3's `f_s`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SwingMomentArm {
    /// `f_s(t) = gamma (T2 - t)^2 + T3 (T3 + 2 T2 - 2 t) = 2 g_gamma(t)`, derived from Table 1:
    /// the true CoM offset `p_s(t) - p_b = g_gamma(t) beta d`.
    #[default]
    Corrected,
    /// The printed `T3 (T3 + 2 T2 - t)` (paper and authors' code): its range contains the true
    /// one, so it is conservative, not unsafe. Only to reproduce the authors' numbers.
    PaperTypo,
}

/// What to do with the pre-swing phase, which the paper assumes safe (section 3.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PreSwingCheck {
    /// Compute its exact margins and report them; the status ignores them.
    #[default]
    Report,
    /// As `Report`, and a negative margin makes the plan [`PlanStatus::Infeasible`].
    Enforce,
    /// Do not compute it (margins `None`), as in the paper.
    Skip,
}

/// Which solver solves the 3-variable QP.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum QpBackend {
    /// `climb_core::qp::SmallQpSolver<3>`, the allocation-free fixed-size Goldfarb-Idnani
    /// solver (the hot path).
    #[default]
    Dense,
    /// clarabel's interior-point method on the same QP (allocates; for cross-checks).
    Clarabel,
}

/// Planner settings. Every default is the paper's method; the authors' implementation
/// choices (PAPER-NOTES 2) are options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerSettings {
    /// Swing-bound rows. Default [`SwingBounds::Exact`] (paper, 70 rows).
    pub swing_bounds: SwingBounds,
    /// Swing moment arm. Default [`SwingMomentArm::Corrected`].
    pub swing_moment_arm: SwingMomentArm,
    /// Optional clamp `alpha <= alpha_max` (m/s^2) followed by `beta = alpha / gamma`, as in the
    /// authors' code. Not in the paper; default `None`. The same value applies to nominal plans
    /// and swing re-plans (the authors use 1.2 and 0.5; set it per call site if needed).
    /// Margins and status are those of the clamped trajectory.
    pub alpha_max: Option<f64>,
    /// Pre-swing verification. Default [`PreSwingCheck::Report`].
    pub pre_swing: PreSwingCheck,
    /// QP solver. Default [`QpBackend::Dense`].
    pub backend: QpBackend,
    /// Swing re-planning: number of sub-intervals of the Bernstein enclosure of each phase
    /// (>= 1, default 2; more is less conservative and adds rows).
    pub replan_subdivisions: usize,
    /// Relative feasibility tolerance of the QP rows (default 1e-10): a row is satisfied when
    /// `D_x x + d_x >= -tol (1 + |d_x|)`.
    pub qp_tolerance: f64,
    /// A friction margin below `-margin_tolerance` N counts as a violation (default 1e-6 N).
    pub margin_tolerance: f64,
}

impl Default for PlannerSettings {
    fn default() -> Self {
        Self {
            swing_bounds: SwingBounds::Exact,
            swing_moment_arm: SwingMomentArm::Corrected,
            alpha_max: None,
            pre_swing: PreSwingCheck::Report,
            backend: QpBackend::Dense,
            replan_subdivisions: 2,
            qp_tolerance: 1e-10,
            margin_tolerance: 1e-6,
        }
    }
}

impl PlannerSettings {
    /// The authors' implementation (PAPER-NOTES 2.6-2.8): three swing samples, the printed
    /// moment arm, `alpha <= 1.2 m/s^2`.
    #[must_use]
    pub fn authors() -> Self {
        Self {
            swing_bounds: SwingBounds::ThreeSamples,
            swing_moment_arm: SwingMomentArm::PaperTypo,
            alpha_max: Some(1.2),
            ..Self::default()
        }
    }

    /// Checks the settings.
    pub fn validate(&self) -> Result<(), PlannerError> {
        if let Some(a) = self.alpha_max {
            if !(a.is_finite() && a > 0.0) {
                return Err(PlannerError::InvalidParameter {
                    name: "settings.alpha_max".into(),
                    value: a,
                    reason: "must be finite and > 0 m/s^2",
                });
            }
        }
        if !(1..=16).contains(&self.replan_subdivisions) {
            return Err(PlannerError::InvalidParameter {
                name: "settings.replan_subdivisions".into(),
                value: self.replan_subdivisions as f64,
                reason: "must be in 1..=16",
            });
        }
        for (name, v) in [
            ("settings.qp_tolerance", self.qp_tolerance),
            ("settings.margin_tolerance", self.margin_tolerance),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(PlannerError::InvalidParameter {
                    name: name.into(),
                    value: v,
                    reason: "must be finite and > 0",
                });
            }
        }
        Ok(())
    }
}

/// What one row of `D_x` constrains.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RowTag {
    /// Phase of the row.
    pub phase: Phase,
    /// Foot (index into the problem).
    pub foot: usize,
    /// Which sample / bound / Bernstein coefficient of the phase (0-based).
    pub sample: u8,
    /// Pyramid row 0..5 of eq. 6 (`f_z`, `+f_x`, `-f_x`, `+f_y`, `-f_y`).
    pub cone_row: u8,
}

/// The assembled constraint `D_x x + d_x >= 0` of the last plan (eq. 14 or eq. 24).
///
/// Row order of a nominal (or pre-swing re-) plan: the four friction rows (`+f_x`, `-f_x`,
/// `+f_y`, `-f_y`) of every block (swing samples, then post-swing samples; within a sample
/// foot by foot), then the normal-force rows (`f_z`) of all blocks in the same order. QP 15
/// is solved on the friction rows only: row `f_z` is implied (`(+f_x row) + (-f_x row) =
/// 2 mu~ f_z`). [`Constraints::tag`] names every row; [`crate::PlanOutput`] writes them in the
/// paper's order.
#[derive(Debug, Clone, Copy)]
pub struct Constraints<'a> {
    /// Rows of `D_x` (N per m/s^2).
    pub d_x_rows: &'a [[f64; 3]],
    /// `d_x`, N.
    pub d_x: &'a [f64],
    layout: RowLayout<'a>,
}

impl Constraints<'_> {
    /// Number of rows.
    #[must_use]
    pub fn len(&self) -> usize {
        self.d_x.len()
    }

    /// `true` when there is no row (before the first plan).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.d_x.is_empty()
    }

    /// What row `i` constrains (`None` when `i >= len()`).
    #[must_use]
    pub fn tag(&self, i: usize) -> Option<RowTag> {
        if i >= self.len() {
            return None;
        }
        self.layout.tag(i)
    }

    /// The tags of all rows, in row order.
    pub fn tags(&self) -> impl Iterator<Item = RowTag> + '_ {
        (0..self.len()).filter_map(|i| self.layout.tag(i))
    }
}

/// How the rows of the last plan are laid out, so that a row's [`RowTag`] is computed from its
/// index on demand instead of being written for every row of every plan.
#[derive(Debug, Clone, Copy)]
enum RowLayout<'a> {
    /// Tags stored row by row (swing re-plans).
    Listed(&'a [RowTag]),
    /// A nominal plan (see [`Constraints`]): `n_fs` swing samples of the swing feet, then two
    /// post-swing samples of the post-swing feet.
    Blocks {
        n_fs: usize,
        swing_feet: &'a [usize],
        post_feet: &'a [usize],
    },
}

impl RowLayout<'_> {
    fn tag(&self, i: usize) -> Option<RowTag> {
        match *self {
            RowLayout::Listed(tags) => tags.get(i).copied(),
            RowLayout::Blocks {
                n_fs,
                swing_feet,
                post_feet,
            } => {
                let n_swing = swing_feet.len() * n_fs;
                let n_blocks = n_swing + post_feet.len() * 2;
                let (k, cone_row) = if i < 4 * n_blocks {
                    (i / 4, (i % 4) as u8 + 1)
                } else {
                    (i - 4 * n_blocks, 0)
                };
                let (phase, feet, k) = if k < n_swing {
                    (Phase::Swing, swing_feet, k)
                } else {
                    (Phase::PostSwing, post_feet, k - n_swing)
                };
                let foot = *feet.get(k % feet.len().max(1))?;
                Some(RowTag {
                    phase,
                    foot,
                    sample: (k / feet.len()) as u8,
                    cone_row,
                })
            }
        }
    }
}

/// The one-step CoM planner of section 3 with the re-planning of section 4.2.
///
/// Holds the settings and a workspace sized on first use (Pinocchio's Model/Data split in
/// one object): planning again with the same number of feet does not allocate.
///
/// ```
/// # use centroidal_planner::*;
/// # use nalgebra::{Matrix3, Vector3};
/// // four feet on a vertical wall (normal +x), CoM 0.1 m off the wall
/// let foot = |name: &str, y: f64, z: f64| FootContact {
///     name: name.into(),
///     p_WC: Vector3::new(0.0, y, z),
///     // contact z = +x (out of the wall), contact x = +z
///     R_WC: Matrix3::new(0.0, 0.0, 1.0, 0.0, -1.0, 0.0, 1.0, 0.0, 0.0),
///     mu: 0.5,
///     f_m: 70.0,
/// };
/// let feet = vec![foot("AL", 0.2, -0.2), foot("AR", -0.2, -0.2),
///                 foot("BL", 0.2, 0.2), foot("BR", -0.2, 0.2)];
/// let problem = StepProblem::new(6.0, feet, 1, Vector3::new(0.0, 0.0, 0.1),
///     Vector3::new(0.1, 0.0, 0.0), Vector3::new(0.1, 0.0, 0.025),
///     PhaseDurations::new(0.25, 0.30, 0.10));
/// let mut planner = Planner::new(PlannerSettings::default())?;
/// assert!(planner.plan(&problem)?.is_solved());
/// let plan = planner.climb_plan();
/// let (p_end, v_end, _) = plan.com(plan.end_time());
/// assert!((p_end - problem.com_goal).norm() < 1e-12 && v_end.norm() < 1e-12);
/// # Ok::<(), PlannerError>(())
/// ```
#[derive(Debug, Clone, Default)]
pub struct Planner {
    settings: PlannerSettings,
    rows: Vec<[f64; 3]>,
    offs: Vec<f64>,
    /// Tags of a swing re-plan's rows (a nominal plan's are computed from the row index).
    tags: Vec<RowTag>,
    /// Swing samples of the last nominal plan (0 after a swing re-plan).
    n_fs: usize,
    qp: SmallQpSolver<3>,
    plan: ClimbPlan,
}

impl Planner {
    /// A planner with validated settings.
    pub fn new(settings: PlannerSettings) -> Result<Self, PlannerError> {
        settings.validate()?;
        let mut qp = SmallQpSolver::new();
        qp.set_tolerance(settings.qp_tolerance)
            .map_err(|_| PlannerError::InvalidParameter {
                name: "settings.qp_tolerance".into(),
                value: settings.qp_tolerance,
                reason: "must be finite and > 0",
            })?;
        Ok(Self {
            settings,
            qp,
            ..Self::default()
        })
    }

    /// A planner whose workspace is already sized for `n_feet` feet (no allocation on the
    /// first plan either).
    pub fn with_capacity(settings: PlannerSettings, n_feet: usize) -> Result<Self, PlannerError> {
        let mut p = Self::new(settings)?;
        let rows = 5 * (2 * n_feet) * 4 * (settings.replan_subdivisions + 1);
        p.rows.reserve(rows);
        p.offs.reserve(rows);
        p.tags.reserve(rows);
        p.qp = SmallQpSolver::with_capacity(rows);
        p.qp.set_tolerance(settings.qp_tolerance)
            .map_err(|_| PlannerError::InvalidParameter {
                name: "settings.qp_tolerance".into(),
                value: settings.qp_tolerance,
                reason: "must be finite and > 0",
            })?;
        p.plan.margins.reserve(n_feet);
        for set in &mut p.plan.phases {
            set.feet.reserve(n_feet);
            set.p.reserve(n_feet);
            set.r_wc.reserve(n_feet);
            set.mu.reserve(n_feet);
            set.f_m.reserve(n_feet);
            set.kc.reserve(n_feet);
        }
        Ok(p)
    }

    /// The settings.
    #[must_use]
    pub fn settings(&self) -> &PlannerSettings {
        &self.settings
    }

    /// The last plan.
    #[must_use]
    pub fn climb_plan(&self) -> &ClimbPlan {
        &self.plan
    }

    /// The constraint `D_x x + d_x >= 0` assembled by the last plan.
    #[must_use]
    pub fn constraints(&self) -> Constraints<'_> {
        let layout = if self.n_fs == 0 {
            RowLayout::Listed(&self.tags)
        } else {
            RowLayout::Blocks {
                n_fs: self.n_fs,
                swing_feet: &self.plan.phases[1].feet,
                post_feet: &self.plan.phases[2].feet,
            }
        };
        Constraints {
            d_x_rows: &self.rows,
            d_x: &self.offs,
            layout,
        }
    }

    /// Plans a step (section 3): builds `D_x, d_x` (eq. 14), solves QP 15 for `x = beta d`,
    /// builds the trajectory of Table 1 from `p_a` (and `com_initial_velocity`) at `t = 0`, and
    /// computes the friction margins of every foot and phase. Returns the status; the plan is
    /// [`Planner::climb_plan`].
    pub fn plan(&mut self, problem: &StepProblem) -> Result<PlanStatus, PlannerError> {
        self.plan_from(
            problem,
            0.0,
            problem.com_initial,
            problem.com_initial_velocity,
            PlanKind::Nominal,
        )
    }

    /// Re-plans after a slip in the pre-swing phase (section 4.2): the same QP with the
    /// problem's updated `mu`, `f_m`, and a pre-swing piece from the current CoM state
    /// `(p_now, v_now)` (`W`, m and m/s) at `t_now` s after the start of the step to `(p_1, v_1)`
    /// at `T1`.
    pub fn replan_pre_swing(
        &mut self,
        problem: &StepProblem,
        t_now: f64,
        p_now: Vector3<f64>,
        v_now: Vector3<f64>,
    ) -> Result<PlanStatus, PlannerError> {
        let t1 = problem.durations.t1;
        if !(t_now.is_finite() && (0.0..t1).contains(&t_now)) {
            return Err(PlannerError::ReplanTime {
                phase: Phase::PreSwing,
                t_now,
                duration: t1,
            });
        }
        check_state(&p_now, &v_now)?;
        self.plan_from(
            problem,
            t_now,
            p_now,
            v_now,
            PlanKind::PreSwingReplan { t_now },
        )
    }

    fn plan_from(
        &mut self,
        problem: &StepProblem,
        t_now: f64,
        p_now: Vector3<f64>,
        v_now: Vector3<f64>,
        kind: PlanKind,
    ) -> Result<PlanStatus, PlannerError> {
        problem.validate()?;
        let s = self.settings;
        let dur = problem.durations;
        let (t1, t2, t3) = (dur.t1, dur.t2, dur.t3);
        let m = problem.mass;
        let g = problem.gravity;
        let p_b = problem.com_goal;
        let gamma = gamma_star(t2, t3);

        let plan = &mut self.plan;
        let pre_swing = s.pre_swing != PreSwingCheck::Skip;
        if let Err(e) = plan.reset_for(kind, problem, gamma, p_b, p_b, pre_swing) {
            // no constraints for a plan that failed before its assembly
            self.rows.clear();
            self.offs.clear();
            self.tags.clear();
            self.n_fs = 0;
            return Err(e);
        }

        // f_s samples (Proposition 1) and the true range for the margins
        let k_arm = match s.swing_moment_arm {
            SwingMomentArm::Corrected => 2.0,
            SwingMomentArm::PaperTypo => 1.0,
        };
        let (qa, qb, qc) = swing_quadratic(gamma, t2, t3, k_arm);
        let mut fs = [0.0; 3];
        let n_fs = match s.swing_bounds {
            SwingBounds::Exact => {
                let (lo, hi) = quadratic_bounds(qa, qb, qc, t2)?;
                fs[0] = lo;
                fs[1] = hi;
                2
            }
            SwingBounds::ThreeSamples => {
                let f = |t: f64| (qa * t + qb) * t + qc;
                fs[0] = f(0.0);
                fs[1] = f(t2);
                let tv = -qb / (2.0 * qa);
                if tv > 0.0 && tv < t2 {
                    fs[2] = f(tv);
                    3
                } else {
                    2
                }
            }
        };
        let fs_true = if k_arm == 2.0 && s.swing_bounds == SwingBounds::Exact {
            (fs[0], fs[1])
        } else {
            let (ta, tb, tc) = swing_quadratic(gamma, t2, t3, 2.0);
            quadratic_bounds(ta, tb, tc, t2)?
        };
        let ff = [0.0, t3 * t3];

        // eq. 14, in the paper's block order (swing samples, then post-swing samples; within a
        // sample foot by foot): first the four friction rows of every block, then the
        // normal-force rows of all blocks, which the QP does not need (row z is half the sum
        // of rows +f_x and -f_x divided by mu~, so it holds whenever they do)
        let n_blocks = plan.phases[1].feet.len() * n_fs + plan.phases[2].feet.len() * 2;
        let total = 5 * n_blocks;
        // every entry is written below: only the length matters; the tags follow from the
        // layout (`RowLayout::Blocks`)
        self.rows.resize(total, [0.0; 3]);
        self.offs.resize(total, 0.0);
        self.n_fs = n_fs;
        let (fr, zr) = self.rows.split_at_mut(4 * n_blocks);
        let (fo, zo) = self.offs.split_at_mut(4 * n_blocks);
        let mut k0 = 0;
        let mut laid_out = true;
        let mut check = f64x4::ZERO;
        for (phase, samples, kappa) in [
            (Phase::Swing, &fs[..n_fs], gamma),
            (Phase::PostSwing, &ff[..], 1.0),
        ] {
            let set = &plan.phases[phase.index()];
            let k1 = k0 + set.feet.len() * samples.len();
            laid_out &= pyramid_rows(
                set,
                samples,
                (0.5 * m, m * kappa),
                &g,
                (&mut fr[4 * k0..4 * k1], &mut fo[4 * k0..4 * k1]),
                (&mut zr[k0..k1], &mut zo[k0..k1]),
                &mut check,
            );
            k0 = k1;
        }
        debug_assert!(laid_out, "the row buffers are sized for the blocks");
        let check = check.to_array();
        if !(laid_out && ((check[0] + check[1]) + (check[2] + check[3])).is_finite()) {
            return Err(PlannerError::NonFinite {
                what: "D_x, d_x (overflow in the assembly of eq. 14)".into(),
            });
        }
        let qp_rows = 4 * n_blocks;

        let (mut x, qp_status, iters) = solve_qp(
            &mut self.qp,
            &s,
            &self.rows[..qp_rows],
            &self.offs[..qp_rows],
        );
        let plan = &mut self.plan;
        plan.qp_iterations = iters;
        // alpha, beta, d (section 3.4.4): beta <= 0 < alpha since gamma < 0
        let xn = x.norm();
        let (mut alpha, mut beta, d) = if xn > 0.0 {
            (-gamma * xn, -xn, -x / xn)
        } else {
            (0.0, 0.0, Vector3::zeros())
        };
        plan.alpha_clamped = false;
        if let Some(amax) = s.alpha_max {
            if alpha > amax {
                alpha = amax;
                beta = amax / gamma;
                x = d * beta;
                plan.alpha_clamped = true;
            }
        }
        plan.alpha = alpha;
        plan.beta = beta;
        plan.d = d;
        plan.x = x;

        // knots of Table 1 with x = beta d, alpha d = gamma x
        let p1 = p_b + x * (0.5 * t3 * t3 + t2 * t3 + 0.5 * gamma * t2 * t2);
        let v1 = -x * (t3 + gamma * t2);
        let p2 = p_b + x * (0.5 * t3 * t3);
        let v2 = -x * t3;
        let z = Vector3::zeros();
        plan.knots = Knots {
            start: Knot {
                t: t_now,
                p: p_now,
                v: v_now,
            },
            swing_start: Knot {
                t: t1,
                p: p1,
                v: v1,
            },
            post_swing_start: Knot {
                t: t1 + t2,
                p: p2,
                v: v2,
            },
            end: Knot {
                t: t1 + t2 + t3,
                p: p_b,
                v: z,
            },
        };
        plan.pieces = [
            hermite(t1 - t_now, p_now, v_now, p1, v1)?,
            hermite(t2, p1, v1, p2, v2)?,
            hermite(t3, p2, v2, p_b, z)?,
        ];
        plan.piece_starts = [t_now, t1, t1 + t2];

        // exact swing / post-swing margins along the true trajectory (Proposition 1 with the
        // true f ranges, evaluated at the final x): the phase's rows of D_x x + d_x when they
        // were built at the true range (the default), else rows built at it
        let swing_rows_exact = n_fs == 2 && fs[0] == fs_true.0 && fs[1] == fs_true.1;
        let mut k0 = 0;
        for (phase, samples, kappa) in [
            (Phase::Swing, &fs[..n_fs], gamma),
            (Phase::PostSwing, &ff[..], 1.0),
        ] {
            let set = &plan.phases[phase.index()];
            let k1 = k0 + set.feet.len() * samples.len();
            if phase == Phase::PostSwing || swing_rows_exact {
                let (fr, zr) = self.rows.split_at(4 * n_blocks);
                let (fo, zo) = self.offs.split_at(4 * n_blocks);
                block_margins(
                    set,
                    phase,
                    (&fr[4 * k0..4 * k1], &fo[4 * k0..4 * k1]),
                    (&zr[k0..k1], &zo[k0..k1]),
                    &x,
                    &mut plan.margins,
                );
            } else {
                for foot in &set.feet {
                    plan.margins[*foot][phase.index()] = None;
                }
                let (gt, gb) = set.n_times_gravity(&g);
                let (xb, yb) = (set.xb * (m * kappa), set.yb * (m * kappa));
                for f in [fs_true.0, fs_true.1] {
                    let af = 0.5 * m * f;
                    let z = ZRows::new(&(gt * af + xb), &(gb * af + yb));
                    for j in 0..set.feet.len() {
                        let BlockRows { r4, o4, rz, oz, .. } = BlockRows::of(set, j, &z);
                        let vz = rz[0] * x[0] + rz[1] * x[1] + rz[2] * x[2] + oz;
                        let v = min_value(&r4, &o4, &x).min(vz);
                        let slot = &mut plan.margins[set.feet[j]][phase.index()];
                        *slot = Some(slot.map_or(v, |w: f64| w.min(v)));
                    }
                }
            }
            k0 = k1;
        }

        if pre_swing {
            let (set, piece) = (&plan.phases[0], &plan.pieces[0]);
            piece_margins(set, piece, m, &g, Phase::PreSwing, &mut plan.margins);
        }

        let check_pre = s.pre_swing == PreSwingCheck::Enforce;
        let layout = RowLayout::Blocks {
            n_fs,
            swing_feet: &plan.phases[1].feet,
            post_feet: &plan.phases[2].feet,
        };
        let status = final_status(
            plan,
            qp_status,
            (&self.rows, &self.offs, layout),
            s.margin_tolerance,
            check_pre,
        );
        plan.status = status;
        Ok(status)
    }

    /// Re-plans after a slip in the swing phase (section 4.2.1, Table 2, eqs. 22-24).
    ///
    /// `t_now` is the time since the start of the swing phase (s), `(p_now, v_now)` the current
    /// CoM state (`W`). The remaining swing (`T2' = T2 - t_now`) is a constant acceleration
    /// `x = alpha d` from `(p_now, v_now)` (Table 2 with its `v_i = 0` generalised to the
    /// current velocity, so that the trajectory is continuous); the post-swing piece is the
    /// Hermite from `(p_1, v_1)` to `(p_b, 0)` over `T3`. Eq. 22 (moments about `p_now`) gains
    /// the term `tau [v_now]x x`; eq. 23 is re-derived with moments about `p_b` (the paper's
    /// moment reference `p_1` depends on `x` and it drops the `(p_1 - p_b) x v_1` term, see
    /// `docs/planner.md`). Both phases have several time functions, so Proposition 1 is
    /// replaced by its generalisation: every pyramid row is a polynomial in time (degree 2 in
    /// swing, 3 in post-swing) whose Bernstein coefficients on
    /// [`PlannerSettings::replan_subdivisions`] sub-intervals are constrained to be `>= 0`
    /// (sufficient; exact at the interval ends). QP 24 then gives `x`.
    pub fn replan_swing(
        &mut self,
        problem: &StepProblem,
        t_now: f64,
        p_now: Vector3<f64>,
        v_now: Vector3<f64>,
    ) -> Result<PlanStatus, PlannerError> {
        problem.validate()?;
        let dur = problem.durations;
        let (t1, t2, t3) = (dur.t1, dur.t2, dur.t3);
        if !(t_now.is_finite() && (0.0..t2).contains(&t_now)) {
            return Err(PlannerError::ReplanTime {
                phase: Phase::Swing,
                t_now,
                duration: t2,
            });
        }
        check_state(&p_now, &v_now)?;
        let s = self.settings;
        let m = problem.mass;
        let g = problem.gravity;
        let gm = g.cross_matrix();
        let p_b = problem.com_goal;
        let t2p = t2 - t_now;

        let plan = &mut self.plan;
        plan.reset_for(
            PlanKind::SwingReplan { t_now },
            problem,
            0.0,
            p_now,
            p_b,
            false,
        )?;
        self.rows.clear();
        self.offs.clear();
        self.tags.clear();
        self.n_fs = 0;
        let z3 = Matrix3::zeros();
        let zv = Vector3::zeros();
        // eq. 22 generalised: moment about p_now of m (v tau + x tau^2 / 2) x (x - g)
        let mx = [z3, v_now.cross_matrix() * m, gm * (0.5 * m), z3];
        let m0 = [zv, gm * v_now * m, zv, zv];
        let fx = [Matrix3::identity() * m, z3, z3, z3];
        let f0 = [zv; 4];
        let sub = s.replan_subdivisions;
        push_poly_rows(
            &mut self.rows,
            &mut self.offs,
            &mut self.tags,
            &plan.phases[1],
            Phase::Swing,
            2,
            (&mx, &m0, &fx, &f0),
            t2p,
            sub,
        );
        // eq. 23 re-derived, s = t / T3 in [0, 1], moments about p_b
        let e = p_now + v_now * t2p - p_b;
        let q = e.cross_matrix() * t2p - v_now.cross_matrix() * (0.5 * t2p * t2p);
        let ev = e.cross(&v_now);
        let phi = [-4.0 / t3, 12.0 / t3, -12.0 / t3, 4.0 / t3];
        let h00 = [1.0, 0.0, -3.0, 2.0];
        let h10 = [0.0, 1.0, -2.0, 1.0];
        let h00dd = [-6.0, 12.0, 0.0, 0.0];
        let h10dd = [-4.0, 6.0, 0.0, 0.0];
        let mut mx = [z3; 4];
        let mut m0 = [zv; 4];
        let mut fx = [z3; 4];
        let mut f0 = [zv; 4];
        for k in 0..4 {
            mx[k] = q * (m * phi[k]) + gm * (m * (0.5 * t2p * t2p * h00[k] + t3 * t2p * h10[k]));
            m0[k] = ev * (m * phi[k]) + gm * (e * h00[k] + v_now * (t3 * h10[k])) * m;
            fx[k] = Matrix3::identity()
                * (m * (0.5 * t2p * t2p * h00dd[k] / (t3 * t3) + t2p * h10dd[k] / t3));
            f0[k] = (e * (h00dd[k] / (t3 * t3)) + v_now * (h10dd[k] / t3)) * m;
        }
        push_poly_rows(
            &mut self.rows,
            &mut self.offs,
            &mut self.tags,
            &plan.phases[2],
            Phase::PostSwing,
            3,
            (&mx, &m0, &fx, &f0),
            1.0,
            sub,
        );

        let (mut x, qp_status, iters) = solve_qp(&mut self.qp, &s, &self.rows, &self.offs);
        let plan = &mut self.plan;
        plan.qp_iterations = iters;
        let xn = x.norm();
        let (mut alpha, d) = if xn > 0.0 {
            (xn, x / xn)
        } else {
            (0.0, Vector3::zeros())
        };
        plan.alpha_clamped = false;
        if let Some(amax) = s.alpha_max {
            if alpha > amax {
                alpha = amax;
                x = d * amax;
                plan.alpha_clamped = true;
            }
        }
        plan.alpha = alpha;
        plan.beta = 0.0;
        plan.d = d;
        plan.x = x;
        // Table 2 knots, with the current velocity
        let p1 = p_now + v_now * t2p + x * (0.5 * t2p * t2p);
        let v1 = v_now + x * t2p;
        let start = Knot {
            t: t1 + t_now,
            p: p_now,
            v: v_now,
        };
        plan.knots = Knots {
            start,
            swing_start: start,
            post_swing_start: Knot {
                t: t1 + t2,
                p: p1,
                v: v1,
            },
            end: Knot {
                t: t1 + t2 + t3,
                p: p_b,
                v: Vector3::zeros(),
            },
        };
        plan.pieces = [
            hermite(t2p, p_now, v_now, p_now, v_now)?,
            hermite(t2p, p_now, v_now, p1, v1)?,
            hermite(t3, p1, v1, p_b, Vector3::zeros())?,
        ];
        plan.piece_starts = [t1 + t_now, t1 + t_now, t1 + t2];
        for phase in [Phase::Swing, Phase::PostSwing] {
            let i = phase.index();
            let (set, piece) = (&plan.phases[i], &plan.pieces[i]);
            piece_margins(set, piece, m, &g, phase, &mut plan.margins);
        }
        plan.status = final_status(
            plan,
            qp_status,
            (&self.rows, &self.offs, RowLayout::Listed(&self.tags)),
            s.margin_tolerance,
            false,
        );
        Ok(plan.status)
    }
}

fn check_state(p: &Vector3<f64>, v: &Vector3<f64>) -> Result<(), PlannerError> {
    if !p.iter().all(|x| x.is_finite()) {
        return Err(PlannerError::NonFinite {
            what: "p_now".into(),
        });
    }
    if !v.iter().all(|x| x.is_finite()) {
        return Err(PlannerError::NonFinite {
            what: "v_now".into(),
        });
    }
    Ok(())
}

/// One cubic Hermite piece of the trajectory (appendix 8.1) by `climb_core`'s checked
/// constructor; its error (a non-finite knot, impossible for validated input short of
/// overflow) becomes [`PlannerError::NonFinite`].
fn hermite(
    duration: f64,
    p_i: Vector3<f64>,
    v_i: Vector3<f64>,
    p_g: Vector3<f64>,
    v_g: Vector3<f64>,
) -> Result<HermitePiece3, PlannerError> {
    HermitePiece3::new(duration, p_i, v_i, p_g, v_g).map_err(|e| PlannerError::NonFinite {
        what: format!("trajectory knots ({e})"),
    })
}

/// Solves QP 15 / 24 with the configured backend; returns `x`, the status, iterations.
fn solve_qp(
    qp: &mut SmallQpSolver<3>,
    s: &PlannerSettings,
    rows: &[[f64; 3]],
    offs: &[f64],
) -> (Vector3<f64>, SmallQpStatus, usize) {
    let mut x = [0.0; 3];
    // rows and offsets are finite: checked after the assembly
    let out = qp.solve_unchecked(rows, offs, &mut x);
    if s.backend == QpBackend::Clarabel {
        if let Some((xc, it)) = crate::clarabel_qp::solve(rows, offs) {
            return (Vector3::from(xc), SmallQpStatus::Solved, it);
        }
    }
    (Vector3::from(x), out.status, out.iterations)
}

/// Fills the rows of eq. 14 of one phase: for foot `j` and sample `f`,
/// `U_f(mu_j) K_j [a f G ; b I]` and offsets `U_f(mu_j) K_j c`, where `(a, b) = (m / 2,
/// m kappa)` and `G = [g]x`, block by block (sample-major, then foot): the four friction rows
/// (`+f_x`, `-f_x`, `+f_y`, `-f_y`) of block `k` into `fric[4 k..4 k + 4]`, its normal-force
/// row (`f_z`) into `normal[k]` (the layout that `RowLayout::Blocks` names). Returns `false`
/// when the buffers are shorter than the blocks (a bug; the rows are then incomplete).
fn pyramid_rows(
    set: &PhaseSet,
    samples: &[f64],
    (a, b): (f64, f64),
    g: &Vector3<f64>,
    fric: (&mut [[f64; 3]], &mut [f64]),
    normal: (&mut [[f64; 3]], &mut [f64]),
    check: &mut f64x4,
) -> bool {
    let nf = set.feet.len();
    // N [a f G ; b I] = a f N [G ; 0] + b [xb ; yb], N [G ; 0] shared by the samples
    let (gt, gb) = set.n_times_gravity(g);
    let (xb, yb) = (set.xb * b, set.yb * b);
    let mut fblocks = fric.0.chunks_exact_mut(4).zip(fric.1.chunks_exact_mut(4));
    let mut nblocks = normal.0.iter_mut().zip(normal.1.iter_mut());
    for &f in samples {
        let af = a * f;
        let z = ZRows::new(&(gt * af + xb), &(gb * af + yb));
        for j in 0..nf {
            let (Some((r4, o4)), Some((rz, oz))) = (fblocks.next(), nblocks.next()) else {
                return false;
            };
            let (Ok(r4), Ok(o4)) = (
                <&mut [[f64; 3]; 4]>::try_from(r4),
                <&mut [f64; 4]>::try_from(o4),
            ) else {
                return false;
            };
            pyramid_rows_of_foot(set, j, &z, (r4, o4), (rz, oz), check);
        }
    }
    true
}

/// `z = N [a f G ; b I]` of one sample (6x3: moment rows `top`, force rows `bot`) stored by
/// rows in four packed lanes (the three columns, one per component of `x`, and a zero), so that
/// [`pyramid_rows_of_foot`] computes whole rows of a block at once.
struct ZRows {
    top: [f64x4; 3],
    bot: [f64x4; 3],
}

impl ZRows {
    fn new(zt: &Matrix3<f64>, zb: &Matrix3<f64>) -> Self {
        let rows = |m: &Matrix3<f64>| {
            std::array::from_fn(|i| f64x4::from([m[(i, 0)], m[(i, 1)], m[(i, 2)], 0.0]))
        };
        Self {
            top: rows(zt),
            bot: rows(zb),
        }
    }
}

/// The five rows of one block as values (off the hot path: the margins of the non-default
/// variants, the tests), from [`pyramid_rows_of_foot`].
struct BlockRows {
    r4: [[f64; 3]; 4],
    o4: [f64; 4],
    rz: [f64; 3],
    oz: f64,
    /// The finiteness lanes of the block.
    check: f64x4,
}

impl BlockRows {
    fn of(set: &PhaseSet, j: usize, z: &ZRows) -> Self {
        let mut b = Self {
            r4: [[0.0; 3]; 4],
            o4: [0.0; 4],
            rz: [0.0; 3],
            oz: 0.0,
            check: f64x4::ZERO,
        };
        pyramid_rows_of_foot(
            set,
            j,
            z,
            (&mut b.r4, &mut b.o4),
            (&mut b.rz, &mut b.oz),
            &mut b.check,
        );
        b
    }
}

/// The five rows and offsets of foot `j` for `z` (see [`pyramid_rows`]): friction rows into
/// `(r4, o4)`, the normal-force row into `(rz, oz)`; adds short partial sums of the 20 entries
/// to the four lanes of `check` (finite exactly when every entry is, barring an overflow of
/// the sum).
///
/// `B = W_j^-1 R_j^T (z_force - (p_j - r) x z_moment)` (the foot map of
/// [`PhaseSet::foot_map_mat`], equal to rounding, tested) and
/// the pyramid rows `+-B_x + mu~ B_z`, `+-B_y + mu~ B_z`, `B_z`, a row of `B` at a time over the
/// three columns in packed lanes (`wide::f64x4`): about half the instructions of the
/// column-by-column scalar form (measured), and no 3x3 `B` through memory (which stalled store
/// forwarding).
#[inline(always)]
fn pyramid_rows_of_foot(
    set: &PhaseSet,
    j: usize,
    z: &ZRows,
    (r4, o4): (&mut [[f64; 3]; 4], &mut [f64; 4]),
    (rz, oz): (&mut [f64; 3], &mut f64),
    check: &mut f64x4,
) {
    let q = set.p[j] - set.r;
    let rot = &set.r_wc[j];
    let mu = set.mu[j];
    let mt = mu * std::f64::consts::FRAC_1_SQRT_2;
    let kc = &set.kc[j];
    let kz = mt * kc[2];
    *oz = kc[2];
    *o4 = [kc[0] + kz, -kc[0] + kz, kc[1] + kz, -kc[1] + kz];
    let s = f64x4::splat;
    let (t, w) = (&z.top, &z.bot);
    let (q0, q1, q2) = (s(q[0]), s(q[1]), s(q[2]));
    let v0 = w[0] - (q1 * t[2] - q2 * t[1]);
    let v1 = w[1] - (q2 * t[0] - q0 * t[2]);
    let v2 = w[2] - (q0 * t[1] - q1 * t[0]);
    let col = |k: usize| s(rot[(0, k)]) * v0 + s(rot[(1, k)]) * v1 + s(rot[(2, k)]) * v2;
    let mu2 = s(mu * mu);
    let (bx, by, bz) = (col(0) * mu2, col(1) * mu2, col(2));
    let mz = s(mt) * bz;
    // -b + mz == mz - b exactly
    let rows = [mz + bx, mz - bx, mz + by, mz - by];
    for (out, row) in r4.iter_mut().zip(&rows) {
        let a = row.to_array();
        *out = [a[0], a[1], a[2]];
    }
    let a = bz.to_array();
    *rz = [a[0], a[1], a[2]];
    // finite exactly when every entry is (short sums, no long chain; the fourth lane is zero
    // and carries the offsets)
    let offs = f64x4::from([0.0, 0.0, 0.0, ((o4[0] + o4[1]) + (o4[2] + o4[3])) + kc[2]]);
    *check += ((rows[0] + rows[1]) + (rows[2] + rows[3])) + bz + offs;
}

/// `min_i rows[i] . x + offs[i]`.
fn min_value(rows: &[[f64; 3]], offs: &[f64], x: &Vector3<f64>) -> f64 {
    let (x0, x1, x2) = (x[0], x[1], x[2]);
    let mut best = f64::INFINITY;
    for (r, o) in rows.iter().zip(offs) {
        let v = r[0] * x0 + r[1] * x1 + r[2] * x2 + o;
        if v < best {
            best = v;
        }
    }
    best
}

/// Per-foot minimum of `D_x x + d_x` over one phase's rows (laid out as by [`pyramid_rows`]:
/// friction rows four per block, normal-force rows one per block).
fn block_margins(
    set: &PhaseSet,
    phase: Phase,
    (fr, fo): (&[[f64; 3]], &[f64]),
    (zr, zo): (&[[f64; 3]], &[f64]),
    x: &Vector3<f64>,
    margins: &mut [[Option<f64>; 3]],
) {
    let nf = set.feet.len();
    let ns = zr.len() / nf.max(1);
    let zero = *x == Vector3::zeros();
    for (j, &foot) in set.feet.iter().enumerate() {
        let mut best = f64::INFINITY;
        let mt = set.mu[j] * std::f64::consts::FRAC_1_SQRT_2;
        for si in 0..ns {
            let k = si * nf + j;
            let (o, oz) = (&fo[4 * k..4 * k + 4], zo[k]);
            let v = if zero {
                o.iter().fold(oz, |m, &v| if v < m { v } else { m })
            } else {
                // rows +f_x and -f_x (+f_y and -f_y) sum to 2 mu~ f_z: three dot products
                let dot = |r: &[f64; 3]| r[0] * x[0] + r[1] * x[1] + r[2] * x[2];
                let r = &fr[4 * k..4 * k + 4];
                let vz = dot(&zr[k]) + oz;
                let (vx, vy) = (dot(&r[0]) + o[0], dot(&r[2]) + o[2]);
                let two = 2.0 * mt * vz;
                let (ax, ay) = (if two - vx < vx { two - vx } else { vx }, {
                    let w = two - vy;
                    if w < vy { w } else { vy }
                });
                let vf = if ax < ay { ax } else { ay };
                if vz < vf { vz } else { vf }
            };
            if v < best {
                best = v;
            }
        }
        margins[foot][phase.index()] = Some(best);
    }
}

/// Status of a plan: the QP's infeasibility, else the worst checked margin below tolerance.
fn final_status(
    plan: &ClimbPlan,
    qp: SmallQpStatus,
    (rows, offs, layout): (&[[f64; 3]], &[f64], RowLayout<'_>),
    tol: f64,
    check_pre: bool,
) -> PlanStatus {
    if let SmallQpStatus::Infeasible { row, violation } = qp {
        // every QP row has a tag by construction; the fallback only avoids a panic
        debug_assert!(layout.tag(row).is_some());
        let (foot, phase) = layout
            .tag(row)
            .map_or((0, Phase::Swing), |t| (t.foot, t.phase));
        return PlanStatus::Infeasible(Infeasibility {
            foot,
            phase,
            violation,
        });
    }
    let mut worst: Option<Infeasibility> = None;
    for (foot, m) in plan.margins.iter().enumerate() {
        for phase in Phase::ALL {
            if phase == Phase::PreSwing && !check_pre {
                continue;
            }
            if let Some(v) = m[phase.index()] {
                if v < -tol && worst.is_none_or(|w| v < w.violation) {
                    worst = Some(Infeasibility {
                        foot,
                        phase,
                        violation: v,
                    });
                }
            }
        }
    }
    match (worst, qp) {
        (Some(w), _) => PlanStatus::Infeasible(w),
        (None, SmallQpStatus::MaxIterations) => {
            // not expected; report the most violated row at the returned x
            let x = plan.x;
            let mut best = (0, f64::INFINITY);
            for (i, (r, o)) in rows.iter().zip(offs).enumerate() {
                let v = r[0] * x[0] + r[1] * x[1] + r[2] * x[2] + o;
                if v < best.1 {
                    best = (i, v);
                }
            }
            match layout.tag(best.0) {
                Some(tag) => PlanStatus::Infeasible(Infeasibility {
                    foot: tag.foot,
                    phase: tag.phase,
                    violation: best.1.min(0.0),
                }),
                None => PlanStatus::Solved,
            }
        }
        (None, _) => PlanStatus::Solved,
    }
}

const BINOM: [[f64; 4]; 4] = [
    [1.0, 0.0, 0.0, 0.0],
    [1.0, 1.0, 0.0, 0.0],
    [1.0, 2.0, 1.0, 0.0],
    [1.0, 3.0, 3.0, 1.0],
];

/// Rows `b_i(x) >= 0` for the Bernstein coefficients of every pyramid row of every foot of
/// `set`, where the foot force is `K_j ([M(s) ; F(s)] + c)` with
/// `M(s) = sum_k s^k (mx_k x + m0_k)`, `F(s) = sum_k s^k (fx_k x + f0_k)`, `s in [0, len]`.
#[allow(clippy::type_complexity)]
fn push_poly_rows(
    rows: &mut Vec<[f64; 3]>,
    offs: &mut Vec<f64>,
    tags: &mut Vec<RowTag>,
    set: &PhaseSet,
    phase: Phase,
    deg: usize,
    (mx, m0, fx, f0): (
        &[Matrix3<f64>; 4],
        &[Vector3<f64>; 4],
        &[Matrix3<f64>; 4],
        &[Vector3<f64>; 4],
    ),
    len: f64,
    subdivisions: usize,
) {
    for (j, &foot) in set.feet.iter().enumerate() {
        let (k1, k2) = set.k_blocks(j);
        for (ci, u) in friction_pyramid(set.mu[j]).iter().enumerate() {
            let uv = Vector3::from(*u);
            let ku1 = k1.tr_mul(&uv);
            let ku2 = k2.tr_mul(&uv);
            // polynomial coefficients: value_k = gk[k] . x + hk[k]
            let mut gk = [Vector3::zeros(); 4];
            let mut hk = [0.0; 4];
            for k in 0..=deg {
                gk[k] = mx[k].tr_mul(&ku1) + fx[k].tr_mul(&ku2);
                hk[k] = m0[k].dot(&ku1) + f0[k].dot(&ku2);
            }
            hk[0] += uv.dot(&set.kc[j]);
            let h = len / subdivisions as f64;
            let mut sample = 0u8;
            for sub in 0..subdivisions {
                let s0 = h * sub as f64;
                // Taylor shift to s0 and scale by h: a_i = h^i sum_{k>=i} C(k,i) c_k s0^(k-i)
                let mut ag = [Vector3::zeros(); 4];
                let mut ah = [0.0; 4];
                for i in 0..=deg {
                    let hi = h.powi(i as i32);
                    for k in i..=deg {
                        let w = BINOM[k][i] * s0.powi((k - i) as i32) * hi;
                        ag[i] += gk[k] * w;
                        ah[i] += hk[k] * w;
                    }
                }
                let first = if sub == 0 { 0 } else { 1 };
                for bi in first..=deg {
                    let mut bg = Vector3::zeros();
                    let mut bh = 0.0;
                    for i in 0..=bi {
                        let w = BINOM[bi][i] / BINOM[deg][i];
                        bg += ag[i] * w;
                        bh += ah[i] * w;
                    }
                    rows.push([bg[0], bg[1], bg[2]]);
                    offs.push(bh);
                    tags.push(RowTag {
                        phase,
                        foot,
                        sample,
                        cone_row: ci as u8,
                    });
                    sample = sample.saturating_add(1);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::phase::tests::five_foot_sets;

    /// The packed-lane rows of a block equal the pyramid of eq. 6 applied, column by column, to
    /// the nalgebra foot map `W^-1 R^T (z_force - (p - r) x z_moment)`.
    #[test]
    fn packed_block_rows_equal_the_pyramid_of_the_foot_map() {
        let (_, sets) = five_foot_sets();
        for (k, set) in sets.iter().enumerate() {
            let zt = Matrix3::from_fn(|i, c| ((i * 3 + c + k) as f64 * 0.7).sin() * 30.0);
            let zb = Matrix3::from_fn(|i, c| ((i * 5 + c * 2 + k) as f64 * 1.1).cos() * 20.0);
            let z = ZRows::new(&zt, &zb);
            for j in 0..set.feet.len() {
                let BlockRows {
                    r4,
                    o4,
                    rz,
                    oz,
                    check,
                } = BlockRows::of(set, j, &z);
                let bm = set.foot_map_mat(j, &zt, &zb);
                let u = friction_pyramid(set.mu[j]);
                let kc = set.kc[j];
                let scale = 1.0 + bm.amax();
                for c in 0..3 {
                    let col = bm.column(c);
                    assert!((rz[c] - col[2]).abs() < 1e-13 * scale);
                    for (row, uc) in r4.iter().zip(&u[1..]) {
                        let want = uc[0] * col[0] + uc[1] * col[1] + uc[2] * col[2];
                        assert!((row[c] - want).abs() < 1e-13 * scale, "set {k} foot {j}");
                    }
                }
                assert_eq!(oz, kc[2]);
                for (o, uc) in o4.iter().zip(&u[1..]) {
                    let want = uc[0] * kc[0] + uc[1] * kc[1] + uc[2] * kc[2];
                    assert!((o - want).abs() < 1e-13 * (1.0 + kc.amax()));
                }
                assert!(check.to_array().iter().all(|v| v.is_finite()));
            }
        }
    }
}
