//! The one error type of the material layer.

use thiserror::Error;

/// Everything that can go wrong in the material layer.
///
/// Constructors of laws and penalties return [`MaterialError::InvalidParameter`];
/// kinematics constructors ([`crate::StrainState`]) return the state errors. Stress and
/// tangent evaluations themselves are infallible: a valid law evaluated on a valid
/// [`crate::StrainState`] returns finite numbers.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum MaterialError {
    /// A material (or penalty) parameter is out of its admissible range.
    #[error("{law}: invalid parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// The law, by its scene-file name (e.g. `"neo-hookean"`, `"quadratic"`).
        law: &'static str,
        /// The parameter's name (e.g. `"c1"`, `"kappa"`).
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// Why it was rejected (e.g. `"must be > 0"`).
        reason: &'static str,
    },
    /// The deformation gradient has `det F <= 0` (an inverted or degenerate element), or its
    /// determinant is not a finite number.
    #[error("non-positive Jacobian: det F = {det_f}")]
    NonPositiveJacobian {
        /// The offending determinant.
        det_f: f64,
    },
    /// The right Cauchy-Green tensor passed to
    /// [`crate::StrainState::from_right_cauchy_green`] is not positive definite
    /// (a leading principal minor is `<= 0`, or `det C` is not finite).
    #[error("right Cauchy-Green tensor is not positive definite: det C = {det_c}")]
    NotPositiveDefinite {
        /// `det C` (may be positive when a smaller leading minor is not).
        det_c: f64,
    },
    /// An input tensor or a derived kinematic quantity (C, C^-1, invariants) is NaN or
    /// infinite.
    #[error("non-finite kinematic state (NaN or infinity in F, C, C^-1 or an invariant)")]
    NonFiniteState,
}
