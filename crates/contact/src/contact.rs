//! Frictional contact of rigid plates with the skin, as a [`Contribution`] to the virtual work.
//!
//! # Formulation
//!
//! Contact is enforced at the points of a [`ContactRule`] on each contact face: by default the
//! Bernstein control net of the face's trace (the surface lies in its convex hull, so a net that
//! does not penetrate a plate means a surface that does not; [`crate::points`]), optionally at
//! Gauss points. Each point carries a reference-area weight `w` and obeys the augmented-
//! Lagrangian Coulomb law of [`crate::law`]: normal traction `t_N = <lambda_N - eps_N g>`,
//! trial tangential traction `t_T* = lambda_T - eps_T P_T (x - x_old)` with its return map onto
//! `|t_T| <= mu t_N`. The force on the body is `sum w (t_N n + t_T)` and the residual gets
//! `-w (t_N n + t_T) R_f` (`R_f` the point's row of the element functions).
//!
//! After Newton converges the multipliers are augmented, `lambda_N <- t_N`, `lambda_T <- t_T`
//! (Uzawa on the Alart-Curnier fixed point), until both the penetration and the residual stick
//! slip `|Delta lambda_T| / eps_T` are below `tolerance`: stick is then exact to the tolerance
//! and the result does not depend on the penalties. Frictionless scenes augment only at the last
//! load step (their end state does not depend on the path), frictional ones at every step. A
//! step whose points keep switching between stick and slip without settling (chattering) is
//! rejected, so the solver cuts it back; [`ContactSet::stats`] counts them.
//!
//! Linearisation (per point, `K = -d traction/dx`, [`crate::law`]): normal `eps_N n n^T`, stick
//! `eps_T P_T`, slip `mu t_N eps_T / |t_T*| (P_T - tau tau^T) + mu eps_N tau n^T`; the last term is
//! not symmetric, so a frictional scene declares itself non-symmetric and the solver factorises
//! with sparse LU (quadratic convergence). `symmetric_friction = true` drops it.
//!
//! Penalty: `eps_N = factor * mu0 / h` with `h` the mean contact-face diameter and `factor` 1000
//! by default (a traction of `mu0` penetrates `h / 1000` before augmentation).

use crate::ContactError;
use crate::law::{Penalties, PointInput, PointResponse, respond};
use crate::plate::{Plate, PlateSpec};
use crate::points::{
    ContactRule, FaceRule, PointStatus, apply, control_net_rule, gauss_rule, mortar_constant_rule,
    mortar_rule, trace_degree,
};
use mamma_hermite::{BoundaryFace, LocalFace, MAX_FUNCTIONS};
use mamma_mechanics::fixed_point::{Acceleration, INVALID_ANDERSON_DEPTH, Mixer};
use mamma_mechanics::{
    AugmentationPass, Contribution, ContributionContext, ContributionReport, ElementSink,
    MechanicsError, ObstacleReport, Problem, UncoveredPenetration,
};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::math::Vector;
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy};
use serde::{Deserialize, Serialize};

/// Default normal penalty factor: `eps_N = 1000 mu0 / h`, a traction of `mu0` penetrates
/// `h / 1000` before augmentation.
const DEFAULT_PENALTY_FACTOR: f64 = 1000.0;
/// Default penetration (and residual stick slip) tolerance \[m\]: 1 um.
const DEFAULT_TOLERANCE: f64 = 1e-6;
/// An augmentation pass that reduces the constraint error by less than this factor has stalled.
const STALL_RATIO: f64 = 0.7;
/// Default largest penalty raise after stalls (`ContactSettings::penalty_growth`): at 90 % the
/// block meets 1e-8 m with it and stalls at 5e-7 m without (`tests/block_plate.rs`).
const DEFAULT_PENALTY_GROWTH: f64 = 100.0;
/// Factor by which `penalty_growth` raises the penalties per stall.
const GROWTH_PER_STALL: f64 = 10.0;
/// Default stick penalty over the normal one (`ContactSettings::tangential_ratio`).
const DEFAULT_TANGENTIAL_RATIO: f64 = 0.1;
/// Default smallest stick penalty over the normal one that stalls and rejected steps soften it
/// to (`ContactSettings::tangential_min`; measured in docs/contact.md, "Softening the stick
/// penalty on a stall").
const DEFAULT_TANGENTIAL_MIN: f64 = 1e-3;
/// Factor by which a rejected load step, or a stalled Newton solve, of a frictional scene
/// softens the stick penalty.
const STICK_SOFTENING: f64 = 10.0;
/// A frictional Newton solve has stalled when its relative residual has not halved over this
/// many iterations.
const STALL_ITERATIONS: usize = 4;
/// Default relative Newton residual below which the multipliers are updated between Newton
/// iterations (`ContactSettings::interleave_below`; measured in docs/contact.md).
const DEFAULT_INTERLEAVE_BELOW: f64 = 1e-4;
/// Newton must reduce its residual this many times between two interleaved updates.
const INTERLEAVE_PROGRESS: f64 = 100.0;
/// Points that switched between stick and slip at least this many times in one step chatter.
const CHATTER_SWITCHES: u32 = 4;

fn default_factor() -> f64 {
    DEFAULT_PENALTY_FACTOR
}
fn default_tolerance() -> f64 {
    DEFAULT_TOLERANCE
}
fn default_surfaces() -> Vec<String> {
    vec!["skin".into()]
}
fn default_points() -> usize {
    4
}
fn default_subdivisions() -> usize {
    1
}
fn default_tangential_ratio() -> f64 {
    DEFAULT_TANGENTIAL_RATIO
}
fn default_tangential_min() -> f64 {
    DEFAULT_TANGENTIAL_MIN
}
fn default_interleave() -> f64 {
    DEFAULT_INTERLEAVE_BELOW
}
fn default_max_aug() -> usize {
    30
}
fn default_growth() -> f64 {
    DEFAULT_PENALTY_GROWTH
}
fn is_default_growth(v: &f64) -> bool {
    *v == DEFAULT_PENALTY_GROWTH
}

