//! The built-in isotropic isochoric laws, all written in `(I1_bar, I2_bar)` through
//! [`InvariantLaw`].
//!
//! | law | `W_iso` | `mu0` | parameters |
//! |---|---|---|---|
//! | [`NeoHookean`] | `c1 (I1b - 3)` | `2 c1` | `c1 > 0` |
//! | [`MooneyRivlin`] | `c1 (I1b - 3) + c2 (I2b - 3)` | `2 (c1 + c2)` | `c1 > 0`, `c2 >= 0` |
//! | [`Yeoh`] | `c1 x + c2 x^2 + c3 x^3`, `x = I1b - 3` | `2 c1` | `c1 > 0`, `c2, c3 >= 0` |
//! | [`VerondaWestmann`] | `c1 (e^{c2 (I1b-3)} - 1) - c1 c2/2 (I2b - 3)` | `c1 c2` | `c1 > 0`, `c2 > 0` |
//! | [`Exponential`] | `c1/c2 (e^{c2 (I1b-3)} - 1)` | `2 c1` | `c1 > 0`, `c2 > 0` |
//!
//! `c1`, `c2` (MR), `c2`, `c3` (Yeoh) are in Pa; the exponential rates `c2` (VW,
//! exponential) are dimensionless. Every parameter must be finite.
//!
//! # Bounded exponentials
//!
//! The exponential laws evaluate `g(y) = e^y`, `y = c2 (I1b - 3)`, exactly up to
//! `y = ` [`EXP_ARGUMENT_CAP`] (= 200, stresses of order `e^200 ~ 7e86 c1`, far beyond
//! any physical state) and continue it beyond the cap by its second-order Taylor
//! polynomial `g(y) = e^Y (1 + d + d^2/2)`, `d = y - Y`, which is C2 at the cap, so energy,
//! stress and tangent stay mutually consistent and finite for any finite strain a Newton
//! iteration may visit.

use crate::law::{InvariantDerivatives, InvariantLaw};
use crate::{MaterialError, check_non_negative, check_positive};

/// Largest exponent `y` for which the exponential laws evaluate `e^y` exactly; beyond it
/// they use a C2 quadratic continuation (see the [module docs](self)).
pub const EXP_ARGUMENT_CAP: f64 = 200.0;

/// `(g(y) - 1, g'(y), g''(y))` for the capped exponential `g` (see module docs).
#[inline]
fn capped_exp(y: f64) -> (f64, f64, f64) {
    if y <= EXP_ARGUMENT_CAP {
        let e = y.exp();
        (y.exp_m1(), e, e)
    } else {
        let e = EXP_ARGUMENT_CAP.exp();
        let d = y - EXP_ARGUMENT_CAP;
        (e * (1.0 + d + 0.5 * d * d) - 1.0, e * (1.0 + d), e)
    }
}

/// `(g(y) - 1) / y`, accurate for `y -> 0` (limit 1).
#[inline]
fn capped_exprel(y: f64) -> f64 {
    if y.abs() < 1e-6 {
        1.0 + y * (0.5 + y / 6.0)
    } else {
        capped_exp(y).0 / y
    }
}

// ---------------------------------------------------------------------------------------

/// Isochoric neo-Hookean law, `W_iso = c1 (I1_bar - 3)` \[Pa\].
///
/// `S_iso = 2 c1 J^{-2/3} (I - I1/3 C^-1)`; initial shear modulus `mu0 = 2 c1`.
/// Validation: `c1 > 0`, finite. (The breast-phantom value of the seed is `c1 = 426 Pa`.)
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NeoHookean {
    c1: f64,
}

impl NeoHookean {
    /// Scene-file / error name of the law.
    pub const NAME: &'static str = "neo-hookean";

    /// Creates the law with `c1` \[Pa\].
    ///
    /// # Errors
    /// [`MaterialError::InvalidParameter`] naming `c1` if it is not finite or `<= 0`.
    pub fn new(c1: f64) -> Result<Self, MaterialError> {
        check_positive(Self::NAME, "c1", c1)?;
        Ok(Self { c1 })
    }

    /// `c1` \[Pa\].
    pub fn c1(&self) -> f64 {
        self.c1
    }
}

