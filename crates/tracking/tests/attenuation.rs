//! X-ray attenuation per tissue region: the line integral through a spherical tumour region of
//! the level-2 quarter phantom under the identity and an affine compression along the beam, the
//! mirror-copy policy, the inclusion channel as a diagnostic only, and the ROI by contrast.

mod common;

use common::*;
use mamma_hermite::region::Shape as RegionShape;
use mamma_hermite::{RegionRule, Regions, Rule, Selector};
use mamma_tracking::synthetic::affine_compression;
use mamma_tracking::{
    AttenuationMap, Configuration, CopyPolicy, DetectorSpec, Inclusion, InverseMap,
    MU_CARCINOMA_20KEV, MU_FAT_20KEV, Mirror, RenderOptions, Shape, TissueAttenuation, View,
    detect_roi_contrast,
};
use nalgebra::Vector3;
use std::sync::Arc;

const R: f64 = 0.0025;

fn tumour_regions(mesh: &mamma_hermite::Mesh, x0: Vector3<f64>) -> Arc<Regions> {
    let rule = RegionRule {
        name: "tumour".into(),
        rule: Rule::Select {
            selector: Selector::Within(RegionShape::Sphere {
                centre: x0.into(),
                radius: R,
            }),
            tissue: 1,
        },
    };
    Arc::new(Regions::new(mesh, vec![rule]).unwrap())
}

fn map(regions: &Arc<Regions>, tumour_mu: f64, copies: CopyPolicy) -> AttenuationMap {
    AttenuationMap::new(
        regions.clone(),
        vec![
            TissueAttenuation::new(MU_FAT_20KEV),
            TissueAttenuation {
                mu: tumour_mu,
                copies,
            },
        ],
    )
    .unwrap()
}

#[test]
fn tumour_region_line_integral_under_identity_and_compression() {
    let mesh = quarter(2);
    let m = Mirror::quarter_phantom();
    let reference = Configuration::reference(&mesh)
        .with_mirrors(m.clone())
        .unwrap();
    let ref_map = InverseMap::new(reference.clone()).unwrap();
    // the tumour in the modelled part (x, z >= 0); the x-beam through it also crosses its mirror
    // image in the x = 0 copy
    let x0 = Vector3::new(0.01, 0.05, 0.02);
    let regions = tumour_regions(&mesh, x0);
    let a = affine_compression(0, 0.625);
    let xa = mesh.affine_image(&a, &Vector3::zeros());
    let deformed = Configuration::new(&mesh, &xa)
        .unwrap()
        .with_mirrors(m)
        .unwrap();
    let opts = RenderOptions::default();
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
        let k = det.index(5, 5);
        for (copies, n_images) in [
            (CopyPolicy::ModelledPartOnly, 1.0),
            (CopyPolicy::AllCopies, 2.0),
        ] {
            let att = map(&regions, MU_CARCINOMA_20KEV, copies);
            let img = view
                .render_regions(&det, &ref_map, &att, &[], &opts)
                .unwrap();
            let l = img.tissue_paths[1][k];
            let expect = n_images * 2.0 * R * lambda;
            let lt = img.tissue_path[k];
            let a_expect = MU_FAT_20KEV * (lt - l) + MU_CARCINOMA_20KEV * l;
            println!(
                "{name}, {copies:?}: central tumour path {l:.10} m, expected {expect:.10} (error {:.1e}); A = {:.6}",
                (l - expect).abs(),
                img.attenuation[k]
            );
            assert!((l - expect).abs() < 1e-8, "{l} vs {expect}");
            assert!((img.tissue_paths[0][k] + l - lt).abs() < 1e-15);
            assert!((img.attenuation[k] - a_expect).abs() < 1e-12);
            assert_eq!(img.tissue_paths[1][det.index(0, 0)], 0.0);
        }
    }
}

/// Without rules the region renderer is the homogeneous one; inclusions given to it are
/// computed (diagnostic channel) but do not attenuate.
#[test]
fn homogeneous_map_and_diagnostic_inclusions() {
    let mesh = quarter(1);
    let conf = Configuration::reference(&mesh)
        .with_mirrors(Mirror::quarter_phantom())
        .unwrap();
    let ref_map = InverseMap::new(conf.clone()).unwrap();
    let view = View::new(conf, 4).unwrap();
    let det = view
        .fit_detector(Vector3::z(), Vector3::x(), 0.004, 0.002)
        .unwrap();
    let inc = [Inclusion {
        shape: Shape::Sphere {
            centre: Vector3::new(0.01, 0.05, 0.02),
            radius: 0.005,
        },
        mu: 200.0,
    }];
    let opts = RenderOptions::default();
    let plain = view.render(&det, &ref_map, &[], &opts).unwrap();
    let homogeneous = AttenuationMap::homogeneous(opts.tissue_mu).unwrap();
    let regions = view
        .render_regions(&det, &ref_map, &homogeneous, &inc, &opts)
        .unwrap();
    assert_eq!(plain.attenuation, regions.attenuation);
    assert_eq!(plain.tissue_path, regions.tissue_paths[0]);
    assert!(regions.inclusion_path[0].iter().any(|&l| l > 0.005));
    let old = view.render(&det, &ref_map, &inc, &opts).unwrap();
    assert!(
        old.attenuation
            .iter()
            .zip(&plain.attenuation)
            .any(|(a, b)| a > b)
    );
}

/// The tumour's contrast against the same view without it (its tissue attenuating as fat)
/// makes the ROI: the pixels whose rays cross the tumour region, nothing else.
#[test]
fn roi_by_contrast_finds_the_tumour_region() {
    let mesh = quarter(2);
    let conf = Configuration::reference(&mesh)
        .with_mirrors(Mirror::quarter_phantom())
        .unwrap();
    let ref_map = InverseMap::new(conf.clone()).unwrap();
    let view = View::new(conf, 8).unwrap();
    let x0 = Vector3::new(0.012, 0.06, 0.025);
    let regions = tumour_regions(&mesh, x0);
    let det = DetectorSpec::centred_on(
        x0 + Vector3::z() * 0.2,
        Vector3::z(),
        Vector3::x(),
        0.0005,
        [21, 21],
    )
    .unwrap();
    let opts = RenderOptions::default();
    let part_only = CopyPolicy::ModelledPartOnly;
    let img = view
        .render_regions(
            &det,
            &ref_map,
            &map(&regions, MU_CARCINOMA_20KEV, part_only),
            &[],
            &opts,
        )
        .unwrap();
    let base = view
        .render_regions(
            &det,
            &ref_map,
            &map(&regions, MU_FAT_20KEV, part_only),
            &[],
            &opts,
        )
        .unwrap();
    // half a millimetre of tumour path
    let threshold = 0.5e-3 * (MU_CARCINOMA_20KEV - MU_FAT_20KEV);
    let roi = detect_roi_contrast(&img, &base, threshold).unwrap();
    let pixels = roi.pixels(&det).unwrap();
    for [i, j] in &pixels {
        assert!(img.tissue_paths[1][det.index(*i, *j)] > 0.5e-3 - 1e-9);
    }
    let expected = (0..det.n_pixels())
        .filter(|&k| img.tissue_paths[1][k] > 0.5e-3)
        .count();
    assert_eq!(pixels.len(), expected);
    assert!(expected > 20, "{expected} pixels");
    assert!(detect_roi_contrast(&img, &img, 1e-12).is_err());
}
