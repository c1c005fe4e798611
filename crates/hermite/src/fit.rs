//! Least-squares fitting of a mesh's surface to surface data (a point cloud), the interior
//! following the fitted surface.
//!
//! # The problem
//!
//! The unknowns are the geometry dofs that determine the fitted face set (its *trace*: node
//! values and in-face derivatives of the face nodes, including derivative versions). With every
//! data point `p_d` projected onto its closest face point `xi_d` ([`crate::project`]), the fit
//! minimises
//!
//! ```text
//! Phi(x) = (1/N) sum_d r_d^T M_d r_d,   r_d = x(xi_d) - p_d,   M_d = n n^T + tau (I - n n^T)
//!        + (1/F) sum_faces int_[0,1]^2  alpha (|e_s|^2 + |e_t|^2)
//!                                      + beta  (|e_ss|^2 + |e_tt|^2) + 2 gamma |e_st|^2  ds dt
//! ```
//!
//! over the `N` data points in use and the `F` fitted faces. `n` is the surface normal at the
//! projection: the data term is the Gauss-Newton model of the squared *distance* (point to
//! plane, `tau = 0`), which lets the surface slide along itself; the small tangential weight
//! `tau` (default 0.01; `tau = 1` is the point-to-point fit) anchors the parametrisation. The
//! point-to-point fit converges slowly: its data hold every surface point at the parameter of
//! the previous projection (measured on an affine image of the phantom, which the template
//! represents exactly: RMS 2.0 mm -> 79 um -> 75 um -> ... -> 62 um after 10 iterations). In
//! the smoothing term `e = x - x_template`
//! ([`SmoothingReference::Template`], the default: the penalty does not shrink the surface) or
//! `e = x` ([`SmoothingReference::Zero`], the classical Sobolev penalty on the shape). The
//! derivatives are with respect to the face coordinates, i.e. on the scaled dofs; both terms are
//! squared lengths \[m^2\] so the weights `alpha` (arc length), `beta` (arc curvature) and
//! `gamma` (surface curvature) are dimensionless. Defaults 0.01, 0.005, 0.005 (the values used in
//! the CMISS torso and breast fitting literature: 0.01 on first, 0.005 on second derivatives).
//!
//! `Phi` is quadratic in the dofs for fixed projections (the normals couple the coordinates):
//! one sparse normal matrix over `3 x` the trace dofs, solved by faer's Cholesky with symmetric diagonal
//! (column) scaling ([`crate::sparse`]): derivative dofs enter with an element length, cross
//! derivatives with its square, and unscaled columns differ by orders of magnitude.
//!
//! # Iterations
//!
//! Project, solve, re-project, until the RMS distance (of the points in use) stops falling:
//! a relative decrease below [`FitSettings::rms_tolerance`] stops, an increase restores the
//! previous geometry and stops. Every projection is reported ([`FitIteration`]).
//!
//! # Outliers
//!
//! [`Outliers::Cut`] (the default) is a distance cut with a robust scale: a point is used when
//! its distance is at most `max(factor * sigma, floor)`, `sigma = median(d) / 0.6745` (for Gaussian noise
//! normal to the surface, the distances are half-normal with median `0.6745 sigma`), recomputed
//! at every projection. A cut, not a redescending loss, because it keeps the normal equations
//! linear and each iteration's point set explicit in the report; the robust scale comes from
//! the median, so up to half the points can be outliers without moving it. [`Outliers::Keep`]
//! uses every point (analytic samples), [`Outliers::MaxDistance`] a fixed cut \[m\].
//!
//! # Constraints
//!
//! Planar face sets normal to a coordinate axis (symmetry planes, the chest wall) keep their
//! plane: the normal coordinate of their trace dofs is fixed (values at the plane's coordinate,
//! in-plane derivatives at zero), so the face stays planar and its nodes stay on it. They are
//! found automatically ([`Planes::Detect`]) or given. Face sets are kept (the topology does not
//! change).
//!
//! # After the fit
//!
//! The interior follows by a Laplace extension of the boundary displacement
//! ([`crate::follow`]; planes keep their normal coordinate), the arc-length scale factors are
//! recomputed from the new geometry ([`Mesh::with_geometry_rescaled`]), and det J is checked at the
//! Gauss points: an inverted element is [`FitError::Inverted`], naming it.

