//! Fill-reducing orderings of the mesh-node graph for the sparse `LDL^T` factorisation.
//!
//! The factorisation orders **nodes**, not unknowns: each node is expanded to its displacement
//! unknowns and then its pressure (`solver::node_block_ordering`), so the graphs here are small
//! (345 nodes at phantom level 2, 1090 at level 3) while the matrices are large (25 unknowns per
//! node). Three orderings of that graph:
//!
//! * [`crate::linsolve::amd_order`]: approximate minimum degree (faer);
//! * [`geometric_nested_dissection`]: coordinate bisection at the median with a one-sided
//!   vertex separator;
//! * [`multilevel_nested_dissection`]: nested dissection with METIS's multilevel graph
//!   bisection (`METIS_PartGraphRecursive`, 2 parts, fixed seed), the edge cut turned into a
//!   minimum vertex separator (a minimum vertex cover of the cut's bipartite graph, König's
//!   theorem), each part ordered recursively and the separator last.
//!
//! Subgraphs of at most `leaf` nodes are ordered by AMD. All three are deterministic.

use crate::MechanicsError;
use crate::dofs::{CONSTRAINED, DofLayout, PressureLayout};
use crate::linsolve::amd_order;
use crate::problem::{Ordering, Problem};
use mamma_hermite::Mesh;
use std::sync::Mutex;

/// Nodes per leaf of the multilevel nested dissection (AMD below). Leaves of 8 and 16 nodes gave
/// the fewest flops on the phantom (level 2: 8.4 and 8.6 GFLOP against 9.6 for 32 and 10.1 for
/// 64; level 3: 81.1, 81.3, 82.5, 87.8;
/// `cargo run --release -p mamma-mechanics --example profile_factor -- --leaves 2 3`).
pub const MULTILEVEL_LEAF_NODES: usize = 16;

/// Nodes per leaf of the geometric nested dissection (all leaf sizes from 8 to 256 were within
/// 2 % of each other on the phantom).
pub const GEOMETRIC_LEAF_NODES: usize = 64;

/// METIS keeps its random state in a global: calls are serialised, so that concurrent solves
/// (the demo's states, tests) neither race on it nor get orderings that depend on timing.
static METIS_LOCK: Mutex<()> = Mutex::new(());

/// Seed of METIS's random tie-breaking (fixed: the ordering, hence the factorisation and every
/// result, is reproducible).
const METIS_SEED: metis::Idx = 1;

/// The elimination order of the free unknowns: the node graph (two nodes are adjacent when they
/// share an element, [`node_graph`]) ordered by `problem.settings.ordering`, each node expanded
/// to its displacement unknowns and then its pressure unknown (an element pressure goes after
/// the element's last node). A pressure is thus never eliminated before the displacements it
/// constrains, so its pivot is a (non-zero) Schur complement instead of the zero diagonal of the
/// saddle point. [`node_block_ordering_with`] takes the ordering explicitly.
pub fn node_block_ordering(
    problem: &Problem,
    layout: &DofLayout,
) -> Result<Vec<usize>, MechanicsError> {
    node_block_ordering_with(problem, layout, problem.settings.ordering)
}

/// [`node_block_ordering`] with the node-graph ordering given (to compare orderings on one
/// problem, e.g. in the benchmarks).
pub fn node_block_ordering_with(
    problem: &Problem,
    layout: &DofLayout,
    ordering: Ordering,
) -> Result<Vec<usize>, MechanicsError> {
    let mesh = &problem.mesh;
    let adj = node_graph(mesh);
    let order = match ordering {
        Ordering::Amd => amd_order(&adj)?,
        Ordering::NestedDissection => {
            let pos: Vec<[f64; 3]> = mesh
                .node_positions()
                .iter()
                .map(|p| [p.x, p.y, p.z])
                .collect();
            geometric_nested_dissection(&adj, &pos, GEOMETRIC_LEAF_NODES)?
        }
        Ordering::MultilevelNestedDissection => {
            multilevel_nested_dissection(&adj, MULTILEVEL_LEAF_NODES)?
        }
    };
    Ok(expand_node_order(problem, layout, &order))
}

/// The graph of mesh nodes: two nodes are adjacent when they share an element.
pub fn node_graph(mesh: &Mesh) -> Vec<Vec<usize>> {
    let mut adj: Vec<Vec<usize>> = vec![Vec::new(); mesh.n_nodes()];
    for el in mesh.elements() {
        for &a in el {
            for &b in el {
                if a != b {
                    adj[a].push(b);
                }
            }
        }
    }
    for a in adj.iter_mut() {
        a.sort_unstable();
        a.dedup();
    }
    adj
}

