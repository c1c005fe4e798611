//! The constitutive-law traits: [`Hyperelastic`] (what the mechanics layer calls) and
//! [`InvariantLaw`] (what a law written in `(I1_bar, I2_bar)` implements), with the
//! blanket implementation that does the tensor algebra.

use std::fmt::Debug;

use nalgebra::{Matrix3, Matrix6, Vector6};

use crate::StrainState;
use crate::voigt::{add_sym_product, to_voigt};

/// An isotropic hyperelastic law, through its **isochoric** part `W_iso(C_bar)`,
/// `C_bar = J^{-2/3} C`.
///
/// Units: energy density in J/m^3 = Pa; stresses and tangents in Pa.
///
/// The volumetric response is *not* part of this trait: it is added by the mechanics layer
/// either as a [`crate::VolumetricPenalty`] (nearly incompressible) or through a
/// hydrostatic pressure field ([`crate::pressure_stress`], exactly incompressible mixed
/// u-p formulation).
///
/// Most laws implement [`InvariantLaw`] instead and get this trait from the blanket
/// implementation. A law implemented directly should be validated with
/// [`crate::testing::check_law`].
pub trait Hyperelastic: Send + Sync + Debug {
    /// The law's scene-file name, e.g. `"neo-hookean"`.
    fn name(&self) -> &'static str;

    /// Initial (small-strain) shear modulus `mu0` \[Pa\], e.g. `2 c1` for neo-Hookean.
    ///
    /// Used to scale penalties and tolerances. For an invariant law it is
    /// `2 (dW/dI1_bar + dW/dI2_bar)` at `C_bar = I`; the isochoric tangent at the
    /// reference state is `2 mu0 (II - I (x) I / 3)`.
    fn shear_modulus(&self) -> f64;

    /// Isochoric strain-energy density `W_iso` \[Pa\].
    fn energy(&self, k: &StrainState) -> f64;

    /// Second Piola-Kirchhoff stress of the isochoric part, `S_iso = 2 dW_iso/dC`
    /// (= `dW_iso/dE`) \[Pa\]. Symmetric.
    fn stress(&self, k: &StrainState) -> Matrix3<f64>;

    /// `S_iso` \[Pa\] and the material tangent `CC_iso = 2 dS_iso/dC = dS_iso/dE` \[Pa\] as a
    /// 6x6 Voigt matrix.
    ///
    /// Voigt order `[11, 22, 33, 12, 23, 13]`; `dS_voigt = D dE_voigt` with
    /// `dE_voigt = [dE11, dE22, dE33, 2 dE12, 2 dE23, 2 dE13]` (see [`crate::voigt`]).
    /// `D` is symmetric (major symmetry); the minor symmetries are implicit.
    fn stress_and_tangent(&self, k: &StrainState) -> (Matrix3<f64>, Matrix6<f64>);
}

/// First and second partial derivatives of `W(I1_bar, I2_bar)` \[Pa\].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct InvariantDerivatives {
    /// `dW/dI1_bar`.
    pub w1: f64,
    /// `dW/dI2_bar`.
    pub w2: f64,
    /// `d^2W/dI1_bar^2`.
    pub w11: f64,
    /// `d^2W/dI1_bar dI2_bar`.
    pub w12: f64,
    /// `d^2W/dI2_bar^2`.
    pub w22: f64,
}

/// An isotropic isochoric law written in the isochoric invariants,
/// `W = W(I1_bar, I2_bar)` \[Pa\].
///
/// Implementing this trait gives [`Hyperelastic`] through a blanket implementation, which
/// applies the chain rule (derivation in `docs/material.md`):
///
/// ```text
/// A := dI1_bar/dC = J^{-2/3} (I - I1/3 C^-1)
/// B := dI2_bar/dC = J^{-4/3} (I1 I - C - 2/3 I2 C^-1)
/// S_iso = 2 (W1 A + W2 B)
/// CC_iso = 4 [W11 A(x)A + W12 (A(x)B + B(x)A) + W22 B(x)B
///             + W1 d2I1_bar/dC2 + W2 d2I2_bar/dC2]
/// ```
///
/// Implementations must return finite values for every finite `i1_bar, i2_bar >= 3`
/// (bound or regularise exponentials; see [`crate::laws`]).
///
/// The method names differ from those of [`Hyperelastic`] so that both traits can be in
/// scope without ambiguity.
pub trait InvariantLaw: Send + Sync + Debug {
    /// The law's scene-file name, e.g. `"mooney-rivlin"` (returned by
    /// [`Hyperelastic::name`]).
    const LAW_NAME: &'static str;

