//! Bad input is a typed error, never a panic: field lengths, non-finite fields, mirrors,
//! detectors, ROIs, open boundaries, mismatched grids.

use crate::common::*;
use mamma_hermite::{BoxSpec, ElementKind, Mesh};
use mamma_tracking::{
    CandidateSet, Configuration, DetectorSpec, InverseMap, Mirror, OccupancyGrid, RenderOptions,
    Roi, TrackingError, View, localise,
};
use nalgebra::Vector3;

#[test]
fn configuration_errors() {
    let mesh = quarter(1);
    let short = vec![Vector3::zeros(); 3];
    assert!(matches!(
        Configuration::new(&mesh, &short),
        Err(TrackingError::FieldLength { found: 3, .. })
    ));
    let mut nan = mesh.geometry().to_vec();
    nan[7].y = f64::NAN;
    assert!(matches!(
        Configuration::new(&mesh, &nan),
        Err(TrackingError::NonFiniteField { dof: 7, .. })
    ));
    let skew = vec![
        Mirror::coordinate(0, 0.0).unwrap(),
        Mirror::new(Vector3::new(1.0, 1.0, 0.0), 0.0).unwrap(),
    ];
    assert!(matches!(
        Configuration::reference(&mesh).with_mirrors(skew),
        Err(TrackingError::Mirrors(_))
    ));
    assert!(Mirror::new(Vector3::zeros(), 0.0).is_err());
    assert!(Mirror::coordinate(3, 0.0).is_err());
    let e = format!("{}", Configuration::new(&mesh, &short).unwrap_err());
    println!("{e}");
}

#[test]
fn open_boundary_is_an_error() {
    let mesh = BoxSpec {
        size: [0.02, 0.02, 0.02],
        elements: [1, 1, 1],
        origin: [0.0; 3],
        grading: Default::default(),
    }
    .build(ElementKind::Lagrange)
    .unwrap();
    // drop one face set: the boundary triangulation is no longer closed
    let mut v = serde_json::to_value(&mesh).unwrap();
    v["face_sets"].as_object_mut().unwrap().remove("x_min");
    let open: Mesh = serde_json::from_value(v).unwrap();
    let err = View::new(Configuration::reference(&open), 2).err().unwrap();
    println!("{err}");
    assert!(matches!(err, TrackingError::OpenSurface { open_edges: 8 }));
}

#[test]
fn detector_roi_and_grid_errors() {
    let mesh = quarter(1);
    let conf = Configuration::reference(&mesh);
    let view = View::new(conf.clone(), 2).unwrap();
    let map = InverseMap::new(conf.clone()).unwrap();
    let det = view
        .fit_detector(Vector3::x(), Vector3::y(), 0.002, 0.0)
        .unwrap();
    let mut bad = det;
    bad.pixel_size = -1.0;
    assert!(
        view.render(&bad, &map, &[], &RenderOptions::default())
            .is_err()
    );
    bad = det;
    bad.extent = [0, 10];
    assert!(matches!(
        view.render(&bad, &map, &[], &RenderOptions::default()),
        Err(TrackingError::Detector(_))
    ));
    assert!(
        DetectorSpec::centred_on(Vector3::zeros(), Vector3::x(), Vector3::x(), 0.001, [3, 3])
            .is_err()
    );
    let too_big = Roi::PixelRect {
        min: [0, 0],
        max: [det.extent[0] + 1, 1],
    };
    assert!(matches!(too_big.pixels(&det), Err(TrackingError::Roi(_))));
    let empty = Roi::PixelRect {
        min: [2, 2],
        max: [2, 5],
    };
    assert!(CandidateSet::from_roi(&view, &conf, &det, &empty, 0.001).is_err());
    let mask = Roi::Mask {
        width: 2,
        height: 2,
        mask: vec![true; 4],
    };
    assert!(mask.pixels(&det).is_err());
    let a = OccupancyGrid::from_points(&[Vector3::zeros()], 0.001).unwrap();
    let b = OccupancyGrid::from_points(&[Vector3::zeros()], 0.002).unwrap();
    assert!(matches!(
        a.intersect(&b),
        Err(TrackingError::VoxelMismatch { .. })
    ));
    assert!(localise(&[], None).is_err());
    assert!(OccupancyGrid::from_points(&[], 0.0).is_err());
    // a ROI in detector coordinates selects the pixels whose centre lies inside
    let r = Roi::DetectorRect {
        min: [0.0, 0.0],
        max: [0.004, 0.002],
    };
    assert_eq!(r.pixels(&det).unwrap(), vec![[0, 0], [1, 0]]);
}
