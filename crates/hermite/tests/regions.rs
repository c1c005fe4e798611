//! Tissue regions: selectors, precedence, the skin layer's distance, label volumes and their
//! NIfTI files, and every error.

use mamma_hermite::region::Shape;
use mamma_hermite::{
    BoxSpec, ElementKind, LabelVolume, Mesh, MeshError, PhantomPart, PhantomSpec, RegionError,
    RegionRule, Regions, Rule, RuleExtent, Selector, SkinLayer, VolumeQuadrature,
};
use nalgebra::{Matrix3, Vector3};
use std::collections::{BTreeMap, BTreeSet};
use std::sync::Arc;

fn block(n: [usize; 3]) -> Mesh {
    BoxSpec::seed_block(n).build(ElementKind::Hermite).unwrap()
}

fn select(name: &str, selector: Selector, tissue: usize) -> RegionRule {
    RegionRule {
        name: name.into(),
        rule: Rule::Select { selector, tissue },
    }
}

fn labels(name: &str, volume: LabelVolume, map: &[(i64, usize)], background: &[i64]) -> RegionRule {
    RegionRule {
        name: name.into(),
        rule: Rule::Labels {
            volume: Arc::new(volume),
            tissues: map.iter().copied().collect::<BTreeMap<_, _>>(),
            background: background.iter().copied().collect::<BTreeSet<_>>(),
        },
    }
}

#[test]
fn shapes_contain_their_points_and_reject_bad_parameters() {
    let s = Shape::Sphere {
        centre: [0.0, 0.0, 0.0],
        radius: 1.0,
    };
    assert!(s.contains(&Vector3::new(0.0, 0.0, 1.0)));
    assert!(!s.contains(&Vector3::new(0.0, 0.71, 0.71)));
    let e = Shape::Ellipsoid {
        centre: [1.0, 0.0, 0.0],
        semi_axes: [2.0, 1.0, 0.5],
    };
    assert!(e.contains(&Vector3::new(2.9, 0.0, 0.0)));
    assert!(!e.contains(&Vector3::new(1.0, 0.0, 0.51)));
    let b = Shape::Box {
        min: [0.0; 3],
        max: [1.0, 2.0, 3.0],
    };
    assert!(b.contains(&Vector3::new(1.0, 2.0, 3.0)));
    assert!(!b.contains(&Vector3::new(1.0, 2.0, 3.0 + 1e-12)));
    let h = Shape::HalfSpace {
        point: [0.0, 1.0, 0.0],
        normal: [0.0, -2.0, 0.0],
    };
    assert!(h.contains(&Vector3::new(5.0, 0.5, -3.0)));
    assert!(!h.contains(&Vector3::new(5.0, 1.5, -3.0)));
    assert!((e.volume() - 4.0 / 3.0 * std::f64::consts::PI).abs() < 1e-15);
    for bad in [
        Shape::Sphere {
            centre: [0.0; 3],
            radius: 0.0,
        },
        Shape::Ellipsoid {
            centre: [f64::NAN, 0.0, 0.0],
            semi_axes: [1.0; 3],
        },
        Shape::Box {
            min: [1.0, 0.0, 0.0],
            max: [0.0, 1.0, 1.0],
        },
        Shape::HalfSpace {
            point: [0.0; 3],
            normal: [0.0; 3],
        },
    ] {
        assert!(bad.validate().is_err(), "{bad:?}");
    }
}

/// On the block the faces are planes: the distance to `x_min` is the x coordinate, exactly up to
/// the projection's round-off, wherever the point projects inside the face.
#[test]
fn skin_layer_distance_to_planar_faces_is_the_coordinate() {
    let mesh = block([2, 2, 2]);
    let layer = SkinLayer::new(&mesh, &["x_min".into()], 0.01).unwrap();
    for (x, y, z) in [
        (0.001, 0.03, 0.05),
        (0.0099, 0.11, 0.15),
        (0.004, 0.06, 0.08),
    ] {
        let d = layer.distance(&mesh, &Vector3::new(x, y, z));
        assert!((d - x).abs() < 1e-12, "{d} vs {x}");
    }
    // beyond the padded boxes of x_min's elements (x = 0.04 + depth): nothing within reach
    assert!(
        layer
            .distance(&mesh, &Vector3::new(0.06, 0.06, 0.08))
            .is_infinite()
    );
    assert!(layer.contains(&mesh, &Vector3::new(0.01, 0.06, 0.08)));
    assert!(!layer.contains(&mesh, &Vector3::new(0.0101, 0.06, 0.08)));
    // several face sets: the nearest counts
    let two = SkinLayer::new(&mesh, &["x_min".into(), "y_max".into()], 0.01).unwrap();
    let d = two.distance(&mesh, &Vector3::new(0.008, 0.117, 0.05));
    assert!((d - 0.003).abs() < 1e-12, "{d}");
}