use crate::error::FitError;
use crate::follow::{harmonic_extension, laplace_triplets};
use crate::mesh::{BoundaryFace, JacobianReport, Mesh};
use crate::project::{FaceProjection, FaceProjector, ProjectionSettings, face_basis_jets};
use crate::quadrature::{GaussLegendre, VolumeQuadrature};
use crate::sparse::{SolveFailure, solve_constrained};
use crate::{MAX_FUNCTIONS, MeshError};
use nalgebra::Vector3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Default weight on the first face derivatives (arc length).
pub const DEFAULT_ARC_LENGTH: f64 = 0.01;
/// Default weight on the second face derivatives along each direction (arc curvature).
pub const DEFAULT_ARC_CURVATURE: f64 = 0.005;
/// Default weight on the cross derivative (surface curvature).
pub const DEFAULT_SURFACE_CURVATURE: f64 = 0.005;
/// Default outlier cut in robust standard deviations (Gaussian points beyond 5 sigma:
/// 6e-7 of them).
pub const DEFAULT_CUT_FACTOR: f64 = 5.0;
/// Default floor of the outlier cut \[m\]: a point within 0.1 mm of the fitted surface is never
/// an outlier. Without it a noise-free cloud lost the tail of the fit's own approximation error
/// (14 of 3000 points of a quarter ellipsoid at level 1, cut at 0.03 mm, `docs/mesh.md`); 0.1 mm
/// is below the noise of surface scanners and MRI segmentations (0.5-1 mm voxels), so noisy
/// clouds are cut by the robust scale as before.
pub const DEFAULT_CUT_FLOOR: f64 = 1e-4;
/// Default weight of the tangential residual (see [`FitSettings::tangential_weight`]).
pub const DEFAULT_TANGENTIAL_WEIGHT: f64 = 0.01;
/// Median of the half-normal distribution over its scale (`Phi^-1(3/4)`).
const HALF_NORMAL_MEDIAN: f64 = 0.674_489_750_196_081_7;
/// Gauss points per face direction of the smoothing integrals (exact for bicubic products).
const SMOOTHING_GAUSS: usize = 4;
/// Relative tolerance of the plane detection (times the mesh size).
const PLANE_TOLERANCE: f64 = 1e-9;

/// What the smoothing penalises.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SmoothingReference {
    /// The change from the template geometry (does not shrink the surface).
    #[default]
    Template,
    /// The geometry itself (the classical Sobolev penalty; pulls the surface in).
    Zero,
}

/// Sobolev smoothing weights (dimensionless, on face-coordinate derivatives).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Smoothing {
    /// Weight of `|x_s|^2 + |x_t|^2`. Default 0.01.
    pub arc_length: f64,
    /// Weight of `|x_ss|^2 + |x_tt|^2`. Default 0.005.
    pub arc_curvature: f64,
    /// Weight of `2 |x_st|^2`. Default 0.005.
    pub surface_curvature: f64,
    /// What is penalised. Default the change from the template.
    #[serde(default)]
    pub reference: SmoothingReference,
}

impl Default for Smoothing {
    fn default() -> Self {
        Self {
            arc_length: DEFAULT_ARC_LENGTH,
            arc_curvature: DEFAULT_ARC_CURVATURE,
            surface_curvature: DEFAULT_SURFACE_CURVATURE,
            reference: SmoothingReference::Template,
        }
    }
}

impl Smoothing {
    /// All three weights scaled by `factor`.
    pub fn scaled(self, factor: f64) -> Self {
        Self {
            arc_length: self.arc_length * factor,
            arc_curvature: self.arc_curvature * factor,
            surface_curvature: self.surface_curvature * factor,
            ..self
        }
    }
}

/// How data points far from the surface are handled (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", tag = "rule", deny_unknown_fields)]
pub enum Outliers {
    /// Use every point.
    Keep,
    /// Use the points within `factor` robust standard deviations (median-based), and always
    /// those within `floor`.
    Cut {
        /// Multiple of the robust scale. Default 5.
        factor: f64,
        /// Distance \[m\] below which no point is cut ([`DEFAULT_CUT_FLOOR`]).
        #[serde(default = "default_cut_floor")]
        floor: f64,
    },
    /// Use the points within a fixed distance \[m\].
    MaxDistance {
        /// The distance \[m\].
        distance: f64,
    },
}

impl Default for Outliers {
    fn default() -> Self {
        Outliers::Cut {
            factor: DEFAULT_CUT_FACTOR,
            floor: DEFAULT_CUT_FLOOR,
        }
    }
}

fn default_cut_floor() -> f64 {
    DEFAULT_CUT_FLOOR
}

/// A planar face set that must stay on the plane `x[axis] = const`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct PlaneConstraint {
    /// The face set.
    pub face_set: String,
    /// The coordinate axis normal to the plane (0, 1, 2).
    pub axis: usize,
}

/// Which planes are kept.
#[derive(Clone, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Planes {
    /// Every face set (other than the fitted ones) that is planar and normal to an axis.
    #[default]
    Detect,
    /// These planes (each checked to be planar).
    Given(Vec<PlaneConstraint>),
}

