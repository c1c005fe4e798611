//! Errors of the mechanics layer.

use mamma_hermite::{MeshError, RegionError};
use mamma_material::MaterialError;

/// Everything that can go wrong setting up or solving a mechanics problem.
///
/// The load stepper treats [`MechanicsError::is_recoverable`] errors (an inverted element, a
/// material failure, a diverged or non-finite iteration) as a reason to cut the load step back;
/// the others end the solve.
#[derive(Debug, Clone, thiserror::Error)]
pub enum MechanicsError {
    /// An element is inverted (det F <= 0) at a Gauss point.
    #[error("element {element} is inverted at Gauss point {gauss_point}: det F = {det_f:e}")]
    InvertedElement {
        /// Element index.
        element: usize,
        /// Gauss point index within the element.
        gauss_point: usize,
        /// The determinant found.
        det_f: f64,
    },
    /// An accepted load step's state folds between the Gauss points: det F <= 0 on the fold
    /// check's lattice ([`crate::FoldCheck`]).
    #[error(
        "the step to load factor {load_factor} folds element {element} at xi = {xi:?}: det F = {det_f:e}"
    )]
    FoldedStep {
        /// Load factor of the step.
        load_factor: f64,
        /// Element index.
        element: usize,
        /// Element coordinates of the smallest det F.
        xi: [f64; 3],
        /// The determinant found.
        det_f: f64,
    },
    /// A converged load step whose tangent has more unstable directions than the last accepted
    /// step's ([`crate::SolverSettings::stability_cutbacks`]): rejected and retried smaller so
    /// that the path can follow the stable branch.
    #[error(
        "the step to load factor {load_factor} gained unstable directions ({before} -> {after})"
    )]
    StabilityLost {
        /// Load factor of the step.
        load_factor: f64,
        /// Unstable directions at the last accepted step.
        before: usize,
        /// Unstable directions at the step's last factorisation.
        after: usize,
    },
    /// The constitutive law failed at a Gauss point.
    #[error("material failure in element {element} at Gauss point {gauss_point}: {source}")]
    Material {
        /// Element index.
        element: usize,
        /// Gauss point index.
        gauss_point: usize,
        /// The material error.
        source: MaterialError,
    },
    /// Newton did not converge within the iteration limit or produced non-finite values.
    #[error(
        "Newton did not converge at load factor {load_factor:.6} after {iterations} iterations: {reason}"
    )]
    Diverged {
        /// Load factor of the attempted step.
        load_factor: f64,
        /// Iterations performed.
        iterations: usize,
        /// Why.
        reason: String,
    },
    /// The load step was cut back to the minimum without converging; the last converged state is
    /// kept.
    #[error(
        "load step fell below the minimum {min_step:e} at load factor {attempted:.6}; last converged load factor {last_converged:.6} ({cause})"
    )]
    StepTooSmall {
        /// Minimum step allowed.
        min_step: f64,
        /// The load factor that could not be reached.
        attempted: f64,
        /// Load factor of the last converged state.
        last_converged: f64,
        /// The failure that caused the last cut-back.
        cause: Box<MechanicsError>,
    },
    /// The linear solver failed (singular matrix, non-finite result).
    #[error("linear solver: {0}")]
    LinearSolver(#[from] crate::linsolve::LinearSolverError),
    /// The tangent is singular at an unknown of the Newton system: a zero pivot that the
    /// static regularisation could not absorb, mapped to the unknown it belongs to.
    #[error(
        "the tangent is singular at {unknown}: part of the body is free to move there (under-constrained near node {node}) or an element is degenerate"
    )]
    SingularAt {
        /// The unknown whose pivot vanished.
        unknown: crate::dofs::Unknown,
        /// The mesh node it belongs to (a pressure of a trilinear element: the element's
        /// first node).
        node: usize,
    },
    /// The scene leaves rigid-body motions free.
    #[error("the problem is under-constrained: free rigid-body motion {free} ({hint})")]
    UnderConstrained {
        /// The free directions, e.g. "translation along x".
        free: String,
        /// What to add.
        hint: String,
    },
    /// Memory could not be allocated.
    #[error("out of memory allocating the {what}")]
    OutOfMemory {
        /// What was being allocated.
        what: &'static str,
    },
    /// An invalid parameter in the problem definition.
    #[error("invalid {name} = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name (as in the scene file).
        name: String,
        /// Its value.
        value: String,
        /// What it must be.
        reason: String,
    },
    /// An invalid value of the problem definition, with where it belongs ([`ProblemField`]: the
    /// table, the entry of a list and the field), so that a scene layer can point at it.
    #[error("invalid {} = {value}: {reason}", field.name())]
    InvalidField {
        /// Where the value belongs.
        field: ProblemField,
        /// Its value.
        value: String,
        /// What it must be.
        reason: String,
    },
    /// A mesh error (unknown face set, inverted reference element...).
    #[error(transparent)]
    Mesh(#[from] MeshError),
    /// A material definition error.
    #[error(transparent)]
    MaterialDefinition(#[from] MaterialError),
    /// A material region error (a region selecting nothing, overlapping label maps, an unknown
    /// label, a label volume not covering the mesh, an invalid selector).
    #[error(transparent)]
    Region(#[from] RegionError),
    /// A contribution (contact, ...) failed.
    #[error("{0}")]
    Contribution(String),
    /// The solve was interrupted by the caller.
    #[error("interrupted at load factor {last_converged:.6} (last converged)")]
    Interrupted {
        /// Load factor of the last converged state.
        last_converged: f64,
    },
}

impl MechanicsError {
    /// True for failures a smaller load step may avoid.
    pub fn is_recoverable(&self) -> bool {
        matches!(
            self,
            MechanicsError::InvertedElement { .. }
                | MechanicsError::FoldedStep { .. }
                | MechanicsError::StabilityLost { .. }
                | MechanicsError::Material { .. }
                | MechanicsError::Diverged { .. }
                | MechanicsError::LinearSolver(_)
                | MechanicsError::SingularAt { .. }
        )
    }
}

/// Where an invalid value of a [`crate::Problem`] definition belongs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProblemField {
    /// A solver setting ([`crate::SolverSettings`]), by its name in the scene file.
    Solver(&'static str),
    /// The `value` of the displacement condition `index` of the boundary conditions.
    DisplacementValue {
        /// Index in the boundary-condition list.
        index: usize,
    },
    /// The `component` of the symmetry condition `index` of the boundary conditions.
    SymmetryComponent {
        /// Index in the boundary-condition list.
        index: usize,
    },
    /// The traction (or, with `pressure`, the pressure) of the traction `index`.
    Traction {
        /// Index in the traction list.
        index: usize,
        /// The pressure, not the traction vector, is invalid.
        pressure: bool,
    },
    /// The gravity's density (`density`) or acceleration.
    Gravity {
        /// The density, not the acceleration, is invalid.
        density: bool,
    },
    /// `kappa_over_mu` of the incompressibility treatment.
    KappaOverMu,
}

impl ProblemField {
    /// The name in messages (as the scene file spells the field).
    pub fn name(self) -> &'static str {
        match self {
            ProblemField::Solver(name) => name,
            ProblemField::DisplacementValue { .. } => "displacement value",
            ProblemField::SymmetryComponent { .. } => "symmetry component",
            ProblemField::Traction { .. } => "traction",
            ProblemField::Gravity { .. } => "gravity",
            ProblemField::KappaOverMu => "kappa_over_mu",
        }
    }
}
