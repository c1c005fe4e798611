//! Mesh generators: boxes and the breast phantom (a half-ellipsoid), and their scene-file
//! description.
//!
//! # The phantom
//!
//! The half-ellipsoid `(x/a)^2 + (y/b)^2 + (z/c)^2 <= 1, y >= 0` (chest wall `y = 0`, nipple at
//! `(0, b, 0)`) is meshed as an **O-grid**: a core box `[-h_x a, h_x a] x [0, h_y b] x [-h_z c,
//! h_z c]` (halved by the symmetry planes of the half and quarter models) surrounded by one shell
//! block on each core face that does not lie on the chest wall or a symmetry plane. A shell block
//! joins its core face to the skin along straight rays: the core point `P = (x, y, z)` moves along
//! `d = (x/a, y/b, z/c)` to the skin point `P + t d`, `|P + t d|_E = 1` with
//! `|v|_E^2 = (v_x/a)^2 + (v_y/b)^2 + (v_z/c)^2`, linearly in the radial parameter. The rays leave
//! the core faces' centres normally and its corners along the diagonal of the (physical) unit cube,
//! which keeps the elements at the core corners from shearing when the semi-axes differ (rays from
//! the centre, `d = P`, shear them to a scaled Jacobian of 0.17 for the default phantom).
//!
//! Every element is well shaped (no collapsed edges, positive Jacobian everywhere); the price is a
//! set of *extraordinary* edges where three shell blocks, or two shell blocks and the core, meet:
//! the core's edges and the rays from the core's corners to the skin. There the nodes carry
//! derivative versions (see [`crate::build`]) and the fields are C0, not C1, across the faces that
//! touch them. `docs/mesh.md` shows the layout and the measured accuracy.

use crate::MeshError;
use crate::blocks::{Block, mesh_blocks};
use crate::dual::Dual8;
use crate::error::{TOO_MANY_ELEMENTS, count, positive, too_many_elements};
use crate::faces;
use crate::fit::{FitSettings, Outliers, Smoothing, SurfaceFit};
use crate::mesh::{ElementKind, Mesh};
use crate::quadrature::GaussLegendre;
use crate::shapes::{AnalyticSurface, Ellipsoid};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Which part of the half-ellipsoid to mesh.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum PhantomPart {
    /// The whole half-ellipsoid `y >= 0`.
    Full,
    /// `z >= 0`, symmetry face `symmetry_z`.
    Half,
    /// `x >= 0, z >= 0`, symmetry faces `symmetry_x` and `symmetry_z`.
    #[default]
    Quarter,
}

/// The largest mesh the generators build, in elements (counted after the uniform refinements
/// of [`MeshSpec`]). [`MeshSpec::build`], [`BoxSpec::build`], [`PhantomSpec::build`] and
/// [`mesh_blocks`] reject a larger one, before allocating anything, with
/// [`MeshError::InvalidParameter`] naming the field that asks for it (`elements`, `level`,
/// `core`, `radial` or `refine`). The limit only keeps a typo from exhausting the memory or
/// overflowing the counts: building a tricubic Hermite box takes about 6 kB and 25 us per element
/// (measured up to 27,000 elements), so a mesh at the limit needs about 12 GB and a minute before
/// anything is solved.
pub const MAX_ELEMENTS: usize = 2_000_000;

/// `a * b * c`, saturating at `usize::MAX`.
fn product(n: [usize; 3]) -> usize {
    n[0].saturating_mul(n[1]).saturating_mul(n[2])
}

impl PhantomPart {
    /// Which axes the part mirrors (the full model: x and z; the half model: x).
    fn mirrored(&self) -> [bool; 3] {
        match self {
            PhantomPart::Full => [true, false, true],
            PhantomPart::Half => [true, false, false],
            PhantomPart::Quarter => [false, false, false],
        }
    }

    /// Volume fraction of the half-ellipsoid that the part holds.
    pub fn volume_fraction(&self) -> f64 {
        match self {
            PhantomPart::Full => 1.0,
            PhantomPart::Half => 0.5,
            PhantomPart::Quarter => 0.25,
        }
    }
}

