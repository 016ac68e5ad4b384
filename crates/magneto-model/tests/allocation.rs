//! No algorithm allocates on the heap once `Data` exists (counting allocator).

mod common;

use climb_core::spatial::Force;
use common::{asset, rand_vec, rng};
use magneto_model::*;
use nalgebra::{DVector, Matrix6xX};

#[test]
fn algorithms_do_not_allocate() {
    let model = Model::from_urdf_file(asset("magneto.urdf")).unwrap();
    let spec = RobotSpec::magneto(&model).unwrap();
    let mut data = Data::new(&model);
    let mut r = rng(11);
    let q = random(&model, &mut r);
    let v = rand_vec(&mut r, model.nv, 1.0);
    let a = rand_vec(&mut r, model.nv, 1.0);
    let tau = rand_vec(&mut r, model.nv, 1.0);
    let fext = vec![Force::zero(); model.njoints()];
    let mut jac = Matrix6xX::zeros(model.nv);
    let mut q_out = DVector::zeros(model.nq);
    let mut v_out = DVector::zeros(model.nv);
    let feet: Vec<usize> = spec.feet.iter().map(|f| f.frame).collect();
    let info = allocation_counter::measure(|| {
        forward_kinematics(&model, &mut data, &q).unwrap();
        forward_kinematics_velocity(&model, &mut data, &q, &v).unwrap();
        forward_kinematics_acceleration(&model, &mut data, &q, &v, &a).unwrap();
        for &f in &feet {
            for rf in [
                ReferenceFrame::Local,
                ReferenceFrame::World,
                ReferenceFrame::LocalWorldAligned,
            ] {
                frame_jacobian(&model, &data, f, rf, &mut jac).unwrap();
                let _ = frame_velocity(&model, &data, f, rf);
                let _ = frame_acceleration(&model, &data, f, rf);
            }
        }
        compute_joint_jacobians(&model, &mut data, &q).unwrap();
        frame_jacobian_time_variation_times_v(
            &model,
            &mut data,
            &q,
            &v,
            feet[0],
            ReferenceFrame::LocalWorldAligned,
        )
        .unwrap();
        center_of_mass(&model, &mut data, &q).unwrap();
        center_of_mass_velocity(&model, &mut data, &q, &v).unwrap();
        jacobian_center_of_mass(&model, &mut data, &q).unwrap();
        centroidal_map(&model, &mut data, &q).unwrap();
        centroidal_momentum(&model, &mut data, &q, &v).unwrap();
        centroidal_map_bias(&model, &mut data, &q, &v).unwrap();
        rnea(&model, &mut data, &q, &v, &a, None).unwrap();
        rnea(&model, &mut data, &q, &v, &a, Some(&fext)).unwrap();
        nonlinear_effects(&model, &mut data, &q, &v).unwrap();
        generalized_gravity(&model, &mut data, &q).unwrap();
        crba(&model, &mut data, &q).unwrap();
        aba(&model, &mut data, &q, &v, &tau, None).unwrap();
        aba(&model, &mut data, &q, &v, &tau, Some(&fext)).unwrap();
        integrate(&model, &q, &v, &mut q_out).unwrap();
        difference(&model, &q, &q_out, &mut v_out).unwrap();
    });
    assert_eq!(info.count_total, 0, "{info:?}");
    // The counter does see allocations (the test can fail).
    let info = allocation_counter::measure(|| {
        let _ = std::hint::black_box(DVector::<f64>::zeros(model.nv));
    });
    assert!(info.count_total > 0);
}
