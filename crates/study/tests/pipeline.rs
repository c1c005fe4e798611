//! The study pipeline on the level-1 quarter phantom (CC and ML solved by the mechanics and
//! contact layers): the self-consistent case localises within the sampling error, the confidence
//! region holds the truth, the clinical baseline is computed from the truth images, and `c1`
//! does not change a displacement-driven homogeneous incompressible neo-Hookean solution.

use mamma_hermite::PhantomPart;
use mamma_study::study::STIFF_TUMOUR_QUADRATURE;
use mamma_study::{
    Mismatch, ModelSpec, Pair, PipelineOptions, StiffTumour, StudyError, Tumour, ViewKind,
    solve_views,
};
use nalgebra::Vector3;

#[test]
fn mlo_needs_the_full_phantom_and_plates_follow_the_spec() {
    let quarter = ModelSpec::default();
    assert!(matches!(
        quarter.plates(ViewKind::Mlo),
        Err(StudyError::Unsupported(_))
    ));
    // quarter CC: one plate, the symmetry plane z = 0 is the other; 160 -> 100 mm
    assert_eq!(quarter.plates(ViewKind::Cc).unwrap().len(), 1);
    assert!((quarter.plate_separation(ViewKind::Cc) - 0.100).abs() < 1e-15);
    let full = ModelSpec {
        part: PhantomPart::Full,
        plate_offset: 1e-3,
        ..ModelSpec::default()
    };
    let mlo = full.plates(ViewKind::Mlo).unwrap();
    assert_eq!(mlo.len(), 2);
    // h = sqrt((40 cos 45)^2 + (80 sin 45)^2) mm, both plates 1 mm further in
    let h = (0.5f64 * (0.04f64.powi(2) + 0.08f64.powi(2))).sqrt();
    assert!((full.plate_separation(ViewKind::Mlo) - 2.0 * (0.625 * h - 1e-3)).abs() < 1e-15);
    let n = Vector3::from(mlo[0].normal);
    assert!((Vector3::from(mlo[0].to.unwrap()).dot(&n) + (0.625 * h - 1e-3)).abs() < 1e-15);
    // the full model's chest wall holds the motion along the plates: z for ML (plates normal
    // x; the wall sliding along z left the ML solve under-constrained), x for CC and MLO
    let wall = |kind| match &full.boundary(kind)[0] {
        mamma_mechanics::BoundaryCondition::Displacement { value, .. } => *value,
        other => panic!("{other:?}"),
    };
    assert_eq!(wall(ViewKind::Ml), [None, Some(0.0), Some(0.0)]);
    assert_eq!(wall(ViewKind::Mlo), [Some(0.0), Some(0.0), None]);
    assert_eq!(wall(ViewKind::Cc), [Some(0.0), Some(0.0), None]);
}

#[test]
fn self_consistent_cc_ml_localises_within_half_a_voxel() {
    let views = solve_views(&ModelSpec::default(), &[ViewKind::Cc, ViewKind::Ml]).unwrap();
    let pair = Pair::new(&views, &views, PipelineOptions::default()).unwrap();
    let tumour = Tumour {
        centre: Vector3::new(0.012, 0.060, 0.025),
        radius: 2.5e-3,
    };
    let r = pair.localise(&tumour).unwrap();
    println!(
        "self-consistent: error {:.3} mm, volume {:.1} mm^3, extents {:.1?} mm, box norm {:.2}, baseline error {:.2} mm",
        r.error * 1e3,
        r.volume * 1e9,
        r.region.extent.map(|e| e * 1e3),
        r.truth_position.box_norm,
        r.baseline_error * 1e3
    );
    // the same model images and inverts: only sampling remains (voxels of 0.5 mm)
    assert!(r.error < 0.25e-3, "{}", r.error);
    assert!(r.truth_inside && r.truth_position.box_norm < 1.0);
    // two views bound a 5 mm sphere by its silhouettes: more than the sphere, less than its box
    let sphere = 4.0 / 3.0 * std::f64::consts::PI * 2.5e-3f64.powi(3);
    assert!(
        r.volume > sphere && r.volume < 5e-3f64.powi(3),
        "{}",
        r.volume
    );
    assert!(r.baseline_error.is_finite());
}

