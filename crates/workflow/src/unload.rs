//! Scenes whose mesh is loaded (`[mesh] state = "loaded"`): the shape as imaged under the
//! scene's own gravity, tractions and supports. `mamma unload SCENE --out DIR` recovers the
//! stress-free reference ([`unload_scene`]); `mamma run` on such a scene unloads first and then
//! solves forward from the reference ([`unload_prepared`]).
//!
//! Output directory of `mamma unload` (written atomically, like `mamma run`'s):
//!
//! * `reference.mesh.json`: the recovered reference as a mamma mesh file (the last reference
//!   reached when the unloading fails), which any scene can start from
//!   (`[mesh] file = "DIR/reference.mesh.json"`);
//! * `summary.json`: [`UnloadSummary`] (status, method, iterations, residual, the forward
//!   check's geometry error, times).
//!
//! A loaded scene has no plates (the scene layer rejects them): the unloading takes gravity,
//! tractions and the boundary conditions; a compression starts from the written reference.

use crate::error::WorkflowError;
use crate::run::read_scene;
use crate::summary::RunStatus;
use mamma_hermite::{Mesh, write_mesh_file};
use mamma_io::{Staging, write_json_atomic};
use mamma_mechanics::Solver;
use mamma_scene::{MeshState, Prepared, Scene, SceneError, find_line};
use mamma_unload::{
    LoadedBody, Method, UnloadError, UnloadFailure, UnloadReport, Unloaded, compare_geometries,
};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// File name of the recovered reference in an output directory.
pub const REFERENCE_MESH_FILE: &str = "reference.mesh.json";

/// A loaded scene unloaded: the scene's problem on the recovered reference.
pub struct UnloadedScene {
    /// The scene prepared on the reference (same loads, supports and settings).
    pub prepared: Prepared,
    /// The loaded (imaged) geometry coefficients \[m\].
    pub loaded: Vec<Vector3<f64>>,
    /// The unloading's result.
    pub unloaded: Unloaded,
}

/// Why [`unload_prepared`] stopped.
#[derive(Debug)]
pub enum UnloadStop {
    /// Bad input (a body without support, ...) or a reference the problem cannot be built on.
    Input(WorkflowError),
    /// The unloading failed: the error, the last reference reached and the history.
    Failed(Box<UnloadFailure>),
}

impl From<UnloadStop> for WorkflowError {
    fn from(s: UnloadStop) -> Self {
        match s {
            UnloadStop::Input(e) => e,
            UnloadStop::Failed(f) => WorkflowError::Unload {
                error: f.error,
                out: None,
            },
        }
    }
}

/// Unload a scene prepared on its loaded mesh with the scene's `[unload]` settings (default the
/// inverse formulation). A body the loads cannot be equilibrated on (no support, free rigid
/// motions along the load) is a [`SceneError`] at `[mesh] state`.
pub fn unload_prepared(
    prepared: Prepared,
    text: &str,
    path: &Path,
) -> Result<UnloadedScene, UnloadStop> {
    let Prepared { scene, problem } = prepared;
    let loaded = problem.mesh.geometry().to_vec();
    let at_state = |e: UnloadError| SceneError {
        file: path.to_path_buf(),
        line: find_line(text, "state"),
        message: format!("[mesh] state = \"loaded\": {e}"),
    };
    let body = LoadedBody::new(problem).map_err(|e| UnloadStop::Input(at_state(e).into()))?;
    let settings = scene.unload.clone().unwrap_or_default();
    let unloaded = settings.unload(&body).map_err(UnloadStop::Failed)?;
    let problem = body
        .on_reference(unloaded.reference.clone())
        .map_err(|e| UnloadStop::Input(WorkflowError::Mechanics(e)))?;
    Ok(UnloadedScene {
        prepared: Prepared { scene, problem },
        loaded,
        unloaded,
    })
}

/// What the residual of an unloading measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ResidualUnit {
    /// The inverse formulation's equilibrium residual over the free dofs \[N\].
    #[serde(rename = "N")]
    Newton,
    /// The fixed point's largest distance of the forward image to the loaded shape \[m\].
    #[serde(rename = "m")]
    Metre,
}

