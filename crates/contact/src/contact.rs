//! Frictional contact of rigid plates with the skin, as a [`Contribution`] to the virtual work.
//!
//! # Formulation
//!
//! Contact is enforced at the Gauss points of the skin faces (not at nodes: Hermite node values
//! do not bound the surface), integrated over the **reference** skin area `dA0`:
//!
//! * normal traction (per reference area) `t_N = <lambda_N - eps_N g>`, `<.>` the positive part,
//!   with `lambda_N` the augmented-Lagrangian multiplier of the point (0 at the start) and
//!   `eps_N` the penalty \[Pa/m\]; energy `(<lambda_N - eps_N g>^2 - lambda_N^2) / (2 eps_N)`;
//! * after Newton converges, Uzawa updates `lambda_N <- t_N` are repeated until the largest
//!   penetration is below the tolerance, so that the result does not depend on the penalty
//!   (frictionless scenes augment only at the last load step, since their end state does not
//!   depend on the path). Point-wise constraints can contradict each other on a face only partly
//!   in contact (a cubic face cannot be flat on part of itself): that part of the penetration no
//!   displacement can remove, and the augmentation stops when a pass reduces the penetration by
//!   less than 30 %, reporting `tolerance_met = false`; it shrinks with refinement;
//! * friction (only when `mu > 0`): trial tangential traction
//!   `t_T* = t_T,old - eps_T P_T (x - x_old)`, stick if `|t_T*| <= mu t_N`, otherwise slip with
//!   `t_T = mu t_N t_T*/|t_T*|` (return map), history `(x_old, t_T,old)` updated when a step is
//!   accepted;
//! * force on the body `(t_N n + t_T) dA0`; the residual gets `-(t_N n + t_T) N_f dA0`.
//!
//! Linearisation: normal `eps_N n (x) n N_f N_h dA0` on points with `lambda_N - eps_N g >= 0`
//! (touching points count as active, so a plate that has just touched already stiffens the
//! system), stick `eps_T P_T N_f N_h dA0`; slip
//! `[mu t_N eps_T / |t_T*| (P_T - tau (x) tau) + mu eps_N tau (x) n] N_f N_h dA0`, whose second
//! term (the slip traction follows the normal one) is not symmetric: a frictional scene then
//! declares itself non-symmetric and the solver factorises with sparse LU (quadratic convergence).
//! `symmetric_friction = true` drops that term and keeps LDL^T (linear convergence while points
//! slip).
//!
//! Penalty: `eps_N = factor * mu0 / h` with `h` the mean skin-face diameter and `factor` 1000 by
//! default (a traction of `mu0` penetrates `h / 1000` before augmentation).

use crate::ContactError;
use crate::plate::{Plate, PlateSpec};
use mamma_hermite::{BoundaryFace, FaceQuadrature, LocalFace, MAX_FUNCTIONS};
use mamma_mechanics::{Contribution, ContributionContext, ElementSink, MechanicsError, Problem};
use nalgebra::{DMatrix, Vector3};
use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::math::Vector;
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy};
use serde::{Deserialize, Serialize};

fn default_factor() -> f64 {
    1000.0
}
fn default_tolerance() -> f64 {
    1e-6
}
fn default_surfaces() -> Vec<String> {
    vec!["skin".into()]
}
fn default_points() -> usize {
    4
}

/// Contact settings of a scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSettings {
    /// Face sets that can touch the plates. Default `["skin"]`.
    #[serde(default = "default_surfaces")]
    pub surfaces: Vec<String>,
    /// Penalty factor: `eps_N = factor * mu0 / h`. Default 1000.
    #[serde(default = "default_factor")]
    pub penalty_factor: f64,
    /// Explicit normal penalty \[Pa/m\], overriding the factor.
    #[serde(default)]
    pub penalty: Option<f64>,
    /// Tangential penalty over the normal one. Default 1.
    #[serde(default = "one")]
    pub tangential_ratio: f64,
    /// Largest penetration accepted after augmentation \[m\]. Default 1e-6 (0.001 mm).
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
    /// Gauss points per direction on each skin face. Default 4.
    #[serde(default = "default_points")]
    pub points: usize,
    /// Augment at every load step (needed for friction, whose history depends on the path);
    /// otherwise only the last step is augmented, since the frictionless end state does not
    /// depend on intermediate multipliers. Default false (frictional plates always augment).
    #[serde(default)]
    pub augment_every_step: bool,
    /// Largest number of augmentations per load step. Default 30.
    #[serde(default = "default_max_aug")]
    pub max_augmentations: usize,
    /// Linearise frictional slip with the symmetric part only (keeps the LDL^T solver; Newton then
    /// converges linearly while points slip). Default false: the consistent, non-symmetric slip
    /// tangent with a sparse LU solve, quadratic convergence.
    #[serde(default)]
    pub symmetric_friction: bool,
    /// Largest factor by which the normal (and tangential) penalty may be raised at the last
    /// load step when the augmentation stalls above `tolerance` (a pass reduces the penetration
    /// by less than 30 %): the penalty is multiplied by 10 per stall until this factor is
    /// reached. The Uzawa contraction per pass is about `k / (k + eps_N)`, `k` the body's
    /// normal stiffness, which grows with the compression; raising `eps_N` restores it. Earlier
    /// load steps, and a retried last step, use the initial penalty. Default 1 (never raised);
    /// 100 brings the level-1 ML phantom from 1.5e-5 m to 1.1e-6 m (docs/contact.md).
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub penalty_growth: f64,
}

