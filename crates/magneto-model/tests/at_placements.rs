//! The `_at_placements` / `_at_kinematics` variants (a controller tick computes the placements
//! once and runs every algorithm on them) equal the algorithms that recompute the kinematics,
//! bitwise: they run the same arithmetic on the same placements, velocities and accelerations.

mod common;

use common::{rand_vec, rng, robots};
use magneto_model::*;
use nalgebra::DVector;

const STATES: usize = 6;

#[test]
fn variants_equal_the_full_algorithms() {
    for (name, model) in robots() {
        let mut data = Data::new(&model);
        let mut reference = Data::new(&model);
        let mut r = rng(11);
        let zero = DVector::zeros(model.nv);
        for _ in 0..STATES {
            let q = random(&model, &mut r);
            let v = rand_vec(&mut r, model.nv, 2.0);
            // One kinematics pass, then every variant on it, in the order a WBC tick runs them.
            forward_kinematics_acceleration(&model, &mut data, &q, &v, &zero).unwrap();
            let dh = centroidal_map_bias_at_kinematics(&model, &mut data).unwrap();
            let dh_ref = centroidal_map_bias(&model, &mut reference, &q, &v).unwrap();
            assert_eq!(dh, dh_ref, "{name}: centroidal bias");
            assert_eq!(data.hg, reference.hg, "{name}: centroidal momentum");
            center_of_mass_velocity_at_kinematics(&model, &mut data).unwrap();
            center_of_mass_velocity(&model, &mut reference, &q, &v).unwrap();
            assert_eq!(
                (data.com, data.vcom),
                (reference.com, reference.vcom),
                "{name}: CoM velocity"
            );
            jacobian_center_of_mass_at_placements(&model, &mut data).unwrap();
            jacobian_center_of_mass(&model, &mut reference, &q).unwrap();
            assert_eq!(data.Jcom, reference.Jcom, "{name}: CoM Jacobian");
            assert_eq!(data.com, reference.com, "{name}: CoM");
            let m = crba_at_placements(&model, &mut data).clone();
            assert_eq!(
                &m,
                crba(&model, &mut reference, &q).unwrap(),
                "{name}: CRBA"
            );
            let h = nonlinear_effects_at_placements(&model, &mut data, &v)
                .unwrap()
                .clone();
            let h_ref = nonlinear_effects(&model, &mut reference, &q, &v).unwrap();
            assert_eq!(&h, h_ref, "{name}: nonlinear effects");
        }
    }
}