/// The free unknowns in the order of the nodes of `node_order` (`node_order[k]` = the node
/// eliminated `k`-th): each node's displacement unknowns, then its pressure; an element
/// pressure after the element's last node.
pub fn expand_node_order(
    problem: &Problem,
    layout: &DofLayout,
    node_order: &[usize],
) -> Vec<usize> {
    let mesh = &problem.mesh;
    let mut rank = vec![0usize; mesh.n_nodes()];
    for (k, &n) in node_order.iter().enumerate() {
        rank[n] = k;
    }
    let mut keyed: Vec<(usize, u8, usize)> = Vec::with_capacity(layout.n_free);
    for (k, &f) in layout.free_index.iter().enumerate() {
        if f == CONSTRAINED {
            continue;
        }
        let key = if k < layout.n_u {
            (rank[mesh.dofs()[k / 3].node], 0u8, k)
        } else {
            let i = k - layout.n_u;
            let r = match layout.pressure {
                PressureLayout::Nodal => rank[i],
                _ => mesh.elements()[i]
                    .iter()
                    .map(|&n| rank[n])
                    .max()
                    .unwrap_or(0),
            };
            (r, 1u8, k)
        };
        keyed.push((key.0, key.1, f as usize));
    }
    keyed.sort_unstable();
    keyed.into_iter().map(|(_, _, f)| f).collect()
}

/// Nested dissection with METIS's multilevel bisection (module docs). Returns `order[k]` = the
/// vertex eliminated `k`-th.
pub fn multilevel_nested_dissection(
    adjacency: &[Vec<usize>],
    leaf: usize,
) -> Result<Vec<usize>, MechanicsError> {
    let n = adjacency.len();
    let mut order = Vec::with_capacity(n);
    let all: Vec<usize> = (0..n).collect();
    let mut local = vec![usize::MAX; n];
    dissect_multilevel(adjacency, leaf.max(4), all, &mut local, &mut order)?;
    Ok(order)
}

fn dissect_multilevel(
    adj: &[Vec<usize>],
    leaf: usize,
    set: Vec<usize>,
    local: &mut [usize],
    order: &mut Vec<usize>,
) -> Result<(), MechanicsError> {
    if set.len() <= leaf {
        return order_subgraph(adj, &set, local, order);
    }
    let side = bisect(adj, &set, local)?;
    let separator = minimum_vertex_separator(adj, &set, &side, local);
    let mut parts = [Vec::new(), Vec::new()];
    for (i, &v) in set.iter().enumerate() {
        if !separator[i] {
            parts[side[i] as usize].push(v);
        }
    }
    if parts[0].is_empty() || parts[1].is_empty() {
        return order_subgraph(adj, &set, local, order);
    }
    let sep: Vec<usize> = set
        .iter()
        .zip(&separator)
        .filter(|&(_, &s)| s)
        .map(|(&v, _)| v)
        .collect();
    let [a, b] = parts;
    dissect_multilevel(adj, leaf, a, local, order)?;
    dissect_multilevel(adj, leaf, b, local, order)?;
    order_subgraph(adj, &sep, local, order)
}

/// The induced subgraph of `set` in METIS's CSR form (`local[v]` = the index of `v` in `set`
/// while it is built, `usize::MAX` elsewhere).
fn induced_csr(
    adj: &[Vec<usize>],
    set: &[usize],
    local: &mut [usize],
) -> (Vec<metis::Idx>, Vec<metis::Idx>) {
    for (i, &v) in set.iter().enumerate() {
        local[v] = i;
    }
    let mut xadj = Vec::with_capacity(set.len() + 1);
    let mut adjncy = Vec::new();
    xadj.push(0);
    for &v in set {
        adjncy.extend(
            adj[v]
                .iter()
                .filter(|&&w| w != v && local[w] != usize::MAX)
                .map(|&w| local[w] as metis::Idx),
        );
        xadj.push(adjncy.len() as metis::Idx);
    }
    (xadj, adjncy)
}

fn clear_local(set: &[usize], local: &mut [usize]) {
    for &v in set {
        local[v] = usize::MAX;
    }
}

/// METIS's multilevel bisection of the subgraph induced by `set`: the side (0 or 1) of each
/// vertex, in the order of `set`.
fn bisect(
    adj: &[Vec<usize>],
    set: &[usize],
    local: &mut [usize],
) -> Result<Vec<metis::Idx>, MechanicsError> {
    let (xadj, adjncy) = induced_csr(adj, set, local);
    clear_local(set, local);
    let mut part = vec![0; set.len()];
    let failed = |e: metis::Error| {
        crate::linsolve::LinearSolverError::Metis(match e {
            metis::Error::Input => crate::linsolve::MetisFailure::Input,
            metis::Error::Memory => crate::linsolve::MetisFailure::Memory,
            metis::Error::Other => crate::linsolve::MetisFailure::Other,
        })
    };
    let _serial = METIS_LOCK
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    metis::Graph::new(1, 2, &xadj, &adjncy)
        .map_err(|e| failed(e.into()))?
        .set_option(metis::option::Seed(METIS_SEED))
        .part_recursive(&mut part)
        .map_err(failed)?;
    Ok(part)
}

