//! `mamma run`: solve a scene and write its results.
//!
//! Output directory (written atomically: everything goes into a hidden sibling directory that is
//! renamed into place at the end; an existing result is replaced only with `--force`):
//!
//! * `summary.json`: status, dofs, load steps, Newton iterations, wall time, V/V0, plate forces,
//!   reactions, tracked points (SI units);
//! * `state.json`: the scene and the solved state, readable by `mamma mammogram|track|compare`;
//! * `result.vtu`: the deformed Hermite elements sampled into linear cells, with displacement, J,
//!   Cauchy stress, pressure and contact pressure; `reference.vtu` the undeformed body and
//!   `result.pvd` the two as a series.
//!
//! A failed solve still writes the directory, with `status = "failed"`, the error, and the last
//! converged state.

use crate::scene::{Prepared, Scene, SceneError};
use crate::vtu::{SampledMesh, sample_mesh, write_pvd, write_vtu};
use mamma_contact::ContactSet;
use mamma_hermite::LocalFace;
use mamma_mechanics::{
    Contribution, ContributionContext, DofLayout, Solution, Solver, SolverEvent, State,
};
use mamma_tracking::{Configuration, InverseMap, Mirror, map_point};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// Errors of the command line.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// A scene file problem.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The solve failed (the output directory holds the last converged state).
    #[error("the solve failed: {0}")]
    Solve(String),
    /// An output problem.
    #[error("{0}")]
    Output(String),
    /// An input problem (state file, point cloud...).
    #[error("{0}")]
    Input(String),
}

/// Options of `mamma run`.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Output directory.
    pub out: PathBuf,
    /// Replace an existing result.
    pub force: bool,
    /// No progress output.
    pub quiet: bool,
    /// Worker threads (0 = all cores).
    pub threads: usize,
    /// Set to stop the solve (Ctrl-C).
    pub interrupt: Option<Arc<AtomicBool>>,
}

/// Force on a plate in the summary.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PlateSummary {
    /// Plate name.
    pub name: String,
    /// Force the body exerts on the plate \[N\].
    pub force: [f64; 3],
    /// Normal component (positive in compression) \[N\].
    pub normal_force: f64,
    /// Deformed contact area \[m^2\].
    pub contact_area: f64,
    /// Largest penetration \[m\].
    pub max_penetration: f64,
    /// Whether the penetration tolerance was met.
    pub tolerance_met: bool,
}

/// A reaction force in the summary.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ReactionSummary {
    /// Face set of the boundary condition.
    pub faces: String,
    /// Kind of condition.
    pub kind: String,
    /// Sum of the residual over the constrained node values \[N\] (the force the body exerts on
    /// the support, with the support's constraint directions only).
    pub force: [f64; 3],
}

/// A tracked point in the summary.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PointSummary {
    /// Name.
    pub name: String,
    /// Reference position \[m\].
    pub material: [f64; 3],
    /// Deformed position \[m\] (null when the point is outside the body).
    pub deformed: Option<[f64; 3]>,
}

