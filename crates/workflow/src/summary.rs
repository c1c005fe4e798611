//! `summary.json`: what a run computed, in SI units, and how it is made from a solved state
//! ([`summarise`]) and the solve's history ([`add_solve_report`]).

use crate::error::WorkflowError;
use crate::track::track;
use mamma_mechanics::{BoundaryCondition, Solver, State};
use mamma_scene::Prepared;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Whether a run converged.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RunStatus {
    /// The full load was reached.
    Converged,
    /// The solve failed; the state is the last converged one.
    Failed,
}

impl RunStatus {
    /// The name written in summary.json.
    pub fn name(self) -> &'static str {
        match self {
            RunStatus::Converged => "converged",
            RunStatus::Failed => "failed",
        }
    }
}

/// What a summary warning is about (`summary.json` `warnings[].kind`): match on this, not on
/// the message.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WarningKind {
    /// A plate whose penetration tolerance was not met (the augmentation stalled).
    PenetrationTolerance,
    /// Boundary faces that are not contact surfaces pass through a plate.
    UncoveredFaces,
    /// An element folds: det F <= 0 on the fold check's lattice (`smallest_det_f`).
    Fold,
    /// A `[[points]]` point outside the reference body: it is not tracked.
    PointOutside,
    /// Load steps accepted on stagnation of the residual.
    Stagnation,
    /// The tangent was singular and pivots were regularised.
    SingularTangent,
    /// An accepted step's tangent had negative eigenvalues on the incompressible motions
    /// (`StepReport::unstable_directions`): the equilibrium may be unstable.
    UnstableEquilibrium,
    /// The stability guard's smaller steps failed and the solve went on unguarded
    /// (`SolveReport::stability_guard_released`).
    StabilityGuardReleased,
    /// A warning read from a summary written before warnings had a kind (a plain string).
    Unclassified,
}

/// One entry of `summary.json` `warnings`: its kind, what it names (the plate, point or
/// element; `null` when it names nothing), and the message printed to stderr.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Warning {
    /// What it is about.
    pub kind: WarningKind,
    /// What it names: the plate or point name, the element number, or the unknown or node of a
    /// singular tangent.
    pub subject: Option<String>,
    /// The message, with the figures and the usual cause.
    pub message: String,
}

impl Warning {
    /// A warning of `kind` about `subject`.
    pub fn new(kind: WarningKind, subject: Option<String>, message: String) -> Self {
        Self {
            kind,
            subject,
            message,
        }
    }
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

/// A warning as written now (`{ kind, subject, message }`) or by an older summary (a string).
#[derive(Deserialize)]
#[serde(untagged)]
enum WarningRecord {
    Typed {
        kind: WarningKind,
        #[serde(default)]
        subject: Option<String>,
        message: String,
    },
    Text(String),
}

impl<'de> Deserialize<'de> for Warning {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Ok(match WarningRecord::deserialize(d)? {
            WarningRecord::Typed {
                kind,
                subject,
                message,
            } => Warning::new(kind, subject, message),
            WarningRecord::Text(message) => Warning::new(WarningKind::Unclassified, None, message),
        })
    }
}

/// The kind of a Dirichlet condition.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ReactionKind {
    /// `type = "fixed"`.
    Fixed,
    /// `type = "symmetry"`.
    Symmetry,
    /// `type = "mirror"`.
    Mirror,
    /// `type = "displacement"`.
    Displacement,
}

impl ReactionKind {
    /// The kind of a boundary condition.
    pub fn of(bc: &BoundaryCondition) -> Self {
        match bc {
            BoundaryCondition::Fixed { .. } => ReactionKind::Fixed,
            BoundaryCondition::Symmetry { .. } => ReactionKind::Symmetry,
            BoundaryCondition::Mirror { .. } => ReactionKind::Mirror,
            BoundaryCondition::Displacement { .. } => ReactionKind::Displacement,
        }
    }

