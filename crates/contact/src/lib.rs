//! # mamma-contact
//!
//! Rigid compression plates in frictional contact with the skin: penalty with augmented-Lagrangian
//! (Uzawa) updates at skin Gauss points, Coulomb friction by a return map, a parry3d broad phase,
//! and per-plate reports (force, contact area, penetration, contact pressure). It plugs into the
//! mechanics solver as a [`mamma_mechanics::Contribution`]; a scene without plates creates no
//! [`ContactSet`] and does no contact work at all.
//!
//! Sign convention: a plate's normal points from the plate into the body; the gap
//! `g = n . (x - p)` is negative for penetration. See [`plate`] and [`contact`].

pub mod contact;
pub mod error;
pub mod plate;

pub use contact::{ContactPoint, ContactSet, ContactSettings, PlateReport};
pub use error::ContactError;
pub use plate::{Plate, PlateSpec};
