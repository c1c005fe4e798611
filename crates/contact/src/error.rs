//! Errors of the contact layer.

use mamma_hermite::MeshError;

/// What can go wrong setting up contact.
#[derive(Debug, Clone, thiserror::Error)]
pub enum ContactError {
    /// A plate field is invalid.
    #[error("plate `{plate}`: invalid {field}: {reason}")]
    InvalidPlate {
        /// Plate name.
        plate: String,
        /// Field name.
        field: &'static str,
        /// What it must be.
        reason: &'static str,
    },
    /// A contact setting is invalid.
    #[error("contact: invalid {field}: {reason}")]
    InvalidSetting {
        /// Field name.
        field: &'static str,
        /// What it must be.
        reason: &'static str,
    },
    /// A plate starts inside the body.
    #[error("plate `{plate}` starts inside the body: the skin penetrates it by {:.3} mm at load factor 0 (move its `point` out along its normal)", penetration * 1e3)]
    StartsInside {
        /// Plate name.
        plate: String,
        /// Penetration \[m\].
        penetration: f64,
    },
    /// Two facing plates pass through each other during the motion.
    #[error("plates `{a}` and `{b}` pass through each other: their gap at the end of the motion is {:.3} mm", gap_at_end * 1e3)]
    PlatesCross {
        /// First plate.
        a: String,
        /// Second plate.
        b: String,
        /// Signed gap at load factor 1 \[m\].
        gap_at_end: f64,
    },
    /// A node of the contact surfaces that the supports hold in place along the plate's normal
    /// lies behind the plate's final position: no solution meets the contact there.
    #[error("plate `{plate}` ends {:.3} mm beyond node {node}, which the supports hold in place along its normal: the contact cannot be met there (let the support slide along the plate's normal, as a sliding chest wall does, or end the plate before it)", overlap * 1e3)]
    HeldBehindPlate {
        /// Plate name.
        plate: String,
        /// The node.
        node: usize,
        /// How far the node lies behind the plate's final position \[m\].
        overlap: f64,
    },
    /// The supports could not be resolved for the check above.
    #[error("contact: the supports could not be resolved: {0}")]
    Supports(#[source] Box<mamma_mechanics::MechanicsError>),
    /// No plates were given (a scene without plates must not create contact at all).
    #[error("contact requested without plates")]
    NoPlates,
    /// A mesh error (unknown face set...).
    #[error(transparent)]
    Mesh(#[from] MeshError),
}
