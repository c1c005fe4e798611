//! Surface comparison: distances from a point cloud (e.g. a surface scan) to the skin of a
//! configuration.
//!
//! The face set is triangulated (`n x n` quads per face) into a parry3d-f64 `TriMesh`; the closest
//! triangle gives a start point on its Hermite face, and Gauss-Newton on the face's exact
//! parameterisation (clamped to the face, with the faces sharing a node tried when the minimum
//! lies on the face's edge) gives the distance to the exact (not the tessellated) surface. With
//! mirrors, the distance is the minimum over the mirror copies of the face set.

use crate::config::Configuration;
use crate::error::{Result, TrackingError};
use crate::inverse::{from_parry, to_parry};
use mamma_hermite::BoundaryFace;
use nalgebra::{Matrix2, Vector2, Vector3};
use parry3d_f64::query::PointQueryWithLocation;
use parry3d_f64::shape::TriMesh;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The closest point of a surface to a query point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SurfaceProjection {
    /// Closest point (world, full body) \[m\].
    pub point: Vector3<f64>,
    /// Distance \[m\].
    pub distance: f64,
    /// The boundary face it lies on.
    pub face: BoundaryFace,
    /// Face coordinates `(s, t)` along the face's tangent axes.
    pub st: [f64; 2],
    /// Mirror copy mask of the closest point.
    pub copy: u32,
}

/// Statistics of the distances from a point cloud to a surface.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SurfaceComparison {
    /// Number of points.
    pub n: usize,
    /// Root mean square distance \[m\].
    pub rms: f64,
    /// Mean distance \[m\].
    pub mean: f64,
    /// Largest distance \[m\].
    pub max: f64,
    /// Every point's distance, in input order \[m\].
    pub distances: Vec<f64>,
}

/// A face set of a configuration (e.g. the deformed skin) prepared for closest-point queries.
pub struct SkinSurface<'a> {
    config: Configuration<'a>,
    faces: Vec<BoundaryFace>,
    n: usize,
    trimesh: TriMesh,
    /// face index and vertex face coordinates of each triangle
    tri_st: Vec<(u32, [[f64; 2]; 3])>,
    neighbours: Vec<Vec<u32>>,
}

impl<'a> SkinSurface<'a> {
    /// The `skin` face set with `subdivisions x subdivisions` quads per face.
    pub fn skin(config: Configuration<'a>, subdivisions: usize) -> Result<Self> {
        Self::new(config, &["skin"], subdivisions)
    }

