//! Volumetric response: penalties `U(J)` for the nearly incompressible formulation and
//! the hydrostatic-pressure terms of the exactly incompressible mixed u-p formulation.
//!
//! # Penalty (nearly incompressible)
//!
//! Total energy `W = W_iso(C_bar) + U(J)`. With `dJ/dC = J C^-1 / 2` and
//! `dC^-1/dC = -I_{C^-1}`,
//!
//! ```text
//! S_vol  = 2 dU/dC = J U'(J) C^-1
//! CC_vol = 2 dS_vol/dC = (J U' + J^2 U'') C^-1 (x) C^-1 - 2 J U' I_{C^-1}
//! ```
//!
//! with `(I_{C^-1})_IJKL = (C^-1_IK C^-1_JL + C^-1_IL C^-1_JK)/2`. Every form has
//! `U(1) = U'(1) = 0` and `U''(1) = kappa`, so `kappa` is the small-strain bulk modulus.
//!
//! # Pressure (exactly incompressible, mixed u-p)
//!
//! Sign convention: **`p > 0` is compression**. The mixed energy density is
//! `W_iso(C_bar) - p (J - 1)`; its variation in `p` enforces `J = 1`, and its stress is
//!
//! ```text
//! S = S_iso - p J C^-1          (pressure_stress   = -p J C^-1)
//! dS/dE at fixed p:  -p (J C^-1 (x) C^-1 - 2 J I_{C^-1})   (pressure_tangent)
//! dS/dp = -J C^-1                                          (pressure_coupling)
//! dJ/dE = J C^-1                                           (dj_de)
//! ```
//!
//! so that the Cauchy stress is `sigma = sigma_iso - p I` (J = 1).

use nalgebra::{Matrix3, Matrix6};
use serde::{Deserialize, Serialize};

use crate::voigt::{add_outer_self, add_sym_product, to_voigt};
use crate::{MaterialError, StrainState, check_positive};

/// Which volumetric penalty function (the tag of a [`VolumetricPenalty`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum VolumetricForm {
    /// `U = kappa/2 (J - 1)^2`.
    Quadratic,
    /// `U = kappa/2 (ln J)^2`.
    LogQuadratic,
    /// `U = kappa/4 (J^2 - 1 - 2 ln J)` (Simo-Taylor).
    SimoTaylor,
}

impl VolumetricForm {
    /// The scene-file name (`"quadratic"`, `"log-quadratic"`, `"simo-taylor"`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Quadratic => "quadratic",
            Self::LogQuadratic => "log-quadratic",
            Self::SimoTaylor => "simo-taylor",
        }
    }
}

/// A volumetric penalty `U(J)` \[Pa\] with bulk modulus `kappa` \[Pa\] for the nearly
/// incompressible formulation `W = W_iso + U(J)`.
///
/// All forms satisfy `U(1) = U'(1) = 0`, `U''(1) = kappa`.
///
/// Deserialised (scene files) with the tag `form`, e.g. TOML
/// `form = "quadratic"` + `kappa = 4.26e4`; unknown fields are rejected and `kappa` is
/// validated during deserialisation. Build values with [`VolumetricPenalty::new`] (or the
/// per-form constructors) so that `kappa` is validated; a value built from the public
/// variants directly can be checked with [`VolumetricPenalty::validate`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(
    tag = "form",
    rename_all = "kebab-case",
    deny_unknown_fields,
    try_from = "raw::VolumetricPenaltyRaw"
)]
pub enum VolumetricPenalty {
    /// `U = kappa/2 (J - 1)^2`; `U' = kappa (J - 1)`, `U'' = kappa`. Finite at `J -> 0`
    /// (so it does not by itself prevent inversion).
    Quadratic {
        /// Bulk modulus \[Pa\].
        kappa: f64,
    },
    /// `U = kappa/2 (ln J)^2`; `U' = kappa ln J / J`, `U'' = kappa (1 - ln J) / J^2`.
    /// Not convex for `J > e`.
    LogQuadratic {
        /// Bulk modulus \[Pa\].
        kappa: f64,
    },
    /// `U = kappa/4 (J^2 - 1 - 2 ln J)`; `U' = kappa/2 (J - 1/J)`,
    /// `U'' = kappa/2 (1 + 1/J^2)`. Convex for all `J > 0` and `U -> inf` as `J -> 0`.
    SimoTaylor {
        /// Bulk modulus \[Pa\].
        kappa: f64,
    },
}