/// On the phantom the skin is curved: a point pushed `delta` inwards along the skin's normal
/// from a skin point is at distance `delta` (the projection goes back along the normal).
#[test]
fn skin_layer_distance_on_the_curved_phantom_skin() {
    let mesh = PhantomSpec::level(PhantomPart::Quarter, 1)
        .build(ElementKind::Hermite)
        .unwrap();
    let layer = SkinLayer::new(&mesh, &["skin".into()], 0.004).unwrap();
    let faces = mesh.face_set("skin").unwrap();
    let mut worst: f64 = 0.0;
    for (k, f) in faces.iter().enumerate() {
        let st = [
            0.2 + 0.6 * ((k * 7) % 5) as f64 / 4.0,
            0.3 + 0.1 * (k % 4) as f64,
        ];
        let (n, _) = mesh.face_normal(mesh.geometry(), f.element, f.face, st);
        let p = mesh.point(f.element, f.face.xi(st));
        for delta in [0.0, 0.0005, 0.0015, 0.003] {
            let d = layer.distance(&mesh, &(p - n * delta));
            worst = worst.max((d - delta).abs());
        }
    }
    assert!(worst < 1e-9, "largest error {worst:e} m");
}

#[test]
fn later_rules_override_earlier_ones_and_volumes_add_up() {
    let mesh = block([2, 2, 2]);
    let q = VolumeQuadrature::gauss(4).unwrap();
    let rules = vec![
        select(
            "left half",
            Selector::Elements {
                elements: vec![0, 2, 4, 6],
            },
            1,
        ),
        select(
            "top",
            Selector::Within(Shape::HalfSpace {
                point: [0.0, 0.0, 0.12],
                normal: [0.0, 0.0, 1.0],
            }),
            2,
        ),
    ];
    let regions = Regions::new(&mesh, rules).unwrap();
    assert_eq!(regions.n_tissues(), 3);
    let t = regions.classify_gauss_points(&mesh, &q).unwrap();
    // Gauss points never lie on z = 0.12 (mid-height of the upper elements), so the half-space
    // holds the half of the upper elements' points with xi_z > 1/2: a quarter of the volume
    let v = 0.08 * 0.12 * 0.16;
    let expect_top = v / 4.0;
    assert!((t.volumes[2] - expect_top).abs() < 1e-15, "{:?}", t.volumes);
    assert!((t.volumes[1] - (v / 2.0 - expect_top / 2.0)).abs() < 1e-15);
    assert!((t.volumes.iter().sum::<f64>() - v).abs() < 1e-15);
    assert_eq!(
        regions.classify(&mesh, 0, &Vector3::new(0.01, 0.01, 0.13)),
        2
    );
    assert_eq!(
        regions.classify(&mesh, 0, &Vector3::new(0.01, 0.01, 0.01)),
        1
    );
    assert_eq!(
        regions.classify(&mesh, 1, &Vector3::new(0.05, 0.01, 0.01)),
        0
    );
}