/// Contact settings of a scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSettings {
    /// Face sets that can touch the plates. Default `["skin"]`.
    #[serde(default = "default_surfaces")]
    pub surfaces: Vec<String>,
    /// Where contact is enforced on a face. Default [`ContactRule::ControlNet`].
    #[serde(default)]
    pub rule: ContactRule,
    /// Control net and mortar: sub-squares per direction of each face (1 = the face's own net: 4 x 4
    /// control points on a Hermite face, the 4 nodes on a trilinear one; `m`: `(3m+1)^2`
    /// distinct points, the net's distance from the surface falls as `m^-2`). Default 1.
    #[serde(default = "default_subdivisions")]
    pub subdivisions: usize,
    /// Gauss rule: points per direction on each face. Default 4.
    #[serde(default = "default_points")]
    pub points: usize,
    /// Penalty factor: `eps_N = factor * mu0 / h`. Default 1000.
    #[serde(default = "default_factor")]
    pub penalty_factor: f64,
    /// Explicit normal penalty \[Pa/m\], overriding the factor.
    #[serde(default)]
    pub penalty: Option<f64>,
    /// Tangential penalty over the normal one. Default 0.1: with the tangential multipliers
    /// augmented, the result does not depend on it; a softer stick penalty keeps Newton from
    /// cutting back when points switch between stick and slip (docs/contact.md).
    #[serde(default = "default_tangential_ratio")]
    pub tangential_ratio: f64,
    /// Smallest stick over normal penalty: a frictional Newton solve whose relative residual has
    /// not halved over `STALL_ITERATIONS` iterations, and a rejected frictional load step,
    /// soften the stick penalty x10, down to this ratio; each accepted step recovers one x10,
    /// up to `tangential_ratio`. Where `mu t_N` is small the slip direction turns within `mu t_N
    /// / eps_T` of tangential motion, and Newton with a stiff stick then stalls at line-search
    /// fractions of 1/32 without any point changing status; the softer stick widens that basin,
    /// the augmentation still makes stick exact, and the converged result does not depend on it.
    /// Values at or above `tangential_ratio` turn the softening off. Default 1e-3.
    #[serde(default = "default_tangential_min")]
    pub tangential_min: f64,
    /// Largest penetration, and largest residual stick slip of a load step, accepted after
    /// augmentation \[m\]. Default 1e-6 (0.001 mm).
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
    /// Augment at every load step (frictional plates always do, their history depends on the
    /// path); otherwise only the last step is augmented. Default false.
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
    /// Largest factor by which the penalties may be raised when the augmentation stalls above
    /// `tolerance` (a pass reduces the constraint error by less than 30 %): x10 per stall until
    /// this factor is reached. The Uzawa contraction per pass is about `k / (k + eps_N)`, `k` the
    /// body's normal stiffness, which grows with the compression. A retried step starts again
    /// from the initial penalty. Default 100 (it acts only after a stall; 1: never raise).
    #[serde(default = "default_growth", skip_serializing_if = "is_default_growth")]
    pub penalty_growth: f64,
    /// Interleave the augmentation with Newton: update the multipliers between Newton
    /// iterations once the relative displacement residual (over `mu0 V0^(2/3)`) is below this,
    /// instead of only after Newton has converged (then each update restarts Newton). 0: never.
    /// Default `DEFAULT_INTERLEAVE_BELOW`.
    #[serde(default = "default_interleave")]
    pub interleave_below: f64,
    /// How the multiplier update of a pass after a converged Newton solve is accelerated: a
    /// fixed point `lambda <- t(lambda)` whose slow modes (a soft stick contracts by about
    /// `k / (k + eps_T)` per pass) Anderson mixing over the last passes of the step removes.
    /// The updates interleaved with Newton stay plain (their Newton state is not converged, and
    /// mixing them cost iterations, measured). The fixed point, so the converged result, is the
    /// same. Default `{ kind = "anderson", depth = 5 }`; `{ kind = "none" }` is the plain Uzawa
    /// update, `{ kind = "aitken" }` a scalar relaxation (docs/contact.md).
    #[serde(default, skip_serializing_if = "is_default_acceleration")]
    pub acceleration: Acceleration,
}

fn is_default_acceleration(a: &Acceleration) -> bool {
    *a == Acceleration::default()
}

impl Default for ContactSettings {
    fn default() -> Self {
        Self {
            surfaces: default_surfaces(),
            rule: ContactRule::default(),
            subdivisions: default_subdivisions(),
            points: default_points(),
            penalty_factor: default_factor(),
            penalty: None,
            tangential_ratio: default_tangential_ratio(),
            tangential_min: default_tangential_min(),
            tolerance: default_tolerance(),
            augment_every_step: false,
            max_augmentations: default_max_aug(),
            symmetric_friction: false,
            penalty_growth: default_growth(),
            interleave_below: default_interleave(),
            acceleration: Acceleration::default(),
        }
    }
}

impl ContactSettings {
    /// Check every field; the first invalid one is named.
    fn validate(&self) -> Result<(), ContactError> {
        let bad = |field: &'static str, reason: &'static str| {
            Err(ContactError::InvalidSetting { field, reason })
        };
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !positive(self.penalty_factor) {
            return bad("penalty_factor", "must be finite and > 0");
        }
        if self.penalty.is_some_and(|p| !positive(p)) {
            return bad("penalty", "must be finite and > 0");
        }
        if !positive(self.tolerance) {
            return bad("tolerance", "must be finite and > 0");
        }
        if !positive(self.tangential_ratio) {
            return bad("tangential_ratio", "must be finite and > 0");
        }
        if !positive(self.tangential_min) {
            return bad("tangential_min", "must be finite and > 0");
        }
        if !(self.penalty_growth.is_finite() && self.penalty_growth >= 1.0) {
            return bad("penalty_growth", "must be finite and >= 1");
        }
        if self.points == 0 || self.points > 16 {
            return bad("points", "must be between 1 and 16");
        }
        if !(self.interleave_below.is_finite() && self.interleave_below >= 0.0) {
            return bad("interleave_below", "must be finite and >= 0");
        }
        if self.subdivisions == 0 || self.subdivisions > 8 {
            return bad("subdivisions", "must be between 1 and 8");
        }
        if !self.acceleration.is_valid() {
            return bad("acceleration", INVALID_ANDERSON_DEPTH);
        }
        Ok(())
    }
}

/// Per enforcement point and plate: multipliers and the friction history.
#[derive(Clone, Copy, Debug, PartialEq)]
struct PointState {
    /// Normal multiplier \[Pa\].
    lambda_n: f64,
    /// Tangential multiplier (the converged tangential traction at the start of the step,
    /// then augmented) \[Pa\].
    lambda_t: Vector3<f64>,
    /// Position at the start of the step \[m\].
    x_old: Vector3<f64>,
    /// Whether `x_old` has been set.
    initialised: bool,
    /// Accumulated tangential slip over the accepted steps \[m\].
    slip: f64,
    /// Status at the last evaluation of an augmentation pass, and how often it switched
    /// between stick and slip in the current step.
    status: PointStatus,
    switches: u32,
}

