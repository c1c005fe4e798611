//! Construction and kinematics errors.

use mamma_material::{
    Exponential, Hyperelastic, MaterialError, MooneyRivlin, NeoHookean, StrainState,
    VerondaWestmann, VolumetricForm, VolumetricPenalty, Yeoh,
};
use nalgebra::{Matrix3, Vector3};

const NON_FINITE: [f64; 3] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];

/// Asserts that `r` is `InvalidParameter` for `law`/`name` with the rejected `value`, and
/// that the message names the parameter.
fn assert_invalid<T: std::fmt::Debug>(
    r: Result<T, MaterialError>,
    law: &str,
    name: &str,
    value: f64,
) {
    match r {
        Err(
            e @ MaterialError::InvalidParameter {
                law: l,
                name: n,
                value: v,
                ..
            },
        ) => {
            assert_eq!(l, law);
            assert_eq!(n, name);
            assert!(
                v == value || (v.is_nan() && value.is_nan()),
                "{v} vs {value}"
            );
            let msg = e.to_string();
            assert!(msg.contains(name) && msg.contains(law), "message '{msg}'");
        }
        other => panic!("{law}.{name} = {value}: expected InvalidParameter, got {other:?}"),
    }
}

/// Values rejected for a parameter that must be > 0 / >= 0.
fn rejected(strictly_positive: bool) -> Vec<f64> {
    let mut v = NON_FINITE.to_vec();
    v.extend([-1.0, -1e-300, f64::MIN]);
    if strictly_positive {
        v.extend([0.0, -0.0]);
    }
    v
}

#[test]
fn neo_hookean_parameters() {
    for x in rejected(true) {
        assert_invalid(NeoHookean::new(x), "neo-hookean", "c1", x);
    }
    assert!(NeoHookean::new(426.0).is_ok());
    assert!(NeoHookean::new(f64::MIN_POSITIVE).is_ok());
}

#[test]
fn mooney_rivlin_parameters() {
    for x in rejected(true) {
        assert_invalid(MooneyRivlin::new(x, 1.0), "mooney-rivlin", "c1", x);
    }
    for x in rejected(false) {
        assert_invalid(MooneyRivlin::new(1.0, x), "mooney-rivlin", "c2", x);
    }
    assert!(
        MooneyRivlin::new(1.0, 0.0).is_ok(),
        "c2 = 0 (neo-Hookean) is admissible"
    );
}

#[test]
fn yeoh_parameters() {
    for x in rejected(true) {
        assert_invalid(Yeoh::new(x, 1.0, 1.0), "yeoh", "c1", x);
    }
    for x in rejected(false) {
        assert_invalid(Yeoh::new(1.0, x, 1.0), "yeoh", "c2", x);
        assert_invalid(Yeoh::new(1.0, 1.0, x), "yeoh", "c3", x);
    }
    assert!(Yeoh::new(1.0, 0.0, 0.0).is_ok());
}

#[test]
fn exponential_laws_parameters() {
    for x in rejected(true) {
        assert_invalid(VerondaWestmann::new(x, 1.0), "veronda-westmann", "c1", x);
        assert_invalid(VerondaWestmann::new(1.0, x), "veronda-westmann", "c2", x);
        assert_invalid(Exponential::new(x, 1.0), "exponential", "c1", x);
        assert_invalid(Exponential::new(1.0, x), "exponential", "c2", x);
    }
}

#[test]
fn penalty_parameters() {
    for form in [
        VolumetricForm::Quadratic,
        VolumetricForm::LogQuadratic,
        VolumetricForm::SimoTaylor,
    ] {
        for x in rejected(true) {
            assert_invalid(VolumetricPenalty::new(form, x), form.name(), "kappa", x);
        }
        assert_eq!(VolumetricPenalty::new(form, 1e4).unwrap().kappa(), 1e4);
    }
    assert_invalid(VolumetricPenalty::quadratic(0.0), "quadratic", "kappa", 0.0);
    assert_invalid(
        VolumetricPenalty::log_quadratic(-1.0),
        "log-quadratic",
        "kappa",
        -1.0,
    );
    assert_invalid(
        VolumetricPenalty::simo_taylor(f64::NAN),
        "simo-taylor",
        "kappa",
        f64::NAN,
    );
    // A value built from the public variant is caught by validate().
    assert!(
        VolumetricPenalty::Quadratic { kappa: -5.0 }
            .validate()
            .is_err()
    );
    assert!(
        VolumetricPenalty::Quadratic { kappa: 5.0 }
            .validate()
            .is_ok()
    );
}