mod raw {
    use serde::Deserialize;

    /// Unvalidated mirror of [`super::VolumetricPenalty`] used for deserialisation.
    #[derive(Deserialize)]
    #[serde(tag = "form", rename_all = "kebab-case", deny_unknown_fields)]
    pub enum VolumetricPenaltyRaw {
        Quadratic { kappa: f64 },
        LogQuadratic { kappa: f64 },
        SimoTaylor { kappa: f64 },
    }
}

impl TryFrom<raw::VolumetricPenaltyRaw> for VolumetricPenalty {
    type Error = MaterialError;
    fn try_from(r: raw::VolumetricPenaltyRaw) -> Result<Self, MaterialError> {
        use raw::VolumetricPenaltyRaw as R;
        match r {
            R::Quadratic { kappa } => Self::new(VolumetricForm::Quadratic, kappa),
            R::LogQuadratic { kappa } => Self::new(VolumetricForm::LogQuadratic, kappa),
            R::SimoTaylor { kappa } => Self::new(VolumetricForm::SimoTaylor, kappa),
        }
    }
}

impl VolumetricPenalty {
    /// Creates a penalty of the given form with bulk modulus `kappa` \[Pa\].
    ///
    /// # Errors
    /// [`MaterialError::InvalidParameter`] naming `kappa` if it is not finite or `<= 0`
    /// (`law` is the form's name).
    pub fn new(form: VolumetricForm, kappa: f64) -> Result<Self, MaterialError> {
        check_positive(form.name(), "kappa", kappa)?;
        Ok(match form {
            VolumetricForm::Quadratic => Self::Quadratic { kappa },
            VolumetricForm::LogQuadratic => Self::LogQuadratic { kappa },
            VolumetricForm::SimoTaylor => Self::SimoTaylor { kappa },
        })
    }

    /// `U = kappa/2 (J - 1)^2` (validated).
    ///
    /// # Errors
    /// As [`VolumetricPenalty::new`].
    pub fn quadratic(kappa: f64) -> Result<Self, MaterialError> {
        Self::new(VolumetricForm::Quadratic, kappa)
    }

    /// `U = kappa/2 (ln J)^2` (validated).
    ///
    /// # Errors
    /// As [`VolumetricPenalty::new`].
    pub fn log_quadratic(kappa: f64) -> Result<Self, MaterialError> {
        Self::new(VolumetricForm::LogQuadratic, kappa)
    }

    /// `U = kappa/4 (J^2 - 1 - 2 ln J)` (validated).
    ///
    /// # Errors
    /// As [`VolumetricPenalty::new`].
    pub fn simo_taylor(kappa: f64) -> Result<Self, MaterialError> {
        Self::new(VolumetricForm::SimoTaylor, kappa)
    }

    /// Re-validates `kappa` (for values built from the public variants).
    ///
    /// # Errors
    /// As [`VolumetricPenalty::new`].
    pub fn validate(&self) -> Result<(), MaterialError> {
        Self::new(self.form(), self.kappa()).map(|_| ())
    }

    /// The form of this penalty.
    pub fn form(&self) -> VolumetricForm {
        match self {
            Self::Quadratic { .. } => VolumetricForm::Quadratic,
            Self::LogQuadratic { .. } => VolumetricForm::LogQuadratic,
            Self::SimoTaylor { .. } => VolumetricForm::SimoTaylor,
        }
    }

    /// The bulk modulus `kappa` \[Pa\].
    pub fn kappa(&self) -> f64 {
        match *self {
            Self::Quadratic { kappa }
            | Self::LogQuadratic { kappa }
            | Self::SimoTaylor { kappa } => kappa,
        }
    }

