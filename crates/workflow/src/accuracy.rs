//! The accuracy-targeted mode of `mamma run`: the mesh level is chosen from an a-posteriori error
//! estimate instead of being given.
//!
//! A scene with `[accuracy] target = 1e-4` (or the top-level shorthand `accuracy = 1e-4`, which
//! must come before the first table), or `mamma run SCENE --accuracy 0.1mm`, is solved at its own
//! mesh level `L` and then at `L + 1, L + 2, ...` (the phantom generator's `level`; a box's, or a
//! phantom with explicit `core`/`radial` counts, `refine`), until the estimated error of the
//! finest solution so far is at most the target or `max_level` is reached. The result written
//! (summary.json, state.json, VTU files) is that finest solution, with `accuracy` in summary.json:
//! the target, the estimate, whether it was met, every level tried and the ingredients of every
//! estimate.
//!
//! # The estimate
//!
//! Two solutions at mesh sizes `h_c > h_f` (`h ~ 1/level`, or `h ~ 2^-refine`, ratio
//! `r = h_c / h_f`) are compared through
//!
//! * the distance between the deformed positions of every tracked point (`[[points]]`), and
//! * the RMS distance from sample points of the finer solution's deformed skin (the `skin` face
//!   set, or every face set of a mesh without one; tessellated 4 x 4 per face) to the coarser
//!   solution's deformed skin (exact Hermite surface, mirror copies included).
//!
//! If the error behaves as `e(h) = C h^p`, each difference `d` is `e_c - e_f` and the error of the
//! finer solution is (Richardson) `e_f = d / (r^p - 1)`. The order `p` is **assumed** (`order`,
//! default 1) for the first pair: on the phantom scenes the plate force converges at order 2 but
//! the skin at an observed 1.3-1.7 and the nipple not monotonically, and with an assumed order 2
//! the estimate of the ML nipple at level 2 was 2.1x too small (docs/trade.md); order 1 makes the
//! estimate the last difference itself. From the third level on the order is also
//! **observed** from the two consecutive differences of each ingredient,
//! `d_01 / d_12 = (h_0^p - h_1^p) / (h_1^p - h_2^p)`, and the smaller of the assumed and the
//! observed order is used (a smaller order gives a larger, more cautious estimate; an observed
//! order below 0.5 or differences that do not decrease count as 0.5). The estimated error is the
//! largest of `max_point d / (r^p - 1)` and `skin_rms d / (r^p - 1)` \[m\].
//!
//! The estimate is asymptotic: it is checked against a much finer solution in docs/trade.md.

use crate::error::WorkflowError;
use crate::progress::Progress;
use crate::run::{Outcome, RunOptions, RunReport, finish, solve_prepared};
use crate::summary::{PointSummary, RunStatus, Summary};
use crate::track::mirrored;
use mamma_hermite::faces::SKIN;
use mamma_hermite::{BoundaryFace, Mesh, MeshSpec};
use mamma_io::Staging;
use mamma_scene::MeshState;
use mamma_scene::{AccuracySpec, Prepared, Scene, SceneError, find_line};
use mamma_tracking::{Configuration, SkinSurface, SurfaceComparison};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

/// Assumed convergence order of the estimate when the scene gives none.
pub const DEFAULT_ORDER: f64 = 1.0;
/// Highest phantom `level` tried when the scene gives no `max_level`: 3, 2754 elements in the
/// quarter (about 80k dofs) since the stop-29 counts (`core = L [4, 3, 3]`); it was 4 (1792
/// elements) with the former `L [1, 3, 2]`.
pub const DEFAULT_MAX_LEVEL: usize = 3;
/// Highest `refine` tried when the scene gives no `max_level`.
pub const DEFAULT_MAX_REFINE: usize = 3;
/// Smallest order used by the estimate (observed orders below it are raised to it).
pub const MIN_ORDER: f64 = 0.5;
/// Sub-quads per face edge of the skin sample points.
pub const SAMPLE_SUBDIVISIONS: usize = 4;
/// Sub-quads per face edge of the triangulation that starts the closest-point searches.
pub const SURFACE_SUBDIVISIONS: usize = 8;

