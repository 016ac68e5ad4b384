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

/// The contact task's block structure: the base's 6 columns shared, per foot the velocity
/// columns of the joints carrying it (its leg).
fn leg_columns(model: &Model, spec: &RobotSpec) -> Vec<Vec<usize>> {
    spec.feet
        .iter()
        .map(|f| {
            let parent = model.frames[f.frame].parent;
            (1..model.njoints())
                .filter(|&j| j <= parent && parent < model.subtree_end[j])
                .map(|j| model.joints[j].idx_v)
                .collect()
        })
        .collect()
}

/// Runs the stack with the first task pushed by `push_blocks` (`blocks`) or `push` (`None`);
/// returns the outcomes, the null-space projector after the first task and whether it was
/// eliminated.
fn run_first(
    h: &mut TaskHierarchy,
    ts: &[DMatrix<f64>],
    own: Option<&[usize]>,
    seed: u64,
) -> (Vec<wbc_qp::TaskOutcome>, DMatrix<f64>, bool) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    h.reset();
    let shared: Vec<usize> = (0..6).collect();
    let mut outcomes = Vec::new();
    let mut projector = DMatrix::zeros(0, 0);
    let mut eliminated = false;
    for (i, j) in ts.iter().enumerate() {
        let m = j.nrows();
        let e: Vec<f64> = (0..m).map(|_| rng.random_range(-0.1..0.1)).collect();
        let xd: Vec<f64> = (0..m).map(|_| rng.random_range(-0.5..0.5)).collect();
        let xdd: Vec<f64> = (0..m).map(|_| rng.random_range(-2.0..2.0)).collect();
        let out = match own {
            Some(own) if i == 0 => {
                let blocks = wbc_qp::BlockColumns {
                    shared: &shared,
                    own,
                    block_rows: 6,
                };
                h.push_blocks(j, 0, &blocks, &e, &xd, &xdd)
            }
            _ => h.push(j, 0, m, &e, &xd, &xdd),
        };
        if i == 0 {
            let z = h.null_space_basis();
            projector = &z * z.transpose();
            eliminated = h.last_push_eliminated();
        }
        outcomes.push(out);
    }
    (outcomes, projector, eliminated)
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn block_elimination_matches_the_pivoted_qr() {
    let model = model();
    let spec = RobotSpec::magneto(&model).unwrap();
    let legs = leg_columns(&model, &spec);
    assert!(legs.iter().all(|l| l.len() == 6));
    let nv = model.nv;
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    let (mut qr, mut el) = (
        TaskHierarchy::new(nv, 24, 0.005),
        TaskHierarchy::new(nv, 24, 0.005),
    );
    let mut eliminated = 0;
    let trials = 60;
    for trial in 0..trials {
        let q = random_q(&model, &mut rng);
        // A random non-empty stance set, in random order.
        let mut stance: Vec<usize> = (0..4).filter(|_| rng.random_bool(0.7)).collect();
        if stance.is_empty() {
            stance.push(rng.random_range(0..4));
        }
        if rng.random_bool(0.5) {
            stance.reverse();
        }
        let own: Vec<usize> = stance.iter().flat_map(|&k| legs[k].clone()).collect();
        let ts = tasks(&model, &spec, &q, &stance);
        let seed = rng.random::<u64>();
        let (out_qr, p_qr, e_qr) = run_first(&mut qr, &ts, None, seed);
        let (out_el, p_el, e_el) = run_first(&mut el, &ts, Some(&own), seed);
        assert!(!e_qr);
        eliminated += usize::from(e_el);
        assert_eq!(out_qr, out_el, "trial {trial}: outcomes differ");
        let dp = (&p_qr - &p_el).amax();
        assert!(dp < 1e-11, "trial {trial}: Z Z^T differs by {dp}");
        for (a, b, what) in [
            (qr.dq(), el.dq(), "dq"),
            (qr.qd(), el.qd(), "qd"),
            (qr.qdd(), el.qdd(), "qdd"),
        ] {
            let scale = 1.0 + a.iter().fold(0.0_f64, |s, x| s.max(x.abs()));
            let d = max_diff(a, b);
            assert!(d < 1e-10 * scale, "trial {trial}: {what} differs by {d}");
        }
    }
    println!("{eliminated} of {trials} contact tasks eliminated");
    assert!(eliminated >= trials / 2, "only {eliminated} eliminated");
}

