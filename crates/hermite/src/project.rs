//! Orthogonal projection of points onto a set of boundary faces of a mesh: the closest point
//! `(face, s, t)` of the exact (Hermite or trilinear) face parametrisation.
//!
//! # Method
//!
//! 1. **Start.** The faces are tessellated ([`Mesh::tessellate`], `n x n` quads per face) into
//!    a parry3d-f64 `TriMesh`, whose bounding volume hierarchy gives the closest triangle of a
//!    query point `q`; its barycentric coordinates give the face coordinates `st0`.
//! 2. **Newton.** On the face containing the triangle, minimise `g(st) = |x(st) - q|^2 / 2`
//!    over the unit square with a projected Newton method: gradient `(x_s . r, x_t . r)`,
//!    Hessian `[x_a . x_b + x_ab . r]` (Gauss-Newton `x_a . x_b` where that is not positive
//!    definite), bounds handled by freezing the components whose bound is active, an Armijo
//!    backtracking line search on `g`.
//! 3. **Edges.** A minimiser on the face boundary (`s` or `t` at 0 or 1) means the closest point
//!    may lie on a neighbouring face: the faces across that edge or corner are tried (from the
//!    closest of 3 x 3 points) and the best is kept. A point outside every face (beyond the
//!    open edge of the face set) therefore lands on the closest point of a face *edge*.
//!
//! Units are the mesh's (metres in mamma).

use crate::mesh::{BoundaryFace, Mesh};
use crate::tessellate::{Triangulation, triangle_grid_corners};
use crate::{MAX_FUNCTIONS, MeshError};
use nalgebra::{Matrix2, Vector2, Vector3};
use parry3d_f64::math::Vector as PVec;
use parry3d_f64::query::PointQueryWithLocation;
use parry3d_f64::shape::TriMesh;
use std::collections::BTreeMap;

/// Default tessellation of the starting-guess search: 4 x 4 quads per face.
pub const DEFAULT_SUBDIVISIONS: usize = 4;
/// Default Newton tolerance on the face coordinates (dimensionless, max norm of the step).
pub const DEFAULT_ST_TOLERANCE: f64 = 1e-12;
/// Default Newton iteration limit per face.
pub const DEFAULT_MAX_NEWTON: usize = 30;
/// Face coordinates closer than this to 0 or 1 count as on the face's edge.
const EDGE_EPS: f64 = 1e-12;

/// Options of the projection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProjectionSettings {
    /// Quads per face edge of the tessellation that gives the starting guess. Default 4.
    pub subdivisions: usize,
    /// Newton stops when the step in `(s, t)` is below this. Default 1e-12.
    pub tolerance: f64,
    /// Newton iterations per face at most. Default 30.
    pub max_iterations: usize,
}

impl Default for ProjectionSettings {
    fn default() -> Self {
        Self {
            subdivisions: DEFAULT_SUBDIVISIONS,
            tolerance: DEFAULT_ST_TOLERANCE,
            max_iterations: DEFAULT_MAX_NEWTON,
        }
    }
}

/// The closest point of a face set to a query point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaceProjection {
    /// Index of the face in [`FaceProjector::faces`].
    pub face: usize,
    /// Face coordinates `(s, t)` along the face's tangent axes, in `[0, 1]^2`.
    pub st: [f64; 2],
    /// The closest point \[m\].
    pub point: Vector3<f64>,
    /// Its distance from the query point \[m\].
    pub distance: f64,
    /// True when the closest point lies on an edge of its face.
    pub on_edge: bool,
    /// Outward unit normal of the face at the closest point.
    pub normal: Vector3<f64>,
}

/// Position and first and second face derivatives `x, x_s, x_t, x_ss, x_tt, x_st` of a field
/// on a boundary face at face coordinates `(s, t)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaceJet {
    /// Position.
    pub x: Vector3<f64>,
    /// `dx/ds`, `dx/dt`.
    pub d1: [Vector3<f64>; 2],
    /// `d2x/ds2`, `d2x/dt2`, `d2x/dsdt`.
    pub d2: [Vector3<f64>; 3],
}

