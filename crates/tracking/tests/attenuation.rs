//! X-ray attenuation per tissue region: the line integral through a spherical tumour region of
//! the level-2 quarter phantom under the identity and an affine compression along the beam, the
//! mirror-copy policy, the inclusion channel as a diagnostic only, the ROI by contrast, and the
//! bounded sampling against sampling every segment whole.

use crate::common::*;
use mamma_hermite::region::Shape as RegionShape;
use mamma_hermite::{RegionRule, Regions, Rule, Selector};
use mamma_tracking::attenuation::DEFAULT_REGION_SPACING;
use mamma_tracking::synthetic::{SmoothCompression, affine_compression};
use mamma_tracking::{
    AttenuationMap, Configuration, CopyPolicy, DetectorSpec, Inclusion, InverseMap,
    InverseMapOptions, MU_CARCINOMA_20KEV, MU_FAT_20KEV, MU_GLANDULAR_20KEV, Mammogram, Mirror,
    RegionClipping, RenderOptions, SamplingBounds, Shape, TissueAttenuation, TrackingError, View,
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

/// `Mammogram::reweighted` is the render with those attenuations, bit for bit: the per-tissue
/// path lengths do not depend on the attenuations (both copy policies, a compressed body).
#[test]
fn a_reweighted_mammogram_is_the_render_with_those_attenuations() {
    let mesh = quarter(2);
    let reference = Configuration::reference(&mesh)
        .with_mirrors(Mirror::quarter_phantom())
        .unwrap();
    let ref_map = InverseMap::new(reference.clone()).unwrap();
    let x = mesh.affine_image(&affine_compression(2, 0.7), &Vector3::zeros());
    let conf = Configuration::new(&mesh, &x)
        .unwrap()
        .with_mirrors(Mirror::quarter_phantom())
        .unwrap();
    let view = View::new(conf, 8).unwrap();
    let x0 = Vector3::new(0.012, 0.06, 0.025);
    let regions = tumour_regions(&mesh, x0);
    let det = DetectorSpec::centred_on(
        Vector3::new(0.0, 0.06, 0.2),
        Vector3::z(),
        Vector3::x(),
        0.001,
        [41, 41],
    )
    .unwrap();
    let opts = RenderOptions::default();
    for copies in [CopyPolicy::ModelledPartOnly, CopyPolicy::AllCopies] {
        let render = |mu| {
            view.render_regions(&det, &ref_map, &map(&regions, mu, copies), &[], &opts)
                .unwrap()
        };
        let img = render(MU_CARCINOMA_20KEV);
        assert!(img.tissue_paths[1].iter().any(|&l| l > 1e-3));
        let base = img.reweighted(&[MU_FAT_20KEV, MU_GLANDULAR_20KEV]).unwrap();
        assert_eq!(base, render(MU_GLANDULAR_20KEV));
    }
    let img = view
        .render_regions(
            &det,
            &ref_map,
            &map(&regions, MU_FAT_20KEV, CopyPolicy::AllCopies),
            &[],
            &opts,
        )
        .unwrap();
    for bad in [vec![MU_FAT_20KEV], vec![MU_FAT_20KEV, -1.0]] {
        assert!(matches!(
            img.reweighted(&bad),
            Err(TrackingError::InvalidParameter { .. })
        ));
    }
}

/// The inverse map's tolerance of the bounded-against-whole comparisons: the two renders find
/// each tissue boundary to it, their samples being elsewhere.
const TIGHT: InverseMapOptions = InverseMapOptions {
    tolerance: 1e-14,
    inside_tolerance: 1e-10,
    max_iterations: 40,
    samples_per_axis: 3,
};

/// The smooth non-affine compression by 0.7 along `axis` (0: ML, 2: CC).
fn squeeze(axis: usize) -> SmoothCompression {
    SmoothCompression {
        axis,
        lambda: 0.7,
        semi_axes: SEMI_AXES,
    }
}

/// The reference inverse map and the view of the geometry `x` (quarter-phantom mirrors), both
/// with the [`TIGHT`] tolerance.
fn tight_maps<'a>(
    mesh: &'a mamma_hermite::Mesh,
    x: &'a [Vector3<f64>],
    subdivisions: usize,
) -> (InverseMap<'a>, View<'a>) {
    let m = Mirror::quarter_phantom();
    let reference = Configuration::reference(mesh)
        .with_mirrors(m.clone())
        .unwrap();
    let deformed = Configuration::new(mesh, x)
        .unwrap()
        .with_mirrors(m)
        .unwrap();
    (
        InverseMap::with_options(reference, TIGHT).unwrap(),
        View::from_map(
            InverseMap::with_options(deformed, TIGHT).unwrap(),
            subdivisions,
        )
        .unwrap(),
    )
}

/// Render `att` on `view` with bounded sampling and with every segment sampled whole; return
/// both images and the bounds the bounded render used.
fn bounded_and_whole(
    view: &View<'_>,
    ref_map: &InverseMap<'_>,
    det: &DetectorSpec,
    att: AttenuationMap,
) -> (Mammogram, Mammogram, SamplingBounds) {
    let opts = RenderOptions::default();
    let bounds = att.sampling_bounds(view.inverse_map(), ref_map);
    let bounded = view.render_regions(det, ref_map, &att, &[], &opts).unwrap();
    let whole = att.with_clipping(RegionClipping::Off);
    let whole = view
        .render_regions(det, ref_map, &whole, &[], &opts)
        .unwrap();
    (bounded, whole, bounds)
}