    /// The name in the scene file.
    pub fn name(self) -> &'static str {
        match self {
            ReactionKind::Fixed => "fixed",
            ReactionKind::Symmetry => "symmetry",
            ReactionKind::Mirror => "mirror",
            ReactionKind::Displacement => "displacement",
        }
    }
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
    /// Magnitude of the in-plane (friction) component \[N\].
    #[serde(default)]
    pub tangential_force: f64,
    /// Deformed contact area \[m^2\].
    pub contact_area: f64,
    /// Deformed area of the sticking points \[m^2\] (all of `contact_area` when frictionless).
    #[serde(default)]
    pub stick_area: f64,
    /// Deformed area of the slipping points \[m^2\].
    #[serde(default)]
    pub slip_area: f64,
    /// Largest slip accumulated over the solve at an enforcement point \[m\].
    #[serde(default)]
    pub max_slip: f64,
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
    pub kind: ReactionKind,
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

/// The volume of one material of a scene with tissue regions in the summary.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RegionVolume {
    /// Material name (`default` for `[material]`), as in the VTU's `tissue` index order.
    pub material: String,
    /// Reference volume `sum dV0` over the material's Gauss points \[m^3\].
    pub reference_volume: f64,
    /// Deformed volume `sum J dV0` over the same points \[m^3\].
    pub deformed_volume: f64,
}

/// The volumes of the materials of a problem with regions ([`Problem::material_volumes`]);
/// empty without regions.
///
/// [`Problem::material_volumes`]: mamma_mechanics::Problem::material_volumes
pub fn region_volumes(
    problem: &mamma_mechanics::Problem,
    state: &State,
) -> Result<Vec<RegionVolume>, WorkflowError> {
    let Some(tissues) = problem.tissues() else {
        return Ok(Vec::new());
    };
    let volumes = problem.material_volumes(state)?;
    Ok(tissues
        .names()
        .iter()
        .zip(volumes)
        .map(|(name, [v0, v])| RegionVolume {
            material: name.clone(),
            reference_volume: v0,
            deformed_volume: v,
        })
        .collect())
}

/// `summary.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Summary {
    /// Whether the run converged.
    pub status: RunStatus,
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
    pub warnings: Vec<Warning>,
    /// The smallest volume ratio det F of the state on the fold check's lattice
    /// (`mamma_mechanics::FOLD_CHECK_POINTS`^3 points per element, corners and edges included),
    /// with its element and xi. At or below 0 the mesh folds there between the solve's Gauss
    /// points, and a warning says so. Null for a summary written before the check existed.
    #[serde(default)]
    pub smallest_det_f: Option<mamma_mechanics::SmallestDetF>,
    /// Peak resident memory of the process at the end of the run (`VmHWM` of
    /// `/proc/self/status`) \[bytes\]; null where `/proc` is not available.
    #[serde(default)]
    pub peak_memory_bytes: Option<u64>,
    /// The accuracy-targeted mode's report (`[accuracy]` / `--accuracy`, see
    /// [`crate::accuracy`]); absent in a plain run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accuracy: Option<crate::accuracy::AccuracyReport>,
    /// Reference and deformed volume of each material (scenes with `[[regions]]`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub regions: Vec<RegionVolume>,
}