/// Per element function: value and face derivatives `[phi, phi_s, phi_t, phi_ss, phi_tt,
/// phi_st]` at face coordinates `st` of `face` (the element's `xi` derivatives along the face's
/// tangent axes).
pub(crate) fn face_basis_jets(mesh: &Mesh, bf: &BoundaryFace, st: [f64; 2], out: &mut [[f64; 6]]) {
    let nf = mesh.n_element_functions();
    let mut v = [0.0; MAX_FUNCTIONS];
    let mut g = [[0.0; 3]; MAX_FUNCTIONS];
    let mut h = [[0.0; 6]; MAX_FUNCTIONS];
    mesh.basis()
        .hessians_into(bf.face.xi(st), &mut v[..nf], &mut g[..nf], &mut h[..nf]);
    let [b, c] = bf.face.tangent_axes();
    // Hessian storage [11, 22, 33, 12, 23, 13]
    let cross = match (b.min(c), b.max(c)) {
        (0, 1) => 3,
        (1, 2) => 4,
        _ => 5,
    };
    for f in 0..nf {
        out[f] = [v[f], g[f][b], g[f][c], h[f][b], h[f][c], h[f][cross]];
    }
}

/// The [`FaceJet`] of `field` on boundary face `bf` at `st`.
pub fn face_jet(mesh: &Mesh, field: &[Vector3<f64>], bf: &BoundaryFace, st: [f64; 2]) -> FaceJet {
    let nf = mesh.n_element_functions();
    let mut c = [Vector3::zeros(); MAX_FUNCTIONS];
    let mut jets = [[0.0; 6]; MAX_FUNCTIONS];
    mesh.gather_into(bf.element, field, &mut c[..nf]);
    face_basis_jets(mesh, bf, st, &mut jets[..nf]);
    let mut out = [Vector3::zeros(); 6];
    for f in 0..nf {
        for (o, &w) in out.iter_mut().zip(&jets[f]) {
            *o += c[f] * w;
        }
    }
    FaceJet {
        x: out[0],
        d1: [out[1], out[2]],
        d2: [out[3], out[4], out[5]],
    }
}

/// A face set of a geometry prepared for closest-point queries.
pub struct FaceProjector<'a> {
    mesh: &'a Mesh,
    field: &'a [Vector3<f64>],
    faces: Vec<BoundaryFace>,
    settings: ProjectionSettings,
    trimesh: TriMesh,
    /// the tessellation behind `trimesh` (triangle faces, vertex sources)
    triangulation: Triangulation,
    /// faces sharing a node with each face
    neighbours: Vec<Vec<u32>>,
}

fn to_parry(v: &Vector3<f64>) -> PVec {
    PVec::new(v.x, v.y, v.z)
}

impl<'a> FaceProjector<'a> {
    /// Prepare `faces` of the geometry `field` (e.g. [`Mesh::geometry`]). Errors on an empty
    /// face list, zero subdivisions or a field of the wrong length.
    pub fn new(
        mesh: &'a Mesh,
        field: &'a [Vector3<f64>],
        faces: &[BoundaryFace],
        settings: ProjectionSettings,
    ) -> Result<Self, MeshError> {
        if faces.is_empty() {
            return Err(MeshError::Topology("no face to project onto".into()));
        }
        if field.len() != mesh.n_dofs() {
            return Err(MeshError::Topology(format!(
                "the geometry has {} entries, the mesh {} dofs",
                field.len(),
                mesh.n_dofs()
            )));
        }
        crate::error::count("subdivisions", settings.subdivisions)?;
        let (trimesh, triangulation) =
            Self::tessellation(mesh, field, faces, settings.subdivisions)?;
        Ok(Self {
            mesh,
            field,
            faces: faces.to_vec(),
            settings,
            trimesh,
            triangulation,
            neighbours: face_neighbours(mesh, faces),
        })
    }

    /// The tessellation ([`Mesh::tessellate`]) as a parry `TriMesh`, and the face coordinates
    /// of each vertex.
    fn tessellation(
        mesh: &Mesh,
        field: &[Vector3<f64>],
        faces: &[BoundaryFace],
        n: usize,
    ) -> Result<(TriMesh, Triangulation), MeshError> {
        let t = mesh.tessellate(faces, field, n);
        if t.vertices.iter().any(|v| !v.iter().all(|c| c.is_finite())) {
            return Err(MeshError::Topology(
                "the face geometry is not finite".into(),
            ));
        }
        let trimesh = TriMesh::new(
            t.vertices.iter().map(to_parry).collect(),
            t.triangles.clone(),
        )
        .map_err(|e| MeshError::Topology(format!("tessellation: {e:?}")))?;
        Ok((trimesh, t))
    }