/// Options of the fit. `FitSettings::default()` gives the documented defaults; the `with_*`
/// methods change one option.
#[derive(Clone, Debug, PartialEq)]
pub struct FitSettings {
    /// Smoothing weights. Default [`Smoothing::default`].
    pub smoothing: Smoothing,
    /// Outlier rule. Default a cut at 5 robust standard deviations.
    pub outliers: Outliers,
    /// Weight `tau` of the tangential part of the data residual (0: point-to-plane, 1:
    /// point-to-point). Default 0.01.
    pub tangential_weight: f64,
    /// Fit iterations (solves) at most. Default 10.
    pub max_iterations: usize,
    /// Stop when the RMS falls by less than this fraction. Default 1e-3.
    pub rms_tolerance: f64,
    /// Planes kept. Default detected.
    pub planes: Planes,
    /// Projection options. Default [`ProjectionSettings::default`].
    pub projection: ProjectionSettings,
    /// Gauss points per direction of the final Jacobian check. Default 4.
    pub jacobian_gauss: usize,
    /// Project the points in parallel (rayon). Default true.
    pub parallel: bool,
}

impl Default for FitSettings {
    fn default() -> Self {
        Self {
            smoothing: Smoothing::default(),
            outliers: Outliers::default(),
            tangential_weight: DEFAULT_TANGENTIAL_WEIGHT,
            max_iterations: 10,
            rms_tolerance: 1e-3,
            planes: Planes::Detect,
            projection: ProjectionSettings::default(),
            jacobian_gauss: 4,
            parallel: true,
        }
    }
}

impl FitSettings {
    /// With these smoothing weights.
    pub fn with_smoothing(mut self, s: Smoothing) -> Self {
        self.smoothing = s;
        self
    }
    /// With this outlier rule.
    pub fn with_outliers(mut self, o: Outliers) -> Self {
        self.outliers = o;
        self
    }
    /// With at most `n` fit iterations.
    pub fn with_max_iterations(mut self, n: usize) -> Self {
        self.max_iterations = n;
        self
    }
    /// With these planes.
    pub fn with_planes(mut self, p: Planes) -> Self {
        self.planes = p;
        self
    }

    fn validate(&self) -> Result<(), FitError> {
        let s = &self.smoothing;
        for (name, v) in [
            ("arc_length", s.arc_length),
            ("arc_curvature", s.arc_curvature),
            ("surface_curvature", s.surface_curvature),
            ("rms_tolerance", self.rms_tolerance),
            ("tangential_weight", self.tangential_weight),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(invalid(name, v, "must be finite and >= 0"));
            }
        }
        match self.outliers {
            Outliers::Cut { factor: v, .. } | Outliers::MaxDistance { distance: v }
                if !(v.is_finite() && v > 0.0) =>
            {
                return Err(invalid("outliers", v, "must be finite and > 0"));
            }
            Outliers::Cut { floor, .. } if !(floor.is_finite() && floor >= 0.0) => {
                return Err(invalid("outlier floor", floor, "must be finite and >= 0"));
            }
            _ => {}
        }
        if self.jacobian_gauss == 0 || self.jacobian_gauss > 16 {
            let v = self.jacobian_gauss as f64;
            return Err(invalid("jacobian_gauss", v, "must be 1..=16"));
        }
        Ok(())
    }
}

fn invalid(name: &'static str, value: f64, reason: &'static str) -> FitError {
    FitError::Mesh(MeshError::InvalidParameter {
        name,
        value,
        reason,
    })
}

/// One projection of the data onto the current surface.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FitIteration {
    /// 0 for the template, k after the k-th solve.
    pub iteration: usize,
    /// RMS distance of the points in use \[m\].
    pub rms: f64,
    /// Largest distance of the points in use \[m\].
    pub max: f64,
    /// Points in use.
    pub used: usize,
    /// Points left out by the outlier rule.
    pub rejected: usize,
    /// The distance cut applied \[m\] (infinite for [`Outliers::Keep`]).
    pub cut: f64,
}

/// Why the iterations stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FitStop {
    /// The RMS fell by less than the tolerance.
    Converged,
    /// The RMS rose; the previous geometry was kept.
    RmsRose,
    /// The iteration limit.
    MaxIterations,
}

/// What the fit did.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// Every projection, the template's first.
    pub iterations: Vec<FitIteration>,
    /// Why it stopped.
    pub stop: FitStop,
    /// Data points given.
    pub n_points: usize,
    /// Dofs fitted (per coordinate).
    pub fitted_dofs: usize,
    /// Planes kept.
    pub planes: Vec<PlaneConstraint>,
    /// det J of the fitted mesh at the Gauss points (min det, min scaled Jacobian).
    pub jacobian: JacobianReport,
    /// The final distance of every data point from the fitted surface \[m\], in input order.
    pub distances: Vec<f64>,
    /// Whether each point was in use at the final projection.
    pub used: Vec<bool>,
}

