//! Errors of the unloading layer: each says how far the iteration got.

use mamma_hermite::MeshError;
use mamma_mechanics::MechanicsError;

/// Which unloading method produced a result or an error.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// The inverse formulation: equilibrium on the loaded configuration, the reference as the
    /// unknown, Newton with load stepping ([`crate::InverseSolver`]).
    Inverse,
    /// The backward-displacement fixed point with the forward solver as a black box
    /// ([`crate::FixedPoint`]).
    FixedPoint,
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Method::Inverse => "inverse formulation",
            Method::FixedPoint => "fixed point",
        })
    }
}

/// Everything that can go wrong unloading a body.
#[derive(Debug, Clone, thiserror::Error)]
pub enum UnloadError {
    /// The loaded body has no boundary condition at all: nothing holds it against its loads.
    #[error(
        "the loaded mesh has no support (no boundary condition); the loads (resultant {load_resultant:?} N) cannot be equilibrated"
    )]
    NoSupport {
        /// Resultant of the dead loads at full load \[N\].
        load_resultant: [f64; 3],
    },
    /// The supports leave rigid-body motions free.
    #[error(
        "the supports leave free {free}; the loads (resultant {load_resultant:?} N) cannot be equilibrated along them"
    )]
    UnderConstrained {
        /// The free motions, as the mechanics layer names them.
        free: String,
        /// Resultant of the dead loads at full load \[N\].
        load_resultant: [f64; 3],
    },
    /// A reference element would be inverted (`det dX/dxi <= 0` at a Gauss point): the loaded
    /// shape cannot be reached from an admissible reference with these loads (or the step was too
    /// long and cutting back did not help).
    #[error(
        "{method}: the reference element {element} is inverted at Gauss point {gauss_point} (det dX/dxi = {det:e}) at load factor {load_factor:.6}, iteration {iteration}; last converged load factor {last_converged:.6}"
    )]
    InvertedReference {
        /// The method.
        method: Method,
        /// Element index.
        element: usize,
        /// Gauss point within the element (`usize::MAX` when not known).
        gauss_point: usize,
        /// The determinant found \[m^3 per unit parameter volume\].
        det: f64,
        /// Load factor being attempted.
        load_factor: f64,
        /// Iteration at which it happened.
        iteration: usize,
        /// Largest load factor at which a reference was found (1 for the fixed point).
        last_converged: f64,
    },
    /// The iteration did not reach its tolerance.
    #[error(
        "{method} did not converge: {iterations} iterations, residual {residual:e} against the tolerance {tolerance:e} ({unit}); last converged load factor {load_factor:.6} ({reason})"
    )]
    NotConverged {
        /// The method.
        method: Method,
        /// Iterations performed (outer iterations of the fixed point, Newton iterations in total
        /// for the inverse formulation).
        iterations: usize,
        /// The residual reached: the largest distance of the forward image to the target \[m\]
        /// (fixed point) or the scaled equilibrium residual (inverse formulation).
        residual: f64,
        /// The tolerance it was measured against.
        tolerance: f64,
        /// What the residual measures.
        unit: &'static str,
        /// Largest load factor at which the loaded shape was matched (1 for the fixed point,
        /// which always applies the full load).
        load_factor: f64,
        /// The last failure (the reason of the last cut-back, or the iteration limit).
        reason: String,
    },
    /// A forward solve inside the fixed point failed.
    #[error("fixed point iteration {iteration}: the forward solve failed: {source}")]
    Forward {
        /// Fixed-point iteration.
        iteration: usize,
        /// The forward solver's error.
        source: MechanicsError,
    },
    /// Something the unloading does not handle.
    #[error("unsupported for unloading: {what}")]
    Unsupported {
        /// What.
        what: &'static str,
    },
    /// An invalid setting.
    #[error("invalid {name} = {value}: {reason}")]
    InvalidParameter {
        /// Setting name.
        name: &'static str,
        /// Its value.
        value: String,
        /// What it must be.
        reason: &'static str,
    },
    /// The mechanics layer rejected the problem (definition, linear solver, ...).
    #[error(transparent)]
    Mechanics(#[from] MechanicsError),
    /// A mesh error.
    #[error(transparent)]
    Mesh(#[from] MeshError),
}