    /// The faces, in the order [`FaceProjection::face`] indexes.
    pub fn faces(&self) -> &[BoundaryFace] {
        &self.faces
    }

    /// The closest point of the face set to `q`.
    pub fn project(&self, q: &Vector3<f64>) -> FaceProjection {
        let (fi, st0) = self.start(q);
        let mut best = self.newton(fi, q, st0);
        if best.on_edge {
            let touched = self.touched_nodes(fi, best.st);
            for &g in &self.neighbours[fi] {
                let g = g as usize;
                let nodes = self.faces[g].face.nodes();
                let el = self.faces[g].element;
                if !touched
                    .iter()
                    .all(|n| nodes.iter().any(|&k| self.mesh.node_of_local(el, k) == *n))
                {
                    continue;
                }
                let trial = self.newton(g, q, self.nearest_grid_st(g, q));
                if trial.distance < best.distance {
                    best = trial;
                }
            }
        }
        best
    }

    /// The nodes of the face edge (2) or corner (1) that face coordinates `st` on the face's
    /// boundary lie on: the faces across it contain all of them.
    fn touched_nodes(&self, fi: usize, st: [f64; 2]) -> Vec<usize> {
        let bf = &self.faces[fi];
        // corners ordered (0,0) (1,0) (0,1) (1,1): corner i has s = i & 1, t = i >> 1
        bf.face
            .nodes()
            .iter()
            .enumerate()
            .filter(|&(i, _)| {
                let c = [(i & 1) as f64, (i >> 1) as f64];
                (0..2).all(|a| {
                    let on_bound = st[a] <= EDGE_EPS || st[a] >= 1.0 - EDGE_EPS;
                    !on_bound || (st[a] - c[a]).abs() <= EDGE_EPS
                })
            })
            .map(|(_, &k)| self.mesh.node_of_local(bf.element, k))
            .collect()
    }

    /// Face and face coordinates of the closest point of the tessellation.
    fn start(&self, q: &Vector3<f64>) -> (usize, [f64; 2]) {
        let (_, (tri, loc)) = self
            .trimesh
            .project_local_point_and_get_location(to_parry(q), false);
        let n = self.settings.subdivisions;
        let fi = self.triangulation.triangle_face[tri as usize] as usize;
        let k = tri as usize - fi * 2 * n * n;
        let corners = triangle_grid_corners(n, self.faces[fi].face.side, k);
        let lam = loc.barycentric_coordinates().unwrap_or([1.0, 0.0, 0.0]);
        let st = [0, 1].map(|a| {
            let c = |v: usize| if a == 0 { corners[v].0 } else { corners[v].1 } as f64 / n as f64;
            (lam[0] * c(0) + lam[1] * c(1) + lam[2] * c(2)).clamp(0.0, 1.0)
        });
        (fi, st)
    }

    /// The closest of a 3 x 3 grid of face points (a start on a neighbouring face).
    fn nearest_grid_st(&self, fi: usize, q: &Vector3<f64>) -> [f64; 2] {
        const GRID: [f64; 3] = [0.0, 0.5, 1.0];
        let bf = &self.faces[fi];
        let mut best = (f64::INFINITY, [0.5, 0.5]);
        for s in GRID {
            for t in GRID {
                let d = (self.mesh.eval(self.field, bf.element, bf.face.xi([s, t])) - q).norm();
                if d < best.0 {
                    best = (d, [s, t]);
                }
            }
        }
        best.1
    }

    fn jet(&self, fi: usize, st: [f64; 2]) -> FaceJet {
        face_jet(self.mesh, self.field, &self.faces[fi], st)
    }

