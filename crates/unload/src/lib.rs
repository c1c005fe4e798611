//! # mamma-unload
//!
//! The unloaded reference state of a body imaged under load (a breast in a prone MRI or supine CT
//! already sags under gravity): given the loaded configuration `x` (the mesh as imaged), the loads
//! it carries (gravity with its density per reference volume, dead tractions per reference area)
//! and its supports, find the reference `X` from which solving those loads gives `x`.
//!
//! * [`LoadedBody`]: a mechanics [`mamma_mechanics::Problem`] on the loaded mesh, checked for
//!   supports;
//! * [`FixedPoint`]: the backward-displacement fixed point `X <- X + (x - x(X))` with the forward
//!   solver as a black box, Aitken or Anderson accelerated;
//! * [`InverseSolver`] (primary): the inverse formulation, equilibrium on the loaded
//!   configuration with the reference as the unknown ([`kernel`]), Newton with load stepping;
//! * [`UnloadSettings`]: the method and its settings as a scene embeds them;
//! * [`compare`]: distances between two geometries of a mesh (round-trip errors).
//!
//! Units: SI. See `docs/unload.md`.
//!
//! A block imaged stretched to 1.25 times its length by a dead traction on `x_max` (per
//! reference area: the exact value `t0 = 2 c1 (l - l^-2)` of an incompressible neo-Hookean block)
//! is unloaded to its 80 mm reference:
//!
//! ```
//! use mamma_hermite::{BoxSpec, ElementKind};
//! use mamma_material::NeoHookean;
//! use mamma_mechanics::{BoundaryCondition, Incompressibility, Problem, SolverSettings, Traction};
//! use mamma_unload::{InverseSolver, LoadedBody};
//!
//! let (stretch, c1): (f64, f64) = (1.25, 426.0);
//! let t0 = 2.0 * c1 * (stretch - 1.0 / (stretch * stretch));
//! let size = [0.08 * stretch, 0.12 / stretch.sqrt(), 0.16 / stretch.sqrt()];
//! let imaged = BoxSpec::new(size, [1, 1, 1]).build(ElementKind::Lagrange)?;
//! let symmetry = |faces: &str| BoundaryCondition::Symmetry { faces: faces.into(), component: None };
//! let loaded = Problem::new(
//!     imaged,
//!     Box::new(NeoHookean::new(c1)?),
//!     Incompressibility::Mixed,
//!     vec![symmetry("x_min"), symmetry("y_min"), symmetry("z_min")],
//!     None,
//!     vec![Traction { faces: "x_max".into(), traction: [t0, 0.0, 0.0], pressure: None }],
//!     SolverSettings::default(),
//! )?;
//! let body = LoadedBody::new(loaded)?;
//! let unloaded = InverseSolver::new(&body)?.unload().map_err(|f| f.error)?;
//! let length = unloaded.reference.node_positions().iter().map(|p| p.x).fold(0.0, f64::max);
//! assert!((length - 0.08).abs() < 1e-9, "{length}");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod assembly;
pub mod body;
pub mod compare;
pub mod error;
pub mod fixed_point;
pub mod kernel;
pub mod newton;
pub mod report;
pub mod settings;

pub use body::{LoadedBody, SharedLaw};
pub use compare::{GeometryDifference, compare_geometries};
pub use error::{Method, UnloadError};
pub use fixed_point::{Acceleration, FixedPoint};
pub use newton::InverseSolver;
pub use report::{FixedPointIteration, UnloadFailure, UnloadReport, Unloaded};
pub use settings::UnloadSettings;
