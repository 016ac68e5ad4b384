//! The kinematic level (eqs. 2-3): strict priority, and agreement with the damped-pinv
//! formula of the paper on random configurations.
#![allow(clippy::type_complexity)]

use climb_core::pinv::{PinvSettings, PinvWorkspace, damped_pinv_into};
use magneto_model::{
    Data, Model, ReferenceFrame, RobotSpec, compute_joint_jacobians, frame_jacobian,
    jacobian_center_of_mass,
};
use nalgebra::{DMatrix, DVector, Matrix6xX};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use wbc_qp::TaskHierarchy;

fn model() -> Model {
    Model::from_urdf_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/magneto.urdf"
    ))
    .unwrap()
}

/// A stack of tasks for a random configuration: contacts of `stance` feet (6-D, local), CoM
/// (3), base orientation (3), the first non-stance foot (6-D), posture (actuated joints).
fn tasks(model: &Model, spec: &RobotSpec, q: &DVector<f64>, stance: &[usize]) -> Vec<DMatrix<f64>> {
    let nv = model.nv;
    let mut data = Data::new(model);
    compute_joint_jacobians(model, &mut data, q).unwrap();
    let mut out = Vec::new();
    let mut jc = DMatrix::zeros(6 * stance.len(), nv);
    let mut j6 = Matrix6xX::zeros(nv);
    for (i, &k) in stance.iter().enumerate() {
        frame_jacobian(
            model,
            &data,
            spec.feet[k].frame,
            ReferenceFrame::Local,
            &mut j6,
        )
        .unwrap();
        jc.view_mut((6 * i, 0), (6, nv)).copy_from(&j6);
    }
    out.push(jc);
    jacobian_center_of_mass(model, &mut data, q).unwrap();
    out.push(DMatrix::from_fn(3, nv, |r, c| data.Jcom[(r, c)]));
    let r = data.oMi[0].rotation;
    out.push(DMatrix::from_fn(3, nv, |i, c| {
        if (3..6).contains(&c) {
            r[(i, c - 3)]
        } else {
            0.0
        }
    }));
    if let Some(k) = (0..spec.feet.len()).find(|k| !stance.contains(k)) {
        frame_jacobian(
            model,
            &data,
            spec.feet[k].frame,
            ReferenceFrame::LocalWorldAligned,
            &mut j6,
        )
        .unwrap();
        out.push(DMatrix::from_fn(3, nv, |i, c| j6[(i, c)]));
    }
    let act = spec.actuated_v_indices(model);
    out.push(DMatrix::from_fn(act.len(), nv, |i, c| {
        if c == act[i] { 1.0 } else { 0.0 }
    }));
    out
}

fn random_q(model: &Model, rng: &mut ChaCha8Rng) -> DVector<f64> {
    let mut q = magneto_model::random(model, rng);
    // Keep joints away from the gimbal-lock of the ZYX gimbal.
    for i in 7..model.nq {
        q[i] = q[i].clamp(-1.0, 1.0);
    }
    q
}

/// Runs the hierarchy on random targets and returns (dq, qd, qdd) and the per-task targets.
fn run(
    h: &mut TaskHierarchy,
    ts: &[DMatrix<f64>],
    rng: &mut ChaCha8Rng,
) -> Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    run_outcomes(h, ts, rng).0
}

fn run_outcomes(
    h: &mut TaskHierarchy,
    ts: &[DMatrix<f64>],
    rng: &mut ChaCha8Rng,
) -> (
    Vec<(Vec<f64>, Vec<f64>, Vec<f64>)>,
    Vec<wbc_qp::TaskOutcome>,
) {
    h.reset();
    let mut targets = Vec::new();
    let mut outcomes = Vec::new();
    for j in ts {
        let m = j.nrows();
        let e: Vec<f64> = (0..m).map(|_| rng.random_range(-0.1..0.1)).collect();
        let xd: Vec<f64> = (0..m).map(|_| rng.random_range(-0.5..0.5)).collect();
        let xdd: Vec<f64> = (0..m).map(|_| rng.random_range(-2.0..2.0)).collect();
        outcomes.push(h.push(j, 0, m, &e, &xd, &xdd));
        targets.push((e, xd, xdd));
    }
    (targets, outcomes)
}

