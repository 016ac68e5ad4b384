//! Random QPs with the shape of the paper's CoM planning problem (section 3.2, eq. 15):
//! `min 1/2 ||x||^2` (`H = I`, `g = 0`) over `x = beta d` in R^3 subject to 70 rows
//! `D (M_k x + c_k) >= 0`, i.e. 14 five-row friction pyramids `U_f(mu)` (eq. 26) applied to
//! affine contact-force maps. Some offsets `c_k` lie outside the pyramid, so `x = 0` is
//! infeasible and several rows are active at the optimum.
//!
//! Shared by `tests/qp_planner_shape.rs` and `benches/qp.rs` (included with `#[path]`).

#![allow(dead_code)]

use climb_core::qp::QpProblem;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// One planner-shaped problem, deterministic in `seed`.
pub fn planner_like_problem(seed: u64) -> QpProblem {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let blocks = 14;
    let mut p = QpProblem::new(3, 0, 5 * blocks);
    for k in 0..blocks {
        let mu: f64 = rng.random_range(0.3..0.9);
        let mt = mu / 2f64.sqrt();
        let u = [
            [0.0, 0.0, 1.0],
            [1.0, 0.0, mt],
            [-1.0, 0.0, mt],
            [0.0, 1.0, mt],
            [0.0, -1.0, mt],
        ];
        // Force map f = M x + c: M = 6 (I + E) with a random perturbation E (a 6 kg robot,
        // feet sharing the load like the weighted inverse of appendix 8.2 does).
        let m: [[f64; 3]; 3] = std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                6.0 * (f64::from(u8::from(i == j)) + rng.random_range(-0.4..0.4))
            })
        });
        let fz: f64 = rng.random_range(5.0..20.0);
        let c = [
            mt * fz * rng.random_range(-1.15..1.15),
            mt * fz * rng.random_range(-1.15..1.15),
            fz,
        ];
        for (r, ur) in u.iter().enumerate() {
            let row = 5 * k + r;
            for j in 0..3 {
                p.a_in[(row, j)] = (0..3).map(|i| ur[i] * m[i][j]).sum();
            }
            p.b_in[row] = -(0..3).map(|i| ur[i] * c[i]).sum::<f64>();
        }
    }
    p
}
