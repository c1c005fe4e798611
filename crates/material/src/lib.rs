//! # mamma-material
//!
//! Constitutive layer of mamma: isotropic hyperelastic laws for large-deformation,
//! (nearly) incompressible finite elasticity of breast tissue.
//!
//! * [`StrainState`]: the kinematics at a material point (C, C^-1, J, invariants).
//! * [`Hyperelastic`]: the isochoric part `W_iso(C_bar)` of a law, with its second
//!   Piola-Kirchhoff stress `S_iso = 2 dW_iso/dC` and Voigt material tangent
//!   `CC_iso = dS_iso/dE`; [`InvariantLaw`] + blanket implementation for laws written in
//!   `(I1_bar, I2_bar)`.
//! * Laws ([`laws`]): [`NeoHookean`], [`MooneyRivlin`], [`Yeoh`], [`VerondaWestmann`],
//!   [`Exponential`].
//! * Volumetric part ([`volumetric`]): [`VolumetricPenalty`] (nearly incompressible) and
//!   the hydrostatic-pressure terms [`pressure_stress`], [`pressure_tangent`],
//!   [`pressure_coupling`], [`dj_de`] (mixed u-p, `S = S_iso - p J C^-1`, `p > 0`
//!   compression).
//! * [`voigt`]: the Voigt convention `[11, 22, 33, 12, 23, 13]`, engineering shear for
//!   strains, and the tensor-product helpers.
//! * [`MaterialSpec`]: serde scene-file description (`law = "neo-hookean"`, ...).
//! * [`testing`]: the generic verification harness (finite differences, symmetry,
//!   objectivity, finiteness) that every law here passes, public so that a new law can be
//!   checked the same way.
//!
//! Units are SI: energy densities, stresses and moduli in Pa (J/m^3); kinematic
//! quantities are dimensionless. Evaluation is allocation free (fixed-size nalgebra types).
//!
//! See `docs/material.md` for the formulas and their derivation.
//!
//! ```
//! use mamma_material::*; // both traits in scope: method names do not clash
//! use nalgebra::Matrix3;
//!
//! let law = NeoHookean::new(426.0)?;
//! let f = Matrix3::new(1.1, 0.2, 0.0, 0.0, 0.95, 0.0, 0.0, 0.0, 0.97);
//! let k = StrainState::from_deformation_gradient(&f)?;
//! assert_eq!(law.name(), "neo-hookean");
//! assert!(law.energy(&k) > 0.0);
//! let (s_iso, d_iso) = law.stress_and_tangent(&k);
//! let pen = VolumetricPenalty::quadratic(100.0 * law.shear_modulus())?;
//! let (s_vol, d_vol) = pen.stress_and_tangent(&k);
//! let (s, d) = (s_iso + s_vol, d_iso + d_vol);
//! assert!(s.iter().chain(d.iter()).all(|x| x.is_finite()));
//! # Ok::<(), mamma_material::MaterialError>(())
//! ```

mod error;
mod kinematics;
pub mod law;
pub mod laws;
mod spec;
pub mod testing;
pub mod voigt;
pub mod volumetric;

pub use error::MaterialError;
pub use kinematics::{StrainState, cauchy_from_pk2, dj_de, pk1_from_pk2};
pub use law::{Hyperelastic, InvariantDerivatives, InvariantLaw};
pub use laws::{Exponential, MooneyRivlin, NeoHookean, VerondaWestmann, Yeoh};
pub use spec::MaterialSpec;
pub use voigt::{contract_tangent, from_voigt, strain_to_voigt, to_voigt};
pub use volumetric::{
    VolumetricForm, VolumetricPenalty, pressure_coupling, pressure_stress, pressure_tangent,
};

/// `value` must be finite.
pub(crate) fn check_finite(
    law: &'static str,
    name: &'static str,
    value: f64,
) -> Result<(), MaterialError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(MaterialError::InvalidParameter {
            law,
            name,
            value,
            reason: "must be finite",
        })
    }
}

/// `value` must be finite and `> 0`.
pub(crate) fn check_positive(
    law: &'static str,
    name: &'static str,
    value: f64,
) -> Result<(), MaterialError> {
    check_finite(law, name, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(MaterialError::InvalidParameter {
            law,
            name,
            value,
            reason: "must be > 0",
        })
    }
}

/// `value` must be finite and `>= 0`.
pub(crate) fn check_non_negative(
    law: &'static str,
    name: &'static str,
    value: f64,
) -> Result<(), MaterialError> {
    check_finite(law, name, value)?;
    if value >= 0.0 {
        Ok(())
    } else {
        Err(MaterialError::InvalidParameter {
            law,
            name,
            value,
            reason: "must be >= 0",
        })
    }
}
