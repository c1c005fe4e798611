//! Turning element-local geometry (xi-derivatives at element corners) into a mesh with shared
//! nodal dofs: derivative labelling, arithmetic-mean scale factors, and the element dof map.
//!
//! # Derivative labels and versions
//!
//! A tricubic Hermite node carries derivatives along the grid lines that pass through it. At a
//! *regular* node (8 elements around an interior node, 4 on a boundary face, ...) three grid lines
//! pass through, every element sees the same three, and the 8 parameters are shared by all the
//! elements: the field is C1 there. At an *extraordinary* node of a block-structured mesh (an
//! O-grid edge where 3 or 5 elements meet around an edge) more than three grid lines pass through
//! and no consistent choice exists; there each element keeps its own derivative along the lines that
//! are not shared (a derivative *version*, in OpenCMISS's terms), so the field is C0 but not C1
//! across the faces that touch the extraordinary node.
//!
//! The labelling is purely topological and works on any hexahedral mesh. At a node, each element
//! axis through the node is an *item*. Items are united (with their relative orientation) when
//! 1. they run along the same element edge (always: needed for C0), and
//! 2. they continue each other straight through a shared face (the face-normal axes of the two
//!    elements), provided the face is not a declared crease and the union keeps the three axes
//!    of every element at the node in three different classes.
//!
//! Every class is a *label*; a derivative parameter is identified by its node and its set of
//! labels (`d/ds1` one label, `d2/ds1ds2` two, ...).
//!
//! # Scale factors
//!
//! Nodal derivatives are with respect to arc length. For label `L` at node `n` the scale factor
//! `s(n, L)` is the arithmetic mean of the arc lengths of the element edges along `L` that meet at
//! `n` (OpenCMISS's default "arithmetic mean" scaling). Element `xi`-derivatives are
//! `d/dxi_a = sign * s(n, L(a)) d/ds_L`, cross derivatives carry the product of the factors. Since
//! the factor belongs to the node and label, both elements of a smooth face use the same one, and
//! the parametric C1 continuity of the geometry and of every field holds across elements of
//! different sizes.

use crate::MeshError;
use crate::mesh::{BoundaryFace, DofInfo, ElementKind, InteriorFace, Mesh};
use crate::topology::{LocalFace, edges, node_bits};
use nalgebra::Vector3;
use std::collections::{BTreeMap, HashMap, HashSet};

/// Element-local description of a hexahedral mesh, the input of [`build_mesh`].
pub(crate) struct RawMesh {
    /// Number of nodes.
    pub n_nodes: usize,
    /// Element connectivity, local node order `i + 2j + 4l`.
    pub elements: Vec<[usize; 8]>,
    /// For each element and local function `k * 8 + d`: the `xi`-derivative `d` of the
    /// geometry at local node `k` (only `d = 0` is used for Lagrange meshes).
    pub xi_coefficients: Vec<[Vector3<f64>; 64]>,
    /// For each element, the arc lengths of its 12 edges in the order of [`edges`].
    pub edge_lengths: Vec<[f64; 12]>,
    /// Faces `(element, face)` across which derivatives must not be shared (inherited creases).
    pub creases: HashSet<(usize, LocalFace)>,
    /// Boundary face sets.
    pub face_sets: BTreeMap<String, Vec<BoundaryFace>>,
}

/// An element axis at a node: (element, local node, axis).
type Item = (usize, usize, usize);

/// Union-find with orientation parity.
#[derive(Clone)]
struct SignedUnionFind {
    parent: Vec<usize>,
    parity: Vec<i8>, // orientation of item relative to its parent
}

impl SignedUnionFind {
    fn new(n: usize) -> Self {
        Self {
            parent: (0..n).collect(),
            parity: vec![1; n],
        }
    }
    fn find(&self, mut i: usize) -> (usize, i8) {
        let mut p = 1i8;
        while self.parent[i] != i {
            p *= self.parity[i];
            i = self.parent[i];
        }
        (i, p)
    }
    /// Unite `i` and `j` with `orient(i) = rel * orient(j)`. Returns false on a parity conflict.
    fn union(&mut self, i: usize, j: usize, rel: i8) -> bool {
        let (ri, pi) = self.find(i);
        let (rj, pj) = self.find(j);
        if ri == rj {
            return pi * pj == rel;
        }
        // orient(i) = pi * orient(ri), orient(j) = pj * orient(rj)
        // want pi o(ri) = rel pj o(rj)  => o(ri) = pi rel pj o(rj)
        self.parent[ri] = rj;
        self.parity[ri] = pi * rel * pj;
        true
    }
}

