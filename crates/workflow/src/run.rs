//! `mamma run`: solve a scene and write its results.
//!
//! Output directory (written atomically: everything goes into a hidden sibling directory that is
//! renamed into place at the end; an existing result is replaced only with `force`):
//!
//! * `summary.json`: status, dofs, load steps, Newton iterations, wall time, V/V0, plate forces,
//!   reactions, tracked points (SI units);
//! * `state.json`: the scene and the solved state, readable by `mamma mammogram|track|compare`;
//! * `result.vtu`: the deformed Hermite elements sampled into linear cells, with displacement, J,
//!   Cauchy stress, pressure and contact pressure; `reference.vtu` the undeformed body, one
//!   `step_NNN.vtu` per `[solver] must_points` load factor and `result.pvd` them all as a
//!   series;
//! * `reference.mesh.json` (a mesh from a file or unloaded, or `[output] mesh = true`): the
//!   reference solved from, as a mamma mesh file (`state.json`'s scene reads it); and
//!   `deformed.mesh.json` (`[output] mesh = true`) the solved shape.
//!
//! A failed solve still writes the directory, with `status = "failed"`, the error, and the last
//! converged state, and returns [`WorkflowError::SolveFailed`].

use crate::error::WorkflowError;
use crate::output::{SolvedState, write_result};
use crate::progress::Progress;
use crate::summary::{RunStatus, Summary, add_solve_report, peak_memory_bytes, summarise};
use crate::unload::{REFERENCE_MESH_FILE, scene_on_written_reference, unload_prepared};
use mamma_hermite::write_mesh_file;
use mamma_io::Staging;
use mamma_mechanics::{Contribution, MechanicsError, Solver, State};
use mamma_scene::{MeshSource, MeshState, Prepared, Scene, SceneError};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// File name of the solved shape as a mesh file (`[output] mesh = true`).
pub const DEFORMED_MESH_FILE: &str = "deformed.mesh.json";

/// Options of `mamma run`.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Output directory.
    pub out: PathBuf,
    /// Replace an existing result.
    pub force: bool,
    /// Worker threads (0 = the scene's `[solver] threads`, whose default 0 is all cores).
    pub threads: usize,
    /// Set to stop the solve at the next iteration (Ctrl-C); the last converged state is kept.
    pub interrupt: Option<Arc<AtomicBool>>,
    /// Accuracy-targeted mode with this target \[m\], replacing the scene's `[accuracy] target`
    /// (see [`crate::accuracy`]).
    pub accuracy: Option<f64>,
}

impl RunOptions {
    /// Write to `out`, nothing else changed.
    pub fn new(out: impl Into<PathBuf>) -> Self {
        Self {
            out: out.into(),
            ..Self::default()
        }
    }
}

/// What [`run_scene`] did.
#[derive(Clone, Debug)]
pub struct RunReport {
    /// The contents of `summary.json`.
    pub summary: Summary,
    /// The output directory written.
    pub out: PathBuf,
}

/// A solve of a prepared scene and its summary.
pub struct Outcome<'p> {
    /// The solver (its contributions hold the contact state of the solution).
    pub solver: Solver<'p>,
    /// The solution, or the last converged state of a failed solve.
    pub state: State,
    /// Its summary, with the solve's history.
    pub summary: Summary,
    /// Why the solve failed, if it did.
    pub failure: Option<MechanicsError>,
    /// The converged states at the scene's `[solver] must_points` (those reached, for a failed
    /// solve), in load order.
    pub checkpoints: Vec<State>,
}

/// Solve a prepared scene with `contributions` (from [`Prepared::contributions`]) and summarise
/// the solution (or the last converged state of a failed solve: `status = "failed"`).
/// `scene_path` is written into the summary; `label` names the solve for `progress`.
pub fn solve_prepared<'p>(
    prepared: &'p Prepared,
    contributions: Vec<Box<dyn Contribution>>,
    scene_path: &Path,
    label: &str,
    progress: &dyn Progress,
    interrupt: Option<Arc<AtomicBool>>,
) -> Result<Outcome<'p>, WorkflowError> {
    let mut solver = Solver::new(&prepared.problem, contributions).map_err(WorkflowError::Setup)?;
    if let Some(flag) = interrupt {
        solver.set_interrupt(flag);
    }
    let mut observer = progress.solve(label);
    let t0 = Instant::now();
    let result = solver.solve(&mut *observer);
    let wall = t0.elapsed().as_secs_f64();
    let (state, report, failure, checkpoints) = match result {
        Ok(sol) => (sol.state, sol.report, None, sol.checkpoints),
        Err(f) => (f.last_converged, f.report, Some(f.error), f.checkpoints),
    };
    let mut summary = summarise(prepared, &mut solver, &state, scene_path)?;
    add_solve_report(&mut summary, &report, wall);
    if let Some(e) = &failure {
        summary.status = RunStatus::Failed;
        summary.error = Some(e.to_string());
    }
    Ok(Outcome {
        solver,
        state,
        summary,
        failure,
        checkpoints,
    })
}