/// Elements of the core per half-axis `[x, y, z]` at level 1 (level `L` has `L` times these).
///
/// Four across x, the short semi-axis (16 mm of core half-width, 4 mm elements), three across
/// z: at level 1 the ML plate force is within 0.04 % of the independent converged value (one
/// element across x, the former default `[1, 3, 2]`: +2.4 %), the CC force within 0.26 %
/// (`[1, 3, 2]`: -1.65 %), and the nipple of the CC, prone and supine states within 0.06-0.11
/// mm of level 2 (`[4, 3, 2]`: 0.46 mm on CC, 0.31 on supine). Measured in docs/mesh.md, "The
/// default element counts" (stop 29).
pub const DEFAULT_CORE: [usize; 3] = [4, 3, 3];

fn default_semi_axes() -> [f64; 3] {
    [0.040, 0.120, 0.080]
}
fn default_core_fraction() -> [f64; 3] {
    [0.4, 0.5, 0.4]
}
/// The core's elements per half-axis `[x, y, z]` at level 1, [`DEFAULT_CORE`].
fn default_core() -> [usize; 3] {
    DEFAULT_CORE
}
fn default_radial() -> usize {
    2
}

/// How the phantom's geometry is made.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum PhantomGeometry {
    /// The O-grid as generated: skin nodes on the ellipsoid, nodal derivatives from the block
    /// maps, averaged where blocks meet (level 1: skin up to 1.2 mm off, volume 0.9 % low).
    Interpolated,
    /// The generated O-grid with its skin fitted to the exact ellipsoid by least squares
    /// ([`crate::fit`]; 8 x 8 exact surface points per skin face, light smoothing) and the
    /// interior following (level 1: skin within 0.06 mm, volume within 1e-5). Hermite only:
    /// trilinear meshes keep their nodes on the ellipsoid. The default.
    #[default]
    Fitted,
}

/// Exact ellipsoid points per skin face direction in the phantom fit (Gauss-Legendre points of
/// the generated face, moved onto the ellipsoid).
const PHANTOM_FIT_POINTS: usize = 8;
/// Smoothing of the phantom fit, relative to the defaults of [`Smoothing`] (0.01 / 0.005).
/// Measured on the level-1 quarter (`examples/fit_study.rs`): the default weights leave the skin
/// 0.46 mm off (the penalty resists the correction), 1e-2 of them 0.12 mm, 1e-3 0.056 mm; the
/// data are exact, so the smoothing only needs to keep the system definite.
const PHANTOM_SMOOTHING_SCALE: f64 = 1e-3;
/// Fit iterations of the phantom fit at most (it stops earlier when the RMS stalls).
const PHANTOM_FIT_ITERATIONS: usize = 8;
/// Newton iterations moving a point onto the ellipsoid along the gradient.
const FOOT_ITERATIONS: usize = 8;

/// The breast phantom: half-ellipsoid with semi-axes `a` (x, half-width), `b` (y, depth from the
/// chest wall), `c` (z, half-height) \[m\].
///
/// Face sets: `skin`, `chest_wall` (`y = 0`), and for the half and quarter models `symmetry_z`
/// (`z = 0`), for the quarter `symmetry_x` (`x = 0`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhantomSpec {
    /// Semi-axes `[a, b, c]` \[m\]. Default `[0.040, 0.120, 0.080]` (80 x 120 x 160 mm).
    #[serde(default = "default_semi_axes")]
    pub semi_axes: [f64; 3],
    /// Part of the half-ellipsoid. Default quarter.
    #[serde(default)]
    pub part: PhantomPart,
    /// Core box half-size as fractions `[h_x, h_y, h_z]` of the semi-axes; the core corner must
    /// lie well inside (`h_x^2 + h_y^2 + h_z^2 <= 0.6`). Default `[0.4, 0.5, 0.4]`.
    #[serde(default = "default_core_fraction")]
    pub core_fraction: [f64; 3],
    /// Elements of the core per half-axis `[x, y, z]`. Default [`DEFAULT_CORE`], `[4, 3, 3]`.
    #[serde(default = "default_core")]
    pub core: [usize; 3],
    /// Elements across the shell, core to skin. Default 2.
    #[serde(default = "default_radial")]
    pub radial: usize,
    /// Interpolated or fitted geometry. Default fitted.
    #[serde(default)]
    pub geometry: PhantomGeometry,
}