#[test]
fn error_message_is_readable() {
    let e = NeoHookean::new(-3.0).unwrap_err();
    println!("{e}");
    assert_eq!(
        e.to_string(),
        "neo-hookean: invalid parameter c1 = -3: must be > 0"
    );
    let e = Yeoh::new(1.0, f64::NAN, 0.0).unwrap_err();
    assert_eq!(
        e.to_string(),
        "yeoh: invalid parameter c2 = NaN: must be finite"
    );
}

#[test]
fn non_positive_jacobian() {
    // Reflection, collapse to a plane, and an inverted shear.
    let reflection = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
    let flat = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 0.0));
    let inverted = Matrix3::new(1.0, 2.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0); // det = -1
    for (f, det) in [
        (reflection, -1.0),
        (flat, 0.0),
        (inverted, -1.0),
        (-Matrix3::identity(), -1.0),
    ] {
        match StrainState::from_deformation_gradient(&f) {
            Err(MaterialError::NonPositiveJacobian { det_f }) => assert_eq!(det_f, det),
            other => panic!("expected NonPositiveJacobian, got {other:?}"),
        }
    }
    let e = StrainState::from_deformation_gradient(&reflection).unwrap_err();
    assert_eq!(e.to_string(), "non-positive Jacobian: det F = -1");
    // Non-finite entries.
    let mut f = Matrix3::identity();
    f[(0, 1)] = f64::INFINITY;
    assert_eq!(
        StrainState::from_deformation_gradient(&f),
        Err(MaterialError::NonFiniteState)
    );
    // From C: det C <= 0, indefinite, non-finite.
    assert!(matches!(
        StrainState::from_right_cauchy_green(&Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0))),
        Err(MaterialError::NotPositiveDefinite { det_c }) if det_c == -1.0
    ));
    assert!(matches!(
        StrainState::from_right_cauchy_green(&Matrix3::zeros()),
        Err(MaterialError::NotPositiveDefinite { .. })
    ));
    assert!(matches!(
        StrainState::from_right_cauchy_green(&Matrix3::from_diagonal(&Vector3::new(-1.0, -2.0, 1.0))),
        Err(MaterialError::NotPositiveDefinite { det_c }) if det_c == 2.0
    ));
    let mut c = Matrix3::identity();
    c[(2, 2)] = f64::NAN;
    assert_eq!(
        StrainState::from_right_cauchy_green(&c),
        Err(MaterialError::NonFiniteState)
    );
}

/// No NaN or infinity escapes at states far outside the harness range (the kind a Newton
/// iteration can visit): huge stretches, near-collapse, huge dilatation, large shear.
#[test]
fn extreme_states_stay_finite() {
    let laws: Vec<Box<dyn Hyperelastic>> = vec![
        Box::new(NeoHookean::new(426.0).unwrap()),
        Box::new(MooneyRivlin::new(300.0, 126.0).unwrap()),
        Box::new(Yeoh::new(426.0, 120.0, 15.0).unwrap()),
        Box::new(VerondaWestmann::new(150.0, 3.0).unwrap()),
        Box::new(Exponential::new(426.0, 20.0).unwrap()),
    ];
    let pens = [
        VolumetricPenalty::quadratic(4.26e4).unwrap(),
        VolumetricPenalty::log_quadratic(4.26e4).unwrap(),
        VolumetricPenalty::simo_taylor(4.26e4).unwrap(),
    ];
    let mut shear = Matrix3::identity();
    shear[(0, 1)] = 100.0;
    let fs = [
        Matrix3::from_diagonal(&Vector3::new(1e3, 1e-3f64.sqrt(), 1e-3f64.sqrt())),
        Matrix3::from_diagonal(&Vector3::new(1e-3, 1e3f64.sqrt(), 1e3f64.sqrt())),
        Matrix3::from_diagonal(&Vector3::new(1e-2, 1.0, 1.0)),
        Matrix3::identity() * 1e-3,
        Matrix3::identity() * 1e3,
        Matrix3::from_diagonal(&Vector3::new(1e4, 1e-4, 1.0)),
        shear,
    ];
    for f in fs {
        let k = StrainState::from_deformation_gradient(&f).unwrap();
        for law in &laws {
            let w = law.energy(&k);
            let (s, d) = law.stress_and_tangent(&k);
            assert!(
                w.is_finite() && s.iter().chain(d.iter()).all(|x| x.is_finite()),
                "{} at F = {f}",
                law.name()
            );
        }
        for pen in &pens {
            let (s, d) = pen.stress_and_tangent(&k);
            assert!(pen.energy(k.j).is_finite());
            assert!(
                s.iter().chain(d.iter()).all(|x| x.is_finite()),
                "{pen:?} at F = {f}"
            );
        }
    }
}
