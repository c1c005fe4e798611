//! End-to-end localisation with synthetic deformations: an ML view (compression along x, beam
//! along x) and a CC view (compression along z, beam along z) of the full phantom (quarter model
//! plus mirrors), a 5 mm tumour at several material points at least 8 mm inside the skin; render
//! both mammograms, detect the ROIs, back-project them to candidate sets in the reference
//! configuration and intersect: the centroid must be within 1 mm of the true material point.

use crate::common::*;
use mamma_tracking::synthetic::{SmoothCompression, affine_compression};
use mamma_tracking::{
    CandidateSet, Configuration, DetectorSpec, Inclusion, InverseMap, Mirror, RenderOptions, Shape,
    SkinSurface, View, detect_roi, localise,
};
use nalgebra::Vector3;
use std::time::Instant;

const SITES: [[f64; 3]; 5] = [
    [0.010, 0.050, 0.020],
    [-0.015, 0.040, -0.030],
    [0.000, 0.080, 0.000],
    [0.012, 0.025, -0.050],
    [-0.005, 0.095, 0.010],
];

fn views_for(mesh: &mamma_hermite::Mesh, smooth: bool) -> [Vec<Vector3<f64>>; 2] {
    [0usize, 2].map(|axis| {
        if smooth {
            SmoothCompression {
                axis,
                lambda: 0.7,
                semi_axes: SEMI_AXES,
            }
            .field(mesh)
        } else {
            mesh.affine_image(&affine_compression(axis, 0.625), &Vector3::zeros())
        }
    })
}

#[test]
fn two_view_localisation_within_1mm() {
    let mesh = quarter(2);
    let m = Mirror::quarter_phantom();
    let reference = Configuration::reference(&mesh)
        .with_mirrors(m.clone())
        .unwrap();
    let ref_map = InverseMap::new(reference.clone()).unwrap();
    let skin = SkinSurface::skin(reference.clone(), 8).unwrap();
    let radius = 0.0025;
    let spacing = 0.0005;
    let opts = RenderOptions::default();
    for site in SITES {
        let x0 = Vector3::from(site);
        let depth = skin.distance(&x0).min(x0.y);
        assert!(ref_map.locate(&x0).is_some());
        assert!(depth >= 0.008, "site {site:?} is only {depth} m deep");
    }
    let mut worst = 0.0f64;
    for smooth in [false, true] {
        let fields = views_for(&mesh, smooth);
        let views: Vec<View<'_>> = fields
            .iter()
            .map(|x| {
                View::new(
                    Configuration::new(&mesh, x)
                        .unwrap()
                        .with_mirrors(m.clone())
                        .unwrap(),
                    8,
                )
                .unwrap()
            })
            .collect();
        // ML: beam along x, image axes (y, z); CC: beam along z, image axes (x, y)
        let dets: Vec<DetectorSpec> = [(Vector3::x(), Vector3::y()), (Vector3::z(), Vector3::x())]
            .iter()
            .zip(&views)
            .map(|((n, u), v)| v.fit_detector(*n, *u, 0.0005, 0.002).unwrap())
            .collect();
        println!(
            "{} deformations: site, depth below skin [mm], ROI pixels ML/CC, candidate voxels ML/CC, common voxels, volume [mm^3] (tumour 65.4), centroid error [mm], time [s]",
            if smooth {
                "smooth non-affine (lambda 0.7)"
            } else {
                "affine (lambda 0.625)"
            }
        );
        for site in SITES {
            let t0 = Instant::now();
            let x0 = Vector3::from(site);
            let inc = [Inclusion {
                shape: Shape::Sphere { centre: x0, radius },
                mu: 85.0,
            }];
            let mut sets = Vec::new();
            let mut roi_px = Vec::new();
            for (view, det) in views.iter().zip(&dets) {
                let img = view.render(det, &ref_map, &inc, &opts).unwrap();
                let roi = detect_roi(&img, 0.5e-3).unwrap();
                roi_px.push(roi.pixels(det).unwrap().len());
                sets.push(CandidateSet::from_roi(view, &reference, det, &roi, spacing).unwrap());
            }
            let loc = localise(&[&sets[0], &sets[1]], Some(x0)).unwrap();
            let err = loc.truth_distance.unwrap();
            worst = worst.max(err);
            println!(
                "{site:?}, {:.1}, {}/{}, {}/{}, {}, {:.1}, {:.3}, {:.2}",
                skin.distance(&x0).min(x0.y) * 1e3,
                roi_px[0],
                roi_px[1],
                sets[0].grid.len(),
                sets[1].grid.len(),
                loc.n_voxels,
                loc.volume * 1e9,
                err * 1e3,
                t0.elapsed().as_secs_f64()
            );
            assert!(err < 1e-3, "site {site:?}: centroid error {err} m");
            // the true centre lies in the common region's bounding box
            assert!((0..3).all(|a| loc.bbox_min[a] <= x0[a] && x0[a] <= loc.bbox_max[a]));
        }
    }
    println!(
        "worst centroid error over all sites and both deformation pairs: {:.3} mm",
        worst * 1e3
    );
}
