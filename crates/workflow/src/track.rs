//! Material points tracked into a solved state, with the mirror copies of a part model (the
//! quarter phantom is mirrored through its symmetry planes into the whole breast).

use crate::error::WorkflowError;
use mamma_hermite::Mesh;
use mamma_tracking::{Configuration, InverseMap, map_point};
use nalgebra::Vector3;

pub use mamma_tracking::mirrors_of;

/// Deformed positions of material points (mirrored copies included), `None` outside.
pub fn track(
    mesh: &Mesh,
    x: &[Vector3<f64>],
    points: &[[f64; 3]],
) -> Result<Vec<Option<Vector3<f64>>>, WorkflowError> {
    let map = InverseMap::new(mirrored(Configuration::reference(mesh))?)?;
    let deformed = mirrored(Configuration::new(mesh, x)?)?;
    Ok(points
        .iter()
        .map(|p| map_point(&map, &deformed, &Vector3::from(*p)))
        .collect::<Result<_, _>>()?)
}

/// A configuration with the mirror copies of its mesh's symmetry planes ([`mirrors_of`]).
pub fn mirrored(config: Configuration<'_>) -> Result<Configuration<'_>, WorkflowError> {
    let mirrors = mirrors_of(config.mesh);
    Ok(config.with_mirrors(mirrors)?)
}