impl ResidualUnit {
    /// The unit's symbol.
    pub fn symbol(self) -> &'static str {
        match self {
            ResidualUnit::Newton => "N",
            ResidualUnit::Metre => "m",
        }
    }
}

/// `summary.json` of `mamma unload` (SI units).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UnloadSummary {
    /// The scene file.
    pub scene: PathBuf,
    /// Converged, or failed (the reference file is then the last reference reached).
    pub status: RunStatus,
    /// The method.
    pub method: Method,
    /// Newton iterations in total (inverse formulation) or outer iterations (fixed point).
    pub iterations: usize,
    /// Accepted load steps (inverse formulation).
    pub load_steps: usize,
    /// The last residual, in `residual_unit`.
    pub residual: f64,
    /// What `residual` measures.
    pub residual_unit: ResidualUnit,
    /// The forward check: the scene's loads solved from the recovered reference; the largest
    /// distance of a node of that solution from the imaged node \[m\] (absent when failed).
    pub geometry_error_m: Option<f64>,
    /// The same at the sample points of every element \[m\].
    pub geometry_error_points_m: Option<f64>,
    /// Volume of the reference over that of the imaged shape, minus 1.
    pub volume_change: Option<f64>,
    /// Time of the unloading \[s\].
    pub unload_time_s: f64,
    /// Time of the forward check \[s\].
    pub forward_time_s: f64,
    /// Newton iterations of the forward check.
    pub forward_iterations: usize,
    /// Free unknowns of one linear system of the unloading.
    pub free_unknowns: usize,
    /// The error of a failed unloading.
    pub error: Option<String>,
}

impl UnloadSummary {
    fn new(scene: &Path, report: &UnloadReport) -> Self {
        let (residual, residual_unit) = match report.method {
            Method::Inverse => (
                report
                    .newton
                    .last()
                    .map_or(f64::NAN, |r| r.residual_displacement),
                ResidualUnit::Newton,
            ),
            Method::FixedPoint => (
                report.fixed_point.last().map_or(f64::NAN, |i| i.distance),
                ResidualUnit::Metre,
            ),
        };
        Self {
            scene: scene.to_path_buf(),
            status: RunStatus::Converged,
            method: report.method,
            iterations: report.iterations,
            load_steps: report.load_steps,
            residual,
            residual_unit,
            geometry_error_m: None,
            geometry_error_points_m: None,
            volume_change: None,
            unload_time_s: report.wall_time_s,
            forward_time_s: 0.0,
            forward_iterations: 0,
            free_unknowns: report.free_unknowns,
            error: None,
        }
    }
}

/// Options of `mamma unload`.
#[derive(Clone, Debug, Default)]
pub struct UnloadOptions {
    /// Output directory.
    pub out: PathBuf,
    /// Replace an existing output directory.
    pub force: bool,
    /// Worker threads (0 = the scene's `[solver] threads`).
    pub threads: usize,
}

impl UnloadOptions {
    /// Write to `out`, nothing else changed.
    pub fn new(out: impl Into<PathBuf>) -> Self {
        Self {
            out: out.into(),
            ..Self::default()
        }
    }
}