/// Peak resident memory of this process so far (`VmHWM` in `/proc/self/status`) \[bytes\].
pub fn peak_memory_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Summaries of a state.
pub fn summarise(
    prepared: &Prepared,
    solver: &mut Solver<'_>,
    state: &State,
    scene_path: &Path,
) -> Result<Summary, WorkflowError> {
    let problem = &prepared.problem;
    let mesh = &problem.mesh;
    let x = state.geometry(problem);
    let residual = solver.residual_at(state)?.residual;
    let reactions = solver
        .reactions(&residual)
        .iter()
        .zip(&prepared.scene.boundary)
        .map(|(f, bc)| ReactionSummary {
            faces: bc.faces().to_string(),
            kind: ReactionKind::of(bc),
            force: [f.x, f.y, f.z],
        })
        .collect();
    let layout = &solver.assembler().layout;
    let mut plates = Vec::new();
    let mut warnings = Vec::new();
    for report in solver.reports_at(state) {
        for u in report.uncovered {
            warnings.push(Warning::new(
                WarningKind::UncoveredFaces,
                Some(u.obstacle.clone()),
                format!(
                    "plate {}: {} boundary face(s) that are not contact surfaces pass through it (up to {:.3} mm): add their face set to the plate's `surfaces`",
                    u.obstacle,
                    u.faces,
                    u.depth * 1e3
                ),
            ));
        }
        plates.extend(report.obstacles.into_iter().map(|r| PlateSummary {
            name: r.name,
            force: r.force,
            normal_force: r.normal_force,
            tangential_force: r.tangential_force,
            contact_area: r.contact_area,
            stick_area: r.stick_area,
            slip_area: r.slip_area,
            max_slip: r.max_slip,
            max_penetration: r.max_penetration,
            tolerance_met: r.tolerance_met,
        }));
    }
    let smallest_det_f = state.smallest_det_f(problem, mamma_mechanics::FOLD_CHECK_POINTS);
    warnings.extend(smallest_det_f.and_then(|s| fold_warning(&s)));
    let mats: Vec<[f64; 3]> = prepared.scene.points.iter().map(|p| p.material).collect();
    let tracked = track(mesh, &x, &mats)?;
    let points: Vec<PointSummary> = prepared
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
    warnings.extend(
        points
            .iter()
            .filter(|p| p.deformed.is_none())
            .map(|p| outside_point_warning(&p.name, p.material)),
    );
    Ok(Summary {
        status: RunStatus::Converged,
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
        volume_ratio: state.volume_ratio(problem)?,
        warnings: plates
            .iter()
            .filter(|p| !p.tolerance_met)
            .map(|p| {
                Warning::new(
                    WarningKind::PenetrationTolerance,
                    Some(p.name.clone()),
                    format!(
                        "plate {}: the penetration tolerance is not met (largest penetration {:.3e} m); the augmentation stalled, refine the contact surface",
                        p.name, p.max_penetration
                    ),
                )
            })
            .chain(warnings)
            .collect(),
        plates,
        reactions,
        points,
        iterations: Vec::new(),
        smallest_det_f,
        peak_memory_bytes: None,
        accuracy: None,
        regions: region_volumes(problem, state)?,
    })
}

/// The warning for a scene point (`[[points]]`) outside the reference body: it is not tracked
/// (`deformed` is null in summary.json), which usually means a position in mm instead of m, or
/// one beyond the fitted skin.
pub fn outside_point_warning(name: &str, material: [f64; 3]) -> Warning {
    outside_warning(
        name,
        material,
        "[[points]] positions are in metres in the undeformed geometry",
    )
}

/// The warning for a point `name` at `material` \[m\] outside the reference body, with the
/// usual cause (`cause`).
pub(crate) fn outside_warning(name: &str, material: [f64; 3], cause: &str) -> Warning {
    Warning::new(
        WarningKind::PointOutside,
        Some(name.to_string()),
        format!(
            "point `{name}`: its material position ({:.3}, {:.3}, {:.3}) mm is outside the body, so it is not tracked (`deformed` is null); {cause}",
            material[0] * 1e3,
            material[1] * 1e3,
            material[2] * 1e3
        ),
    )
}

/// The warning for a state that folds: det F <= 0 at a point of the fold check's lattice.
pub fn fold_warning(s: &mamma_mechanics::SmallestDetF) -> Option<Warning> {
    (s.det_f.is_nan() || s.det_f <= 0.0).then(|| {
        let message = format!(
            "element {} folds: det F = {:.3e} at xi ({:.2}, {:.2}, {:.2}), reference position ({:.1}, {:.1}, {:.1}) mm, between the Gauss points where the solve checks it; the result there is not physical: refine the mesh where it folds, or use mirror planes if it is at a symmetry plane (docs/mesh.md, \"A fold between the Gauss points\")",
            s.element,
            s.det_f,
            s.xi[0],
            s.xi[1],
            s.xi[2],
            s.reference[0] * 1e3,
            s.reference[1] * 1e3,
            s.reference[2] * 1e3
        );
        Warning::new(WarningKind::Fold, Some(s.element.to_string()), message)
    })
}

