//! Closed-form homogeneous-deformation checks of incompressible neo-Hookean and
//! Mooney-Rivlin: S_iso at J = 1, hydrostatic pressure from the traction-free direction,
//! sigma = F (S_iso - p C^-1) F^T, compared with the textbook formulas.

use mamma_material::{Hyperelastic, MooneyRivlin, NeoHookean, StrainState, pressure_stress};
use nalgebra::{Matrix3, Vector3};

const LAMBDAS: [f64; 10] = [0.2, 0.5, 0.625, 0.8, 0.95, 1.05, 1.25, 1.5, 2.0, 3.0];

/// Cauchy stress of the incompressible material under F = diag(stretches), with the
/// pressure fixed by sigma[free][free] = 0. Uses the crate's pressure convention
/// (S = S_iso - p J C^-1) and returns (sigma, p).
fn incompressible_cauchy(
    law: &dyn Hyperelastic,
    stretches: [f64; 3],
    free: usize,
) -> (Matrix3<f64>, f64) {
    let f = Matrix3::from_diagonal(&Vector3::from(stretches));
    let k = StrainState::from_deformation_gradient(&f).unwrap();
    assert!((k.j - 1.0).abs() < 1e-14, "J = {}", k.j);
    let s_iso = law.stress(&k);
    // sigma = F S_iso F^T - p F C^-1 F^T = F S_iso F^T - p I (J = 1), so
    // p = (F S_iso F^T)[free][free].
    let sigma_iso = f * s_iso * f.transpose();
    let p = sigma_iso[(free, free)];
    let s = s_iso + pressure_stress(&k, p);
    let sigma = f * s * f.transpose() / k.j;
    assert!(sigma[(free, free)].abs() <= 1e-12 * sigma_iso.abs().max());
    (sigma, p)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn check(
    name: &str,
    law: &dyn Hyperelastic,
    stretches: impl Fn(f64) -> ([f64; 3], usize),
    formula: impl Fn(f64) -> f64,
) -> f64 {
    let mut worst = 0.0f64;
    for lambda in LAMBDAS {
        let (st, free) = stretches(lambda);
        let (sigma, _) = incompressible_cauchy(law, st, free);
        let expect = formula(lambda);
        let e = rel(sigma[(0, 0)], expect);
        assert!(
            e < 1e-12,
            "{name} lambda = {lambda}: sigma11 = {} vs {expect} (rel {e:.2e})",
            sigma[(0, 0)]
        );
        // Off-diagonal entries vanish.
        for (i, j) in [(0, 1), (1, 2), (0, 2)] {
            assert!(sigma[(i, j)].abs() <= 1e-13 * expect.abs());
        }
        worst = worst.max(e);
    }
    println!("{name:<34} max rel error {worst:.2e}");
    worst
}

fn uniaxial(l: f64) -> ([f64; 3], usize) {
    ([l, 1.0 / l.sqrt(), 1.0 / l.sqrt()], 1)
}
fn equibiaxial(l: f64) -> ([f64; 3], usize) {
    ([l, l, 1.0 / (l * l)], 2)
}
fn pure_shear(l: f64) -> ([f64; 3], usize) {
    ([l, 1.0, 1.0 / l], 2)
}

#[test]
fn neo_hookean_closed_forms() {
    let c1 = 426.0;
    let nh = NeoHookean::new(c1).unwrap();
    check("NH uniaxial", &nh, uniaxial, |l| {
        2.0 * c1 * (l * l - 1.0 / l)
    });
    check("NH equibiaxial", &nh, equibiaxial, |l| {
        2.0 * c1 * (l * l - l.powi(-4))
    });
    check("NH pure shear", &nh, pure_shear, |l| {
        2.0 * c1 * (l * l - l.powi(-2))
    });
    // Equibiaxial: sigma22 = sigma11; pure shear: sigma22 = 2 c1 (1 - lambda^-2).
    for l in LAMBDAS {
        let (s, _) = incompressible_cauchy(&nh, equibiaxial(l).0, 2);
        assert!(rel(s[(1, 1)], s[(0, 0)]) < 1e-13);
        let (s, _) = incompressible_cauchy(&nh, pure_shear(l).0, 2);
        assert!(rel(s[(1, 1)], 2.0 * c1 * (1.0 - l.powi(-2))) < 1e-12);
    }
}

#[test]
fn mooney_rivlin_closed_forms() {
    let (c1, c2) = (300.0, 126.0);
    let mr = MooneyRivlin::new(c1, c2).unwrap();
    check("MR uniaxial", &mr, uniaxial, |l| {
        2.0 * (l * l - 1.0 / l) * (c1 + c2 / l)
    });
    check("MR equibiaxial", &mr, equibiaxial, |l| {
        2.0 * (l * l - l.powi(-4)) * (c1 + c2 * l * l)
    });
    check("MR pure shear", &mr, pure_shear, |l| {
        2.0 * (c1 + c2) * (l * l - l.powi(-2))
    });
}

/// The breast-phantom block: unconfined uniaxial compression to lambda = 0.625 of the
/// seed's neo-Hookean phantom (c1 = 426 Pa); nominal stress P = 2 c1 (lambda - lambda^-2).
#[test]
fn phantom_block_nominal_stress() {
    let c1 = 426.0;
    let nh = NeoHookean::new(c1).unwrap();
    let lambda = 0.625;
    let (sigma, p) = incompressible_cauchy(&nh, uniaxial(lambda).0, 1);
    // Nominal (first Piola-Kirchhoff) stress P11 = sigma11 / lambda (J = 1, lateral
    // stress zero).
    let p11 = sigma[(0, 0)] / lambda;
    let formula = 2.0 * c1 * (lambda - lambda.powi(-2));
    println!(
        "lambda = {lambda}: P11 = {p11:.6} Pa (formula {formula:.6} Pa), pressure p = {p:.6} Pa"
    );
    assert!(rel(p11, formula) < 1e-12, "{p11} vs {formula}");
    assert!(rel(p11, -1648.62) < 1e-5, "{p11} vs -1648.62");
    // Cross-check through the crate's PK1 helper: P = F S.
    let f = Matrix3::from_diagonal(&Vector3::from(uniaxial(lambda).0));
    let k = StrainState::from_deformation_gradient(&f).unwrap();
    let s = nh.stress(&k) + pressure_stress(&k, p);
    let pk1 = mamma_material::pk1_from_pk2(&f, &s);
    assert!(rel(pk1[(0, 0)], formula) < 1e-12);
    assert!(pk1[(1, 1)].abs() < 1e-12 * formula.abs());
}