impl Default for PointState {
    fn default() -> Self {
        Self {
            lambda_n: 0.0,
            lambda_t: Vector3::zeros(),
            x_old: Vector3::zeros(),
            initialised: false,
            slip: 0.0,
            status: PointStatus::Open,
            switches: 0,
        }
    }
}

/// Counters of the augmentation, over the whole solve.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct AugmentationStats {
    /// Augmentation passes that updated the multipliers after Newton converged.
    pub passes: usize,
    /// Multiplier updates between Newton iterations (interleaved).
    pub interleaved: usize,
    /// Load steps rejected because points chattered between stick and slip.
    pub chattering_steps: usize,
    /// Times the penalty was raised after a stall.
    pub penalty_raises: usize,
    /// Times a stalled Newton solve or a rejected load step softened the stick penalty.
    #[serde(default)]
    pub stick_softenings: usize,
    /// Constraint error (largest of penetration and residual stick slip, m) after each pass of
    /// the last load step.
    pub last_step_errors: Vec<f64>,
}

/// Summary of one plate at a converged state (the mechanics layer's typed obstacle report).
pub type PlateReport = ObstacleReport;

/// Contact pressure at one enforcement point (for output).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactPoint {
    /// Element.
    pub element: usize,
    /// Element reference coordinates of the point's place on the face.
    pub xi: [f64; 3],
    /// Deformed position of the enforcement point \[m\] (a control point lies on or outside the
    /// surface).
    pub x: [f64; 3],
    /// Normal contact pressure on the deformed surface \[Pa\].
    pub pressure: f64,
    /// Plate index.
    pub plate: usize,
}

/// The contact state at one place of a contact face, for output (VTU): interpolated from the
/// enforcement points of the face.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SurfaceTraction {
    /// Status of the nearest enforcement point in contact with a plate (open if none).
    pub status: PointStatus,
    /// Normal traction on the deformed surface \[Pa\] (>= 0).
    pub normal: f64,
    /// Tangential traction on the deformed surface \[Pa\] (3-vector).
    pub tangential: [f64; 3],
    /// Accumulated tangential slip \[m\].
    pub slip: f64,
}

/// The contact state at one enforcement point, for output (VTU point data) and tests.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PointSample {
    /// Plate index.
    pub plate: usize,
    /// Element.
    pub element: usize,
    /// Local face of the element.
    pub face: LocalFace,
    /// Face coordinates of the point's place on the face (Greville abscissae of a control point).
    pub st: [f64; 2],
    /// Deformed position of the enforcement point \[m\].
    pub x: [f64; 3],
    /// Open, stick or slip.
    pub status: PointStatus,
    /// Normal traction on the deformed surface \[Pa\].
    pub normal: f64,
    /// Tangential traction on the deformed surface \[Pa\] (3-vector).
    pub tangential: [f64; 3],
    /// Accumulated tangential slip relative to the plate, up to this state \[m\].
    pub slip: f64,
    /// Gap \[m\] (negative: penetration).
    pub gap: f64,
}

/// What the plates' points add up to over one plate.
#[derive(Clone, Debug, Default)]
struct PlateTally {
    force: Vector3<f64>,
    area: f64,
    stick_area: f64,
    slip_area: f64,
    max_slip: f64,
    penetration: f64,
    active: usize,
}

/// Rigid plates against the skin.
pub struct ContactSet {
    plates: Vec<Plate>,
    faces: Vec<BoundaryFace>,
    /// Enforcement points per local face (`LocalFace::index`).
    rules: Vec<FaceRule>,
    /// Reference-area weight per contact face and point \[m^2\].
    weights: Vec<Vec<f64>>,
    /// Mortar rule: the weighted enforcement rows of each contact face
    /// ([`FaceRule::face_rows`]); `None`: every face uses its local face's rows.
    face_rows: Option<Vec<Vec<f64>>>,
    eps: Penalties,
    /// The initial penalties (`eps` is raised by `penalty_growth` at most).
    eps0: Penalties,
    /// Factor on `eps0.tangential` left by the softenings so far, less the recoveries of the
    /// accepted steps (1 down to `stick_floor`).
    stick_factor: f64,
    /// Smallest `stick_factor` (`tangential_min / tangential_ratio`, at most 1).
    stick_floor: f64,
    /// Relative Newton residuals since the last change of the frictional law (stall watch).
    newton_residuals: Vec<f64>,
    penalty_growth: f64,
    tolerance: f64,
    npts: usize,
    every_step: bool,
    max_augmentations: usize,
    /// Constraint error after each augmentation of the current step.
    passes: Vec<f64>,
    /// Relative Newton residual below which multipliers are updated between iterations.
    interleave_below: f64,
    /// Multiplier updates between Newton iterations in the current step.
    interleaved: usize,
    /// Relative Newton residual at the last update between iterations: the next one waits until
    /// Newton has reduced it `INTERLEAVE_PROGRESS` times (Newton must not chase multipliers that
    /// change every iteration).
    interleaved_at: f64,
    /// Whether the last accepted state met the constraint tolerance.
    met: bool,
    depth: f64,
    state: Vec<Vec<PointState>>,
    saved: Vec<Vec<PointState>>,
    stats: AugmentationStats,
    /// Accelerates the multiplier update of the passes after a converged Newton solve; reset
    /// when the law changes (a new or retried step, a softened or raised penalty).
    mixer: Mixer,
}

impl std::fmt::Debug for ContactSet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ContactSet")
            .field("plates", &self.plates)
            .field("faces", &self.faces.len())
            .field("points_per_face", &self.npts)
            .field("eps_n", &self.eps.normal)
            .finish()
    }
}

/// The enforcement points of every local face for `settings` on `mesh`.
fn face_rules(
    mesh: &mamma_hermite::Mesh,
    settings: &ContactSettings,
) -> Result<Vec<FaceRule>, ContactError> {
    let basis = mesh.basis();
    let nf = mesh.n_element_functions();
    let (p, m) = (trace_degree(mesh.kind()), settings.subdivisions);
    LocalFace::ALL
        .iter()
        .map(|&face| match settings.rule {
            ContactRule::ControlNet => control_net_rule(basis, nf, face, p, m),
            ContactRule::Gauss => gauss_rule(basis, nf, face, settings.points),
            ContactRule::Mortar => control_net_rule(basis, nf, face, p, m).and_then(mortar_rule),
            ContactRule::MortarConstant => {
                control_net_rule(basis, nf, face, p, m).and_then(mortar_constant_rule)
            }
        })
        .collect::<Result<_, _>>()
        .map_err(ContactError::Mesh)
}

