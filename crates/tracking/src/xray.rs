//! Simulated mammograms: X-ray projection of a configuration onto a detector plane with
//! Beer-Lambert attenuation, tissue and inclusion path lengths per pixel.
//!
//! Conventions (see `docs/tracking.md`): SI units; the detector plane holds `origin` (the corner
//! of pixel `(0, 0)`), pixel `(i, j)` (column `i` along `u`, row `j` along `v`) covers
//! `origin + [i, i+1] p u + [j, j+1] p v` and its ray passes through its centre; `normal` is the
//! beam direction (from the source towards the detector). The line integral through the body is
//! `A = mu_tissue L_tissue + sum_k (mu_k - mu_tissue) L_k` (an inclusion replaces the tissue it
//! occupies) and the transmitted intensity `I / I0 = exp(-A)`. With tissue regions
//! ([`View::render_regions`], [`crate::attenuation`]) `A = int mu(X) ds` instead, the inclusions
//! a diagnostic channel only.

use crate::attenuation::AttenuationMap;
use crate::config::{Configuration, Location};
use crate::error::{Result, TrackingError, finite_vec, positive};
use crate::inverse::InverseMap;
use crate::surface::{BodySurface, Crossings, Line};
use image::{ImageBuffer, Luma};
use nalgebra::Vector3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The X-ray beam geometry.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Beam {
    /// Parallel rays along the detector normal (the default).
    #[default]
    Parallel,
    /// A point source at `distance` \[m\] from the detector centre, on the side opposite to the
    /// normal: `source = centre - distance * normal`. Each pixel's ray runs from the source
    /// through the pixel centre; the body must lie between source and detector.
    PointSource {
        /// Source-to-detector distance \[m\].
        distance: f64,
    },
}

/// The detector: a rectangle of square pixels in a plane, and the beam.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DetectorSpec {
    /// Beam direction, unit, from the source towards the detector (e.g. the plate normal).
    pub normal: Vector3<f64>,
    /// World position of the outer corner of pixel `(0, 0)` \[m\].
    pub origin: Vector3<f64>,
    /// Unit vector along the pixel columns index `i` (image x).
    pub u: Vector3<f64>,
    /// Unit vector along the pixel rows index `j` (image y), normal to `u` and to `normal`.
    pub v: Vector3<f64>,
    /// Pixel edge length \[m\].
    pub pixel_size: f64,
    /// Number of pixels `[along u, along v]` (image width, height).
    pub extent: [usize; 2],
    /// Beam geometry.
    pub beam: Beam,
}

