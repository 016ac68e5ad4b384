//! Contact set of one phase: the centroidal matrices of eqs. 7 and 9 and the weighted inverse
//! of appendix 8.2.

#[cfg(test)]
use nalgebra::Matrix6x3;
use nalgebra::{Matrix3, Vector3, Vector6};

use crate::problem::StepProblem;

/// The three phases of Table 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Phase {
    /// (1) pre-swing: full support, all feet at their initial positions, duration `T1`.
    PreSwing,
    /// (2) swing: every foot but the swing foot, duration `T2`.
    Swing,
    /// (3) post-swing: all feet, the swing foot at its landing position, duration `T3`.
    PostSwing,
}

impl Phase {
    /// All phases in time order.
    pub const ALL: [Phase; 3] = [Phase::PreSwing, Phase::Swing, Phase::PostSwing];

    /// Index 0, 1, 2 in time order.
    #[must_use]
    pub fn index(self) -> usize {
        match self {
            Phase::PreSwing => 0,
            Phase::Swing => 1,
            Phase::PostSwing => 2,
        }
    }

    /// Snake-case name (`"pre_swing"`, `"swing"`, `"post_swing"`), as in the JSON output.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Phase::PreSwing => "pre_swing",
            Phase::Swing => "swing",
            Phase::PostSwing => "post_swing",
        }
    }
}

impl std::fmt::Display for Phase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Phase::PreSwing => "pre-swing",
            Phase::Swing => "swing",
            Phase::PostSwing => "post-swing",
        })
    }
}

/// The friction pyramid of eq. 6: rows `f_z`, `+-f_x + mu~ f_z`, `+-f_y + mu~ f_z`,
/// `mu~ = mu / sqrt(2)` (inscribed in the exact cone). Each row is `u` with `u . f >= 0`.
#[must_use]
pub fn friction_pyramid(mu: f64) -> [[f64; 3]; 5] {
    let m = mu * std::f64::consts::FRAC_1_SQRT_2;
    [
        [0.0, 0.0, 1.0],
        [1.0, 0.0, m],
        [-1.0, 0.0, m],
        [0.0, 1.0, m],
        [0.0, -1.0, m],
    ]
}

/// Contact set, weighted inverse and constant term of one phase (allocation-free after the
/// first use with a given number of feet).
///
/// The weighted inverse `A^-1_W = W^-1 A^T N` of appendix 8.2, `N = (A W^-1 A^T)^-1`, is kept
/// in factored form: the 6x6 `N` by 3x3 blocks (`si`, `xb`, `yb`) and, per foot, `R_i`,
/// `p_i - r` and `mu_i`, so that foot `i`'s force for a wrench `w` is
/// `K_i w = W_i^-1 R_i^T ((N w)_force - (p_i - r) x (N w)_moment)` (the rows of `A^-1_W`
/// belonging to foot `i`). `K1_i`, `K2_i` (moment and force columns) are formed only where a
/// caller needs them ([`PhaseSet::k_blocks`]).
#[derive(Debug, Clone, Default)]
pub(crate) struct PhaseSet {
    /// Whether the phase is part of the current plan.
    pub active: bool,
    /// Foot indices (into the problem) in contact in this phase.
    pub feet: Vec<usize>,
    /// Contact positions in `W`, m.
    pub p: Vec<Vector3<f64>>,
    /// Contact orientations `R_WC`.
    pub r_wc: Vec<Matrix3<f64>>,
    /// Friction coefficients.
    pub mu: Vec<f64>,
    /// Magnet forces (magnitudes), N.
    pub f_m: Vec<f64>,
    /// Moment reference point `r` in `W`, m (`p_b` in eqs. 7 and 9, `p_now` in eq. 22).
    pub r: Vector3<f64>,
    /// `c = [L_dot - sum (p_i - r) x R_i f_m,i ; -m g - sum R_i f_m,i]` (eqs. 7, 9).
    pub c: Vector6<f64>,
    /// `N = (A W^-1 A^T)^-1 = [[si, xb], [xb^T, yb]]` by 3x3 blocks (moment, force).
    pub si: Matrix3<f64>,
    /// See `si`.
    pub xb: Matrix3<f64>,
    /// See `si`.
    pub yb: Matrix3<f64>,
    /// `K_i c`, the force of foot i for zero CoM acceleration and zero offset from `r`.
    pub kc: Vec<Vector3<f64>>,
}

