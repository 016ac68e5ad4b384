//! Shared helpers of the integration tests (robots and random states).
#![allow(dead_code)]

use magneto_model::Model;
use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Path of an asset under the repository's `assets/`.
pub fn asset(p: &str) -> String {
    format!("{}/../../assets/{p}", env!("CARGO_MANIFEST_DIR"))
}

/// Magneto, the pendulum and the branched prismatic tree.
pub fn robots() -> Vec<(&'static str, Model)> {
    [
        ("magneto", "magneto.urdf"),
        ("pendulum", "test/pendulum.urdf"),
        ("branched_prismatic", "test/branched_prismatic.urdf"),
        ("magneto_hexa", "magneto-hexa.urdf"),
    ]
    .into_iter()
    .map(|(n, p)| (n, Model::from_urdf_file(asset(p)).unwrap()))
    .collect()
}

/// A seeded random generator.
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// A random vector with entries uniform in `[-s, s]`.
pub fn rand_vec(rng: &mut ChaCha8Rng, n: usize, s: f64) -> DVector<f64> {
    DVector::from_fn(n, |_, _| rng.random_range(-s..=s))
}