impl FitReport {
    /// The last projection (the fitted surface's RMS and max).
    pub fn last(&self) -> &FitIteration {
        self.iterations.last().expect("the template projection")
    }
}

/// The fitted mesh and the report.
#[derive(Clone, Debug)]
pub struct FittedMesh {
    /// The mesh with the fitted geometry and recomputed scale factors.
    pub mesh: Mesh,
    /// The report.
    pub report: FitReport,
}

/// A fit of a mesh's face sets to data: `SurfaceFit::new(&template, &["skin"])`, optionally
/// `.settings(..)`, then `.fit(&points)`.
#[derive(Clone, Debug)]
pub struct SurfaceFit<'a> {
    mesh: &'a Mesh,
    face_sets: Vec<String>,
    settings: FitSettings,
}

/// The fitted dofs and their face-local structure.
struct Unknowns {
    faces: Vec<BoundaryFace>,
    /// global dof of each unknown
    dofs: Vec<usize>,
    /// unknown of each global dof
    index: Vec<Option<usize>>,
    /// per face: (element function, unknown) of its trace functions
    face_functions: Vec<Vec<(usize, usize)>>,
}

impl<'a> SurfaceFit<'a> {
    /// Fit the union of `face_sets` of `template`.
    pub fn new(template: &'a Mesh, face_sets: &[&str]) -> Self {
        Self {
            mesh: template,
            face_sets: face_sets.iter().map(|s| s.to_string()).collect(),
            settings: FitSettings::default(),
        }
    }

    /// With these settings.
    pub fn settings(mut self, settings: FitSettings) -> Self {
        self.settings = settings;
        self
    }