fn default_max_aug() -> usize {
    30
}

fn one() -> f64 {
    1.0
}

fn is_one(v: &f64) -> bool {
    *v == 1.0
}

impl Default for ContactSettings {
    fn default() -> Self {
        Self {
            surfaces: default_surfaces(),
            penalty_factor: default_factor(),
            penalty: None,
            tangential_ratio: 1.0,
            tolerance: default_tolerance(),
            points: default_points(),
            augment_every_step: false,
            max_augmentations: default_max_aug(),
            symmetric_friction: false,
            penalty_growth: 1.0,
        }
    }
}

/// Per-point friction history.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct History {
    x_old: Vector3<f64>,
    t_old: Vector3<f64>,
    initialised: bool,
}

/// Per plate state.
#[derive(Clone, Debug, Default)]
struct PlateState {
    multipliers: Vec<f64>,
    history: Vec<History>,
}

/// Summary of one plate at a converged state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlateReport {
    /// Plate name.
    pub name: String,
    /// Force the body exerts on the plate \[N\] (3-vector).
    pub force: [f64; 3],
    /// Its component along the plate normal, pointing away from the body \[N\] (positive when
    /// compressing).
    pub normal_force: f64,
    /// Magnitude of the in-plane component \[N\].
    pub tangential_force: f64,
    /// Deformed skin area in contact \[m^2\].
    pub contact_area: f64,
    /// Largest penetration at a contact point \[m\] (0 when separated).
    pub max_penetration: f64,
    /// Whether the augmentation brought the penetration below the tolerance (false when it
    /// stalled above it, see [`ContactSettings::tolerance`]).
    pub tolerance_met: bool,
    /// Number of contact points in contact.
    pub active_points: usize,
    /// Plate centre at the state \[m\].
    pub position: [f64; 3],
}

/// Contact pressure at one skin Gauss point (for output).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactPoint {
    /// Element.
    pub element: usize,
    /// Element reference coordinates.
    pub xi: [f64; 3],
    /// Deformed position \[m\].
    pub x: [f64; 3],
    /// Normal contact pressure on the deformed surface \[Pa\].
    pub pressure: f64,
    /// Plate index.
    pub plate: usize,
}

/// Rigid plates against the skin.
pub struct ContactSet {
    plates: Vec<Plate>,
    faces: Vec<BoundaryFace>,
    quad: Vec<FaceQuadrature>,
    basis: Vec<Vec<f64>>,
    /// Reference area weight `dA0 * w` per face and point.
    da0: Vec<Vec<f64>>,
    eps_n: f64,
    eps_t: f64,
    /// The initial penalties (`eps_n`, `eps_t` are raised by `penalty_growth` at most).
    eps_n0: f64,
    eps_t0: f64,
    penalty_growth: f64,
    tolerance: f64,
    npts: usize,
    every_step: bool,
    max_augmentations: usize,
    consistent_slip: bool,
    /// Augmentations in the current step and the worst penetration after each.
    passes: Vec<f64>,
    /// Whether the last accepted state met the penetration tolerance.
    met: bool,
    depth: f64,
    state: Vec<PlateState>,
    saved: Vec<PlateState>,
}

impl std::fmt::Debug for ContactSet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ContactSet")
            .field("plates", &self.plates)
            .field("faces", &self.faces.len())
            .field("eps_n", &self.eps_n)
            .finish()
    }
}