impl Default for PhantomSpec {
    fn default() -> Self {
        Self {
            semi_axes: default_semi_axes(),
            part: PhantomPart::Quarter,
            core_fraction: default_core_fraction(),
            core: default_core(),
            radial: default_radial(),
            geometry: PhantomGeometry::default(),
        }
    }
}

impl PhantomSpec {
    /// The default phantom at mesh level `level >= 1`: `level` times the default element counts
    /// in every direction (level 1: 102 elements in the quarter, level 2: 816, level 3: 2754).
    /// The counts saturate at `usize::MAX`; [`PhantomSpec::build`] rejects a level whose mesh
    /// would have more than [`MAX_ELEMENTS`] elements (from level 27 of the quarter model, 22 of
    /// the half, 17 of the full).
    pub fn level(part: PhantomPart, level: usize) -> Self {
        let l = level.max(1);
        Self {
            part,
            core: default_core().map(|n| n.saturating_mul(l)),
            radial: default_radial().saturating_mul(l),
            ..Self::default()
        }
    }

    /// The element counts of the core block per axis (twice `core` along a mirrored axis),
    /// saturating.
    fn core_counts(&self) -> [usize; 3] {
        let mirror = self.part.mirrored();
        std::array::from_fn(|a| {
            if mirror[a] {
                self.core[a].saturating_mul(2)
            } else {
                self.core[a]
            }
        })
    }

    /// The shell blocks: the core face each one sits on (axis, side).
    fn shell_faces(&self) -> Vec<(usize, f64)> {
        let mirror = self.part.mirrored();
        let mut faces = vec![(0usize, 1.0f64), (1, 1.0), (2, 1.0)];
        if mirror[0] {
            faces.push((0, -1.0));
        }
        if mirror[2] {
            faces.push((2, -1.0));
        }
        faces
    }

    /// The number of elements [`PhantomSpec::build`] generates (saturating at `usize::MAX`;
    /// computed without building anything).
    pub fn n_elements(&self) -> usize {
        let ncore = self.core_counts();
        self.shell_faces()
            .into_iter()
            .fold(product(ncore), |total, (axis, _)| {
                let mut n = ncore;
                n[axis] = self.radial;
                total.saturating_add(product(n))
            })
    }

    /// The exact volume of the part \[m^3\]: `(2/3) pi a b c` times the part's fraction.
    pub fn exact_volume(&self) -> f64 {
        let [a, b, c] = self.semi_axes;
        2.0 / 3.0 * std::f64::consts::PI * a * b * c * self.part.volume_fraction()
    }

    fn validate(&self) -> Result<(), MeshError> {
        for s in self.semi_axes {
            positive("semi_axes", s)?;
        }
        for h in self.core_fraction {
            positive("core_fraction", h)?;
            if h >= 1.0 {
                return Err(MeshError::InvalidParameter {
                    name: "core_fraction",
                    value: h,
                    reason: "must be < 1",
                });
            }
        }
        let r2: f64 = self.core_fraction.iter().map(|h| h * h).sum();
        if r2 > 0.6 {
            return Err(MeshError::InvalidParameter {
                name: "core_fraction",
                value: r2.sqrt(),
                reason: "core corner too close to the skin (need |h| <= sqrt(0.6))",
            });
        }
        for n in self.core {
            count("core", n)?;
        }
        count("radial", self.radial)?;
        if self.n_elements() > MAX_ELEMENTS {
            // name the count that makes the mesh large: the core's (the core and every shell grow
            // with it) unless the radial count is larger
            let core = self.core.iter().copied().max().unwrap_or(0);
            return Err(if core >= self.radial {
                too_many_elements("core", core)
            } else {
                too_many_elements("radial", self.radial)
            });
        }
        Ok(())
    }

