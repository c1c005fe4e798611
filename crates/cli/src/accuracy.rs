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

use crate::run::{
    CliError, PointSummary, RunOptions, Staging, Summary, mirrors_of, peak_memory_bytes,
    solve_prepared, summarise, write_result,
};
use crate::scene::{Prepared, Scene, SceneError, find_line};
use mamma_hermite::{BoundaryFace, Mesh, MeshSpec};
use mamma_tracking::{Configuration, SkinSurface, SurfaceComparison};
use nalgebra::Vector3;
use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

/// Assumed convergence order of the estimate when the scene gives none.
pub const DEFAULT_ORDER: f64 = 1.0;
/// Highest phantom `level` tried when the scene gives no `max_level`.
pub const DEFAULT_MAX_LEVEL: usize = 4;
/// Highest `refine` tried when the scene gives no `max_level`.
pub const DEFAULT_MAX_REFINE: usize = 3;
/// Smallest order used by the estimate (observed orders below it are raised to it).
pub const MIN_ORDER: f64 = 0.5;
/// Sub-quads per face edge of the skin sample points.
pub const SAMPLE_SUBDIVISIONS: usize = 4;
/// Sub-quads per face edge of the triangulation that starts the closest-point searches.
pub const SURFACE_SUBDIVISIONS: usize = 8;

/// `[accuracy]` of a scene: the accuracy-targeted mode.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AccuracySpec {
    /// Target error \[m\] (tracked-point positions and skin RMS).
    pub target: f64,
    /// Highest level (phantom `level`, or `refine`) to try. Default 4 (level) or 3 (refine).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_level: Option<usize>,
    /// Assumed convergence order `p` of the Richardson estimate. Default 1.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub order: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AccuracyTable {
    target: f64,
    #[serde(default)]
    max_level: Option<usize>,
    #[serde(default)]
    order: Option<f64>,
}

impl<'de> Deserialize<'de> for AccuracySpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = AccuracySpec;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(
                    "a target error in metres (`accuracy = 1e-4`) or a table `[accuracy]` with \
                     `target`, `max_level`, `order`",
                )
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<AccuracySpec, E> {
                Ok(AccuracySpec {
                    target: v,
                    max_level: None,
                    order: None,
                })
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<AccuracySpec, E> {
                self.visit_f64(v as f64)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<AccuracySpec, E> {
                self.visit_f64(v as f64)
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<AccuracySpec, A::Error> {
                let t = AccuracyTable::deserialize(de::value::MapAccessDeserializer::new(map))?;
                Ok(AccuracySpec {
                    target: t.target,
                    max_level: t.max_level,
                    order: t.order,
                })
            }
        }
        d.deserialize_any(V)
    }
}

/// Parse a length for `--accuracy`: metres (`1e-4`, `1e-4m`) or with a unit (`0.1mm`, `100um`,
/// `0.01cm`).
pub fn parse_length(s: &str) -> Result<f64, String> {
    let t = s.trim();
    let (num, scale) = [
        ("mm", 1e-3),
        ("um", 1e-6),
        ("µm", 1e-6),
        ("cm", 1e-2),
        ("m", 1.0),
    ]
    .iter()
    .find_map(|(u, k)| t.strip_suffix(u).map(|n| (n.trim(), *k)))
    .unwrap_or((t, 1.0));
    let v: f64 = num
        .parse()
        .map_err(|_| format!("`{s}`: expected a length such as 1e-4 (m), 0.1mm or 100um"))?;
    let v = v * scale;
    if !(v.is_finite() && v > 0.0) {
        return Err(format!("`{s}`: the target must be finite and > 0"));
    }
    Ok(v)
}