/// Summed terms of `M = A W^-1 A^T` (blocks `m11, m12, m22`) and of the magnet wrench over the
/// feet of a contact set, about a reference point `r`: per foot
/// `S = R diag(mu^2, mu^2, 1) R^T = mu^2 I + (1 - mu^2) n n^T`, `P = [p - r]x`,
/// `[[P S P^T, P S], [S P^T, S]]`. The symmetric blocks are kept as upper triangles
/// `(00, 01, 02, 11, 12, 22)`, `m12` row-major.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FootTerms {
    m11: [f64; 6],
    m12: [f64; 9],
    m22: [f64; 6],
    mag_moment: [f64; 3],
    mag_force: [f64; 3],
}

/// Index pairs of the upper triangle, in the order of [`FootTerms`].
const UPPER: [(usize, usize); 6] = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];

fn symmetric(u: &[f64; 6]) -> Matrix3<f64> {
    Matrix3::new(u[0], u[1], u[2], u[1], u[3], u[4], u[2], u[4], u[5])
}

impl FootTerms {
    fn zero() -> Self {
        Self {
            m11: [0.0; 6],
            m12: [0.0; 9],
            m22: [0.0; 6],
            mag_moment: [0.0; 3],
            mag_force: [0.0; 3],
        }
    }

    /// Adds one foot at `p` (contact frame `r_wc`, friction `mu`, magnet `f_m`) about `r`.
    /// With `n` the normal (z of `C`), `w = 1 - mu^2`, `q = p - r`:
    /// `S = mu^2 I + w n n^T`, `P S = mu^2 [q]x + w (q x n) n^T`,
    /// `P S P^T = mu^2 (|q|^2 I - q q^T) + w (q x n)(q x n)^T`, and the magnet wrench
    /// `R f_m,i = -f_m n`, moment `-f_m q x n`.
    #[inline]
    fn add_foot(
        &mut self,
        p: &Vector3<f64>,
        r_wc: &Matrix3<f64>,
        mu: f64,
        f_m: f64,
        r: &Vector3<f64>,
    ) {
        let mu2 = mu * mu;
        let w = 1.0 - mu2;
        let n = [r_wc[(0, 2)], r_wc[(1, 2)], r_wc[(2, 2)]];
        let q = [p[0] - r[0], p[1] - r[1], p[2] - r[2]];
        let qn = [
            q[1] * n[2] - q[2] * n[1],
            q[2] * n[0] - q[0] * n[2],
            q[0] * n[1] - q[1] * n[0],
        ];
        let wn = [w * n[0], w * n[1], w * n[2]];
        let wqn = [w * qn[0], w * qn[1], w * qn[2]];
        let mq = [mu2 * q[0], mu2 * q[1], mu2 * q[2]];
        let qq = mq[0] * q[0] + mq[1] * q[1] + mq[2] * q[2];
        for (e, &(k, c)) in UPPER.iter().enumerate() {
            let d = if k == c { 1.0 } else { 0.0 };
            self.m22[e] += wn[k] * n[c] + d * mu2;
            self.m11[e] += wqn[k] * qn[c] - mq[k] * q[c] + d * qq;
        }
        for k in 0..3 {
            for c in 0..3 {
                self.m12[3 * k + c] += qn[k] * wn[c];
            }
        }
        // + mu^2 [q]x
        self.m12[1] -= mq[2];
        self.m12[2] += mq[1];
        self.m12[3] += mq[2];
        self.m12[5] -= mq[0];
        self.m12[6] -= mq[1];
        self.m12[7] += mq[0];
        for k in 0..3 {
            self.mag_moment[k] -= qn[k] * f_m;
            self.mag_force[k] -= n[k] * f_m;
        }
    }
}