    /// The penalty energy density `U(J)` \[Pa\], for `J > 0`.
    #[inline]
    pub fn energy(&self, j: f64) -> f64 {
        match *self {
            Self::Quadratic { kappa } => 0.5 * kappa * (j - 1.0) * (j - 1.0),
            Self::LogQuadratic { kappa } => {
                let l = j.ln();
                0.5 * kappa * l * l
            }
            // J^2 - 1 - 2 ln J = (J^2 - 1) - ln(J^2), written to limit cancellation at J ~ 1.
            Self::SimoTaylor { kappa } => {
                if (j - 1.0).abs() < 0.5 {
                    let x = (j - 1.0) * (j + 1.0);
                    0.25 * kappa * (x - x.ln_1p())
                } else {
                    0.25 * kappa * (j * j - 1.0 - 2.0 * j.ln())
                }
            }
        }
    }

    /// `U'(J) = dU/dJ` \[Pa\]; minus this is the penalty pressure `p = -U'(J)`.
    #[inline]
    pub fn dudj(&self, j: f64) -> f64 {
        match *self {
            Self::Quadratic { kappa } => kappa * (j - 1.0),
            Self::LogQuadratic { kappa } => kappa * j.ln() / j,
            Self::SimoTaylor { kappa } => 0.5 * kappa * (j - 1.0 / j),
        }
    }

    /// `U''(J) = d^2U/dJ^2` \[Pa\].
    #[inline]
    pub fn d2udj2(&self, j: f64) -> f64 {
        match *self {
            Self::Quadratic { kappa } => kappa,
            Self::LogQuadratic { kappa } => kappa * (1.0 - j.ln()) / (j * j),
            Self::SimoTaylor { kappa } => 0.5 * kappa * (1.0 + 1.0 / (j * j)),
        }
    }

    /// Volumetric second Piola-Kirchhoff stress `S_vol = 2 dU/dC = J U'(J) C^-1` \[Pa\].
    #[inline]
    pub fn stress(&self, k: &StrainState) -> Matrix3<f64> {
        k.c_inv * (k.j * self.dudj(k.j))
    }

    /// `S_vol = J U' C^-1` and the Voigt tangent
    /// `CC_vol = (J U' + J^2 U'') C^-1 (x) C^-1 - 2 J U' I_{C^-1}` \[Pa\], in the convention
    /// of [`crate::Hyperelastic::stress_and_tangent`].
    #[inline]
    pub fn stress_and_tangent(&self, k: &StrainState) -> (Matrix3<f64>, Matrix6<f64>) {
        let j = k.j;
        let jup = j * self.dudj(j);
        let jjupp = j * j * self.d2udj2(j);
        let mut t = Matrix6::zeros();
        add_outer_self(&mut t, jup + jjupp, &to_voigt(&k.c_inv));
        add_sym_product(&mut t, -2.0 * jup, &k.c_inv);
        (k.c_inv * jup, t)
    }
}

/// Hydrostatic-pressure stress of the mixed formulation, `-p J C^-1` \[Pa\]
/// (`p` in Pa, `p > 0` compression): the second Piola-Kirchhoff stress of the energy
/// term `-p (J - 1)`, i.e. `S = S_iso + pressure_stress(k, p)`.
#[inline]
pub fn pressure_stress(k: &StrainState, p: f64) -> Matrix3<f64> {
    k.c_inv * (-p * k.j)
}

/// Material tangent of [`pressure_stress`] at fixed `p`,
/// `d(-p J C^-1)/dE = -p (J C^-1 (x) C^-1 - 2 J I_{C^-1})` \[Pa\], Voigt form as in
/// [`crate::Hyperelastic::stress_and_tangent`].
#[inline]
pub fn pressure_tangent(k: &StrainState, p: f64) -> Matrix6<f64> {
    let pj = p * k.j;
    let mut t = Matrix6::zeros();
    add_outer_self(&mut t, -pj, &to_voigt(&k.c_inv));
    add_sym_product(&mut t, 2.0 * pj, &k.c_inv);
    t
}

/// Pressure coupling `dS/dp = -J C^-1` \[-\] (the u-p off-diagonal block integrand; also
/// `-dJ/dE`, so the coupling block is symmetric).
#[inline]
pub fn pressure_coupling(k: &StrainState) -> Matrix3<f64> {
    k.c_inv * (-k.j)
}
