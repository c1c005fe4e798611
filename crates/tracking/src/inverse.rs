//! Inverse mapping: which element and element coordinates `xi` a point of a configuration has,
//! hence which material point it is, and forward tracking of material points into other
//! configurations.
//!
//! # Algorithm
//!
//! A bounding volume hierarchy (parry3d-f64 [`Bvh`]) over the exact bounding boxes of the elements
//! in the configuration ([`Mesh::element_aabb`]: the hull of the tricubic's Bernstein net, or of
//! the trilinear element's nodes) gives the candidate elements whose box holds the point. For each
//! candidate, in order of the distance from the point to the nearest of `n^3` sample points of the
//! element, Newton's method solves `x(xi) = target`, starting from that sample's `xi`, with a
//! backtracking line search on `|x(xi) - target|` and the iterates clamped to `[-1/4, 5/4]^3`.
//! It converges when the residual is below `tolerance` times the element's size (box diagonal).
//! A converged `xi` inside `[-inside_tolerance, 1 + inside_tolerance]^3` is accepted (then clamped
//! into `[0, 1]^3`); the first candidate that converges strictly inside wins, else the one with
//! the smallest excursion within the tolerance. No candidate: the point is outside the body.

use crate::config::{Configuration, Location};
use crate::error::{Result, TrackingError};
use crate::poly::ElementPolys;
use nalgebra::{Matrix3, Vector3};
use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::math::Vector as PVec;
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy, BvhNode};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

#[cfg(doc)]
use mamma_hermite::Mesh;

/// Tolerances of [`InverseMap`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct InverseMapOptions {
    /// Newton converges when `|x(xi) - target| <= tolerance * element size` (box diagonal).
    /// Default `1e-12`.
    pub tolerance: f64,
    /// A converged `xi` is inside the element when every component lies in
    /// `[-inside_tolerance, 1 + inside_tolerance]`. Default `1e-10`.
    pub inside_tolerance: f64,
    /// Newton iterations per candidate element. Default 40.
    pub max_iterations: usize,
    /// Start points per element axis (`n^3` samples at `xi = (i + 1/2) / n`). Default 3.
    pub samples_per_axis: usize,
}

impl Default for InverseMapOptions {
    fn default() -> Self {
        Self {
            tolerance: 1e-12,
            inside_tolerance: 1e-10,
            max_iterations: 40,
            samples_per_axis: 3,
        }
    }
}

/// Convert a nalgebra vector to parry's (glam) vector.
pub(crate) fn to_parry(v: &Vector3<f64>) -> PVec {
    PVec::new(v.x, v.y, v.z)
}

/// Convert parry's (glam) vector to nalgebra.
pub(crate) fn from_parry(v: PVec) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// Lower and upper corner of an element's box and its sample points.
type ElementBox = (Vector3<f64>, Vector3<f64>, Vec<Vector3<f64>>);

/// Material points given on a smooth surface (a scanned or analytic skin, a nipple at the tip of
/// the ellipsoid) can lie just outside the discrete skin: the fitted phantom's skin lies within
/// 0.1 mm of its ellipsoid (docs/mesh.md), e.g. the tip (0, b, 0) is 3-5 um outside at levels
/// 2-3. The point-mapping functions ([`map_point`], [`map_points`], [`track_points`]) locate a
/// point outside the body but within this distance \[m\] of its surface at the nearest surface
/// point ([`InverseMap::locate_near`]); farther points are outside (`None`).
pub const SURFACE_SNAP_DISTANCE: f64 = 1e-4;

/// Whether `p` lies within `margin` of the node's box.
fn node_near(node: &BvhNode, p: &Vector3<f64>, margin: f64) -> bool {
    let (lo, hi) = (node.mins(), node.maxs());
    (0..3).all(|i| p[i] >= lo[i] - margin && p[i] <= hi[i] + margin)
}

fn node_contains(node: &BvhNode, p: &Vector3<f64>) -> bool {
    let (lo, hi) = (node.mins(), node.maxs());
    p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y && p.z >= lo.z && p.z <= hi.z
}

/// The inverse map of one configuration: locates points in its elements. Build it once per
/// configuration (cost: one bounding box and `n^3` evaluations per element); queries are
/// read-only and thread safe.
pub struct InverseMap<'a> {
    config: Configuration<'a>,
    options: InverseMapOptions,
    bvh: Bvh,
    polys: ElementPolys,
    size: Vec<f64>,
    sample_xi: Vec<[f64; 3]>,
    samples: Vec<Vector3<f64>>,
    bounds: (Vector3<f64>, Vector3<f64>),
}

/// Result of Newton in one element: `xi` (unclamped) and its excursion outside `[0, 1]^3`.
#[derive(Clone, Copy, Debug)]
struct Solve {
    xi: [f64; 3],
    excursion: f64,
}