/// Which mesh parameter the mode varies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LevelParameter {
    /// The phantom generator's `level` (mesh size `~ 1/level`).
    Level,
    /// Uniform refinements `refine` (mesh size `~ 2^-refine`).
    Refine,
}

impl LevelParameter {
    /// The varied parameter of a mesh description and its value there.
    pub fn of(mesh: &MeshSpec) -> (Self, usize) {
        match mesh {
            MeshSpec::Phantom {
                level,
                core: None,
                radial: None,
                ..
            } => (Self::Level, level.unwrap_or(1)),
            MeshSpec::Phantom { refine, .. } | MeshSpec::Box { refine, .. } => {
                (Self::Refine, *refine)
            }
        }
    }

    /// The mesh description at another value.
    pub fn apply(self, mesh: &MeshSpec, value: usize) -> MeshSpec {
        let mut m = mesh.clone();
        match (&mut m, self) {
            (MeshSpec::Phantom { level, .. }, Self::Level) => *level = Some(value),
            (MeshSpec::Phantom { refine, .. } | MeshSpec::Box { refine, .. }, Self::Refine) => {
                *refine = value
            }
            _ => {}
        }
        m
    }

    /// Relative mesh size at a value.
    pub fn size(self, value: usize) -> f64 {
        match self {
            Self::Level => 1.0 / value.max(1) as f64,
            Self::Refine => 0.5f64.powi(value as i32),
        }
    }

    /// Name in the scene file.
    pub fn name(self) -> &'static str {
        match self {
            Self::Level => "level",
            Self::Refine => "refine",
        }
    }
}

/// Richardson factor `1 / (r^p - 1)`: the error of the finer of two solutions at mesh-size ratio
/// `r > 1` per unit of their difference.
pub fn richardson_factor(ratio: f64, order: f64) -> f64 {
    1.0 / (ratio.powf(order) - 1.0)
}

/// The order `p` for which differences `d01 = |q0 - q1|`, `d12 = |q1 - q2|` of three solutions
/// at mesh sizes `h[0] > h[1] > h[2]` follow `e = C h^p`:
/// `d01 / d12 = (h0^p - h1^p) / (h1^p - h2^p)`. `None` when the differences do not fall fast
/// enough for any `p > 0.001` (no convergence yet); capped at 12.
pub fn observed_order(h: [f64; 3], d01: f64, d12: f64) -> Option<f64> {
    if !(d01.is_finite() && d12.is_finite()) || d01 <= 0.0 {
        return None;
    }
    if d12 <= 0.0 {
        return Some(12.0);
    }
    let ratio = d01 / d12;
    let g = |p: f64| (h[0].powf(p) - h[1].powf(p)) / (h[1].powf(p) - h[2].powf(p));
    let (mut lo, mut hi) = (1e-3, 12.0);
    if ratio <= g(lo) {
        return None;
    }
    if ratio >= g(hi) {
        return Some(hi);
    }
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if g(mid) < ratio {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

/// Richardson extrapolation of a scalar from three solutions at mesh sizes `h[0] > h[1] > h[2]`:
/// `(observed order, extrapolated value, estimated error of q[2])`; the order is `None` (and the
/// error the last difference) when the three values do not converge monotonically.
pub fn extrapolate(h: [f64; 3], q: [f64; 3]) -> (Option<f64>, f64, f64) {
    let (d01, d12) = (q[0] - q[1], q[1] - q[2]);
    if d01 * d12 <= 0.0 && d12 != 0.0 {
        return (None, q[2], d12.abs());
    }
    match observed_order(h, d01.abs(), d12.abs()) {
        Some(p) => {
            let e = d12 * richardson_factor(h[1] / h[2], p);
            (Some(p), q[2] - e, e.abs())
        }
        None => (None, q[2], d12.abs()),
    }
}

/// The face-set names the skin comparison uses: `skin`, or every face set of a mesh without one.
pub fn comparison_faces(mesh: &Mesh) -> Vec<String> {
    if mesh.face_sets().contains_key(SKIN) {
        vec![SKIN.to_string()]
    } else {
        mesh.face_sets().keys().cloned().collect()
    }
}

/// Sample points of the deformed skin (`n x n` sub-quads per face, shared vertices once) \[m\].
pub fn surface_samples(mesh: &Mesh, x: &[Vector3<f64>], n: usize) -> Vec<Vector3<f64>> {
    let mut faces: Vec<BoundaryFace> = comparison_faces(mesh)
        .iter()
        .filter_map(|name| mesh.face_set(name).ok())
        .flat_map(|f| f.iter().copied())
        .collect();
    faces.sort();
    faces.dedup();
    mesh.tessellate(&faces, x, n).vertices
}

/// Distances from `points` to the deformed skin of `(mesh, x)` (mirror copies included).
pub fn surface_distances(
    mesh: &Mesh,
    x: &[Vector3<f64>],
    points: &[Vector3<f64>],
) -> Result<SurfaceComparison, WorkflowError> {
    let names = comparison_faces(mesh);
    let refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    let config = mirrored(Configuration::new(mesh, x)?)?;
    let skin = SkinSurface::new(config, &refs, SURFACE_SUBDIVISIONS)?;
    Ok(skin.compare(points)?)
}

/// A named distance \[m\].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NamedDistance {
    /// Tracked point.
    pub name: String,
    /// Distance \[m\].
    pub distance: f64,
}

/// Where the order of an ingredient comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OrderSource {
    /// The assumed order (`[accuracy] order`, default [`DEFAULT_ORDER`]).
    Assumed,
    /// The order observed from three levels (smaller than the assumed one).
    Observed,
}

