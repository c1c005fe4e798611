//! Cost of the tracking layer on the ML-compressed quarter phantom (the converged state of the
//! demo's `phantom-ml` scene, solved once and cached, see `mamma_benches::solved_state`), with
//! the two mirror planes (the whole breast), as the demo uses it.
//!
//! * `inverse/build/L2`: `InverseMap::new` of the deformed level-2 configuration (element boxes,
//!   27 samples per element, BVH, element polynomials).
//! * `inverse/locate_many-<n>t/L2`: `InverseMap::locate_many` of 4096 random interior points of
//!   the deformed body (uniform random element and `xi` in `(0, 1)^3`, mapped to the deformed
//!   configuration and reflected into a random mirror copy) inside a pool of `n` = 1 or 2
//!   threads; criterion reports points per second.
//! * `view/build/L<level>`: `View::new(config, 8)` (boundary triangulation with 8 x 8 quads per
//!   skin face, its BVH, and the inverse map).
//! * `mammogram/ml/L<level>`: `View::render` of a 0.5 mm-pixel parallel-beam mammogram along `x`
//!   (the demo's detector: `fit_detector(x, y, 0.5 mm, 5 mm margin)`) with the demo's 5 mm
//!   spherical tumour; criterion reports pixels per second.
//! * `candidates/ml/L<level>`: `CandidateSet::from_roi` of the tumour's ROI in that mammogram
//!   (the demo's threshold, 0.5 mm sampling), back-projected to the reference configuration.
//!
//! Rendering and back-projection run on the ambient rayon pool (2 threads here).

use criterion::{Criterion, SamplingMode, Throughput, criterion_group, criterion_main};
use mamma_benches::{
    MEASUREMENT_TIME, SAMPLE_SIZE, SLOW_SAMPLE_SIZE, WARM_UP_TIME, demo_prepared, pool,
    solved_state,
};
use mamma_tracking::{
    CandidateSet, Configuration, Inclusion, InverseMap, RenderOptions, Shape, View, detect_roi,
};
use mamma_workflow::track::mirrors_of;
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

/// The demo's tumour: a 5 mm sphere at a material point, attenuation 85 /m.
fn tumour() -> Inclusion {
    Inclusion {
        shape: Shape::Sphere {
            centre: Vector3::new(0.012, 0.060, 0.025),
            radius: 0.0025,
        },
        mu: 85.0,
    }
}

fn inverse(c: &mut Criterion) {
    let mut g = c.benchmark_group("inverse");
    let level = 2;
    let state = solved_state("ml", level);
    let (prepared, _, _) = demo_prepared("ml", level);
    let mesh = &prepared.problem.mesh;
    let x = state.geometry(&prepared.problem);
    let deformed = Configuration::new(mesh, &x)
        .and_then(|c| c.with_mirrors(mirrors_of(mesh)))
        .expect("deformed configuration");
    g.bench_function(format!("build/L{level}"), |b| {
        b.iter(|| InverseMap::new(black_box(deformed.clone())).expect("inverse map"))
    });
    let map = InverseMap::new(deformed.clone()).expect("inverse map");
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    let n = 4096;
    let points: Vec<Vector3<f64>> = (0..n)
        .map(|_| {
            let e = rng.random_range(0..mesh.n_elements());
            let xi: [f64; 3] = std::array::from_fn(|_| rng.random_range(0.001..0.999));
            let mut p = mesh.eval(&x, e, xi);
            if rng.random::<bool>() {
                p.x = -p.x;
            }
            if rng.random::<bool>() {
                p.z = -p.z;
            }
            p
        })
        .collect();
    let found = map.locate_many(&points);
    assert!(
        found.iter().all(|l| l.is_some()),
        "an interior point was not located"
    );
    g.throughput(Throughput::Elements(n as u64));
    for threads in [1, 2] {
        let pool = pool(threads);
        g.bench_function(format!("locate_many-{threads}t/L{level}"), |b| {
            pool.install(|| b.iter(|| map.locate_many(black_box(&points))))
        });
    }
    g.finish();
}

fn mammograms(c: &mut Criterion) {
    for level in [1, 2] {
        let state = solved_state("ml", level);
        let (prepared, _, _) = demo_prepared("ml", level);
        let mesh = &prepared.problem.mesh;
        let x = state.geometry(&prepared.problem);
        let mirrors = mirrors_of(mesh);
        let reference = Configuration::reference(mesh)
            .with_mirrors(mirrors.clone())
            .expect("reference configuration");
        let deformed = Configuration::new(mesh, &x)
            .and_then(|c| c.with_mirrors(mirrors))
            .expect("deformed configuration");
        let mut g = c.benchmark_group("view");
        g.sampling_mode(SamplingMode::Flat)
            .sample_size(SLOW_SAMPLE_SIZE);
        g.bench_function(format!("build/L{level}"), |b| {
            b.iter(|| View::new(black_box(deformed.clone()), 8).expect("view"))
        });
        g.finish();

        let view = View::new(deformed.clone(), 8).expect("view");
        let ref_map = InverseMap::new(reference.clone()).expect("reference map");
        let det = view
            .fit_detector(Vector3::x(), Vector3::y(), 0.5e-3, 0.005)
            .expect("detector");
        let inclusions = [tumour()];
        let options = RenderOptions::default();
        let img = view
            .render(&det, &ref_map, &inclusions, &options)
            .expect("mammogram");
        let roi = detect_roi(&img, 0.25 * 0.002f64.min(0.005)).expect("tumour ROI");
        let npix = roi.pixels(&det).expect("ROI pixels").len();
        eprintln!(
            "mammogram/ml/L{level}: {} x {} pixels, {} triangles, ROI {npix} pixels",
            det.extent[0],
            det.extent[1],
            view.surface().triangulation().triangles.len()
        );
        let mut g = c.benchmark_group("mammogram");
        g.sampling_mode(SamplingMode::Flat)
            .sample_size(SLOW_SAMPLE_SIZE)
            .throughput(Throughput::Elements(det.n_pixels() as u64));
        g.bench_function(format!("ml/L{level}"), |b| {
            b.iter(|| {
                view.render(&det, &ref_map, black_box(&inclusions), &options)
                    .expect("mammogram")
            })
        });
        g.finish();

        let set = CandidateSet::from_roi(&view, &reference, &det, &roi, 0.5e-3).expect("set");
        eprintln!(
            "candidates/ml/L{level}: {} rays, {} samples, {} voxels",
            set.rays,
            set.points.len(),
            set.grid.len()
        );
        let mut g = c.benchmark_group("candidates");
        g.sampling_mode(SamplingMode::Flat)
            .sample_size(SLOW_SAMPLE_SIZE);
        g.bench_function(format!("ml/L{level}"), |b| {
            b.iter(|| {
                CandidateSet::from_roi(&view, &reference, &det, black_box(&roi), 0.5e-3)
                    .expect("candidate set")
            })
        });
        g.finish();
    }
}

fn config() -> Criterion {
    Criterion::default()
        .measurement_time(MEASUREMENT_TIME)
        .warm_up_time(WARM_UP_TIME)
        .sample_size(SAMPLE_SIZE)
}

criterion_group! {
    name = benches;
    config = config();
    targets = inverse, mammograms
}
criterion_main!(benches);