#[test]
fn selector_errors_are_typed() {
    let mesh = block([1, 1, 1]);
    let q = VolumeQuadrature::gauss(2).unwrap();
    let empty = Regions::new(
        &mesh,
        vec![select(
            "far sphere",
            Selector::Within(Shape::Sphere {
                centre: [1.0, 1.0, 1.0],
                radius: 0.01,
            }),
            1,
        )],
    )
    .unwrap();
    assert!(matches!(
        empty.classify_gauss_points(&mesh, &q),
        Err(RegionError::EmptyRegion { region }) if region == "far sphere"
    ));
    for (sel, tissue) in [
        (Selector::Elements { elements: vec![1] }, 1),
        (
            Selector::SkinLayer {
                faces: vec!["skin".into()],
                depth: 0.001,
            },
            1,
        ),
        (
            Selector::SkinLayer {
                faces: vec!["x_min".into()],
                depth: -1.0,
            },
            1,
        ),
        (Selector::Elements { elements: vec![0] }, 0),
    ] {
        let e = Regions::new(&mesh, vec![select("bad", sel.clone(), tissue)]).unwrap_err();
        match (&sel, &e) {
            // a skin layer's faces and depth are checked by the mesh layer, whose error it keeps
            (Selector::SkinLayer { depth, .. }, RegionError::Mesh { region, source }) => {
                assert_eq!(region, "bad");
                if *depth > 0.0 {
                    assert!(matches!(source, MeshError::UnknownFaceSet { .. }), "{e}");
                } else {
                    assert!(matches!(source, MeshError::InvalidParameter { .. }), "{e}");
                }
            }
            (_, RegionError::InvalidSelector { .. }) => {}
            _ => panic!("{sel:?}: unexpected {e:?}"),
        }
    }
}

fn ellipsoid_labels(spacing: f64) -> LabelVolume {
    let origin = Vector3::repeat(-0.5 * spacing);
    let n = [0.08, 0.12, 0.16].map(|l: f64| (l / spacing).ceil() as usize + 2);
    LabelVolume::from_fn(origin, [spacing; 3], n, |x| {
        let r = ((x.x - 0.04) / 0.02).powi(2)
            + ((x.y - 0.06) / 0.03).powi(2)
            + ((x.z - 0.08) / 0.04).powi(2);
        if r <= 1.0 { 2 } else { 1 }
    })
    .unwrap()
}

#[test]
fn label_volume_errors_are_typed() {
    let mesh = block([2, 2, 2]);
    let q = VolumeQuadrature::gauss(3).unwrap();
    let vol = ellipsoid_labels(0.004);
    let unknown = Regions::new(&mesh, vec![labels("seg", vol.clone(), &[(2, 1)], &[])]);
    assert!(matches!(
        unknown,
        Err(RegionError::UnknownLabel { label: 1, .. })
    ));
    let dup = Regions::new(&mesh, vec![labels("seg", vol.clone(), &[(2, 1)], &[2, 1])]);
    assert!(matches!(
        dup,
        Err(RegionError::DuplicateLabel { label: 2, .. })
    ));
    let small = LabelVolume::from_fn(Vector3::zeros(), [0.01; 3], [4, 4, 4], |_| 1).unwrap();
    let uncovered = Regions::new(&mesh, vec![labels("small", small, &[(1, 1)], &[])]);
    assert!(matches!(
        uncovered,
        Err(RegionError::NotCovered { ref region, .. }) if region == "small"
    ));
    let missing = Regions::new(
        &mesh,
        vec![labels("seg", vol.clone(), &[(2, 1), (7, 2)], &[1])],
    )
    .unwrap();
    assert!(matches!(
        missing.classify_gauss_points(&mesh, &q),
        Err(RegionError::EmptyRegion { region }) if region == "seg:7"
    ));
    let overlap = Regions::new(
        &mesh,
        vec![
            labels("gland", vol.clone(), &[(2, 1)], &[1]),
            labels("fat", vol, &[(1, 2), (2, 3)], &[]),
        ],
    )
    .unwrap();
    assert!(matches!(
        overlap.classify_gauss_points(&mesh, &q),
        Err(RegionError::OverlappingLabelMaps { first, second, .. }) if first == "gland" && second == "fat"
    ));
}

/// The label map assigns the gland ellipsoid: the volume of its Gauss points converges to the
/// analytic one as the points get denser (the boundary is non-conforming: the error is that of
/// sampling a discontinuous indicator, first order in the point spacing, plus half a voxel).
#[test]
fn label_volume_assigns_the_ellipsoid() {
    let exact = 4.0 / 3.0 * std::f64::consts::PI * 0.02 * 0.03 * 0.04;
    let vol = ellipsoid_labels(0.001);
    let mut errors = Vec::new();
    for (n, order) in [(2, 4), (2, 8), (4, 8), (4, 16)] {
        let mesh = block([n; 3]);
        let q = VolumeQuadrature::gauss(order).unwrap();
        let r = Regions::new(
            &mesh,
            vec![labels("seg", vol.clone(), &[(1, 1), (2, 2)], &[])],
        )
        .unwrap();
        let t = r.classify_gauss_points(&mesh, &q).unwrap();
        assert_eq!(t.volumes[0], 0.0);
        errors.push(((t.volumes[2] - exact) / exact).abs());
    }
    eprintln!("relative gland volume errors: {errors:?}");
    assert!(errors[3] < 0.01, "{errors:?}");
    assert!(errors[3] < errors[0] / 4.0, "{errors:?}");
}