impl ContactSet {
    /// Set up contact of `plates` with the problem's surfaces. Fails if a plate starts inside the
    /// body (a skin point under the rectangle with `g < -tolerance` at load factor 0) or if two
    /// facing plates would pass through each other.
    pub fn new(
        problem: &Problem,
        plates: &[PlateSpec],
        settings: &ContactSettings,
    ) -> Result<Self, ContactError> {
        if plates.is_empty() {
            return Err(ContactError::NoPlates);
        }
        let bad = |field: &'static str, reason: &'static str| ContactError::InvalidSetting {
            field,
            reason,
        };
        if !(settings.penalty_factor.is_finite() && settings.penalty_factor > 0.0) {
            return Err(bad("penalty_factor", "must be finite and > 0"));
        }
        if let Some(p) = settings.penalty
            && !(p.is_finite() && p > 0.0)
        {
            return Err(bad("penalty", "must be finite and > 0"));
        }
        if !(settings.tolerance.is_finite() && settings.tolerance > 0.0) {
            return Err(bad("tolerance", "must be finite and > 0"));
        }
        if !(settings.tangential_ratio.is_finite() && settings.tangential_ratio > 0.0) {
            return Err(bad("tangential_ratio", "must be finite and > 0"));
        }
        if !(settings.penalty_growth.is_finite() && settings.penalty_growth >= 1.0) {
            return Err(bad("penalty_growth", "must be finite and >= 1"));
        }
        if settings.points == 0 || settings.points > 16 {
            return Err(bad("points", "must be between 1 and 16"));
        }
        let specs = plates;
        let mut plates: Vec<Plate> = specs.iter().map(Plate::new).collect::<Result<_, _>>()?;
        let mesh = &problem.mesh;
        let mut faces = Vec::new();
        for s in &settings.surfaces {
            faces.extend_from_slice(mesh.face_set(s).map_err(ContactError::Mesh)?);
        }
        faces.sort_unstable();
        faces.dedup();
        let quad: Vec<FaceQuadrature> = LocalFace::ALL
            .iter()
            .map(|f| FaceQuadrature::gauss(*f, settings.points))
            .collect::<Result<_, _>>()
            .map_err(ContactError::Mesh)?;
        let basis_fn = mesh.basis();
        let nf = mesh.n_element_functions();
        let basis: Vec<Vec<f64>> = quad
            .iter()
            .map(|q| {
                let mut v = vec![0.0; q.points.len() * nf];
                for (g, xi) in q.points.iter().enumerate() {
                    basis_fn.values_into(*xi, &mut v[g * nf..(g + 1) * nf]);
                }
                v
            })
            .collect();
        let mut da0 = Vec::with_capacity(faces.len());
        let mut diam = 0.0;
        for bf in &faces {
            let q = &quad[bf.face.index()];
            let w: Vec<f64> = q
                .face_points
                .iter()
                .zip(&q.weights)
                .map(|(st, w)| {
                    mesh.face_normal(mesh.geometry(), bf.element, bf.face, *st)
                        .1
                        * w
                })
                .collect();
            diam += w.iter().sum::<f64>().sqrt();
            da0.push(w);
        }
        let h = diam / faces.len().max(1) as f64;
        let mu = problem.shear_modulus();
        let eps_n = settings.penalty.unwrap_or(settings.penalty_factor * mu / h);
        let eps_t = settings.tangential_ratio * eps_n;
        let (lo, hi) = (0..mesh.n_elements()).fold(
            (
                Vector3::repeat(f64::INFINITY),
                Vector3::repeat(f64::NEG_INFINITY),
            ),
            |(lo, hi), e| {
                let (a, b) = mesh.element_aabb(mesh.geometry(), e);
                (lo.inf(&a), hi.sup(&b))
            },
        );
        let depth = 2.0 * (hi - lo).norm();
        let npts = settings.points * settings.points;
        // plates that start touching: shift to the closest contact point
        for (p, spec) in plates.iter_mut().zip(specs) {
            if spec.start_touching {
                let mut min_gap = f64::INFINITY;
                for bf in &faces {
                    for xi in &quad[bf.face.index()].points {
                        let x = mesh.point(bf.element, *xi);
                        if p.covers(&x, 0.0) {
                            min_gap = min_gap.min(p.gap(&x, 0.0));
                        }
                    }
                }
                if min_gap.is_finite() {
                    p.shift_start(min_gap);
                }
            }
        }
        let state: Vec<PlateState> = plates
            .iter()
            .map(|_| PlateState {
                multipliers: vec![0.0; faces.len() * npts],
                history: vec![History::default(); faces.len() * npts],
            })
            .collect();
        let set = Self {
            plates,
            faces,
            quad,
            basis,
            da0,
            eps_n,
            eps_t,
            eps_n0: eps_n,
            eps_t0: eps_t,
            penalty_growth: settings.penalty_growth,
            tolerance: settings.tolerance,
            npts,
            every_step: settings.augment_every_step,
            max_augmentations: settings.max_augmentations,
            consistent_slip: !settings.symmetric_friction,
            passes: Vec::new(),
            met: true,
            depth,
            saved: state.clone(),
            state,
        };
        set.check_initial(problem)?;
        Ok(set)
    }