impl DetectorSpec {
    /// Check unit, orthogonal axes, positive pixel size and extent, and the beam.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [("normal", self.normal), ("u", self.u), ("v", self.v)] {
            finite_vec("detector axis", &v)?;
            if (v.norm() - 1.0).abs() > 1e-9 {
                return Err(TrackingError::Detector(format!(
                    "{name} must be a unit vector (|{name}| = {})",
                    v.norm()
                )));
            }
        }
        finite_vec("detector origin", &self.origin)?;
        if self.normal.dot(&self.u).abs() > 1e-9
            || self.normal.dot(&self.v).abs() > 1e-9
            || self.u.dot(&self.v).abs() > 1e-9
        {
            return Err(TrackingError::Detector(
                "normal, u and v must be mutually orthogonal".into(),
            ));
        }
        positive("pixel_size", self.pixel_size)?;
        if self.extent[0] == 0 || self.extent[1] == 0 || self.extent.iter().any(|&n| n > 1 << 16) {
            return Err(TrackingError::Detector(format!(
                "extent {:?} must be 1..=65536 pixels per side",
                self.extent
            )));
        }
        if let Beam::PointSource { distance } = self.beam {
            positive("source distance", distance)?;
        }
        Ok(())
    }

    /// A parallel-beam detector of `extent` pixels whose central pixel (for odd extents; the pixel
    /// corner for even ones) is centred on the line through `centre` along `normal`; `v = normal x u`.
    pub fn centred_on(
        centre: Vector3<f64>,
        normal: Vector3<f64>,
        u: Vector3<f64>,
        pixel_size: f64,
        extent: [usize; 2],
    ) -> Result<Self> {
        let v = normal.cross(&u);
        let origin = centre
            - u * (extent[0] as f64 * 0.5 * pixel_size)
            - v * (extent[1] as f64 * 0.5 * pixel_size);
        let d = Self {
            normal,
            origin,
            u,
            v,
            pixel_size,
            extent,
            beam: Beam::Parallel,
        };
        d.validate()?;
        Ok(d)
    }

    /// Number of pixels.
    pub fn n_pixels(&self) -> usize {
        self.extent[0] * self.extent[1]
    }

    /// Index of pixel `(i, j)` in the row-major images (`j * width + i`).
    pub fn index(&self, i: usize, j: usize) -> usize {
        j * self.extent[0] + i
    }

    /// World position of the detector point at continuous pixel coordinates `(s, t)` (pixel
    /// `(i, j)` spans `[i, i+1] x [j, j+1]`, its centre is `(i + 1/2, j + 1/2)`) \[m\].
    pub fn point(&self, s: f64, t: f64) -> Vector3<f64> {
        self.origin + self.u * (s * self.pixel_size) + self.v * (t * self.pixel_size)
    }

    /// Continuous pixel coordinates `(s, t)` of the projection of a world point on the detector
    /// along the beam.
    pub fn project(&self, p: &Vector3<f64>) -> [f64; 2] {
        let q = match self.beam {
            Beam::Parallel => *p,
            Beam::PointSource { .. } => {
                let s = self.source();
                let d = p - s;
                let w = d.dot(&self.normal);
                s + d * ((self.origin - s).dot(&self.normal) / w)
            }
        };
        let r = q - self.origin;
        [
            r.dot(&self.u) / self.pixel_size,
            r.dot(&self.v) / self.pixel_size,
        ]
    }

    /// The point source position `centre - distance * normal` for [`Beam::PointSource`]; for a
    /// parallel beam the detector centre \[m\].
    pub fn source(&self) -> Vector3<f64> {
        let c = self.point(self.extent[0] as f64 * 0.5, self.extent[1] as f64 * 0.5);
        match self.beam {
            Beam::Parallel => c,
            Beam::PointSource { distance } => c - self.normal * distance,
        }
    }

    /// The ray through the detector point at continuous pixel coordinates `(s, t)`.
    pub fn ray(&self, s: f64, t: f64) -> Result<Line> {
        let p = self.point(s, t);
        match self.beam {
            Beam::Parallel => Line::new(p, self.normal),
            Beam::PointSource { .. } => Line::new(p, p - self.source()),
        }
    }

    /// The world-coordinate affine map of the pixel grid, for the sidecar.
    fn sidecar_geometry(&self) -> DetectorSidecar {
        DetectorSidecar {
            origin: self.origin.into(),
            u: self.u.into(),
            v: self.v.into(),
            normal: self.normal.into(),
            pixel_size: self.pixel_size,
            width: self.extent[0],
            height: self.extent[1],
            beam: self.beam,
            pixel_to_world:
                "world(i, j) = origin + (i + 0.5) * pixel_size * u + (j + 0.5) * pixel_size * v \
                 (pixel centre; i = column = image x, j = row = image y)"
                    .into(),
        }
    }
}

/// The shape of an inclusion, in the reference configuration (full-body world coordinates).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "kebab-case")]
pub enum Shape {
    /// A ball.
    Sphere {
        /// Centre `X0` \[m\].
        centre: Vector3<f64>,
        /// Radius \[m\].
        radius: f64,
    },
    /// An axis-aligned cube.
    Cube {
        /// Centre \[m\].
        centre: Vector3<f64>,
        /// Half edge length \[m\].
        half_size: f64,
    },
}

impl Shape {
    /// Whether a reference point lies in the shape (closed).
    pub fn contains(&self, x: &Vector3<f64>) -> bool {
        match *self {
            Shape::Sphere { centre, radius } => (x - centre).norm_squared() <= radius * radius,
            Shape::Cube { centre, half_size } => (x - centre).amax() <= half_size,
        }
    }

    /// The centre \[m\].
    pub fn centre(&self) -> Vector3<f64> {
        match *self {
            Shape::Sphere { centre, .. } | Shape::Cube { centre, .. } => centre,
        }
    }

