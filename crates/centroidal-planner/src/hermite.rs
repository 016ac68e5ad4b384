//! One cubic Hermite piece of the CoM trajectory (appendix 8.1).
//!
//! A private, allocation-free copy of `climb_core::spline::HermitePiece<3>` with the same
//! formulas, kept on purpose: the core type validates its 13 inputs and returns a `Result` on
//! every construction, which costs about 350 instructions per plan (+2.1 %, callgrind on
//! `examples/plan_loop`, docs/planner.md section 5) on a path whose knots are finite by
//! construction; it also has no start time nor monomial form, which the margins need.

use nalgebra::Vector3;

/// A cubic Hermite piece `p_HS(t; T, p_i, p_g, v_i, v_g)` (appendix 8.1) starting at time
/// `t0` (s, from the start of the step). Positions in `W` (m), velocities m/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HermitePiece {
    /// Start time of the piece, s from the start of the step.
    pub t0: f64,
    /// Duration `T > 0`, s.
    pub duration: f64,
    /// Initial position `p_i`, m.
    pub p_i: Vector3<f64>,
    /// Goal position `p_g`, m.
    pub p_g: Vector3<f64>,
    /// Initial velocity `v_i`, m/s.
    pub v_i: Vector3<f64>,
    /// Goal velocity `v_g`, m/s.
    pub v_g: Vector3<f64>,
}

impl Default for HermitePiece {
    fn default() -> Self {
        Self {
            t0: 0.0,
            duration: 1.0,
            p_i: Vector3::zeros(),
            p_g: Vector3::zeros(),
            v_i: Vector3::zeros(),
            v_g: Vector3::zeros(),
        }
    }
}

impl HermitePiece {
    /// Position, velocity and acceleration at local time `tau in [0, T]` (clamped), appendix
    /// 8.1.
    #[must_use]
    pub fn eval_local(&self, tau: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let t = self.duration;
        let s = (tau / t).clamp(0.0, 1.0);
        let (s2, s3) = (s * s, s * s * s);
        let p = self.p_i * (2.0 * s3 - 3.0 * s2 + 1.0)
            + self.v_i * (t * (s3 - 2.0 * s2 + s))
            + self.p_g * (-2.0 * s3 + 3.0 * s2)
            + self.v_g * (t * (s3 - s2));
        let v = (self.p_i - self.p_g) * ((6.0 * s2 - 6.0 * s) / t)
            + self.v_i * (3.0 * s2 - 4.0 * s + 1.0)
            + self.v_g * (3.0 * s2 - 2.0 * s);
        let a = (self.p_i - self.p_g) * ((12.0 * s - 6.0) / (t * t))
            + self.v_i * ((6.0 * s - 4.0) / t)
            + self.v_g * ((6.0 * s - 2.0) / t);
        (p, v, a)
    }

    /// Monomial coefficients `c_0..c_3` of the position in local time:
    /// `p(tau) = c_0 + c_1 tau + c_2 tau^2 + c_3 tau^3`.
    #[must_use]
    pub fn monomials(&self) -> [Vector3<f64>; 4] {
        let t = self.duration;
        let dp = self.p_g - self.p_i;
        [
            self.p_i,
            self.v_i,
            (dp * 3.0 / t - self.v_i * 2.0 - self.v_g) / t,
            (-dp * 2.0 / t + self.v_i + self.v_g) / (t * t),
        ]
    }

    /// A constant-acceleration piece from `(p, v)` with acceleration `a` over `duration`
    /// (a quadratic is exactly a cubic Hermite with consistent end knots).
    #[must_use]
    pub fn constant_acceleration(
        t0: f64,
        duration: f64,
        p: Vector3<f64>,
        v: Vector3<f64>,
        a: Vector3<f64>,
    ) -> Self {
        Self {
            t0,
            duration,
            p_i: p,
            p_g: p + v * duration + a * (0.5 * duration * duration),
            v_i: v,
            v_g: v + a * duration,
        }
    }
}