    /// Generate the mesh.
    pub fn build(&self, kind: ElementKind) -> Result<Mesh, MeshError> {
        self.validate()?;
        self.generate(kind)
    }

    /// Generate the mesh of a validated spec (fitted when asked and Hermite).
    fn generate(&self, kind: ElementKind) -> Result<Mesh, MeshError> {
        let mesh = self.generate_o_grid(kind)?;
        match (self.geometry, kind) {
            (PhantomGeometry::Fitted, ElementKind::Hermite) => self.fit_to_ellipsoid(&mesh),
            _ => Ok(mesh),
        }
    }

    /// Fit the skin of the generated mesh to the exact ellipsoid: the points of the
    /// generated skin faces at `PHANTOM_FIT_POINTS^2` Gauss points, moved onto the ellipsoid.
    fn fit_to_ellipsoid(&self, mesh: &Mesh) -> Result<Mesh, MeshError> {
        let shape = Ellipsoid {
            semi_axes: self.semi_axes,
        };
        let gl = GaussLegendre::new(PHANTOM_FIT_POINTS)?;
        let mut points = Vec::new();
        for bf in mesh.face_set("skin")? {
            for s in &gl.points {
                for t in &gl.points {
                    let x = mesh.point(bf.element, bf.face.xi([*s, *t]));
                    points.push(foot_on(&shape, x));
                }
            }
        }
        let settings = FitSettings::default()
            .with_outliers(Outliers::Keep)
            .with_smoothing(Smoothing::default().scaled(PHANTOM_SMOOTHING_SCALE))
            .with_max_iterations(PHANTOM_FIT_ITERATIONS);
        SurfaceFit::new(mesh, &["skin"])
            .settings(settings)
            .fit(&points)
            .map(|f| f.mesh)
            .map_err(|e| MeshError::Fit(Box::new(e)))
    }

    /// The O-grid with the block maps' geometry.
    fn generate_o_grid(&self, kind: ElementKind) -> Result<Mesh, MeshError> {
        let s = self.semi_axes;
        let h = self.core_fraction;
        // mirrored axes: x for the half and the full model, z for the full model
        let mirror = self.part.mirrored();
        let lo: [f64; 3] = std::array::from_fn(|a| if mirror[a] { -h[a] * s[a] } else { 0.0 });
        let hi: [f64; 3] = std::array::from_fn(|a| h[a] * s[a]);
        let ncore = self.core_counts();

        let mut blocks = Vec::new();
        // core
        blocks.push(Block::uniform(
            Box::new(move |p: [Dual8; 3]| -> [Dual8; 3] {
                std::array::from_fn(|a| p[a] * (hi[a] - lo[a]) + lo[a])
            }),
            ncore,
        ));
        // shells: +x, +y, +z, -x (mirrored), -z (mirrored)
        for (axis, side) in self.shell_faces() {
            let mut n = ncore;
            n[axis] = self.radial;
            blocks.push(Block::uniform(
                Box::new(move |p: [Dual8; 3]| -> [Dual8; 3] {
                    let r = if side > 0.0 { p[axis] } else { 1.0 - p[axis] };
                    let pin: [Dual8; 3] = std::array::from_fn(|a| {
                        if a == axis {
                            Dual8::constant(if side > 0.0 { hi[a] } else { lo[a] })
                        } else {
                            p[a] * (hi[a] - lo[a]) + lo[a]
                        }
                    });
                    // ray direction d = (x/a, y/b, z/c); skin point P + t d with |P + t d|_E = 1
                    let d: [Dual8; 3] = std::array::from_fn(|a| pin[a] * (1.0 / s[a]));
                    let dot = |u: &[Dual8; 3], v: &[Dual8; 3]| {
                        u[0] * v[0] * (1.0 / (s[0] * s[0]))
                            + u[1] * v[1] * (1.0 / (s[1] * s[1]))
                            + u[2] * v[2] * (1.0 / (s[2] * s[2]))
                    };
                    let qa = dot(&d, &d);
                    let qb = dot(&pin, &d);
                    let qc = dot(&pin, &pin) - 1.0;
                    let t = ((qb * qb - qa * qc).sqrt() - qb) / qa;
                    std::array::from_fn(|a| pin[a] + d[a] * t * r)
                }),
                n,
            ));
        }
        let tol = 1e-9 * s.iter().cloned().fold(0.0, f64::max);
        let quarter = self.part == PhantomPart::Quarter;
        let halfz = self.part != PhantomPart::Full;
        let classify = move |c: &[Vector3<f64>; 4], m: &Vector3<f64>| -> String {
            let on = |a: usize| c.iter().all(|p| p[a].abs() < tol) && m[a].abs() < tol;
            if on(1) {
                faces::CHEST_WALL.into()
            } else if quarter && on(0) {
                faces::SYMMETRY_X.into()
            } else if halfz && on(2) {
                faces::SYMMETRY_Z.into()
            } else {
                faces::SKIN.into()
            }
        };
        mesh_blocks(kind, &blocks, &classify)
    }
}

