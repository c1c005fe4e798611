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
//! `regions/lookup-only/*` times the lookup alone: `Problem::law_at` at every Gauss point of the
//! mesh (224 x 64), as the kernel calls it.
//!
//! ```sh
//! cargo bench -p mamma-benches --bench regions
//! ```

use criterion::{BenchmarkId, Criterion, SamplingMode, criterion_group, criterion_main};
use mamma_benches::{
    MEASUREMENT_TIME, SLOW_SAMPLE_SIZE, WARM_UP_TIME, gravity_problem, pool, prone_like_unknowns,
    three_regions,
};
use mamma_hermite::ElementKind;
use mamma_mechanics::assembly::Assembler;
use std::hint::black_box;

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
        // the lookup alone: the law of every Gauss point, as the kernel asks for it
        let ngp = p.quadrature().len();
        g.bench_function(BenchmarkId::new("lookup-only", name), |b| {
            b.iter(|| {
                let mut mixed = 0usize;
                for e in 0..p.mesh.n_elements() {
                    for gp in 0..ngp {
                        let law = black_box(p.law_at(black_box(e), gp));
                        mixed += usize::from(law.mixed);
                    }
                }
                mixed
            })
        });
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
