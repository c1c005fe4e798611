//! Triangulation of boundary face sets, for contact, rendering and surface comparison.

use crate::mesh::{BoundaryFace, Mesh};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// Where a triangulation vertex comes from on the mesh.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SurfacePoint {
    /// Element.
    pub element: usize,
    /// Element reference coordinates.
    pub xi: [f64; 3],
}

/// A triangle mesh of a surface of the mesh, in a given geometry (reference or deformed).
/// Triangles are counter-clockwise seen from outside the body (normals point outwards); vertices
/// shared by neighbouring faces are merged by topology, so the surface is watertight where the
/// face set is closed.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Triangulation {
    /// Vertex positions \[m\].
    pub vertices: Vec<Vector3<f64>>,
    /// Vertex indices per triangle.
    pub triangles: Vec<[u32; 3]>,
    /// Material origin of each vertex.
    pub sources: Vec<SurfacePoint>,
    /// The boundary face (index into the face list given) of each triangle.
    pub triangle_face: Vec<u32>,
}

#[derive(Hash, PartialEq, Eq)]
enum VertexKey {
    Node(usize),
    Edge(usize, usize, usize),
    Face(usize, usize, usize),
}

impl Mesh {
    /// Triangulate `faces` in the geometry `field` (e.g. [`Mesh::geometry`] or a deformed state),
    /// with `n x n` quadrilaterals (two triangles each) per face.
    pub fn tessellate(
        &self,
        faces: &[BoundaryFace],
        field: &[Vector3<f64>],
        n: usize,
    ) -> Triangulation {
        let n = n.max(1);
        let mut t = Triangulation::default();
        let mut index: HashMap<VertexKey, u32> = HashMap::new();
        for (fi, bf) in faces.iter().enumerate() {
            let el = &self.elements[bf.element];
            let corners = bf.face.nodes().map(|k| el[k]); // (0,0) (1,0) (0,1) (1,1)
            let key = |i: usize, j: usize| -> VertexKey {
                let edge = |a: usize, b: usize, s: usize| {
                    if a < b {
                        VertexKey::Edge(a, b, s)
                    } else {
                        VertexKey::Edge(b, a, n - s)
                    }
                };
                match (i, j) {
                    (0, 0) => VertexKey::Node(corners[0]),
                    (i, 0) if i == n => VertexKey::Node(corners[1]),
                    (0, j) if j == n => VertexKey::Node(corners[2]),
                    (i, j) if i == n && j == n => VertexKey::Node(corners[3]),
                    (i, 0) => edge(corners[0], corners[1], i),
                    (i, j) if j == n => edge(corners[2], corners[3], i),
                    (0, j) => edge(corners[0], corners[2], j),
                    (i, j) if i == n => edge(corners[1], corners[3], j),
                    (i, j) => VertexKey::Face(fi, i, j),
                }
            };
            let mut ids = vec![0u32; (n + 1) * (n + 1)];
            for j in 0..=n {
                for i in 0..=n {
                    let k = key(i, j);
                    let id = *index.entry(k).or_insert_with(|| {
                        let xi = bf.face.xi([i as f64 / n as f64, j as f64 / n as f64]);
                        t.vertices.push(self.eval(field, bf.element, xi));
                        t.sources.push(SurfacePoint {
                            element: bf.element,
                            xi,
                        });
                        (t.vertices.len() - 1) as u32
                    });
                    ids[i + (n + 1) * j] = id;
                }
            }
            for k in 0..2 * n * n {
                let corners = triangle_grid_corners(n, bf.face.side, k);
                t.triangles.push(corners.map(|(i, j)| ids[i + (n + 1) * j]));
                t.triangle_face.push(fi as u32);
            }
        }
        t
    }
}

/// The grid corners `(i, j)` (face coordinates `(i/n, j/n)`) of the `k`-th triangle of a face
/// in [`Mesh::tessellate`] with `n x n` quads: quad `k / 2` in row-major order (`i` fastest),
/// split along its diagonal, counter-clockwise seen from outside (`side` of the local face).
pub(crate) fn triangle_grid_corners(n: usize, side: usize, k: usize) -> [(usize, usize); 3] {
    let (i, j) = ((k / 2) % n, (k / 2) / n);
    let (a, b, c, d) = ((i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1));
    match (side == 1, k % 2 == 0) {
        (true, true) => [a, b, d],
        (true, false) => [a, d, c],
        (false, true) => [a, d, b],
        (false, false) => [a, c, d],
    }
}