#[test]
fn block_elimination_falls_back_to_the_pivoted_qr() {
    let model = model();
    let spec = RobotSpec::magneto(&model).unwrap();
    let legs = leg_columns(&model, &spec);
    let nv = model.nv;
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let stance = [0, 1, 2, 3];
    let own: Vec<usize> = stance.iter().flat_map(|&k| legs[k].clone()).collect();
    let (mut qr, mut el) = (
        TaskHierarchy::new(nv, 24, 0.005),
        TaskHierarchy::new(nv, 24, 0.005),
    );
    // A configuration the fast path takes.
    let ts = loop {
        let q = random_q(&model, &mut rng);
        let ts = tasks(&model, &spec, &q, &stance);
        if run_first(&mut el, &ts, Some(&own), 1).2 {
            break ts;
        }
    };
    let c0 = legs[1][0];
    let c1 = legs[1][1];
    let mut cases: Vec<(&str, DMatrix<f64>)> = Vec::new();
    // Leg 1's block singular: two equal columns (the base columns keep J full rank).
    let mut singular = ts[0].clone();
    for r in 6..12 {
        singular[(r, c1)] = singular[(r, c0)];
    }
    cases.push(("singular leg block", singular));
    // Leg 1's block nearly singular: a column of norm below the certified bound.
    let mut weak = ts[0].clone();
    for r in 6..12 {
        weak[(r, c1)] *= 1e-3 / weak.view((6, c1), (6, 1)).norm();
    }
    cases.push(("weak leg block", weak));
    // Pad 0 touching leg 1's columns: not the declared structure.
    let mut coupled = ts[0].clone();
    coupled[(0, c0)] = 0.1;
    cases.push(("entry outside the structure", coupled));
    // A NaN in a shared column.
    let mut nan = ts[0].clone();
    nan[(3, 2)] = f64::NAN;
    cases.push(("NaN", nan));
    for (what, j0) in cases {
        let mut t = ts.clone();
        t[0] = j0;
        let (out_qr, p_qr, _) = run_first(&mut qr, &t, None, 2);
        let (out_el, p_el, e_el) = run_first(&mut el, &t, Some(&own), 2);
        assert!(!e_el, "{what}: eliminated");
        assert_eq!(out_qr, out_el, "{what}");
        // The same computation: bitwise equal (NaN compared as such).
        let same = |a: &[f64], b: &[f64]| {
            a.iter()
                .zip(b)
                .all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
        };
        assert!(same(p_qr.as_slice(), p_el.as_slice()), "{what}: Z differs");
        assert!(same(qr.dq(), el.dq()), "{what}: dq differs");
        assert!(same(qr.qd(), el.qd()), "{what}: qd differs");
        assert!(same(qr.qdd(), el.qdd()), "{what}: qdd differs");
    }
    // Pushed as a later task, the block structure is ignored.
    el.reset();
    let m = ts[1].nrows();
    let zero = vec![0.0; m];
    el.push(&ts[1], 0, m, &zero, &zero, &zero);
    let shared: Vec<usize> = (0..6).collect();
    let blocks = wbc_qp::BlockColumns {
        shared: &shared,
        own: &own,
        block_rows: 6,
    };
    let z24 = vec![0.0; 24];
    el.push_blocks(&ts[0], 0, &blocks, &z24, &z24, &z24);
    assert!(!el.last_push_eliminated());
}