/// A minimum vertex separator from an edge bisection: the cut edges form a bipartite graph
/// between the boundary vertices of the two sides; a minimum vertex cover of it (König: from a
/// maximum matching, by augmenting paths) removes every cut edge. Returns, in the order of
/// `set`, whether each vertex is in the separator.
fn minimum_vertex_separator(
    adj: &[Vec<usize>],
    set: &[usize],
    side: &[metis::Idx],
    local: &mut [usize],
) -> Vec<bool> {
    for (i, &v) in set.iter().enumerate() {
        local[v] = i;
    }
    // cut graph: left = side 0, right = side 1 (local indices)
    let cut: Vec<Vec<usize>> = set
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            if side[i] != 0 {
                return Vec::new();
            }
            adj[v]
                .iter()
                .filter(|&&w| local[w] != usize::MAX && side[local[w]] == 1)
                .map(|&w| local[w])
                .collect()
        })
        .collect();
    clear_local(set, local);
    let n = set.len();
    let mut match_right = vec![usize::MAX; n];
    let mut match_left = vec![usize::MAX; n];
    for u in 0..n {
        if !cut[u].is_empty() {
            let mut seen = vec![false; n];
            augment(u, &cut, &mut match_left, &mut match_right, &mut seen);
        }
    }
    // König: Z = vertices reachable from unmatched left vertices by alternating paths;
    // cover = (left \ Z) + (right & Z)
    let mut in_z = vec![false; n];
    let mut stack: Vec<usize> = (0..n)
        .filter(|&u| !cut[u].is_empty() && match_left[u] == usize::MAX)
        .collect();
    for &u in &stack {
        in_z[u] = true;
    }
    while let Some(u) = stack.pop() {
        for &w in &cut[u] {
            if !in_z[w] {
                in_z[w] = true;
                let m = match_right[w];
                if m != usize::MAX && !in_z[m] {
                    in_z[m] = true;
                    stack.push(m);
                }
            }
        }
    }
    (0..n)
        .map(|i| {
            if side[i] == 0 {
                !cut[i].is_empty() && !in_z[i]
            } else {
                in_z[i]
            }
        })
        .collect()
}

/// Kuhn's augmenting path from left vertex `u` (depth-first).
fn augment(
    u: usize,
    cut: &[Vec<usize>],
    match_left: &mut [usize],
    match_right: &mut [usize],
    seen: &mut [bool],
) -> bool {
    for &w in &cut[u] {
        if seen[w] {
            continue;
        }
        seen[w] = true;
        if match_right[w] == usize::MAX
            || augment(match_right[w], cut, match_left, match_right, seen)
        {
            match_right[w] = u;
            match_left[u] = w;
            return true;
        }
    }
    false
}

/// Geometric nested dissection of a graph whose vertices have coordinates: split the vertex set
/// at the median of its longest coordinate extent, take the vertices of the smaller side that
/// touch the other side as the separator, order both halves recursively and the separator last.
/// Sets of at most `leaf` vertices are ordered by AMD on their induced subgraph.
pub fn geometric_nested_dissection(
    adjacency: &[Vec<usize>],
    coords: &[[f64; 3]],
    leaf: usize,
) -> Result<Vec<usize>, MechanicsError> {
    let n = adjacency.len();
    let mut order = Vec::with_capacity(n);
    let mut mark = vec![0u8; n];
    let mut local = vec![usize::MAX; n];
    let all: Vec<usize> = (0..n).collect();
    let mut ctx = Geometric {
        adj: adjacency,
        coords,
        leaf: leaf.max(8),
        mark: &mut mark,
        local: &mut local,
    };
    ctx.dissect(all, &mut order)?;
    Ok(order)
}

struct Geometric<'a> {
    adj: &'a [Vec<usize>],
    coords: &'a [[f64; 3]],
    leaf: usize,
    mark: &'a mut [u8],
    local: &'a mut [usize],
}