/// Move `x` onto the zero level of `shape` by Newton steps along the gradient.
fn foot_on(shape: &dyn AnalyticSurface, mut x: Vector3<f64>) -> Vector3<f64> {
    for _ in 0..FOOT_ITERATIONS {
        let (f, g) = shape.implicit(&x);
        x -= g * (f / g.norm_squared());
    }
    x
}

fn default_origin() -> [f64; 3] {
    [0.0; 3]
}

/// Where a graded axis has its smallest elements.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GradingEnd {
    /// Towards both ends (the default), largest in the middle.
    #[default]
    Both,
    /// Towards the lower end (`x_min` for the x axis), largest at the upper one.
    Min,
    /// Towards the upper end, largest at the lower one.
    Max,
}

/// The element spacing along one axis of a box: a smooth map `s(p)` of the unit parameter,
/// `p` uniform over the elements, with local element size proportional to `s'(p)`:
///
/// ```text
/// both: s = p - beta sin(2 pi p) / (2 pi)      s' = 1 - beta cos(2 pi p)
/// min:  s = p - beta sin(pi p) / pi            s' = 1 - beta cos(pi p)
/// max:  s = p + beta sin(pi p) / pi            s' = 1 + beta cos(pi p)
/// beta = (1 - ratio) / (1 + ratio)
/// ```
///
/// so the smallest over the largest local size is `ratio` (element sizes approach it as the
/// elements get finer). The map is analytic: Hermite nodes take its exact derivatives, so a
/// graded Hermite box is still the exact box, C1 everywhere (cf. Gmsh's `Bump` and
/// `Progression` on transfinite lines).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisGrading {
    /// Where the elements are smallest.
    #[serde(default)]
    pub towards: GradingEnd,
    /// Smallest over largest local element size, in (0, 1]; 1 (the default) is uniform.
    #[serde(default = "uniform_ratio")]
    pub ratio: f64,
}

fn uniform_ratio() -> f64 {
    1.0
}

impl Default for AxisGrading {
    fn default() -> Self {
        Self {
            towards: GradingEnd::Both,
            ratio: 1.0,
        }
    }
}

impl AxisGrading {
    /// Elements smallest at `towards`, smallest over largest local size `ratio` (in (0, 1];
    /// checked when the box is built: [`MeshError::InvalidParameter`] `grading`).
    pub const fn new(towards: GradingEnd, ratio: f64) -> Self {
        Self { towards, ratio }
    }

    /// Whether the axis is uniform.
    pub fn is_uniform(&self) -> bool {
        self.ratio == 1.0
    }

    /// The map `s(p)` and its first three derivatives at `p`.
    pub fn map(&self, p: f64) -> [f64; 4] {
        use std::f64::consts::PI;
        let beta = (1.0 - self.ratio) / (1.0 + self.ratio);
        let (k, sign) = match self.towards {
            GradingEnd::Both => (2.0 * PI, -1.0),
            GradingEnd::Min => (PI, -1.0),
            GradingEnd::Max => (PI, 1.0),
        };
        let (sn, cs) = (k * p).sin_cos();
        let b = sign * beta;
        [p + b * sn / k, 1.0 + b * cs, -b * k * sn, -b * k * k * cs]
    }