impl OrderSource {
    /// The name written in summary.json (`assumed`, `observed`).
    pub fn name(self) -> &'static str {
        match self {
            OrderSource::Assumed => "assumed",
            OrderSource::Observed => "observed",
        }
    }
}

/// One ingredient of an estimate: a difference between two levels and what it gives.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Ingredient {
    /// Difference between the two solutions \[m\].
    pub difference: f64,
    /// Order observed from this and the previous difference (three levels), if any.
    pub observed_order: Option<f64>,
    /// Order used.
    pub order: f64,
    /// Whether the order was assumed or observed.
    pub order_source: OrderSource,
    /// `1 / (r^p - 1)`.
    pub factor: f64,
    /// Estimated error of the finer solution, `difference * factor` \[m\].
    pub error: f64,
}

/// The estimate of a level's error from the level below.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// The coarser level compared with.
    pub coarser: usize,
    /// Mesh-size ratio `h_coarse / h_fine`.
    pub ratio: f64,
    /// Distance between the two solutions' positions of each tracked point \[m\].
    pub point_differences: Vec<NamedDistance>,
    /// Largest point distance, with its order and error.
    pub points: Option<Ingredient>,
    /// Skin sample points (on the finer solution).
    pub skin_samples: usize,
    /// RMS distance of the finer skin from the coarser one, with its order and error.
    pub skin_rms: Option<Ingredient>,
    /// Largest distance of the finer skin from the coarser one \[m\] (reported, not used).
    pub skin_max_difference: Option<f64>,
    /// The estimated error: the largest ingredient error \[m\].
    pub error: f64,
}

/// One level tried.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LevelRecord {
    /// Value of the varied parameter.
    pub level: usize,
    /// Elements.
    pub elements: usize,
    /// Unknowns.
    pub dofs: usize,
    /// Whether the level's solve converged.
    pub status: RunStatus,
    /// Load steps.
    pub load_steps: usize,
    /// Newton iterations.
    pub newton_iterations: usize,
    /// Wall time of the solve \[s\].
    pub wall_time_s: f64,
    /// Normal force per plate \[N\].
    pub plate_forces: Vec<f64>,
    /// Tracked points.
    pub points: Vec<PointSummary>,
    /// The estimate of this level's error (none at the first level).
    pub estimate: Option<Estimate>,
}

/// `accuracy` in summary.json.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct AccuracyReport {
    /// Target \[m\].
    pub target: f64,
    /// Whether the estimate of the chosen level meets the target.
    pub met: bool,
    /// The varied mesh parameter: "level" or "refine".
    pub parameter: LevelParameter,
    /// The chosen (finest solved) level.
    pub chosen_level: usize,
    /// Its estimated error \[m\] (null if only one level could be solved).
    pub estimated_error: Option<f64>,
    /// Assumed order.
    pub assumed_order: f64,
    /// Highest level allowed.
    pub max_level: usize,
    /// Every level solved, coarsest first.
    pub levels: Vec<LevelRecord>,
    /// Wall time of the whole mode: every level, the comparisons and the output \[s\].
    pub total_wall_time_s: f64,
    /// How the estimate is made.
    pub method: String,
}

