//! Setup check: the supports against the plates. A node of the contact surfaces whose
//! displacement along a plate's normal is prescribed (a fixed face set, a symmetry plane normal to
//! the plate, a prescribed displacement) cannot be pushed by that plate. If its prescribed final
//! position lies behind the plate's final position, no solution meets the contact constraint
//! there: the solver would drive the penalty up to `penalty_growth` and stop with the whole
//! overlap as penetration and a meaningless force. (Seen with a fixed chest wall under an
//! unbounded ML plate: 15 mm of penetration and 33 kN, `docs/trade.md`.) This is a setup error
//! that names the plate, the node and the overlap.

use crate::error::ContactError;
use crate::plate::Plate;
use mamma_hermite::BoundaryFace;
use mamma_mechanics::{DofLayout, Problem};
use nalgebra::Vector3;
use std::collections::BTreeSet;

/// Relative size of a normal component below which the plate does not move a node along it.
const NORMAL_COMPONENT_EPS: f64 = 1e-12;

/// The contact-surface node that the supports hold deepest behind a plate's final position, as an
/// error when it is deeper than `tolerance` \[m\].
pub(crate) fn check_supports(
    problem: &Problem,
    faces: &[BoundaryFace],
    plates: &[Plate],
    tolerance: f64,
) -> Result<(), ContactError> {
    let mesh = &problem.mesh;
    let layout = DofLayout::new(problem).map_err(|e| ContactError::Supports(Box::new(e)))?;
    let nodes: BTreeSet<usize> = mesh
        .trace_dofs_of(faces)
        .into_iter()
        .filter(|&g| mesh.dofs()[g].order == 0)
        .collect();
    for plate in plates {
        let deepest = nodes
            .iter()
            .filter_map(|&g| {
                let x = held_position(&layout, mesh.geometry()[g], g, &plate.n)?;
                plate.covers(&x, 1.0).then(|| (g, -plate.gap(&x, 1.0)))
            })
            .max_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((g, overlap)) = deepest.filter(|&(_, o)| o > tolerance) {
            return Err(ContactError::HeldBehindPlate {
                plate: plate.name.clone(),
                node: mesh.dofs()[g].node,
                overlap,
            });
        }
    }
    Ok(())
}

/// The final position of the node with value dof `g` (reference position `x0`) if every
/// displacement component along `n` is prescribed, else `None`.
fn held_position(
    layout: &DofLayout,
    x0: Vector3<f64>,
    g: usize,
    n: &Vector3<f64>,
) -> Option<Vector3<f64>> {
    let mut x = x0;
    for c in 0..3 {
        if n[c].abs() <= NORMAL_COMPONENT_EPS {
            continue;
        }
        x[c] += *layout.prescribed.get(&(3 * g + c))?;
    }
    Some(x)
}