/// Fills the swing and post-swing contact sets (and the pre-swing set when `pre_swing`) of
/// `problem`, with moments about `r_swing` (swing set) and `r_post` (the others). When both
/// are the same point the stance feet's terms of `A W^-1 A^T` are computed once and shared:
/// the swing set is the stance, the post-swing set adds the landed swing foot, the pre-swing
/// set the swing foot at its start. Returns the first phase (swing, post-swing, pre-swing)
/// whose `A W^-1 A^T` is singular.
pub(crate) fn compute_sets(
    sets: &mut [PhaseSet; 3],
    problem: &StepProblem,
    r_swing: Vector3<f64>,
    r_post: Vector3<f64>,
    pre_swing: bool,
) -> Result<(), Phase> {
    let sw = problem.swing_foot;
    let target = problem.swing_target();
    for (k, phase) in [
        (1, Phase::Swing),
        (2, Phase::PostSwing),
        (0, Phase::PreSwing),
    ] {
        if k == 0 && !pre_swing {
            sets[0].active = false;
            continue;
        }
        sets[k].fill(problem, phase);
    }
    let f = &problem.feet[sw];
    if r_swing == r_post {
        let r = r_swing;
        let mut stance = FootTerms::zero();
        for (i, foot) in problem.feet.iter().enumerate() {
            if i != sw {
                stance.add_foot(&foot.p_WC, &foot.R_WC, foot.mu, foot.f_m, &r);
            }
        }
        if !sets[1].finish(problem, &stance, r) {
            return Err(Phase::Swing);
        }
        let mut post = stance;
        post.add_foot(&target, &f.R_WC, f.mu, f.f_m, &r);
        if !sets[2].finish(problem, &post, r) {
            return Err(Phase::PostSwing);
        }
        if pre_swing {
            let mut pre = stance;
            pre.add_foot(&f.p_WC, &f.R_WC, f.mu, f.f_m, &r);
            if !sets[0].finish(problem, &pre, r) {
                return Err(Phase::PreSwing);
            }
        }
    } else {
        for (k, phase, r) in [
            (1, Phase::Swing, r_swing),
            (2, Phase::PostSwing, r_post),
            (0, Phase::PreSwing, r_post),
        ] {
            if k == 0 && !pre_swing {
                continue;
            }
            let set = &sets[k];
            let mut sum = FootTerms::zero();
            for j in 0..set.feet.len() {
                sum.add_foot(&set.p[j], &set.r_wc[j], set.mu[j], set.f_m[j], &r);
            }
            if !sets[k].finish(problem, &sum, r) {
                return Err(phase);
            }
        }
    }
    Ok(())
}

impl PhaseSet {
    /// Copies the contact set of `phase` from `problem`.
    fn fill(&mut self, problem: &StepProblem, phase: Phase) {
        self.active = true;
        self.feet.clear();
        self.p.clear();
        self.r_wc.clear();
        self.mu.clear();
        self.f_m.clear();
        let target = problem.swing_target();
        for (i, f) in problem.feet.iter().enumerate() {
            let p = match phase {
                Phase::PreSwing => f.p_WC,
                Phase::Swing if i == problem.swing_foot => continue,
                Phase::Swing => f.p_WC,
                Phase::PostSwing if i == problem.swing_foot => target,
                Phase::PostSwing => f.p_WC,
            };
            self.feet.push(i);
            self.p.push(p);
            self.r_wc.push(f.R_WC);
            self.mu.push(f.mu);
            self.f_m.push(f.f_m);
        }
    }