fn excursion(xi: &[f64; 3]) -> f64 {
    xi.iter()
        .map(|&v| (-v).max(v - 1.0).max(0.0))
        .fold(0.0, f64::max)
}

fn clamp01(xi: [f64; 3]) -> [f64; 3] {
    xi.map(|v| v.clamp(0.0, 1.0))
}

impl<'a> InverseMap<'a> {
    /// Build the inverse map of a configuration with default tolerances.
    pub fn new(config: Configuration<'a>) -> Result<Self> {
        Self::with_options(config, InverseMapOptions::default())
    }

    /// Build the inverse map with explicit tolerances.
    pub fn with_options(config: Configuration<'a>, options: InverseMapOptions) -> Result<Self> {
        config.validate()?;
        crate::error::positive("tolerance", options.tolerance)?;
        if !(options.inside_tolerance >= 0.0 && options.inside_tolerance < 0.5) {
            return Err(TrackingError::InvalidParameter {
                name: "inside_tolerance",
                value: options.inside_tolerance,
                reason: "must be in [0, 0.5)",
            });
        }
        if options.max_iterations == 0 || options.samples_per_axis == 0 {
            return Err(TrackingError::InvalidParameter {
                name: "max_iterations / samples_per_axis",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        let mesh = config.mesh;
        let ne = mesh.n_elements();
        let n = options.samples_per_axis;
        let sample_xi: Vec<[f64; 3]> = (0..n * n * n)
            .map(|s| {
                let c = |i: usize| (i as f64 + 0.5) / n as f64;
                [c(s % n), c((s / n) % n), c(s / (n * n))]
            })
            .collect();
        let per_element: Vec<ElementBox> = (0..ne)
            .into_par_iter()
            .map(|e| {
                let (lo, hi) = mesh.element_aabb(config.x, e);
                let s = sample_xi
                    .iter()
                    .map(|xi| mesh.eval(config.x, e, *xi))
                    .collect();
                (lo, hi, s)
            })
            .collect();
        let mut size = Vec::with_capacity(ne);
        let mut samples = Vec::with_capacity(ne * sample_xi.len());
        let mut leaves = Vec::with_capacity(ne);
        let mut glo = Vector3::repeat(f64::INFINITY);
        let mut ghi = Vector3::repeat(f64::NEG_INFINITY);
        for (e, (lo, hi, s)) in per_element.into_iter().enumerate() {
            if !(lo.iter().chain(hi.iter()).all(|c| c.is_finite())) {
                return Err(TrackingError::DegenerateElement { element: e });
            }
            let d = (hi - lo).norm();
            // pad so that points on faces (and within the Newton tolerance) are never pruned
            let pad = Vector3::repeat(1e-9 * d + options.tolerance * d);
            leaves.push(Aabb::new(to_parry(&(lo - pad)), to_parry(&(hi + pad))));
            glo = glo.inf(&lo);
            ghi = ghi.sup(&hi);
            size.push(d);
            samples.extend(s);
        }
        let bvh = Bvh::from_leaves(BvhBuildStrategy::Binned, &leaves);
        let polys = ElementPolys::new(mesh, config.x);
        Ok(Self {
            config,
            options,
            bvh,
            polys,
            size,
            sample_xi,
            samples,
            bounds: (glo, ghi),
        })
    }

    /// The configuration this map inverts.
    pub fn configuration(&self) -> &Configuration<'a> {
        &self.config
    }

    /// The tolerances in use.
    pub fn options(&self) -> &InverseMapOptions {
        &self.options
    }

    /// Bounding box of the modelled part (without mirror copies) in this configuration \[m\].
    pub fn part_bounds(&self) -> (Vector3<f64>, Vector3<f64>) {
        self.bounds
    }

    /// Newton's method for `x(xi) = target` in element `e` from `xi0`.
    fn newton(&self, e: usize, target: &Vector3<f64>, xi0: [f64; 3]) -> Option<Solve> {
        let size = self.size[e];
        let tol = self.options.tolerance * size;
        let margin = 0.25;
        let mut xi = xi0;
        let (x, mut j) = self.polys.eval_with_jacobian(e, xi);
        let mut r = x - target;
        let mut rn = r.norm();
        let mut converged = rn <= tol;
        let mut it = 0;
        while !converged && it < self.options.max_iterations {
            it += 1;
            let delta = solve3(&j, &(-r))?;
            // close to the solution (a small Newton step) and the solution far outside the
            // element: the point belongs to another element
            let predicted: [f64; 3] = std::array::from_fn(|a| xi[a] + delta[a]);
            if delta.amax() < 0.01 && excursion(&predicted) > 0.05 {
                return None;
            }
            let mut lam = 1.0;
            loop {
                let trial: [f64; 3] =
                    std::array::from_fn(|a| (xi[a] + lam * delta[a]).clamp(-margin, 1.0 + margin));
                let (xt, jt) = self.polys.eval_with_jacobian(e, trial);
                let rt = xt - target;
                let rtn = rt.norm();
                if rtn < rn || rtn <= tol {
                    let step = (0..3).map(|a| (trial[a] - xi[a]).abs()).fold(0.0, f64::max);
                    xi = trial;
                    j = jt;
                    r = rt;
                    rn = rtn;
                    converged = rn <= tol || (step < 1e-15 && rn <= 1e-9 * size);
                    break;
                }
                lam *= 0.5;
                if lam < 1.0 / 64.0 {
                    // no decrease: at the round-off floor, or stuck against the clamp
                    if rn <= 1e-9 * size {
                        converged = true;
                        break;
                    }
                    return None;
                }
            }
        }
        if !converged {
            return None;
        }
        Some(Solve {
            xi,
            excursion: excursion(&xi),
        })
    }

    /// Position of element `e` at `xi` in this configuration (part coordinates), from the
    /// precomputed power-form element maps.
    pub(crate) fn eval_part(&self, e: usize, xi: [f64; 3]) -> Vector3<f64> {
        self.polys.eval(e, xi)
    }

    /// Try element `e` from its nearest sample (or from `start`).
    fn try_element(&self, e: usize, q: &Vector3<f64>, start: Option<[f64; 3]>) -> Option<Solve> {
        let xi0 = start.unwrap_or_else(|| self.nearest_sample(e, q).1);
        self.newton(e, q, xi0)
    }

    fn nearest_sample(&self, e: usize, q: &Vector3<f64>) -> (f64, [f64; 3]) {
        let ns = self.sample_xi.len();
        let mut best = (f64::INFINITY, self.sample_xi[0]);
        for (s, xi) in self.samples[e * ns..(e + 1) * ns]
            .iter()
            .zip(&self.sample_xi)
        {
            let d = (s - q).norm_squared();
            if d < best.0 {
                best = (d, *xi);
            }
        }
        best
    }

    /// Locate a point of the modelled part (no mirror reflection): element and `xi` in
    /// `[0, 1]^3`, or `None` outside the part.
    pub fn locate_in_part(&self, q: &Vector3<f64>) -> Option<(usize, [f64; 3])> {
        self.locate_in_part_hinted(q, None)
    }

    /// [`InverseMap::locate_in_part`] trying a hinted element and start `xi` first (e.g. the
    /// location of a nearby point). The answer is a valid location whatever the hint.
    pub fn locate_in_part_hinted(
        &self,
        q: &Vector3<f64>,
        hint: Option<(usize, [f64; 3])>,
    ) -> Option<(usize, [f64; 3])> {
        if !q.iter().all(|c| c.is_finite()) {
            return None;
        }
        let tol_in = self.options.inside_tolerance;
        let mut fallback: Option<(f64, usize, [f64; 3])> = None;
        let mut tried = usize::MAX;
        if let Some((e, xi)) = hint
            && e < self.size.len()
        {
            tried = e;
            if let Some(s) = self.try_element(e, q, Some(xi)) {
                if s.excursion == 0.0 {
                    return Some((e, s.xi));
                }
                if s.excursion <= tol_in {
                    fallback = Some((s.excursion, e, s.xi));
                }
            }
        }
        let mut cands: Vec<(f64, usize, [f64; 3])> = self
            .bvh
            .leaves(|n| node_contains(n, q))
            .map(|e| e as usize)
            .filter(|&e| e != tried)
            .map(|e| {
                let (d, xi) = self.nearest_sample(e, q);
                (d, e, xi)
            })
            .collect();
        cands.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for (_, e, xi0) in cands {
            if let Some(s) = self.newton(e, q, xi0) {
                if s.excursion == 0.0 {
                    return Some((e, s.xi));
                }
                if s.excursion <= tol_in && fallback.is_none_or(|f| s.excursion < f.0) {
                    fallback = Some((s.excursion, e, s.xi));
                }
            }
        }
        fallback.map(|(_, e, xi)| (e, clamp01(xi)))
    }

    /// Locate a point of the full body (world coordinates; mirrored copies are reflected into the
    /// part first). `None` when the point is outside the body.
    pub fn locate(&self, p: &Vector3<f64>) -> Option<Location> {
        self.locate_hinted(p, None)
    }

    /// [`InverseMap::locate`], and for a point outside the body the nearest surface point when it
    /// lies within `distance` \[m\] (the element solution clamped to `[0, 1]^3` closest to the
    /// point, among the elements whose box is within `distance`). `None` farther out.
    pub fn locate_near(&self, p: &Vector3<f64>, distance: f64) -> Option<Location> {
        if let Some(l) = self.locate(p) {
            return Some(l);
        }
        if !(distance > 0.0) || !p.iter().all(|c| c.is_finite()) {
            return None;
        }
        let (q, copy) = self.config.to_part(p);
        let mut best: Option<(f64, usize, [f64; 3])> = None;
        for e in self.bvh.leaves(|n| node_near(n, &q, distance)) {
            let e = e as usize;
            let Some(s) = self.newton(e, &q, self.nearest_sample(e, &q).1) else {
                continue;
            };
            let xi = clamp01(s.xi);
            let d = (self.polys.eval_with_jacobian(e, xi).0 - q).norm();
            if d <= distance && best.is_none_or(|b| d < b.0) {
                best = Some((d, e, xi));
            }
        }
        best.map(|(_, element, xi)| Location { element, xi, copy })
    }

    /// [`InverseMap::locate`] trying the element of a hint location first (used along rays).
    pub fn locate_hinted(&self, p: &Vector3<f64>, hint: Option<&Location>) -> Option<Location> {
        let (q, copy) = self.config.to_part(p);
        let h = hint.map(|l| (l.element, l.xi));
        self.locate_in_part_hinted(&q, h)
            .map(|(element, xi)| Location { element, xi, copy })
    }

    /// Locate many points in parallel (rayon); the output has the input's order and does not
    /// depend on the number of threads.
    pub fn locate_many(&self, points: &[Vector3<f64>]) -> Vec<Option<Location>> {
        points.par_iter().map(|p| self.locate(p)).collect()
    }

    /// The material point (position in `reference`) of a point `x` of this configuration; `None`
    /// outside the body. Errors if `reference` is not on the same mesh.
    pub fn material_point(
        &self,
        reference: &Configuration<'_>,
        x: &Vector3<f64>,
    ) -> Result<Option<Vector3<f64>>> {
        map_point(self, reference, x)
    }

    /// [`InverseMap::material_point`] for many points, in parallel, order preserved.
    pub fn material_points(
        &self,
        reference: &Configuration<'_>,
        xs: &[Vector3<f64>],
    ) -> Result<Vec<Option<Vector3<f64>>>> {
        map_points(self, reference, xs)
    }
}

/// Solve `J d = b` for a 3x3 matrix; `None` if singular or not finite.
pub(crate) fn solve3(j: &Matrix3<f64>, b: &Vector3<f64>) -> Option<Vector3<f64>> {
    let d = j.lu().solve(b)?;
    d.iter().all(|c| c.is_finite()).then_some(d)
}

/// Track a point: locate `p` in the configuration of `from` and evaluate the same material point
/// (element, `xi`, mirror copy) in `to`. With `from` built on the reference configuration this
/// maps a material point `X` to its deformed position; with `from` on a deformed state and `to`
/// the reference it gives the material point of a deformed point. A point just outside the body
/// (within [`SURFACE_SNAP_DISTANCE`]) is taken at the nearest surface point; `None` farther out.
pub fn map_point(
    from: &InverseMap<'_>,
    to: &Configuration<'_>,
    p: &Vector3<f64>,
) -> Result<Option<Vector3<f64>>> {
    from.configuration().check_compatible(to)?;
    Ok(from
        .locate_near(p, SURFACE_SNAP_DISTANCE)
        .map(|l| to.point(&l)))
}

/// [`map_point`] for many points, in parallel (rayon), order preserved, deterministic.
pub fn map_points(
    from: &InverseMap<'_>,
    to: &Configuration<'_>,
    points: &[Vector3<f64>],
) -> Result<Vec<Option<Vector3<f64>>>> {
    from.configuration().check_compatible(to)?;
    Ok(points
        .par_iter()
        .map(|p| {
            from.locate_near(p, SURFACE_SNAP_DISTANCE)
                .map(|l| to.point(&l))
        })
        .collect())
}

/// One material point tracked into another configuration.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrackedPoint {
    /// The point given (in the configuration of the map it was located with) \[m\].
    pub from: Vector3<f64>,
    /// Where it was found; `None` outside the body.
    pub location: Option<Location>,
    /// Its position in the target configuration \[m\].
    pub to: Option<Vector3<f64>>,
    /// `to - from` \[m\].
    pub displacement: Option<Vector3<f64>>,
}

/// Forward tracking of a point set: locate each point with `from`, evaluate it in `to` and report
/// positions and displacements (parallel, order preserved).
pub fn track_points(
    from: &InverseMap<'_>,
    to: &Configuration<'_>,
    points: &[Vector3<f64>],
) -> Result<Vec<TrackedPoint>> {
    from.configuration().check_compatible(to)?;
    Ok(points
        .par_iter()
        .map(|p| {
            let location = from.locate_near(p, SURFACE_SNAP_DISTANCE);
            let x = location.map(|l| to.point(&l));
            TrackedPoint {
                from: *p,
                location,
                to: x,
                displacement: x.map(|x| x - p),
            }
        })
        .collect())
}
