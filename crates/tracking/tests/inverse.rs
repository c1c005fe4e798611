//! Inverse mapping: round trips X -> x -> X on affine and smooth non-affine deformations of the
//! level-2 quarter phantom (points inside elements and on faces, edges and nodes, in every mirror
//! copy), outside points, forward tracking, and the throughput of `locate_many`.

use crate::common::*;
use mamma_tracking::synthetic::{SmoothCompression, affine_compression};
use mamma_tracking::{
    Configuration, InverseMap, Mirror, SURFACE_SNAP_DISTANCE, map_point, map_points, track_points,
};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

type ExactMap = dyn Fn(&Vector3<f64>) -> Vector3<f64>;

/// Round trip of `n` random material points through the deformed field `x`; returns the max
/// error of X -> x -> X and the max error of x against `exact` (if given).
fn round_trip(
    mesh: &mamma_hermite::Mesh,
    x: &[Vector3<f64>],
    exact: Option<&ExactMap>,
    n: usize,
    seed: u64,
) -> (f64, f64, usize) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let m = Mirror::quarter_phantom();
    let reference = Configuration::reference(mesh)
        .with_mirrors(m.clone())
        .unwrap();
    let deformed = Configuration::new(mesh, x)
        .unwrap()
        .with_mirrors(m)
        .unwrap();
    let ref_map = InverseMap::new(reference.clone()).unwrap();
    let def_map = InverseMap::new(deformed.clone()).unwrap();
    let pts: Vec<Vector3<f64>> = random_material_points(mesh, n, &mut rng)
        .iter()
        .map(|(_, _, p)| random_copy(p, &mut rng))
        .collect();
    let fwd = map_points(&ref_map, &deformed, &pts).unwrap();
    let xs: Vec<Vector3<f64>> = fwd
        .iter()
        .zip(&pts)
        .map(|(x, p)| x.unwrap_or_else(|| panic!("material point {p:?} not located")))
        .collect();
    let back = map_points(&def_map, &reference, &xs).unwrap();
    let mut err = 0.0f64;
    let mut err_exact = 0.0f64;
    for ((p, x), b) in pts.iter().zip(&xs).zip(&back) {
        let b = b.unwrap_or_else(|| panic!("deformed point {x:?} (of {p:?}) not located"));
        err = err.max((b - p).norm());
        if let Some(f) = exact {
            err_exact = err_exact.max((f(p) - x).norm());
        }
    }
    (err, err_exact, n)
}

#[test]
fn round_trip_affine_compression_is_exact() {
    let mesh = quarter(2);
    let a = affine_compression(0, 0.625);
    let x = mesh.affine_image(&a, &Vector3::zeros());
    let f = move |p: &Vector3<f64>| a * p;
    let (err, err_exact, n) = round_trip(&mesh, &x, Some(&f), 4000, 1);
    println!(
        "affine diag(0.625, 1.2649, 1.2649), {n} points: max |X' - X| = {err:.2e} m, max |x - A X| = {err_exact:.2e} m"
    );
    assert!(err < 1e-9, "round trip error {err}");
    assert!(err_exact < 1e-12, "forward error {err_exact}");
}

#[test]
fn round_trip_smooth_nonaffine_compressions() {
    let mesh = quarter(2);
    for axis in [0usize, 2] {
        let phi = SmoothCompression {
            axis,
            lambda: 0.7,
            semi_axes: SEMI_AXES,
        };
        let x = phi.field(&mesh);
        let (err, _, n) = round_trip(&mesh, &x, None, 4000, 2 + axis as u64);
        println!(
            "smooth compression along axis {axis} (lambda 0.7), {n} points: max |X' - X| = {err:.2e} m"
        );
        assert!(err < 1e-9, "round trip error {err}");
    }
}

#[test]
fn nonaffine_field_follows_the_analytic_map() {
    // the Hermite interpolant of phi o X is close to phi(X) (sanity check of the synthetic map)
    let mesh = quarter(2);
    let phi = SmoothCompression {
        axis: 0,
        lambda: 0.7,
        semi_axes: SEMI_AXES,
    };
    let x = phi.field(&mesh);
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut err = 0.0f64;
    for (e, xi, p) in random_material_points(&mesh, 500, &mut rng) {
        err = err.max((mesh.eval(&x, e, xi) - phi.apply(&p)).norm());
    }
    println!("|x_h - phi(X)| max = {err:.2e} m");
    assert!(err < 1e-4);
}

