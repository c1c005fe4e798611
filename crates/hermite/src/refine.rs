//! Exact uniform h-refinement: every element is split in two along each `xi` direction.
//!
//! A cubic restricted to half its interval is still a cubic, so each child element takes the
//! parent's polynomial exactly: its local `xi`-derivatives at its corners are the parent's,
//! times `1/2` per differentiated direction. New nodes (edge midpoints, face and element centres)
//! receive nodal data from these; derivatives are shared exactly where the parent shared them:
//! child faces lying on a parent face that was not smooth (C0 only, next to an extraordinary node)
//! are creases of the child mesh. The refined mesh therefore reproduces the parent geometry (and
//! any parent field, via [`Mesh::refine_field`]) to rounding.

use crate::MeshError;
use crate::build::{RawMesh, build_mesh};
use crate::mesh::{BoundaryFace, Mesh};
use crate::quadrature::GaussLegendre;
use crate::topology::{LocalFace, edges, node_bits};
use nalgebra::Vector3;
use std::collections::{BTreeMap, HashMap, HashSet};

impl Mesh {
    /// Split every element into 2 x 2 x 2 children. Child `8 e + o` of element `e` occupies the
    /// octant `o = o1 + 2 o2 + 4 o3` of the parent's reference cube.
    pub fn refine(&self) -> Result<Mesh, MeshError> {
        let raw = self.refined_raw(&self.geometry)?;
        build_mesh(self.kind, raw)
    }

    /// Transfer a vector field of this mesh onto `refined = self.refine()` exactly (for Hermite
    /// and Lagrange alike): the child dofs are taken from the parent polynomial.
    pub fn refine_field(
        &self,
        refined: &Mesh,
        field: &[Vector3<f64>],
    ) -> Result<Vec<Vector3<f64>>, MeshError> {
        let raw = self.refined_raw(field)?;
        let nd = self.kind.derivs_per_node();
        let mut out = vec![Vector3::zeros(); refined.n_dofs()];
        let mut seen = vec![false; refined.n_dofs()];
        for (c, coef) in raw.xi_coefficients.iter().enumerate() {
            let dofs = refined.element_dofs(c);
            let w = refined.element_weights(c);
            for k in 0..8 {
                for d in 0..nd {
                    let f = k * nd + d;
                    let g = dofs[f] as usize;
                    if !seen[g] {
                        out[g] = coef[k * 8 + d] / w[f];
                        seen[g] = true;
                    }
                }
            }
        }
        Ok(out)
    }

    fn refined_raw(&self, field: &[Vector3<f64>]) -> Result<RawMesh, MeshError> {
        let gl = GaussLegendre::new(8)?;
        let mut key_to_node: HashMap<Vec<usize>, usize> = HashMap::new();
        let mut n_nodes = 0usize;
        let mut smooth: HashMap<(usize, LocalFace), bool> = HashMap::new();
        for f in &self.interior_faces {
            smooth.insert(f.a, f.smooth);
            smooth.insert(f.b, f.smooth);
        }
        let ne = self.n_elements();
        let mut elements = Vec::with_capacity(8 * ne);
        let mut xi_coefficients = Vec::with_capacity(8 * ne);
        let mut edge_lengths = Vec::with_capacity(8 * ne);
        let mut creases = HashSet::new();
        for (e, el) in self.elements.iter().enumerate() {
            for o in 0..8 {
                let ob = node_bits(o);
                let mut cel = [0usize; 8];
                let mut coef = [Vector3::zeros(); 64];
                for k in 0..8 {
                    let kb = node_bits(k);
                    let q: [usize; 3] = std::array::from_fn(|a| ob[a] + kb[a]);
                    // parent corners spanned by q (q = 1 means both ends)
                    let mut key: Vec<usize> = (0..8)
                        .filter(|&p| {
                            let pb = node_bits(p);
                            (0..3).all(|a| q[a] == 1 || pb[a] * 2 == q[a])
                        })
                        .map(|p| el[p])
                        .collect();
                    key.sort_unstable();
                    let node = *key_to_node.entry(key).or_insert_with(|| {
                        n_nodes += 1;
                        n_nodes - 1
                    });
                    cel[k] = node;
                    let xi = q.map(|v| v as f64 / 2.0);
                    let md = self.mixed_derivatives(field, e, xi);
                    for (m, v) in md.iter().enumerate() {
                        coef[k * 8 + m] = v * 0.5f64.powi(m.count_ones() as i32);
                    }
                }
                let mut lens = [0.0; 12];
                for (i, (a, k)) in edges().enumerate() {
                    let kb = node_bits(k);
                    let mut len = 0.0;
                    for (t, w) in gl.points.iter().zip(&gl.weights) {
                        let mut xi: [f64; 3] =
                            std::array::from_fn(|c| (ob[c] + kb[c]) as f64 / 2.0);
                        xi[a] += t / 2.0;
                        let j = self.eval_with_jacobian(field, e, xi).1;
                        len += w * j.column(a).norm() / 2.0;
                    }
                    lens[i] = len;
                }
                let c = elements.len();
                for f in LocalFace::ALL {
                    if ob[f.axis] == f.side && smooth.get(&(e, f)) == Some(&false) {
                        creases.insert((c, f));
                    }
                }
                elements.push(cel);
                xi_coefficients.push(coef);
                edge_lengths.push(lens);
            }
        }
        let mut face_sets: BTreeMap<String, Vec<BoundaryFace>> = BTreeMap::new();
        for (name, faces) in &self.face_sets {
            let mut v = Vec::with_capacity(4 * faces.len());
            for bf in faces {
                for o in 0..8 {
                    if node_bits(o)[bf.face.axis] == bf.face.side {
                        v.push(BoundaryFace {
                            element: 8 * bf.element + o,
                            face: bf.face,
                        });
                    }
                }
            }
            v.sort_unstable();
            face_sets.insert(name.clone(), v);
        }
        Ok(RawMesh {
            n_nodes,
            elements,
            xi_coefficients,
            edge_lengths,
            creases,
            face_sets,
        })
    }
}
