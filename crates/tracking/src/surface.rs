//! The closed boundary triangulation of a configuration and exact-once ray crossing: tissue path
//! lengths and the ray segments inside the body.
//!
//! # Robust crossing
//!
//! Each ray is an infinite line `o + t d` (unit `d`) with an orthonormal frame `(f1, f2, d)`.
//! Triangle vertices are projected once per ray into that frame, `p = ((v-o).f1, (v-o).f2)`, and
//! the ray pierces a triangle `abc` when the three edge functions `e_ab = p_a x p_b` (2D cross
//! product) have one sign. An edge function that is exactly zero (the line passes through the
//! projected edge) takes the sign it would have if the line were moved by an infinitesimal
//! `eps f1 + eps^2 f2` (simulation of simplicity); since `e_ab = -e_ba` exactly in floating point
//! and the rule is antisymmetric, a line through a shared edge or vertex of a closed surface is
//! counted exactly as the perturbed line would be: once per crossing, never zero or twice. A
//! triangle seen edge-on never counts. The crossing is an exit when the outward normal points
//! along `d`, an entry otherwise; entries and exits sorted by `t` give the segments inside.
//!
//! Mirror copies: the line is reflected into the part (origin, direction *and* frame, so the
//! perturbation is reflected with it and the copies stay consistent along the mirror planes), the
//! reflected frame's handedness flips the entry/exit sign, and the segments of all copies are
//! collected with their copy mask.

use crate::config::Configuration;
use crate::error::{Result, TrackingError};
use crate::inverse::to_parry;
use mamma_hermite::{BoundaryFace, Triangulation};
use nalgebra::Vector3;
use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy, BvhNode};
use std::collections::{BTreeSet, HashMap};

/// A line `origin + t direction` with an orthonormal frame `(f1, f2, direction)` used for the
/// exact-once crossing test.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line {
    /// A point on the line \[m\].
    pub origin: Vector3<f64>,
    /// Unit direction.
    pub direction: Vector3<f64>,
    /// First unit vector normal to the direction.
    pub f1: Vector3<f64>,
    /// Second unit vector normal to the direction and to `f1`.
    pub f2: Vector3<f64>,
}

impl Line {
    /// The line through `origin` along `direction` (normalised) with a frame chosen from the
    /// direction alone (so parallel lines share it).
    pub fn new(origin: Vector3<f64>, direction: Vector3<f64>) -> Result<Self> {
        crate::error::finite_vec("line origin", &origin)?;
        crate::error::finite_vec("line direction", &direction)?;
        let n = direction.norm();
        if n == 0.0 {
            return Err(TrackingError::InvalidParameter {
                name: "line direction",
                value: n,
                reason: "must be non-zero",
            });
        }
        let d = direction / n;
        // least aligned coordinate axis
        let a = (0..3)
            .min_by(|&i, &j| d[i].abs().total_cmp(&d[j].abs()))
            .unwrap_or(0);
        let mut e = Vector3::zeros();
        e[a] = 1.0;
        let f1 = d.cross(&e).normalize();
        let f2 = d.cross(&f1);
        Ok(Self {
            origin,
            direction: d,
            f1,
            f2,
        })
    }

    /// A line with an explicit frame (`f1`, `f2`, `direction` orthonormal, any handedness).
    pub fn with_frame(
        origin: Vector3<f64>,
        direction: Vector3<f64>,
        f1: Vector3<f64>,
        f2: Vector3<f64>,
    ) -> Result<Self> {
        for (name, v) in [("direction", direction), ("f1", f1), ("f2", f2)] {
            if (v.norm() - 1.0).abs() >= 1e-9 {
                return Err(TrackingError::InvalidParameter {
                    name: "line frame",
                    value: v.norm(),
                    reason: if name == "direction" {
                        "direction must be a unit vector"
                    } else {
                        "frame vectors must be unit vectors"
                    },
                });
            }
        }
        if direction.dot(&f1).abs() > 1e-9
            || direction.dot(&f2).abs() > 1e-9
            || f1.dot(&f2).abs() > 1e-9
        {
            return Err(TrackingError::InvalidParameter {
                name: "line frame",
                value: direction.dot(&f1),
                reason: "frame must be orthogonal",
            });
        }
        crate::error::finite_vec("line origin", &origin)?;
        Ok(Self {
            origin,
            direction,
            f1,
            f2,
        })
    }

    /// The point at parameter `t` \[m\].
    pub fn at(&self, t: f64) -> Vector3<f64> {
        self.origin + self.direction * t
    }

    /// The parameter range `[t0, t1]` of the line inside an axis-aligned box, if any.
    pub fn clip_to_box(&self, lo: &Vector3<f64>, hi: &Vector3<f64>) -> Option<(f64, f64)> {
        slab(&self.origin, &self.direction, lo, hi)
    }
}