/// A pair of element faces that share their four nodes.
type FacePair = ((usize, LocalFace), (usize, LocalFace));

/// Per element, local node and axis: the label and the orientation sign of the item.
struct Labels {
    label: Vec<[[u8; 3]; 8]>,
    sign: Vec<[[i8; 3]; 8]>,
    /// per node: the scale factor of each label
    scale: Vec<Vec<f64>>,
}

/// The dof numbering: per element function the global dof and the weight.
struct DofMap {
    dofs: Vec<DofInfo>,
    elem_dofs: Vec<u32>,
    elem_weights: Vec<f64>,
    node_value_dof: Vec<usize>,
}

/// Build the mesh: labels, scale factors, dofs, geometry, face adjacency.
pub(crate) fn build_mesh(kind: ElementKind, raw: RawMesh) -> Result<Mesh, MeshError> {
    check_elements(&raw)?;
    let interior = face_adjacency(&raw.elements)?;
    let labels = if kind == ElementKind::Hermite {
        label_nodes(&raw, &interior)?
    } else {
        Labels {
            label: vec![[[0u8; 3]; 8]; raw.elements.len()],
            sign: vec![[[1i8; 3]; 8]; raw.elements.len()],
            scale: vec![Vec::new(); raw.n_nodes],
        }
    };
    let map = number_dofs(kind, &raw, &labels)?;
    let geometry = average_geometry(kind, &raw, &map);
    let interior_faces = interior
        .iter()
        .map(|&((e1, f1), (e2, f2))| {
            let smooth = kind == ElementKind::Hermite
                && f1.nodes().iter().all(|&k1| {
                    let n = raw.elements[e1][k1];
                    let k2 = raw.elements[e2].iter().position(|&m| m == n).unwrap();
                    labels.label[e1][k1][f1.axis] == labels.label[e2][k2][f2.axis]
                });
            InteriorFace {
                a: (e1, f1),
                b: (e2, f2),
                smooth,
            }
        })
        .collect();
    Ok(Mesh {
        kind,
        n_nodes: raw.n_nodes,
        elements: raw.elements,
        dofs: map.dofs,
        elem_dofs: map.elem_dofs,
        elem_weights: map.elem_weights,
        node_value_dof: map.node_value_dof,
        geometry,
        interior_faces,
        face_sets: raw.face_sets,
    })
}

/// At least one element, eight distinct in-range nodes each.
fn check_elements(raw: &RawMesh) -> Result<(), MeshError> {
    if raw.elements.is_empty() {
        return Err(MeshError::Topology("mesh has no elements".into()));
    }
    for (e, el) in raw.elements.iter().enumerate() {
        let set: HashSet<_> = el.iter().collect();
        if set.len() != 8 || el.iter().any(|&n| n >= raw.n_nodes) {
            return Err(MeshError::Topology(format!(
                "element {e} has repeated or out-of-range nodes {el:?}"
            )));
        }
    }
    Ok(())
}

/// The interior faces (pairs of element faces with the same nodes), sorted; a face shared by
/// more than two elements is an error.
pub(crate) fn face_adjacency(elements: &[[usize; 8]]) -> Result<Vec<FacePair>, MeshError> {
    let mut face_map: HashMap<[usize; 4], Vec<(usize, LocalFace)>> = HashMap::new();
    for (e, el) in elements.iter().enumerate() {
        for f in LocalFace::ALL {
            let mut key = f.nodes().map(|k| el[k]);
            key.sort_unstable();
            face_map.entry(key).or_default().push((e, f));
        }
    }
    let mut interior: Vec<FacePair> = Vec::new();
    for (key, v) in &face_map {
        match v.len() {
            1 => {}
            2 => interior.push((v[0], v[1])),
            _ => {
                return Err(MeshError::Topology(format!(
                    "face with nodes {key:?} is shared by {} elements",
                    v.len()
                )));
            }
        }
    }
    interior.sort_unstable_by_key(|(a, b)| (a.0, a.1, b.0, b.1));
    Ok(interior)
}

