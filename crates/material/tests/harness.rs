//! Every built-in law, penalty form and the pressure terms pass the generic harness.

use mamma_material::testing::{
    self, HarnessConfig, check_law, check_penalty, check_pressure, evaluate_law,
};
use mamma_material::{
    Exponential, Hyperelastic, MooneyRivlin, NeoHookean, VerondaWestmann, VolumetricForm,
    VolumetricPenalty, Yeoh,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The laws with representative soft-tissue parameters [Pa], plus stiff variants that
/// push the exponential laws into large exponents (and past the exponent cap at
/// lambda = 5).
fn laws() -> Vec<Box<dyn Hyperelastic>> {
    vec![
        Box::new(NeoHookean::new(426.0).unwrap()),
        Box::new(MooneyRivlin::new(300.0, 126.0).unwrap()),
        Box::new(MooneyRivlin::new(426.0, 0.0).unwrap()),
        Box::new(Yeoh::new(426.0, 120.0, 15.0).unwrap()),
        Box::new(Yeoh::new(426.0, 0.0, 0.0).unwrap()),
        Box::new(VerondaWestmann::new(150.0, 3.0).unwrap()),
        Box::new(VerondaWestmann::new(20.0, 12.0).unwrap()),
        Box::new(Exponential::new(426.0, 1.5).unwrap()),
        Box::new(Exponential::new(426.0, 1e-9).unwrap()),
        Box::new(Exponential::new(100.0, 20.0).unwrap()),
    ]
}

fn metric(r: &testing::Report, name: &str) -> f64 {
    r.metric(name).unwrap_or(f64::NAN)
}

#[test]
fn every_law_passes_the_harness() {
    println!(
        "{:<58} {:>10} {:>10} {:>10} {:>10}",
        "law", "FD S err", "FD D err", "objectiv.", "D asym"
    );
    for law in laws() {
        let r = check_law(law.as_ref());
        println!(
            "{:<58} {:>10.2e} {:>10.2e} {:>10.2e} {:>10.2e}",
            format!("{law:?}"),
            metric(&r, "FD stress error"),
            metric(&r, "FD tangent error"),
            metric(&r, "objectivity error"),
            metric(&r, "D major asymmetry"),
        );
    }
}

#[test]
fn full_report_of_the_seed_law() {
    let r = check_law(&NeoHookean::new(426.0).unwrap());
    println!("{r}");
    assert!(r.cases >= 16);
    // Tighter than the harness default: the NH law is exact to ~1e-9 with these steps.
    assert!(metric(&r, "FD stress error") < 1e-9);
    assert!(metric(&r, "FD tangent error") < 1e-8);
}

#[test]
fn every_penalty_form_and_the_pressure_terms_pass() {
    for form in [
        VolumetricForm::Quadratic,
        VolumetricForm::LogQuadratic,
        VolumetricForm::SimoTaylor,
    ] {
        let r = check_penalty(&VolumetricPenalty::new(form, 4.26e4).unwrap());
        println!(
            "{:<42} FD S {:.2e}  FD D {:.2e}  U' {:.2e}  U'' {:.2e}",
            r.subject,
            metric(&r, "FD stress error"),
            metric(&r, "FD tangent error"),
            metric(&r, "FD U' error"),
            metric(&r, "FD U'' error"),
        );
    }
    for p in [-300.0, 0.0, 1648.62, 1e5] {
        let r = check_pressure(p);
        println!(
            "{:<42} FD S {:.2e}  FD D {:.2e}  coupling {:.2e}  dJ/dE {:.2e}",
            r.subject,
            metric(&r, "FD stress error"),
            metric(&r, "FD tangent error"),
            metric(&r, "FD coupling error"),
            metric(&r, "FD dJ/dE error"),
        );
    }
}

/// Random admissible parameters (ChaCha8, seeded) for every law, each run through the
/// harness with a different deformation seed.
#[test]
fn random_parameters_pass_the_harness() {
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let mut worst_s = 0.0f64;
    let mut worst_d = 0.0f64;
    for i in 0..8u64 {
        let c1 = 10f64.powf(rng.random_range(1.0..4.0));
        let c2 = c1 * rng.random_range(0.0..1.0);
        let c3 = c1 * rng.random_range(0.0..0.2);
        let b = rng.random_range(0.05..8.0);
        let laws: Vec<Box<dyn Hyperelastic>> = vec![
            Box::new(NeoHookean::new(c1).unwrap()),
            Box::new(MooneyRivlin::new(c1, c2).unwrap()),
            Box::new(Yeoh::new(c1, c2, c3).unwrap()),
            Box::new(VerondaWestmann::new(c1, b).unwrap()),
            Box::new(Exponential::new(c1, b).unwrap()),
        ];
        let cfg = HarnessConfig {
            seed: 1000 + i,
            n_rotations: 1,
            n_random: 4,
            ..Default::default()
        };
        for law in &laws {
            let r = evaluate_law(law.as_ref(), &cfg);
            r.assert_passed();
            worst_s = worst_s.max(metric(&r, "FD stress error"));
            worst_d = worst_d.max(metric(&r, "FD tangent error"));
        }
    }
    println!("random parameters: worst FD stress error {worst_s:.2e}, tangent {worst_d:.2e}");
}

/// The harness is not vacuous: a law with a deliberately wrong tangent, or a wrong
/// declared shear modulus, is caught.
#[test]
fn harness_detects_broken_laws() {
    use mamma_material::{InvariantDerivatives, InvariantLaw};

    #[derive(Debug)]
    struct WrongTangent;
    impl InvariantLaw for WrongTangent {
        const LAW_NAME: &'static str = "wrong-tangent";
        fn strain_energy(&self, i1: f64, _: f64) -> f64 {
            100.0 * (i1 - 3.0) + 10.0 * (i1 - 3.0).powi(2)
        }
        fn first_derivatives(&self, i1: f64, _: f64) -> (f64, f64) {
            (100.0 + 20.0 * (i1 - 3.0), 0.0)
        }
        fn derivatives(&self, i1: f64, _: f64) -> InvariantDerivatives {
            InvariantDerivatives {
                w1: 100.0 + 20.0 * (i1 - 3.0),
                w11: 0.0, // should be 20
                ..Default::default()
            }
        }
    }
    let r = evaluate_law(&WrongTangent, &HarnessConfig::default());
    assert!(!r.passed());
    assert!(r.failures.iter().any(|f| f.starts_with("FD tangent error")));
    assert!(!r.failures.iter().any(|f| f.starts_with("FD stress error")));

    #[derive(Debug)]
    struct WrongModulus;
    impl InvariantLaw for WrongModulus {
        const LAW_NAME: &'static str = "wrong-modulus";
        fn strain_energy(&self, i1: f64, _: f64) -> f64 {
            100.0 * (i1 - 3.0)
        }
        fn first_derivatives(&self, _: f64, _: f64) -> (f64, f64) {
            (100.0, 0.0)
        }
        fn derivatives(&self, _: f64, _: f64) -> InvariantDerivatives {
            InvariantDerivatives {
                w1: 100.0,
                ..Default::default()
            }
        }
        fn initial_shear_modulus(&self) -> f64 {
            100.0 // should be 200
        }
    }
    let r = evaluate_law(&WrongModulus, &HarnessConfig::default());
    assert!(r.failures.iter().any(|f| f.starts_with("D(I) vs 2mu")));
}

/// The stiff exponential variants above really exercise the exponent cap at lambda = 5.
#[test]
fn stiff_variants_reach_the_exponent_cap() {
    use mamma_material::StrainState;
    use mamma_material::laws::EXP_ARGUMENT_CAP;
    use nalgebra::{Matrix3, Vector3};
    let l: f64 = 5.0;
    let f = Matrix3::from_diagonal(&Vector3::new(l, 1.0 / l.sqrt(), 1.0 / l.sqrt()));
    let k = StrainState::from_deformation_gradient(&f).unwrap();
    assert!(20.0 * (k.i1_bar - 3.0) > EXP_ARGUMENT_CAP);
    assert!(12.0 * (k.i1_bar - 3.0) > EXP_ARGUMENT_CAP);
}

/// A law implemented directly on `Hyperelastic` (index notation, no `InvariantLaw`) uses
/// the same harness; being an independent neo-Hookean implementation it also
/// cross-checks the blanket tensor algebra.
#[test]
fn directly_implemented_law_passes_and_matches_the_blanket_algebra() {
    use mamma_material::StrainState;
    use mamma_material::voigt::VOIGT_PAIRS;
    use nalgebra::{Matrix3, Matrix6};

    #[derive(Debug)]
    struct DirectNeoHookean {
        c1: f64,
    }
    impl Hyperelastic for DirectNeoHookean {
        fn name(&self) -> &'static str {
            "direct-neo-hookean"
        }
        fn shear_modulus(&self) -> f64 {
            2.0 * self.c1
        }
        fn energy(&self, k: &StrainState) -> f64 {
            self.c1 * (k.c_bar().trace() - 3.0)
        }
        fn stress(&self, k: &StrainState) -> Matrix3<f64> {
            // S = 2 c1 J^{-2/3} (I - I1/3 C^-1)
            (Matrix3::identity() - k.c_inv * (k.i1 / 3.0)) * (2.0 * self.c1 * k.j_m23())
        }
        fn stress_and_tangent(&self, k: &StrainState) -> (Matrix3<f64>, Matrix6<f64>) {
            let ci = &k.c_inv;
            let delta = |i: usize, j: usize| if i == j { 1.0 } else { 0.0 };
            let g = 4.0 / 3.0 * self.c1 * k.j_m23();
            let mut d = Matrix6::zeros();
            for (a, &(i, j)) in VOIGT_PAIRS.iter().enumerate() {
                for (b, &(kk, l)) in VOIGT_PAIRS.iter().enumerate() {
                    d[(a, b)] = g
                        * (k.i1 * 0.5 * (ci[(i, kk)] * ci[(j, l)] + ci[(i, l)] * ci[(j, kk)])
                            + k.i1 / 3.0 * ci[(i, j)] * ci[(kk, l)]
                            - delta(i, j) * ci[(kk, l)]
                            - ci[(i, j)] * delta(kk, l));
                }
            }
            (self.stress(k), d)
        }
    }

    let direct = DirectNeoHookean { c1: 426.0 };
    let r = check_law(&direct);
    println!(
        "{}: FD S {:.2e}, FD D {:.2e}",
        r.subject,
        metric(&r, "FD stress error"),
        metric(&r, "FD tangent error")
    );
    let blanket = NeoHookean::new(426.0).unwrap();
    let mut worst = 0.0f64;
    for def in testing::standard_deformations() {
        let k = StrainState::from_deformation_gradient(&def.f).unwrap();
        let (s1, d1) = direct.stress_and_tangent(&k);
        let (s2, d2) = blanket.stress_and_tangent(&k);
        let e = ((s1 - s2).abs().max() / (s2.abs().max() + 852.0))
            .max((d1 - d2).abs().max() / (d2.abs().max() + 852.0));
        worst = worst.max(e);
    }
    println!("direct vs blanket neo-Hookean: max rel difference {worst:.2e}");
    assert!(worst < 1e-13);
}
