//! The breast-like test shape (issue 13, "must show"): a ptotic breast sampled with 5000 points,
//! 0.5 mm Gaussian noise and 2 % outliers, fitted from the ellipsoid phantom template. The fit's
//! RMS distance to the noise-free surface must be below the noise, and the outliers must not
//! pull the surface (all rejected; the fit with them equals the fit without them).
use mamma_hermite::{
    AnalyticSurface, ElementKind, FaceProjector, FitSettings, FittedMesh, Mesh, PhantomPart,
    PhantomSpec, ProjectionSettings, PtoticBreast, SampleSettings, SurfaceFit, sample_surface,
};
use nalgebra::Vector3;

const NOISE: f64 = 0.5e-3;

fn template(level: usize) -> Mesh {
    PhantomSpec {
        semi_axes: PtoticBreast::default().semi_axes,
        ..PhantomSpec::level(PhantomPart::Full, level)
    }
    .build(ElementKind::Hermite)
    .unwrap()
}

/// RMS and max distance of the noise-free points from the fitted skin, and RMS of the fitted
/// skin's samples from the analytic surface \[m\].
fn distances(
    fit: &FittedMesh,
    clean: &[Vector3<f64>],
    shape: &dyn AnalyticSurface,
) -> (f64, f64, f64) {
    let m = &fit.mesh;
    let p = FaceProjector::new(
        m,
        m.geometry(),
        m.face_set("skin").unwrap(),
        ProjectionSettings::default(),
    )
    .unwrap();
    let d: Vec<f64> = clean.iter().map(|q| p.project(q).distance).collect();
    let rms = (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt();
    let max = d.iter().cloned().fold(0.0, f64::max);
    let mut s2 = Vec::new();
    for bf in m.face_set("skin").unwrap() {
        for i in 0..5 {
            for j in 0..5 {
                let x = m.point(
                    bf.element,
                    bf.face.xi([(i as f64 + 0.5) / 5.0, (j as f64 + 0.5) / 5.0]),
                );
                s2.push(shape.distance_estimate(&x).powi(2));
            }
        }
    }
    (rms, max, (s2.iter().sum::<f64>() / s2.len() as f64).sqrt())
}

fn report(name: &str, fit: &FittedMesh) {
    for it in &fit.report.iterations {
        println!(
            "{name} iteration {}: rms {:.3} mm, max {:.3} mm, used {}, rejected {}, cut {:.3} mm",
            it.iteration,
            it.rms * 1e3,
            it.max * 1e3,
            it.used,
            it.rejected,
            it.cut * 1e3
        );
    }
    println!(
        "{name}: stop {:?}, min det J {:.3e}, min scaled J {:.3}",
        fit.report.stop, fit.report.jacobian.min_det, fit.report.jacobian.min_scaled
    );
}

#[test]
fn a_noisy_ptotic_breast_with_outliers_is_fitted_below_the_noise() {
    let shape = PtoticBreast::default();
    let cloud = sample_surface(
        &shape,
        &SampleSettings {
            points: 5000,
            noise: NOISE,
            outlier_fraction: 0.02,
            seed: 13,
            ..Default::default()
        },
    );
    let mesh = template(1);
    let settings = FitSettings::default().with_max_iterations(20);
    let fit = SurfaceFit::new(&mesh, &["skin"])
        .settings(settings.clone())
        .fit(&cloud.points)
        .unwrap();
    report("with outliers", &fit);
    let clean: Vec<Vector3<f64>> = cloud
        .clean
        .iter()
        .zip(&cloud.outlier)
        .filter(|(_, o)| !**o)
        .map(|(p, _)| *p)
        .collect();
    let (rms, max, skin) = distances(&fit, &clean, &shape);
    println!(
        "noise-free surface: RMS {:.3} mm, max {:.3} mm (points to fit); fitted skin to the analytic surface RMS {:.3} mm; noise {:.3} mm",
        rms * 1e3,
        max * 1e3,
        skin * 1e3,
        NOISE * 1e3
    );
    let (t_rms, _, _) = distances(
        &FittedMesh {
            mesh: mesh.clone(),
            report: fit.report.clone(),
        },
        &clean,
        &shape,
    );
    println!("template: RMS {:.3} mm", t_rms * 1e3);
    assert!(
        rms < NOISE,
        "RMS {rms:e} to the noise-free surface is not below the noise"
    );
    // every outlier is out at the end
    let kept = cloud
        .outlier
        .iter()
        .zip(&fit.report.used)
        .filter(|(o, u)| **o && **u)
        .count();
    assert_eq!(kept, 0, "outliers in use at the last projection");
    // the outliers do not pull: the fit without them is the same surface to a fraction of the noise
    let inliers: Vec<Vector3<f64>> = cloud
        .points
        .iter()
        .zip(&cloud.outlier)
        .filter(|(_, o)| !**o)
        .map(|(p, _)| *p)
        .collect();
    let without = SurfaceFit::new(&mesh, &["skin"])
        .settings(settings)
        .fit(&inliers)
        .unwrap();
    report("without outliers", &without);
    let (rms0, _, _) = distances(&without, &clean, &shape);
    println!("without outliers: RMS {:.3} mm", rms0 * 1e3);
    assert!(
        (rms - rms0).abs() < 0.1 * NOISE,
        "outliers moved the fit: {rms:e} vs {rms0:e}"
    );
    assert!(fit.report.jacobian.min_det > 0.0);
}