    fn validate(&self) -> Result<(), MeshError> {
        if !(self.ratio > 0.0 && self.ratio <= 1.0) {
            return Err(MeshError::InvalidParameter {
                name: "grading",
                value: self.ratio,
                reason: "ratio must lie in (0, 1]",
            });
        }
        Ok(())
    }
}

fn is_uniform(g: &[AxisGrading; 3]) -> bool {
    g.iter().all(AxisGrading::is_uniform)
}

/// An axis-aligned box `[origin, origin + size]` \[m\] with `elements` per direction, uniform or
/// graded per axis ([`AxisGrading`]). Face sets `x_min`, `x_max`, `y_min`, `y_max`, `z_min`,
/// `z_max`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    /// Edge lengths \[m\].
    pub size: [f64; 3],
    /// Elements per direction.
    pub elements: [usize; 3],
    /// Lower corner \[m\]. Default the origin.
    #[serde(default = "default_origin")]
    pub origin: [f64; 3],
    /// Element spacing per axis. Default uniform.
    #[serde(default, skip_serializing_if = "is_uniform")]
    pub grading: [AxisGrading; 3],
}

impl BoxSpec {
    /// A uniform box of edge lengths `size` \[m\] with `elements` per direction, its lower
    /// corner at the origin. With [`BoxSpec::with_origin`] and [`BoxSpec::with_grading`], the
    /// way to build a spec that stays valid when fields are added:
    ///
    /// ```
    /// use mamma_hermite::{AxisGrading, BoxSpec, ElementKind, GradingEnd};
    /// let uniform = AxisGrading::default();
    /// let mesh = BoxSpec::new([0.08, 0.02, 0.02], [4, 1, 1])
    ///     .with_origin([0.0, -0.01, -0.01])
    ///     .with_grading([AxisGrading::new(GradingEnd::Both, 0.3), uniform, uniform])
    ///     .build(ElementKind::Hermite)?;
    /// assert_eq!(mesh.n_elements(), 4);
    /// # Ok::<(), mamma_hermite::MeshError>(())
    /// ```
    pub fn new(size: [f64; 3], elements: [usize; 3]) -> Self {
        Self {
            size,
            elements,
            origin: [0.0; 3],
            grading: Default::default(),
        }
    }

    /// The same box with its lower corner at `origin` \[m\].
    pub fn with_origin(mut self, origin: [f64; 3]) -> Self {
        self.origin = origin;
        self
    }

    /// The same box with the element spacing `grading` per axis.
    pub fn with_grading(mut self, grading: [AxisGrading; 3]) -> Self {
        self.grading = grading;
        self
    }

    /// The seed's block, 80 x 120 x 160 mm, with `n` elements per direction.
    pub fn seed_block(n: [usize; 3]) -> Self {
        Self::new([0.080, 0.120, 0.160], n)
    }

    /// The number of elements [`BoxSpec::build`] generates (saturating at `usize::MAX`).
    pub fn n_elements(&self) -> usize {
        product(self.elements)
    }

    fn validate(&self) -> Result<(), MeshError> {
        for v in self.size {
            positive("size", v)?;
        }
        for v in self.origin {
            if !v.is_finite() {
                return Err(MeshError::InvalidParameter {
                    name: "origin",
                    value: v,
                    reason: "must be finite",
                });
            }
        }
        for n in self.elements {
            count("elements", n)?;
        }
        for g in &self.grading {
            g.validate()?;
        }
        if self.n_elements() > MAX_ELEMENTS {
            return Err(too_many_elements("elements", self.n_elements()));
        }
        Ok(())
    }

    /// Generate the mesh.
    pub fn build(&self, kind: ElementKind) -> Result<Mesh, MeshError> {
        self.validate()?;
        self.generate(kind)
    }