    /// Fit the surface to `points` \[m\].
    pub fn fit(&self, points: &[Vector3<f64>]) -> Result<FittedMesh, FitError> {
        self.settings.validate()?;
        if points.is_empty() {
            return Err(FitError::NoPoints);
        }
        if let Some(index) = points.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
            return Err(FitError::NonFinitePoint { index });
        }
        let unknowns = self.unknowns()?;
        let planes = self.planes()?;
        let fixed = self.plane_dofs(&planes)?;
        let template = self.mesh.geometry().to_vec();
        let smoothing = smoothing_matrices(self.mesh, &unknowns, &self.settings.smoothing);
        let (geometry, iterations, stop) =
            self.iterate(points, &unknowns, &fixed, &smoothing, &template)?;
        let mesh = self.follow(&unknowns, &fixed, &geometry, &template)?;
        let q = VolumeQuadrature::gauss(self.settings.jacobian_gauss)?;
        let jacobian = mesh.check_orientation(&q).map_err(|e| match e {
            MeshError::InvertedElement { element, xi, det_j } => {
                FitError::Inverted { element, xi, det_j }
            }
            e => FitError::Mesh(e),
        })?;
        let (distances, used, _) = self.measure(&mesh, mesh.geometry(), &unknowns, points)?;
        let report = FitReport {
            iterations,
            stop,
            n_points: points.len(),
            fitted_dofs: unknowns.dofs.len(),
            planes,
            jacobian,
            distances: distances.iter().map(|p| p.distance).collect(),
            used,
        };
        Ok(FittedMesh { mesh, report })
    }

    fn unknowns(&self) -> Result<Unknowns, FitError> {
        let mesh = self.mesh;
        let mut faces = Vec::new();
        for name in &self.face_sets {
            faces.extend_from_slice(mesh.face_set(name)?);
        }
        faces.sort();
        faces.dedup();
        if faces.is_empty() {
            return Err(FitError::Mesh(MeshError::Topology("no face to fit".into())));
        }
        let dofs = mesh.trace_dofs_of(&faces);
        let mut index = vec![None; mesh.n_dofs()];
        for (u, &g) in dofs.iter().enumerate() {
            index[g] = Some(u);
        }
        let nd = mesh.kind().derivs_per_node();
        let face_functions = faces
            .iter()
            .map(|bf| {
                let ed = mesh.element_dofs(bf.element);
                bf.face
                    .nodes()
                    .iter()
                    .flat_map(|&k| (0..nd).map(move |d| (k, d)))
                    .filter(|&(_, d)| (d >> bf.face.axis) & 1 == 0)
                    .map(|(k, d)| {
                        let f = k * nd + d;
                        (f, index[ed[f] as usize].expect("a trace dof"))
                    })
                    .collect()
            })
            .collect();
        Ok(Unknowns {
            faces,
            dofs,
            index,
            face_functions,
        })
    }

    /// The planes kept: detected or given (and checked).
    fn planes(&self) -> Result<Vec<PlaneConstraint>, FitError> {
        match &self.settings.planes {
            Planes::Detect => Ok(self
                .mesh
                .face_sets()
                .keys()
                .filter(|name| !self.face_sets.contains(name))
                .filter_map(|name| {
                    (0..3)
                        .find(|&axis| is_plane(self.mesh, name, axis))
                        .map(|axis| PlaneConstraint {
                            face_set: name.clone(),
                            axis,
                        })
                })
                .collect()),
            Planes::Given(given) => {
                for p in given {
                    self.mesh.face_set(&p.face_set)?;
                    if p.axis > 2 {
                        return Err(invalid("plane axis", p.axis as f64, "must be 0, 1 or 2"));
                    }
                    let dev = plane_deviation_value(self.mesh, &p.face_set, p.axis);
                    if dev > plane_tolerance(self.mesh) {
                        return Err(FitError::NotPlanar {
                            face_set: p.face_set.clone(),
                            axis: p.axis,
                            deviation: dev,
                        });
                    }
                }
                Ok(given.clone())
            }
        }
    }

    /// Per coordinate, the trace dofs of the planes normal to it.
    fn plane_dofs(&self, planes: &[PlaneConstraint]) -> Result<[Vec<bool>; 3], FitError> {
        let mut fixed = [0, 1, 2].map(|_| vec![false; self.mesh.n_dofs()]);
        for p in planes {
            for g in self.mesh.face_trace_dofs(&p.face_set)? {
                fixed[p.axis][g] = true;
            }
        }
        Ok(fixed)
    }

    /// Project every point onto the fitted faces of `geometry`; distances and the use flags.
    fn measure(
        &self,
        mesh: &Mesh,
        geometry: &[Vector3<f64>],
        unknowns: &Unknowns,
        points: &[Vector3<f64>],
    ) -> Result<(Vec<FaceProjection>, Vec<bool>, f64), FitError> {
        let projector =
            FaceProjector::new(mesh, geometry, &unknowns.faces, self.settings.projection)?;
        let proj: Vec<FaceProjection> = if self.settings.parallel {
            points.par_iter().map(|p| projector.project(p)).collect()
        } else {
            points.iter().map(|p| projector.project(p)).collect()
        };
        let d: Vec<f64> = proj.iter().map(|p| p.distance).collect();
        let cut = distance_cut(&d, self.settings.outliers);
        let used = d.iter().map(|&x| x <= cut).collect();
        Ok((proj, used, cut))
    }

    /// Alternate projection and solve until the RMS stops falling.
    fn iterate(
        &self,
        points: &[Vector3<f64>],
        unknowns: &Unknowns,
        fixed: &[Vec<bool>; 3],
        smoothing: &FaceMatrices,
        template: &[Vector3<f64>],
    ) -> Result<(Vec<Vector3<f64>>, Vec<FitIteration>, FitStop), FitError> {
        let mut geometry = template.to_vec();
        let (mut proj, mut used, mut cut) = self.measure(self.mesh, &geometry, unknowns, points)?;
        let mut rows = vec![iteration_row(0, &proj, &used, cut)];
        for it in 1..=self.settings.max_iterations {
            let next = self.solve(
                points, &proj, &used, unknowns, fixed, smoothing, &geometry, template,
            )?;
            let (p, u, c) = self.measure(self.mesh, &next, unknowns, points)?;
            let row = iteration_row(it, &p, &u, c);
            let prev = rows.last().expect("a row").rms;
            rows.push(row);
            if row.rms > prev {
                return Ok((geometry, rows, FitStop::RmsRose));
            }
            (geometry, proj, used, cut) = (next, p, u, c);
            if prev - row.rms <= self.settings.rms_tolerance * prev {
                return Ok((geometry, rows, FitStop::Converged));
            }
        }
        let _ = cut;
        Ok((geometry, rows, FitStop::MaxIterations))
    }

    /// One solve of the normal equations for fixed projections.
    #[allow(clippy::too_many_arguments)]
    fn solve(
        &self,
        points: &[Vector3<f64>],
        proj: &[FaceProjection],
        used: &[bool],
        unknowns: &Unknowns,
        fixed: &[Vec<bool>; 3],
        smoothing: &FaceMatrices,
        geometry: &[Vector3<f64>],
        template: &[Vector3<f64>],
    ) -> Result<Vec<Vector3<f64>>, FitError> {
        let n = unknowns.dofs.len();
        let mut system = smoothing.clone();
        let mut rhs = vec![0.0; 3 * n];
        if self.settings.smoothing.reference == SmoothingReference::Template {
            system.multiply_add(unknowns, template, &mut rhs);
        }
        let tau = self.settings.tangential_weight;
        add_data(
            self.mesh,
            unknowns,
            points,
            proj,
            used,
            tau,
            &mut system,
            &mut rhs,
        );
        let triplets = system.triplets(unknowns);
        let fix: Vec<Option<f64>> = (0..3 * n)
            .map(|i| {
                let (g, c) = (unknowns.dofs[i / 3], i % 3);
                fixed[c][g].then_some(geometry[g][c])
            })
            .collect();
        let x = solve_constrained(3 * n, &triplets, &[rhs], &fix).map_err(|f| {
            let f = match f {
                SolveFailure::Unsupported { index } => {
                    SolveFailure::Unsupported { index: index / 3 }
                }
                f => f,
            };
            self.solve_error("fit", f, &unknowns.dofs)
        })?;
        let mut out = geometry.to_vec();
        for (u, &g) in unknowns.dofs.iter().enumerate() {
            out[g] = Vector3::new(x[0][3 * u], x[0][3 * u + 1], x[0][3 * u + 2]);
        }
        Ok(out)
    }

    fn solve_error(&self, system: &'static str, f: SolveFailure, dofs: &[usize]) -> FitError {
        match f {
            SolveFailure::Unsupported { index } => {
                let dof = dofs.get(index).copied().unwrap_or(index);
                FitError::Unsupported {
                    system,
                    dof,
                    node: self.mesh.dofs()[dof].node,
                }
            }
            SolveFailure::NotPositiveDefinite => FitError::NotPositiveDefinite { system },
        }
    }

    /// The interior follows the fitted boundary (Laplace); scale factors recomputed.
    fn follow(
        &self,
        unknowns: &Unknowns,
        fixed: &[Vec<bool>; 3],
        geometry: &[Vector3<f64>],
        template: &[Vector3<f64>],
    ) -> Result<Mesh, FitError> {
        let n = self.mesh.n_dofs();
        let prescribed: [Vec<Option<f64>>; 3] = [0, 1, 2].map(|c| {
            (0..n)
                .map(|g| {
                    if unknowns.index[g].is_some() {
                        Some(geometry[g][c] - template[g][c])
                    } else {
                        fixed[c][g].then_some(0.0)
                    }
                })
                .collect()
        });
        let k = laplace_triplets(self.mesh, self.settings.parallel);
        let all: Vec<usize> = (0..n).collect();
        let u = harmonic_extension(self.mesh, &k, &prescribed, self.settings.parallel)
            .map_err(|(_, f)| self.solve_error("interior", f, &all))?;
        let moved: Vec<Vector3<f64>> = template.iter().zip(&u).map(|(x, d)| x + d).collect();
        Ok(self.mesh.with_geometry_rescaled(moved)?)
    }
}