#[test]
fn c1_does_not_change_a_displacement_driven_homogeneous_solution() {
    let base = ModelSpec::default();
    let a = base.solve(ViewKind::Cc).unwrap();
    let b = ModelSpec {
        c1: 1.3 * base.c1,
        ..base
    }
    .solve(ViewKind::Cc)
    .unwrap();
    // the equilibrium equations of an incompressible neo-Hookean body scale with c1 (pressure
    // with it): with only displacements prescribed, the same displacement solves both
    let d =
        a.x.iter()
            .zip(&b.x)
            .map(|(p, q)| (p - q).norm())
            .fold(0.0, f64::max);
    println!("c1 x 1.3: max geometry difference {d:.2e} m");
    assert!(d < 1e-8, "{d}");
}

/// Reference volume of the stiff tumour region of the phantom `part` at order 8 \[m^3\].
fn tumour_volume(site: [f64; 3], part: PhantomPart) -> Result<f64, StudyError> {
    let spec = ModelSpec {
        part,
        solver: mamma_mechanics::SolverSettings {
            quadrature: Some(STIFF_TUMOUR_QUADRATURE),
            ..Default::default()
        },
        stiff_tumours: vec![StiffTumour {
            centre: site,
            ..Mismatch::stiff_tumour()
        }],
        ..ModelSpec::default()
    };
    let problem = spec.problem(ViewKind::Cc)?;
    Ok(problem.tissues().expect("a region").reference_volumes()[1])
}

#[test]
fn stiff_tumour_is_mirrored_into_the_quarter_and_resolved_at_order_8() {
    let r = Mismatch::stiff_tumour().radius;
    let sphere = 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    // a site in the mirrored quadrant x < 0: its image (|x|, y, |z|) lies in the quarter (not
    // mirrored, the sphere would select no Gauss point)
    let v = tumour_volume([-0.015, 0.070, 0.020], PhantomPart::Quarter).unwrap();
    // on both symmetry planes the quarter holds a quarter of what the full model holds
    let site = [0.0, 0.100, 0.0];
    let q = tumour_volume(site, PhantomPart::Quarter).unwrap();
    let full = tumour_volume(site, PhantomPart::Full).unwrap();
    println!(
        "tumour volume by quadrature: {:.1} mm^3 (sphere {:.1}); on the planes {:.2} in the quarter, {:.2} / 4 in the full model (quarter sphere {:.1})",
        v * 1e9,
        sphere * 1e9,
        q * 1e9,
        full * 1e9,
        sphere / 4.0 * 1e9
    );
    // Gauss points resolve the 5 mm sphere at the first site to within a factor 1.5 (65.5
    // against 65.4 mm^3 measured at level 1); at the planes' site (0, 100, 0) mm the shell's
    // 30 mm radial elements hold one layer of order-8 points in the sphere (3.8 against 16.4
    // mm^3, docs/mesh.md "The default element counts"), so only the mirroring is pinned there
    assert!((v / sphere - 1.0).abs() < 0.5, "{v}");
    assert!(
        (4.0 * q / full - 1.0).abs() < 1e-3,
        "quarter {q}, full {full}"
    );
}

#[test]
fn stiff_tumour_compresses_less_than_the_homogeneous_tissue_at_the_same_points() {
    let site = mamma_study::study::SITES[0];
    let homogeneous = ModelSpec {
        solver: mamma_mechanics::SolverSettings {
            quadrature: Some(STIFF_TUMOUR_QUADRATURE),
            ..Default::default()
        },
        ..ModelSpec::default()
    };
    let stiff = Mismatch::new("stiff", &homogeneous, |_| {})
        .with_tumour_at_site(Mismatch::stiff_tumour())
        .truth_at(&Vector3::from(site));
    let a = homogeneous.solve(ViewKind::Cc).unwrap();
    let b = stiff.solve(ViewKind::Cc).unwrap();
    // the tumour's Gauss points of the stiff model; mean F_zz there in both solutions
    let points = b.problem.tissues().unwrap().point_tissues();
    let q = b.problem.quadrature();
    let mut fzz = [0.0; 2];
    let mut n = 0;
    for e in 0..b.problem.mesh.n_elements() {
        for (g, xi) in q.points.iter().enumerate() {
            if points.at(e, g) != 1 {
                continue;
            }
            for (k, v) in [&a, &b].into_iter().enumerate() {
                fzz[k] += v.state.evaluate(&v.problem, e, *xi).unwrap().f[(2, 2)];
            }
            n += 1;
        }
    }
    let [soft, hard] = fzz.map(|f| f / n as f64);
    println!("tumour points {n}: mean F_zz homogeneous {soft:.4}, stiff {hard:.4}");
    assert!(n > 0);
    // compressed along z: F_zz < 1; the 5x stiffer sphere deforms less
    assert!(soft < 1.0 && hard > soft, "{soft} {hard}");
}