/// Fill a [`summarise`]d summary with the solve's history: load steps, Newton iterations,
/// cut-backs, the iteration report, the wall time \[s\], the warning for load steps accepted
/// on stagnation (residual small but no longer halving), and the warning for a singular tangent
/// (regularised pivots, naming the node).
pub fn add_solve_report(summary: &mut Summary, report: &mamma_mechanics::SolveReport, wall: f64) {
    summary.load_steps = report.steps.len();
    summary.newton_iterations = report.newton_iterations;
    summary.cutbacks = report.cutbacks;
    summary.wall_time_s = wall;
    summary.iterations = report.iterations.clone();
    if report.stagnated_steps > 0 {
        summary.warnings.push(Warning::new(
            WarningKind::Stagnation,
            None,
            format!(
                "{} load step(s) accepted on stagnation: the residual stopped decreasing below the stall tolerance but above the tolerance",
                report.stagnated_steps
            ),
        ));
    }
    summary.warnings.extend(
        singular_tangent_warning(report)
            .into_iter()
            .chain(unstable_step_warning(report))
            .chain(guard_released_warning(report)),
    );
}

/// The warning for a solve that released the stability guard: where, and what it means for
/// the path.
pub fn guard_released_warning(report: &mamma_mechanics::SolveReport) -> Option<Warning> {
    let at = report.stability_guard_released?;
    Some(Warning::new(
        WarningKind::StabilityGuardReleased,
        None,
        format!(
            "the stability guard's smaller steps failed at load factor {at:.4} (a critical point that the step it first rejected had jumped over), so the solve went on from there without the guard, with that step: the rest of the path is the unguarded one and may end on an unstable equilibrium (see the unstable-equilibrium warning; [solver] stability_cutbacks, docs/mechanics.md, \"Stability of the equilibrium\")"
        ),
    ))
}

/// The warning for a solve with a step whose tangent had unstable directions: which step, how
/// many, and what to check.
pub fn unstable_step_warning(report: &mamma_mechanics::SolveReport) -> Option<Warning> {
    let u = report.unstable_step?;
    Some(Warning::new(
        WarningKind::UnstableEquilibrium,
        Some(format!("step {}", u.step)),
        format!(
            "the equilibrium of load step {} (load factor {:.4}) is not a minimum of the discrete energy: its tangent had {} negative eigenvalue(s) on the motions the incompressibility constraint allows. Either the path passed a buckling or fold point without following it (check smallest_det_f; refine the load steps or set [solver] stability_cutbacks, which retries such steps smaller) or the mixed discretisation admits a mode the material does not (a bulk penalty removes those: [incompressibility] mode = \"stabilised-mixed\"; docs/mechanics.md, \"Stability of the equilibrium\")",
            u.step, u.load_factor, u.directions
        ),
    ))
}

/// The warning for a solve whose tangent was singular: where, and what usually causes it.
pub fn singular_tangent_warning(report: &mamma_mechanics::SolveReport) -> Option<Warning> {
    let s = report.singular_tangent?;
    let (at, subject) = match (s.unknown, s.node) {
        (Some(u), _) => (format!(" at {u}"), Some(u.to_string())),
        (None, Some(n)) => (format!(" near node {n}"), Some(format!("node {n}"))),
        (None, None) => (String::new(), None),
    };
    Some(Warning::new(
        WarningKind::SingularTangent,
        subject,
        format!(
            "the tangent was singular{at} (Newton iteration {}, {} pivot(s) regularised): part of the body is free to move there (under-constrained: a piece held by no support or plate) or an element is degenerate",
            s.newton_iteration, s.regularised_pivots
        ),
    ))
}