impl ContactSet {
    /// Set up contact of `plates` with the problem's surfaces. Fails if a plate starts inside the
    /// body (a surface point under the rectangle with `g < -tolerance` at load factor 0) or if
    /// two facing plates would pass through each other.
    pub fn new(
        problem: &Problem,
        plates: &[PlateSpec],
        settings: &ContactSettings,
    ) -> Result<Self, ContactError> {
        if plates.is_empty() {
            return Err(ContactError::NoPlates);
        }
        settings.validate()?;
        let specs = plates;
        let mut plates: Vec<Plate> = specs.iter().map(Plate::new).collect::<Result<_, _>>()?;
        let mesh = &problem.mesh;
        let mut faces = Vec::new();
        for s in &settings.surfaces {
            faces.extend_from_slice(mesh.face_set(s).map_err(ContactError::Mesh)?);
        }
        faces.sort_unstable();
        faces.dedup();
        let rules = face_rules(mesh, settings)?;
        let weights: Vec<Vec<f64>> = faces
            .iter()
            .map(|bf| {
                rules[bf.face.index()]
                    .weights(|st| mesh.face_normal(mesh.geometry(), bf.element, bf.face, st).1)
            })
            .collect();
        let mortar = matches!(
            settings.rule,
            ContactRule::Mortar | ContactRule::MortarConstant
        );
        let face_rows = mortar.then(|| {
            let nf = mesh.n_element_functions();
            faces
                .iter()
                .map(|bf| {
                    rules[bf.face.index()].face_rows(nf, |st| {
                        mesh.face_normal(mesh.geometry(), bf.element, bf.face, st).1
                    })
                })
                .collect()
        });
        let h = weights
            .iter()
            .map(|w| w.iter().sum::<f64>().sqrt())
            .sum::<f64>()
            / faces.len().max(1) as f64;
        let mu = problem.shear_modulus();
        let normal = settings.penalty.unwrap_or(settings.penalty_factor * mu / h);
        let eps = Penalties {
            normal,
            tangential: settings.tangential_ratio * normal,
            consistent_slip: !settings.symmetric_friction,
        };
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
        let npts = rules[0].len();
        let state = vec![vec![PointState::default(); faces.len() * npts]; plates.len()];
        let mut set = Self {
            plates: Vec::new(),
            faces,
            rules,
            weights,
            face_rows,
            eps,
            eps0: eps,
            stick_factor: 1.0,
            stick_floor: (settings.tangential_min / settings.tangential_ratio).min(1.0),
            newton_residuals: Vec::new(),
            penalty_growth: settings.penalty_growth,
            tolerance: settings.tolerance,
            npts,
            every_step: settings.augment_every_step,
            max_augmentations: settings.max_augmentations,
            passes: Vec::new(),
            interleave_below: settings.interleave_below,
            interleaved: 0,
            interleaved_at: f64::INFINITY,
            met: true,
            depth: 2.0 * (hi - lo).norm(),
            saved: state.clone(),
            state,
            stats: AugmentationStats::default(),
            mixer: Mixer::new(settings.acceleration),
        };
        // plates that start touching: shift to the closest surface point of the check grid
        for (p, spec) in plates.iter_mut().zip(specs) {
            if spec.start_touching {
                let min_gap = set.closest_gap(problem, p);
                if min_gap.is_finite() {
                    p.shift_start(min_gap);
                }
            }
        }
        set.plates = plates;
        set.check_initial(problem)?;
        crate::supports::check_supports(problem, &set.faces, &set.plates, set.tolerance)?;
        Ok(set)
    }

    /// The reference surface points of the check grid on every contact face.
    fn reference_check_points(&self, problem: &Problem) -> Vec<Vector3<f64>> {
        let mesh = &problem.mesh;
        let nf = mesh.n_element_functions();
        let mut coef = [Vector3::zeros(); MAX_FUNCTIONS];
        let mut out = Vec::new();
        for bf in &self.faces {
            mesh.gather_into(bf.element, mesh.geometry(), &mut coef[..nf]);
            let check = &self.rules[bf.face.index()].check;
            out.extend(check.chunks(nf).map(|row| apply(row, &coef[..nf])));
        }
        out
    }

    /// Smallest gap at load factor 0 of a reference surface point under `plate` (infinite if
    /// none is under it).
    fn closest_gap(&self, problem: &Problem, plate: &Plate) -> f64 {
        self.reference_check_points(problem)
            .iter()
            .filter(|x| plate.covers(x, 0.0))
            .map(|x| plate.gap(x, 0.0))
            .fold(f64::INFINITY, f64::min)
    }

    fn check_initial(&self, problem: &Problem) -> Result<(), ContactError> {
        let size = self.depth / 2.0;
        for p in &self.plates {
            let worst = self.closest_gap(problem, p).min(0.0);
            if worst < -1e-9 * size.max(1e-3) - self.tolerance {
                return Err(ContactError::StartsInside {
                    plate: p.name.clone(),
                    penetration: -worst,
                });
            }
        }
        self.check_crossing()
    }

    /// Facing plates must not pass through each other.
    fn check_crossing(&self) -> Result<(), ContactError> {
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

    /// Counters of the augmentation so far.
    pub fn stats(&self) -> &AugmentationStats {
        &self.stats
    }

    /// Enforcement points per contact face.
    pub fn points_per_face(&self) -> usize {
        self.npts
    }

    /// Boundary faces that are **not** contact surfaces and pass through a plate in the geometry
    /// `x` at load factor `lambda`: the largest depth behind each plate (sampled on a 5 x 5 grid
    /// per face, points under the plate's rectangle only), reported when it exceeds
    /// `max(100 tolerance, 1e-5 m)` plus the contact surfaces' own largest penetration (which
    /// reaches the neighbouring faces through the shared edges). Such a face is not stopped by the plate (it is not a contact
    /// surface), so the state is unphysical there: add the face set to `surfaces`. Faces that
    /// carry a boundary condition (supports, symmetry planes) are not checked.
    ///
    /// Returns one [`UncoveredPenetration`] (plate name, face count, largest depth \[m\]) per
    /// offending plate.
    pub fn uncovered_penetrations(
        &self,
        problem: &Problem,
        x: &[Vector3<f64>],
        lambda: f64,
    ) -> Vec<UncoveredPenetration> {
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
                out.push(UncoveredPenetration {
                    obstacle: plate.name.clone(),
                    faces,
                    depth: worst,
                });
            }
        }
        out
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

    /// The enforcement row of point `k` of contact face `fi` (`nf` element functions).
    fn point_row(&self, fi: usize, k: usize, nf: usize) -> &[f64] {
        let rows = match &self.face_rows {
            Some(rows) => &rows[fi],
            None => &self.rules[self.faces[fi].face.index()].rows,
        };
        &rows[k * nf..(k + 1) * nf]
    }