fn slab(
    o: &Vector3<f64>,
    d: &Vector3<f64>,
    lo: &Vector3<f64>,
    hi: &Vector3<f64>,
) -> Option<(f64, f64)> {
    let mut t0 = f64::NEG_INFINITY;
    let mut t1 = f64::INFINITY;
    for a in 0..3 {
        if d[a] == 0.0 {
            if o[a] < lo[a] || o[a] > hi[a] {
                return None;
            }
        } else {
            let inv = 1.0 / d[a];
            let (mut ta, mut tb) = ((lo[a] - o[a]) * inv, (hi[a] - o[a]) * inv);
            if ta > tb {
                std::mem::swap(&mut ta, &mut tb);
            }
            t0 = t0.max(ta);
            t1 = t1.min(tb);
            if t0 > t1 {
                return None;
            }
        }
    }
    Some((t0, t1))
}

fn node_hit(node: &BvhNode, o: &Vector3<f64>, d: &Vector3<f64>) -> bool {
    let (lo, hi) = (node.mins(), node.maxs());
    slab(
        o,
        d,
        &Vector3::new(lo.x, lo.y, lo.z),
        &Vector3::new(hi.x, hi.y, hi.z),
    )
    .is_some()
}

/// A piece of a line inside the body: parameters `t0 < t1` along the line and the mirror copy it
/// crosses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// Entry parameter \[m\].
    pub t0: f64,
    /// Exit parameter \[m\].
    pub t1: f64,
    /// Mirror copy mask.
    pub copy: u32,
}

impl Segment {
    /// Length `t1 - t0` \[m\].
    pub fn length(&self) -> f64 {
        self.t1 - self.t0
    }
}

/// The crossings of one line with the body: the segments inside (sorted by copy, then `t0`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Crossings {
    /// Segments inside the body.
    pub segments: Vec<Segment>,
    /// False when entries and exits did not pair up for some copy (a surface defect; the
    /// segments are then those of the running inside count).
    pub consistent: bool,
}

impl Crossings {
    /// Total length inside the body \[m\].
    pub fn path_length(&self) -> f64 {
        self.segments.iter().map(Segment::length).sum()
    }
}

/// The closed boundary triangulation of a configuration's part (every boundary face of every
/// face set, so the part is closed) with a BVH over its triangles.
pub struct BodySurface {
    triangulation: Triangulation,
    faces: Vec<BoundaryFace>,
    bvh: Bvh,
    mirrors: Vec<crate::config::Mirror>,
}

/// Sign of an edge function with the symbolic perturbation rule for exact zeros.
#[inline]
fn edge_sign(pa: [f64; 2], pb: [f64; 2]) -> i8 {
    let e = pa[0] * pb[1] - pa[1] * pb[0];
    if e > 0.0 {
        1
    } else if e < 0.0 {
        -1
    } else {
        // the line moved by delta = (eps, eps^2): e' = cross(b - a, delta)
        let dx = pb[0] - pa[0];
        let dy = pb[1] - pa[1];
        if dy != 0.0 {
            if dy < 0.0 { 1 } else { -1 }
        } else if dx > 0.0 {
            1
        } else if dx < 0.0 {
            -1
        } else {
            0
        }
    }
}