    /// Reference volume \[m^3\].
    pub fn volume(&self) -> f64 {
        match *self {
            Shape::Sphere { radius, .. } => 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3),
            Shape::Cube { half_size, .. } => (2.0 * half_size).powi(3),
        }
    }

    fn size(&self) -> f64 {
        match *self {
            Shape::Sphere { radius, .. } => radius,
            Shape::Cube { half_size, .. } => half_size,
        }
    }

    /// Points on the surface (for the deformed bounding box).
    pub fn surface_samples(&self) -> Vec<Vector3<f64>> {
        let mut out = Vec::new();
        match *self {
            Shape::Sphere { centre, radius } => {
                let (nt, np) = (16usize, 32usize);
                out.push(centre + Vector3::new(0.0, 0.0, radius));
                out.push(centre - Vector3::new(0.0, 0.0, radius));
                for it in 1..nt {
                    let th = std::f64::consts::PI * it as f64 / nt as f64;
                    for ip in 0..np {
                        let ph = 2.0 * std::f64::consts::PI * ip as f64 / np as f64;
                        out.push(
                            centre
                                + Vector3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos())
                                    * radius,
                        );
                    }
                }
            }
            Shape::Cube { centre, half_size } => {
                let n = 8usize;
                for axis in 0..3 {
                    for side in [-1.0, 1.0] {
                        for a in 0..=n {
                            for b in 0..=n {
                                let mut p = Vector3::zeros();
                                p[axis] = side;
                                p[(axis + 1) % 3] = 2.0 * a as f64 / n as f64 - 1.0;
                                p[(axis + 2) % 3] = 2.0 * b as f64 / n as f64 - 1.0;
                                out.push(centre + p * half_size);
                            }
                        }
                    }
                }
            }
        }
        out
    }

    fn validate(&self) -> Result<()> {
        finite_vec("inclusion centre", &self.centre())?;
        positive("inclusion size", self.size())?;
        Ok(())
    }
}

/// An inclusion (tumour): a region of the reference configuration with its own attenuation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Inclusion {
    /// The region in the reference configuration.
    pub shape: Shape,
    /// Linear attenuation coefficient inside \[1/m\] (it replaces the tissue's).
    pub mu: f64,
}

/// Rendering parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RenderOptions {
    /// Linear attenuation coefficient of the tissue \[1/m\]. Default 60 /m (0.06 /mm, a 50 %
    /// glandular breast near 20 keV).
    pub tissue_mu: f64,
    /// Spacing of the samples along a ray inside an inclusion's deformed bounding box \[m\].
    /// Default 0.25 mm.
    pub inclusion_spacing: f64,
    /// The inclusion boundary between two samples of different membership is found by bisection
    /// to this length \[m\]. Default 1e-9 m.
    pub bisection_tolerance: f64,
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            tissue_mu: 60.0,
            inclusion_spacing: 0.25e-3,
            bisection_tolerance: 1e-9,
        }
    }
}

/// A configuration prepared for X-ray imaging and back-projection (the body state of one
/// mammographic view): its inverse map and its closed boundary triangulation.
pub struct View<'a> {
    map: InverseMap<'a>,
    surface: BodySurface,
}

/// Tissue paths, inclusion paths and consistency of one pixel's ray.
type PixelResult = (Vec<f64>, Vec<f64>, bool);

/// An inclusion as seen in one configuration: its deformed bounding box.
#[derive(Clone, Copy, Debug, PartialEq)]
struct DeformedInclusion {
    lo: Vector3<f64>,
    hi: Vector3<f64>,
}

impl<'a> View<'a> {
    /// Prepare a configuration: build its inverse map and triangulate its boundary with
    /// `subdivisions x subdivisions` quadrilaterals per face.
    pub fn new(config: Configuration<'a>, subdivisions: usize) -> Result<Self> {
        let surface = BodySurface::new(&config, subdivisions)?;
        let map = InverseMap::new(config)?;
        Ok(Self { map, surface })
    }

    /// Prepare a configuration from an existing inverse map.
    pub fn from_map(map: InverseMap<'a>, subdivisions: usize) -> Result<Self> {
        let surface = BodySurface::new(map.configuration(), subdivisions)?;
        Ok(Self { map, surface })
    }