/// Labels, orientation signs and scale factors of every node (Hermite): the union-find of the
/// module documentation.
fn label_nodes(raw: &RawMesh, interior: &[FacePair]) -> Result<Labels, MeshError> {
    let n_elem = raw.elements.len();
    let mut node_elems: Vec<Vec<(usize, usize)>> = vec![Vec::new(); raw.n_nodes];
    for (e, el) in raw.elements.iter().enumerate() {
        for (k, &n) in el.iter().enumerate() {
            node_elems[n].push((e, k));
        }
    }
    // continuation candidates at each node: pairs of (elem, local node, axis)
    let mut continuations: Vec<Vec<(Item, Item)>> = vec![Vec::new(); raw.n_nodes];
    for &((e1, f1), (e2, f2)) in interior {
        if raw.creases.contains(&(e1, f1)) || raw.creases.contains(&(e2, f2)) {
            continue;
        }
        for k1 in f1.nodes() {
            let n = raw.elements[e1][k1];
            let k2 = raw.elements[e2]
                .iter()
                .position(|&m| m == n)
                .expect("shared face node");
            continuations[n].push(((e1, k1, f1.axis), (e2, k2, f2.axis)));
        }
    }
    // edge lengths keyed by sorted node pair
    let mut edge_len: HashMap<(usize, usize), f64> = HashMap::new();
    for (e, el) in raw.elements.iter().enumerate() {
        for (i, (a, k)) in edges().enumerate() {
            let (n0, n1) = (el[k], el[k | 1 << a]);
            edge_len
                .entry((n0.min(n1), n0.max(n1)))
                .or_insert(raw.edge_lengths[e][i]);
        }
    }
    let mut labels = Labels {
        label: vec![[[0u8; 3]; 8]; n_elem],
        sign: vec![[[1i8; 3]; 8]; n_elem],
        scale: vec![Vec::new(); raw.n_nodes],
    };
    for n in 0..raw.n_nodes {
        label_node(
            raw,
            n,
            &node_elems[n],
            &continuations[n],
            &edge_len,
            &mut labels,
        )?;
    }
    Ok(labels)
}

/// Label the element axes through node `n` and compute its scale factors.
fn label_node(
    raw: &RawMesh,
    n: usize,
    elems: &[(usize, usize)],
    continuations: &[(Item, Item)],
    edge_len: &HashMap<(usize, usize), f64>,
    labels: &mut Labels,
) -> Result<(), MeshError> {
    let items: Vec<Item> = elems
        .iter()
        .flat_map(|&(e, k)| (0..3).map(move |a| (e, k, a)))
        .collect();
    let index: HashMap<Item, usize> = items.iter().enumerate().map(|(i, &it)| (it, i)).collect();
    // direction sign: +1 if xi increases from n to the other edge node
    let sign = |(_, k, a): Item| -> i8 { if node_bits(k)[a] == 0 { 1 } else { -1 } };
    let other = |(e, k, a): Item| raw.elements[e][k ^ (1 << a)];
    let mut uf = SignedUnionFind::new(items.len());
    // rule 1: same edge
    let mut by_edge: HashMap<usize, usize> = HashMap::new();
    for (i, &it) in items.iter().enumerate() {
        let m = other(it);
        if let Some(&j) = by_edge.get(&m) {
            if !uf.union(i, j, sign(it) * sign(items[j])) {
                return Err(MeshError::Topology(format!(
                    "inconsistent edge orientation at node {n}"
                )));
            }
        } else {
            by_edge.insert(m, i);
        }
    }
    let consistent = |uf: &SignedUnionFind| {
        elems.iter().all(|&(e, k)| {
            let r: Vec<usize> = (0..3).map(|a| uf.find(index[&(e, k, a)]).0).collect();
            r[0] != r[1] && r[1] != r[2] && r[0] != r[2]
        })
    };
    if !consistent(&uf) {
        return Err(MeshError::Topology(format!(
            "element axes collapse onto one edge at node {n}"
        )));
    }
    // rule 2: straight continuation through smooth faces
    for &(i1, i2) in continuations {
        let (a, b) = (index[&i1], index[&i2]);
        let mut trial = uf.clone();
        if trial.union(a, b, -sign(i1) * sign(i2)) && consistent(&trial) {
            uf = trial;
        }
    }
    // classes -> labels
    let mut roots: Vec<usize> = Vec::new();
    for (i, &(e, k, a)) in items.iter().enumerate() {
        let (r, p) = uf.find(i);
        let l = match roots.iter().position(|&x| x == r) {
            Some(l) => l,
            None => {
                roots.push(r);
                roots.len() - 1
            }
        };
        if l >= 16 {
            return Err(MeshError::Topology(format!(
                "more than 16 derivative directions at node {n}"
            )));
        }
        labels.label[e][k][a] = l as u8;
        // orientation of the element axis relative to the label direction
        labels.sign[e][k][a] = p;
    }
    // scale factors: mean arc length of the distinct edges of each class
    let mut scale = vec![0.0; roots.len()];
    for (l, sc) in scale.iter_mut().enumerate() {
        let mut seen: Vec<usize> = Vec::new();
        let mut sum = 0.0;
        for &it in &items {
            let (e, k, a) = it;
            if labels.label[e][k][a] as usize != l {
                continue;
            }
            let m = other(it);
            if !seen.contains(&m) {
                seen.push(m);
                sum += edge_len[&(n.min(m), n.max(m))];
            }
        }
        *sc = sum / seen.len() as f64;
        if !(sc.is_finite() && *sc > 0.0) {
            return Err(MeshError::Topology(format!(
                "zero-length edge at node {n} (scale factor {sc})"
            )));
        }
    }
    labels.scale[n] = scale;
    Ok(())
}

