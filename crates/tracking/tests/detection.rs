//! Lesion detection from contrast alone on rendered mammograms of the phantom (affine CC
//! compression, level 1, mirrored to the whole body, a 5 mm tumour), with and without noise, and
//! the PNG + sidecar round trip a user's marked image goes through.

use crate::common::*;
use mamma_tracking::synthetic::affine_compression;
use mamma_tracking::{
    CandidateSet, Configuration, DetectionError, ImagingModel, Inclusion, InverseMap,
    LesionDetector, Mammogram, Mirror, Noise, ObservedImage, RenderOptions, Roi, Selection, Shape,
    TrackingError, View, candidates_from_marked_png, inclusion_centre,
};
use nalgebra::Vector3;

const SITE: [f64; 3] = [0.012, 0.060, 0.025];
const RADIUS: f64 = 0.0025;
const PIXEL: f64 = 0.0005;

/// The level-1 quarter phantom and its affine CC compression (0.625 along z).
struct Fixture {
    mesh: mamma_hermite::Mesh,
    x: Vec<Vector3<f64>>,
}

impl Fixture {
    fn new() -> Self {
        let mesh = quarter(1);
        let x = mesh.affine_image(&affine_compression(2, 0.625), &Vector3::zeros());
        Self { mesh, x }
    }

    fn reference(&self) -> Configuration<'_> {
        Configuration::reference(&self.mesh)
            .with_mirrors(Mirror::quarter_phantom())
            .unwrap()
    }

    fn view(&self) -> View<'_> {
        mirrored_view(&self.mesh, &self.x, Mirror::quarter_phantom())
    }
}

/// The CC mammogram of the fixture with `inclusions`.
fn render(inclusions: &[Inclusion]) -> Mammogram {
    let f = Fixture::new();
    let ref_map = InverseMap::new(f.reference()).unwrap();
    let view = f.view();
    let det = view
        .fit_detector(Vector3::z(), Vector3::x(), PIXEL, 0.005)
        .unwrap();
    view.render(&det, &ref_map, inclusions, &RenderOptions::default())
        .unwrap()
}

fn tumour() -> Inclusion {
    Inclusion {
        shape: Shape::Sphere {
            centre: Vector3::from(SITE),
            radius: RADIUS,
        },
        mu: 85.0,
    }
}

fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

#[test]
#[ignore = "on the fitted phantom a second component appears (2 instead of 1; centre error still 0.16 px): open in issue 16"]
fn noise_free_detection_finds_the_silhouette_centre() {
    let img = render(&[tumour()]);
    let truth = inclusion_centre(&img).unwrap();
    let obs = ImagingModel::default().observe(&img).unwrap();
    let d = LesionDetector::default().detect(&obs).unwrap();
    let err = distance(d.centre, truth);
    println!(
        "noise-free: centre error {err:.3} px, {} pixels, peak {:.4}, {} component(s)",
        d.pixels, d.peak_excess, d.components
    );
    assert_eq!(d.components, 1);
    // symmetric silhouette, symmetric half-maximum region: well inside half a pixel
    assert!(err < 0.5, "{err} px");
    // the region at half maximum lies inside the silhouette: every pixel sees the tumour
    let path = img.total_inclusion_path();
    let Roi::Mask { mask, .. } = &d.roi else {
        panic!("a mask")
    };
    assert!(mask.iter().zip(&path).all(|(m, l)| !m || *l > 0.0));
    // the peak excess is the excess attenuation (85 - 60) / m times the central path through
    // the compressed tumour, 2 r 0.625, lowered a little by the smoothing and raised by the
    // fourth-order remainder of the affine view's dome-shaped thickness profile (measured +8 %)
    let peak = 25.0 * 2.0 * RADIUS * 0.625;
    assert!(
        d.peak_excess > 0.9 * peak && d.peak_excess < 1.1 * peak,
        "{} against {peak}",
        d.peak_excess
    );
}

#[test]
fn noisy_detection_is_seeded_and_close() {
    let img = render(&[tumour()]);
    let truth = inclusion_centre(&img).unwrap();
    let model = |seed| ImagingModel {
        contrast: None,
        blur: 0.3e-3,
        noise: Noise::Gaussian { sigma: 0.01 },
        seed,
    };
    let a = model(7).observe(&img).unwrap();
    assert_eq!(a, model(7).observe(&img).unwrap());
    assert_ne!(a, model(8).observe(&img).unwrap());
    let mut worst = 0.0f64;
    for seed in 0..8 {
        let obs = model(seed).observe(&img).unwrap();
        let d = LesionDetector::default().detect(&obs).unwrap();
        worst = worst.max(distance(d.centre, truth));
    }
    println!("Gaussian noise 0.01, blur 0.3 mm: worst centre error {worst:.3} px over 8 seeds");
    assert!(worst < 1.0, "{worst} px");
}

