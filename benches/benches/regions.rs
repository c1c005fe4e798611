//! Cost of the per-Gauss-point law lookup of material regions: one tangent assembly
//! (`Assembler::assemble(problem, z, 1, true, None, &[])`, 1 thread) of the prone quarter
//! phantom at level 2 ([`mamma_benches::gravity_problem`], 224 Hermite elements, 4x4x4 Gauss
//! points, at [`mamma_benches::prone_like_unknowns`]):
//!
//! * `regions/tangent-1t/1-region`: the homogeneous problem (no table);
//! * `regions/tangent-1t/3-regions`: the same problem with a skin layer (1.5 mm, 18x), a gland
//!   ellipsoid (3.4x) and a 5 mm tumour (5x), neo-Hookean mixed, over the default material: every
//!   Gauss point looks its law up in the tissue table.
//!
//! The laws differ only in `c1`, so the difference is the lookup (and the cache behaviour of
//! four law objects instead of one). The setup prints how many points each material holds.
//!
//! ```sh
//! cargo bench -p mamma-benches --bench regions
//! ```

use criterion::{BenchmarkId, Criterion, SamplingMode, criterion_group, criterion_main};
use mamma_benches::{
    MEASUREMENT_TIME, SLOW_SAMPLE_SIZE, WARM_UP_TIME, gravity_problem, pool, prone_like_unknowns,
};
use mamma_hermite::region::Shape;
use mamma_hermite::{ElementKind, Selector};
use mamma_material::MaterialSpec;
use mamma_mechanics::assembly::Assembler;
use mamma_mechanics::{Incompressibility, MaterialRegions, Problem};
use std::hint::black_box;

const C1: f64 = 426.0;

fn three_regions(p: Problem) -> Problem {
    let nh = |ratio: f64| MaterialSpec::NeoHookean { c1: ratio * C1 };
    let regions = MaterialRegions::new()
        .material("gland", nh(3.4), Incompressibility::Mixed)
        .material("skin", nh(18.0), Incompressibility::Mixed)
        .material("tumour", nh(5.0), Incompressibility::Mixed)
        .region(
            "gland",
            Selector::Within(Shape::Ellipsoid {
                centre: [0.0, 0.05, 0.0],
                semi_axes: [0.025, 0.04, 0.05],
            }),
            "gland",
        )
        .region(
            "skin",
            Selector::SkinLayer {
                faces: vec!["skin".into()],
                depth: 1.5e-3,
            },
            "skin",
        )
        .region(
            "tumour",
            Selector::Within(Shape::Sphere {
                centre: [0.012, 0.060, 0.025],
                radius: 2.5e-3,
            }),
            "tumour",
        );
    p.with_regions(regions).expect("regions")
}

fn lookup(c: &mut Criterion) {
    let mut g = c.benchmark_group("regions");
    g.sampling_mode(SamplingMode::Flat)
        .sample_size(SLOW_SAMPLE_SIZE)
        .measurement_time(MEASUREMENT_TIME)
        .warm_up_time(WARM_UP_TIME);
    let pool = pool(1);
    for (name, p) in [
        ("1-region", gravity_problem(2, ElementKind::Hermite)),
        (
            "3-regions",
            three_regions(gravity_problem(2, ElementKind::Hermite)),
        ),
    ] {
        if let Some(t) = p.tissues() {
            let mut counts = vec![0usize; t.names().len()];
            for &k in &t.point_tissues().tissue {
                counts[k as usize] += 1;
            }
            eprintln!(
                "{name}: Gauss points per material {:?} = {counts:?}",
                t.names()
            );
        }
        let mut asm = Assembler::new(&p).expect("assembler");
        let z = prone_like_unknowns(&p, &asm.layout);
        g.bench_function(BenchmarkId::new("tangent-1t", name), |b| {
            pool.install(|| {
                b.iter(|| {
                    asm.assemble(&p, black_box(&z), 1.0, true, None, &[])
                        .expect("assembly")
                })
            })
        });
    }
    g.finish();
}

criterion_group!(benches, lookup);
criterion_main!(benches);