    /// Projected Newton for the closest point of face `fi` to `q`, from `st0`.
    fn newton(&self, fi: usize, q: &Vector3<f64>, st0: [f64; 2]) -> FaceProjection {
        let mut st = st0;
        let mut jet = self.jet(fi, st);
        for _ in 0..self.settings.max_iterations {
            let r = jet.x - q;
            let g = Vector2::new(jet.d1[0].dot(&r), jet.d1[1].dot(&r));
            let step = newton_step(&jet, &r, &g, st);
            let Some((next, next_jet)) = self.line_search(fi, q, st, &jet, &g, &step) else {
                break;
            };
            let moved = (next[0] - st[0]).abs().max((next[1] - st[1]).abs());
            (st, jet) = (next, next_jet);
            if moved <= self.settings.tolerance {
                break;
            }
        }
        let outward = self.faces[fi].face.outward_sign();
        FaceProjection {
            face: fi,
            st,
            point: jet.x,
            distance: (jet.x - q).norm(),
            on_edge: st.iter().any(|&v| v <= EDGE_EPS || v >= 1.0 - EDGE_EPS),
            normal: jet.d1[0].cross(&jet.d1[1]).normalize() * outward,
        }
    }

    /// Armijo backtracking along `step`, clamped to the unit square. `None` when no decrease.
    fn line_search(
        &self,
        fi: usize,
        q: &Vector3<f64>,
        st: [f64; 2],
        jet: &FaceJet,
        g: &Vector2<f64>,
        step: &Vector2<f64>,
    ) -> Option<([f64; 2], FaceJet)> {
        const ARMIJO: f64 = 1e-4;
        const HALVINGS: usize = 30;
        const ROUNDING: f64 = 1e3;
        let f0 = 0.5 * (jet.x - q).norm_squared();
        let mut lam = 1.0;
        for _ in 0..HALVINGS {
            let trial = [0, 1].map(|a| (st[a] + lam * step[a]).clamp(0.0, 1.0));
            let delta = Vector2::new(trial[0] - st[0], trial[1] - st[1]);
            if delta.amax() == 0.0 {
                return None;
            }
            let tj = self.jet(fi, trial);
            let f = 0.5 * (tj.x - q).norm_squared();
            // near the minimum f no longer resolves the predicted decrease: take the step
            let unresolved = -g.dot(&delta) <= ROUNDING * f64::EPSILON * f0;
            if unresolved || f <= f0 + ARMIJO * g.dot(&delta) {
                return Some((trial, tj));
            }
            lam *= 0.5;
        }
        None
    }
}

/// The Newton step for `g(st) = |x - q|^2 / 2` with the components whose bound is active (at
/// the bound, gradient pushing out) frozen; Gauss-Newton where the Hessian is not positive
/// definite.
fn newton_step(jet: &FaceJet, r: &Vector3<f64>, g: &Vector2<f64>, st: [f64; 2]) -> Vector2<f64> {
    let [xs, xt] = jet.d1;
    let [xss, xtt, xst] = jet.d2;
    let gn = Matrix2::new(xs.dot(&xs), xs.dot(&xt), xs.dot(&xt), xt.dot(&xt));
    let full = gn + Matrix2::new(xss.dot(r), xst.dot(r), xst.dot(r), xtt.dot(r));
    let h = if full[(0, 0)] > 0.0 && full.determinant() > 0.0 {
        full
    } else {
        gn
    };
    let active = [0, 1].map(|a| (st[a] <= 0.0 && g[a] > 0.0) || (st[a] >= 1.0 && g[a] < 0.0));
    match active {
        [false, false] => h.lu().solve(&(-g)).unwrap_or_else(|| -g),
        [true, false] => Vector2::new(0.0, -g[1] / h[(1, 1)].max(f64::MIN_POSITIVE)),
        [false, true] => Vector2::new(-g[0] / h[(0, 0)].max(f64::MIN_POSITIVE), 0.0),
        [true, true] => Vector2::zeros(),
    }
}

/// For each face, the other faces of the list sharing a node with it.
fn face_neighbours(mesh: &Mesh, faces: &[BoundaryFace]) -> Vec<Vec<u32>> {
    let mut by_node: BTreeMap<usize, Vec<u32>> = BTreeMap::new();
    for (fi, bf) in faces.iter().enumerate() {
        for k in bf.face.nodes() {
            by_node
                .entry(mesh.node_of_local(bf.element, k))
                .or_default()
                .push(fi as u32);
        }
    }
    faces
        .iter()
        .enumerate()
        .map(|(fi, bf)| {
            let mut v: Vec<u32> = bf
                .face
                .nodes()
                .iter()
                .flat_map(|&k| by_node[&mesh.node_of_local(bf.element, k)].iter().copied())
                .filter(|&g| g as usize != fi)
                .collect();
            v.sort_unstable();
            v.dedup();
            v
        })
        .collect()
}
