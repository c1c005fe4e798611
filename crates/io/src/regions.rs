//! The tissue (material region) of every VTU cell, so that ParaView can colour a result by
//! tissue (`mamma_mechanics::Problem::with_regions`).
//!
//! Two cell arrays, both holding tissue indices (`0` = the default material, `k` = the `k`-th
//! named material, as in `Problem::tissues().names()`):
//!
//! * `tissue`: per sub-cell, the tissue at the sub-cell's centre, classified from its reference
//!   position by the same rules as the Gauss points (`Problem::tissue_at`); a region boundary
//!   inside an element shows to within one sub-cell;
//! * `element_tissue`: per element (copied to its sub-cells), the tissue of the majority of the
//!   element's Gauss points (ties: the lower index), i.e. what the element's integrals mostly see.

use crate::vtu::{SampledMesh, VtuError};
use mamma_mechanics::Problem;

/// The name of the per-sub-cell tissue array.
pub const TISSUE_ARRAY: &str = "tissue";
/// The name of the per-element (majority of Gauss points) tissue array.
pub const ELEMENT_TISSUE_ARRAY: &str = "element_tissue";

/// The tissue of the majority of each element's Gauss points (ties: the lower index).
pub fn element_tissues(problem: &Problem) -> Vec<usize> {
    let Some(t) = problem.tissues() else {
        return vec![0; problem.mesh.n_elements()];
    };
    let points = t.point_tissues();
    let n = t.names().len();
    (0..problem.mesh.n_elements())
        .map(|e| {
            let mut count = vec![0usize; n];
            for g in 0..points.points_per_element {
                count[points.at(e, g)] += 1;
            }
            // the first maximum: max_by_key returns the last one, so search in reverse
            (0..n).rev().max_by_key(|&k| count[k]).unwrap_or(0)
        })
        .collect()
}

/// Attach [`TISSUE_ARRAY`] and [`ELEMENT_TISSUE_ARRAY`] to a grid made by
/// [`crate::vtu::sample_mesh`] with `n` sub-cells per element edge; nothing for a problem
/// without regions.
///
/// # Errors
/// [`VtuError::NoElementMap`] for a grid not made by `sample_mesh`;
/// [`VtuError::LengthMismatch`] when the grid does not hold `n^3` cells per element;
/// [`VtuError::InvalidSubdivision`] for `n = 0`.
pub fn add_tissue_data(
    grid: &mut SampledMesh,
    problem: &Problem,
    n: usize,
) -> Result<(), VtuError> {
    if problem.tissues().is_none() {
        return Ok(());
    }
    let elements = grid.cell_elements().ok_or(VtuError::NoElementMap)?.to_vec();
    if n == 0 {
        return Err(VtuError::InvalidSubdivision);
    }
    let per_element = n * n * n;
    let expected = per_element * problem.mesh.n_elements();
    if elements.len() != expected {
        return Err(VtuError::LengthMismatch {
            location: crate::vtu::Location::Cell,
            name: TISSUE_ARRAY.into(),
            components: 1,
            count: expected,
            expected,
            got: elements.len(),
        });
    }
    let mut tissue = Vec::with_capacity(elements.len());
    let mut k = 0;
    for (c, &e) in elements.iter().enumerate() {
        k = if c > 0 && elements[c - 1] == e {
            k + 1
        } else {
            0
        };
        let (i, j, l) = (k % n, (k / n) % n, k / (n * n));
        let xi = [i, j, l].map(|a| (a as f64 + 0.5) / n as f64);
        tissue.push(problem.tissue_at(e, xi) as f64);
    }
    grid.add_cell_data(TISSUE_ARRAY, 1, tissue)?;
    let majority: Vec<f64> = element_tissues(problem)
        .into_iter()
        .map(|t| t as f64)
        .collect();
    grid.add_element_data(ELEMENT_TISSUE_ARRAY, 1, &majority)
}