/// `mamma unload SCENE --out DIR`: unload the scene's loaded mesh, check the reference by
/// solving the loads forward from it, and write `DIR/reference.mesh.json` and
/// `DIR/summary.json`. A failed unloading writes the directory too (status `failed`, the last
/// reference reached) and returns [`WorkflowError::Unload`] naming it.
pub fn unload_scene(
    scene_path: &Path,
    opts: &UnloadOptions,
) -> Result<UnloadSummary, WorkflowError> {
    let (text, mut scene) = read_scene(scene_path)?;
    require_loaded(&scene, &text, scene_path)?;
    if opts.threads > 0 {
        scene.solver.threads = opts.threads;
    }
    let prepared = scene.prepare(&text, scene_path)?;
    let staging = Staging::new(&opts.out, opts.force)?;
    match unload_prepared(prepared, &text, scene_path) {
        Ok(u) => {
            let mut summary = UnloadSummary::new(scene_path, &u.unloaded.report);
            forward_check(&u, &mut summary)?;
            write_mesh_file(&u.unloaded.reference, staging.dir.join(REFERENCE_MESH_FILE))?;
            write_json_atomic(&staging.dir.join("summary.json"), &summary)?;
            staging.commit()?;
            Ok(summary)
        }
        Err(UnloadStop::Failed(f)) => {
            let UnloadFailure {
                error,
                last,
                report,
            } = *f;
            let mut summary = UnloadSummary::new(scene_path, &report);
            summary.status = RunStatus::Failed;
            summary.error = Some(error.to_string());
            write_mesh_file(&last, staging.dir.join(REFERENCE_MESH_FILE))?;
            write_json_atomic(&staging.dir.join("summary.json"), &summary)?;
            let out = staging.commit()?;
            Err(WorkflowError::Unload {
                error,
                out: Some(out),
            })
        }
        Err(stop) => Err(stop.into()),
    }
}

/// A scene whose mesh is not declared loaded is an error at its `[mesh]` source line.
pub fn require_loaded(scene: &Scene, text: &str, path: &Path) -> Result<(), WorkflowError> {
    if scene.mesh.state == MeshState::Loaded {
        return Ok(());
    }
    Err(SceneError {
        file: path.to_path_buf(),
        line: find_line(text, "generator").or_else(|| find_line(text, "file")),
        message: "[mesh] unloading needs a loaded mesh: set state = \"loaded\"".into(),
    }
    .into())
}

/// Unload a scene prepared on its loaded mesh and check the reference forward (the scene's
/// loads solved from it, [`UnloadSummary::geometry_error_m`]): nothing is written. A failed
/// unloading is [`WorkflowError::Unload`] without an output directory.
pub fn unload_and_check(
    prepared: Prepared,
    text: &str,
    path: &Path,
) -> Result<(UnloadedScene, UnloadSummary), WorkflowError> {
    let u = unload_prepared(prepared, text, path)?;
    let mut summary = UnloadSummary::new(path, &u.unloaded.report);
    forward_check(&u, &mut summary)?;
    Ok((u, summary))
}

/// Solve the scene's loads (no plates) forward from the recovered reference and measure how far
/// the solution is from the imaged shape.
fn forward_check(u: &UnloadedScene, summary: &mut UnloadSummary) -> Result<(), WorkflowError> {
    let problem = &u.prepared.problem;
    let t0 = Instant::now();
    let mut solver = Solver::new(problem, Vec::new()).map_err(WorkflowError::Setup)?;
    let sol = solver
        .solve(&mut |_| {})
        .map_err(|f| WorkflowError::Mechanics(f.error))?;
    summary.forward_time_s = t0.elapsed().as_secs_f64();
    summary.forward_iterations = sol.report.newton_iterations;
    let solved = sol.state.geometry(problem);
    let q = problem.quadrature();
    let d = compare_geometries(&problem.mesh, &u.loaded, &solved, None, q)?;
    let v = compare_geometries(&problem.mesh, &u.loaded, problem.mesh.geometry(), None, q)?;
    summary.geometry_error_m = Some(d.max_node_distance);
    summary.geometry_error_points_m = Some(d.max_point_distance);
    summary.volume_change = Some(v.relative_volume_change());
    Ok(())
}

/// A scene whose mesh was unloaded, as its `state.json` records it: the reference written as
/// [`REFERENCE_MESH_FILE`] in `dir` and the scene pointing at it (`[mesh] file`, reference).
pub fn scene_on_written_reference(
    scene: &Scene,
    reference: &Mesh,
    dir: &Path,
) -> Result<Scene, WorkflowError> {
    write_mesh_file(reference, dir.join(REFERENCE_MESH_FILE))?;
    let mut s = scene.clone();
    s.mesh = mamma_scene::MeshSection::file(REFERENCE_MESH_FILE);
    s.unload = None;
    Ok(s)
}
