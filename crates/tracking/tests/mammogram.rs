//! Simulated mammograms: path lengths through a box (every ray, including rays through
//! tessellation edges and vertices), analytic ellipsoid chords of the phantom, inclusion path
//! lengths under the identity and an affine compression, the PNG + JSON output, and the render
//! time of a 0.5 mm-pixel phantom image.

use crate::common::*;
use mamma_hermite::{BoxSpec, ElementKind};
use mamma_tracking::synthetic::{SmoothCompression, affine_compression};
use mamma_tracking::{
    Beam, Configuration, DetectorSpec, Inclusion, InverseMap, Line, Mirror, RenderOptions, Shape,
    View,
};
use nalgebra::Vector3;
use std::time::Instant;

#[test]
fn box_path_length_is_the_thickness_for_every_ray() {
    let mesh = BoxSpec {
        size: [0.08, 0.12, 0.16],
        elements: [2, 3, 4],
        origin: [0.0; 3],
        grading: Default::default(),
    }
    .build(ElementKind::Hermite)
    .unwrap();
    let conf = Configuration::reference(&mesh);
    let view = View::new(conf.clone(), 4).unwrap();
    let reference = InverseMap::new(conf).unwrap();
    let size: [f64; 3] = [0.08, 0.12, 0.16];
    // beams along each axis; 2 mm pixels whose centres sit on the 10 mm tessellation grid
    // (rays through triangle edges and vertices) and on the box faces
    for axis in 0..3 {
        let (a1, a2) = ((axis + 1) % 3, (axis + 2) % 3);
        let mut normal = Vector3::zeros();
        normal[axis] = 1.0;
        let mut u = Vector3::zeros();
        u[a1] = 1.0;
        let v = normal.cross(&u);
        let pixel: f64 = 0.002;
        let extent = [
            ((size[a1] + 0.02) / pixel).round() as usize + 1,
            ((size[a2] + 0.02) / pixel).round() as usize + 1,
        ];
        let mut origin = normal * 0.5;
        origin[a1] = -0.011;
        origin[a2] = -0.011;
        let det = DetectorSpec {
            normal,
            origin,
            u,
            v,
            pixel_size: pixel,
            extent,
            beam: Beam::Parallel,
        };
        let img = view
            .render(&det, &reference, &[], &RenderOptions::default())
            .unwrap();
        let (mut inside, mut outside, mut boundary, mut max_err) = (0, 0, 0, 0.0f64);
        for j in 0..extent[1] {
            for i in 0..extent[0] {
                let c = det.point(i as f64 + 0.5, j as f64 + 0.5);
                let l = img.tissue_path[det.index(i, j)];
                let (s, t) = (c.dot(&u), c.dot(&v));
                let (sa, sb) = (size[a1], size[a2]);
                let margin = 1e-9;
                let on = |w: f64, hi: f64| (w.abs() < margin) || ((w - hi).abs() < margin);
                if on(s, sa) || on(t, sb) {
                    // in the plane of a box face: ill-posed (the face's vertices are planar
                    // only to round-off, the ray may cross the face anywhere), but bounded
                    boundary += 1;
                    assert!(
                        (0.0..=size[axis] + 1e-9).contains(&l),
                        "boundary ray {i},{j}: {l}"
                    );
                } else if s > 0.0 && s < sa && t > 0.0 && t < sb {
                    inside += 1;
                    max_err = max_err.max((l - size[axis]).abs());
                } else {
                    outside += 1;
                    assert_eq!(l, 0.0, "outside ray {i},{j}");
                }
            }
        }
        println!(
            "box, beam along axis {axis}: {inside} rays inside (max |L - {:.3}| = {max_err:.1e} m), {outside} outside (L = 0), {boundary} on the boundary; inconsistent rays: {}",
            size[axis], img.inconsistent_rays
        );
        assert!(max_err < 1e-9);
        assert_eq!(img.inconsistent_rays, 0);
    }
    // a point source: the central rays cross both z faces, L = thickness / cos(angle)
    let det = DetectorSpec {
        normal: Vector3::z(),
        origin: Vector3::new(0.0, 0.0, 0.3),
        u: Vector3::x(),
        v: Vector3::y(),
        pixel_size: 0.002,
        extent: [40, 60],
        beam: Beam::PointSource { distance: 0.65 },
    };
    let img = view
        .render(&det, &reference, &[], &RenderOptions::default())
        .unwrap();
    let mut max_err = 0.0f64;
    for j in 20..40 {
        for i in 10..30 {
            let d = det.ray(i as f64 + 0.5, j as f64 + 0.5).unwrap().direction;
            let l = img.tissue_path[det.index(i, j)];
            max_err = max_err.max((l - 0.16 / d.z).abs());
        }
    }
    println!("box, point source 0.65 m: max |L - t / cos| = {max_err:.1e} m over 400 central rays");
    assert!(max_err < 1e-9);
}

