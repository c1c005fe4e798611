//! Kinematics at one material point: [`StrainState`] and stress-measure conversions.

use nalgebra::Matrix3;

use crate::MaterialError;

/// Kinematic quantities at one material point, built once and shared by the isochoric
/// and the volumetric (or pressure) parts of the constitutive response.
///
/// All quantities are dimensionless:
///
/// * `c = F^T F`, the right Cauchy-Green tensor (exactly symmetric),
/// * `c_inv = C^-1` (exactly symmetric),
/// * `j = det F > 0` (or `sqrt(det C)` when built from C),
/// * `i1 = tr C`, `i2 = ((tr C)^2 - tr C^2)/2` (computed as the sum of the principal
///   2x2 minors of C, which avoids cancellation),
/// * the isochoric invariants `i1_bar = J^{-2/3} I1` and `i2_bar = J^{-4/3} I2`, i.e. the
///   invariants of `C_bar = J^{-2/3} C` (so `i1_bar >= 3`, `i2_bar >= 3`, with equality
///   only for `C_bar = I`).
///
/// Build it with [`StrainState::from_deformation_gradient`] or
/// [`StrainState::from_right_cauchy_green`], which guarantee that every field is finite
/// and `j > 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StrainState {
    /// Right Cauchy-Green tensor `C = F^T F` (symmetric).
    pub c: Matrix3<f64>,
    /// Inverse `C^-1` (symmetric).
    pub c_inv: Matrix3<f64>,
    /// Volume ratio `J = det F > 0`.
    pub j: f64,
    /// First invariant `I1 = tr C`.
    pub i1: f64,
    /// Second invariant `I2 = ((tr C)^2 - tr(C^2))/2`.
    pub i2: f64,
    /// Isochoric first invariant `I1_bar = J^{-2/3} I1`.
    pub i1_bar: f64,
    /// Isochoric second invariant `I2_bar = J^{-4/3} I2`.
    pub i2_bar: f64,
}

impl StrainState {
    /// Builds the state from a deformation gradient `F`.
    ///
    /// `J = det F`; `C = F^T F`; `C^-1` is the (symmetrised) cofactor inverse of C.
    ///
    /// # Errors
    /// * [`MaterialError::NonFiniteState`] if an entry of `F` (or a derived quantity) is
    ///   NaN or infinite;
    /// * [`MaterialError::NonPositiveJacobian`] if `det F <= 0` or `det F` is not finite.
    #[inline]
    pub fn from_deformation_gradient(f: &Matrix3<f64>) -> Result<Self, MaterialError> {
        if !f.iter().all(|x| x.is_finite()) {
            return Err(MaterialError::NonFiniteState);
        }
        let det_f = f.determinant();
        if !(det_f.is_finite() && det_f > 0.0) {
            return Err(MaterialError::NonPositiveJacobian { det_f });
        }
        let c = f.tr_mul(f);
        Self::from_parts(symmetrise(&c), det_f)
    }

    /// Builds the state from a right Cauchy-Green tensor `C` (only its symmetric part
    /// `(C + C^T)/2` is used); `J = sqrt(det C)`.
    ///
    /// # Errors
    /// * [`MaterialError::NonFiniteState`] if an entry of `C` (or a derived quantity) is
    ///   NaN or infinite;
    /// * [`MaterialError::NotPositiveDefinite`] if C is not positive definite (a leading
    ///   principal minor, in particular `det C`, is `<= 0`) or `det C` is not finite.
    #[inline]
    pub fn from_right_cauchy_green(c: &Matrix3<f64>) -> Result<Self, MaterialError> {
        if !c.iter().all(|x| x.is_finite()) {
            return Err(MaterialError::NonFiniteState);
        }
        let c = symmetrise(c);
        let det_c = c.determinant();
        let minor2 = c[(0, 0)] * c[(1, 1)] - c[(0, 1)] * c[(0, 1)];
        if !(det_c.is_finite() && det_c > 0.0 && minor2 > 0.0 && c[(0, 0)] > 0.0) {
            return Err(MaterialError::NotPositiveDefinite { det_c });
        }
        Self::from_parts(c, det_c.sqrt())
    }

    /// Completes the state from a symmetric C and `J > 0`.
    #[inline]
    fn from_parts(c: Matrix3<f64>, j: f64) -> Result<Self, MaterialError> {
        let (c11, c22, c33) = (c[(0, 0)], c[(1, 1)], c[(2, 2)]);
        let (c12, c23, c13) = (c[(0, 1)], c[(1, 2)], c[(0, 2)]);
        // Cofactors of the symmetric C.
        let a11 = c22 * c33 - c23 * c23;
        let a22 = c11 * c33 - c13 * c13;
        let a33 = c11 * c22 - c12 * c12;
        let a12 = c13 * c23 - c12 * c33;
        let a23 = c12 * c13 - c11 * c23;
        let a13 = c12 * c23 - c13 * c22;
        let det_c = c11 * a11 + c12 * a12 + c13 * a13;
        if !(det_c.is_finite() && det_c > 0.0) {
            return Err(MaterialError::NotPositiveDefinite { det_c });
        }
        let r = 1.0 / det_c;
        let c_inv = Matrix3::new(
            a11 * r,
            a12 * r,
            a13 * r, //
            a12 * r,
            a22 * r,
            a23 * r, //
            a13 * r,
            a23 * r,
            a33 * r,
        );
        let i1 = c11 + c22 + c33;
        // I2 = sum of principal minors (= cofactor trace).
        let i2 = a11 + a22 + a33;
        let j_m23 = j_pow_m23(j);
        let i1_bar = j_m23 * i1;
        let i2_bar = j_m23 * j_m23 * i2;
        let state = Self {
            c,
            c_inv,
            j,
            i1,
            i2,
            i1_bar,
            i2_bar,
        };
        if state.is_finite() {
            Ok(state)
        } else {
            Err(MaterialError::NonFiniteState)
        }
    }

