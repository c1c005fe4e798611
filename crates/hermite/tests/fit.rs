//! The least-squares surface fit: exact recovery of a shape the template can represent, the
//! ellipsoid fit improving the generated phantom, planes kept, the interior following, and
//! invalid input as typed errors.
use mamma_hermite::{
    AnalyticSurface, ElementKind, Ellipsoid, FitError, FitSettings, Mesh, Outliers,
    PhantomGeometry, PhantomPart, PhantomSpec, PlaneConstraint, Planes, SampleSettings, Smoothing,
    SurfaceFit, VolumeQuadrature, sample_surface,
};
use nalgebra::{Matrix3, Vector3};

/// The generated (not fitted) quarter phantom: the template of the tests.
fn quarter(level: usize) -> Mesh {
    PhantomSpec {
        geometry: PhantomGeometry::Interpolated,
        ..PhantomSpec::level(PhantomPart::Quarter, level)
    }
    .build(ElementKind::Hermite)
    .unwrap()
}

/// Points on the skin of `mesh` in geometry `field`: `n x n` per face.
fn skin_points(mesh: &Mesh, field: &[Vector3<f64>], n: usize) -> Vec<Vector3<f64>> {
    let mut out = Vec::new();
    for bf in mesh.face_set("skin").unwrap() {
        for i in 0..n {
            for j in 0..n {
                let st = [(i as f64 + 0.5) / n as f64, (j as f64 + 0.5) / n as f64];
                out.push(mesh.eval(field, bf.element, bf.face.xi(st)));
            }
        }
    }
    out
}

fn no_smoothing() -> Smoothing {
    Smoothing::default().scaled(0.0)
}

/// An affine image of the template is representable exactly; the alternating fit approaches it
/// (the parametrisation the point-to-plane steps leave behind converges linearly, so not to
/// rounding: `fit.rs` has the unit test of the exact single solve), the planes are kept and the
/// interior follows.
#[test]
fn an_affine_image_of_the_template_is_approached_and_the_interior_follows() {
    let mesh = quarter(1);
    let a = Matrix3::new(1.06, 0.0, 0.0, 0.0, 0.93, 0.0, 0.0, 0.0, 1.04);
    let target = mesh.affine_image(&a, &Vector3::zeros());
    let points = skin_points(&mesh, &target, 8);
    let settings = FitSettings::default()
        .with_smoothing(no_smoothing())
        .with_outliers(Outliers::Keep)
        .with_max_iterations(30);
    let fit = SurfaceFit::new(&mesh, &["skin"])
        .settings(settings)
        .fit(&points)
        .unwrap();
    let r = &fit.report;
    let rms: Vec<String> = r
        .iterations
        .iter()
        .map(|i| format!("{:.1e}", i.rms))
        .collect();
    println!("RMS per iteration [m]: {}", rms.join(" "));
    let first = r.iterations[0];
    assert!(r.last().rms < 3e-3 * first.rms, "{:e}", r.last().rms);
    assert!(r.last().max < 2e-2 * first.max, "{:e}", r.last().max);
    // the interior follows: the volume is the affine image's (the fitted surface carries a
    // parametrisation of its own, so material points are not compared)
    let q = VolumeQuadrature::gauss(5).unwrap();
    let want = a.determinant() * mesh.volume(&q);
    let vol_err = (fit.mesh.volume(&q) - want).abs() / want;
    println!(
        "volume error {vol_err:e}, min det J {:e}",
        r.jacobian.min_det
    );
    assert!(vol_err < 1e-4 && r.jacobian.min_det > 0.0);
    let planes: Vec<&str> = r.planes.iter().map(|p| p.face_set.as_str()).collect();
    assert_eq!(planes, ["chest_wall", "symmetry_x", "symmetry_z"]);
}