    /// Normal penalty \[Pa/m\].
    pub fn normal_penalty(&self) -> f64 {
        self.eps.normal
    }

    /// The law's input at point `idx` of plate `pi` at position `x`.
    fn input_of(&self, pi: usize, idx: usize, x: &Vector3<f64>) -> PointInput {
        let s = &self.state[pi][idx];
        PointInput {
            lambda_n: s.lambda_n,
            lambda_t: s.lambda_t,
            x_old: if s.initialised { s.x_old } else { *x },
        }
    }

    /// Visit every enforcement point of plate `pi` on its candidate faces at the state in
    /// `ctx`: `f(face index, point index, position, response)`.
    fn visit_points(
        &self,
        ctx: &ContributionContext<'_>,
        pi: usize,
        mut f: impl FnMut(usize, usize, &Vector3<f64>, &PointResponse),
    ) {
        let mesh = &ctx.problem.mesh;
        let nf = mesh.n_element_functions();
        let plate = &self.plates[pi];
        let mut coef = [Vector3::zeros(); MAX_FUNCTIONS];
        for fi in self.candidates(ctx.problem, ctx.geometry, pi, ctx.load_factor) {
            let bf = self.faces[fi];
            let rule = &self.rules[bf.face.index()];
            mesh.gather_into(bf.element, ctx.geometry, &mut coef[..nf]);
            for k in 0..rule.len() {
                let x = apply(self.point_row(fi, k, nf), &coef[..nf]);
                let idx = fi * self.npts + k;
                let input = self.input_of(pi, idx, &x);
                let r = respond(plate, ctx.load_factor, &x, &input, &self.eps, None);
                f(fi, k, &x, &r);
            }
        }
    }

    /// Deformed over reference area density at face coordinates `st` of contact face `fi`.
    fn area_ratio(&self, ctx: &ContributionContext<'_>, fi: usize, st: [f64; 2]) -> f64 {
        let mesh = &ctx.problem.mesh;
        let bf = self.faces[fi];
        let (_, da) = mesh.face_normal(ctx.geometry, bf.element, bf.face, st);
        let (_, da0) = mesh.face_normal(mesh.geometry(), bf.element, bf.face, st);
        da / da0
    }

    /// Add the point terms `-w t R_f` (residual) and `w K R_a R_b` (tangent) of one point.
    fn add_point_terms(
        row: &[f64],
        w: f64,
        traction: &Vector3<f64>,
        kp: Option<&Matrix3<f64>>,
        r: &mut [f64],
        k: Option<&mut DMatrix<f64>>,
    ) {
        for (f, &nv) in row.iter().enumerate() {
            if nv != 0.0 {
                for i in 0..3 {
                    r[3 * f + i] -= traction[i] * nv * w;
                }
            }
        }
        let (Some(kp), Some(k)) = (kp, k) else {
            return;
        };
        for (b, &nb) in row.iter().enumerate() {
            if nb == 0.0 {
                continue;
            }
            for (a, &na) in row.iter().enumerate() {
                let wab = na * nb * w;
                if wab == 0.0 {
                    continue;
                }
                for j in 0..3 {
                    for i in 0..3 {
                        k[(3 * a + i, 3 * b + j)] += kp[(i, j)] * wab;
                    }
                }
            }
        }
    }

    /// Residual and tangent of plate `pi` on contact face `fi` (`None` when no point of the face
    /// is in contact); adds to `energy` and, when given, to the plate's `tally`.
    fn face_terms(
        &self,
        ctx: &ContributionContext<'_>,
        pi: usize,
        fi: usize,
        want_tangent: bool,
        energy: &mut f64,
        tally: Option<&mut PlateTally>,
    ) -> Option<(Vec<f64>, Option<DMatrix<f64>>)> {
        self.face_terms_with(ctx, pi, fi, want_tangent, &self.eps, energy, tally)
    }

    /// [`Self::face_terms`] with the penalties `eps` (the symmetric correction evaluates the
    /// tangent without the consistent slip term).
    #[allow(clippy::too_many_arguments)]
    fn face_terms_with(
        &self,
        ctx: &ContributionContext<'_>,
        pi: usize,
        fi: usize,
        want_tangent: bool,
        eps: &Penalties,
        energy: &mut f64,
        mut tally: Option<&mut PlateTally>,
    ) -> Option<(Vec<f64>, Option<DMatrix<f64>>)> {
        let mesh = &ctx.problem.mesh;
        let nf = mesh.n_element_functions();
        let plate = &self.plates[pi];
        let bf = self.faces[fi];
        let rule = &self.rules[bf.face.index()];
        let mut coef = [Vector3::zeros(); MAX_FUNCTIONS];
        mesh.gather_into(bf.element, ctx.geometry, &mut coef[..nf]);
        let mut r = vec![0.0; 3 * nf];
        let mut k = want_tangent.then(|| DMatrix::zeros(3 * nf, 3 * nf));
        let mut touched = false;
        for p in 0..rule.len() {
            let row = self.point_row(fi, p, nf);
            let x = apply(row, &coef[..nf]);
            let idx = fi * self.npts + p;
            let input = self.input_of(pi, idx, &x);
            let mut kp = Matrix3::zeros();
            let resp = respond(plate, ctx.load_factor, &x, &input, eps, Some(&mut kp));
            if resp.status == PointStatus::Open {
                continue;
            }
            touched = true;
            let w = self.weights[fi][p];
            *energy += resp.energy * w;
            let traction = resp.traction(plate);
            Self::add_point_terms(row, w, &traction, Some(&kp), &mut r, k.as_mut());
            if let Some(t) = tally.as_deref_mut() {
                let area = w * self.area_ratio(ctx, fi, rule.st[p]);
                t.force -= traction * w;
                t.area += area;
                match resp.status {
                    PointStatus::Slip => t.slip_area += area,
                    _ => t.stick_area += area,
                }
                t.max_slip = t.max_slip.max(self.state[pi][idx].slip + resp.slip);
                t.penetration = t.penetration.max(-resp.gap);
                t.active += 1;
            }
        }
        touched.then_some((r, k))
    }