    /// The inverse map.
    pub fn inverse_map(&self) -> &InverseMap<'a> {
        &self.map
    }

    /// The configuration.
    pub fn configuration(&self) -> &Configuration<'a> {
        self.map.configuration()
    }

    /// The closed boundary triangulation.
    pub fn surface(&self) -> &BodySurface {
        &self.surface
    }

    /// A parallel-beam detector along `normal` covering the whole body (all mirror copies) with a
    /// `margin` \[m\] on every side, placed just beyond the body; `v = normal x u`.
    pub fn fit_detector(
        &self,
        normal: Vector3<f64>,
        u: Vector3<f64>,
        pixel_size: f64,
        margin: f64,
    ) -> Result<DetectorSpec> {
        positive("pixel_size", pixel_size)?;
        if !(margin >= 0.0 && margin.is_finite()) {
            return Err(TrackingError::InvalidParameter {
                name: "margin",
                value: margin,
                reason: "must be finite and >= 0",
            });
        }
        let v = normal.cross(&u);
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        let tri = self.surface.triangulation();
        let conf = self.configuration();
        for c in 0..conf.n_copies() {
            for p in &tri.vertices {
                let q = conf.from_part(p, c);
                for (a, axis) in [u, v, normal].iter().enumerate() {
                    let w = q.dot(axis);
                    lo[a] = lo[a].min(w);
                    hi[a] = hi[a].max(w);
                }
            }
        }
        let extent = [0, 1].map(|a| ((hi[a] - lo[a] + 2.0 * margin) / pixel_size).ceil() as usize);
        let origin = u * (lo[0] - margin) + v * (lo[1] - margin) + normal * (hi[2] + margin);
        let d = DetectorSpec {
            normal,
            origin,
            u,
            v,
            pixel_size,
            extent: extent.map(|n| n.max(1)),
            beam: Beam::Parallel,
        };
        d.validate()?;
        Ok(d)
    }

    /// The segments of a line inside the body.
    pub fn crossings(&self, line: &Line) -> Crossings {
        self.surface.crossings(line)
    }

    /// Locate a full-body point of this configuration.
    pub fn locate(&self, p: &Vector3<f64>) -> Option<Location> {
        self.map.locate(p)
    }

    fn deformed_inclusion(
        &self,
        reference: &InverseMap<'_>,
        index: usize,
        inc: &Inclusion,
        spacing: f64,
    ) -> Result<DeformedInclusion> {
        inc.shape.validate()?;
        if !(inc.mu >= 0.0 && inc.mu.is_finite()) {
            return Err(TrackingError::InvalidParameter {
                name: "inclusion mu",
                value: inc.mu,
                reason: "must be finite and >= 0",
            });
        }
        let samples = inc.shape.surface_samples();
        let conf = self.configuration();
        let mapped: Vec<Vector3<f64>> = samples
            .par_iter()
            .filter_map(|x| reference.locate(x).map(|l| conf.point(&l)))
            .collect();
        if mapped.is_empty() {
            return Err(TrackingError::InclusionOutside { index });
        }
        let mut lo = mapped[0];
        let mut hi = mapped[0];
        for p in &mapped {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        // the sampled surface can miss the extreme points between samples: pad generously
        let pad = Vector3::repeat(0.15 * (hi - lo).amax() + spacing);
        Ok(DeformedInclusion {
            lo: lo - pad,
            hi: hi + pad,
        })
    }

    /// Path length of `line` inside the inclusion `shape` (reference region), sampling within
    /// the deformed box `di`, within the body segments of `cr`.
    fn inclusion_path(
        &self,
        reference: &InverseMap<'_>,
        line: &Line,
        cr: &Crossings,
        shape: &Shape,
        di: &DeformedInclusion,
        opts: &RenderOptions,
    ) -> f64 {
        let Some((a, b)) = line.clip_to_box(&di.lo, &di.hi) else {
            return 0.0;
        };
        let conf = self.configuration();
        let mut total = 0.0;
        for seg in &cr.segments {
            let s0 = seg.t0.max(a);
            let s1 = seg.t1.min(b);
            if s1 <= s0 {
                continue;
            }
            let mut hint: Option<(usize, [f64; 3])> = None;
            let member = |t: f64, hint: &mut Option<(usize, [f64; 3])>| -> bool {
                let q = conf.from_part(&line.at(t), seg.copy);
                match self.map.locate_in_part_hinted(&q, *hint) {
                    Some((e, xi)) => {
                        *hint = Some((e, xi));
                        let x = reference.eval_part(e, xi);
                        shape.contains(&reference.configuration().from_part(&x, seg.copy))
                    }
                    None => false,
                }
            };
            let n = ((s1 - s0) / opts.inclusion_spacing).ceil().max(1.0) as usize;
            let h = (s1 - s0) / n as f64;
            let ts: Vec<f64> = (0..=n)
                .map(|k| if k == n { s1 } else { s0 + h * k as f64 })
                .collect();
            let ms: Vec<bool> = ts.iter().map(|&t| member(t, &mut hint)).collect();
            let mut start = if ms[0] { Some(s0) } else { None };
            for k in 0..n {
                if ms[k] == ms[k + 1] {
                    continue;
                }
                let (mut lo, mut hi) = (ts[k], ts[k + 1]);
                let mut hh = hint;
                for _ in 0..64 {
                    if hi - lo <= opts.bisection_tolerance {
                        break;
                    }
                    let mid = 0.5 * (lo + hi);
                    if member(mid, &mut hh) == ms[k] {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                let tc = 0.5 * (lo + hi);
                if ms[k + 1] {
                    start = Some(tc);
                } else if let Some(s) = start.take() {
                    total += tc - s;
                }
            }
            if let Some(s) = start {
                total += s1 - s;
            }
        }
        total
    }

    /// Render a simulated mammogram of this configuration. `reference` is the inverse map of the
    /// reference configuration (the inclusions are defined there; it forward-maps their surface
    /// samples into this configuration to bound the sampling). One tissue attenuation
    /// (`options.tissue_mu`), each inclusion replacing it where it lies. Parallel over rows
    /// (rayon), deterministic.
    pub fn render(
        &self,
        detector: &DetectorSpec,
        reference: &InverseMap<'_>,
        inclusions: &[Inclusion],
        options: &RenderOptions,
    ) -> Result<Mammogram> {
        let tissue = AttenuationMap::homogeneous(options.tissue_mu)?;
        self.render_impl(detector, reference, inclusions, &tissue, options, true)
    }

    /// Render a simulated mammogram with attenuation per tissue region: `A = int mu(X) ds`
    /// along each ray, `X` the material point of the ray sample (see
    /// [`crate::attenuation`]), so a tumour region shows by its contrast alone. The inclusions
    /// are a diagnostic channel only: their path images are computed, they do not attenuate.
    /// `options.tissue_mu` is not used (the default tissue is `attenuation`'s tissue 0).
    pub fn render_regions(
        &self,
        detector: &DetectorSpec,
        reference: &InverseMap<'_>,
        attenuation: &AttenuationMap,
        inclusions: &[Inclusion],
        options: &RenderOptions,
    ) -> Result<Mammogram> {
        self.render_impl(detector, reference, inclusions, attenuation, options, false)
    }

    /// The shared renderer: `inclusions_attenuate` selects the old model (inclusions replace the
    /// tissue) or the diagnostic-only inclusion channel.
    fn render_impl(
        &self,
        detector: &DetectorSpec,
        reference: &InverseMap<'_>,
        inclusions: &[Inclusion],
        tissue: &AttenuationMap,
        options: &RenderOptions,
        inclusions_attenuate: bool,
    ) -> Result<Mammogram> {
        detector.validate()?;
        positive("tissue_mu", options.tissue_mu)?;
        positive("inclusion_spacing", options.inclusion_spacing)?;
        positive("bisection_tolerance", options.bisection_tolerance)?;
        self.configuration()
            .check_compatible(reference.configuration())?;
        let boxes: Vec<DeformedInclusion> = inclusions
            .iter()
            .enumerate()
            .map(|(k, inc)| self.deformed_inclusion(reference, k, inc, options.inclusion_spacing))
            .collect::<Result<_>>()?;
        let bounds = tissue.sampling_bounds(&self.map, reference);
        let [nx, ny] = detector.extent;
        let rows: Vec<Result<Vec<PixelResult>>> = (0..ny)
            .into_par_iter()
            .map(|j| {
                (0..nx)
                    .map(|i| {
                        let line = detector.ray(i as f64 + 0.5, j as f64 + 0.5)?;
                        let cr = self.surface.crossings(&line);
                        let mut lt = vec![0.0; tissue.n_tissues()];
                        for seg in &cr.segments {
                            tissue.add_segment_paths(
                                &self.map, reference, &line, seg, &bounds, &mut lt,
                            );
                        }
                        let li: Vec<f64> = inclusions
                            .iter()
                            .zip(&boxes)
                            .map(|(inc, b)| {
                                self.inclusion_path(reference, &line, &cr, &inc.shape, b, options)
                            })
                            .collect();
                        Ok((lt, li, cr.consistent))
                    })
                    .collect()
            })
            .collect();
        let mut m = Mammogram {
            detector: *detector,
            tissue_mu: tissue.mu(0),
            inclusions: inclusions.to_vec(),
            tissue_path: Vec::with_capacity(nx * ny),
            tissue_paths: vec![Vec::with_capacity(nx * ny); tissue.n_tissues()],
            inclusion_path: vec![Vec::with_capacity(nx * ny); inclusions.len()],
            attenuation: Vec::with_capacity(nx * ny),
            inconsistent_rays: 0,
        };
        for row in rows {
            for (lt, li, ok) in row? {
                let mut a: f64 = (0..lt.len()).map(|t| tissue.mu(t) * lt[t]).sum();
                for (k, l) in li.iter().enumerate() {
                    if inclusions_attenuate {
                        a += (inclusions[k].mu - tissue.mu(0)) * l;
                    }
                    m.inclusion_path[k].push(*l);
                }
                for (t, l) in lt.iter().enumerate() {
                    m.tissue_paths[t].push(*l);
                }
                m.tissue_path.push(lt.iter().sum());
                m.attenuation.push(a);
                m.inconsistent_rays += usize::from(!ok);
            }
        }
        Ok(m)
    }
}

/// A simulated mammogram: per-pixel path lengths and attenuation (row-major, `j * width + i`).
#[derive(Clone, Debug, PartialEq)]
pub struct Mammogram {
    /// The detector it was rendered on.
    pub detector: DetectorSpec,
    /// Tissue attenuation coefficient \[1/m\] (of the default tissue with regions).
    pub tissue_mu: f64,
    /// The inclusions rendered.
    pub inclusions: Vec<Inclusion>,
    /// Path length through the body per pixel \[m\] (inclusions included).
    pub tissue_path: Vec<f64>,
    /// Path length through each tissue per pixel \[m\], one image per tissue of the
    /// attenuation map (one image, equal to `tissue_path`, for a homogeneous render).
    pub tissue_paths: Vec<Vec<f64>>,
    /// Path length through each inclusion per pixel \[m\], one image per inclusion.
    pub inclusion_path: Vec<Vec<f64>>,
    /// Line integral `A = sum mu L` per pixel (dimensionless); `I / I0 = exp(-A)`.
    pub attenuation: Vec<f64>,
    /// Rays whose entries and exits did not pair up (0 for a closed, valid surface).
    pub inconsistent_rays: usize,
}

/// Geometry part of the JSON sidecar.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DetectorSidecar {
    /// Corner of pixel (0, 0) \[m\].
    pub origin: [f64; 3],
    /// Column direction (image x).
    pub u: [f64; 3],
    /// Row direction (image y).
    pub v: [f64; 3],
    /// Beam direction.
    pub normal: [f64; 3],
    /// Pixel size \[m\].
    pub pixel_size: f64,
    /// Image width (pixels along u).
    pub width: usize,
    /// Image height (pixels along v).
    pub height: usize,
    /// Beam geometry.
    pub beam: Beam,
    /// The pixel-to-world formula, in words.
    pub pixel_to_world: String,
}

/// The JSON sidecar written next to the PNG.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MammogramSidecar {
    /// Format tag, `mamma-mammogram-1`.
    pub format: String,
    /// Units of every length.
    pub units: String,
    /// Detector geometry and pixel-to-world transform.
    pub detector: DetectorSidecar,
    /// Tissue attenuation \[1/m\].
    pub tissue_mu: f64,
    /// Inclusions (reference shapes and mu \[1/m\]).
    pub inclusions: Vec<Inclusion>,
    /// How grey values encode the line integral.
    pub encoding: String,
    /// `A` of grey value 65535.
    pub attenuation_scale: f64,
}

