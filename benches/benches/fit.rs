//! Cost of fitting (mamma-hermite's `project` and `fit`) on the quarter phantom.
//!
//! * `fit/project/L<level>`: `FaceProjector::project` of 4096 points within 5 mm of the skin of
//!   the level-`level` quarter phantom (exact ellipsoid points moved along the normal by a
//!   seeded uniform offset), sequential; criterion reports points per second.
//! * `fit/iteration/L<level>`: a fit of the generated (interpolated) phantom to 4096 exact
//!   ellipsoid points with one iteration: the template projection, one solve of the normal
//!   equations, the re-projection, the Laplace interior, the rescaling and the Jacobian check.

use criterion::{Criterion, SamplingMode, Throughput, criterion_group, criterion_main};
use mamma_benches::{MEASUREMENT_TIME, SLOW_SAMPLE_SIZE, WARM_UP_TIME};
use mamma_hermite::{
    AnalyticSurface, ElementKind, Ellipsoid, FaceProjector, FitSettings, Mesh, Outliers,
    PhantomGeometry, PhantomPart, PhantomSpec, ProjectionSettings, SampleSettings, SurfaceFit,
    sample_surface,
};
use nalgebra::Vector3;
use std::hint::black_box;

const POINTS: usize = 4096;
/// Largest offset of the projected points from the skin \[m\].
const OFFSET: f64 = 0.005;

fn template(level: usize) -> (Mesh, Ellipsoid) {
    let spec = PhantomSpec {
        geometry: PhantomGeometry::Interpolated,
        ..PhantomSpec::level(PhantomPart::Quarter, level)
    };
    let shape = Ellipsoid {
        semi_axes: spec.semi_axes,
    };
    (spec.build(ElementKind::Hermite).unwrap(), shape)
}

/// Exact ellipsoid points of the quarter, offset along the normal by up to `offset`.
fn cloud(shape: &Ellipsoid, offset: f64) -> Vec<Vector3<f64>> {
    let c = sample_surface(
        shape,
        &SampleSettings {
            points: POINTS,
            seed: 8,
            ..Default::default()
        },
    );
    c.points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let q = Vector3::new(p.x.abs(), p.y, p.z.abs());
            let t = (i as f64 * 0.618_033_988_75).fract() * 2.0 - 1.0;
            q + shape.normal(&q) * (t * offset)
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("fit");
    g.sample_size(SLOW_SAMPLE_SIZE)
        .measurement_time(MEASUREMENT_TIME)
        .warm_up_time(WARM_UP_TIME)
        .sampling_mode(SamplingMode::Flat);
    for level in [1, 2] {
        let (mesh, shape) = template(level);
        let near = cloud(&shape, OFFSET);
        let p = FaceProjector::new(
            &mesh,
            mesh.geometry(),
            mesh.face_set("skin").unwrap(),
            ProjectionSettings::default(),
        )
        .unwrap();
        g.throughput(Throughput::Elements(POINTS as u64));
        g.bench_function(format!("project/L{level}"), |b| {
            b.iter(|| {
                near.iter()
                    .map(|q| black_box(p.project(q)).distance)
                    .sum::<f64>()
            })
        });
        let exact = cloud(&shape, 0.0);
        let settings = FitSettings::default()
            .with_outliers(Outliers::Keep)
            .with_max_iterations(1);
        g.throughput(Throughput::Elements(1));
        g.bench_function(format!("iteration/L{level}"), |b| {
            b.iter(|| {
                SurfaceFit::new(&mesh, &["skin"])
                    .settings(settings.clone())
                    .fit(black_box(&exact))
                    .unwrap()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