#[test]
fn the_ellipsoid_fit_reduces_the_skin_error_and_keeps_the_planes() {
    let spec = PhantomSpec::level(PhantomPart::Quarter, 1);
    let mesh = quarter(1);
    let shape = Ellipsoid {
        semi_axes: spec.semi_axes,
    };
    let cloud = sample_surface(
        &shape,
        &SampleSettings {
            points: 6000,
            ..Default::default()
        },
    );
    let points: Vec<Vector3<f64>> = cloud
        .points
        .iter()
        .map(|p| Vector3::new(p.x.abs(), p.y, p.z.abs()))
        .collect();
    let fit = SurfaceFit::new(&mesh, &["skin"])
        .settings(FitSettings::default().with_outliers(Outliers::Keep))
        .fit(&points)
        .unwrap();
    let r = &fit.report;
    for it in &r.iterations {
        println!(
            "iteration {}: rms {:.3e} m, max {:.3e} m, used {}",
            it.iteration, it.rms, it.max, it.used
        );
    }
    let first = r.iterations[0];
    assert!(r.last().rms < 0.5 * first.rms);
    assert!(r.last().max < 0.6 * first.max);
    // planes: node values and in-plane derivatives keep their normal coordinate exactly
    for (set, axis) in [("symmetry_x", 0), ("symmetry_z", 2), ("chest_wall", 1)] {
        for g in fit.mesh.face_trace_dofs(set).unwrap() {
            assert_eq!(fit.mesh.geometry()[g][axis], 0.0, "{set} dof {g}");
        }
    }
    // the skin samples of the fitted mesh lie closer to the ellipsoid than the template's
    let dev = |m: &Mesh| {
        skin_points(m, m.geometry(), 7)
            .iter()
            .map(|p| shape.distance_estimate(p))
            .fold(0.0, f64::max)
    };
    println!(
        "skin max deviation: template {:.3e}, fit {:.3e}",
        dev(&mesh),
        dev(&fit.mesh)
    );
    assert!(dev(&fit.mesh) < 0.5 * dev(&mesh));
    assert!(r.jacobian.min_det > 0.0);
    let q = VolumeQuadrature::gauss(5).unwrap();
    let exact = spec.exact_volume();
    println!(
        "volume error: template {:.3e}, fit {:.3e}",
        (mesh.volume(&q) - exact) / exact,
        (fit.mesh.volume(&q) - exact) / exact
    );
}

#[test]
fn invalid_fit_input_is_a_typed_error() {
    let mesh = quarter(1);
    let fit = SurfaceFit::new(&mesh, &["skin"]);
    assert_eq!(fit.fit(&[]).unwrap_err(), FitError::NoPoints);
    let bad = [
        Vector3::new(0.0, 0.1, 0.0),
        Vector3::new(f64::NAN, 0.0, 0.0),
    ];
    assert_eq!(
        fit.fit(&bad).unwrap_err(),
        FitError::NonFinitePoint { index: 1 }
    );
    let p = [Vector3::new(0.01, 0.1, 0.01)];
    let unknown = SurfaceFit::new(&mesh, &["nope"]).fit(&p).unwrap_err();
    assert!(matches!(
        unknown,
        FitError::Mesh(mamma_hermite::MeshError::UnknownFaceSet { .. })
    ));
    let skew = FitSettings::default().with_planes(Planes::Given(vec![PlaneConstraint {
        face_set: "symmetry_x".into(),
        axis: 1,
    }]));
    let e = SurfaceFit::new(&mesh, &["skin"])
        .settings(skew)
        .fit(&p)
        .unwrap_err();
    assert!(matches!(e, FitError::NotPlanar { axis: 1, .. }), "{e:?}");
    // no smoothing and a single point: most dofs are undetermined
    let bare = FitSettings::default().with_smoothing(no_smoothing());
    let e = SurfaceFit::new(&mesh, &["skin"])
        .settings(bare)
        .fit(&p)
        .unwrap_err();
    assert!(
        matches!(e, FitError::Unsupported { system: "fit", .. }),
        "{e:?}"
    );
    let _ = shape_is_used();
}

fn shape_is_used() -> f64 {
    Ellipsoid {
        semi_axes: [1.0; 3],
    }
    .distance_estimate(&Vector3::new(2.0, 0.0, 0.0))
}
