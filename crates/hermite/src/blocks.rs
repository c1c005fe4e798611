//! Block-structured meshing: analytic maps of the unit cube, subdivided and glued into one mesh.
//!
//! Each block is a smooth map `Phi: [0,1]^3 -> R^3` with breakpoints per direction. Node positions
//! and the exact mixed derivatives of `Phi` at element corners (hyper-dual numbers,
//! [`crate::dual`]) give each element's local Hermite data; nodes of different blocks that
//! coincide are merged; [`crate::build`] then shares the derivatives.

use crate::MeshError;
use crate::build::{RawMesh, build_mesh};
use crate::dual::Dual8;
use crate::error::too_many_elements;
use crate::generate::MAX_ELEMENTS;
use crate::mesh::{BoundaryFace, ElementKind, Mesh};
use crate::quadrature::GaussLegendre;
use crate::topology::{LocalFace, edges, node_bits};
use nalgebra::Vector3;
use std::collections::{BTreeMap, HashMap, HashSet};

/// A smooth map of the unit cube, written on hyper-dual numbers so that its mixed derivatives are
/// exact. It must be orientation preserving (positive Jacobian).
pub trait BlockMap: Send + Sync {
    /// Position of block parameters `p` (each in `[0, 1]`).
    fn map(&self, p: [Dual8; 3]) -> [Dual8; 3];
}

impl<F: Fn([Dual8; 3]) -> [Dual8; 3] + Send + Sync> BlockMap for F {
    fn map(&self, p: [Dual8; 3]) -> [Dual8; 3] {
        self(p)
    }
}

/// One block: a map and the element breakpoints in each parameter direction (increasing, from 0
/// to 1).
pub struct Block {
    /// The map.
    pub map: Box<dyn BlockMap>,
    /// Breakpoints per direction.
    pub breaks: [Vec<f64>; 3],
}

impl Block {
    /// A block with `n[a]` uniform elements per direction.
    pub fn uniform(map: Box<dyn BlockMap>, n: [usize; 3]) -> Self {
        let b = |m: usize| (0..=m).map(|i| i as f64 / m as f64).collect();
        Self {
            map,
            breaks: [b(n[0]), b(n[1]), b(n[2])],
        }
    }

    fn derivs(&self, p: [f64; 3]) -> [Vector3<f64>; 8] {
        let x = self.map.map([
            Dual8::variable(p[0], 0),
            Dual8::variable(p[1], 1),
            Dual8::variable(p[2], 2),
        ]);
        let mut out = [Vector3::zeros(); 8];
        for (m, o) in out.iter_mut().enumerate() {
            *o = Vector3::new(x[0].0[m], x[1].0[m], x[2].0[m]);
        }
        out
    }
}

/// Classifies a boundary face from its corner positions and centre: returns the face set name.
pub type FaceClassifier<'a> = &'a dyn Fn(&[Vector3<f64>; 4], &Vector3<f64>) -> String;