/// Number the dofs: one per (node, label set), the weight of each element function.
fn number_dofs(kind: ElementKind, raw: &RawMesh, labels: &Labels) -> Result<DofMap, MeshError> {
    let n_elem = raw.elements.len();
    let nd = kind.derivs_per_node();
    let nf = 8 * nd;
    let mut dof_index: HashMap<(usize, u16), usize> = HashMap::new();
    let mut map = DofMap {
        dofs: Vec::new(),
        elem_dofs: vec![0u32; n_elem * nf],
        elem_weights: vec![0.0; n_elem * nf],
        node_value_dof: vec![usize::MAX; raw.n_nodes],
    };
    for (e, el) in raw.elements.iter().enumerate() {
        for (k, &n) in el.iter().enumerate() {
            for d in 0..nd {
                let mut mask = 0u16;
                let mut w = 1.0;
                for a in 0..3 {
                    if (d >> a) & 1 == 1 {
                        let l = labels.label[e][k][a];
                        mask |= 1 << l;
                        w *= labels.sign[e][k][a] as f64 * labels.scale[n][l as usize];
                    }
                }
                let next = map.dofs.len();
                let g = *dof_index.entry((n, mask)).or_insert_with(|| {
                    map.dofs.push(DofInfo {
                        node: n,
                        order: mask.count_ones() as u8,
                        labels: mask,
                    });
                    next
                });
                if d == 0 {
                    map.node_value_dof[n] = g;
                }
                map.elem_dofs[e * nf + k * nd + d] = g as u32;
                map.elem_weights[e * nf + k * nd + d] = w;
            }
        }
    }
    if let Some(n) = map.node_value_dof.iter().position(|&g| g == usize::MAX) {
        return Err(MeshError::Topology(format!(
            "node {n} belongs to no element"
        )));
    }
    Ok(map)
}

/// Each dof's geometry: the average of what the elements sharing it give.
fn average_geometry(kind: ElementKind, raw: &RawMesh, map: &DofMap) -> Vec<Vector3<f64>> {
    let nd = kind.derivs_per_node();
    let nf = 8 * nd;
    let mut geometry = vec![Vector3::zeros(); map.dofs.len()];
    let mut count = vec![0usize; map.dofs.len()];
    for e in 0..raw.elements.len() {
        for k in 0..8 {
            for d in 0..nd {
                let f = k * nd + d;
                let g = map.elem_dofs[e * nf + f] as usize;
                geometry[g] += raw.xi_coefficients[e][k * 8 + d] / map.elem_weights[e * nf + f];
                count[g] += 1;
            }
        }
    }
    for (x, c) in geometry.iter_mut().zip(&count) {
        *x /= *c as f64;
    }
    geometry
}