#[test]
fn nifti_round_trip_keeps_labels_and_world_map() {
    let dir = std::env::temp_dir().join(format!("mamma-regions-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let a = Matrix3::new(0.0, -0.002, 0.0, 0.001, 0.0, 0.0, 0.0, 0.0, 0.003);
    let off = Vector3::new(0.01, -0.02, 0.005);
    let dims = [5, 4, 3];
    let labels: Vec<i64> = (0..60).map(|k| (k * 7 % 11) as i64 - 3).collect();
    let v = LabelVolume::new(dims, a, off, labels.clone()).unwrap();
    let path = dir.join("labels.nii");
    v.write_nifti(&path).unwrap();
    let r = LabelVolume::read_nifti(&path).unwrap();
    assert_eq!(r.dims(), dims);
    assert_eq!(r.labels(), &labels[..]);
    for ijk in [[0, 0, 0], [4, 3, 2], [2, 1, 1]] {
        let d = (r.voxel_centre(ijk) - v.voxel_centre(ijk)).norm();
        assert!(d < 1e-9, "{ijk:?}: {d}");
        let c = v.voxel_centre(ijk);
        assert_eq!(r.label_at(&c), v.label_at(&c));
    }
    // the qform instead of the sform: a rotation of 90 degrees about z (quaternion (c, 0, 0, s),
    // c = s = sqrt(1/2)), voxel sizes 1, 2, 3 mm, offset (10, 20, 30) mm
    let mut bytes = std::fs::read(&path).unwrap();
    let put_f32 =
        |b: &mut Vec<u8>, at: usize, v: f32| b[at..at + 4].copy_from_slice(&v.to_le_bytes());
    bytes[252..254].copy_from_slice(&1i16.to_le_bytes());
    bytes[254..256].copy_from_slice(&0i16.to_le_bytes());
    for (k, v) in [1.0f32, 2.0, 3.0].iter().enumerate() {
        put_f32(&mut bytes, 80 + 4 * k, *v);
    }
    let s = std::f32::consts::FRAC_1_SQRT_2;
    for (at, v) in [
        (256, 0.0),
        (260, 0.0),
        (264, s),
        (268, 10.0),
        (272, 20.0),
        (276, 30.0),
    ] {
        put_f32(&mut bytes, at, v);
    }
    let qpath = dir.join("qform.nii");
    std::fs::write(&qpath, &bytes).unwrap();
    let q = LabelVolume::read_nifti(&qpath).unwrap();
    // voxel (1, 1, 1): R (1, 2, 3) mm + offset, R = rotation by 90 degrees about z: (-2, 1, 3)
    let expect = Vector3::new(0.010 - 0.002, 0.020 + 0.001, 0.030 + 0.003);
    assert!((q.voxel_centre([1, 1, 1]) - expect).norm() < 1e-8);
    // not a file, not NIfTI
    assert!(matches!(
        LabelVolume::read_nifti(dir.join("missing.nii")),
        Err(RegionError::LabelFile { .. })
    ));
    std::fs::write(dir.join("junk.nii"), b"not a nifti file").unwrap();
    assert!(matches!(
        LabelVolume::read_nifti(dir.join("junk.nii")),
        Err(RegionError::LabelFile { .. })
    ));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn selectors_read_from_toml() {
    #[derive(serde::Deserialize)]
    struct Doc {
        regions: Vec<Selector>,
    }
    let doc: Doc = toml::from_str(
        r#"
        [[regions]]
        select = "within"
        shape = "sphere"
        centre = [0.012, 0.06, 0.025]
        radius = 0.0025

        [[regions]]
        select = "skin-layer"
        faces = ["skin"]
        depth = 0.0015

        [[regions]]
        select = "elements"
        elements = [0, 3]
        "#,
    )
    .unwrap();
    assert_eq!(doc.regions.len(), 3);
    assert!(
        matches!(doc.regions[0], Selector::Within(Shape::Sphere { radius, .. }) if radius == 0.0025)
    );
    let bad = toml::from_str::<Doc>(
        "[[regions]]\nselect = \"within\"\nshape = \"sphere\"\ncentre = [0, 0, 0]\nradius = 1\ncolour = 3\n",
    );
    assert!(bad.is_err());
}

/// `Regions::rule_bounds`: spheres, ellipsoids, boxes and labelled voxels away from the grid's
/// edge are boxed, element sets listed, half-spaces, skin layers and labels reaching the edge
/// unbounded; every Gauss point a bounded rule selects lies inside its extent.
#[test]
fn rule_bounds_hold_every_selected_point() {
    let mesh = block([2, 2, 2]);
    let q = VolumeQuadrature::gauss(4).unwrap();
    let centre = Vector3::new(0.04, 0.06, 0.08);
    let inner = LabelVolume::from_fn(Vector3::zeros(), [0.01; 3], [9, 13, 17], |x| {
        i64::from((x - centre).amax() < 0.025)
    })
    .unwrap();
    let edge = LabelVolume::from_fn(Vector3::zeros(), [0.01; 3], [9, 13, 17], |x| {
        i64::from(x.x < 0.025)
    })
    .unwrap();
    let cases: Vec<(RegionRule, Option<[f64; 6]>)> = vec![
        (
            select(
                "sphere",
                Selector::Within(Shape::Sphere {
                    centre: centre.into(),
                    radius: 0.03,
                }),
                1,
            ),
            Some([0.01, 0.03, 0.05, 0.07, 0.09, 0.11]),
        ),
        (
            select(
                "ellipsoid",
                Selector::Within(Shape::Ellipsoid {
                    centre: centre.into(),
                    semi_axes: [0.01, 0.02, 0.03],
                }),
                1,
            ),
            Some([0.03, 0.04, 0.05, 0.05, 0.08, 0.11]),
        ),
        (
            labels("inner", inner, &[(1, 1)], &[0]),
            Some([0.015, 0.035, 0.055, 0.065, 0.085, 0.105]),
        ),
        (labels("edge", edge, &[(1, 1)], &[0]), None),
        (
            select(
                "half",
                Selector::Within(Shape::HalfSpace {
                    point: centre.into(),
                    normal: [0.0, 0.0, 1.0],
                }),
                1,
            ),
            None,
        ),
        (
            select(
                "skin",
                Selector::SkinLayer {
                    faces: vec![mesh.face_sets().keys().next().unwrap().clone()],
                    depth: 0.01,
                },
                1,
            ),
            None,
        ),
    ];
    for (rule, expect) in cases {
        let name = rule.name.clone();
        let regions = Regions::new(&mesh, vec![rule]).unwrap();
        let bound = regions.rule_bounds().remove(0);
        assert_eq!(bound.tissues, vec![1], "{name}");
        let Some(e) = expect else {
            assert_eq!(bound.extent, RuleExtent::Unbounded, "{name}");
            continue;
        };
        let RuleExtent::Box { lo, hi } = bound.extent else {
            panic!("{name}: {:?}", bound.extent);
        };
        let want = (
            Vector3::new(e[0], e[1], e[2]),
            Vector3::new(e[3], e[4], e[5]),
        );
        assert!(
            (lo - want.0).amax() < 1e-12 && (hi - want.1).amax() < 1e-12,
            "{name}: {lo} {hi}"
        );
        let t = regions.classify_gauss_points(&mesh, &q).unwrap();
        for el in 0..mesh.n_elements() {
            for (g, xi) in q.points.iter().enumerate() {
                let x = mesh.point(el, *xi);
                if t.at(el, g) != 0 {
                    assert!(
                        (0..3).all(|a| lo[a] <= x[a] && x[a] <= hi[a]),
                        "{name}: {x}"
                    );
                }
            }
        }
    }
    let set = select(
        "set",
        Selector::Elements {
            elements: vec![5, 2],
        },
        3,
    );
    let regions = Regions::new(&mesh, vec![set]).unwrap();
    let b = regions.rule_bounds().remove(0);
    assert_eq!(b.extent, RuleExtent::Elements(vec![2, 5]));
    assert_eq!(b.tissues, vec![3]);
}