/// Read a scene file: its text (kept for the line numbers of later errors) and the parsed scene.
pub fn read_scene(path: &Path) -> Result<(String, Scene), SceneError> {
    let text = std::fs::read_to_string(path).map_err(|e| SceneError {
        file: path.to_path_buf(),
        line: None,
        message: format!("cannot read the scene file: {e}"),
    })?;
    let scene = Scene::from_str_at(&text, path)?;
    Ok((text, scene))
}

/// `mamma run SCENE --out DIR [--accuracy TARGET]`: solve the scene file and write its output
/// directory. With a target (in `opts` or the scene's `[accuracy]`), the accuracy-targeted mode
/// of [`crate::accuracy`] picks the mesh level.
///
/// ```no_run
/// use mamma_workflow::{RunOptions, Silent, run_scene};
/// let report = run_scene("examples/scenes/block.toml".as_ref(), &RunOptions::new("out/block"), &Silent)?;
/// println!("plate force {:.6} N", report.summary.plates[0].normal_force);
/// # Ok::<(), mamma_workflow::WorkflowError>(())
/// ```
pub fn run_scene(
    scene_path: &Path,
    opts: &RunOptions,
    progress: &dyn Progress,
) -> Result<RunReport, WorkflowError> {
    let (text, mut scene) = read_scene(scene_path)?;
    if opts.threads > 0 {
        scene.solver.threads = opts.threads;
    }
    if let Some(spec) = mamma_scene::accuracy::requested(&scene, opts.accuracy) {
        return crate::accuracy::run_accuracy(scene_path, &text, scene, spec, opts, progress);
    }
    let mut prepared = scene.clone().prepare(&text, scene_path)?;
    if prepared.scene.mesh.state == MeshState::Loaded {
        prepared = unload_prepared(prepared, &text, scene_path)?.prepared;
    }
    let contributions = prepared.contributions(&text, scene_path)?;
    let staging = Staging::new(&opts.out, opts.force)?;
    let outcome = solve_prepared(
        &prepared,
        contributions,
        scene_path,
        "solve",
        progress,
        opts.interrupt.clone(),
    )
    .map_err(|e| match e {
        // the solver could not be set up (an under-constrained scene): a scene problem
        WorkflowError::Setup(error) => WorkflowError::Scene(SceneError {
            file: scene_path.to_path_buf(),
            line: None,
            message: error.to_string(),
        }),
        e => e,
    })?;
    finish(staging, &prepared, &scene, outcome, None)
}

/// The mesh files of a solve in `dir` (`[output] mesh`, or a mesh from a file or unloaded, whose
/// reference `state.json` then points at) and the scene `state.json` records.
fn write_mesh_files(
    dir: &Path,
    prepared: &Prepared,
    scene: &Scene,
    state: &State,
) -> Result<Scene, WorkflowError> {
    let mesh = &prepared.problem.mesh;
    if scene.output.mesh {
        let deformed = mesh.with_geometry(state.geometry(&prepared.problem))?;
        write_mesh_file(&deformed, dir.join(DEFORMED_MESH_FILE))?;
    }
    let from_file = matches!(scene.mesh.source, MeshSource::File(_));
    if from_file || scene.mesh.state == MeshState::Loaded {
        return scene_on_written_reference(scene, mesh, dir);
    }
    if scene.output.mesh {
        write_mesh_file(mesh, dir.join(REFERENCE_MESH_FILE))?;
    }
    Ok(scene.clone())
}

/// Write a solve's output directory and commit it; a failed solve becomes
/// [`WorkflowError::SolveFailed`] (after the directory is in place).
pub(crate) fn finish(
    staging: Staging,
    prepared: &Prepared,
    scene: &Scene,
    outcome: Outcome<'_>,
    level: Option<(crate::accuracy::LevelParameter, usize)>,
) -> Result<RunReport, WorkflowError> {
    let Outcome {
        solver,
        state,
        mut summary,
        failure,
        checkpoints,
    } = outcome;
    summary.peak_memory_bytes = peak_memory_bytes();
    let scene = &write_mesh_files(&staging.dir, prepared, scene, &state)?;
    let solved = SolvedState {
        state: &state,
        contributions: solver.contributions(),
        checkpoints: &checkpoints,
    };
    write_result(&staging.dir, prepared, scene, &solved, &summary)?;
    let out = staging.commit()?;
    match failure {
        Some(error) => Err(WorkflowError::SolveFailed {
            level,
            error,
            load_factor: state.load_factor,
            out,
        }),
        None => Ok(RunReport { summary, out }),
    }
}
