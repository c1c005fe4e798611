//! Per-Gauss-point cost of the constitutive layer, at a deformation typical of 37.5 %
//! mammographic compression with shear ([`mamma_benches::compression_gradient`]).
//!
//! * `kinematics/strain_state`: `StrainState::from_deformation_gradient` (C, C^-1, J, invariants).
//! * `law/<name>`: building the `StrainState` from `F` **plus** the isochoric
//!   `stress_and_tangent` (S_iso and the 6x6 Voigt tangent) of each law; `law/<name>/stress`
//!   is the stress alone (residual-only evaluations), both statically dispatched.
//! * `volumetric/...`: the penalty's stress and tangent, and the mixed-formulation pressure terms
//!   (`pressure_stress` + `pressure_tangent`), from a prebuilt `StrainState`.
//!
//! Parameters: neo-Hookean `c1 = 426 Pa` (the phantom); the other laws are chosen with the same
//! initial shear modulus `mu0 = 852 Pa`.

use criterion::{
    BenchmarkGroup, Criterion, criterion_group, criterion_main, measurement::WallTime,
};
use mamma_benches::{MEASUREMENT_TIME, SAMPLE_SIZE, WARM_UP_TIME, compression_gradient};
use mamma_material::{
    Exponential, Hyperelastic, MooneyRivlin, NeoHookean, StrainState, VerondaWestmann,
    VolumetricPenalty, Yeoh, pressure_stress, pressure_tangent,
};
use std::hint::black_box;

fn bench_law<L: Hyperelastic>(g: &mut BenchmarkGroup<'_, WallTime>, name: &str, law: L) {
    let f = compression_gradient();
    assert!((law.shear_modulus() - 852.0).abs() < 1e-9, "{name}: mu0");
    g.bench_function(name, |b| {
        b.iter(|| {
            let k = StrainState::from_deformation_gradient(black_box(&f)).expect("valid F");
            black_box(law.stress_and_tangent(&k))
        })
    });
    let k = StrainState::from_deformation_gradient(&f).expect("valid F");
    g.bench_function(format!("{name}/stress"), |b| {
        b.iter(|| black_box(law.stress(black_box(&k))))
    });
}

fn laws(c: &mut Criterion) {
    let f = compression_gradient();
    let mut g = c.benchmark_group("kinematics");
    g.bench_function("strain_state", |b| {
        b.iter(|| black_box(StrainState::from_deformation_gradient(black_box(&f))))
    });
    g.finish();

    let mut g = c.benchmark_group("law");
    bench_law(&mut g, "neo-hookean", NeoHookean::new(426.0).unwrap());
    bench_law(
        &mut g,
        "mooney-rivlin",
        MooneyRivlin::new(300.0, 126.0).unwrap(),
    );
    bench_law(&mut g, "yeoh", Yeoh::new(426.0, 200.0, 50.0).unwrap());
    bench_law(
        &mut g,
        "veronda-westmann",
        VerondaWestmann::new(426.0, 2.0).unwrap(),
    );
    bench_law(&mut g, "exponential", Exponential::new(426.0, 2.0).unwrap());
    g.finish();
}

fn volumetric(c: &mut Criterion) {
    let k = StrainState::from_deformation_gradient(&compression_gradient()).expect("valid F");
    let mut g = c.benchmark_group("volumetric");
    let kappa = 100.0 * 852.0;
    for (name, pen) in [
        ("quadratic", VolumetricPenalty::quadratic(kappa).unwrap()),
        (
            "simo-taylor",
            VolumetricPenalty::simo_taylor(kappa).unwrap(),
        ),
    ] {
        g.bench_function(format!("penalty/{name}"), |b| {
            b.iter(|| black_box(pen.stress_and_tangent(black_box(&k))))
        });
    }
    let p = 1650.0;
    g.bench_function("pressure/stress+tangent", |b| {
        b.iter(|| {
            let k = black_box(&k);
            let p = black_box(p);
            black_box((pressure_stress(k, p), pressure_tangent(k, p)))
        })
    });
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
    targets = laws, volumetric
}
criterion_main!(benches);