#[test]
fn lower_tasks_do_not_disturb_higher_ones() {
    let model = model();
    let spec = RobotSpec::magneto(&model).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let nv = model.nv;
    let mut h = TaskHierarchy::new(nv, 24, 0.005);
    for trial in 0..30 {
        let q = random_q(&model, &mut rng);
        let stance: Vec<usize> = if trial % 2 == 0 {
            vec![0, 1, 2, 3]
        } else {
            vec![0, 2, 3]
        };
        let ts = tasks(&model, &spec, &q, &stance);
        // Full stack, then each prefix: the errors of the prefix's tasks must not change.
        let seed = rng.random::<u64>();
        let (full, outcomes) = run_outcomes(&mut h, &ts, &mut ChaCha8Rng::seed_from_u64(seed));
        let (dq, qd, qdd) = (h.dq().to_vec(), h.qd().to_vec(), h.qdd().to_vec());
        for k in 1..ts.len() {
            let _ = run(&mut h, &ts[..k], &mut ChaCha8Rng::seed_from_u64(seed));
            for (i, j) in ts[..k].iter().enumerate() {
                // Rows a task could not serve (dependent or below the rank threshold) are not
                // protected; every served direction is.
                if outcomes[i].dropped > 0 {
                    continue;
                }
                let a = j * DVector::from_column_slice(&dq);
                let b = j * DVector::from_column_slice(h.dq());
                assert!(
                    (a - b).amax() < 1e-9,
                    "trial {trial}: task {i} position moved by task >= {k}"
                );
                let a = j * DVector::from_column_slice(&qd);
                let b = j * DVector::from_column_slice(h.qd());
                assert!(
                    (a - b).amax() < 1e-9,
                    "trial {trial}: task {i} velocity moved"
                );
                let a = j * DVector::from_column_slice(&qdd);
                let b = j * DVector::from_column_slice(h.qdd());
                assert!(
                    (a - b).amax() < 1e-9,
                    "trial {trial}: task {i} acceleration moved"
                );
            }
        }
        // The first task (contacts) is met exactly.
        let (e, _, _) = &full[0];
        let r = &ts[0] * DVector::from_column_slice(&dq) - DVector::from_column_slice(e);
        assert!(
            r.amax() < 1e-9,
            "trial {trial}: contact task residual {}",
            r.amax()
        );
    }
}

#[test]
fn matches_the_damped_pinv_formula_of_eqs_2_3() {
    let model = model();
    let spec = RobotSpec::magneto(&model).unwrap();
    let nv = model.nv;
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut h = TaskHierarchy::new(nv, 24, 0.005);
    let mut checked = 0;
    for trial in 0..30 {
        let q = random_q(&model, &mut rng);
        let stance: Vec<usize> = if trial % 2 == 0 {
            vec![0, 1, 2, 3]
        } else {
            vec![1, 2, 3]
        };
        let ts = tasks(&model, &spec, &q, &stance);
        let seed = rng.random::<u64>();
        let targets = run(&mut h, &ts, &mut ChaCha8Rng::seed_from_u64(seed));
        // Eqs. 2-3 literally: N_k = N_{k-1} - J_{k|k-1}^+ J_{k|k-1} with the SVD pseudo-inverse.
        let mut n = DMatrix::<f64>::identity(nv, nv);
        let (mut dq, mut qd, mut qdd) =
            (DVector::zeros(nv), DVector::zeros(nv), DVector::zeros(nv));
        let mut full_rank = true;
        for (j, (e, xd, xdd)) in ts.iter().zip(&targets) {
            let m = j.nrows();
            let jp = j * &n;
            // Compare only well-conditioned stacks: every singular value of J N is either
            // zero (a task direction fully inside higher tasks) or far above the threshold, so
            // the QR's pivots and the SVD's rank decisions coincide.
            let sv = jp.clone().svd(false, false).singular_values;
            if sv.iter().any(|s| (0.002..0.0125).contains(s)) {
                full_rank = false;
            }
            // The authors' threshold is absolute (0.005); PinvSettings' is relative to s_max.
            let settings = PinvSettings {
                damping: 0.0,
                rcond: (0.005 / sv.max()).min(0.5),
            };
            if sv.max() <= 0.005 {
                continue; // nothing of this task is left above the threshold
            }
            let mut ws = PinvWorkspace::new(m, nv);
            let mut pinv = DMatrix::zeros(nv, m);
            damped_pinv_into(&mut ws, &jp, &settings, &mut pinv).unwrap();
            dq += &pinv * (DVector::from_column_slice(e) - j * &dq);
            qd += &pinv * (DVector::from_column_slice(xd) - j * &qd);
            qdd += &pinv * (DVector::from_column_slice(xdd) - j * &qdd);
            // N_k = N_{k-1} - J_{k|k-1}^+ J_{k|k-1} (eq. 2).
            n -= &pinv * &jp;
        }
        if !full_rank {
            continue;
        }
        checked += 1;
        for (a, b, what) in [
            (h.dq(), &dq, "dq"),
            (h.qd(), &qd, "qd"),
            (h.qdd(), &qdd, "qdd"),
        ] {
            let d = (DVector::from_column_slice(a) - b).amax();
            assert!(
                d < 1e-7 * (1.0 + b.amax()),
                "trial {trial}: {what} differs by {d}"
            );
        }
    }
    println!("{checked} of 30 trials compared");
    assert!(checked >= 5, "only {checked} well-conditioned trials");
}