    /// Largest penetration of the surface behind plate `pi`, on the check grid of its candidate
    /// faces \[m\].
    fn surface_penetration(&self, ctx: &ContributionContext<'_>, pi: usize) -> f64 {
        let mesh = &ctx.problem.mesh;
        let nf = mesh.n_element_functions();
        let plate = &self.plates[pi];
        let lambda = ctx.load_factor;
        let mut coef = [Vector3::zeros(); MAX_FUNCTIONS];
        let mut worst = 0.0f64;
        for fi in self.candidates(ctx.problem, ctx.geometry, pi, lambda) {
            let bf = self.faces[fi];
            mesh.gather_into(bf.element, ctx.geometry, &mut coef[..nf]);
            for row in self.rules[bf.face.index()].check.chunks(nf) {
                let x = apply(row, &coef[..nf]);
                if plate.covers(&x, lambda) {
                    worst = worst.max(-plate.gap(&x, lambda));
                }
            }
        }
        worst
    }

    /// The report of plate `pi` from its tally.
    fn report_of(&self, ctx: &ContributionContext<'_>, pi: usize, t: &PlateTally) -> PlateReport {
        let plate = &self.plates[pi];
        let surface = self.surface_penetration(ctx, pi);
        let pos = plate.position(ctx.load_factor);
        PlateReport {
            name: plate.name.clone(),
            force: [t.force.x, t.force.y, t.force.z],
            normal_force: -plate.n.dot(&t.force),
            tangential_force: plate.tangential(&t.force).norm(),
            contact_area: t.area,
            stick_area: t.stick_area,
            slip_area: t.slip_area,
            max_slip: t.max_slip,
            max_penetration: surface,
            point_penetration: t.penetration,
            tolerance_met: self.met && surface <= self.tolerance * (1.0 + 1e-9),
            active_points: t.active,
            position: [pos.x, pos.y, pos.z],
        }
    }

    /// Energy and element terms of every plate at the state in `ctx` into `sink`.
    fn assemble_into(&self, ctx: &ContributionContext<'_>, sink: &mut ElementSink) -> f64 {
        let mut energy = 0.0;
        for pi in 0..self.plates.len() {
            for fi in self.candidates(ctx.problem, ctx.geometry, pi, ctx.load_factor) {
                if let Some((r, k)) = self.face_terms(ctx, pi, fi, ctx.tangent, &mut energy, None) {
                    sink.add(self.faces[fi].element, r, k);
                }
            }
        }
        energy
    }

    /// Reports of every plate at the state in `ctx` (with the current multipliers).
    pub fn plate_reports(&self, ctx: &ContributionContext<'_>) -> Vec<PlateReport> {
        (0..self.plates.len())
            .map(|pi| {
                let mut tally = PlateTally::default();
                let mut energy = 0.0;
                for fi in self.candidates(ctx.problem, ctx.geometry, pi, ctx.load_factor) {
                    self.face_terms(ctx, pi, fi, false, &mut energy, Some(&mut tally));
                }
                self.report_of(ctx, pi, &tally)
            })
            .collect()
    }

    /// The contact state at face coordinates `st` of the contact face `(element, face)`, summed
    /// over plates: tractions interpolated from the face's enforcement points (Bernstein
    /// functions of the control net, Lagrange polynomials through Gauss points) and turned into
    /// tractions on the deformed surface. `None` when the face is not a contact surface.
    pub fn traction_at(
        &self,
        ctx: &ContributionContext<'_>,
        element: usize,
        face: LocalFace,
        st: [f64; 2],
    ) -> Option<SurfaceTraction> {
        let fi = self
            .faces
            .binary_search(&BoundaryFace { element, face })
            .ok()?;
        let mesh = &ctx.problem.mesh;
        let nf = mesh.n_element_functions();
        let rule = &self.rules[face.index()];
        let mut coef = [Vector3::zeros(); MAX_FUNCTIONS];
        mesh.gather_into(element, ctx.geometry, &mut coef[..nf]);
        let to_current = 1.0 / self.area_ratio(ctx, fi, st);
        let mut out = SurfaceTraction {
            status: PointStatus::Open,
            normal: 0.0,
            tangential: [0.0; 3],
            slip: 0.0,
        };
        let mut nearest = 0.0;
        let mut tangential = Vector3::zeros();
        for (pi, plate) in self.plates.iter().enumerate() {
            let mut normal = 0.0;
            for (k, w) in rule.interpolation(st) {
                let x = apply(self.point_row(fi, k, nf), &coef[..nf]);
                let idx = fi * self.npts + k;
                let input = self.input_of(pi, idx, &x);
                let r = respond(plate, ctx.load_factor, &x, &input, &self.eps, None);
                if r.status == PointStatus::Open {
                    continue;
                }
                normal += w * r.t_n;
                tangential += r.t_t * w;
                out.slip += w * (self.state[pi][idx].slip + r.slip);
                if w > nearest {
                    nearest = w;
                    out.status = r.status;
                }
            }
            out.normal += normal.max(0.0) * to_current;
        }
        tangential *= to_current;
        out.tangential = [tangential.x, tangential.y, tangential.z];
        Some(out)
    }

    /// Normal contact pressure \[Pa\] on the deformed surface at face coordinates `st` of the
    /// contact face `(element, face)`, summed over plates (see [`ContactSet::traction_at`]).
    /// `None` when the face is not a contact surface.
    pub fn pressure_at(
        &self,
        ctx: &ContributionContext<'_>,
        element: usize,
        face: LocalFace,
        st: [f64; 2],
    ) -> Option<f64> {
        self.traction_at(ctx, element, face, st).map(|t| t.normal)
    }

    /// Contact pressure at every enforcement point in contact.
    pub fn contact_points(&self, ctx: &ContributionContext<'_>) -> Vec<ContactPoint> {
        let mut pts = Vec::new();
        for pi in 0..self.plates.len() {
            self.visit_points(ctx, pi, |fi, k, x, r| {
                if r.status == PointStatus::Open {
                    return;
                }
                let bf = self.faces[fi];
                let st = self.rules[bf.face.index()].st[k];
                pts.push(ContactPoint {
                    element: bf.element,
                    xi: bf.face.xi(st),
                    x: [x.x, x.y, x.z],
                    pressure: r.t_n / self.area_ratio(ctx, fi, st),
                    plate: pi,
                });
            });
        }
        pts
    }

    /// Every enforcement point of the candidate faces of each plate at the state in `ctx`
    /// (open ones included), plate by plate.
    pub fn point_samples(&self, ctx: &ContributionContext<'_>) -> Vec<PointSample> {
        let mut out = Vec::new();
        for pi in 0..self.plates.len() {
            self.visit_points(ctx, pi, |fi, k, x, r| {
                let bf = self.faces[fi];
                let st = self.rules[bf.face.index()].st[k];
                let to_current = 1.0 / self.area_ratio(ctx, fi, st);
                let t = r.t_t * to_current;
                let past = self.state[pi][fi * self.npts + k].slip;
                out.push(PointSample {
                    plate: pi,
                    element: bf.element,
                    face: bf.face,
                    st,
                    x: [x.x, x.y, x.z],
                    status: r.status,
                    normal: r.t_n * to_current,
                    tangential: [t.x, t.y, t.z],
                    slip: past
                        + if r.status == PointStatus::Open {
                            0.0
                        } else {
                            r.slip
                        },
                    gap: r.gap,
                });
            });
        }
        out
    }