fn iteration_row(it: usize, proj: &[FaceProjection], used: &[bool], cut: f64) -> FitIteration {
    let (mut sum2, mut max, mut n) = (0.0, 0.0f64, 0usize);
    for (p, &u) in proj.iter().zip(used) {
        if u {
            sum2 += p.distance * p.distance;
            max = max.max(p.distance);
            n += 1;
        }
    }
    FitIteration {
        iteration: it,
        rms: if n > 0 { (sum2 / n as f64).sqrt() } else { 0.0 },
        max,
        used: n,
        rejected: proj.len() - n,
        cut,
    }
}

/// The distance beyond which points are not used.
fn distance_cut(d: &[f64], rule: Outliers) -> f64 {
    match rule {
        Outliers::Keep => f64::INFINITY,
        Outliers::MaxDistance { distance } => distance,
        Outliers::Cut { factor, floor } => {
            let mut s = d.to_vec();
            s.sort_unstable_by(f64::total_cmp);
            let median = s[s.len() / 2];
            (factor * median / HALF_NORMAL_MEDIAN).max(floor)
        }
    }
}

/// Largest deviation of a face set from the plane `x[axis] = x0` (`x0` its first node's
/// coordinate): node values off the plane, in-plane derivatives with a normal component.
fn plane_deviation_value(mesh: &Mesh, set: &str, axis: usize) -> f64 {
    let Ok(dofs) = mesh.face_trace_dofs(set) else {
        return f64::INFINITY;
    };
    let geo = mesh.geometry();
    let x0 = dofs
        .iter()
        .find(|&&g| mesh.dofs()[g].order == 0)
        .map(|&g| geo[g][axis])
        .unwrap_or(0.0);
    dofs.iter()
        .map(|&g| {
            if mesh.dofs()[g].order == 0 {
                (geo[g][axis] - x0).abs()
            } else {
                geo[g][axis].abs()
            }
        })
        .fold(0.0, f64::max)
}

