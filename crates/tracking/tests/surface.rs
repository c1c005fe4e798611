//! Surface comparison: points sampled on a configuration's own skin are at distance ~0, points
//! shifted by 1 mm along the outward normal at 1 mm; in the reference and a deformed state, in
//! every mirror copy.

use crate::common::*;
use mamma_tracking::synthetic::SmoothCompression;
use mamma_tracking::{Configuration, Mirror, SkinSurface};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

#[test]
fn skin_distance_of_own_and_shifted_points() {
    let mesh = quarter(2);
    let phi = SmoothCompression {
        axis: 0,
        lambda: 0.7,
        semi_axes: SEMI_AXES,
    };
    let x = phi.field(&mesh);
    for (name, field) in [
        ("reference", mesh.geometry()),
        ("smoothly compressed", &x[..]),
    ] {
        let conf = Configuration::new(&mesh, field)
            .unwrap()
            .with_mirrors(Mirror::quarter_phantom())
            .unwrap();
        let t0 = Instant::now();
        let skin = SkinSurface::skin(conf.clone(), 8).unwrap();
        let build = t0.elapsed().as_secs_f64();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let faces = mesh.face_set("skin").unwrap();
        let mut on = Vec::new();
        let mut out = Vec::new();
        let mut inward = Vec::new();
        for _ in 0..2000 {
            let bf = faces[rng.random_range(0..faces.len())];
            let st = [rng.random::<f64>(), rng.random::<f64>()];
            let p = mesh.eval(field, bf.element, bf.face.xi(st));
            let (n, _) = mesh.face_normal(field, bf.element, bf.face, st);
            let copy = rng.random_range(0..4u32);
            on.push(conf.from_part(&p, copy));
            out.push(conf.from_part(&(p + n * 1e-3), copy));
            inward.push(conf.from_part(&(p - n * 1e-3), copy));
        }
        let t1 = Instant::now();
        let c0 = skin.compare(&on).unwrap();
        let dt = t1.elapsed().as_secs_f64();
        let c1 = skin.compare(&out).unwrap();
        let c2 = skin.compare(&inward).unwrap();
        println!(
            "{name}: own skin points RMS {:.2e} m max {:.2e} m; +1 mm along the normal RMS {:.6} mm (max {:.6}); -1 mm RMS {:.6} mm; build {:.0} ms, {:.2e} queries/s",
            c0.rms,
            c0.max,
            c1.rms * 1e3,
            c1.max * 1e3,
            c2.rms * 1e3,
            build * 1e3,
            on.len() as f64 / dt
        );
        assert!(c0.rms < 1e-6 && c0.max < 1e-6);
        assert!((c1.rms - 1e-3).abs() < 1e-5, "{}", c1.rms);
        assert!((c2.rms - 1e-3).abs() < 1e-5, "{}", c2.rms);
    }
}

#[test]
fn empty_or_non_finite_clouds_are_errors() {
    let mesh = quarter(1);
    let skin = SkinSurface::skin(Configuration::reference(&mesh), 4).unwrap();
    assert!(skin.compare(&[]).is_err());
    assert!(skin.compare(&[Vector3::new(f64::NAN, 0.0, 0.0)]).is_err());
    assert!(SkinSurface::new(Configuration::reference(&mesh), &["no_such_set"], 4).is_err());
}
