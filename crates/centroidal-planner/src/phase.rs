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
    /// `K1_i`, `K2_i`: foot i's rows of `A^-1_W = W^-1 A^T (A W^-1 A^T)^-1` (appendix 8.2),
    /// acting on the moment (`K1`) and on the force (`K2`).
    pub k1: Vec<Matrix3<f64>>,
    /// See `k1`.
    pub k2: Vec<Matrix3<f64>>,
    /// Moment reference point `r` in `W`, m (`p_b` in eqs. 7 and 9, `p_a` in eq. 22).
    pub r: Vector3<f64>,
    /// `c = [L_dot - sum (p_i - r) x R_i f_m,i ; -m g - sum R_i f_m,i]` (eqs. 7, 9).
    pub c: Vector6<f64>,
    /// `K_i c`, the force of foot i for zero CoM acceleration and zero offset from `r`.
    pub kc: Vec<Vector3<f64>>,
}

impl PhaseSet {
    /// Fills the contact set of `phase` with moment reference `r`. Returns `false` when
    /// `A W^-1 A^T` is (numerically) singular.
    pub fn compute(&mut self, problem: &StepProblem, phase: Phase, r: Vector3<f64>) -> bool {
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
        self.r = r;
        let n = self.feet.len();
        // M = A W^-1 A^T by blocks (A_i = [[p_i - r]x R_i ; R_i]):
        //   S_i = R_i diag(mu^2, mu^2, 1) R_i^T = mu^2 I + (1 - mu^2) n_i n_i^T
        //   M = sum [[P S P^T, P S], [S P^T, S]],  P = [p_i - r]x
        // and the magnet wrench of c.
        let mut m11 = Matrix3::<f64>::zeros();
        let mut m12 = Matrix3::<f64>::zeros();
        let mut m22 = Matrix3::<f64>::zeros();
        let mut mag_moment = Vector3::zeros();
        let mut mag_force = Vector3::zeros();
        self.kc.resize(n, Vector3::zeros());
        for j in 0..n {
            let mu2 = self.mu[j] * self.mu[j];
            let nz = self.r_wc[j].column(2).into_owned();
            let s = Matrix3::from_diagonal_element(mu2) + (nz * nz.transpose()) * (1.0 - mu2);
            let q = self.p[j] - r;
            let ps = cross_mul(&q, &s);
            m11 += mul_cross_t(&ps, &q); // P S P^T
            m12 += ps;
            m22 += s;
            // R_i f_m,i = -f_m n_i  (f_m,i = (0, 0, -f_m) in C)
            let fm_w = nz * (-self.f_m[j]);
            mag_moment += (self.p[j] - r).cross(&fm_w);
            mag_force += fm_w;
        }
        // M^-1 by blocks (M22 = sum S_i is SPD; Schur complement of M22):
        //   Ai = M22^-1, Si = (M11 - M12 Ai M12^T)^-1, X = -Si M12 Ai, Y = Ai - X^T M12 Ai
        //   M^-1 = [[Si, X], [X^T, Y]]
        let Some(ai) = spd_inverse(&m22) else {
            return false;
        };
        let bai = m12 * ai;
        let schur = m11 - bai * m12.transpose();
        let Some(si) = spd_inverse(&schur) else {
            return false;
        };
        let x = -(si * bai);
        let xt = x.transpose();
        let y = ai - xt * bai;
        let m = problem.mass;
        let l_dot = problem.angular_momentum_rate;
        let c_mom = l_dot - mag_moment;
        let c_force = -problem.gravity * m - mag_force;
        let mut c = Vector6::zeros();
        c.fixed_rows_mut::<3>(0).copy_from(&c_mom);
        c.fixed_rows_mut::<3>(3).copy_from(&c_force);
        self.c = c;
        // N c split: top = Si c_m + X c_f, bottom = X^T c_m + Y c_f
        let nc_top = si * c_mom + x * c_force;
        let nc_bot = xt * c_mom + y * c_force;
        self.k1.resize(n, Matrix3::zeros());
        self.k2.resize(n, Matrix3::zeros());
        for j in 0..n {
            // K_j = W_j^-1 R_j^T (N_bot - P N_top) = W^-1 R^T [X^T - P Si | Y - P X]
            let q = self.p[j] - r;
            let mut wrt = self.r_wc[j].transpose();
            let mu2 = self.mu[j] * self.mu[j];
            for col in 0..3 {
                wrt[(0, col)] *= mu2;
                wrt[(1, col)] *= mu2;
            }
            self.k1[j] = wrt * (xt - cross_mul(&q, &si));
            self.k2[j] = wrt * (y - cross_mul(&q, &x));
            self.kc[j] = wrt * (nc_bot - q.cross(&nc_top));
        }
        true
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
        let mut w = Vector6::zeros();
        w.fixed_rows_mut::<3>(0)
            .copy_from(&((p - self.r).cross(&(a - gravity)) * mass));
        w.fixed_rows_mut::<3>(3).copy_from(&(a * mass));
        self.k1[j] * w.fixed_rows::<3>(0) + self.k2[j] * w.fixed_rows::<3>(3) + self.kc[j]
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

/// `M [q]x^T = -M [q]x`, row by row (`q x m_i` for row `m_i`).
#[inline]
fn mul_cross_t(m: &Matrix3<f64>, q: &Vector3<f64>) -> Matrix3<f64> {
    let mut out = Matrix3::zeros();
    for i in 0..3 {
        let (a, b, c) = (m[(i, 0)], m[(i, 1)], m[(i, 2)]);
        // row_i(M) [q]x^T = (q x row_i)^T
        out[(i, 0)] = q[1] * c - q[2] * b;
        out[(i, 1)] = q[2] * a - q[0] * c;
        out[(i, 2)] = q[0] * b - q[1] * a;
    }
    out
}

/// Inverse of a symmetric positive-definite 3x3 matrix (adjugate over determinant, one
/// division); `None` unless Sylvester's criterion holds with a margin relative to the scale
/// (singular, indefinite or NaN).
fn spd_inverse(a: &Matrix3<f64>) -> Option<Matrix3<f64>> {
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
    let inv = 1.0 / det;
    Some(Matrix3::new(
        c00 * inv,
        c01 * inv,
        c02 * inv,
        c01 * inv,
        c11 * inv,
        c12 * inv,
        c02 * inv,
        c12 * inv,
        c22 * inv,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::{FootContact, PhaseDurations};
    use nalgebra::{DMatrix, Rotation3};

    #[test]
    fn weighted_inverse_is_a_right_inverse_and_matches_the_formula() {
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
        let problem = StepProblem::new(
            5.0,
            feet,
            1,
            Vector3::new(0.05, 0.0, 0.0),
            Vector3::new(0.0, 0.0, 0.1),
            Vector3::new(0.01, 0.0, 0.1),
            PhaseDurations::new(0.2, 0.3, 0.1),
        );
        let mut set = PhaseSet::default();
        assert!(set.compute(&problem, Phase::PostSwing, problem.com_goal));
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
            kj.fixed_view_mut::<3, 3>(0, 0).copy_from(&set.k1[j]);
            kj.fixed_view_mut::<3, 3>(0, 3).copy_from(&set.k2[j]);
            assert!((kd - kj).amax() < 1e-9, "foot {j}");
            assert!((set.kc[j] - kj * set.c).amax() < 1e-9);
            ak += set.a_block(j) * kj;
        }
        assert!((ak - nalgebra::Matrix6::identity()).amax() < 1e-10);
    }
}
