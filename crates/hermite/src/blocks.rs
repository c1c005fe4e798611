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

/// Merges coincident points (within a tolerance) on a hash grid.
struct NodeMerger {
    tol: f64,
    grid: HashMap<[i64; 3], Vec<usize>>,
    positions: Vec<Vector3<f64>>,
}

impl NodeMerger {
    fn new(tol: f64) -> Self {
        Self {
            tol,
            grid: HashMap::new(),
            positions: Vec::new(),
        }
    }

    /// The node at `x` (an existing one within the tolerance, or a new one).
    fn find_or_add(&mut self, x: Vector3<f64>) -> usize {
        let cell = |c: f64| (c / self.tol / 4.0).floor() as i64;
        let key = [cell(x[0]), cell(x[1]), cell(x[2])];
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(v) = self.grid.get(&[key[0] + dx, key[1] + dy, key[2] + dz]) {
                        if let Some(&n) = v
                            .iter()
                            .find(|&&n| (self.positions[n] - x).norm() <= self.tol)
                        {
                            return n;
                        }
                    }
                }
            }
        }
        self.positions.push(x);
        let n = self.positions.len() - 1;
        self.grid.entry(key).or_default().push(n);
        n
    }
}

/// Elements of all blocks before the dofs are shared: connectivity, local Hermite data, edge
/// arc lengths and the (block, cell) each element comes from.
#[derive(Default)]
struct BlockElements {
    elements: Vec<[usize; 8]>,
    xi_coefficients: Vec<[Vector3<f64>; 64]>,
    edge_lengths: Vec<[f64; 12]>,
    elem_block: Vec<(usize, [usize; 3])>,
}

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
    let mut merger = NodeMerger::new(merge_tolerance(blocks)?);
    let mut out = BlockElements::default();
    for (bi, b) in blocks.iter().enumerate() {
        check_breaks(bi, b)?;
        mesh_block(bi, b, &gl, &mut merger, &mut out)?;
    }
    let positions = merger.positions;
    let face_sets = classify_boundary(blocks, &out, &positions, classify);
    build_mesh(
        kind,
        RawMesh {
            n_nodes: positions.len(),
            elements: out.elements,
            xi_coefficients: out.xi_coefficients,
            edge_lengths: out.edge_lengths,
            creases: HashSet::new(),
            face_sets,
        },
    )
}

/// `1e-9` of the diagonal of the blocks' corners' bounding box.
fn merge_tolerance(blocks: &[Block]) -> Result<f64, MeshError> {
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for b in blocks {
        for k in 0..8 {
            let x = b.derivs(node_bits(k).map(|v| v as f64))[0];
            if !x.iter().all(|c| c.is_finite()) {
                return Err(MeshError::Topology("block map is not finite".into()));
            }
            lo = lo.inf(&x);
            hi = hi.sup(&x);
        }
    }
    Ok(1e-9 * (hi - lo).norm().max(f64::MIN_POSITIVE))
}

fn check_breaks(bi: usize, b: &Block) -> Result<(), MeshError> {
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
    Ok(())
}

/// The elements of one block: grid nodes evaluated once, merged, then per cell the local
/// `xi`-derivatives (the parameter derivatives times the cell sizes) and the edge arc lengths.
fn mesh_block(
    bi: usize,
    b: &Block,
    gl: &GaussLegendre,
    merger: &mut NodeMerger,
    out: &mut BlockElements,
) -> Result<(), MeshError> {
    let n = [0, 1, 2].map(|a| b.breaks[a].len() - 1);
    let idx = |i: usize, j: usize, l: usize| i + (n[0] + 1) * (j + (n[1] + 1) * l);
    // at most 8 MAX_ELEMENTS (n[0] n[1] n[2] <= MAX_ELEMENTS, checked by the caller)
    let n_nodes = (n[0] + 1)
        .checked_mul(n[1] + 1)
        .and_then(|m| m.checked_mul(n[2] + 1))
        .ok_or_else(|| MeshError::Topology(format!("block {bi}: too many nodes")))?;
    let mut node_d = vec![[Vector3::zeros(); 8]; n_nodes];
    let mut node_id = vec![0usize; n_nodes];
    for l in 0..=n[2] {
        for j in 0..=n[1] {
            for i in 0..=n[0] {
                let d = b.derivs([b.breaks[0][i], b.breaks[1][j], b.breaks[2][l]]);
                node_id[idx(i, j, l)] = merger.find_or_add(d[0]);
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
                        let s: f64 = (0..3)
                            .filter(|a| (m >> a) & 1 == 1)
                            .map(|a| delta[a])
                            .product();
                        coef[k * 8 + m] = node_d[g][m] * s;
                    }
                }
                out.elements.push(el);
                out.xi_coefficients.push(coef);
                out.edge_lengths.push(cell_edge_lengths(b, gl, cell, delta));
                out.elem_block.push((bi, cell));
            }
        }
    }
    Ok(())
}

/// Arc lengths of the 12 edges of a block cell (Gauss-Legendre along each edge).
fn cell_edge_lengths(
    b: &Block,
    gl: &GaussLegendre,
    cell: [usize; 3],
    delta: [f64; 3],
) -> [f64; 12] {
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
    lens
}

/// The boundary faces (faces of one element only), named by the classifier from their corners
/// and the block map's value at their centre.
fn classify_boundary(
    blocks: &[Block],
    els: &BlockElements,
    positions: &[Vector3<f64>],
    classify: FaceClassifier<'_>,
) -> BTreeMap<String, Vec<BoundaryFace>> {
    let mut count: HashMap<[usize; 4], usize> = HashMap::new();
    for el in &els.elements {
        for f in LocalFace::ALL {
            let mut key = f.nodes().map(|k| el[k]);
            key.sort_unstable();
            *count.entry(key).or_default() += 1;
        }
    }
    let mut face_sets: BTreeMap<String, Vec<BoundaryFace>> = BTreeMap::new();
    for (e, el) in els.elements.iter().enumerate() {
        for f in LocalFace::ALL {
            let mut key = f.nodes().map(|k| el[k]);
            key.sort_unstable();
            if count[&key] != 1 {
                continue;
            }
            let corners = f.nodes().map(|k| positions[el[k]]);
            let (bi, cell) = els.elem_block[e];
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
    face_sets
}