    /// `W(I1_bar, I2_bar)` \[Pa\]; zero at `I1_bar = I2_bar = 3` by convention.
    fn strain_energy(&self, i1_bar: f64, i2_bar: f64) -> f64;

    /// `(dW/dI1_bar, dW/dI2_bar)` \[Pa\].
    fn first_derivatives(&self, i1_bar: f64, i2_bar: f64) -> (f64, f64);

    /// All first and second partial derivatives \[Pa\].
    fn derivatives(&self, i1_bar: f64, i2_bar: f64) -> InvariantDerivatives;

    /// Initial shear modulus `mu0 = 2 (W1 + W2)` at `I1_bar = I2_bar = 3` \[Pa\]
    /// (returned by [`Hyperelastic::shear_modulus`]).
    ///
    /// The default evaluates this formula; override it with the closed form.
    fn initial_shear_modulus(&self) -> f64 {
        let (w1, w2) = self.first_derivatives(3.0, 3.0);
        2.0 * (w1 + w2)
    }
}

/// `A = dI1_bar/dC` and `B = dI2_bar/dC` (the latter only if needed).
#[inline]
fn invariant_gradients(k: &StrainState, need_b: bool) -> (f64, Matrix3<f64>, Matrix3<f64>) {
    let jm23 = k.j_m23();
    let ci = &k.c_inv;
    let mut a = *ci * (-k.i1 / 3.0);
    for i in 0..3 {
        a[(i, i)] += 1.0;
    }
    a *= jm23;
    let b = if need_b {
        let mut b = *ci * (-2.0 / 3.0 * k.i2) - k.c;
        for i in 0..3 {
            b[(i, i)] += k.i1;
        }
        b * (jm23 * jm23)
    } else {
        Matrix3::zeros()
    };
    (jm23, a, b)
}

impl<T: InvariantLaw> Hyperelastic for T {
    #[inline]
    fn name(&self) -> &'static str {
        T::LAW_NAME
    }

    #[inline]
    fn shear_modulus(&self) -> f64 {
        self.initial_shear_modulus()
    }

    #[inline]
    fn energy(&self, k: &StrainState) -> f64 {
        self.strain_energy(k.i1_bar, k.i2_bar)
    }

    #[inline]
    fn stress(&self, k: &StrainState) -> Matrix3<f64> {
        let (w1, w2) = self.first_derivatives(k.i1_bar, k.i2_bar);
        let (_, a, b) = invariant_gradients(k, w2 != 0.0);
        a * (2.0 * w1) + b * (2.0 * w2)
    }

    fn stress_and_tangent(&self, k: &StrainState) -> (Matrix3<f64>, Matrix6<f64>) {
        let d = self.derivatives(k.i1_bar, k.i2_bar);
        let has_i2 = d.w2 != 0.0 || d.w12 != 0.0 || d.w22 != 0.0;
        let (jm23, a, b) = invariant_gradients(k, has_i2);
        let s = a * (2.0 * d.w1) + b * (2.0 * d.w2);

        // 4 W1 d2I1_bar/dC2 with
        // d2I1_bar/dC2 = J^{-2/3} [ -1/3 (I(x)C^-1 + C^-1(x)I) + I1/9 C^-1(x)C^-1 + I1/3 I_{C^-1} ]
        // and 4 W2 d2I2_bar/dC2 with
        // d2I2_bar/dC2 = J^{-4/3} [ I(x)I - II - 2/3 I1 (I(x)C^-1 + C^-1(x)I)
        //                 + 2/3 (C(x)C^-1 + C^-1(x)C) + 4/9 I2 C^-1(x)C^-1 + 2/3 I2 I_{C^-1} ];
        // the coefficients of the shared tensor products are collected first.
        let g1 = 4.0 * d.w1 * jm23;
        let g2 = 4.0 * d.w2 * jm23 * jm23;
        let coef = TangentCoefficients {
            aa: 4.0 * d.w11,
            ab: 4.0 * d.w12,
            bb: 4.0 * d.w22,
            i_ci: -g1 / 3.0 - g2 * 2.0 / 3.0 * k.i1,
            ci_ci: g1 * k.i1 / 9.0 + g2 * 4.0 / 9.0 * k.i2,
            sym_ci: g1 * k.i1 / 3.0 + g2 * 2.0 / 3.0 * k.i2,
            c_ci: g2 * 2.0 / 3.0,
            i_i: g2,
        };
        (s, assemble_tangent(&coef, &a, &b, k))
    }
}