impl Mammogram {
    /// The same rays with the attenuation `mu[t]` \[1/m\] for tissue `t` of this render:
    /// `A = sum_t mu[t] L_t` per pixel from the per-tissue path lengths `tissue_paths`, no
    /// inclusions. The path lengths do not depend on the attenuations, so this is bit for bit
    /// [`View::render_regions`] with no inclusions and a map of the same regions, copy policies,
    /// spacing and clipping whose attenuations are `mu` (the baseline of a contrast ROI at the
    /// cost of a sum). `mu` has one entry per image of `tissue_paths`, each finite and >= 0.
    pub fn reweighted(&self, mu: &[f64]) -> Result<Mammogram> {
        if mu.len() != self.tissue_paths.len() {
            return Err(TrackingError::InvalidParameter {
                name: "tissue attenuations",
                value: mu.len() as f64,
                reason: "need one per tissue path image of the mammogram",
            });
        }
        for &m in mu {
            crate::attenuation::check_mu(m)?;
        }
        let paths = &self.tissue_paths;
        let attenuation = (0..self.tissue_path.len())
            .map(|p| (0..mu.len()).map(|t| mu[t] * paths[t][p]).sum())
            .collect();
        Ok(Mammogram {
            detector: self.detector,
            tissue_mu: mu.first().copied().unwrap_or(self.tissue_mu),
            inclusions: Vec::new(),
            tissue_path: self.tissue_path.clone(),
            tissue_paths: paths.clone(),
            inclusion_path: Vec::new(),
            attenuation,
            inconsistent_rays: self.inconsistent_rays,
        })
    }