    /// The multipliers of one augmentation pass, `lambda <- t`, with the constraint error before
    /// it (largest penetration and residual stick slip of a point in contact, m) and the number
    /// of points that chatter between stick and slip.
    fn augmented(&self, ctx: &ContributionContext<'_>) -> (Vec<Vec<PointState>>, f64, usize) {
        let mut updated = self.state.clone();
        let mut error = 0.0f64;
        let mut chattering = 0usize;
        for (pi, new) in updated.iter_mut().enumerate() {
            // points off every candidate face separate: their multipliers drop to 0
            for s in new.iter_mut() {
                s.lambda_n = 0.0;
                s.lambda_t = Vector3::zeros();
            }
            self.visit_points(ctx, pi, |fi, k, _x, r| {
                let s = &mut new[fi * self.npts + k];
                let old = self.state[pi][fi * self.npts + k];
                // a point in contact is at the fixed point when its gap is 0: a penetration,
                // or a positive gap of a point still pushed (lambda_N > eps_N g > 0), is error
                if r.status != PointStatus::Open {
                    error = error
                        .max(r.gap.abs())
                        .max((r.t_t - old.lambda_t).norm() / self.eps.tangential);
                }
                s.lambda_n = r.t_n;
                s.lambda_t = r.t_t;
                let switched = matches!(
                    (old.status, r.status),
                    (PointStatus::Stick, PointStatus::Slip)
                        | (PointStatus::Slip, PointStatus::Stick)
                );
                s.status = r.status;
                s.switches = old.switches + u32::from(switched);
                if s.switches >= CHATTER_SWITCHES {
                    chattering += 1;
                }
            });
        }
        (updated, error, chattering)
    }

    /// The multipliers of the next pass from those of the current one (`self.state`) and of the
    /// plain update `lambda <- t` (`updated`), mixed by `self.mixer` over the normal and
    /// tangential multipliers of every point and plate. A point left open by the plain update
    /// keeps zero multipliers, and a normal multiplier stays `>= 0`.
    fn accelerated(&mut self, mut updated: Vec<Vec<PointState>>) -> Vec<Vec<PointState>> {
        if self.mixer.acceleration() == Acceleration::None {
            return updated;
        }
        let flat = |st: &[Vec<PointState>]| {
            DVector::from_iterator(
                st.iter().map(|v| 4 * v.len()).sum(),
                st.iter()
                    .flatten()
                    .flat_map(|s| [s.lambda_n, s.lambda_t.x, s.lambda_t.y, s.lambda_t.z]),
            )
        };
        let x = flat(&self.state);
        let r = flat(&updated) - &x;
        let next = self.mixer.next(x, r);
        for (s, m) in updated
            .iter_mut()
            .flatten()
            .zip(next.as_slice().chunks_exact(4))
        {
            if s.status != PointStatus::Open {
                s.lambda_n = m[0].max(0.0);
                s.lambda_t = Vector3::new(m[1], m[2], m[3]);
            }
        }
        updated
    }

    /// Whether the multipliers are augmented at load factor `lambda`: at every step with
    /// friction or `augment_every_step`, otherwise at the last one only (a frictionless end
    /// state does not depend on the path).
    fn augments_at(&self, lambda: f64) -> bool {
        self.every_step || self.frictional() || lambda >= 1.0 - 1e-12
    }

    /// Soften the stick penalty x`STICK_SOFTENING`, down to the floor (the accepted steps recover
    /// it); `true` if it changed (frictional scenes only).
    fn soften_stick(&mut self) -> bool {
        if !self.frictional() || self.stick_factor <= self.stick_floor * (1.0 + 1e-12) {
            return false;
        }
        let f = (self.stick_factor / STICK_SOFTENING).max(self.stick_floor);
        self.eps.tangential *= f / self.stick_factor;
        self.stick_factor = f;
        self.stats.stick_softenings += 1;
        self.mixer.reset();
        true
    }

    /// Watch the relative Newton residual of a frictional solve and soften the stick penalty
    /// when it has not halved over `STALL_ITERATIONS` iterations; `true` if softened (the
    /// residual changed).
    fn soften_on_stall(&mut self, residual: f64) -> bool {
        if !self.frictional() {
            return false;
        }
        self.newton_residuals.push(residual);
        let h = &self.newton_residuals;
        let stalled =
            h.len() > STALL_ITERATIONS && residual > 0.5 * h[h.len() - 1 - STALL_ITERATIONS];
        if stalled && self.soften_stick() {
            self.newton_residuals.clear();
            return true;
        }
        false
    }

    /// The penalties a load step starts with: the initial ones, the stick penalty scaled by
    /// `stick_factor`.
    fn initial_penalties(&self) -> Penalties {
        Penalties {
            tangential: self.eps0.tangential * self.stick_factor,
            ..self.eps0
        }
    }

    /// Whether any plate is frictional.
    fn frictional(&self) -> bool {
        self.plates.iter().any(|p| p.friction > 0.0)
    }

    /// Set the start-of-step position of every point to the state in `ctx`: all of them
    /// (`overwrite`, at the end of a step) or those not yet initialised (the friction history
    /// starts at the first converged state).
    fn set_positions(&mut self, ctx: &ContributionContext<'_>, overwrite: bool) {
        let mesh = &ctx.problem.mesh;
        let nf = mesh.n_element_functions();
        let mut coef = [Vector3::zeros(); MAX_FUNCTIONS];
        let mut positions = Vec::with_capacity(self.faces.len() * self.npts);
        for (fi, bf) in self.faces.iter().enumerate() {
            mesh.gather_into(bf.element, ctx.geometry, &mut coef[..nf]);
            for k in 0..self.rules[bf.face.index()].len() {
                positions.push((fi, k, apply(self.point_row(fi, k, nf), &coef[..nf])));
            }
        }
        for (fi, k, x) in positions {
            {
                for st in self.state.iter_mut() {
                    let s = &mut st[fi * self.npts + k];
                    if overwrite || !s.initialised {
                        s.x_old = x;
                        s.initialised = true;
                    }
                }
            }
        }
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
        Ok(self.assemble_into(ctx, sink))
    }