    fn check_initial(&self, problem: &Problem) -> Result<(), ContactError> {
        let mesh = &problem.mesh;
        let size = self.depth / 2.0;
        for p in &self.plates {
            let mut worst = 0.0f64;
            for bf in &self.faces {
                let q = &self.quad[bf.face.index()];
                for xi in &q.points {
                    let x = mesh.point(bf.element, *xi);
                    if p.covers(&x, 0.0) {
                        worst = worst.min(p.gap(&x, 0.0));
                    }
                }
            }
            if worst < -1e-9 * size.max(1e-3) - self.tolerance {
                return Err(ContactError::StartsInside {
                    plate: p.name.clone(),
                    penetration: -worst,
                });
            }
        }
        // facing plates must not cross
        for (i, a) in self.plates.iter().enumerate() {
            for b in &self.plates[i + 1..] {
                if a.n.dot(&b.n) < -0.999 {
                    // distance between the surfaces along a.n at lambda
                    let sep = |l: f64| a.n.dot(&(b.position(l) - a.position(l)));
                    if sep(0.0) > 0.0 && sep(1.0) <= 0.0 {
                        return Err(ContactError::PlatesCross {
                            a: a.name.clone(),
                            b: b.name.clone(),
                            gap_at_end: sep(1.0),
                        });
                    }
                }
            }
        }
        Ok(())
    }

    /// The plates.
    pub fn plates(&self) -> &[Plate] {
        &self.plates
    }

    /// Boundary faces that are **not** contact surfaces and pass through a plate in the geometry
    /// `x` at load factor `lambda`: the largest depth behind each plate (sampled on a 5 x 5 grid
    /// per face, points under the plate's rectangle only), reported when it exceeds
    /// `max(100 tolerance, 1e-5 m)` plus the contact surfaces' own largest penetration (which
    /// reaches the neighbouring faces through the shared edges). Such a face is not stopped by the plate (it is not a contact
    /// surface), so the state is unphysical there: add the face set to `surfaces`. Faces that
    /// carry a boundary condition (supports, symmetry planes) are not checked.
    ///
    /// Returns `(plate name, face count, largest depth [m])` per offending plate.
    pub fn uncovered_penetrations(
        &self,
        problem: &Problem,
        x: &[Vector3<f64>],
        lambda: f64,
    ) -> Vec<(String, usize, f64)> {
        let mesh = &problem.mesh;
        let contact: std::collections::HashSet<BoundaryFace> = self.faces.iter().copied().collect();
        let mut skip: std::collections::HashSet<BoundaryFace> = std::collections::HashSet::new();
        for bc in &problem.boundary_conditions {
            if let Ok(set) = mesh.face_set(bc.faces()) {
                skip.extend(set.iter().copied());
            }
        }
        let mut interior = std::collections::HashSet::new();
        for f in mesh.interior_faces() {
            interior.insert(BoundaryFace {
                element: f.a.0,
                face: f.a.1,
            });
            interior.insert(BoundaryFace {
                element: f.b.0,
                face: f.b.1,
            });
        }
        let n = 5;
        let deepest_on = |plate: &Plate, bf: BoundaryFace| {
            let [b, c] = bf.face.tangent_axes();
            let mut deepest = 0.0f64;
            for i in 0..n {
                for j in 0..n {
                    let mut xi = [0.0; 3];
                    xi[bf.face.axis] = bf.face.side as f64;
                    xi[b] = i as f64 / (n - 1) as f64;
                    xi[c] = j as f64 / (n - 1) as f64;
                    let p = mesh.eval(x, bf.element, xi);
                    if plate.covers(&p, lambda) {
                        deepest = deepest.max(-plate.gap(&p, lambda));
                    }
                }
            }
            deepest
        };
        let mut out = Vec::new();
        for plate in &self.plates {
            // the contact surfaces' own penetration reaches the neighbouring faces through the
            // shared edges: only what goes deeper than that (plus a margin) is reported
            let own = self
                .faces
                .iter()
                .map(|&bf| deepest_on(plate, bf))
                .fold(0.0f64, f64::max);
            let threshold = (100.0 * self.tolerance).max(1e-5) + own;
            let mut faces = 0usize;
            let mut worst = 0.0f64;
            for e in 0..mesh.n_elements() {
                for face in LocalFace::ALL {
                    let bf = BoundaryFace { element: e, face };
                    if interior.contains(&bf) || contact.contains(&bf) || skip.contains(&bf) {
                        continue;
                    }
                    let deepest = deepest_on(plate, bf);
                    if deepest > threshold {
                        faces += 1;
                        worst = worst.max(deepest);
                    }
                }
            }
            if faces > 0 {
                out.push((plate.name.clone(), faces, worst));
            }
        }
        out
    }

