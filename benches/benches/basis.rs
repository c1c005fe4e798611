//! Per-point cost of the element bases and of geometry evaluation.
//!
//! * `basis/<kind>/values`, `basis/<kind>/values+gradients`, `basis/<kind>/hessians`: one
//!   evaluation of all element functions (64 tricubic Hermite, 8 trilinear Lagrange) at a point.
//! * `geometry/<kind>/eval`, `geometry/<kind>/eval_with_jacobian`: position (and `dX/dxi`) of a
//!   quarter-phantom level-1 element at a point, including the gather of the element's
//!   coefficients (scale factors applied).

use criterion::{Criterion, criterion_group, criterion_main};
use mamma_benches::{MEASUREMENT_TIME, SAMPLE_SIZE, WARM_UP_TIME, XI};
use mamma_hermite::{ElementKind, MAX_FUNCTIONS, PhantomPart, PhantomSpec};
use std::hint::black_box;

const KINDS: [(ElementKind, &str); 2] = [
    (ElementKind::Hermite, "hermite"),
    (ElementKind::Lagrange, "lagrange"),
];

fn bases(c: &mut Criterion) {
    let mut g = c.benchmark_group("basis");
    for (kind, name) in KINDS {
        let basis = kind.basis();
        let nf = basis.n_functions();
        let mut v = [0.0; MAX_FUNCTIONS];
        let mut d = [[0.0; 3]; MAX_FUNCTIONS];
        let mut h = [[0.0; 6]; MAX_FUNCTIONS];
        g.bench_function(format!("{name}/values"), |b| {
            b.iter(|| {
                basis.values_into(black_box(XI), &mut v[..nf]);
                black_box(&v);
            })
        });
        g.bench_function(format!("{name}/values+gradients"), |b| {
            b.iter(|| {
                basis.gradients_into(black_box(XI), &mut v[..nf], &mut d[..nf]);
                black_box((&v, &d));
            })
        });
        g.bench_function(format!("{name}/hessians"), |b| {
            b.iter(|| {
                basis.hessians_into(black_box(XI), &mut v[..nf], &mut d[..nf], &mut h[..nf]);
                black_box((&v, &d, &h));
            })
        });
    }
    g.finish();
}

fn geometry(c: &mut Criterion) {
    let mut g = c.benchmark_group("geometry");
    for (kind, name) in KINDS {
        let mesh = PhantomSpec::level(PhantomPart::Quarter, 1)
            .build(kind)
            .expect("phantom mesh");
        let x = mesh.geometry();
        // An element of the shell (the last one), whose dofs are spread over the dof vector.
        let e = mesh.n_elements() - 1;
        g.bench_function(format!("{name}/eval"), |b| {
            b.iter(|| black_box(mesh.eval(x, black_box(e), black_box(XI))))
        });
        g.bench_function(format!("{name}/eval_with_jacobian"), |b| {
            b.iter(|| black_box(mesh.eval_with_jacobian(x, black_box(e), black_box(XI))))
        });
    }
    g.finish();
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
    targets = bases, geometry
}
criterion_main!(benches);