    fn begin_step(&mut self, ctx: &ContributionContext<'_>) -> Result<(), MechanicsError> {
        self.saved = self.state.clone();
        self.passes.clear();
        self.interleaved = 0;
        self.interleaved_at = f64::INFINITY;
        self.eps = self.initial_penalties();
        self.newton_residuals.clear();
        self.mixer.reset();
        if self.frictional() {
            self.set_positions(ctx, false);
        }
        Ok(())
    }

    fn between_iterations(
        &mut self,
        ctx: &ContributionContext<'_>,
        residual: f64,
    ) -> Result<bool, MechanicsError> {
        if self.soften_on_stall(residual) {
            return Ok(true);
        }
        if residual > self.interleave_below
            || residual * INTERLEAVE_PROGRESS > self.interleaved_at
            || !self.augments_at(ctx.load_factor)
            || self.interleaved >= self.max_augmentations
        {
            return Ok(false);
        }
        let (updated, error, _) = self.augmented(ctx);
        if error <= self.tolerance {
            return Ok(false);
        }
        self.state = updated;
        self.newton_residuals.clear();
        self.interleaved_at = residual;
        self.interleaved += 1;
        self.stats.interleaved += 1;
        Ok(true)
    }

    fn augment(&mut self, ctx: &ContributionContext<'_>) -> Result<bool, MechanicsError> {
        let lambda = ctx.load_factor;
        if !self.augments_at(lambda) {
            return Ok(false);
        }
        let (updated, error, chattering) = self.augmented(ctx);
        // stalled: less than 30 % reduction per pass (the penalty is too soft for the compressed
        // body); raise the penalty when allowed, otherwise stop and report the tolerance unmet.
        // The multipliers the equilibrium was computed with are kept when stopping, so that
        // reported forces equal the equilibrium tractions.
        let stalled = self
            .passes
            .last()
            .is_some_and(|&prev| error > STALL_RATIO * prev);
        self.passes.push(error);
        self.stats.last_step_errors = self.passes.clone();
        let exhausted = self.passes.len() > self.max_augmentations;
        if error > self.tolerance && chattering > 0 && (stalled || exhausted) {
            self.stats.chattering_steps += 1;
            return Err(MechanicsError::Diverged {
                load_factor: lambda,
                iterations: self.passes.len(),
                reason: format!(
                    "{chattering} contact points chatter between stick and slip (constraint error {error:.3e} m)"
                ),
            });
        }
        let room = self.eps.normal * GROWTH_PER_STALL
            <= self.eps0.normal * self.penalty_growth * (1.0 + 1e-12);
        if stalled && error > self.tolerance && room && !exhausted {
            self.eps.normal *= GROWTH_PER_STALL;
            self.eps.tangential *= GROWTH_PER_STALL;
            self.stats.penalty_raises += 1;
            self.mixer.reset();
        } else if error <= self.tolerance || stalled || exhausted {
            self.met = error <= self.tolerance;
            return Ok(false);
        }
        self.state = self.accelerated(updated);
        self.newton_residuals.clear();
        self.stats.passes += 1;
        // the restarted Newton may interleave again from its first small residual
        self.interleaved_at = f64::INFINITY;
        Ok(true)
    }

    fn path_dependent(&self) -> bool {
        self.frictional()
    }

    fn end_step(&mut self, ctx: &ContributionContext<'_>) -> Result<(), MechanicsError> {
        // friction history: positions, tangential tractions and slip of the accepted state
        if self.frictional() {
            let mut next = self.state.clone();
            for (pi, new) in next.iter_mut().enumerate() {
                let mut seen = vec![false; new.len()];
                self.visit_points(ctx, pi, |fi, k, _x, r| {
                    let idx = fi * self.npts + k;
                    let s = &mut new[idx];
                    seen[idx] = true;
                    s.lambda_t = r.t_t;
                    if r.status != PointStatus::Open {
                        s.slip += r.slip;
                    }
                });
                for (s, seen) in new.iter_mut().zip(seen) {
                    s.switches = 0;
                    if !seen {
                        s.lambda_t = Vector3::zeros();
                    }
                }
            }
            self.state = next;
            self.set_positions(ctx, true);
            // an accepted step recovers one softening of the stick penalty
            self.stick_factor = (self.stick_factor * STICK_SOFTENING).min(1.0);
        }
        self.saved = self.state.clone();
        Ok(())
    }

    fn reject_step(&mut self) {
        self.state = self.saved.clone();
        self.passes.clear();
        self.interleaved = 0;
        self.interleaved_at = f64::INFINITY;
        self.soften_stick();
        self.eps = self.initial_penalties();
        self.newton_residuals.clear();
        self.mixer.reset();
    }

    fn last_augmentation(&self) -> Option<AugmentationPass> {
        self.passes.last().map(|&worst| AugmentationPass {
            worst_penetration: worst,
            penalty: self.eps.normal,
        })
    }

    fn symmetric(&self) -> bool {
        !(self.eps.consistent_slip && self.frictional())
    }

    /// Per touched face: the tangent without the consistent slip term (`mu eps_N tau n^T` per
    /// slipping point, the only non-symmetric part) minus the full one.
    fn symmetric_correction(
        &self,
        ctx: &ContributionContext<'_>,
        sink: &mut ElementSink,
    ) -> Result<bool, MechanicsError> {
        if self.symmetric() {
            return Ok(false);
        }
        let symmetric = Penalties {
            consistent_slip: false,
            ..self.eps
        };
        let mut energy = 0.0;
        for pi in 0..self.plates.len() {
            for fi in self.candidates(ctx.problem, ctx.geometry, pi, ctx.load_factor) {
                let full = self.face_terms(ctx, pi, fi, true, &mut energy, None);
                let sym = self.face_terms_with(ctx, pi, fi, true, &symmetric, &mut energy, None);
                if let (Some((_, Some(k))), Some((r, Some(ks)))) = (full, sym) {
                    sink.add(self.faces[fi].element, r, Some(ks - k));
                }
            }
        }
        Ok(true)
    }

    fn resisted_translations(&self) -> Vec<Vector3<f64>> {
        self.plates.iter().map(|p| p.n).collect()
    }

    fn surface_pressure(
        &self,
        ctx: &ContributionContext<'_>,
        element: usize,
        face: LocalFace,
        st: [f64; 2],
    ) -> Option<f64> {
        self.pressure_at(ctx, element, face, st)
    }

    fn report(&self, ctx: &ContributionContext<'_>) -> ContributionReport {
        ContributionReport {
            obstacles: self.plate_reports(ctx),
            uncovered: self.uncovered_penetrations(ctx.problem, ctx.geometry, ctx.load_factor),
        }
    }
}