    /// Normal penalty \[Pa/m\].
    pub fn normal_penalty(&self) -> f64 {
        self.eps_n
    }

    /// Candidate faces of plate `pi` in the geometry `x` (broad phase with a parry3d BVH of the
    /// exact element boxes against the plate's region box).
    fn candidates(
        &self,
        problem: &Problem,
        x: &[Vector3<f64>],
        pi: usize,
        lambda: f64,
    ) -> Vec<usize> {
        let mesh = &problem.mesh;
        let margin = 1e-3 * self.depth;
        let region = self.plates[pi].region_aabb(lambda, margin, self.depth);
        let boxes: Vec<Aabb> = self
            .faces
            .iter()
            .map(|bf| {
                let (lo, hi) = mesh.element_aabb(x, bf.element);
                Aabb::new(Vector::new(lo.x, lo.y, lo.z), Vector::new(hi.x, hi.y, hi.z))
            })
            .collect();
        if boxes.len() < 32 {
            return (0..boxes.len())
                .filter(|&i| boxes[i].intersects(&region))
                .collect();
        }
        let bvh = Bvh::from_leaves(BvhBuildStrategy::Binned, &boxes);
        let mut c: Vec<usize> = bvh.intersect_aabb(&region).map(|i| i as usize).collect();
        c.sort_unstable();
        c
    }