/// `summary.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Summary {
    /// "converged" or "failed".
    pub status: String,
    /// The error of a failed run.
    pub error: Option<String>,
    /// Scene file.
    pub scene: String,
    /// Scene name.
    pub name: Option<String>,
    /// Unknowns (displacement components of all Hermite/Lagrange dofs, plus pressures).
    pub dofs: usize,
    /// Free unknowns (the size of the Newton system).
    pub free_dofs: usize,
    /// Elements.
    pub elements: usize,
    /// Accepted load steps.
    pub load_steps: usize,
    /// Newton iterations (including rejected steps).
    pub newton_iterations: usize,
    /// Cut-backs.
    pub cutbacks: usize,
    /// Load factor reached.
    pub load_factor: f64,
    /// Wall time of the solve \[s\].
    pub wall_time_s: f64,
    /// Deformed over reference volume.
    pub volume_ratio: f64,
    /// Plates.
    pub plates: Vec<PlateSummary>,
    /// Reactions of the Dirichlet conditions.
    pub reactions: Vec<ReactionSummary>,
    /// Tracked points.
    pub points: Vec<PointSummary>,
    /// Per-iteration convergence history.
    pub iterations: Vec<mamma_mechanics::IterationReport>,
    /// What the result holds with but a user should know: a plate whose penetration tolerance
    /// was not met (the augmentation stalled on the discretisation's contradictory part, see
    /// docs/contact.md; refine the mesh), load steps accepted on stagnation of the residual.
    #[serde(default)]
    pub warnings: Vec<String>,
    /// Peak resident memory of the process at the end of the run (`VmHWM` of
    /// `/proc/self/status`) \[bytes\]; null where `/proc` is not available.
    #[serde(default)]
    pub peak_memory_bytes: Option<u64>,
    /// The accuracy-targeted mode's report (`[accuracy]` / `--accuracy`, see
    /// [`crate::accuracy`]); absent in a plain run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accuracy: Option<crate::accuracy::AccuracyReport>,
}

/// Peak resident memory of this process so far (`VmHWM` in `/proc/self/status`) \[bytes\].
pub fn peak_memory_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// `state.json`: everything needed to reload a solved state.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SavedState {
    /// The scene (its mesh description rebuilds the mesh).
    pub scene: Scene,
    /// The solved unknowns.
    pub state: State,
}

/// Mirror planes of a part model, from its symmetry face sets.
pub fn mirrors_of(mesh: &mamma_hermite::Mesh) -> Vec<Mirror> {
    let mut m = Vec::new();
    for (set, axis) in [("symmetry_x", 0), ("symmetry_z", 2)] {
        if mesh.face_sets().contains_key(set)
            && let Ok(mirror) = Mirror::coordinate(axis, 0.0)
        {
            m.push(mirror);
        }
    }
    m
}

/// Deformed positions of material points (mirrored copies included), `None` outside.
pub fn track(
    mesh: &mamma_hermite::Mesh,
    x: &[Vector3<f64>],
    points: &[[f64; 3]],
) -> Result<Vec<Option<Vector3<f64>>>, CliError> {
    let mirrors = mirrors_of(mesh);
    let reference = Configuration::reference(mesh)
        .with_mirrors(mirrors.clone())
        .map_err(|e| CliError::Output(e.to_string()))?;
    let deformed = Configuration::new(mesh, x)
        .and_then(|c| c.with_mirrors(mirrors))
        .map_err(|e| CliError::Output(e.to_string()))?;
    let map = InverseMap::new(reference).map_err(|e| CliError::Output(e.to_string()))?;
    points
        .iter()
        .map(|p| {
            map_point(&map, &deformed, &Vector3::from(*p))
                .map_err(|e| CliError::Output(e.to_string()))
        })
        .collect()
}