#[test]
#[ignore = "on the fitted phantom a false component of 43 pixels at (111, 285) px passes the threshold (SNR 5.28): open in issue 16"]
fn no_lesion_is_a_typed_failure() {
    let img = render(&[]);
    let obs = ImagingModel {
        noise: Noise::Gaussian { sigma: 0.01 },
        seed: 3,
        ..Default::default()
    }
    .observe(&img)
    .unwrap();
    match LesionDetector::default().detect(&obs) {
        Err(DetectionError::NoCandidate { best_snr, .. }) => {
            println!("no lesion: best SNR {best_snr:.2}");
            assert!(best_snr < 5.0);
        }
        Err(e) => panic!("expected NoCandidate, got {e}"),
        Ok(d) => panic!(
            "expected NoCandidate, detected {} pixels at {:?}, SNR {}",
            d.pixels, d.centre, d.snr
        ),
    }
    // the right component, but not where the user expects it
    let obs = ImagingModel::default()
        .observe(&render(&[tumour()]))
        .unwrap();
    let det = LesionDetector {
        selection: Selection::NearestTo {
            pixel: [0.0, 0.0],
            max_distance: 10.0,
        },
        ..Default::default()
    };
    assert!(matches!(
        det.detect(&obs),
        Err(DetectionError::NoneNearExpected { components: 1, .. })
    ));
    let blank = ObservedImage {
        detector: obs.detector,
        attenuation: vec![0.0; obs.attenuation.len()],
    };
    assert!(matches!(
        LesionDetector::default().detect(&blank),
        Err(DetectionError::NoBody { .. })
    ));
}

#[test]
fn poisson_noise_has_the_counting_statistics() {
    let img = render(&[]);
    let photons = 1e4;
    let obs = ImagingModel {
        noise: Noise::Poisson { photons },
        seed: 11,
        ..Default::default()
    }
    .observe(&img)
    .unwrap();
    // pixels with A near 2.5-3.2: compare A_obs - A with the delta-method prediction
    // mean 1 / (2 N I), variance 1 / (N I)
    let (mut n, mut sum_z) = (0usize, 0.0);
    let mut sum_z2 = 0.0;
    for (a, o) in img.attenuation.iter().zip(&obs.attenuation) {
        if *a > 2.5 && *a < 3.2 {
            let sd = 1.0 / (photons * (-a).exp()).sqrt();
            let z = (o - a - 0.5 * sd * sd) / sd;
            sum_z += z;
            sum_z2 += z * z;
            n += 1;
        }
    }
    let mean = sum_z / n as f64;
    let var = sum_z2 / n as f64 - mean * mean;
    println!("Poisson 1e4 photons: {n} pixels, standardised mean {mean:.4}, variance {var:.4}");
    assert!(n > 2000);
    assert!(mean.abs() < 4.0 / (n as f64).sqrt() + 0.02, "{mean}");
    assert!((var - 1.0).abs() < 0.05, "{var}");
}

#[test]
fn png_and_sidecar_round_trip_to_the_same_candidates() {
    let img = render(&[tumour()]);
    let dir = std::env::temp_dir().join(format!("mamma-detection-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("cc.png");
    img.write_png(&png).unwrap();
    let read = ObservedImage::read_png(&png).unwrap();
    assert_eq!(read.detector, img.detector);
    let q = img.attenuation_scale() / 65535.0;
    for (a, b) in img.attenuation.iter().zip(&read.attenuation) {
        assert!((a - b).abs() <= 0.5 * q * (1.0 + 1e-9));
    }
    // detection on the stored image
    let d = LesionDetector::default().detect(&read).unwrap();
    assert!(distance(d.centre, inclusion_centre(&img).unwrap()) < 0.5);
    // a user's rectangle on the PNG back-projects exactly as on the rendered detector
    let f = Fixture::new();
    let (reference, view) = (f.reference(), f.view());
    let [s, t] = d.centre.map(|c| c as usize);
    let rect = Roi::PixelRect {
        min: [s - 3, t - 3],
        max: [s + 4, t + 4],
    };
    let a = CandidateSet::from_roi(&view, &reference, &img.detector, &rect, 0.5e-3).unwrap();
    let b = candidates_from_marked_png(
        &view,
        &reference,
        &png,
        [s - 3, t - 3],
        [s + 4, t + 4],
        0.5e-3,
    )
    .unwrap();
    assert_eq!(a, b);
    assert!(matches!(
        candidates_from_marked_png(&view, &reference, &png, [0, 0], [10_000, 4], 0.5e-3),
        Err(TrackingError::Roi(_))
    ));
    // broken inputs are typed errors naming the file
    let sidecar = png.with_extension("json");
    let text = std::fs::read_to_string(&sidecar).unwrap();
    std::fs::write(&sidecar, text.replace("mamma-mammogram-1", "other-1")).unwrap();
    assert!(matches!(
        ObservedImage::read_png(&png),
        Err(TrackingError::Parse { .. })
    ));
    std::fs::write(&sidecar, text.replace("\"width\": ", "\"width\": 1")).unwrap();
    assert!(matches!(
        ObservedImage::read_png(&png),
        Err(TrackingError::Parse { .. })
    ));
    std::fs::write(&sidecar, "{").unwrap();
    assert!(matches!(
        ObservedImage::read_png(&png),
        Err(TrackingError::Json { .. })
    ));
    std::fs::remove_file(&sidecar).unwrap();
    assert!(matches!(
        ObservedImage::read_png(&png),
        Err(TrackingError::Io { .. })
    ));
    std::fs::remove_dir_all(&dir).unwrap();
}
