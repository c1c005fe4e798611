//! # mamma-mechanics
//!
//! Kinematics, virtual-work assembly and the Newton solver for (nearly) incompressible finite
//! elasticity on tricubic Hermite or trilinear meshes (total Lagrangian, quasi-static).
//!
//! * [`Problem`]: mesh, law, incompressibility ([`Incompressibility::Mixed`] u-p or
//!   [`Incompressibility::Penalty`]), Dirichlet conditions on face sets, gravity, dead tractions,
//!   [`SolverSettings`];
//! * [`kernel`]: element energy, residual and tangent (analytic or element-local finite
//!   differences);
//! * [`assembly::Assembler`]: parallel, deterministic assembly into a fixed pattern;
//! * [`Solver`]: Newton-Raphson with consistent predictor, line search, load stepping with
//!   cut-back and growth, symbolic factorisation reused across iterations;
//! * [`State`]: the solved unknowns and point queries (x, F, J, Cauchy stress);
//! * [`Contribution`]: the hook through which the contact layer adds plate forces;
//! * [`MaterialRegions`]: heterogeneous tissue, a law per region, looked up per Gauss point
//!   ([`Problem::with_regions`], [`Problem::law_at`]).
//!
//! Units: SI. See `docs/mechanics.md`.

pub mod assembly;
pub mod contribution;
pub mod dofs;
pub mod error;
pub mod fixed_point;
pub mod kernel;
pub mod krylov;
pub mod linsolve;
pub mod ordering;
pub mod problem;
pub mod regions;
pub mod solver;
pub mod state;

pub use contribution::{
    AugmentationPass, Contribution, ContributionContext, ContributionReport, ElementSink,
    ObstacleReport, UncoveredPenetration,
};
pub use dofs::{DofLayout, Unknown};
pub use error::{MechanicsError, ProblemField};
pub use linsolve::LinearSolverError;
pub use problem::{
    BodyForce, BoundaryCondition, DEFAULT_STABILITY_CUTBACKS, FactorParallelism, FoldCheck,
    Gravity, Incompressibility, MIN_HERMITE_QUADRATURE, MIN_LAGRANGE_QUADRATURE, NewtonKind,
    NonSymmetricSolver, Ordering, PARALLEL_FACTOR_FLOPS, Predictor, Problem, ProblemBuilder,
    SolverSettings, TangentKind, Traction,
};
pub use regions::{
    DEFAULT_MATERIAL, MaterialRegions, NamedMaterial, PointLaw, Region, RegionKind, TissueMap,
};
pub use solver::{
    IterationReport, SingularTangent, Solution, SolveFailure, SolveReport, Solver, SolverEvent,
    StageStatistics, StepReport, UnstableStep,
};
pub use state::{FOLD_CHECK_POINTS, PointValues, SmallestDetF, State};
