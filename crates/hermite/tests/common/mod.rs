//! Shared helpers of the integration tests.
#![allow(dead_code)]
use mamma_hermite::{Block, Dual8, ElementKind, Mesh, mapped_block_mesh};
use nalgebra::{Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A seeded generator.
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// A smoothly distorted, graded box: 80 x 120 x 160 mm with curved element faces and elements
/// of different sizes.
pub fn distorted_box(kind: ElementKind, n: [usize; 3]) -> Mesh {
    let map = |p: [Dual8; 3]| -> [Dual8; 3] {
        let [u, v, w] = p;
        let pi = std::f64::consts::PI;
        [
            u * 0.08 + (v * pi).sin() * w * 0.01,
            v * 0.12 + u * u * 0.008 + (w * pi * 0.5).sin() * 0.006,
            w * 0.16 + u * v * 0.01 - (u * pi).cos() * 0.004,
        ]
    };
    // graded breakpoints: elements of different sizes
    let grade = |m: usize| -> Vec<f64> {
        (0..=m)
            .map(|i| {
                let t = i as f64 / m as f64;
                0.6 * t + 0.4 * t * t
            })
            .collect()
    };
    let block = Block {
        map: Box::new(map),
        breaks: [grade(n[0]), grade(n[1]), grade(n[2])],
    };
    mapped_block_mesh(kind, block).unwrap()
}

/// A random field (one vector per dof).
pub fn random_field(mesh: &Mesh, seed: u64) -> Vec<Vector3<f64>> {
    let mut r = rng(seed);
    (0..mesh.n_dofs())
        .map(|_| {
            Vector3::new(
                r.random_range(-1.0..1.0),
                r.random_range(-1.0..1.0),
                r.random_range(-1.0..1.0),
            )
        })
        .collect()
}

/// Value and physical gradient (du_i/dX_j) of `field` at `xi` in element `e`.
pub fn value_and_gradient(
    mesh: &Mesh,
    field: &[Vector3<f64>],
    e: usize,
    xi: [f64; 3],
) -> (Vector3<f64>, Matrix3<f64>) {
    let (_, jx) = mesh.point_and_jacobian(e, xi);
    let (u, ju) = mesh.eval_with_jacobian(field, e, xi);
    (u, ju * jx.try_inverse().unwrap())
}