/// The accuracy request of a run: the scene's `[accuracy]`, with its target replaced by the
/// command line's when given.
pub fn requested(scene: &Scene, cli_target: Option<f64>) -> Option<AccuracySpec> {
    match (cli_target, &scene.accuracy) {
        (Some(target), Some(s)) => Some(AccuracySpec {
            target,
            ..s.clone()
        }),
        (Some(target), None) => Some(AccuracySpec {
            target,
            max_level: None,
            order: None,
        }),
        (None, s) => s.clone(),
    }
}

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
    if mesh.face_sets().contains_key("skin") {
        vec!["skin".to_string()]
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
) -> Result<SurfaceComparison, CliError> {
    let err = |e: mamma_tracking::TrackingError| CliError::Output(e.to_string());
    let names = comparison_faces(mesh);
    let refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    let config = Configuration::new(mesh, x)
        .and_then(|c| c.with_mirrors(mirrors_of(mesh)))
        .map_err(err)?;
    let skin = SkinSurface::new(config, &refs, SURFACE_SUBDIVISIONS).map_err(err)?;
    skin.compare(points).map_err(err)
}

/// A named distance \[m\].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NamedDistance {
    /// Tracked point.
    pub name: String,
    /// Distance \[m\].
    pub distance: f64,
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
    /// "assumed" or "observed".
    pub order_source: String,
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
    /// "converged" or "failed".
    pub status: String,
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
        Some(Some(p)) if p < assumed => (p.max(MIN_ORDER), "observed"),
        Some(None) => (MIN_ORDER, "observed"),
        _ => (assumed, "assumed"),
    };
    let factor = richardson_factor(ratio, order);
    Ingredient {
        difference,
        observed_order: observed.flatten(),
        order,
        order_source: source.into(),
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
) -> Result<Estimate, CliError> {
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
        status: summary.status.clone(),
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

/// `mamma run` in the accuracy-targeted mode (called by [`crate::run::run_with_accuracy`]).
pub fn run_accuracy(
    scene_path: &Path,
    text: &str,
    scene: Scene,
    spec: AccuracySpec,
    opts: &RunOptions,
) -> Result<Summary, CliError> {
    let t_all = Instant::now();
    let at = |key: &str, message: String| {
        CliError::Scene(SceneError {
            file: scene_path.to_path_buf(),
            line: find_line(text, key),
            message,
        })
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
    let (parameter, start) = LevelParameter::of(&scene.mesh);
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
    // validate the scene as written (errors with its lines) before anything is solved
    let mut base = scene.clone();
    base.accuracy = None;
    let first = base.clone().prepare(text, scene_path)?;
    let staging = Staging::new(&opts.out, opts.force)?;
    let mut levels: Vec<LevelRecord> = Vec::new();
    let mut previous: Option<Solved> = None;
    let mut first = Some(first);
    for level in start..=max_level {
        let mut sc = base.clone();
        sc.mesh = parameter.apply(&base.mesh, level);
        let sc_text = toml::to_string(&sc).map_err(|e| CliError::Output(e.to_string()))?;
        let prepared = match first.take() {
            Some(p) => p,
            None => sc.clone().prepare(&sc_text, scene_path)?,
        };
        let contributions = prepared.contributions(&sc_text, scene_path)?;
        let t0 = Instant::now();
        let (mut solver, result) = solve_prepared(
            &prepared,
            contributions,
            opts.quiet,
            &format!("{} {level}", parameter.name()),
            opts.interrupt.clone(),
        )?;
        let wall = t0.elapsed().as_secs_f64();
        let (state, report, failure) = match result {
            Ok(sol) => (sol.state, sol.report, None),
            Err(f) => (f.last_converged, f.report, Some(f.error.to_string())),
        };
        let mut summary = summarise(&prepared, &mut solver, &state, scene_path)?;
        crate::run::add_solve_report(&mut summary, &report, wall);
        if let Some(e) = &failure {
            summary.status = "failed".into();
            summary.error = Some(format!("{} {level}: {e}", parameter.name()));
        }
        let x = state.geometry(&prepared.problem);
        let est = match (&previous, &failure) {
            (Some(p), None) => {
                let fine = Fine {
                    level,
                    mesh: &prepared.problem.mesh,
                    x: &x,
                    points: &summary.points,
                };
                Some(estimate(p, &fine, parameter, assumed)?)
            }
            _ => None,
        };
        levels.push(record(&summary, level, est.clone()));
        let met = est.as_ref().is_some_and(|e| e.error <= spec.target);
        if !opts.quiet {
            match &est {
                Some(e) => eprintln!(
                    "accuracy: {} {level}: estimated error {:.4} mm (target {:.4} mm){}",
                    parameter.name(),
                    e.error * 1e3,
                    spec.target * 1e3,
                    if met { ": met" } else { "" }
                ),
                None => eprintln!(
                    "accuracy: {} {level} solved in {wall:.1} s",
                    parameter.name()
                ),
            }
        }
        if met || level == max_level || failure.is_some() {
            summary.accuracy = Some(AccuracyReport {
                target: spec.target,
                met,
                parameter,
                chosen_level: level,
                estimated_error: est.as_ref().map(|e| e.error),
                assumed_order: assumed,
                max_level,
                levels,
                total_wall_time_s: t_all.elapsed().as_secs_f64(),
                method: METHOD.into(),
            });
            summary.peak_memory_bytes = peak_memory_bytes();
            write_result(
                &staging.dir,
                &prepared,
                &sc,
                &state,
                solver.contributions(),
                &summary,
            )?;
            let out = staging.commit()?;
            if let Some(e) = failure {
                return Err(CliError::Solve(format!(
                    "{} {level}: {e}; the last converged state (load factor {:.4}) is in {}",
                    parameter.name(),
                    state.load_factor,
                    out.display()
                )));
            }
            return Ok(summary);
        }
        drop(solver);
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
    fn lengths_parse_with_units() {
        assert_eq!(parse_length("1e-4").unwrap(), 1e-4);
        assert!((parse_length("0.1mm").unwrap() - 1e-4).abs() < 1e-18);
        assert!((parse_length("100um").unwrap() - 1e-4).abs() < 1e-18);
        assert_eq!(parse_length("0.002 m").unwrap(), 0.002);
        assert!(parse_length("-1mm").is_err());
        assert!(parse_length("abc").is_err());
        assert!(parse_length("0").is_err());
    }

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
    fn the_scene_accepts_both_forms() {
        let base = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes/block.toml"),
        )
        .unwrap();
        let p = Path::new("block.toml");
        let short = format!("accuracy = 2e-4\n{base}");
        let s = Scene::from_str_at(&short, p).unwrap();
        assert_eq!(s.accuracy.as_ref().unwrap().target, 2e-4);
        let table = format!("{base}\n[accuracy]\ntarget = 1e-4\nmax_level = 2\norder = 3.0\n");
        let s = Scene::from_str_at(&table, p).unwrap();
        let a = s.accuracy.clone().unwrap();
        assert_eq!((a.target, a.max_level, a.order), (1e-4, Some(2), Some(3.0)));
        // round trip through TOML (state.json keeps the scene)
        let again = Scene::from_str_at(&toml::to_string(&s).unwrap(), p).unwrap();
        assert_eq!(again, s);
        // the command line replaces the target only
        assert_eq!(requested(&s, Some(5e-3)).unwrap().max_level, Some(2));
        let bad = format!("{base}\n[accuracy]\ntarget = 1e-4\ntarg = 2\n");
        let e = Scene::from_str_at(&bad, p).unwrap_err();
        assert!(e.message.contains("targ"), "{e}");
    }

    #[test]
    fn the_block_stops_at_the_first_refinement() {
        // homogeneous exact solution: both levels are exact, the estimate is round-off
        let dir = std::env::temp_dir().join(format!("mamma-accuracy-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let base = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes/block.toml"),
        )
        .unwrap();
        let scene = dir.join("block.toml");
        std::fs::write(
            &scene,
            format!("{base}\n[output]\nvtu = false\n\n[accuracy]\ntarget = 1e-6\n"),
        )
        .unwrap();
        let opts = RunOptions {
            out: dir.join("out"),
            force: false,
            quiet: true,
            threads: 0,
            interrupt: None,
        };
        let s = crate::run::run(&scene, &opts).unwrap();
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
