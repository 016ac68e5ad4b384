//! Composite rigid-body algorithm: the joint-space mass matrix.

use crate::data::Data;
use crate::error::ModelError;
use crate::kinematics::{placements_pass, update_frame_placements};
use crate::model::Model;
use nalgebra::DVector;

/// Mass matrix `M(q)` (nv x nv, full and symmetric) into `data.M` (CRBA, Featherstone RBDA
/// table 6.2): composite inertias `Ycrb_i` (in `J_i`, `data.Ycrb`) accumulated leaf to root;
/// the column of joint `i` is `F = Ycrb_i S_i` carried up the support chain, `M_ji = S_j^T F`.
/// Only the entries of joints on one support chain are non-zero; the others are set to zero.
/// Runs the position kinematics.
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
    update_frame_placements(model, data);
    let nj = model.njoints();
    data.Ycrb.copy_from_slice(&model.inertias);
    data.M.fill(0.0);
    for i in (1..nj).rev() {
        let vi = model.joints[i].idx_v;
        let s = &model.subspaces[i];
        let mut f = data.Ycrb[i].mul_motion(s);
        data.M[(vi, vi)] = s.dot(&f);
        let mut j = i;
        loop {
            f = data.liMi[j].act_force(&f);
            j = model.parents[j];
            if j == 0 {
                break;
            }
            let vj = model.joints[j].idx_v;
            let mji = model.subspaces[j].dot(&f);
            data.M[(vj, vi)] = mji;
            data.M[(vi, vj)] = mji;
        }
        let fv = f.to_vector();
        for r in 0..6 {
            data.M[(r, vi)] = fv[r];
            data.M[(vi, r)] = fv[r];
        }
        let p = model.parents[i];
        let yi = data.Ycrb[i].transformed(&data.liMi[i]);
        data.Ycrb[p] = data.Ycrb[p] + yi;
    }
    let m0 = data.Ycrb[0].matrix();
    data.M.fixed_view_mut::<6, 6>(0, 0).copy_from(&m0);
    Ok(&data.M)
}