#[test]
fn points_outside_the_body_are_outside() {
    let mesh = quarter(2);
    let m = Mirror::quarter_phantom();
    let phi = SmoothCompression {
        axis: 2,
        lambda: 0.7,
        semi_axes: SEMI_AXES,
    };
    let x = phi.field(&mesh);
    let reference = Configuration::reference(&mesh)
        .with_mirrors(m.clone())
        .unwrap();
    let deformed = Configuration::new(&mesh, &x)
        .unwrap()
        .with_mirrors(m)
        .unwrap();
    let ref_map = InverseMap::new(reference).unwrap();
    let def_map = InverseMap::new(deformed.clone()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let skin = mesh.face_set("skin").unwrap();
    let mut outside = Vec::new();
    for _ in 0..500 {
        let bf = skin[rng.random_range(0..skin.len())];
        let st = [rng.random::<f64>(), rng.random::<f64>()];
        let p = mesh.point(bf.element, bf.face.xi(st));
        // 2 % beyond the ellipsoid along the centre ray: >= 0.8 mm outside
        outside.push(random_copy(&(p * 1.02), &mut rng));
    }
    outside.push(Vector3::new(0.0, -0.001, 0.0)); // behind the chest wall
    outside.push(Vector3::new(0.01, -1e-6, 0.01));
    outside.push(Vector3::new(0.0, 0.1201 + 1e-3, 0.0)); // beyond the nipple
    outside.push(Vector3::new(1.0, 1.0, 1.0));
    outside.push(Vector3::new(f64::NAN, 0.0, 0.0));
    let located = ref_map.locate_many(&outside);
    let wrong = located.iter().filter(|l| l.is_some()).count();
    println!(
        "reference: {} outside points, {wrong} located",
        outside.len()
    );
    assert_eq!(wrong, 0);
    // deformed: the images of the outside points under the analytic map are outside too
    let outside_def: Vec<Vector3<f64>> = outside[..500].iter().map(|p| phi.apply(p)).collect();
    let wrong_def = def_map
        .locate_many(&outside_def)
        .iter()
        .filter(|l| l.is_some())
        .count();
    println!(
        "deformed: {} outside points, {wrong_def} located",
        outside_def.len()
    );
    assert_eq!(wrong_def, 0);
    // and material_point says None
    assert!(
        def_map
            .material_point(ref_map.configuration(), &Vector3::new(0.0, -0.01, 0.0))
            .unwrap()
            .is_none()
    );
}

#[test]
fn forward_tracking_reports_positions() {
    let mesh = quarter(2);
    let m = Mirror::quarter_phantom();
    let a = affine_compression(2, 0.625);
    let x = mesh.affine_image(&a, &Vector3::zeros());
    let reference = Configuration::reference(&mesh)
        .with_mirrors(m.clone())
        .unwrap();
    let deformed = Configuration::new(&mesh, &x)
        .unwrap()
        .with_mirrors(m)
        .unwrap();
    let ref_map = InverseMap::new(reference).unwrap();
    // the benchmark scenes' material points: nipple and interior, plus a mirrored one and an outside one
    let pts = [
        Vector3::new(0.0, 0.120, 0.0),
        Vector3::new(0.010, 0.060, 0.020),
        Vector3::new(-0.010, 0.060, -0.020),
        Vector3::new(0.0, 0.2, 0.0),
    ];
    let tracked = track_points(&ref_map, &deformed, &pts).unwrap();
    for t in &tracked {
        println!(
            "X = {:?} -> x = {:?}",
            t.from.as_slice(),
            t.to.map(|v| [v.x, v.y, v.z])
        );
    }
    for (t, p) in tracked.iter().zip(&pts).take(3) {
        // the tip (0, b, 0) of the ellipsoid lies a few um outside the fitted level-2 skin: it is
        // taken at the nearest surface point, within SURFACE_SNAP_DISTANCE
        let on_body = Configuration::reference(&mesh)
            .with_mirrors(Mirror::quarter_phantom())
            .unwrap()
            .point(&t.location.unwrap());
        assert!((on_body - p).norm() <= SURFACE_SNAP_DISTANCE, "{on_body:?}");
        assert!((t.to.unwrap() - a * on_body).norm() < 1e-12);
        assert!((t.displacement.unwrap() - (a * on_body - p)).norm() < 1e-12);
    }
    assert!(tracked[3].to.is_none() && tracked[3].location.is_none());
    // mismatched configurations are an error, not a panic
    let other = quarter(1);
    let bad = Configuration::reference(&other)
        .with_mirrors(Mirror::quarter_phantom())
        .unwrap();
    assert!(map_point(&ref_map, &bad, &pts[0]).is_err());
}

#[test]
fn locate_many_throughput_level2() {
    let mesh = quarter(2);
    let phi = SmoothCompression {
        axis: 0,
        lambda: 0.7,
        semi_axes: SEMI_AXES,
    };
    let x = phi.field(&mesh);
    let t0 = Instant::now();
    let map = InverseMap::new(
        Configuration::new(&mesh, &x)
            .unwrap()
            .with_mirrors(Mirror::quarter_phantom())
            .unwrap(),
    )
    .unwrap();
    let build = t0.elapsed().as_secs_f64();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    // uniform points in the deformed full body's box: inside and outside
    let (lo, hi) = map.part_bounds();
    let pts: Vec<Vector3<f64>> = (0..100_000)
        .map(|_| {
            let p = Vector3::new(
                rng.random_range(lo.x..hi.x),
                rng.random_range(lo.y..hi.y),
                rng.random_range(lo.z..hi.z),
            );
            random_copy(&p, &mut rng)
        })
        .collect();
    let t1 = Instant::now();
    let found = map.locate_many(&pts);
    let dt = t1.elapsed().as_secs_f64();
    let inside = found.iter().filter(|l| l.is_some()).count();
    println!(
        "locate_many, level-2 quarter phantom ({} elements), {} threads: build {:.1} ms; {} points ({} inside) in {:.3} s = {:.3e} points/s",
        mesh.n_elements(),
        rayon::current_num_threads(),
        build * 1e3,
        pts.len(),
        inside,
        dt,
        pts.len() as f64 / dt
    );
    // material points only (all inside)
    let mats: Vec<Vector3<f64>> = random_material_points(&mesh, 100_000, &mut rng)
        .iter()
        .map(|(e, xi, _)| mesh.eval(&x, *e, *xi))
        .collect();
    let t2 = Instant::now();
    let found = map.locate_many(&mats);
    let dt = t2.elapsed().as_secs_f64();
    assert!(found.iter().all(|l| l.is_some()));
    println!(
        "locate_many, inside points only: {} points in {:.3} s = {:.3e} points/s",
        mats.len(),
        dt,
        mats.len() as f64 / dt
    );
}
