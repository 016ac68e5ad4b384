//! Nonlinear effects at joint placements that are already computed.
//!
//! A time stepper evaluates `h(q, v) = C(q, v) v + g(q)` once per step after the mass matrix
//! (CRBA), both at the same `q`, and a predictor-corrector re-evaluates it at a second velocity
//! of that same `q`. [`crate::nonlinear_effects`] recomputes the joint placements (one
//! `sin`/`cos` and one `Se3` product per joint) every time; this variant reuses those of the
//! last algorithm that took `q`.

use crate::data::Data;
use crate::error::ModelError;
use crate::model::{Model, check_vec};
use climb_core::spatial::Motion;
use nalgebra::{DVector, Vector3};

/// Nonlinear effects `C(q, v) v + g(q)` (RNEA with zero acceleration, Featherstone, *Rigid Body
/// Dynamics Algorithms*, table 5.1), into `data.nle`, at the configuration `q` whose joint
/// placements `data.liMi` (in the parent joint frame) and `data.oMi` (in `W`) were computed
/// last: by [`crate::crba()`], [`crate::rnea()`], [`crate::nonlinear_effects`],
/// [`crate::forward_kinematics`] or any other algorithm with a `q` argument. Same units, frames
/// and ordering as [`crate::nonlinear_effects`] (N m / N, joint space, `nv`), and the same value
/// to rounding for that `q`. Also fills `data.v` (body velocities, in `J_i`), `data.a_gf`
/// (accelerations minus gravity) and `data.f` (joint forces, in `J_i`).
///
/// Calling it before any algorithm has computed the placements gives the effects at the
/// placements `Data::new` starts with (identity), not an error.
///
/// # Errors
/// [`ModelError::DimensionMismatch`] / [`ModelError::NonFinite`] for a bad `v`.
pub fn nonlinear_effects_at_placements<'d>(
    model: &Model,
    data: &'d mut Data,
    v: &DVector<f64>,
) -> Result<&'d DVector<f64>, ModelError> {
    check_vec("v", v, model.nv)?;
    let nj = model.njoints();
    // Root body: free-flyer velocity in its own frame, acceleration -g expressed there.
    let g0 = data.oMi[0].inv_act_motion(&model.gravity_motion());
    let v0 = Motion::new(
        Vector3::new(v[0], v[1], v[2]),
        Vector3::new(v[3], v[4], v[5]),
    );
    data.v[0] = v0;
    data.a_gf[0] = Motion::zero() - g0;
    let y0 = &model.inertias[0];
    data.f[0] = y0.mul_motion(&data.a_gf[0]) + v0.cross_force(&y0.mul_motion(&v0));
    // Forward pass: v_i = X_i v_p + S_i qd_i, a_i = X_i a_p + v_i x S_i qd_i (qdd = 0).
    for i in 1..nj {
        let p = model.parents[i];
        let x = &data.liMi[i];
        let vj = model.subspaces[i] * v[model.joints[i].idx_v];
        let vi = x.inv_act_motion(&data.v[p]) + vj;
        let ai = x.inv_act_motion(&data.a_gf[p]) + vi.cross_motion(&vj);
        let y = &model.inertias[i];
        data.f[i] = y.mul_motion(&ai) + vi.cross_force(&y.mul_motion(&vi));
        data.v[i] = vi;
        data.a_gf[i] = ai;
    }
    // Backward pass: tau_i = S_i . f_i, f_p += X_i^* f_i.
    for i in (1..nj).rev() {
        let p = model.parents[i];
        data.nle[model.joints[i].idx_v] = model.subspaces[i].dot(&data.f[i]);
        let fp = data.liMi[i].act_force(&data.f[i]);
        data.f[p] += fp;
    }
    let f0 = data.f[0].to_vector();
    data.nle.fixed_rows_mut::<6>(0).copy_from(&f0);
    Ok(&data.nle)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Equals `nonlinear_effects` after the placements of the same `q` (computed by CRBA), at
    /// several velocities, on the Magneto model with gravity.
    #[test]
    fn matches_nonlinear_effects() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/magneto.urdf");
        let model = Model::from_urdf_file(path).unwrap();
        let mut data = Data::new(&model);
        let mut reference = Data::new(&model);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for _ in 0..20 {
            let q = crate::random(&model, &mut rng);
            crate::crba(&model, &mut data, &q).unwrap();
            for _ in 0..3 {
                let v = DVector::from_fn(model.nv, |_, _| rng.random_range(-2.0..2.0));
                let h = nonlinear_effects_at_placements(&model, &mut data, &v)
                    .unwrap()
                    .clone();
                let h_ref = crate::nonlinear_effects(&model, &mut reference, &q, &v).unwrap();
                let err = (&h - h_ref).amax();
                assert!(err <= 1e-12 * h_ref.amax().max(1.0), "error {err:e}");
            }
        }
        let bad = DVector::zeros(model.nv - 1);
        assert!(matches!(
            nonlinear_effects_at_placements(&model, &mut data, &bad),
            Err(ModelError::DimensionMismatch { .. })
        ));
    }
}
