//! The body to draw: the boundary of a (Hermite or trilinear) mesh in a geometry field,
//! triangulated with `n x n` quadrilaterals per face (`Mesh::tessellate`, vertices merged by
//! topology, so the surface is watertight and curved faces are followed to `O(h^2)`), with
//! per-corner normals, the element edges on the boundary as polylines, optional field values at
//! the vertices and the mirror planes that extend a part model to the whole body.

use crate::error::{RenderError, Result};
use mamma_hermite::{BoundaryFace, Mesh, SurfacePoint, Triangulation};
use mamma_mechanics::{Problem, State};
use mamma_tracking::{Configuration, Mirror};
use nalgebra::Vector3;
use std::collections::{BTreeSet, HashSet};

/// Default subdivisions per face edge.
pub const DEFAULT_SUBDIVISIONS: usize = 8;

/// Default smoothing angle \[degrees\]: neighbouring triangles whose normals differ by less are
/// shaded smoothly across their shared vertex; larger angles (the skin meeting the chest wall)
/// stay sharp creases.
pub const DEFAULT_SMOOTHING_ANGLE_DEG: f64 = 50.0;

/// How a [`Body`] is built.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyOptions {
    /// Quadrilaterals per face edge (each face is `n x n` quads, 2 triangles each).
    pub subdivisions: usize,
    /// Mirror planes extending the part to the whole body (e.g. `Mirror::quarter_phantom()`);
    /// the faces lying on a mirror plane are interior to the whole body and not drawn.
    pub mirrors: Vec<Mirror>,
    /// Smoothing angle \[degrees\].
    pub smoothing_angle_deg: f64,
}

impl Default for BodyOptions {
    fn default() -> Self {
        Self {
            subdivisions: DEFAULT_SUBDIVISIONS,
            mirrors: Vec::new(),
            smoothing_angle_deg: DEFAULT_SMOOTHING_ANGLE_DEG,
        }
    }
}

impl BodyOptions {
    /// Default options with these mirror planes.
    pub fn mirrored(mirrors: Vec<Mirror>) -> Self {
        Self {
            mirrors,
            ..Self::default()
        }
    }
}

/// A triangulated body surface ready to draw.
#[derive(Clone, Debug)]
pub struct Body {
    surface: Triangulation,
    normals: Vec<[Vector3<f64>; 3]>,
    edges: Vec<Vec<Vector3<f64>>>,
    mirrors: Vec<Mirror>,
}