/// What is kept of a solved level for the comparison with the next one.
struct Solved {
    level: usize,
    prepared: Prepared,
    x: Vec<Vector3<f64>>,
    points: Vec<PointSummary>,
    estimate: Option<Estimate>,
}

fn ingredient(
    difference: f64,
    previous: Option<f64>,
    sizes: Option<[f64; 3]>,
    ratio: f64,
    assumed: f64,
) -> Ingredient {
    let observed = match (previous, sizes) {
        (Some(d01), Some(h)) => Some(observed_order(h, d01, difference)),
        _ => None,
    };
    let (order, source) = match observed {
        Some(Some(p)) if p < assumed => (p.max(MIN_ORDER), OrderSource::Observed),
        Some(None) => (MIN_ORDER, OrderSource::Observed),
        _ => (assumed, OrderSource::Assumed),
    };
    let factor = richardson_factor(ratio, order);
    Ingredient {
        difference,
        observed_order: observed.flatten(),
        order,
        order_source: source,
        factor,
        error: difference * factor,
    }
}

/// The finer level of a comparison (borrowed while its solver is alive).
struct Fine<'a> {
    level: usize,
    mesh: &'a Mesh,
    x: &'a [Vector3<f64>],
    points: &'a [PointSummary],
}

fn estimate(
    coarse: &Solved,
    fine: &Fine<'_>,
    parameter: LevelParameter,
    assumed: f64,
) -> Result<Estimate, WorkflowError> {
    let (hc, hf) = (parameter.size(coarse.level), parameter.size(fine.level));
    let ratio = hc / hf;
    let prev = coarse.estimate.as_ref();
    let sizes = prev.map(|p| [parameter.size(p.coarser), hc, hf]);
    let point_differences: Vec<NamedDistance> = fine
        .points
        .iter()
        .zip(&coarse.points)
        .filter_map(|(f, c)| match (f.deformed, c.deformed) {
            (Some(a), Some(b)) => Some(NamedDistance {
                name: f.name.clone(),
                distance: (Vector3::from(a) - Vector3::from(b)).norm(),
            }),
            _ => None,
        })
        .collect();
    let points = point_differences
        .iter()
        .map(|d| d.distance)
        .reduce(f64::max)
        .map(|d| {
            let p = prev.and_then(|p| p.points.as_ref()).map(|i| i.difference);
            ingredient(d, p, sizes, ratio, assumed)
        });
    let samples = surface_samples(fine.mesh, fine.x, SAMPLE_SUBDIVISIONS);
    let (skin_rms, skin_max) = if samples.is_empty() {
        (None, None)
    } else {
        let c = surface_distances(&coarse.prepared.problem.mesh, &coarse.x, &samples)?;
        let p = prev.and_then(|p| p.skin_rms.as_ref()).map(|i| i.difference);
        (
            Some(ingredient(c.rms, p, sizes, ratio, assumed)),
            Some(c.max),
        )
    };
    let error = points
        .iter()
        .chain(skin_rms.iter())
        .map(|i| i.error)
        .fold(0.0, f64::max);
    Ok(Estimate {
        coarser: coarse.level,
        ratio,
        point_differences,
        points,
        skin_samples: samples.len(),
        skin_rms,
        skin_max_difference: skin_max,
        error,
    })
}

fn record(summary: &Summary, level: usize, estimate: Option<Estimate>) -> LevelRecord {
    LevelRecord {
        level,
        elements: summary.elements,
        dofs: summary.dofs,
        status: summary.status,
        load_steps: summary.load_steps,
        newton_iterations: summary.newton_iterations,
        wall_time_s: summary.wall_time_s,
        plate_forces: summary.plates.iter().map(|p| p.normal_force).collect(),
        points: summary.points.clone(),
        estimate,
    }
}