    /// `J^{-2/3}`, the isochoric scaling factor (`C_bar = J^{-2/3} C`), recovered as
    /// `I1_bar / I1` (no transcendental call; `I1 > 0` for a positive-definite C).
    #[inline]
    pub fn j_m23(&self) -> f64 {
        self.i1_bar / self.i1
    }

    /// The isochoric right Cauchy-Green tensor `C_bar = J^{-2/3} C` (`det C_bar = 1`).
    #[inline]
    pub fn c_bar(&self) -> Matrix3<f64> {
        self.c * self.j_m23()
    }

    /// Green-Lagrange strain `E = (C - I)/2`.
    #[inline]
    pub fn green_lagrange(&self) -> Matrix3<f64> {
        (self.c - Matrix3::identity()) * 0.5
    }

    /// True if every field is finite (always true for a state built by the constructors).
    #[inline]
    pub fn is_finite(&self) -> bool {
        self.c.iter().all(|x| x.is_finite())
            && self.c_inv.iter().all(|x| x.is_finite())
            && self.j.is_finite()
            && self.i1.is_finite()
            && self.i2.is_finite()
            && self.i1_bar.is_finite()
            && self.i2_bar.is_finite()
    }
}

/// `J^{-2/3}` (one `powf`, markedly cheaper here than `cbrt`).
#[inline]
fn j_pow_m23(j: f64) -> f64 {
    j.powf(-2.0 / 3.0)
}

#[inline]
fn symmetrise(m: &Matrix3<f64>) -> Matrix3<f64> {
    let a = 0.5 * (m[(0, 1)] + m[(1, 0)]);
    let b = 0.5 * (m[(1, 2)] + m[(2, 1)]);
    let c = 0.5 * (m[(0, 2)] + m[(2, 0)]);
    Matrix3::new(
        m[(0, 0)],
        a,
        c, //
        a,
        m[(1, 1)],
        b, //
        c,
        b,
        m[(2, 2)],
    )
}

/// Cauchy (true) stress from the second Piola-Kirchhoff stress:
/// `sigma = J^-1 F S F^T` with `J = det F` \[Pa\].
///
/// `f` must have `det F > 0` (as guaranteed for any F accepted by
/// [`StrainState::from_deformation_gradient`]); otherwise the result is meaningless.
#[inline]
pub fn cauchy_from_pk2(f: &Matrix3<f64>, s: &Matrix3<f64>) -> Matrix3<f64> {
    let sigma = f * s * f.transpose() / f.determinant();
    symmetrise(&sigma)
}

/// First Piola-Kirchhoff (nominal, engineering) stress `P = F S` \[Pa\], the force per
/// reference area; its transpose is the nominal stress of some texts.
#[inline]
pub fn pk1_from_pk2(f: &Matrix3<f64>, s: &Matrix3<f64>) -> Matrix3<f64> {
    f * s
}

/// Derivative of the volume ratio with respect to the Green-Lagrange strain,
/// `dJ/dE = 2 dJ/dC = J C^-1` (a symmetric tensor).
#[inline]
pub fn dj_de(k: &StrainState) -> Matrix3<f64> {
    k.c_inv * k.j
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invariants_of_a_stretch() {
        let f = Matrix3::from_diagonal(&nalgebra::Vector3::new(2.0, 3.0, 0.5));
        let k = StrainState::from_deformation_gradient(&f).unwrap();
        assert_eq!(k.j, 3.0);
        assert_eq!(k.i1, 4.0 + 9.0 + 0.25);
        assert_eq!(k.i2, 36.0 + 2.25 + 1.0);
        let kc = StrainState::from_right_cauchy_green(&k.c).unwrap();
        assert!((kc.j - 3.0).abs() < 1e-15);
        assert!((k.c * k.c_inv - Matrix3::identity()).norm() < 1e-15);
        assert!((k.i1_bar - k.i1 / 9f64.cbrt()).abs() < 1e-14);
    }

    #[test]
    fn rejects_bad_states() {
        let mut f = Matrix3::identity();
        f[(2, 2)] = -1.0;
        assert!(matches!(
            StrainState::from_deformation_gradient(&f),
            Err(MaterialError::NonPositiveJacobian { det_f }) if det_f == -1.0
        ));
        assert!(matches!(
            StrainState::from_deformation_gradient(&Matrix3::zeros()),
            Err(MaterialError::NonPositiveJacobian { det_f }) if det_f == 0.0
        ));
        f[(2, 2)] = f64::NAN;
        assert_eq!(
            StrainState::from_deformation_gradient(&f),
            Err(MaterialError::NonFiniteState)
        );
        // det C > 0 but C negative definite in two directions.
        let c = Matrix3::from_diagonal(&nalgebra::Vector3::new(-1.0, -1.0, 1.0));
        assert!(matches!(
            StrainState::from_right_cauchy_green(&c),
            Err(MaterialError::NotPositiveDefinite { .. })
        ));
        // Overflowing F: det is infinite.
        let f = Matrix3::identity() * 1e200;
        assert!(matches!(
            StrainState::from_deformation_gradient(&f),
            Err(MaterialError::NonPositiveJacobian { .. })
        ));
    }
}