/// Sample a solved state into a VTU grid with its fields.
pub fn state_grid(
    prepared: &Prepared,
    state: &State,
    contributions: &[Box<dyn Contribution>],
    n: usize,
) -> Result<SampledMesh, CliError> {
    let problem = &prepared.problem;
    let mesh = &problem.mesh;
    let x = state.geometry(problem);
    let (mut grid, sources) =
        sample_mesh(mesh, &x, n).map_err(|e| CliError::Output(e.to_string()))?;
    let np = sources.len();
    let mut disp = Vec::with_capacity(3 * np);
    let mut jac = Vec::with_capacity(np);
    let mut sig = Vec::with_capacity(9 * np);
    let mut pres = Vec::with_capacity(np);
    let mut contact: Vec<f64> = vec![0.0; np];
    for &(e, xi) in &sources {
        match state.evaluate(problem, e, xi) {
            Ok(pv) => {
                let u = pv.deformed - pv.reference;
                disp.extend_from_slice(&[u.x, u.y, u.z]);
                jac.push(pv.j);
                for i in 0..3 {
                    for j in 0..3 {
                        sig.push(pv.cauchy[(i, j)]);
                    }
                }
                pres.push(pv.pressure);
            }
            Err(_) => {
                let u = state.deformed_point(problem, e, xi) - mesh.point(e, xi);
                disp.extend_from_slice(&[u.x, u.y, u.z]);
                jac.push(f64::NAN);
                sig.extend_from_slice(&[f64::NAN; 9]);
                pres.push(f64::NAN);
            }
        }
    }
    // contact pressure on the contact faces
    let layout = DofLayout::new(problem).map_err(|e| CliError::Output(e.to_string()))?;
    let ctx = ContributionContext {
        problem,
        layout: &layout,
        displacement: &state.displacement,
        geometry: &x,
        load_factor: state.load_factor,
        tangent: false,
    };
    for c in contributions {
        if let Some(cs) = c.as_any().and_then(|a| a.downcast_ref::<ContactSet>()) {
            for (i, &(e, xi)) in sources.iter().enumerate() {
                for face in LocalFace::ALL {
                    if (xi[face.axis] - face.side as f64).abs() < 1e-12 {
                        let [b, cc] = face.tangent_axes();
                        if let Some(p) = cs.pressure_at(&ctx, e, face, [xi[b], xi[cc]]) {
                            contact[i] = contact[i].max(p);
                        }
                    }
                }
            }
        }
    }
    let bad = |e: crate::vtu::VtuError| CliError::Output(e.to_string());
    grid.add_point_data("displacement", 3, disp).map_err(bad)?;
    grid.add_point_data("J", 1, jac).map_err(bad)?;
    grid.add_point_data("cauchy_stress", 9, sig).map_err(bad)?;
    grid.add_point_data("pressure", 1, pres).map_err(bad)?;
    grid.add_point_data("contact_pressure", 1, contact)
        .map_err(bad)?;
    Ok(grid)
}

/// Summaries of a state.
pub fn summarise(
    prepared: &Prepared,
    solver: &mut Solver<'_>,
    state: &State,
    scene_path: &Path,
) -> Result<Summary, CliError> {
    let problem = &prepared.problem;
    let mesh = &problem.mesh;
    let x = state.geometry(problem);
    let residual = solver
        .residual_at(state)
        .map_err(|e| CliError::Output(e.to_string()))?
        .residual;
    let reactions = solver
        .reactions(&residual)
        .iter()
        .zip(&prepared.scene.boundary)
        .map(|(f, bc)| ReactionSummary {
            faces: bc.faces().to_string(),
            kind: match bc {
                mamma_mechanics::BoundaryCondition::Fixed { .. } => "fixed",
                mamma_mechanics::BoundaryCondition::Symmetry { .. } => "symmetry",
                mamma_mechanics::BoundaryCondition::Displacement { .. } => "displacement",
            }
            .into(),
            force: [f.x, f.y, f.z],
        })
        .collect();
    let layout = &solver.assembler().layout;
    let ctx = ContributionContext {
        problem,
        layout,
        displacement: &state.displacement,
        geometry: &x,
        load_factor: state.load_factor,
        tangent: false,
    };
    let mut plates = Vec::new();
    let mut warnings = Vec::new();
    for c in solver.contributions() {
        if let Some(cs) = c.as_any().and_then(|a| a.downcast_ref::<ContactSet>()) {
            for (plate, faces, depth) in cs.uncovered_penetrations(problem, &x, state.load_factor) {
                warnings.push(format!(
                    "plate {plate}: {faces} boundary face(s) that are not contact surfaces pass through it (up to {:.3} mm): add their face set to the plate's `surfaces`",
                    depth * 1e3
                ));
            }
            for r in cs.plate_reports(&ctx) {
                plates.push(PlateSummary {
                    name: r.name,
                    force: r.force,
                    normal_force: r.normal_force,
                    contact_area: r.contact_area,
                    max_penetration: r.max_penetration,
                    tolerance_met: r.tolerance_met,
                });
            }
        }
    }
    let mats: Vec<[f64; 3]> = prepared.scene.points.iter().map(|p| p.material).collect();
    let tracked = track(mesh, &x, &mats)?;
    let points = prepared
        .scene
        .points
        .iter()
        .zip(tracked)
        .map(|(p, d)| PointSummary {
            name: p.name.clone(),
            material: p.material,
            deformed: d.map(|v| [v.x, v.y, v.z]),
        })
        .collect();
    Ok(Summary {
        status: "converged".into(),
        error: None,
        scene: scene_path.display().to_string(),
        name: prepared.scene.name.clone(),
        dofs: layout.n_total(),
        free_dofs: layout.n_free,
        elements: mesh.n_elements(),
        load_steps: 0,
        newton_iterations: 0,
        cutbacks: 0,
        load_factor: state.load_factor,
        wall_time_s: 0.0,
        volume_ratio: state
            .volume_ratio(problem)
            .map_err(|e| CliError::Output(e.to_string()))?,
        warnings: plates
            .iter()
            .filter(|p| !p.tolerance_met)
            .map(|p| {
                format!(
                    "plate {}: the penetration tolerance is not met (largest penetration {:.3e} m); the augmentation stalled, refine the contact surface",
                    p.name, p.max_penetration
                )
            })
            .chain(warnings)
            .collect(),
        plates,
        reactions,
        points,
        iterations: Vec::new(),
        peak_memory_bytes: None,
        accuracy: None,
    })
}