    /// Evaluate contact at the state in `ctx`: sink contributions (if given), energy, reports
    /// and points.
    fn evaluate(
        &self,
        ctx: &ContributionContext<'_>,
        mut sink: Option<&mut ElementSink>,
        mut points: Option<&mut Vec<ContactPoint>>,
    ) -> (f64, Vec<PlateReport>) {
        let problem = ctx.problem;
        let mesh = &problem.mesh;
        let nf = mesh.n_element_functions();
        let lambda = ctx.load_factor;
        let mut energy = 0.0;
        let mut reports = Vec::new();
        let mut coef = [Vector3::zeros(); MAX_FUNCTIONS];
        for (pi, plate) in self.plates.iter().enumerate() {
            let st = &self.state[pi];
            let mut force = Vector3::zeros();
            let mut area = 0.0;
            let mut pen = 0.0f64;
            let mut active = 0usize;
            let frictional = plate.friction > 0.0;
            for fi in self.candidates(problem, ctx.geometry, pi, lambda) {
                let bf = self.faces[fi];
                let q = &self.quad[bf.face.index()];
                let basis = &self.basis[bf.face.index()];
                mesh.gather_into(bf.element, ctx.geometry, &mut coef[..nf]);
                let mut r = vec![0.0; 3 * nf];
                let mut k = if ctx.tangent && sink.is_some() {
                    Some(DMatrix::zeros(3 * nf, 3 * nf))
                } else {
                    None
                };
                let mut touched = false;
                for g in 0..q.points.len() {
                    let nv = &basis[g * nf..(g + 1) * nf];
                    let x: Vector3<f64> = (0..nf).map(|f| coef[f] * nv[f]).sum();
                    if !plate.covers(&x, lambda) {
                        continue;
                    }
                    let gap = plate.gap(&x, lambda);
                    let idx = fi * self.npts + g;
                    let lam_n = st.multipliers[idx];
                    let tn_trial = lam_n - self.eps_n * gap;
                    if tn_trial < 0.0 {
                        continue;
                    }
                    touched = true;
                    let da = self.da0[fi][g];
                    let tn = tn_trial;
                    energy += (tn * tn - lam_n * lam_n) / (2.0 * self.eps_n) * da;
                    let mut traction = plate.n * tn;
                    // friction
                    let mut stick = true;
                    let mut slip_coef = 0.0;
                    let mut tau = Vector3::zeros();
                    if frictional {
                        let h = st.history[idx];
                        let (x_old, t_old) = if h.initialised {
                            (h.x_old, h.t_old)
                        } else {
                            (x, Vector3::zeros())
                        };
                        let trial =
                            plate.tangential(&t_old) - plate.tangential(&(x - x_old)) * self.eps_t;
                        let limit = plate.friction * tn;
                        let norm = trial.norm();
                        if norm <= limit || norm == 0.0 {
                            traction += trial;
                        } else {
                            stick = false;
                            tau = trial / norm;
                            traction += tau * limit;
                            slip_coef = limit * self.eps_t / norm;
                        }
                    }
                    if gap < 0.0 {
                        pen = pen.max(-gap);
                    }
                    if tn > 0.0 {
                        active += 1;
                        let (_, dacur) =
                            mesh.face_normal(ctx.geometry, bf.element, bf.face, q.face_points[g]);
                        area += dacur * q.weights[g];
                    }
                    force -= traction * da;
                    if let Some(points) = points.as_deref_mut() {
                        let (_, dacur) =
                            mesh.face_normal(ctx.geometry, bf.element, bf.face, q.face_points[g]);
                        points.push(ContactPoint {
                            element: bf.element,
                            xi: q.points[g],
                            x: [x.x, x.y, x.z],
                            pressure: tn * da / (dacur * q.weights[g]),
                            plate: pi,
                        });
                    }
                    for f in 0..nf {
                        for i in 0..3 {
                            r[3 * f + i] -= traction[i] * nv[f] * da;
                        }
                    }
                    if let Some(k) = k.as_mut() {
                        // 3x3 point stiffness
                        let mut kp = plate.n * plate.n.transpose() * self.eps_n;
                        if frictional {
                            let pt = nalgebra::Matrix3::identity() - plate.n * plate.n.transpose();
                            if stick {
                                kp += pt * self.eps_t;
                            } else {
                                kp += (pt - tau * tau.transpose()) * slip_coef;
                                if self.consistent_slip {
                                    // the slip traction mu t_N tau depends on the gap through
                                    // t_N = lambda - eps_N g: -d(mu t_N tau)/dx = mu eps_N tau n^T
                                    kp += tau * plate.n.transpose() * (plate.friction * self.eps_n);
                                }
                            }
                        }
                        for b in 0..nf {
                            let wb = nv[b] * da;
                            if wb == 0.0 {
                                continue;
                            }
                            for a in 0..nf {
                                let w = nv[a] * wb;
                                for j in 0..3 {
                                    for i in 0..3 {
                                        k[(3 * a + i, 3 * b + j)] += kp[(i, j)] * w;
                                    }
                                }
                            }
                        }
                    }
                }
                if touched && let Some(s) = sink.as_deref_mut() {
                    s.add(bf.element, r, k);
                }
            }
            let n_force = -plate.n.dot(&force);
            let t_force = plate.tangential(&force).norm();
            let pos = plate.position(lambda);
            reports.push(PlateReport {
                name: plate.name.clone(),
                force: [force.x, force.y, force.z],
                normal_force: n_force,
                tangential_force: t_force,
                contact_area: area,
                max_penetration: pen,
                tolerance_met: self.met,
                active_points: active,
                position: [pos.x, pos.y, pos.z],
            });
        }
        (energy, reports)
    }

    /// Reports of every plate at the state in `ctx` (with the current multipliers).
    pub fn plate_reports(&self, ctx: &ContributionContext<'_>) -> Vec<PlateReport> {
        self.evaluate(ctx, None, None).1
    }

    /// Normal contact pressure \[Pa\] on the deformed surface at face coordinates `st` of the
    /// contact face `(element, face)`, summed over plates: the Gauss-point values interpolated by
    /// the tensor Lagrange polynomial through the Gauss points, clipped at 0. `None` when the face
    /// is not a contact surface.
    pub fn pressure_at(
        &self,
        ctx: &ContributionContext<'_>,
        element: usize,
        face: LocalFace,
        st: [f64; 2],
    ) -> Option<f64> {
        let fi = self
            .faces
            .binary_search(&BoundaryFace { element, face })
            .ok()?;
        let mesh = &ctx.problem.mesh;
        let nf = mesh.n_element_functions();
        let q = &self.quad[face.index()];
        let basis = &self.basis[face.index()];
        let mut coef = [Vector3::zeros(); MAX_FUNCTIONS];
        mesh.gather_into(element, ctx.geometry, &mut coef[..nf]);
        let n = (q.points.len() as f64).sqrt().round() as usize;
        let abscissae: Vec<f64> = (0..n).map(|i| q.face_points[i][0]).collect();
        let lag = |x: f64| -> Vec<f64> {
            (0..n)
                .map(|i| {
                    (0..n)
                        .filter(|&j| j != i)
                        .map(|j| (x - abscissae[j]) / (abscissae[i] - abscissae[j]))
                        .product()
                })
                .collect()
        };
        let (ls, lt) = (lag(st[0]), lag(st[1]));
        let mut total = 0.0;
        for (pi, plate) in self.plates.iter().enumerate() {
            let mut value = 0.0;
            for g in 0..q.points.len() {
                let nv = &basis[g * nf..(g + 1) * nf];
                let x: Vector3<f64> = (0..nf).map(|f| coef[f] * nv[f]).sum();
                if !plate.covers(&x, ctx.load_factor) {
                    continue;
                }
                let tn = (self.state[pi].multipliers[fi * self.npts + g]
                    - self.eps_n * plate.gap(&x, ctx.load_factor))
                .max(0.0);
                if tn == 0.0 {
                    continue;
                }
                let (_, da) = mesh.face_normal(ctx.geometry, element, face, q.face_points[g]);
                let (_, da0) = mesh.face_normal(mesh.geometry(), element, face, q.face_points[g]);
                value += ls[g % n] * lt[g / n] * tn * da0 / da;
            }
            total += value.max(0.0);
        }
        Some(total)
    }

