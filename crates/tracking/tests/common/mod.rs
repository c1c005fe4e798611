//! Shared helpers of the tracking tests.
#![allow(dead_code)]

use mamma_hermite::{ElementKind, Mesh, PhantomPart, PhantomSpec};
use nalgebra::Vector3;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// The quarter phantom at `level`, tricubic Hermite.
pub fn quarter(level: usize) -> Mesh {
    PhantomSpec::level(PhantomPart::Quarter, level)
        .build(ElementKind::Hermite)
        .expect("phantom")
}

/// Semi-axes of the default phantom [m].
pub const SEMI_AXES: [f64; 3] = [0.040, 0.120, 0.080];

/// A random element coordinate, with a fair share of face, edge and node points.
pub fn random_xi(rng: &mut ChaCha8Rng) -> [f64; 3] {
    let kind = rng.random_range(0..4u32); // 0 interior, 1 face, 2 edge, 3 node
    let mut xi: [f64; 3] = std::array::from_fn(|_| rng.random::<f64>());
    let fixed = kind as usize; // number of coordinates put on 0 or 1
    let mut axes = [0usize, 1, 2];
    for i in (1..3).rev() {
        let j = rng.random_range(0..=i);
        axes.swap(i, j);
    }
    for &a in axes.iter().take(fixed) {
        xi[a] = if rng.random::<bool>() { 1.0 } else { 0.0 };
    }
    xi
}

/// Random material points of the part: (element, xi, X).
pub fn random_material_points(
    mesh: &Mesh,
    n: usize,
    rng: &mut ChaCha8Rng,
) -> Vec<(usize, [f64; 3], Vector3<f64>)> {
    (0..n)
        .map(|_| {
            let e = rng.random_range(0..mesh.n_elements());
            let xi = random_xi(rng);
            (e, xi, mesh.point(e, xi))
        })
        .collect()
}

/// Reflect a part point into a random quarter-phantom mirror copy.
pub fn random_copy(p: &Vector3<f64>, rng: &mut ChaCha8Rng) -> Vector3<f64> {
    let mut q = *p;
    if rng.random::<bool>() {
        q.x = -q.x;
    }
    if rng.random::<bool>() {
        q.z = -q.z;
    }
    q
}

/// The view of the configuration `x` of `mesh` with mirrors, its surface triangulated with 8
/// subdivisions per face.
pub fn mirrored_view<'a>(
    mesh: &'a Mesh,
    x: &'a [Vector3<f64>],
    mirrors: Vec<mamma_tracking::Mirror>,
) -> mamma_tracking::View<'a> {
    let config = mamma_tracking::Configuration::new(mesh, x)
        .and_then(|c| c.with_mirrors(mirrors))
        .expect("configuration");
    mamma_tracking::View::new(config, 8).expect("view")
}
