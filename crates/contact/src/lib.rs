//! # mamma-contact
//!
//! Rigid compression plates in frictional contact with the skin: augmented-Lagrangian normal
//! contact and Coulomb friction (Alart-Curnier, Uzawa updates of both multipliers, Anderson
//! mixed between the passes after a converged Newton solve) at the
//! Bernstein control net of the contact faces (or at Gauss points), a parry3d broad phase, and
//! per-plate reports (force, contact, stick and slip areas, slip, penetration checked on a dense
//! grid of the surface) and a traction sampling API for output. It plugs into the mechanics
//! solver as a [`mamma_mechanics::Contribution`]; a scene without plates creates no
//! [`ContactSet`] and does no contact work at all.
//!
//! Sign convention: a plate's normal points from the plate into the body; the gap
//! `g = n . (x - p)` is negative for penetration. See [`plate`], [`points`], [`contact`].

pub mod contact;
pub mod error;
mod law;
pub mod plate;
pub mod points;
mod supports;

pub use contact::{
    AugmentationStats, ContactPoint, ContactSet, ContactSettings, PlateReport, PointSample,
    SurfaceTraction,
};
pub use error::ContactError;
/// The multiplier acceleration of [`ContactSettings::acceleration`].
pub use mamma_mechanics::fixed_point::Acceleration;
pub use plate::{Plate, PlateSpec};
pub use points::{CHECK_GRID, ContactRule, PointStatus};
