//! Replacing the geometry of a mesh and recomputing its arc-length scale factors.
//!
//! The scale factor `s(n, L)` of label `L` at node `n` is the arithmetic mean of the arc lengths
//! of the element edges along `L` that meet at `n` (see [`crate::build`]). When the geometry
//! moves (a fit), the arc lengths change; [`Mesh::with_geometry_rescaled`] recomputes the factors from
//! the new geometry and rescales the derivative dofs so that every element's polynomial is
//! unchanged: element coefficient `w x dof` is kept, with `w' = w r` and `dof' = dof / r`,
//! `r = prod_a s'(n, L_a) / s(n, L_a)` over the differentiated directions of the dof. The
//! factor depends on the node and the label set only, so the dof structure (shared derivatives,
//! versions) and hence the continuity of every field are kept.

use crate::MeshError;
use crate::mesh::{ElementKind, Mesh};
use crate::quadrature::GaussLegendre;
use crate::topology::{edges, node_bits};
use nalgebra::Vector3;
use std::collections::HashMap;

/// Gauss points of the arc-length integral along an element edge (as the generators use).
const ARC_LENGTH_POINTS: usize = 8;

impl Mesh {
    /// This mesh with `geometry` (one coefficient per dof, in this mesh's scaling) as its
    /// reference geometry and the arc-length scale factors recomputed from it. The geometry
    /// itself is unchanged by the rescaling (to rounding). Errors on a field of the wrong
    /// length, a non-finite one, or an edge of zero length. [`Mesh::with_geometry`] keeps the
    /// scale factors instead (the dofs as given).
    pub fn with_geometry_rescaled(&self, geometry: Vec<Vector3<f64>>) -> Result<Mesh, MeshError> {
        if geometry.len() != self.n_dofs() {
            return Err(MeshError::Topology(format!(
                "the geometry has {} entries, the mesh {} dofs",
                geometry.len(),
                self.n_dofs()
            )));
        }
        if geometry.iter().any(|x| !x.iter().all(|c| c.is_finite())) {
            return Err(MeshError::Topology("the geometry is not finite".into()));
        }
        let mut out = self.clone();
        out.geometry = geometry;
        if self.kind == ElementKind::Lagrange {
            return Ok(out);
        }
        let ratio = out.scale_ratios()?;
        let nf = self.n_element_functions();
        let mut dof_ratio = vec![0.0; self.n_dofs()];
        for e in 0..self.n_elements() {
            for k in 0..8 {
                let n = self.elements[e][k];
                for d in 0..8 {
                    let r: f64 = (0..3)
                        .filter(|a| (d >> a) & 1 == 1)
                        .map(|a| ratio[&(n, self.label_bit(e, k, a))])
                        .product();
                    let f = e * nf + k * 8 + d;
                    out.elem_weights[f] = self.elem_weights[f] * r;
                    dof_ratio[self.elem_dofs[f] as usize] = r;
                }
            }
        }
        for (x, r) in out.geometry.iter_mut().zip(&dof_ratio) {
            *x /= *r;
        }
        Ok(out)
    }

    /// The label bit of element axis `a` at local node `k` of element `e` (Hermite).
    fn label_bit(&self, e: usize, k: usize, a: usize) -> u16 {
        let g = self.element_dofs(e)[k * 8 + (1 << a)] as usize;
        self.dofs[g].labels
    }

    /// For every (node, label bit): new scale factor (mean arc length in the current geometry)
    /// over the old one (the weight magnitude of the first derivative).
    fn scale_ratios(&self) -> Result<HashMap<(usize, u16), f64>, MeshError> {
        let gl = GaussLegendre::new(ARC_LENGTH_POINTS)?;
        // (node, label) -> (old factor, sum of new lengths, distinct other ends)
        let mut acc: HashMap<(usize, u16), (f64, f64, Vec<usize>)> = HashMap::new();
        for e in 0..self.n_elements() {
            for (a, k0) in edges() {
                let length = self.edge_arc_length(&gl, e, a, k0);
                for (k, other) in [(k0, k0 | 1 << a), (k0 | 1 << a, k0)] {
                    let n = self.elements[e][k];
                    let m = self.elements[e][other];
                    let old = self.element_weights(e)[k * 8 + (1 << a)].abs();
                    let entry =
                        acc.entry((n, self.label_bit(e, k, a)))
                            .or_insert((old, 0.0, Vec::new()));
                    if !entry.2.contains(&m) {
                        entry.2.push(m);
                        entry.1 += length;
                    }
                }
            }
        }
        acc.into_iter()
            .map(|((n, l), (old, sum, ends))| {
                let new = sum / ends.len() as f64;
                if new.is_finite() && new > 0.0 {
                    Ok(((n, l), new / old))
                } else {
                    Err(MeshError::Topology(format!(
                        "zero-length edge at node {n} after the geometry change"
                    )))
                }
            })
            .collect()
    }

    /// Arc length of the edge of element `e` along axis `a` from local node `k0`.
    fn edge_arc_length(&self, gl: &GaussLegendre, e: usize, a: usize, k0: usize) -> f64 {
        let bits = node_bits(k0);
        gl.points
            .iter()
            .zip(&gl.weights)
            .map(|(t, w)| {
                let mut xi = bits.map(|b| b as f64);
                xi[a] = *t;
                w * self.point_and_jacobian(e, xi).1.column(a).norm()
            })
            .sum()
    }
}