const METHOD: &str = "Richardson: the finer of two consecutive levels has error d / (r^p - 1), \
    d the largest tracked-point distance or the RMS distance of the finer deformed skin from the \
    coarser, r the mesh-size ratio; p assumed (order) for the first pair, from the third level \
    the smaller of the assumed and the observed order of each ingredient (at least 0.5); the \
    estimate is the largest ingredient error";

/// The checked request: target, assumed order, the varied parameter, first and last level.
struct Plan {
    target: f64,
    assumed: f64,
    parameter: LevelParameter,
    start: usize,
    max_level: usize,
}

/// Check the `[accuracy]` request against the scene (errors name the field and its line).
fn plan(
    scene_path: &Path,
    text: &str,
    scene: &Scene,
    spec: &AccuracySpec,
) -> Result<Plan, SceneError> {
    let at = |key: &str, message: String| SceneError {
        file: scene_path.to_path_buf(),
        line: find_line(text, key),
        message,
    };
    if !(spec.target.is_finite() && spec.target > 0.0) {
        return Err(at(
            "target",
            format!(
                "[accuracy] target = {}: must be finite and > 0 (metres)",
                spec.target
            ),
        ));
    }
    let assumed = spec.order.unwrap_or(DEFAULT_ORDER);
    if !(assumed.is_finite() && assumed > 0.0) {
        return Err(at(
            "order",
            format!("[accuracy] order = {assumed}: must be finite and > 0"),
        ));
    }
    let generator = match scene.mesh.generator() {
        Some(g) if scene.mesh.state == MeshState::Reference => g,
        _ => {
            return Err(at(
                "target",
                "[accuracy] needs a generated reference mesh (a mesh file or a loaded mesh has \
                 no level to vary)"
                    .into(),
            ));
        }
    };
    let (parameter, start) = LevelParameter::of(generator);
    let max_level = spec.max_level.unwrap_or(match parameter {
        LevelParameter::Level => DEFAULT_MAX_LEVEL.max(start + 1),
        LevelParameter::Refine => DEFAULT_MAX_REFINE.max(start + 1),
    });
    if max_level <= start {
        return Err(at(
            "max_level",
            format!(
                "[accuracy] max_level = {max_level}: must be above the scene's {} = {start} \
                 (the estimate needs two levels)",
                parameter.name()
            ),
        ));
    }
    Ok(Plan {
        target: spec.target,
        assumed,
        parameter,
        start,
        max_level,
    })
}

/// The scene at one level and its prepared problem (the first level reuses the scene as
/// written, validated with its own lines).
fn level_scene(
    base: &Scene,
    plan: &Plan,
    level: usize,
    scene_path: &Path,
) -> Result<(Scene, String, Prepared), WorkflowError> {
    let mut sc = base.clone();
    if let Some(g) = base.mesh.generator() {
        sc.mesh = plan.parameter.apply(g, level).into();
    }
    let sc_text = toml::to_string(&sc)?;
    let prepared = sc.clone().prepare(&sc_text, scene_path)?;
    Ok((sc, sc_text, prepared))
}

/// Say the level's estimate (or solve time) through `progress`.
fn note_level(
    progress: &dyn Progress,
    plan: &Plan,
    level: usize,
    est: Option<&Estimate>,
    wall: f64,
) {
    let name = plan.parameter.name();
    progress.note(&match est {
        Some(e) => format!(
            "accuracy: {name} {level}: estimated error {:.4} mm (target {:.4} mm){}",
            e.error * 1e3,
            plan.target * 1e3,
            if e.error <= plan.target { ": met" } else { "" }
        ),
        None => format!("accuracy: {name} {level} solved in {wall:.1} s"),
    });
}