/// Fill a [`summarise`]d summary with the solve's history: load steps, Newton iterations,
/// cut-backs, the iteration report, the wall time \[s\], and the warning for load steps accepted
/// on stagnation (residual small but no longer halving).
pub fn add_solve_report(summary: &mut Summary, report: &mamma_mechanics::SolveReport, wall: f64) {
    summary.load_steps = report.steps.len();
    summary.newton_iterations = report.newton_iterations;
    summary.cutbacks = report.cutbacks;
    summary.wall_time_s = wall;
    summary.iterations = report.iterations.clone();
    if report.stagnated_steps > 0 {
        summary.warnings.push(format!(
            "{} load step(s) accepted on stagnation: the residual stopped decreasing below the stall tolerance but above the tolerance",
            report.stagnated_steps
        ));
    }
}

/// Write a JSON file atomically.
pub fn write_json_atomic<T: Serialize>(path: &Path, value: &T) -> Result<(), CliError> {
    let text = serde_json::to_string_pretty(value).map_err(|e| CliError::Output(e.to_string()))?;
    write_atomic(path, text.as_bytes())
}

/// Write bytes atomically (temporary file in the same directory, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CliError> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let tmp = dir.join(format!(
        ".{}.tmp-{}",
        path.file_name().and_then(|s| s.to_str()).unwrap_or("out"),
        std::process::id()
    ));
    std::fs::write(&tmp, bytes)
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            CliError::Output(format!("cannot write {}: {e}", path.display()))
        })
}

/// A staging directory next to `out`, renamed onto `out` by [`Staging::commit`]. Dropped
/// without a commit (an error on the way), it removes the staging directory, so that a failed
/// command leaves neither a partial result nor a hidden `.NAME.partial-PID` directory behind.
pub struct Staging {
    /// The final directory.
    pub out: PathBuf,
    /// The directory being written.
    pub dir: PathBuf,
    committed: bool,
}

impl Staging {
    /// Prepare; fails if `out` exists and `force` is false.
    pub fn new(out: &Path, force: bool) -> Result<Self, CliError> {
        if out.exists() && !force {
            return Err(CliError::Output(format!(
                "{} exists; use --force to replace it (the existing result is kept until the new one is complete)",
                out.display()
            )));
        }
        let parent = out
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        std::fs::create_dir_all(parent)
            .map_err(|e| CliError::Output(format!("cannot create {}: {e}", parent.display())))?;
        let name = out
            .file_name()
            .and_then(|s| s.to_str())
            .unwrap_or("out")
            .to_string();
        let dir = parent.join(format!(".{name}.partial-{}", std::process::id()));
        if dir.exists() {
            let _ = std::fs::remove_dir_all(&dir);
        }
        std::fs::create_dir_all(&dir)
            .map_err(|e| CliError::Output(format!("cannot create {}: {e}", dir.display())))?;
        Ok(Self {
            out: out.to_path_buf(),
            dir,
            committed: false,
        })
    }