/// Chord of the Hermite body along a line, found by bisection with the inverse map from an
/// inside point (the line's point at parameter 0) to points 0.2 m away.
fn hermite_chord(map: &InverseMap<'_>, line: &Line) -> f64 {
    let mut ends = [0.0; 2];
    for (k, dir) in [-1.0f64, 1.0].iter().enumerate() {
        let (mut lo, mut hi) = (0.0, 0.2);
        assert!(map.locate(&line.at(0.0)).is_some());
        while hi - lo > 1e-12 {
            let mid = 0.5 * (lo + hi);
            if map.locate(&line.at(dir * mid)).is_some() {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        ends[k] = lo;
    }
    ends[0] + ends[1]
}

#[test]
fn phantom_central_chords_match_the_ellipsoid() {
    let mesh = quarter(2);
    let conf = Configuration::reference(&mesh)
        .with_mirrors(Mirror::quarter_phantom())
        .unwrap();
    let [a, b, c] = SEMI_AXES;
    println!(
        "subdivisions, ray (beam; through), L tessellated, L Hermite body (bisection), L ellipsoid, |tess - Hermite|, |tess - ellipsoid|"
    );
    let mut worst = [[0.0f64; 2]; 2];
    for n in [4usize, 8, 16] {
        let view = View::new(conf.clone(), n).unwrap();
        let rays = [
            // ML rays along x through (y, z); z = 0 lies on a mirror plane
            (Vector3::x(), Vector3::new(0.0, 0.06, 0.0)),
            (Vector3::x(), Vector3::new(0.0, 0.03, 0.011)),
            (Vector3::x(), Vector3::new(0.0, 0.09, -0.025)),
            // CC rays along z through (x, y)
            (Vector3::z(), Vector3::new(0.0, 0.06, 0.0)),
            (Vector3::z(), Vector3::new(-0.013, 0.02, 0.0)),
        ];
        for (d, p) in rays {
            let line = Line::new(p, d).unwrap();
            let lt = view.surface().path_length(&line);
            let lh = hermite_chord(view.inverse_map(), &line);
            let e = if d.x == 1.0 {
                2.0 * a * (1.0 - (p.y / b).powi(2) - (p.z / c).powi(2)).sqrt()
            } else {
                2.0 * c * (1.0 - (p.x / a).powi(2) - (p.y / b).powi(2)).sqrt()
            };
            println!(
                "{n:2}, ({:?}; {:?}), {lt:.7}, {lh:.7}, {e:.7}, {:.1e}, {:.1e}",
                d.as_slice(),
                p.as_slice(),
                (lt - lh).abs(),
                (lt - e).abs()
            );
            let w = &mut worst[usize::from(n == 16)];
            if n >= 8 {
                w[0] = w[0].max((lt - lh).abs());
                w[1] = w[1].max((lt - e).abs());
            }
        }
    }
    // stated accuracy (level 2): the tessellated chord is within 2e-4 m (8 subdivisions per face)
    // resp. 5e-5 m (16) of the Hermite body's chord: the chordal sag of the triangles, O(h^2),
    // largest where the ray meets the skin obliquely; the Hermite body's chord is within 3.5e-4 m
    // of the ellipsoid's (mesh.md: skin deviation up to 1.2e-4 m per side at level 2, largest
    // near the block seams), so the tessellated chord is within 5e-4 m of the analytic one
    for (k, n) in [8, 16].iter().enumerate() {
        println!(
            "{n} subdivisions: max |tess - Hermite| = {:.1e} m, max |tess - ellipsoid| = {:.1e} m",
            worst[k][0], worst[k][1]
        );
        assert!(worst[k][1] < 5e-4);
    }
    assert!(worst[0][0] < 2e-4);
    assert!(worst[1][0] < 5e-5);
}

#[test]
fn inclusion_path_under_identity_and_affine_compression() {
    let mesh = quarter(2);
    let m = Mirror::quarter_phantom();
    let reference = Configuration::reference(&mesh)
        .with_mirrors(m.clone())
        .unwrap();
    let ref_map = InverseMap::new(reference.clone()).unwrap();
    let r = 0.0025;
    let x0 = Vector3::new(0.01, 0.05, -0.02);
    let inc = [Inclusion {
        shape: Shape::Sphere {
            centre: x0,
            radius: r,
        },
        mu: 85.0,
    }];
    let opts = RenderOptions::default();
    let a = affine_compression(0, 0.625);
    let xa = mesh.affine_image(&a, &Vector3::zeros());
    let deformed = Configuration::new(&mesh, &xa)
        .unwrap()
        .with_mirrors(m)
        .unwrap();
    for (name, conf, lambda) in [
        ("identity", reference.clone(), 1.0),
        ("affine 0.625", deformed, 0.625),
    ] {
        let view = View::new(conf, 8).unwrap();
        let centre = if lambda == 1.0 { x0 } else { a * x0 };
        let det = DetectorSpec::centred_on(
            centre + Vector3::x() * 0.1,
            Vector3::x(),
            Vector3::y(),
            0.0005,
            [11, 11],
        )
        .unwrap();
        let img = view.render(&det, &ref_map, &inc, &opts).unwrap();
        let k = det.index(5, 5);
        let l = img.inclusion_path[0][k];
        let expect = 2.0 * r * lambda;
        // the tissue chord through the centre: lambda times the reference ellipsoid chord
        let [sa, sb, sc] = SEMI_AXES;
        let chord = 2.0 * sa * (1.0 - (x0.y / sb).powi(2) - (x0.z / sc).powi(2)).sqrt() * lambda;
        println!(
            "{name}: central inclusion path {l:.10} m, expected 2 r lambda = {expect:.10} (error {:.1e}); tissue path {:.6} vs chord {:.6}; attenuation {:.4}",
            (l - expect).abs(),
            img.tissue_path[k],
            chord,
            img.attenuation[k]
        );
        assert!((l - expect).abs() < 1e-8, "{l} vs {expect}");
        assert!((img.tissue_path[k] - chord).abs() < 3e-4);
        let a_expect = opts.tissue_mu * img.tissue_path[k] + (85.0 - opts.tissue_mu) * l;
        assert!((img.attenuation[k] - a_expect).abs() < 1e-12);
        // pixels far from the centre see no inclusion
        assert_eq!(img.inclusion_path[0][det.index(0, 0)], 0.0);
    }
}

#[test]
fn render_phantom_png_and_sidecar_and_timing() {
    let mesh = quarter(2);
    let m = Mirror::quarter_phantom();
    let reference = Configuration::reference(&mesh)
        .with_mirrors(m.clone())
        .unwrap();
    let ref_map = InverseMap::new(reference).unwrap();
    let phi = SmoothCompression {
        axis: 0,
        lambda: 0.7,
        semi_axes: SEMI_AXES,
    };
    let x = phi.field(&mesh);
    let t0 = Instant::now();
    let view = View::new(
        Configuration::new(&mesh, &x)
            .unwrap()
            .with_mirrors(m)
            .unwrap(),
        8,
    )
    .unwrap();
    let prep = t0.elapsed().as_secs_f64();
    let det = view
        .fit_detector(Vector3::x(), Vector3::y(), 0.0005, 0.002)
        .unwrap();
    let inc = [Inclusion {
        shape: Shape::Sphere {
            centre: Vector3::new(0.01, 0.05, 0.02),
            radius: 0.0025,
        },
        mu: 85.0,
    }];
    let t1 = Instant::now();
    let img = view
        .render(&det, &ref_map, &inc, &RenderOptions::default())
        .unwrap();
    let dt = t1.elapsed().as_secs_f64();
    println!(
        "render ML view of the smoothly compressed level-2 phantom: {} x {} pixels of 0.5 mm, {} triangles x 4 mirror copies, {} threads: prepare {:.0} ms, render {:.3} s ({:.2e} rays/s); inconsistent rays {}",
        det.extent[0],
        det.extent[1],
        view.surface().triangulation().triangles.len(),
        rayon::current_num_threads(),
        prep * 1e3,
        dt,
        det.n_pixels() as f64 / dt,
        img.inconsistent_rays
    );
    assert_eq!(img.inconsistent_rays, 0);
    let dir = std::env::temp_dir().join(format!("mamma-tracking-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("ml.png");
    let json = img.write_png(&png).unwrap();
    let back = image::open(&png).unwrap();
    assert_eq!(back.color(), image::ColorType::L16);
    assert_eq!(back.width() as usize, det.extent[0]);
    let sidecar: mamma_tracking::MammogramSidecar =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(sidecar.detector.width, det.extent[0]);
    assert_eq!(sidecar.inclusions.len(), 1);
    assert!((sidecar.attenuation_scale - img.attenuation_scale()).abs() == 0.0);
    // the brightest pixel decodes to the scale
    let max_grey = back.to_luma16().pixels().map(|p| p.0[0]).max().unwrap();
    assert_eq!(max_grey, 65535);
    println!("wrote {} and {}", png.display(), json.display());
    std::fs::remove_dir_all(&dir).ok();
    // a bad detector is an error
    let mut bad = det;
    bad.u = Vector3::new(1.0, 1.0, 0.0);
    assert!(
        view.render(&bad, &ref_map, &inc, &RenderOptions::default())
            .is_err()
    );
}
