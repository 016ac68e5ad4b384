//! The JSON form of a plan (output of `slip-bench plan`, `docs/step-input.md`).

use std::collections::BTreeMap;

use serde::Serialize;

use crate::phase::Phase;
use crate::plan::{Knot, PlanStatus};
use crate::planner::Planner;
use crate::problem::StepProblem;

/// One knot in the JSON output.
#[derive(Debug, Clone, Serialize)]
pub struct KnotOutput {
    /// Time from the start of the step, s.
    pub t: f64,
    /// CoM position in `W`, m.
    pub p: [f64; 3],
    /// CoM velocity in `W`, m/s.
    pub v: [f64; 3],
}

impl From<&Knot> for KnotOutput {
    fn from(k: &Knot) -> Self {
        Self {
            t: k.t,
            p: k.p.into(),
            v: k.v.into(),
        }
    }
}

/// Friction margins of one foot, N (`null` when not in contact / not checked).
#[derive(Debug, Clone, Serialize)]
pub struct MarginOutput {
    /// Pre-swing phase.
    pub pre_swing: Option<f64>,
    /// Swing phase.
    pub swing: Option<f64>,
    /// Post-swing phase.
    pub post_swing: Option<f64>,
}

/// The worst violation of an infeasible plan.
#[derive(Debug, Clone, Serialize)]
pub struct ViolationOutput {
    /// Foot name.
    pub foot: String,
    /// `"pre_swing"`, `"swing"` or `"post_swing"`.
    pub phase: &'static str,
    /// Value of the violated pyramid row, N (negative).
    pub violation: f64,
}

/// A plan as JSON: `status`, `alpha`, `beta`, `d`, `x`, `gamma`, `knots`, `margins`, `D_x`,
/// `d_x`, and `worst_violation` when infeasible.
#[derive(Debug, Clone, Serialize)]
pub struct PlanOutput {
    /// `"solved"` or `"infeasible"`.
    pub status: &'static str,
    /// Present when infeasible.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub worst_violation: Option<ViolationOutput>,
    /// `alpha`, m/s^2.
    pub alpha: f64,
    /// `beta`, m/s^2.
    pub beta: f64,
    /// `d` (unit, `W`).
    pub d: [f64; 3],
    /// `x = beta d`, m/s^2.
    pub x: [f64; 3],
    /// `gamma*` (eq. 11).
    pub gamma: f64,
    /// Whether the optional alpha clamp acted.
    pub alpha_clamped: bool,
    /// Knots: `start`, `swing_start`, `post_swing_start`, `end`.
    pub knots: BTreeMap<&'static str, KnotOutput>,
    /// Margins per foot name.
    pub margins: BTreeMap<String, MarginOutput>,
    /// `D_x` rows.
    #[serde(rename = "D_x")]
    pub d_x_matrix: Vec<[f64; 3]>,
    /// `d_x`.
    pub d_x: Vec<f64>,
}

impl PlanOutput {
    /// The JSON view of `planner`'s last plan of `problem`.
    #[must_use]
    pub fn new(planner: &Planner, problem: &StepProblem) -> Self {
        let plan = planner.climb_plan();
        let name = |i: usize| {
            problem
                .feet
                .get(i)
                .map_or_else(|| i.to_string(), |f| f.name.clone())
        };
        let (status, worst_violation) = match plan.status() {
            PlanStatus::Solved => ("solved", None),
            PlanStatus::Infeasible(inf) => (
                "infeasible",
                Some(ViolationOutput {
                    foot: name(inf.foot),
                    phase: inf.phase.name(),
                    violation: inf.violation,
                }),
            ),
        };
        let k = plan.knots();
        let knots = BTreeMap::from([
            ("start", KnotOutput::from(&k.start)),
            ("swing_start", KnotOutput::from(&k.swing_start)),
            ("post_swing_start", KnotOutput::from(&k.post_swing_start)),
            ("end", KnotOutput::from(&k.end)),
        ]);
        let margins = (0..problem.feet.len())
            .map(|i| {
                (
                    name(i),
                    MarginOutput {
                        pre_swing: plan.margin(i, Phase::PreSwing),
                        swing: plan.margin(i, Phase::Swing),
                        post_swing: plan.margin(i, Phase::PostSwing),
                    },
                )
            })
            .collect();
        let c = planner.constraints();
        // the documented row order (docs/step-input.md): phase, sample, foot, pyramid row; the
        // planner stores the friction rows first (the QP's rows), then the normal-force rows
        let mut order: Vec<usize> = (0..c.d_x.len()).collect();
        if !matches!(plan.kind(), crate::PlanKind::SwingReplan { .. }) {
            order.sort_by_key(|&i| {
                c.tag(i)
                    .map(|t| (t.phase.index(), t.sample, t.foot, t.cone_row))
            });
        }
        Self {
            status,
            worst_violation,
            alpha: plan.alpha(),
            beta: plan.beta(),
            d: plan.d().into(),
            x: plan.x().into(),
            gamma: plan.gamma(),
            alpha_clamped: plan.alpha_clamped(),
            knots,
            margins,
            d_x_matrix: order.iter().map(|&i| c.d_x_rows[i]).collect(),
            d_x: order.iter().map(|&i| c.d_x[i]).collect(),
        }
    }

    /// Pretty-printed JSON.
    #[must_use]
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }
}