    /// Move the staged directory into place (replacing the old result only now; if the move
    /// fails, the old result is put back).
    pub fn commit(mut self) -> Result<PathBuf, CliError> {
        let moved = |e: std::io::Error| {
            CliError::Output(format!(
                "cannot move the result into place at {}: {e}",
                self.out.display()
            ))
        };
        if self.out.exists() {
            let mut old = self.dir.clone().into_os_string();
            old.push("-old");
            let old = PathBuf::from(old);
            std::fs::rename(&self.out, &old).map_err(|e| {
                CliError::Output(format!("cannot replace {}: {e}", self.out.display()))
            })?;
            if let Err(e) = std::fs::rename(&self.dir, &self.out) {
                let _ = std::fs::rename(&old, &self.out);
                return Err(moved(e));
            }
            let _ = std::fs::remove_dir_all(old);
        } else {
            std::fs::rename(&self.dir, &self.out).map_err(moved)?;
        }
        self.committed = true;
        Ok(self.out.clone())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.dir);
        }
    }
}

/// Progress reporting for the solver (an indicatif bar, or nothing when quiet).
pub fn progress_observer(quiet: bool, label: &str) -> Box<dyn FnMut(&SolverEvent<'_>) + Send> {
    if quiet {
        return Box::new(|_| {});
    }
    let bar = indicatif::ProgressBar::new(1000);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{prefix:>10} [{bar:30}] {percent:>3}% {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_prefix(label.to_string());
    Box::new(move |ev| match ev {
        SolverEvent::StepStarted { step, load_factor } => {
            bar.set_message(format!("step {step} -> {load_factor:.3}"));
        }
        SolverEvent::Iteration(r) => {
            bar.set_message(format!(
                "step {} it {} |R_u| {:.2e} N",
                r.step, r.iteration, r.residual_displacement
            ));
        }
        SolverEvent::StepConverged(s) => {
            bar.set_position((s.load_factor * 1000.0) as u64);
            if s.load_factor >= 1.0 - 1e-12 {
                bar.finish_with_message(format!("converged in {} steps", s.step));
            }
        }
        SolverEvent::CutBack { load_factor, .. } => {
            bar.set_message(format!("cut back at {load_factor:.3}"));
        }
    })
}

/// Solve a prepared scene (quietly or with progress).
pub fn solve_prepared<'p>(
    prepared: &'p Prepared,
    contributions: Vec<Box<dyn Contribution>>,
    quiet: bool,
    label: &str,
    interrupt: Option<Arc<AtomicBool>>,
) -> Result<
    (
        Solver<'p>,
        Result<Solution, Box<mamma_mechanics::SolveFailure>>,
    ),
    CliError,
> {
    let mut solver = Solver::new(&prepared.problem, contributions)
        .map_err(|e| CliError::Solve(e.to_string()))?;
    if let Some(flag) = interrupt {
        solver.set_interrupt(flag);
    }
    let mut obs = progress_observer(quiet, label);
    let result = solver.solve(&mut *obs);
    Ok((solver, result))
}

/// `mamma run SCENE --out DIR`.
pub fn run(scene_path: &Path, opts: &RunOptions) -> Result<Summary, CliError> {
    run_with_accuracy(scene_path, opts, None)
}