/// The largest difference of the line integrals relative to the largest line integral, and of
/// the tissue paths \[m\].
fn render_difference(a: &Mammogram, b: &Mammogram) -> (f64, f64) {
    let scale = a.attenuation.iter().cloned().fold(0.0, f64::max);
    let da = a
        .attenuation
        .iter()
        .zip(&b.attenuation)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    let dl = a
        .tissue_paths
        .iter()
        .flatten()
        .zip(b.tissue_paths.iter().flatten())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    (da / scale, dl)
}

/// Bounded region sampling (only inside the deformed box of the tumour sphere) gives the image
/// of sampling every body segment whole, under a smooth non-affine compression, for both copy
/// policies; the bounds are what they should be (one box around the compressed sphere for the
/// modelled part, none or one for the mirror copies).
#[test]
fn bounded_region_sampling_equals_whole_segments() {
    let mesh = quarter(2);
    let squeeze = squeeze(0);
    let x = squeeze.field(&mesh);
    let (ref_map, view) = tight_maps(&mesh, &x, 8);
    let x0 = Vector3::new(0.01, 0.05, 0.02);
    let regions = tumour_regions(&mesh, x0);
    // the beam along x crosses the tumour and its mirror image in the x = 0 copy
    let det = DetectorSpec::centred_on(
        squeeze.apply(&x0) + Vector3::x() * 0.1,
        Vector3::x(),
        Vector3::y(),
        0.0005,
        [17, 17],
    )
    .unwrap();
    for copies in [
        CopyPolicy::ModelledPartOnly,
        CopyPolicy::AllCopies,
        CopyPolicy::Only(1),
    ] {
        let att = map(&regions, MU_CARCINOMA_20KEV, copies)
            .with_sampling(DEFAULT_REGION_SPACING, 1e-15)
            .unwrap();
        let (bounded, whole, bounds) = bounded_and_whole(&view, &ref_map, &det, att);
        let (da, dl) = render_difference(&bounded, &whole);
        let central = bounded.tissue_paths[1][det.index(8, 8)];
        println!(
            "{copies:?}: max |A_bounded - A_whole| / max A = {da:.1e}, max path difference {dl:.1e} m; central tumour path {central:.6e} m; bounds {bounds:?}"
        );
        assert!(da <= 1e-12, "{da}");
        assert!(dl <= 1e-12, "{dl}");
        assert!(central > 2.0 * R * 0.7 * 0.9, "{central}");
        if let CopyPolicy::Only(c) = copies {
            // the mirror image in copy c alone: bounds for that copy only, the same path
            for k in 0..4 {
                let n = bounds.of_copy(k).map(<[_]>::len);
                assert_eq!(n, Some(usize::from(k == c)), "copy {k}");
            }
            continue;
        }
        let boxes = bounds.of_copy(0).expect("a sphere is bounded");
        assert_eq!(boxes.len(), 1);
        let (lo, hi) = boxes[0];
        let c = squeeze.apply(&x0);
        assert!((0..3).all(|a| lo[a] < c[a] && c[a] < hi[a]));
        assert!((hi - lo).amax() < 4.0 * 2.0 * R, "{lo} {hi}");
        let expect = usize::from(copies == CopyPolicy::AllCopies);
        for c in 1..4 {
            let mirrored = bounds.of_copy(c).expect("bounded in the mirror copies too");
            assert_eq!(mirrored.len(), expect);
        }
    }
}

/// An element set is bounded by its elements' deformed boxes; a half-space (with or without a
/// bounded rule after it) is not, and is sampled whole, as before: the same images either way.
#[test]
fn element_sets_bounded_half_spaces_sampled_whole() {
    let mesh = quarter(1);
    let x = squeeze(2).field(&mesh);
    let (ref_map, view) = tight_maps(&mesh, &x, 4);
    let det = view
        .fit_detector(Vector3::z(), Vector3::x(), 0.004, 0.002)
        .unwrap();
    let rule = |name: &str, selector: Selector, tissue: usize| RegionRule {
        name: name.into(),
        rule: Rule::Select { selector, tissue },
    };
    let elements = rule(
        "set",
        Selector::Elements {
            elements: vec![3, 11],
        },
        1,
    );
    let half = rule(
        "half",
        Selector::Within(RegionShape::HalfSpace {
            point: [0.0, 0.07, 0.0],
            normal: [0.0, 1.0, 0.0],
        }),
        2,
    );
    let tissues = vec![
        TissueAttenuation::new(MU_FAT_20KEV),
        TissueAttenuation::new(MU_GLANDULAR_20KEV),
        TissueAttenuation::new(MU_CARCINOMA_20KEV),
    ];
    for (name, rules, bounded) in [
        ("element set", vec![elements.clone()], true),
        ("half-space", vec![half.clone()], false),
        (
            "element set after a half-space",
            vec![half, elements],
            false,
        ),
    ] {
        let regions = Arc::new(Regions::new(&mesh, rules).unwrap());
        let att = AttenuationMap::new(regions, tissues.clone())
            .unwrap()
            .with_sampling(DEFAULT_REGION_SPACING, 1e-15)
            .unwrap();
        let (a, b, bounds) = bounded_and_whole(&view, &ref_map, &det, att);
        let (da, dl) = render_difference(&a, &b);
        let seen: f64 = a.tissue_paths[1..].iter().flatten().sum();
        println!("{name}: relative A difference {da:.1e}, path difference {dl:.1e} m");
        assert!(da <= 1e-12 && dl <= 1e-12, "{da} {dl}");
        assert!(seen > 0.0);
        assert_eq!(bounds.of_copy(0).is_some(), bounded);
        if bounded {
            assert_eq!(bounds.of_copy(0).unwrap().len(), 2);
        } else {
            assert_eq!(a, b);
        }
    }
}