    /// Image width (pixels along `u`).
    pub fn width(&self) -> usize {
        self.detector.extent[0]
    }

    /// Image height (pixels along `v`).
    pub fn height(&self) -> usize {
        self.detector.extent[1]
    }

    /// Transmitted fraction `I / I0 = exp(-A)` of pixel `(i, j)`.
    pub fn intensity(&self, i: usize, j: usize) -> f64 {
        (-self.attenuation[self.detector.index(i, j)]).exp()
    }

    /// Sum over the inclusions of their path lengths, per pixel \[m\].
    pub fn total_inclusion_path(&self) -> Vec<f64> {
        let mut out = vec![0.0; self.detector.n_pixels()];
        for img in &self.inclusion_path {
            for (o, l) in out.iter_mut().zip(img) {
                *o += l;
            }
        }
        out
    }

    /// Intensity drop caused by the inclusions per pixel: `1 - exp(-(A - mu_tissue L_tissue))`
    /// (negative where an inclusion attenuates less than tissue).
    pub fn intensity_drop(&self) -> Vec<f64> {
        self.attenuation
            .iter()
            .zip(&self.tissue_path)
            .map(|(a, l)| 1.0 - (-(a - self.tissue_mu * l)).exp())
            .collect()
    }

    /// The largest line integral of the image (the PNG's full scale; 1 if the image is empty).
    pub fn attenuation_scale(&self) -> f64 {
        let m = self.attenuation.iter().cloned().fold(0.0, f64::max);
        if m > 0.0 { m } else { 1.0 }
    }