    /// From the summed terms of this set's feet about `r`: `N` by blocks, `c` and `K_i c`.
    /// Returns `false` when `A W^-1 A^T` is (numerically) singular.
    fn finish(&mut self, problem: &StepProblem, t: &FootTerms, r: Vector3<f64>) -> bool {
        self.r = r;
        // M^-1 by blocks (M22 = sum S_i is SPD; Schur complement of M22):
        //   Ai = M22^-1, Si = (M11 - M12 Ai M12^T)^-1, X = -Si M12 Ai, Y = Ai - X^T M12 Ai
        //   M^-1 = [[Si, X], [X^T, Y]]
        // Each inverse as adjugate / determinant, the products taken on the adjugate while
        // the division runs (two divisions off the dependency chain of the plan, measured)
        let m12 = Matrix3::from_row_slice(&t.m12);
        let Some((adj22, det22)) = spd_adjugate(&symmetric(&t.m22)) else {
            return false;
        };
        let inv22 = 1.0 / det22;
        let m12_adj = m12 * adj22;
        let schur = symmetric(&t.m11) - (m12_adj * m12.transpose()) * inv22;
        let Some((adj_s, det_s)) = spd_adjugate(&schur) else {
            return false;
        };
        let inv_s = 1.0 / det_s;
        let bai = m12_adj * inv22;
        let adj_s_bai = adj_s * bai;
        let si = adj_s * inv_s;
        let x = -(adj_s_bai * inv_s);
        let y = adj22 * inv22 - x.transpose() * bai;
        let m = problem.mass;
        let c_mom = problem.angular_momentum_rate - Vector3::from(t.mag_moment);
        let c_force = -problem.gravity * m - Vector3::from(t.mag_force);
        let mut c = Vector6::zeros();
        c.fixed_rows_mut::<3>(0).copy_from(&c_mom);
        c.fixed_rows_mut::<3>(3).copy_from(&c_force);
        self.c = c;
        self.si = si;
        self.xb = x;
        self.yb = y;
        // N c split: top = Si c_m + X c_f, bottom = X^T c_m + Y c_f
        let nc_top = si * c_mom + x * c_force;
        let nc_bot = x.tr_mul(&c_mom) + y * c_force;
        let n = self.feet.len();
        self.kc.resize(n, Vector3::zeros());
        for j in 0..n {
            self.kc[j] = self.foot_map(j, &nc_top, &nc_bot);
        }
        true
    }

    /// `W_j^-1 R_j^T (z_force - (p_j - r) x z_moment)`: foot `j`'s force for a wrench whose
    /// image by `N` is `(z_moment, z_force)`.
    #[inline]
    pub fn foot_map(&self, j: usize, z_top: &Vector3<f64>, z_bot: &Vector3<f64>) -> Vector3<f64> {
        let q = self.p[j] - self.r;
        let v = z_bot - q.cross(z_top);
        let mut out = self.r_wc[j].tr_mul(&v);
        let mu2 = self.mu[j] * self.mu[j];
        out[0] *= mu2;
        out[1] *= mu2;
        out
    }

    /// [`PhaseSet::foot_map`] applied to the three columns of `(z_top, z_bot)` (6x3).
    #[inline]
    pub fn foot_map_mat(
        &self,
        j: usize,
        z_top: &Matrix3<f64>,
        z_bot: &Matrix3<f64>,
    ) -> Matrix3<f64> {
        let q = self.p[j] - self.r;
        let v = z_bot - cross_mul(&q, z_top);
        let mut out = self.r_wc[j].tr_mul(&v);
        let mu2 = self.mu[j] * self.mu[j];
        for col in 0..3 {
            out[(0, col)] *= mu2;
            out[(1, col)] *= mu2;
        }
        out
    }

    /// `N [G ; 0]` as (moment, force) 3x3 blocks, `G = [g]x` (`M [g]x` row by row: row `i`
    /// is `m_i x g`).
    #[inline]
    pub fn n_times_gravity(&self, g: &Vector3<f64>) -> (Matrix3<f64>, Matrix3<f64>) {
        let mut top = Matrix3::zeros();
        let mut bot = Matrix3::zeros();
        for i in 0..3 {
            let (a, b, c) = (self.si[(i, 0)], self.si[(i, 1)], self.si[(i, 2)]);
            top[(i, 0)] = b * g[2] - c * g[1];
            top[(i, 1)] = c * g[0] - a * g[2];
            top[(i, 2)] = a * g[1] - b * g[0];
            // rows of xb^T are the columns of xb
            let (a, b, c) = (self.xb[(0, i)], self.xb[(1, i)], self.xb[(2, i)]);
            bot[(i, 0)] = b * g[2] - c * g[1];
            bot[(i, 1)] = c * g[0] - a * g[2];
            bot[(i, 2)] = a * g[1] - b * g[0];
        }
        (top, bot)
    }