/// Coefficients of the isochoric tangent
/// `CC = aa A(x)A + ab (A(x)B + B(x)A) + bb B(x)B + i_ci (I(x)C^-1 + C^-1(x)I)
///       + ci_ci C^-1(x)C^-1 + sym_ci I_{C^-1} + c_ci (C(x)C^-1 + C^-1(x)C)
///       + i_i (I(x)I - II)`.
struct TangentCoefficients {
    aa: f64,
    ab: f64,
    bb: f64,
    i_ci: f64,
    ci_ci: f64,
    sym_ci: f64,
    c_ci: f64,
    i_i: f64,
}

/// Assembles the Voigt tangent from [`TangentCoefficients`] as a few rank-1 updates
/// (the symmetric sums are regrouped, e.g.
/// `aa a a^T + ab (a b^T + b a^T) + bb b b^T = a (aa a + ab b)^T + b (ab a + bb b)^T`),
/// plus `I_{C^-1}` and the `II` diagonal. No allocation.
#[inline]
fn assemble_tangent(
    t: &TangentCoefficients,
    a: &Matrix3<f64>,
    b: &Matrix3<f64>,
    k: &StrainState,
) -> Matrix6<f64> {
    let av = to_voigt(a);
    let civ = to_voigt(&k.c_inv);
    let iv = Vector6::new(1.0, 1.0, 1.0, 0.0, 0.0, 0.0);
    let mut out = Matrix6::zeros();
    if t.ab != 0.0 || t.bb != 0.0 {
        let bv = to_voigt(b);
        out.ger(1.0, &av, &(av * t.aa + bv * t.ab), 0.0);
        out.ger(1.0, &bv, &(av * t.ab + bv * t.bb), 1.0);
    } else {
        out.ger(t.aa, &av, &av, 0.0);
    }
    // i_ci (i ci^T + ci i^T) + ci_ci ci ci^T + c_ci (c ci^T + ci c^T) + i_i i i^T
    //   = ci (i_ci i + ci_ci ci + c_ci c)^T + i (i_ci ci + i_i i)^T + c (c_ci ci)^T
    let mut u_ci = civ * t.ci_ci + iv * t.i_ci;
    let u_i = civ * t.i_ci + iv * t.i_i;
    if t.c_ci != 0.0 {
        let cv = to_voigt(&k.c);
        u_ci += cv * t.c_ci;
        out.ger(t.c_ci, &cv, &civ, 1.0);
    }
    out.ger(1.0, &civ, &u_ci, 1.0);
    // i (x) u_i only touches the three normal rows.
    for col in 0..6 {
        for row in 0..3 {
            out[(row, col)] += u_i[col];
        }
    }
    if t.i_i != 0.0 {
        // - i_i II
        for p in 0..3 {
            out[(p, p)] -= t.i_i;
            out[(p + 3, p + 3)] -= 0.5 * t.i_i;
        }
    }
    add_sym_product(&mut out, t.sym_ci, &k.c_inv);
    out
}