impl Body {
    /// Triangulate every boundary face of `mesh` (all face sets, each face once) in the geometry
    /// `x` (one entry per dof: `mesh.geometry()` or `State::geometry`), except the faces on a
    /// mirror plane.
    pub fn new(mesh: &Mesh, x: &[Vector3<f64>], options: &BodyOptions) -> Result<Self> {
        Configuration::new(mesh, x)?.with_mirrors(options.mirrors.clone())?;
        let n = options.subdivisions;
        if n == 0 {
            return Err(RenderError::InvalidParameter {
                name: "subdivisions",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        let all: BTreeSet<BoundaryFace> = mesh.face_sets().values().flatten().copied().collect();
        let faces = visible_faces(mesh, x, all, &options.mirrors);
        if faces.is_empty() {
            return Err(RenderError::NoSurface);
        }
        let surface = mesh.tessellate(&faces, x, n);
        if let Some(t) = surface.triangles.iter().position(|t| {
            t.iter()
                .any(|&v| !surface.vertices[v as usize].iter().all(|c| c.is_finite()))
        }) {
            let face = faces[surface.triangle_face[t] as usize];
            return Err(RenderError::NonFiniteGeometry {
                element: face.element,
            });
        }
        let normals = corner_normals(&surface, options.smoothing_angle_deg.to_radians().cos());
        let edges = boundary_edges(mesh, x, &faces, n);
        Ok(Self {
            surface,
            normals,
            edges,
            mirrors: options.mirrors.clone(),
        })
    }

    /// The body of a solved state: [`Body::new`] with `state.geometry(problem)`.
    pub fn of_state(problem: &Problem, state: &State, options: &BodyOptions) -> Result<Self> {
        Self::new(&problem.mesh, &state.geometry(problem), options)
    }

    /// The triangulation of the part (outward counter-clockwise triangles).
    pub fn surface(&self) -> &Triangulation {
        &self.surface
    }

    /// Per triangle, the unit outward normal at each corner.
    pub fn corner_normals(&self) -> &[[Vector3<f64>; 3]] {
        &self.normals
    }

    /// The element edges on the drawn boundary, as polylines (part only).
    pub fn edges(&self) -> &[Vec<Vector3<f64>>] {
        &self.edges
    }

    /// The mirror planes.
    pub fn mirrors(&self) -> &[Mirror] {
        &self.mirrors
    }

    /// Number of mirror copies (`2^mirrors`).
    pub fn n_copies(&self) -> u32 {
        1 << self.mirrors.len()
    }

    /// A part point in mirror copy `copy` (bit `i` set = reflected in mirror `i`).
    pub fn reflect(&self, p: &Vector3<f64>, copy: u32) -> Vector3<f64> {
        self.through_mirrors(p, copy, Mirror::reflect)
    }

    /// A part vector (normal) in mirror copy `copy`.
    pub fn reflect_vector(&self, v: &Vector3<f64>, copy: u32) -> Vector3<f64> {
        self.through_mirrors(v, copy, Mirror::reflect_vector)
    }

    fn through_mirrors(
        &self,
        v: &Vector3<f64>,
        copy: u32,
        f: fn(&Mirror, &Vector3<f64>) -> Vector3<f64>,
    ) -> Vector3<f64> {
        self.mirrors
            .iter()
            .enumerate()
            .filter(|(i, _)| copy >> i & 1 == 1)
            .fold(*v, |q, (_, m)| f(m, &q))
    }

    /// The surface vertices of every mirror copy.
    pub fn all_vertices(&self) -> Vec<Vector3<f64>> {
        (0..self.n_copies())
            .flat_map(|c| {
                self.surface
                    .vertices
                    .iter()
                    .map(move |v| self.reflect(v, c))
            })
            .collect()
    }

    /// Axis-aligned bounds of the whole body (all copies) \[m\].
    pub fn bounds(&self) -> (Vector3<f64>, Vector3<f64>) {
        let all = self.all_vertices();
        let lo = all
            .iter()
            .fold(Vector3::repeat(f64::INFINITY), |a, v| a.inf(v));
        let hi = all
            .iter()
            .fold(Vector3::repeat(f64::NEG_INFINITY), |a, v| a.sup(v));
        (lo, hi)
    }

    /// A value at every surface vertex from its material origin `(element, xi)` (merged vertices
    /// on shared faces and edges take the first element's value).
    pub fn sample(&self, f: impl Fn(&SurfacePoint) -> f64) -> Vec<f64> {
        self.surface.sources.iter().map(f).collect()
    }
}

/// The faces to draw: all but those whose corners and centre lie on one of the mirror planes.
fn visible_faces(
    mesh: &Mesh,
    x: &[Vector3<f64>],
    faces: BTreeSet<BoundaryFace>,
    mirrors: &[Mirror],
) -> Vec<BoundaryFace> {
    let pts: Vec<Vector3<f64>> = mesh.node_positions();
    let lo = pts
        .iter()
        .fold(Vector3::repeat(f64::INFINITY), |a, v| a.inf(v));
    let hi = pts
        .iter()
        .fold(Vector3::repeat(f64::NEG_INFINITY), |a, v| a.sup(v));
    let tol = MIRROR_FACE_TOLERANCE * (hi - lo).norm().max(f64::MIN_POSITIVE);
    let samples = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0], [0.5, 0.5]];
    faces
        .into_iter()
        .filter(|bf| {
            !mirrors.iter().any(|m| {
                samples.iter().all(|st| {
                    let p = mesh.eval(x, bf.element, bf.face.xi(*st));
                    m.signed_distance(&p).abs() <= tol
                })
            })
        })
        .collect()
}

/// A face counts as lying on a mirror plane within this fraction of the mesh's size.
const MIRROR_FACE_TOLERANCE: f64 = 1e-9;

/// Per-corner normals: the area-weighted mean of the normals of the triangles around the corner's
/// vertex that differ from the corner's own triangle by less than the smoothing angle.
fn corner_normals(s: &Triangulation, cos_limit: f64) -> Vec<[Vector3<f64>; 3]> {
    let area_normal = |t: &[u32; 3]| {
        let [a, b, c] = t.map(|i| s.vertices[i as usize]);
        (b - a).cross(&(c - a))
    };
    let tri_n: Vec<Vector3<f64>> = s.triangles.iter().map(area_normal).collect();
    let unit: Vec<Vector3<f64>> = tri_n
        .iter()
        .map(|n| n.try_normalize(0.0).unwrap_or_else(Vector3::zeros))
        .collect();
    let mut around: Vec<Vec<u32>> = vec![Vec::new(); s.vertices.len()];
    for (t, tri) in s.triangles.iter().enumerate() {
        for &v in tri {
            around[v as usize].push(t as u32);
        }
    }
    s.triangles
        .iter()
        .enumerate()
        .map(|(t, tri)| {
            tri.map(|v| {
                let sum = around[v as usize]
                    .iter()
                    .filter(|&&o| unit[o as usize].dot(&unit[t]) >= cos_limit)
                    .fold(Vector3::zeros(), |acc, &o| acc + tri_n[o as usize]);
                sum.try_normalize(0.0).unwrap_or(unit[t])
            })
        })
        .collect()
}

/// The four edges of each face, each once (by its corner nodes), sampled at `n + 1` points.
fn boundary_edges(
    mesh: &Mesh,
    x: &[Vector3<f64>],
    faces: &[BoundaryFace],
    n: usize,
) -> Vec<Vec<Vector3<f64>>> {
    let mut seen = HashSet::new();
    let mut out = Vec::new();
    // corner indices (into face.nodes()) and the face coordinates along each edge
    let sides: [(usize, usize, fn(f64) -> [f64; 2]); 4] = [
        (0, 1, |s| [s, 0.0]),
        (2, 3, |s| [s, 1.0]),
        (0, 2, |s| [0.0, s]),
        (1, 3, |s| [1.0, s]),
    ];
    for bf in faces {
        let corners = bf.face.nodes().map(|k| mesh.node_of_local(bf.element, k));
        for (a, b, st) in sides {
            let key = (corners[a].min(corners[b]), corners[a].max(corners[b]));
            if corners[a] == corners[b] || !seen.insert(key) {
                continue;
            }
            let line = (0..=n)
                .map(|k| mesh.eval(x, bf.element, bf.face.xi(st(k as f64 / n as f64))))
                .collect();
            out.push(line);
        }
    }
    out
}