/// Mesh a list of blocks. Coincident nodes (within `1e-9` of the model size) are merged.
///
/// More than [`MAX_ELEMENTS`] elements in all is an [`MeshError::InvalidParameter`] naming
/// `elements`, returned before anything is allocated.
pub fn mesh_blocks(
    kind: ElementKind,
    blocks: &[Block],
    classify: FaceClassifier<'_>,
) -> Result<Mesh, MeshError> {
    let n_elements = blocks.iter().fold(0usize, |total, b| {
        let n = b.breaks.each_ref().map(|br| br.len().saturating_sub(1));
        total.saturating_add(n[0].saturating_mul(n[1]).saturating_mul(n[2]))
    });
    if n_elements > MAX_ELEMENTS {
        return Err(too_many_elements("elements", n_elements));
    }
    let gl = GaussLegendre::new(8)?;
    let mut positions: Vec<Vector3<f64>> = Vec::new();
    let mut elements: Vec<[usize; 8]> = Vec::new();
    let mut xi_coefficients: Vec<[Vector3<f64>; 64]> = Vec::new();
    let mut edge_lengths: Vec<[f64; 12]> = Vec::new();
    let mut elem_block: Vec<(usize, [usize; 3])> = Vec::new();

    // model size for the merge tolerance
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for b in blocks {
        for &u in &[0.0, 1.0] {
            for &v in &[0.0, 1.0] {
                for &w in &[0.0, 1.0] {
                    let x = b.derivs([u, v, w])[0];
                    if !x.iter().all(|c| c.is_finite()) {
                        return Err(MeshError::Topology("block map is not finite".into()));
                    }
                    lo = lo.inf(&x);
                    hi = hi.sup(&x);
                }
            }
        }
    }
    let tol = 1e-9 * (hi - lo).norm().max(f64::MIN_POSITIVE);
    let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    let mut find_or_add = |x: Vector3<f64>, positions: &mut Vec<Vector3<f64>>| -> usize {
        let key = [
            (x[0] / tol / 4.0).floor() as i64,
            (x[1] / tol / 4.0).floor() as i64,
            (x[2] / tol / 4.0).floor() as i64,
        ];
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(v) = grid.get(&[key[0] + dx, key[1] + dy, key[2] + dz]) {
                        for &n in v {
                            if (positions[n] - x).norm() <= tol {
                                return n;
                            }
                        }
                    }
                }
            }
        }
        positions.push(x);
        grid.entry(key).or_default().push(positions.len() - 1);
        positions.len() - 1
    };

    for (bi, b) in blocks.iter().enumerate() {
        for a in 0..3 {
            let br = &b.breaks[a];
            if br.len() < 2
                || br[0] != 0.0
                || *br.last().unwrap() != 1.0
                || br
                    .windows(2)
                    .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
            {
                return Err(MeshError::Topology(format!(
                    "block {bi}: breakpoints along direction {a} must increase from 0 to 1"
                )));
            }
        }
        let n = [
            b.breaks[0].len() - 1,
            b.breaks[1].len() - 1,
            b.breaks[2].len() - 1,
        ];
        // evaluate all grid nodes once
        let idx = |i: usize, j: usize, l: usize| i + (n[0] + 1) * (j + (n[1] + 1) * l);
        // at most 8 MAX_ELEMENTS (n[0] n[1] n[2] <= MAX_ELEMENTS, checked above)
        let n_nodes = (n[0] + 1)
            .checked_mul(n[1] + 1)
            .and_then(|m| m.checked_mul(n[2] + 1))
            .ok_or_else(|| MeshError::Topology(format!("block {bi}: too many nodes")))?;
        let mut node_d = vec![[Vector3::zeros(); 8]; n_nodes];
        let mut node_id = vec![0usize; node_d.len()];
        for l in 0..=n[2] {
            for j in 0..=n[1] {
                for i in 0..=n[0] {
                    let p = [b.breaks[0][i], b.breaks[1][j], b.breaks[2][l]];
                    let d = b.derivs(p);
                    node_id[idx(i, j, l)] = find_or_add(d[0], &mut positions);
                    node_d[idx(i, j, l)] = d;
                }
            }
        }
        for l in 0..n[2] {
            for j in 0..n[1] {
                for i in 0..n[0] {
                    let cell = [i, j, l];
                    let delta: [f64; 3] =
                        std::array::from_fn(|a| b.breaks[a][cell[a] + 1] - b.breaks[a][cell[a]]);
                    let mut el = [0usize; 8];
                    let mut coef = [Vector3::zeros(); 64];
                    for k in 0..8 {
                        let bits = node_bits(k);
                        let g = idx(i + bits[0], j + bits[1], l + bits[2]);
                        el[k] = node_id[g];
                        for m in 0..8 {
                            let mut s = 1.0;
                            for a in 0..3 {
                                if (m >> a) & 1 == 1 {
                                    s *= delta[a];
                                }
                            }
                            coef[k * 8 + m] = node_d[g][m] * s;
                        }
                    }
                    let mut lens = [0.0; 12];
                    for (ei, (a, k)) in edges().enumerate() {
                        let bits = node_bits(k);
                        let p0: [f64; 3] = std::array::from_fn(|c| b.breaks[c][cell[c] + bits[c]]);
                        let mut len = 0.0;
                        for (t, w) in gl.points.iter().zip(&gl.weights) {
                            let mut p = p0;
                            p[a] += t * delta[a];
                            len += w * b.derivs(p)[1 << a].norm() * delta[a];
                        }
                        lens[ei] = len;
                    }
                    elements.push(el);
                    xi_coefficients.push(coef);
                    edge_lengths.push(lens);
                    elem_block.push((bi, cell));
                }
            }
        }
    }

    // boundary faces
    let mut count: HashMap<[usize; 4], usize> = HashMap::new();
    for el in &elements {
        for f in LocalFace::ALL {
            let mut key = f.nodes().map(|k| el[k]);
            key.sort_unstable();
            *count.entry(key).or_default() += 1;
        }
    }
    let mut face_sets: BTreeMap<String, Vec<BoundaryFace>> = BTreeMap::new();
    for (e, el) in elements.iter().enumerate() {
        for f in LocalFace::ALL {
            let mut key = f.nodes().map(|k| el[k]);
            key.sort_unstable();
            if count[&key] == 1 {
                let corners = f.nodes().map(|k| positions[el[k]]);
                let (bi, cell) = elem_block[e];
                let b = &blocks[bi];
                let mid = f.xi([0.5, 0.5]);
                let p: [f64; 3] = std::array::from_fn(|a| {
                    let (x0, x1) = (b.breaks[a][cell[a]], b.breaks[a][cell[a] + 1]);
                    x0 + mid[a] * (x1 - x0)
                });
                let centre = b.derivs(p)[0];
                face_sets
                    .entry(classify(&corners, &centre))
                    .or_default()
                    .push(BoundaryFace {
                        element: e,
                        face: f,
                    });
            }
        }
    }

    build_mesh(
        kind,
        RawMesh {
            n_nodes: positions.len(),
            elements,
            xi_coefficients,
            edge_lengths,
            creases: HashSet::new(),
            face_sets,
        },
    )
}