impl BodySurface {
    /// Triangulate every boundary face of the configuration's mesh (all face sets) with
    /// `subdivisions x subdivisions` quadrilaterals per face. Errors if the result is not closed.
    pub fn new(config: &Configuration<'_>, subdivisions: usize) -> Result<Self> {
        config.validate()?;
        if subdivisions == 0 {
            return Err(TrackingError::InvalidParameter {
                name: "subdivisions",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        let faces: Vec<BoundaryFace> = config
            .mesh
            .face_sets()
            .values()
            .flatten()
            .copied()
            .collect::<BTreeSet<_>>()
            .into_iter()
            .collect();
        let triangulation = config.mesh.tessellate(&faces, config.x, subdivisions);
        // closedness: every directed edge has its reverse
        let mut edges: HashMap<(u32, u32), i32> = HashMap::new();
        for t in &triangulation.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let key = (a.min(b), a.max(b));
                *edges.entry(key).or_default() += if a < b { 1 } else { -1 };
            }
        }
        let open = edges.values().filter(|&&c| c != 0).count();
        if open > 0 {
            return Err(TrackingError::OpenSurface { open_edges: open });
        }
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for v in &triangulation.vertices {
            lo = lo.inf(v);
            hi = hi.sup(v);
        }
        let pad = Vector3::repeat(1e-9 * (hi - lo).norm());
        let leaves: Vec<Aabb> = triangulation
            .triangles
            .iter()
            .map(|t| {
                let v = t.map(|i| triangulation.vertices[i as usize]);
                let l = v[0].inf(&v[1]).inf(&v[2]) - pad;
                let h = v[0].sup(&v[1]).sup(&v[2]) + pad;
                Aabb::new(to_parry(&l), to_parry(&h))
            })
            .collect();
        let bvh = Bvh::from_leaves(BvhBuildStrategy::Binned, &leaves);
        Ok(Self {
            triangulation,
            faces,
            bvh,
            mirrors: config.mirrors.clone(),
        })
    }

    /// The triangulation (part only, outward counter-clockwise triangles).
    pub fn triangulation(&self) -> &Triangulation {
        &self.triangulation
    }

    /// The boundary faces triangulated (indexed by `triangulation().triangle_face`).
    pub fn faces(&self) -> &[BoundaryFace] {
        &self.faces
    }

    /// The mirror planes the body is extended with.
    pub fn mirrors(&self) -> &[crate::config::Mirror] {
        &self.mirrors
    }

    /// Bounding box of the full body (all mirror copies) \[m\].
    pub fn full_bounds(&self) -> (Vector3<f64>, Vector3<f64>) {
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for c in 0..(1u32 << self.mirrors.len()) {
            for v in &self.triangulation.vertices {
                let p = self.reflect(v, c);
                lo = lo.inf(&p);
                hi = hi.sup(&p);
            }
        }
        (lo, hi)
    }

    fn reflect(&self, p: &Vector3<f64>, copy: u32) -> Vector3<f64> {
        let mut q = *p;
        for (i, m) in self.mirrors.iter().enumerate() {
            if copy >> i & 1 == 1 {
                q = m.reflect(&q);
            }
        }
        q
    }

    fn reflect_vector(&self, p: &Vector3<f64>, copy: u32) -> Vector3<f64> {
        let mut q = *p;
        for (i, m) in self.mirrors.iter().enumerate() {
            if copy >> i & 1 == 1 {
                q = m.reflect_vector(&q);
            }
        }
        q
    }

    /// Signed crossings `(t, +1 exit / -1 entry)` of a line (already in part coordinates) with
    /// the part's surface.
    fn part_hits(&self, line: &Line, hits: &mut Vec<(f64, i8)>) {
        let o = line.origin;
        let d = line.direction;
        let (f1, f2) = (line.f1, line.f2);
        let sigma: i8 = if f1.cross(&f2).dot(&d) > 0.0 { 1 } else { -1 };
        let verts = &self.triangulation.vertices;
        let project = |i: u32| {
            let w = verts[i as usize] - o;
            ([w.dot(&f1), w.dot(&f2)], w.dot(&d))
        };
        for leaf in self.bvh.leaves(|n| node_hit(n, &o, &d)) {
            let tri = self.triangulation.triangles[leaf as usize];
            let (pa, za) = project(tri[0]);
            let (pb, zb) = project(tri[1]);
            let (pc, zc) = project(tri[2]);
            let sab = edge_sign(pa, pb);
            let sbc = edge_sign(pb, pc);
            let sca = edge_sign(pc, pa);
            if sab == 0 || sab != sbc || sbc != sca {
                continue;
            }
            let eab = pa[0] * pb[1] - pa[1] * pb[0];
            let ebc = pb[0] * pc[1] - pb[1] * pc[0];
            let eca = pc[0] * pa[1] - pc[1] * pa[0];
            let det = eab + ebc + eca;
            if det == 0.0 || !det.is_finite() {
                continue;
            }
            let t = (ebc * za + eca * zb + eab * zc) / det;
            hits.push((t, sab * sigma));
        }
    }

    /// The segments of a (full-body, world) line inside the body, all mirror copies.
    pub fn crossings(&self, line: &Line) -> Crossings {
        let mut out = Crossings {
            segments: Vec::new(),
            consistent: true,
        };
        let mut hits = Vec::new();
        for copy in 0..(1u32 << self.mirrors.len()) {
            // the image of the line under the copy's reflection, frame included
            let l = Line {
                origin: self.reflect(&line.origin, copy),
                direction: self.reflect_vector(&line.direction, copy),
                f1: self.reflect_vector(&line.f1, copy),
                f2: self.reflect_vector(&line.f2, copy),
            };
            hits.clear();
            self.part_hits(&l, &mut hits);
            if hits.is_empty() {
                continue;
            }
            // entries before exits at equal t (a grazing touch gives an empty segment)
            hits.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            let mut depth = 0i32;
            let mut start = 0.0;
            for &(t, s) in &hits {
                if s < 0 {
                    depth += 1;
                    if depth == 1 {
                        start = t;
                    }
                } else {
                    depth -= 1;
                    if depth == 0 {
                        if t > start {
                            out.segments.push(Segment {
                                t0: start,
                                t1: t,
                                copy,
                            });
                        }
                    } else if depth < 0 {
                        out.consistent = false;
                        depth = 0;
                    }
                }
            }
            if depth != 0 {
                out.consistent = false;
            }
        }
        out
    }

    /// Tissue path length of a line through the full body \[m\].
    pub fn path_length(&self, line: &Line) -> f64 {
        self.crossings(line).path_length()
    }
}
