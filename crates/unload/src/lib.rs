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
//! * [`compare`]: distances between two geometries of a mesh (round-trip errors).
//!
//! Units: SI. See `docs/unload.md`.

pub mod assembly;
pub mod body;
pub mod compare;
pub mod error;
pub mod fixed_point;
pub mod kernel;
pub mod newton;
pub mod report;

pub use body::{LoadedBody, SharedLaw};
pub use compare::{GeometryDifference, compare_geometries};
pub use error::{Method, UnloadError};
pub use fixed_point::{Acceleration, FixedPoint};
pub use newton::InverseSolver;
pub use report::{FixedPointIteration, UnloadFailure, UnloadReport, Unloaded};