    /// Generate the mesh of a validated spec.
    fn generate(&self, kind: ElementKind) -> Result<Mesh, MeshError> {
        let (o, sz, grading) = (self.origin, self.size, self.grading);
        let map = move |p: [Dual8; 3]| -> [Dual8; 3] {
            std::array::from_fn(|a| {
                let s = if grading[a].is_uniform() {
                    p[a]
                } else {
                    p[a].chain(grading[a].map(p[a].re()))
                };
                s * sz[a] + o[a]
            })
        };
        mapped_block_mesh(kind, Block::uniform(Box::new(map), self.elements))
    }
}

/// Mesh one block; boundary faces are named after the parameter face they lie on (`x_min` is
/// `u = 0`, `x_max` is `u = 1`, and so on).
pub fn mapped_block_mesh(kind: ElementKind, block: Block) -> Result<Mesh, MeshError> {
    let names = faces::BOX_FACES;
    let mut mesh = mesh_blocks(kind, std::slice::from_ref(&block), &|_, _| {
        "boundary".into()
    })?;
    let faces = mesh.face_sets.remove("boundary").unwrap_or_default();
    let n: [usize; 3] = std::array::from_fn(|a| block.breaks[a].len() - 1);
    for bf in faces {
        // element index -> cell (single block, xi1 fastest)
        let e = bf.element;
        let cell = [e % n[0], (e / n[0]) % n[1], e / (n[0] * n[1])];
        let a = bf.face.axis;
        let at_min = bf.face.side == 0 && cell[a] == 0;
        let at_max = bf.face.side == 1 && cell[a] == n[a] - 1;
        debug_assert!(at_min || at_max);
        let name = names[2 * a + usize::from(at_max)];
        mesh.face_sets.entry(name.into()).or_default().push(bf);
    }
    Ok(mesh)
}

/// How a scene file describes the mesh: a generator, its parameters, the element type and a
/// number of uniform refinements.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "generator", rename_all = "kebab-case", deny_unknown_fields)]
pub enum MeshSpec {
    /// An axis-aligned box.
    Box {
        /// Edge lengths \[m\].
        size: [f64; 3],
        /// Elements per direction.
        elements: [usize; 3],
        /// Lower corner \[m\].
        #[serde(default = "default_origin")]
        origin: [f64; 3],
        /// Element spacing per axis (default uniform).
        #[serde(default, skip_serializing_if = "is_uniform")]
        grading: [AxisGrading; 3],
        /// Element type.
        #[serde(default)]
        element: ElementKind,
        /// Uniform 2x2x2 refinements applied after generation.
        #[serde(default)]
        refine: usize,
    },
    /// The half-ellipsoid phantom.
    Phantom {
        /// Semi-axes \[m\].
        #[serde(default = "default_semi_axes")]
        semi_axes: [f64; 3],
        /// Part.
        #[serde(default)]
        part: PhantomPart,
        /// Mesh level (multiplies the default element counts of the core and the shell); `core` and
        /// `radial`, when given, override the corresponding counts.
        #[serde(default)]
        level: Option<usize>,
        /// Core element counts (overrides `level`).
        #[serde(default)]
        core: Option<[usize; 3]>,
        /// Radial element count (overrides `level`).
        #[serde(default)]
        radial: Option<usize>,
        /// Core fractions.
        #[serde(default = "default_core_fraction")]
        core_fraction: [f64; 3],
        /// Element type.
        #[serde(default)]
        element: ElementKind,
        /// Uniform 2x2x2 refinements applied after generation.
        #[serde(default)]
        refine: usize,
    },
}

impl MeshSpec {
    /// The number of uniform refinements.
    fn refinements(&self) -> usize {
        match self {
            MeshSpec::Box { refine, .. } | MeshSpec::Phantom { refine, .. } => *refine,
        }
    }

    /// The generator's spec for a phantom (`level` times the default counts, `core` and
    /// `radial` overriding them).
    fn phantom(
        semi_axes: [f64; 3],
        part: PhantomPart,
        level: usize,
        core: Option<[usize; 3]>,
        radial: Option<usize>,
        core_fraction: [f64; 3],
    ) -> PhantomSpec {
        let mut p = PhantomSpec::level(part, level);
        p.semi_axes = semi_axes;
        p.core_fraction = core_fraction;
        if let Some(c) = core {
            p.core = c;
        }
        if let Some(r) = radial {
            p.radial = r;
        }
        p
    }