    /// The 16-bit grey image: `value = round(65535 * A / attenuation_scale())` (tissue bright,
    /// air black, like a displayed mammogram; linear in the line integral).
    pub fn to_image(&self) -> ImageBuffer<Luma<u16>, Vec<u16>> {
        let s = self.attenuation_scale();
        let data: Vec<u16> = self
            .attenuation
            .iter()
            .map(|a| (65535.0 * (a / s).clamp(0.0, 1.0)).round() as u16)
            .collect();
        // the buffer has exactly width * height entries
        ImageBuffer::from_fn(self.width() as u32, self.height() as u32, |x, y| {
            Luma([data[y as usize * self.width() + x as usize]])
        })
    }

    /// The sidecar describing the image.
    pub fn sidecar(&self) -> MammogramSidecar {
        MammogramSidecar {
            format: "mamma-mammogram-1".into(),
            units: "SI: lengths in m, attenuation coefficients in 1/m".into(),
            detector: self.detector.sidecar_geometry(),
            tissue_mu: self.tissue_mu,
            inclusions: self.inclusions.clone(),
            encoding: "grey = round(65535 * A / attenuation_scale), A = sum_i mu_i L_i = -ln(I/I0)"
                .into(),
            attenuation_scale: self.attenuation_scale(),
        }
    }

    /// Write the 16-bit PNG to `path` and the JSON sidecar next to it (same name, extension
    /// `.json`). Returns the sidecar's path.
    pub fn write_png(&self, path: impl AsRef<Path>) -> Result<PathBuf> {
        let path = path.as_ref();
        self.to_image()
            .save_with_format(path, image::ImageFormat::Png)
            .map_err(|source| TrackingError::Image {
                file: path.to_path_buf(),
                source,
            })?;
        let json = path.with_extension("json");
        let text = serde_json::to_string_pretty(&self.sidecar()).map_err(|source| {
            TrackingError::Json {
                file: json.clone(),
                source,
            }
        })?;
        std::fs::write(&json, text).map_err(|source| TrackingError::Io {
            file: json.clone(),
            source,
        })?;
        Ok(json)
    }
}