    /// The union of the named face sets.
    pub fn new(config: Configuration<'a>, face_sets: &[&str], subdivisions: usize) -> Result<Self> {
        config.validate()?;
        if subdivisions == 0 {
            return Err(TrackingError::InvalidParameter {
                name: "subdivisions",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        let mut faces: Vec<BoundaryFace> = Vec::new();
        for name in face_sets {
            faces.extend_from_slice(config.mesh.face_set(name)?);
        }
        faces.sort();
        faces.dedup();
        if faces.is_empty() {
            return Err(TrackingError::InvalidParameter {
                name: "face sets",
                value: 0.0,
                reason: "select no face",
            });
        }
        let n = subdivisions;
        let nv = (n + 1) * (n + 1);
        let mut vertices = Vec::with_capacity(faces.len() * nv);
        let mut indices = Vec::with_capacity(faces.len() * 2 * n * n);
        let mut tri_st = Vec::with_capacity(faces.len() * 2 * n * n);
        let st = |i: usize, j: usize| [i as f64 / n as f64, j as f64 / n as f64];
        for (fi, bf) in faces.iter().enumerate() {
            let base = (fi * nv) as u32;
            for j in 0..=n {
                for i in 0..=n {
                    let p = config.mesh.eval(config.x, bf.element, bf.face.xi(st(i, j)));
                    vertices.push(to_parry(&p));
                }
            }
            let id = |i: usize, j: usize| base + (i + (n + 1) * j) as u32;
            for j in 0..n {
                for i in 0..n {
                    indices.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                    tri_st.push((fi as u32, [st(i, j), st(i + 1, j), st(i + 1, j + 1)]));
                    indices.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
                    tri_st.push((fi as u32, [st(i, j), st(i + 1, j + 1), st(i, j + 1)]));
                }
            }
        }
        let trimesh = TriMesh::new(vertices, indices)
            .map_err(|e| TrackingError::TriMesh(format!("{e:?}")))?;
        // faces sharing a node
        let mut by_node: BTreeMap<usize, Vec<u32>> = BTreeMap::new();
        for (fi, bf) in faces.iter().enumerate() {
            for k in bf.face.nodes() {
                by_node
                    .entry(config.mesh.node_of_local(bf.element, k))
                    .or_default()
                    .push(fi as u32);
            }
        }
        let neighbours = faces
            .iter()
            .enumerate()
            .map(|(fi, bf)| {
                let mut v: Vec<u32> = bf
                    .face
                    .nodes()
                    .iter()
                    .flat_map(|&k| by_node[&config.mesh.node_of_local(bf.element, k)].clone())
                    .filter(|&g| g as usize != fi)
                    .collect();
                v.sort_unstable();
                v.dedup();
                v
            })
            .collect();
        Ok(Self {
            config,
            faces,
            n,
            trimesh,
            tri_st,
            neighbours,
        })
    }

    /// The configuration.
    pub fn configuration(&self) -> &Configuration<'a> {
        &self.config
    }

    /// The faces of the surface.
    pub fn faces(&self) -> &[BoundaryFace] {
        &self.faces
    }

    /// Gauss-Newton for the closest point of face `fi` to `q`, from `st`.
    fn face_closest(&self, fi: usize, q: &Vector3<f64>, st0: [f64; 2]) -> (f64, [f64; 2], bool) {
        let bf = self.faces[fi];
        let [b, c] = bf.face.tangent_axes();
        let mesh = self.config.mesh;
        let mut st = st0;
        let eval =
            |st: [f64; 2]| mesh.eval_with_jacobian(self.config.x, bf.element, bf.face.xi(st));
        let (mut x, mut j) = eval(st);
        let mut r = x - q;
        let mut rn = r.norm();
        for _ in 0..40 {
            let (xs, xt) = (j.column(b).into_owned(), j.column(c).into_owned());
            let m = Matrix2::new(xs.dot(&xs), xs.dot(&xt), xs.dot(&xt), xt.dot(&xt));
            let g = Vector2::new(xs.dot(&r), xt.dot(&r));
            let Some(d) = m.lu().solve(&(-g)) else {
                break;
            };
            let mut lam = 1.0;
            let mut moved = false;
            for _ in 0..8 {
                let trial = [
                    (st[0] + lam * d[0]).clamp(0.0, 1.0),
                    (st[1] + lam * d[1]).clamp(0.0, 1.0),
                ];
                let (xt2, jt) = eval(trial);
                let rt = xt2 - q;
                if rt.norm() <= rn {
                    let step = (trial[0] - st[0]).abs().max((trial[1] - st[1]).abs());
                    st = trial;
                    x = xt2;
                    j = jt;
                    r = rt;
                    rn = r.norm();
                    moved = step > 1e-15;
                    break;
                }
                lam *= 0.5;
            }
            if !moved {
                break;
            }
        }
        let _ = x;
        let edge = st.iter().any(|&v| v <= 1e-12 || v >= 1.0 - 1e-12);
        (rn, st, edge)
    }

    /// Closest point of the part's surface to a part point `q`.
    fn part_closest(&self, q: &Vector3<f64>) -> (f64, usize, [f64; 2]) {
        let (proj, (tri, _)) = self
            .trimesh
            .project_local_point_and_get_location(to_parry(q), false);
        let tri = tri as usize;
        let (fi, sts) = self.tri_st[tri];
        let idx = self.trimesh.indices()[tri];
        let v = idx.map(|i| from_parry(self.trimesh.vertices()[i as usize]));
        let lam = barycentric(&from_parry(proj.point), &v);
        let st0 = [0, 1].map(|a| {
            (lam[0] * sts[0][a] + lam[1] * sts[1][a] + lam[2] * sts[2][a]).clamp(0.0, 1.0)
        });
        let fi = fi as usize;
        let (mut d, mut st, edge) = self.face_closest(fi, q, st0);
        let mut face = fi;
        if edge {
            for &g in &self.neighbours[fi] {
                let g = g as usize;
                let start = self.nearest_grid_st(g, q);
                let (dg, stg, _) = self.face_closest(g, q, start);
                if dg < d {
                    (d, st, face) = (dg, stg, g);
                }
            }
        }
        (d, face, st)
    }

    fn nearest_grid_st(&self, fi: usize, q: &Vector3<f64>) -> [f64; 2] {
        let n = self.n;
        let nv = (n + 1) * (n + 1);
        let verts = &self.trimesh.vertices()[fi * nv..(fi + 1) * nv];
        let mut best = (f64::INFINITY, 0usize);
        for (k, v) in verts.iter().enumerate() {
            let d = (from_parry(*v) - q).norm_squared();
            if d < best.0 {
                best = (d, k);
            }
        }
        [
            (best.1 % (n + 1)) as f64 / n as f64,
            (best.1 / (n + 1)) as f64 / n as f64,
        ]
    }

    /// The closest point of the surface (all mirror copies) to a world point.
    pub fn closest_point(&self, p: &Vector3<f64>) -> SurfaceProjection {
        let conf = &self.config;
        let (q, c0) = conf.to_part(p);
        let (mut best_d, mut best_face, mut best_st) = self.part_closest(&q);
        let mut best_mask = 0u32;
        for m in 1..conf.n_copies() {
            let bound = conf
                .mirrors
                .iter()
                .enumerate()
                .filter(|(i, _)| m >> i & 1 == 1)
                .map(|(_, mi)| mi.signed_distance(&q))
                .fold(0.0, f64::max);
            if bound >= best_d {
                continue;
            }
            let (d, f, st) = self.part_closest(&conf.from_part(&q, m));
            if d < best_d {
                (best_d, best_face, best_st, best_mask) = (d, f, st, m);
            }
        }
        let bf = self.faces[best_face];
        let x = conf.mesh.eval(conf.x, bf.element, bf.face.xi(best_st));
        let copy = c0 ^ best_mask;
        SurfaceProjection {
            point: conf.from_part(&x, copy),
            distance: best_d,
            face: bf,
            st: best_st,
            copy,
        }
    }

    /// Distance of a world point from the surface \[m\].
    pub fn distance(&self, p: &Vector3<f64>) -> f64 {
        self.closest_point(p).distance
    }

    /// Distances of a point cloud from the surface, with RMS, mean and max (parallel, order
    /// preserved). Errors on an empty cloud or a non-finite point.
    pub fn compare(&self, points: &[Vector3<f64>]) -> Result<SurfaceComparison> {
        if points.is_empty() {
            return Err(TrackingError::InvalidParameter {
                name: "point cloud size",
                value: 0.0,
                reason: "must not be empty",
            });
        }
        if let Some(p) = points.iter().find(|p| !p.iter().all(|c| c.is_finite())) {
            crate::error::finite_vec("point", p)?;
        }
        let distances: Vec<f64> = points.par_iter().map(|p| self.distance(p)).collect();
        let n = distances.len();
        let sum2: f64 = distances.iter().map(|d| d * d).sum();
        let sum: f64 = distances.iter().sum();
        Ok(SurfaceComparison {
            n,
            rms: (sum2 / n as f64).sqrt(),
            mean: sum / n as f64,
            max: distances.iter().cloned().fold(0.0, f64::max),
            distances,
        })
    }
}

/// Barycentric coordinates of a point (projected onto the triangle's plane).
fn barycentric(p: &Vector3<f64>, v: &[Vector3<f64>; 3]) -> [f64; 3] {
    let e0 = v[1] - v[0];
    let e1 = v[2] - v[0];
    let w = p - v[0];
    let (d00, d01, d11) = (e0.dot(&e0), e0.dot(&e1), e1.dot(&e1));
    let (d20, d21) = (w.dot(&e0), w.dot(&e1));
    let den = d00 * d11 - d01 * d01;
    if den == 0.0 || den.is_nan() {
        return [1.0, 0.0, 0.0];
    }
    let b = (d11 * d20 - d01 * d21) / den;
    let c = (d00 * d21 - d01 * d20) / den;
    [1.0 - b - c, b, c]
}