impl InvariantLaw for NeoHookean {
    const LAW_NAME: &'static str = Self::NAME;
    #[inline]
    fn strain_energy(&self, i1_bar: f64, _i2_bar: f64) -> f64 {
        self.c1 * (i1_bar - 3.0)
    }
    #[inline]
    fn first_derivatives(&self, _i1_bar: f64, _i2_bar: f64) -> (f64, f64) {
        (self.c1, 0.0)
    }
    #[inline]
    fn derivatives(&self, _i1_bar: f64, _i2_bar: f64) -> InvariantDerivatives {
        InvariantDerivatives {
            w1: self.c1,
            ..Default::default()
        }
    }
    fn initial_shear_modulus(&self) -> f64 {
        2.0 * self.c1
    }
}

// ---------------------------------------------------------------------------------------

/// Two-parameter Mooney-Rivlin law, `W_iso = c1 (I1_bar - 3) + c2 (I2_bar - 3)` \[Pa\].
///
/// Initial shear modulus `mu0 = 2 (c1 + c2)`. Validation: `c1 > 0`, `c2 >= 0` (both
/// finite); `c2 = 0` is neo-Hookean. Negative `c2` is rejected: it loses
/// polyconvexity and, for large strains, stability.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MooneyRivlin {
    c1: f64,
    c2: f64,
}

impl MooneyRivlin {
    /// Scene-file / error name of the law.
    pub const NAME: &'static str = "mooney-rivlin";

    /// Creates the law with `c1`, `c2` \[Pa\].
    ///
    /// # Errors
    /// [`MaterialError::InvalidParameter`] naming the parameter if `c1` is not finite or
    /// `<= 0`, or `c2` is not finite or `< 0`.
    pub fn new(c1: f64, c2: f64) -> Result<Self, MaterialError> {
        check_positive(Self::NAME, "c1", c1)?;
        check_non_negative(Self::NAME, "c2", c2)?;
        Ok(Self { c1, c2 })
    }

    /// `c1` \[Pa\].
    pub fn c1(&self) -> f64 {
        self.c1
    }

    /// `c2` \[Pa\].
    pub fn c2(&self) -> f64 {
        self.c2
    }
}

impl InvariantLaw for MooneyRivlin {
    const LAW_NAME: &'static str = Self::NAME;
    #[inline]
    fn strain_energy(&self, i1_bar: f64, i2_bar: f64) -> f64 {
        self.c1 * (i1_bar - 3.0) + self.c2 * (i2_bar - 3.0)
    }
    #[inline]
    fn first_derivatives(&self, _i1_bar: f64, _i2_bar: f64) -> (f64, f64) {
        (self.c1, self.c2)
    }
    #[inline]
    fn derivatives(&self, _i1_bar: f64, _i2_bar: f64) -> InvariantDerivatives {
        InvariantDerivatives {
            w1: self.c1,
            w2: self.c2,
            ..Default::default()
        }
    }
    fn initial_shear_modulus(&self) -> f64 {
        2.0 * (self.c1 + self.c2)
    }
}

// ---------------------------------------------------------------------------------------

/// Yeoh law, `W_iso = c1 x + c2 x^2 + c3 x^3` with `x = I1_bar - 3` \[Pa\].
///
/// Initial shear modulus `mu0 = 2 c1`. Validation: `c1 > 0`, `c2 >= 0`, `c3 >= 0` (all
/// finite), which keeps `dW/dI1_bar > 0` for every deformation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Yeoh {
    c1: f64,
    c2: f64,
    c3: f64,
}

impl Yeoh {
    /// Scene-file / error name of the law.
    pub const NAME: &'static str = "yeoh";

    /// Creates the law with `c1`, `c2`, `c3` \[Pa\].
    ///
    /// # Errors
    /// [`MaterialError::InvalidParameter`] naming the parameter if `c1` is not finite or
    /// `<= 0`, or `c2`/`c3` is not finite or `< 0`.
    pub fn new(c1: f64, c2: f64, c3: f64) -> Result<Self, MaterialError> {
        check_positive(Self::NAME, "c1", c1)?;
        check_non_negative(Self::NAME, "c2", c2)?;
        check_non_negative(Self::NAME, "c3", c3)?;
        Ok(Self { c1, c2, c3 })
    }

