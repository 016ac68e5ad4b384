//! Composite rigid-body algorithm: the joint-space mass matrix.

use crate::data::Data;
use crate::error::ModelError;
use crate::kinematics::{placements_pass, world_subspace};
use crate::model::Model;
use nalgebra::DVector;

/// Mass matrix `M(q)` (nv x nv, full and symmetric) into `data.M` (CRBA, Featherstone RBDA
/// table 6.2, in the world-frame form): composite inertias `Y_i` of each subtree, in `W`, are
/// accumulated leaf to root; for joint `i` with world motion subspace `S_i`, `F_i = Y_i S_i`
/// and `M_ji = S_j . F_i` for every `j` on the support chain of `i` (the free-flyer rows are
/// the base-frame components of `F_i`). Entries between joints on different branches are
/// zero. Runs the position kinematics (`data.liMi`, `data.oMi`).
///
/// Returns a borrow of `data.M` (no copy, no allocation). To keep `M` while another algorithm
/// runs on the same `data` (say [`crate::aba()`]), copy it into a matrix allocated once:
/// `m.copy_from(crba(&model, &mut data, &q)?)` does not allocate (`examples/model_tour.rs`).
///
/// # Errors
/// As [`crate::forward_kinematics`].
pub fn crba<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &DVector<f64>,
) -> Result<&'d nalgebra::DMatrix<f64>, ModelError> {
    model.check_q(q)?;
    placements_pass(model, data, q);
    Ok(crba_at_placements(model, data))
}

/// [`crba()`] at the joint placements `data.oMi` computed last (by [`crate::forward_kinematics`],
/// [`crate::forward_kinematics_velocity`], [`crate::forward_kinematics_acceleration`],
/// [`crba()`] or any other algorithm with a `q` argument): the same `M` for that `q`, without
/// recomputing the placements (one `sin`/`cos` and one `Se3` product per joint). Fills
/// `data.M`, `data.oYcrb` and `data.oS` as [`crba()`] does.
///
/// Calling it before any algorithm has computed the placements gives the mass matrix at the
/// placements `Data::new` starts with (identity), not an error.
pub fn crba_at_placements<'d>(model: &Model, data: &'d mut Data) -> &'d nalgebra::DMatrix<f64> {
    let nj = model.njoints();
    for i in 0..nj {
        data.oYcrb[i] = model.inertias_o[i].transformed(&data.oMi[i]);
        if i > 0 {
            data.oS[i] = world_subspace(model, data, i);
        }
    }
    // Every entry of the base rows and columns and of each joint's support chain is written
    // below; the rest (pairs of joints on different branches) is zeroed here, column by column
    // below the base rows (one short fill per column instead of a memset of all `nv^2`
    // entries, which costs one instruction per byte).
    let nv = model.nv;
    {
        let ms = data.M.as_mut_slice();
        for c in 6.min(nv)..nv {
            ms[c * nv + 6..(c + 1) * nv].fill(0.0);
        }
    }
    let x0 = data.oMi[0];
    for i in (1..nj).rev() {
        let p = model.parents[i];
        let yi = data.oYcrb[i];
        data.oYcrb[p] += yi;
        let vi = model.joints[i].idx_v;
        let f = yi.mul_motion(&data.oS[i]);
        data.M[(vi, vi)] = data.oS[i].dot(&f);
        let mut j = p;
        while j != 0 {
            let vj = model.joints[j].idx_v;
            let mji = data.oS[j].dot(&f);
            data.M[(vj, vi)] = mji;
            data.M[(vi, vj)] = mji;
            j = model.parents[j];
        }
        // Free-flyer rows: the force expressed in the base frame.
        let fb = x0.inv_act_force(&f).to_vector();
        for r in 0..6 {
            data.M[(r, vi)] = fb[r];
            data.M[(vi, r)] = fb[r];
        }
    }
    // Base block: the whole robot's inertia in the base frame.
    let m0 = data.oYcrb[0].transformed(&x0.inverse()).matrix();
    data.M.fixed_view_mut::<6, 6>(0, 0).copy_from(&m0);
    &data.M
}