/// `mamma run SCENE --out DIR [--accuracy TARGET]`: with a target (here or in the scene's
/// `[accuracy]`), the accuracy-targeted mode of [`crate::accuracy`] picks the mesh level.
pub fn run_with_accuracy(
    scene_path: &Path,
    opts: &RunOptions,
    accuracy: Option<f64>,
) -> Result<Summary, CliError> {
    let text = std::fs::read_to_string(scene_path).map_err(|e| {
        CliError::Scene(SceneError {
            file: scene_path.to_path_buf(),
            line: None,
            message: format!("cannot read the scene file: {e}"),
        })
    })?;
    let mut scene = Scene::from_str_at(&text, scene_path)?;
    if opts.threads > 0 {
        scene.solver.threads = opts.threads;
    }
    // accuracy-targeted mode (crate::accuracy): solves several mesh levels
    if let Some(spec) = crate::accuracy::requested(&scene, accuracy) {
        return crate::accuracy::run_accuracy(scene_path, &text, scene, spec, opts);
    }
    let prepared = scene.clone().prepare(&text, scene_path)?;
    let contributions = prepared.contributions(&text, scene_path)?;
    let staging = Staging::new(&opts.out, opts.force)?;
    let t0 = Instant::now();
    let (mut solver, result) = solve_prepared(
        &prepared,
        contributions,
        opts.quiet,
        "solve",
        opts.interrupt.clone(),
    )
    .map_err(|e| match e {
        // the solver could not be set up (an under-constrained scene): a scene problem
        CliError::Solve(message) => CliError::Scene(SceneError {
            file: scene_path.to_path_buf(),
            line: None,
            message,
        }),
        e => e,
    })?;
    let wall = t0.elapsed().as_secs_f64();
    let (state, report, failure) = match result {
        Ok(sol) => (sol.state, sol.report, None),
        Err(f) => (f.last_converged, f.report, Some(f.error.to_string())),
    };
    let mut summary = summarise(&prepared, &mut solver, &state, scene_path)?;
    add_solve_report(&mut summary, &report, wall);
    if let Some(e) = &failure {
        summary.status = "failed".into();
        summary.error = Some(e.clone());
    }
    summary.peak_memory_bytes = peak_memory_bytes();
    write_result(
        &staging.dir,
        &prepared,
        &scene,
        &state,
        solver.contributions(),
        &summary,
    )?;
    let out = staging.commit()?;
    if let Some(e) = failure {
        return Err(CliError::Solve(format!(
            "{e}; the last converged state (load factor {:.4}) is in {}",
            state.load_factor,
            out.display()
        )));
    }
    Ok(summary)
}

/// Write `summary.json`, `state.json` (with `scene`) and, when the scene asks for them, the VTU
/// files of a solved state into `dir`.
pub fn write_result(
    dir: &Path,
    prepared: &Prepared,
    scene: &Scene,
    state: &State,
    contributions: &[Box<dyn Contribution>],
    summary: &Summary,
) -> Result<(), CliError> {
    write_json_atomic(&dir.join("summary.json"), summary)?;
    write_json_atomic(
        &dir.join("state.json"),
        &SavedState {
            scene: scene.clone(),
            state: state.clone(),
        },
    )?;
    if prepared.scene.output.vtu {
        let grid = state_grid(
            prepared,
            state,
            contributions,
            prepared.scene.output.vtu_subdivisions,
        )?;
        write_vtu(dir.join("result.vtu"), &grid).map_err(|e| CliError::Output(e.to_string()))?;
        let undeformed = State::zero(&prepared.problem, state.pressure.len());
        let grid0 = state_grid(
            prepared,
            &undeformed,
            &[],
            prepared.scene.output.vtu_subdivisions,
        )?;
        write_vtu(dir.join("reference.vtu"), &grid0)
            .map_err(|e| CliError::Output(e.to_string()))?;
        write_pvd(
            dir.join("result.pvd"),
            &[
                (0.0, "reference.vtu".to_string()),
                (state.load_factor, "result.vtu".to_string()),
            ],
        )
        .map_err(|e| CliError::Output(e.to_string()))?;
    }
    Ok(())
}