    /// Contact pressure at every skin Gauss point in contact.
    pub fn contact_points(&self, ctx: &ContributionContext<'_>) -> Vec<ContactPoint> {
        let mut pts = Vec::new();
        self.evaluate(ctx, None, Some(&mut pts));
        pts
    }
}

impl Contribution for ContactSet {
    fn name(&self) -> String {
        format!(
            "contact ({})",
            self.plates
                .iter()
                .map(|p| p.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )
    }

    fn assemble(
        &self,
        ctx: &ContributionContext<'_>,
        sink: &mut ElementSink,
    ) -> Result<f64, MechanicsError> {
        Ok(self.evaluate(ctx, Some(sink), None).0)
    }

    fn begin_step(&mut self, ctx: &ContributionContext<'_>) -> Result<(), MechanicsError> {
        self.saved = self.state.clone();
        self.passes.clear();
        self.eps_n = self.eps_n0;
        self.eps_t = self.eps_t0;
        // friction history starts at the first converged state
        if self.plates.iter().any(|p| p.friction > 0.0) {
            let mesh = &ctx.problem.mesh;
            let nf = mesh.n_element_functions();
            let mut coef = [Vector3::zeros(); MAX_FUNCTIONS];
            for fi in 0..self.faces.len() {
                let bf = self.faces[fi];
                let q = &self.quad[bf.face.index()];
                let basis = &self.basis[bf.face.index()];
                mesh.gather_into(bf.element, ctx.geometry, &mut coef[..nf]);
                for g in 0..q.points.len() {
                    let nv = &basis[g * nf..(g + 1) * nf];
                    let x: Vector3<f64> = (0..nf).map(|f| coef[f] * nv[f]).sum();
                    for st in self.state.iter_mut() {
                        let h = &mut st.history[fi * self.npts + g];
                        if !h.initialised {
                            *h = History {
                                x_old: x,
                                t_old: Vector3::zeros(),
                                initialised: true,
                            };
                        }
                    }
                }
            }
        }
        Ok(())
    }

    fn augment(&mut self, ctx: &ContributionContext<'_>) -> Result<bool, MechanicsError> {
        let problem = ctx.problem;
        let mesh = &problem.mesh;
        let nf = mesh.n_element_functions();
        let lambda = ctx.load_factor;
        let frictional = self.plates.iter().any(|p| p.friction > 0.0);
        if !(self.every_step || frictional || lambda >= 1.0 - 1e-12) {
            return Ok(false);
        }
        let mut worst = 0.0f64;
        let mut coef = [Vector3::zeros(); MAX_FUNCTIONS];
        let mut updated = Vec::with_capacity(self.plates.len());
        for pi in 0..self.plates.len() {
            let cands = self.candidates(problem, ctx.geometry, pi, lambda);
            let plate = self.plates[pi].clone();
            let mut new = vec![0.0; self.state[pi].multipliers.len()];
            for fi in cands {
                let bf = self.faces[fi];
                let q = &self.quad[bf.face.index()];
                let basis = &self.basis[bf.face.index()];
                mesh.gather_into(bf.element, ctx.geometry, &mut coef[..nf]);
                for g in 0..q.points.len() {
                    let nv = &basis[g * nf..(g + 1) * nf];
                    let x: Vector3<f64> = (0..nf).map(|f| coef[f] * nv[f]).sum();
                    if !plate.covers(&x, lambda) {
                        continue;
                    }
                    let gap = plate.gap(&x, lambda);
                    let idx = fi * self.npts + g;
                    let tn = (self.state[pi].multipliers[idx] - self.eps_n * gap).max(0.0);
                    new[idx] = tn;
                    if tn > 0.0 {
                        worst = worst.max(-gap);
                    }
                }
            }
            updated.push(new);
        }
        if std::env::var("MAMMA_DEBUG_UZAWA").is_ok() {
            eprintln!("uzawa: lambda {lambda:.4} worst penetration {worst:.3e}");
        }
        // Stop when the penetration is within the tolerance; also when augmentation has stalled
        // (less than 30 % reduction per pass: what is left is the part of the point-wise
        // penetration no displacement of the discrete surface can remove, e.g. on a face only
        // partly in contact) or after the pass limit; the report then says the tolerance was not
        // met. The multipliers the equilibrium was computed with are kept, so that reported forces
        // equal the equilibrium tractions.
        let stalled = self.passes.last().is_some_and(|&prev| worst > 0.7 * prev);
        self.passes.push(worst);
        // a stall at the last load step: raise the penalty (up to `penalty_growth`) and go on
        let room = self.eps_n * 10.0 <= self.eps_n0 * self.penalty_growth * (1.0 + 1e-12);
        let raise = stalled
            && worst > self.tolerance
            && room
            && lambda >= 1.0 - 1e-12
            && self.passes.len() <= self.max_augmentations;
        if raise {
            self.eps_n *= 10.0;
            self.eps_t *= 10.0;
            if std::env::var("MAMMA_DEBUG_UZAWA").is_ok() {
                eprintln!("uzawa: stalled, penalty raised to {:.3e} Pa/m", self.eps_n);
            }
        } else if worst <= self.tolerance || stalled || self.passes.len() > self.max_augmentations {
            self.met = worst <= self.tolerance;
            return Ok(false);
        }
        for (st, new) in self.state.iter_mut().zip(updated) {
            st.multipliers = new;
        }
        Ok(true)
    }

    fn end_step(&mut self, ctx: &ContributionContext<'_>) -> Result<(), MechanicsError> {
        // friction history: positions and tangential tractions of the accepted state
        let problem = ctx.problem;
        let mesh = &problem.mesh;
        let nf = mesh.n_element_functions();
        let lambda = ctx.load_factor;
        let mut coef = [Vector3::zeros(); MAX_FUNCTIONS];
        for pi in 0..self.plates.len() {
            let plate = self.plates[pi].clone();
            if plate.friction == 0.0 {
                continue;
            }
            for fi in 0..self.faces.len() {
                let bf = self.faces[fi];
                let q = &self.quad[bf.face.index()];
                let basis = &self.basis[bf.face.index()];
                mesh.gather_into(bf.element, ctx.geometry, &mut coef[..nf]);
                for g in 0..q.points.len() {
                    let nv = &basis[g * nf..(g + 1) * nf];
                    let x: Vector3<f64> = (0..nf).map(|f| coef[f] * nv[f]).sum();
                    let idx = fi * self.npts + g;
                    let h = self.state[pi].history[idx];
                    let tn = (self.state[pi].multipliers[idx] - self.eps_n * plate.gap(&x, lambda))
                        .max(0.0);
                    let t_new = if tn > 0.0 && plate.covers(&x, lambda) {
                        let (x_old, t_old) = if h.initialised {
                            (h.x_old, h.t_old)
                        } else {
                            (x, Vector3::zeros())
                        };
                        let trial =
                            plate.tangential(&t_old) - plate.tangential(&(x - x_old)) * self.eps_t;
                        let limit = plate.friction * tn;
                        if trial.norm() <= limit {
                            trial
                        } else {
                            trial * (limit / trial.norm())
                        }
                    } else {
                        Vector3::zeros()
                    };
                    self.state[pi].history[idx] = History {
                        x_old: x,
                        t_old: t_new,
                        initialised: true,
                    };
                }
            }
        }
        self.saved = self.state.clone();
        Ok(())
    }

    fn reject_step(&mut self) {
        self.state = self.saved.clone();
        self.passes.clear();
        self.eps_n = self.eps_n0;
        self.eps_t = self.eps_t0;
    }

    fn as_any(&self) -> Option<&dyn std::any::Any> {
        Some(self)
    }

    fn symmetric(&self) -> bool {
        !(self.consistent_slip && self.plates.iter().any(|p| p.friction > 0.0))
    }

    fn resisted_translations(&self) -> Vec<Vector3<f64>> {
        self.plates.iter().map(|p| p.n).collect()
    }

    fn report(&self, ctx: &ContributionContext<'_>) -> serde_json::Value {
        serde_json::to_value(self.plate_reports(ctx)).unwrap_or(serde_json::Value::Null)
    }
}