fn plane_tolerance(mesh: &Mesh) -> f64 {
    let pos = mesh.node_positions();
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for p in &pos {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    PLANE_TOLERANCE * (hi - lo).norm()
}

/// Whether the face set is the plane `x[axis] = const` to the tolerance.
fn is_plane(mesh: &Mesh, set: &str, axis: usize) -> bool {
    plane_deviation_value(mesh, set, axis) <= plane_tolerance(mesh)
}

/// Face-local dense matrices over each face's trace functions and the three coordinates
/// (index `3 a + c` for trace function `a`, coordinate `c`): the unknowns' quadratic form.
#[derive(Clone)]
struct FaceMatrices {
    /// per face, row-major `3m x 3m`, `m` = number of trace functions of the face
    blocks: Vec<Vec<f64>>,
}

impl FaceMatrices {
    /// The global unknown of local row `i` of a face block.
    fn unknown(funcs: &[(usize, usize)], i: usize) -> usize {
        3 * funcs[i / 3].1 + i % 3
    }

    fn triplets(&self, unknowns: &Unknowns) -> Vec<(u32, u32, f64)> {
        let mut out = Vec::new();
        for (block, funcs) in self.blocks.iter().zip(&unknowns.face_functions) {
            let m = 3 * funcs.len();
            for i in 0..m {
                for j in 0..m {
                    let (ui, uj) = (Self::unknown(funcs, i), Self::unknown(funcs, j));
                    out.push((ui as u32, uj as u32, block[i * m + j]));
                }
            }
        }
        out
    }

    /// `rhs += M x` for the unknowns' entries of the field `x`.
    fn multiply_add(&self, unknowns: &Unknowns, x: &[Vector3<f64>], rhs: &mut [f64]) {
        for (block, funcs) in self.blocks.iter().zip(&unknowns.face_functions) {
            let m = 3 * funcs.len();
            for i in 0..m {
                for j in 0..m {
                    let xj = x[unknowns.dofs[funcs[j / 3].1]][j % 3];
                    rhs[Self::unknown(funcs, i)] += block[i * m + j] * xj;
                }
            }
        }
    }
}

/// The smoothing form per face (see the module documentation), divided by the face count.
fn smoothing_matrices(mesh: &Mesh, unknowns: &Unknowns, s: &Smoothing) -> FaceMatrices {
    let gl = GaussLegendre::new(SMOOTHING_GAUSS).expect("a valid Gauss order");
    let nf = mesh.n_element_functions();
    let per_face = 1.0 / unknowns.faces.len() as f64;
    let weights = [
        0.0,
        s.arc_length,
        s.arc_length,
        s.arc_curvature,
        s.arc_curvature,
        2.0 * s.surface_curvature,
    ];
    let mut jets = [[0.0; 6]; MAX_FUNCTIONS];
    let blocks = unknowns
        .faces
        .iter()
        .zip(&unknowns.face_functions)
        .map(|(bf, funcs)| {
            let m = funcs.len();
            let w = mesh.element_weights(bf.element);
            let mut block = vec![0.0; 9 * m * m];
            for (s0, ws) in gl.points.iter().zip(&gl.weights) {
                for (t0, wt) in gl.points.iter().zip(&gl.weights) {
                    face_basis_jets(mesh, bf, [*s0, *t0], &mut jets[..nf]);
                    let wq = ws * wt * per_face;
                    for (a, &(fa, _)) in funcs.iter().enumerate() {
                        for (b, &(fb, _)) in funcs.iter().enumerate() {
                            let v: f64 =
                                (1..6).map(|k| weights[k] * jets[fa][k] * jets[fb][k]).sum();
                            for c in 0..3 {
                                block[(3 * a + c) * 3 * m + 3 * b + c] += wq * v * w[fa] * w[fb];
                            }
                        }
                    }
                }
            }
            block
        })
        .collect();
    FaceMatrices { blocks }
}

/// Add the data term of the points in use: `(1/N) sum_d r^T M_d r` with `r = x(xi_d) - p_d`,
/// `M_d = n n^T + tau (I - n n^T)` (`n` the face normal at the projection).
#[allow(clippy::too_many_arguments)]
fn add_data(
    mesh: &Mesh,
    unknowns: &Unknowns,
    points: &[Vector3<f64>],
    proj: &[FaceProjection],
    used: &[bool],
    tau: f64,
    system: &mut FaceMatrices,
    rhs: &mut [f64],
) {
    let n_used = used.iter().filter(|&&u| u).count().max(1) as f64;
    let nf = mesh.n_element_functions();
    let mut v = [0.0; MAX_FUNCTIONS];
    for ((p, pr), _) in points.iter().zip(proj).zip(used).filter(|(_, u)| **u) {
        let bf = &unknowns.faces[pr.face];
        let funcs = &unknowns.face_functions[pr.face];
        let m = funcs.len();
        let w = mesh.element_weights(bf.element);
        mesh.basis().values_into(bf.face.xi(pr.st), &mut v[..nf]);
        let phi: Vec<f64> = funcs.iter().map(|&(f, _)| v[f] * w[f]).collect();
        let metric =
            pr.normal * pr.normal.transpose() * (1.0 - tau) + nalgebra::Matrix3::identity() * tau;
        let mp = metric * p;
        let block = &mut system.blocks[pr.face];
        for a in 0..m {
            for c in 0..3 {
                let row = (3 * a + c) * 3 * m;
                for b in 0..m {
                    for d in 0..3 {
                        block[row + 3 * b + d] += phi[a] * phi[b] * metric[(c, d)] / n_used;
                    }
                }
                rhs[3 * funcs[a].1 + c] += phi[a] * mp[c] / n_used;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::{PhantomGeometry, PhantomPart, PhantomSpec};
    use crate::mesh::ElementKind;
    use nalgebra::Matrix3;

    /// The default cut is `5 sigma` (sigma from the median) above its floor, the floor below:
    /// distances of 1 um with one point at 50 um keep the far one (within 0.1 mm), distances of
    /// 1 mm with one at 20 mm cut it.
    #[test]
    fn the_outlier_cut_has_a_floor() {
        let mut tiny = vec![1e-6; 99];
        tiny.push(5e-5);
        let cut = distance_cut(&tiny, Outliers::default());
        assert_eq!(cut, DEFAULT_CUT_FLOOR);
        let mut noisy = vec![1e-3; 99];
        noisy.push(2e-2);
        let cut = distance_cut(&noisy, Outliers::default());
        assert!((cut - 5.0 * 1e-3 / HALF_NORMAL_MEDIAN).abs() < 1e-15 && cut < 2e-2);
        let no_floor = Outliers::Cut {
            factor: 5.0,
            floor: 0.0,
        };
        assert!(distance_cut(&tiny, no_floor) < 5e-5);
    }

    /// With the true parameters of the data as projections, one solve of the normal equations
    /// recovers a surface the template represents (an affine image), for any tangential
    /// weight.
    #[test]
    fn one_solve_with_the_true_parameters_recovers_a_representable_surface() {
        let mesh = PhantomSpec {
            geometry: PhantomGeometry::Interpolated,
            ..PhantomSpec::level(PhantomPart::Quarter, 1)
        }
        .build(ElementKind::Hermite)
        .unwrap();
        let a = Matrix3::new(1.06, 0.01, 0.0, -0.02, 0.93, 0.0, 0.0, 0.03, 1.04);
        let target = mesh.affine_image(&a, &Vector3::zeros());
        for tau in [1.0, 0.01] {
            let mut settings = FitSettings::default()
                .with_smoothing(Smoothing::default().scaled(0.0))
                .with_planes(Planes::Given(Vec::new()));
            settings.tangential_weight = tau;
            let fit = SurfaceFit::new(&mesh, &["skin"]).settings(settings);
            let unknowns = fit.unknowns().unwrap();
            let (mut points, mut proj) = (Vec::new(), Vec::new());
            for (fi, bf) in unknowns.faces.iter().enumerate() {
                for i in 0..6 {
                    for j in 0..6 {
                        let st = [(i as f64 + 0.3) / 6.0, (j as f64 + 0.6) / 6.0];
                        let p = mesh.eval(&target, bf.element, bf.face.xi(st));
                        let normal = Vector3::new(0.3, 0.9, 0.1).normalize();
                        points.push(p);
                        proj.push(FaceProjection {
                            face: fi,
                            st,
                            point: p,
                            distance: 0.0,
                            on_edge: false,
                            normal,
                        });
                    }
                }
            }
            let used = vec![true; points.len()];
            let fixed = [0, 1, 2].map(|_| vec![false; mesh.n_dofs()]);
            let smoothing = smoothing_matrices(&mesh, &unknowns, &fit.settings.smoothing);
            let g = mesh.geometry();
            let out = fit
                .solve(&points, &proj, &used, &unknowns, &fixed, &smoothing, g, g)
                .unwrap();
            let worst = unknowns
                .dofs
                .iter()
                .map(|&d| (out[d] - target[d]).norm())
                .fold(0.0, f64::max);
            // the normal equations square the condition number, and the tangential directions
            // carry the weight tau: 1e-9 m / tau on a 0.12 m body
            assert!(worst < 1e-9 / tau, "tau {tau}: {worst:e}");
        }
    }
}