    /// `c1` \[Pa\].
    pub fn c1(&self) -> f64 {
        self.c1
    }

    /// `c2` \[Pa\].
    pub fn c2(&self) -> f64 {
        self.c2
    }

    /// `c3` \[Pa\].
    pub fn c3(&self) -> f64 {
        self.c3
    }
}

impl InvariantLaw for Yeoh {
    const LAW_NAME: &'static str = Self::NAME;
    #[inline]
    fn strain_energy(&self, i1_bar: f64, _i2_bar: f64) -> f64 {
        let x = i1_bar - 3.0;
        x * (self.c1 + x * (self.c2 + x * self.c3))
    }
    #[inline]
    fn first_derivatives(&self, i1_bar: f64, _i2_bar: f64) -> (f64, f64) {
        let x = i1_bar - 3.0;
        (self.c1 + x * (2.0 * self.c2 + 3.0 * self.c3 * x), 0.0)
    }
    #[inline]
    fn derivatives(&self, i1_bar: f64, _i2_bar: f64) -> InvariantDerivatives {
        let x = i1_bar - 3.0;
        InvariantDerivatives {
            w1: self.c1 + x * (2.0 * self.c2 + 3.0 * self.c3 * x),
            w11: 2.0 * self.c2 + 6.0 * self.c3 * x,
            ..Default::default()
        }
    }
    fn initial_shear_modulus(&self) -> f64 {
        2.0 * self.c1
    }
}

// ---------------------------------------------------------------------------------------

/// Veronda-Westmann law,
/// `W_iso = c1 (exp(c2 (I1_bar - 3)) - 1) - c1 c2 / 2 (I2_bar - 3)` \[Pa\].
///
/// Form of Veronda & Westmann (1970), *Mechanical characterization of skin - finite
/// deformations*, J. Biomech. 3:111-124, written in the isochoric invariants as is usual
/// in finite-element codes for soft tissue (it has been used for breast tissue). The
/// `I2` coefficient `-c1 c2 / 2` makes the reference state stress free with
/// `mu0 = 2 (W1 + W2) = c1 c2`.
///
/// `c1` \[Pa\], `c2` dimensionless. Validation: `c1 > 0`, `c2 > 0` (finite). Note that the
/// negative `I2` term makes `W_iso` negative in strong compression when `c2` is small
/// (e.g. uniaxial `lambda = 0.2` with `c2 < 0.123`); the law is best used with the
/// moderately large `c2` fitted for tissue. The exponential is capped (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VerondaWestmann {
    c1: f64,
    c2: f64,
}

impl VerondaWestmann {
    /// Scene-file / error name of the law.
    pub const NAME: &'static str = "veronda-westmann";

    /// Creates the law with `c1` \[Pa\] and `c2` \[-\].
    ///
    /// # Errors
    /// [`MaterialError::InvalidParameter`] naming the parameter if `c1` or `c2` is not
    /// finite or `<= 0`.
    pub fn new(c1: f64, c2: f64) -> Result<Self, MaterialError> {
        check_positive(Self::NAME, "c1", c1)?;
        check_positive(Self::NAME, "c2", c2)?;
        Ok(Self { c1, c2 })
    }

    /// `c1` \[Pa\].
    pub fn c1(&self) -> f64 {
        self.c1
    }

    /// `c2` \[-\].
    pub fn c2(&self) -> f64 {
        self.c2
    }
}

impl InvariantLaw for VerondaWestmann {
    const LAW_NAME: &'static str = Self::NAME;
    #[inline]
    fn strain_energy(&self, i1_bar: f64, i2_bar: f64) -> f64 {
        let (gm1, _, _) = capped_exp(self.c2 * (i1_bar - 3.0));
        self.c1 * gm1 - 0.5 * self.c1 * self.c2 * (i2_bar - 3.0)
    }
    #[inline]
    fn first_derivatives(&self, i1_bar: f64, _i2_bar: f64) -> (f64, f64) {
        let (_, g1, _) = capped_exp(self.c2 * (i1_bar - 3.0));
        let cc = self.c1 * self.c2;
        (cc * g1, -0.5 * cc)
    }
    #[inline]
    fn derivatives(&self, i1_bar: f64, _i2_bar: f64) -> InvariantDerivatives {
        let (_, g1, g2) = capped_exp(self.c2 * (i1_bar - 3.0));
        let cc = self.c1 * self.c2;
        InvariantDerivatives {
            w1: cc * g1,
            w2: -0.5 * cc,
            w11: cc * self.c2 * g2,
            ..Default::default()
        }
    }
    fn initial_shear_modulus(&self) -> f64 {
        self.c1 * self.c2
    }
}