    /// `K1_j`, `K2_j`: foot `j`'s rows of `A^-1_W = W^-1 A^T (A W^-1 A^T)^-1` (appendix 8.2),
    /// acting on the moment (`K1`) and on the force (`K2`).
    pub fn k_blocks(&self, j: usize) -> (Matrix3<f64>, Matrix3<f64>) {
        (
            self.foot_map_mat(j, &self.si, &self.xb.transpose()),
            self.foot_map_mat(j, &self.xb, &self.yb),
        )
    }

    #[cfg(test)]
    /// `A_i = [[p_i - r]x R_i ; R_i]` (6x3), the columns of `A_s` / `A_f` of eqs. 7, 9 for
    /// foot `j` of this phase.
    pub fn a_block(&self, j: usize) -> Matrix6x3<f64> {
        let mut a = Matrix6x3::zeros();
        let rot = self.r_wc[j];
        a.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&((self.p[j] - self.r).cross_matrix() * rot));
        a.fixed_view_mut::<3, 3>(3, 0).copy_from(&rot);
        a
    }

    /// Contact force of foot `j` (in its contact frame, N) for the CoM state `(p, a)`:
    /// `f_j = K_j ([m (p - r) x (a - g) ; m a] + c)`.
    pub fn force(
        &self,
        j: usize,
        mass: f64,
        gravity: &Vector3<f64>,
        p: &Vector3<f64>,
        a: &Vector3<f64>,
    ) -> Vector3<f64> {
        let w_top = (p - self.r).cross(&(a - gravity)) * mass;
        let w_bot = a * mass;
        let z_top = self.si * w_top + self.xb * w_bot;
        let z_bot = self.xb.tr_mul(&w_top) + self.yb * w_bot;
        self.foot_map(j, &z_top, &z_bot) + self.kc[j]
    }
}

/// `[q]x M`, column by column (`q x m_k`): half the flops of the 3x3 product.
#[inline]
fn cross_mul(q: &Vector3<f64>, m: &Matrix3<f64>) -> Matrix3<f64> {
    let mut out = Matrix3::zeros();
    for k in 0..3 {
        let (a, b, c) = (m[(0, k)], m[(1, k)], m[(2, k)]);
        out[(0, k)] = q[1] * c - q[2] * b;
        out[(1, k)] = q[2] * a - q[0] * c;
        out[(2, k)] = q[0] * b - q[1] * a;
    }
    out
}