/// `mamma run` in the accuracy-targeted mode (called by [`crate::run::run_scene`]).
pub fn run_accuracy(
    scene_path: &Path,
    text: &str,
    scene: Scene,
    spec: AccuracySpec,
    opts: &RunOptions,
    progress: &dyn Progress,
) -> Result<RunReport, WorkflowError> {
    let t_all = Instant::now();
    let plan = plan(scene_path, text, &scene, &spec)?;
    // validate the scene as written (errors with its lines) before anything is solved
    let mut base = scene;
    base.accuracy = None;
    base.clone().prepare(text, scene_path)?;
    let staging = Staging::new(&opts.out, opts.force)?;
    let mut levels: Vec<LevelRecord> = Vec::new();
    let mut previous: Option<Solved> = None;
    for level in plan.start..=plan.max_level {
        let (sc, sc_text, prepared) = level_scene(&base, &plan, level, scene_path)?;
        let contributions = prepared.contributions(&sc_text, scene_path)?;
        let label = format!("{} {level}", plan.parameter.name());
        let mut outcome = solve_prepared(
            &prepared,
            contributions,
            scene_path,
            &label,
            progress,
            opts.interrupt.clone(),
        )?;
        if let Some(e) = &outcome.failure {
            outcome.summary.error = Some(format!("{label}: {e}"));
        }
        let x = outcome.state.geometry(&prepared.problem);
        let est = match (&previous, &outcome.failure) {
            (Some(p), None) => {
                let fine = Fine {
                    level,
                    mesh: &prepared.problem.mesh,
                    x: &x,
                    points: &outcome.summary.points,
                };
                Some(estimate(p, &fine, plan.parameter, plan.assumed)?)
            }
            _ => None,
        };
        levels.push(record(&outcome.summary, level, est.clone()));
        note_level(
            progress,
            &plan,
            level,
            est.as_ref(),
            outcome.summary.wall_time_s,
        );
        let met = est.as_ref().is_some_and(|e| e.error <= plan.target);
        if met || level == plan.max_level || outcome.failure.is_some() {
            outcome.summary.accuracy = Some(AccuracyReport {
                target: plan.target,
                met,
                parameter: plan.parameter,
                chosen_level: level,
                estimated_error: est.as_ref().map(|e| e.error),
                assumed_order: plan.assumed,
                max_level: plan.max_level,
                levels,
                total_wall_time_s: t_all.elapsed().as_secs_f64(),
                method: METHOD.into(),
            });
            return finish(
                staging,
                &prepared,
                &sc,
                outcome,
                Some((plan.parameter, level)),
            );
        }
        let Outcome { summary, .. } = outcome;
        previous = Some(Solved {
            level,
            prepared,
            x,
            points: summary.points,
            estimate: est,
        });
    }
    unreachable!("the loop returns at max_level")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_observed_order_of_a_power_law_is_recovered() {
        for p in [1.0, 2.0, 3.3] {
            let h = [1.0, 0.5, 1.0 / 3.0];
            let q = h.map(|h: f64| 7.0 + 0.3 * h.powf(p));
            let (po, q_inf, e) = extrapolate(h, q);
            assert!((po.unwrap() - p).abs() < 1e-9, "{po:?} {p}");
            assert!((q_inf - 7.0).abs() < 1e-12);
            assert!((e - 0.3 * h[2].powf(p)).abs() < 1e-12);
        }
        // non-monotone: no order
        assert_eq!(extrapolate([1.0, 0.5, 0.25], [1.0, 2.0, 1.5]).0, None);
        // differences that do not fall: no order
        assert_eq!(observed_order([1.0, 0.5, 0.25], 1.0, 1.0), None);
    }

    #[test]
    fn the_block_stops_at_the_first_refinement() {
        // homogeneous exact solution: both levels are exact, the estimate is round-off
        let dir = std::env::temp_dir().join(format!("mamma-accuracy-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let base = mamma_scene::Preset::Block.text();
        let scene = dir.join("block.toml");
        std::fs::write(
            &scene,
            format!("{base}\n[output]\nvtu = false\n\n[accuracy]\ntarget = 1e-6\n"),
        )
        .unwrap();
        let opts = RunOptions::new(dir.join("out"));
        let s = crate::run::run_scene(&scene, &opts, &crate::Silent)
            .unwrap()
            .summary;
        let a = s.accuracy.unwrap();
        assert!(a.met, "{a:?}");
        assert_eq!(a.parameter, LevelParameter::Refine);
        assert_eq!(a.chosen_level, 1);
        assert_eq!(a.levels.len(), 2);
        // the two levels differ by the contact penetration only (tolerance 1e-8 m)
        assert!(a.estimated_error.unwrap() < 1e-7, "{a:?}");
        let text = std::fs::read_to_string(dir.join("out/summary.json")).unwrap();
        assert!(text.contains("\"accuracy\""));
        assert!(text.contains("\"peak_memory_bytes\""));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