impl Geometric<'_> {
    fn dissect(&mut self, set: Vec<usize>, order: &mut Vec<usize>) -> Result<(), MechanicsError> {
        if set.len() <= self.leaf {
            return order_subgraph(self.adj, &set, self.local, order);
        }
        let sorted = self.sorted_along_longest_extent(&set);
        let half = sorted.len() / 2;
        // 1 = side A, 2 = side B, 4 = separator
        for (i, &v) in sorted.iter().enumerate() {
            self.mark[v] = if i < half { 1 } else { 2 };
        }
        let (adj, mark) = (self.adj, &mut *self.mark);
        let boundary = |side: u8, mark: &[u8]| -> Vec<usize> {
            sorted
                .iter()
                .copied()
                .filter(|&v| mark[v] == side && adj[v].iter().any(|&w| mark[w] == 3 - side))
                .collect()
        };
        let ba = boundary(1, mark);
        let bb = boundary(2, mark);
        let sep = if ba.len() <= bb.len() { ba } else { bb };
        for &v in &sep {
            mark[v] = 4;
        }
        let a: Vec<usize> = sorted.iter().copied().filter(|&v| mark[v] == 1).collect();
        let b: Vec<usize> = sorted.iter().copied().filter(|&v| mark[v] == 2).collect();
        for &v in &set {
            mark[v] = 0;
        }
        if a.is_empty() || b.is_empty() {
            return order_subgraph(self.adj, &set, self.local, order);
        }
        self.dissect(a, order)?;
        self.dissect(b, order)?;
        order_subgraph(self.adj, &sep, self.local, order)
    }

    fn sorted_along_longest_extent(&self, set: &[usize]) -> Vec<usize> {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for &v in set {
            for a in 0..3 {
                lo[a] = lo[a].min(self.coords[v][a]);
                hi[a] = hi[a].max(self.coords[v][a]);
            }
        }
        let axis = (0..3)
            .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])))
            .unwrap_or(0);
        let mut sorted = set.to_vec();
        let c = self.coords;
        sorted.sort_by(|&a, &b| c[a][axis].total_cmp(&c[b][axis]).then(a.cmp(&b)));
        sorted
    }
}

/// AMD on the subgraph induced by `set`, appended to `order`.
fn order_subgraph(
    adj: &[Vec<usize>],
    set: &[usize],
    local: &mut [usize],
    order: &mut Vec<usize>,
) -> Result<(), MechanicsError> {
    if set.len() <= 2 {
        order.extend_from_slice(set);
        return Ok(());
    }
    for (i, &v) in set.iter().enumerate() {
        local[v] = i;
    }
    let sub: Vec<Vec<usize>> = set
        .iter()
        .map(|&v| {
            adj[v]
                .iter()
                .filter(|&&w| local[w] != usize::MAX)
                .map(|&w| local[w])
                .collect()
        })
        .collect();
    clear_local(set, local);
    let p = amd_order(&sub)?;
    order.extend(p.into_iter().map(|i| set[i]));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 27-point-stencil graph of an `n x n x n` grid of nodes (hexahedral elements).
    fn grid(n: usize) -> Vec<Vec<usize>> {
        let id = |i: usize, j: usize, k: usize| (i * n + j) * n + k;
        let mut adj = vec![Vec::new(); n * n * n];
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    for (di, dj, dk) in itertools_cube() {
                        let (a, b, c) = (i as i64 + di, j as i64 + dj, k as i64 + dk);
                        let inside = |x: i64| x >= 0 && x < n as i64;
                        if (di, dj, dk) != (0, 0, 0) && inside(a) && inside(b) && inside(c) {
                            adj[id(i, j, k)].push(id(a as usize, b as usize, c as usize));
                        }
                    }
                }
            }
        }
        adj
    }

    fn itertools_cube() -> Vec<(i64, i64, i64)> {
        let mut out = Vec::with_capacity(27);
        for a in -1..=1 {
            for b in -1..=1 {
                for c in -1..=1 {
                    out.push((a, b, c));
                }
            }
        }
        out
    }

    fn is_permutation(order: &[usize], n: usize) -> bool {
        let mut seen = vec![false; n];
        order.len() == n
            && order
                .iter()
                .all(|&v| v < n && !std::mem::replace(&mut seen[v], true))
    }

    #[test]
    fn multilevel_nested_dissection_is_a_deterministic_permutation() {
        let adj = grid(9);
        let a = multilevel_nested_dissection(&adj, 16).unwrap();
        let b = multilevel_nested_dissection(&adj, 16).unwrap();
        assert!(is_permutation(&a, adj.len()));
        assert_eq!(a, b);
    }

    /// The top separator of a grid bisection is one plane of the grid (9 x 9 nodes) and no
    /// edge joins the two parts ordered before it.
    #[test]
    fn vertex_separator_covers_every_cut_edge() {
        let adj = grid(9);
        let set: Vec<usize> = (0..adj.len()).collect();
        let mut local = vec![usize::MAX; adj.len()];
        let side = bisect(&adj, &set, &mut local).unwrap();
        let sep = minimum_vertex_separator(&adj, &set, &side, &mut local);
        for (v, nbrs) in adj.iter().enumerate() {
            for &w in nbrs {
                if side[v] != side[w] {
                    assert!(sep[v] || sep[w], "cut edge {v}-{w} not covered");
                }
            }
        }
        let size = sep.iter().filter(|&&s| s).count();
        assert!(size <= 2 * 81, "separator of {size} nodes");
    }
}