    /// The number of elements of the described mesh, refinements included (saturating at
    /// `usize::MAX`; computed without building anything). [`MeshSpec::build`] rejects more than
    /// [`MAX_ELEMENTS`].
    pub fn n_elements(&self) -> usize {
        let base = match self {
            MeshSpec::Box { .. } => self.box_spec().map_or(0, |b| b.n_elements()),
            MeshSpec::Phantom {
                semi_axes,
                part,
                level,
                core,
                radial,
                core_fraction,
                ..
            } => Self::phantom(
                *semi_axes,
                *part,
                level.unwrap_or(1),
                *core,
                *radial,
                *core_fraction,
            )
            .n_elements(),
        };
        let refine = u32::try_from(self.refinements()).unwrap_or(u32::MAX);
        base.saturating_mul(8usize.saturating_pow(refine))
    }

    /// The box generator's parameters of a [`MeshSpec::Box`] (`None` for the phantom).
    pub fn box_spec(&self) -> Option<BoxSpec> {
        self.box_generator().map(|(b, _)| b)
    }

    fn box_generator(&self) -> Option<(BoxSpec, ElementKind)> {
        match self {
            MeshSpec::Box {
                size,
                elements,
                origin,
                grading,
                element,
                ..
            } => Some((
                BoxSpec {
                    size: *size,
                    elements: *elements,
                    origin: *origin,
                    grading: *grading,
                },
                *element,
            )),
            MeshSpec::Phantom { .. } => None,
        }
    }

    /// Build the described mesh. Every parameter is checked before anything is generated,
    /// including the size: more than [`MAX_ELEMENTS`] elements (after the refinements) is an
    /// [`MeshError::InvalidParameter`] naming `elements` (box), `level`, `core` or `radial`
    /// (phantom; the count that makes the mesh large), or `refine`.
    pub fn build(&self) -> Result<Mesh, MeshError> {
        enum Generator {
            Box(BoxSpec, ElementKind),
            Phantom(PhantomSpec, ElementKind),
        }
        let (generator, base) = match self {
            MeshSpec::Box { .. } => {
                let (b, element) = self
                    .box_generator()
                    .expect("box_generator gives the parameters of every MeshSpec::Box");
                b.validate()?;
                let n = b.n_elements();
                (Generator::Box(b, element), n)
            }
            MeshSpec::Phantom {
                semi_axes,
                part,
                level,
                core,
                radial,
                core_fraction,
                element,
                ..
            } => {
                let l = level.unwrap_or(1);
                count("level", l)?;
                let p = Self::phantom(*semi_axes, *part, l, *core, *radial, *core_fraction);
                p.validate().map_err(|e| match e {
                    // a count that comes from the level: name the level
                    MeshError::InvalidParameter {
                        name: "core",
                        reason: TOO_MANY_ELEMENTS,
                        ..
                    } if core.is_none() => too_many_elements("level", l),
                    MeshError::InvalidParameter {
                        name: "radial",
                        reason: TOO_MANY_ELEMENTS,
                        ..
                    } if radial.is_none() => too_many_elements("level", l),
                    e => e,
                })?;
                let n = p.n_elements();
                (Generator::Phantom(p, *element), n)
            }
        };
        let refine = self.refinements();
        if refine > 4 {
            return Err(MeshError::InvalidParameter {
                name: "refine",
                value: refine as f64,
                reason: "at most 4 uniform refinements (each multiplies the elements by 8)",
            });
        }
        if base.saturating_mul(8usize.pow(refine as u32)) > MAX_ELEMENTS {
            return Err(too_many_elements("refine", refine));
        }
        let mut m = match generator {
            Generator::Box(b, kind) => b.generate(kind)?,
            Generator::Phantom(p, kind) => p.generate(kind)?,
        };
        for _ in 0..refine {
            m = m.refine()?;
        }
        Ok(m)
    }
}
