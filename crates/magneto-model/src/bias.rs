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
use nalgebra::DVector;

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
    let mut out = std::mem::replace(&mut data.nle, DVector::zeros(0));
    crate::rnea::rnea_passes(model, data, Some(v), None, true, None, &mut out);
    data.nle = out;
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