// ---------------------------------------------------------------------------------------

/// Exponential (Demiray-type) law, `W_iso = c1 / c2 (exp(c2 (I1_bar - 3)) - 1)` \[Pa\].
///
/// `W1 = c1 exp(c2 (I1_bar - 3))`; tends to neo-Hookean `c1 (I1_bar - 3)` as
/// `c2 -> 0` (the energy is evaluated as `c1 x (e^{c2 x} - 1)/(c2 x)`, accurate for small
/// `c2 x`). Initial shear modulus `mu0 = 2 c1`. `c1` \[Pa\], `c2` dimensionless.
/// Validation: `c1 > 0`, `c2 > 0` (finite). The exponential is capped (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Exponential {
    c1: f64,
    c2: f64,
}

impl Exponential {
    /// Scene-file / error name of the law.
    pub const NAME: &'static str = "exponential";

    /// Creates the law with `c1` \[Pa\] and `c2` \[-\].
    ///
    /// # Errors
    /// [`MaterialError::InvalidParameter`] naming the parameter if `c1` or `c2` is not
    /// finite or `<= 0`.
    pub fn new(c1: f64, c2: f64) -> Result<Self, MaterialError> {
        check_positive(Self::NAME, "c1", c1)?;
        check_positive(Self::NAME, "c2", c2)?;
        Ok(Self { c1, c2 })
    }

    /// `c1` \[Pa\].
    pub fn c1(&self) -> f64 {
        self.c1
    }

    /// `c2` \[-\].
    pub fn c2(&self) -> f64 {
        self.c2
    }
}

impl InvariantLaw for Exponential {
    const LAW_NAME: &'static str = Self::NAME;
    #[inline]
    fn strain_energy(&self, i1_bar: f64, _i2_bar: f64) -> f64 {
        let x = i1_bar - 3.0;
        self.c1 * x * capped_exprel(self.c2 * x)
    }
    #[inline]
    fn first_derivatives(&self, i1_bar: f64, _i2_bar: f64) -> (f64, f64) {
        let (_, g1, _) = capped_exp(self.c2 * (i1_bar - 3.0));
        (self.c1 * g1, 0.0)
    }
    #[inline]
    fn derivatives(&self, i1_bar: f64, _i2_bar: f64) -> InvariantDerivatives {
        let (_, g1, g2) = capped_exp(self.c2 * (i1_bar - 3.0));
        InvariantDerivatives {
            w1: self.c1 * g1,
            w11: self.c1 * self.c2 * g2,
            ..Default::default()
        }
    }
    fn initial_shear_modulus(&self) -> f64 {
        2.0 * self.c1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn capped_exp_is_c2_at_the_cap() {
        let y = EXP_ARGUMENT_CAP;
        let (a, a1, a2) = capped_exp(y);
        let (b, b1, b2) = capped_exp(y * (1.0 + 1e-15));
        assert!((a - b).abs() <= 1e-12 * a.abs());
        assert!((a1 - b1).abs() <= 1e-12 * a1.abs());
        assert_eq!(a2, b2);
        let (c, c1, c2) = capped_exp(1e80);
        assert!(c.is_finite() && c1.is_finite() && c2.is_finite());
    }

    #[test]
    fn exponential_tends_to_neo_hookean() {
        let e = Exponential::new(426.0, 1e-12).unwrap();
        let w = e.strain_energy(4.0, 3.0);
        assert!((w - 426.0).abs() < 1e-9);
        let e = Exponential::new(426.0, f64::MIN_POSITIVE).unwrap();
        assert!((e.strain_energy(4.0, 3.0) - 426.0).abs() < 1e-12);
    }
}