/// Adjugate and determinant of a symmetric positive-definite 3x3 matrix (its inverse is
/// `adj / det`); `None` unless Sylvester's criterion holds with a margin relative to the scale
/// (singular, indefinite or NaN).
fn spd_adjugate(a: &Matrix3<f64>) -> Option<(Matrix3<f64>, f64)> {
    let (a00, a01, a02) = (a[(0, 0)], a[(0, 1)], a[(0, 2)]);
    let (a11, a12, a22) = (a[(1, 1)], a[(1, 2)], a[(2, 2)]);
    let c00 = a11 * a22 - a12 * a12;
    let c01 = a02 * a12 - a01 * a22;
    let c02 = a01 * a12 - a02 * a11;
    let c11 = a00 * a22 - a02 * a02;
    let c12 = a01 * a02 - a00 * a12;
    let c22 = a00 * a11 - a01 * a01;
    let det = a00 * c00 + a01 * c01 + a02 * c02;
    let tr = a00 + a11 + a22;
    let tol = 1e-12 * tr;
    // leading minors a00, c22, det positive (relative to the trace)
    let positive = a00 > tol && c22 > tol * tr && det > tol * tr * tr;
    if !positive {
        return None;
    }
    Some((
        Matrix3::new(c00, c01, c02, c01, c11, c12, c02, c12, c22),
        det,
    ))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::problem::{FootContact, PhaseDurations};
    use nalgebra::{DMatrix, Rotation3};

    /// Five non-coplanar feet with different orientations, `mu` and `f_m` (foot 1 swings):
    /// the unit tests' contact sets.
    pub(crate) fn five_foot_problem() -> StepProblem {
        let feet: Vec<FootContact> = (0..5)
            .map(|i| {
                let a = i as f64 * 1.3;
                FootContact {
                    name: format!("F{i}"),
                    p_WC: Vector3::new(0.2 * a.cos(), 0.2 * a.sin(), 0.03 * (i as f64 - 2.0)),
                    R_WC: Rotation3::from_euler_angles(0.2 * a.sin(), 0.3 * a.cos(), a)
                        .into_inner(),
                    mu: 0.3 + 0.1 * i as f64,
                    f_m: 10.0 * i as f64,
                }
            })
            .collect();
        StepProblem::new(
            5.0,
            feet,
            1,
            Vector3::new(0.05, 0.0, 0.0),
            Vector3::new(0.0, 0.0, 0.1),
            Vector3::new(0.01, 0.0, 0.1),
            PhaseDurations::new(0.2, 0.3, 0.1),
        )
    }

    /// [`five_foot_problem`] and its three contact sets, moments about `p_b`.
    pub(crate) fn five_foot_sets() -> (StepProblem, [PhaseSet; 3]) {
        let problem = five_foot_problem();
        let mut sets: [PhaseSet; 3] = Default::default();
        let r = problem.com_goal;
        assert!(compute_sets(&mut sets, &problem, r, r, true).is_ok());
        (problem, sets)
    }

    #[test]
    fn weighted_inverse_is_a_right_inverse_and_matches_the_formula() {
        let (problem, sets) = five_foot_sets();
        let r = problem.com_goal;
        // the shared computation equals the separate one (moments about two points)
        let mut other: [PhaseSet; 3] = Default::default();
        let r2 = r + Vector3::new(0.01, -0.02, 0.03);
        assert!(compute_sets(&mut other, &problem, r2, r, true).is_ok());
        for k in [0, 2] {
            assert!((sets[k].si - other[k].si).amax() < 1e-9);
            assert!((sets[k].yb - other[k].yb).amax() < 1e-9);
        }
        let set = &sets[2];
        let n = set.feet.len();
        // dense A (6 x 3n), W^-1, direct formula
        let mut a = DMatrix::<f64>::zeros(6, 3 * n);
        let mut winv = DMatrix::<f64>::zeros(3 * n, 3 * n);
        for j in 0..n {
            a.view_mut((0, 3 * j), (6, 3)).copy_from(&set.a_block(j));
            let mu2 = set.mu[j] * set.mu[j];
            winv[(3 * j, 3 * j)] = mu2;
            winv[(3 * j + 1, 3 * j + 1)] = mu2;
            winv[(3 * j + 2, 3 * j + 2)] = 1.0;
        }
        let m = &a * &winv * a.transpose();
        let k_direct = &winv * a.transpose() * m.try_inverse().unwrap();
        let mut ak = nalgebra::Matrix6::<f64>::zeros();
        for j in 0..n {
            let kd = k_direct.view((3 * j, 0), (3, 6));
            let mut kj = nalgebra::Matrix3x6::<f64>::zeros();
            let (k1, k2) = set.k_blocks(j);
            kj.fixed_view_mut::<3, 3>(0, 0).copy_from(&k1);
            kj.fixed_view_mut::<3, 3>(0, 3).copy_from(&k2);
            assert!((kd - kj).amax() < 1e-9, "foot {j}");
            assert!((set.kc[j] - kj * set.c).amax() < 1e-9);
            ak += set.a_block(j) * kj;
        }
        assert!((ak - nalgebra::Matrix6::identity()).amax() < 1e-10);
    }
}
