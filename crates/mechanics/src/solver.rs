//! Newton-Raphson with load stepping.
//!
//! Each load step moves the load factor from `lambda` to `lambda + dlambda` (prescribed
//! displacements, gravity and tractions scale with it; contributions such as contact plates read
//! it). The first iteration of a step is the consistent predictor: the prescribed increments
//! enter the right-hand side through `K_fc du_c` ([`crate::assembly::Assembler::assemble`]'s
//! `lift`). Later iterations solve `K dz = -R` with a backtracking line search on the scaled
//! residual norm
//! `m = (|R_u| / F)^2 + (|R_p| / V)^2`, `F = mu0 V0^(2/3)`, `V = V0`.
//!
//! Converged when `|R_u| <= tol F` and `|R_p| <= tol V` (free unknowns). A step is cut back
//! (halved) on an inverted element, a material failure, a non-finite value, a failed line search,
//! a singular factorisation or too many iterations; it grows by 1.5 after a step that converged in
//! at most 4 iterations, and after a cut-back by the iteration count ([`grown_step`]). Trials of
//! the line search that invert an element do not count against its six tries (it halves down to
//! `2^-11`). Below `min_step` the solve stops with [`MechanicsError::StepTooSmall`] and the last
//! converged state is returned with the error.
//!
//! The symbolic factorisation is computed once and reused for every iteration.

use crate::MechanicsError;
use crate::assembly::{Assembled, Assembler, split_displacement};
use crate::contribution::{AugmentationPass, Contribution, ContributionContext};
use crate::dofs::{CONSTRAINED, DofLayout, PressureLayout};
use crate::krylov::{GmresOptions, solve_preconditioned, symmetric_part_into};
use crate::linsolve::{LdltSolver, SymmetricMatrix, norm};
use crate::problem::{FoldCheck, NewtonKind, NonSymmetricSolver, Predictor, Problem};
use crate::state::{FOLD_CHECK_POINTS, State};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Line search: residual evaluations per Newton iteration (the full step, then halvings).
const LINE_SEARCH_EVALUATIONS: usize = 6;
/// Line search: trial steps including those that fail recoverably (an inverted Gauss point means
/// the step is too long, not wrong; they do not count as evaluations), down to `alpha = 2^-11`.
const LINE_SEARCH_TRIALS: usize = 12;
/// Line search: the Armijo sufficient-decrease constant `c` of `m(alpha) <= (1 - c alpha) m(0)`,
/// `m` the scaled residual merit (Nocedal & Wright, Numerical Optimization, 2nd ed., eq. 3.4:
/// `c = 1e-4` is their suggested value).
const ARMIJO: f64 = 1e-4;
/// Line search: the step factor between trials (backtracking by halving).
const LINE_SEARCH_BACKTRACK: f64 = 0.5;
/// Line search: a non-decreasing best trial is accepted when its merit is at most this times the
/// merit at the start of the iteration (contact kinks; at most 3 times per step).
const NONMONOTONE_GROWTH: f64 = 1e2;

/// One Newton iteration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IterationReport {
    /// Load step (1-based, counting accepted steps).
    pub step: usize,
    /// Iteration within the step (0 = the residual before the first solve of a re-solve).
    pub iteration: usize,
    /// Load factor being solved for.
    pub load_factor: f64,
    /// Norm of the displacement residual over free dofs \[N\].
    pub residual_displacement: f64,
    /// Norm of the incompressibility residual \[m^3\] (0 for the penalty formulation).
    pub residual_pressure: f64,
    /// `|dz . R|` of the update that led here \[J\].
    pub energy_norm: f64,
    /// Line-search factor of that update.
    pub line_search: f64,
}

/// One accepted load step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepReport {
    /// Step number (1-based).
    pub step: usize,
    /// Load factor reached.
    pub load_factor: f64,
    /// Newton iterations (all augmentations together).
    pub iterations: usize,
    /// Augmentation passes of the contributions (contact Uzawa updates).
    pub augmentations: usize,
    /// Negative eigenvalues of the stiffness on the incompressible motions at the step's last
    /// `LDL^T` factorisation ([`LdltSolver::unstable_directions`]): 0 at a stable equilibrium,
    /// positive past a buckling or fold point. The factorisation is of an iterate of the step
    /// (with modified Newton possibly an early one), not of the converged state. `None` when the
    /// step factorised no symmetric tangent (friction: LU, or only the symmetric part as a
    /// preconditioner) or regularised a pivot.
    #[serde(default)]
    pub unstable_directions: Option<usize>,
}

/// The history of a solve.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SolveReport {
    /// Accepted steps.
    pub steps: Vec<StepReport>,
    /// Every iteration, including those of rejected steps.
    pub iterations: Vec<IterationReport>,
    /// Number of rejected step attempts: the cut-backs, and the retries of a step that failed
    /// from the last converged state under a path-dependent contribution, at the same size from
    /// the extrapolation ([`crate::Predictor::Extrapolate`]).
    pub cutbacks: usize,
    /// Newton iterations in total (including rejected steps).
    pub newton_iterations: usize,
    /// Steps accepted on the stagnation criterion instead of the full tolerance.
    pub stagnated_steps: usize,
    /// Iterations that reused the previous factorisation (modified Newton).
    pub reused_factorisations: usize,
    /// Free unknowns.
    pub free_unknowns: usize,
    /// Entries of the `LDL^T` factor.
    pub factor_entries: usize,
    /// Wall time \[s\].
    pub wall_time_s: f64,
    /// Time in assembly \[s\].
    pub assembly_time_s: f64,
    /// Time in numeric factorisation and solves \[s\].
    pub solve_time_s: f64,
    /// Time and work per stage of the solve (a finer split of the two times above).
    #[serde(default)]
    pub stages: StageStatistics,
    /// The largest accepted load increment (a good `initial_step` for a similar solve).
    #[serde(default)]
    pub largest_step: f64,
    /// The first factorisation whose tangent was singular (pivots the static regularisation
    /// replaced), and where: `None` when every tangent was nonsingular.
    #[serde(default)]
    pub singular_tangent: Option<SingularTangent>,
    /// The first accepted step whose tangent had unstable directions
    /// ([`StepReport::unstable_directions`] > 0): `None` when every step's was stable or unknown.
    #[serde(default)]
    pub unstable_step: Option<UnstableStep>,
    /// The load factor of the step whose failure released the stability guard
    /// ([`crate::SolverSettings::stability_cutbacks`]): after the guard had cut back, a step
    /// failed with its increment at `min_step`, so the solve went on from the last converged
    /// state with the increment the guard first rejected and no further check (the unguarded
    /// path). `None` when the guard was never released.
    #[serde(default)]
    pub stability_guard_released: Option<f64>,
}

/// An accepted load step whose last factorised tangent had negative eigenvalues on the
/// incompressible motions: the equilibrium reached may be unstable (past a buckling or fold
/// point), so the path may have passed a bifurcation the solver did not follow.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct UnstableStep {
    /// Step number (1-based).
    pub step: usize,
    /// Load factor reached.
    pub load_factor: f64,
    /// Unstable directions (negative eigenvalues).
    pub directions: usize,
}

/// A factorisation with regularised (near-zero) pivots: the tangent was singular, typically
/// because part of the body is free to move (a disconnected piece, a face with no support), or
/// an element is degenerate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SingularTangent {
    /// Pivots the regularisation replaced.
    pub regularised_pivots: usize,
    /// Newton iterations of the solve before this factorisation.
    pub newton_iteration: usize,
    /// The unknown of the first regularised pivot (in elimination order).
    pub unknown: Option<crate::dofs::Unknown>,
    /// Its mesh node.
    pub node: Option<usize>,
}

/// Time and work per stage of a solve, for profiling (`docs/performance.md`). Times are wall
/// times \[s\] on the calling thread; the assembly times include the contributions' time.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct StageStatistics {
    /// Assemblies with the tangent.
    pub tangent_assemblies: usize,
    /// Time in assemblies with the tangent \[s\].
    pub tangent_assembly_s: f64,
    /// Residual-only assemblies (line-search trials, predictor checks).
    pub residual_assemblies: usize,
    /// Time in residual-only assemblies \[s\].
    pub residual_assembly_s: f64,
    /// Time in the contributions (contact) within those assemblies \[s\].
    pub contributions_s: f64,
    /// Fill-reducing ordering of the node graph \[s\] (once per solve).
    pub ordering_s: f64,
    /// Symbolic analysis of the factorisation \[s\] (once per solve).
    pub analysis_s: f64,
    /// Numeric factorisations.
    pub factorisations: usize,
    /// Time in numeric factorisations (including the scaling) \[s\].
    pub factorisation_s: f64,
    /// Linear solves (triangular solves with iterative refinement).
    pub linear_solves: usize,
    /// Time in linear solves \[s\].
    pub linear_solve_s: f64,
    /// Floating-point operations of one numeric factorisation (`sum_j c_j (c_j + 1)` over the
    /// columns of `L`, `c_j` its off-diagonal entries; [`crate::linsolve::FactorStatistics`]).
    pub factor_flops: f64,
    /// Supernodes of the factor (0 for a simplicial factorisation).
    pub supernodes: usize,
    /// Threads of the numeric factorisation and its solves: 1 when sequential (as
    /// [`crate::SolverSettings::parallel_factorization`] chose for this factor's flops), 0
    /// before any factorisation.
    pub factor_threads: usize,
    /// Non-symmetric (frictional) solves by GMRES preconditioned with the symmetric part's
    /// `LDL^T` ([`crate::NonSymmetricSolver::SymmetricPartGmres`]).
    pub gmres_solves: usize,
    /// GMRES iterations over those solves.
    pub gmres_iterations: usize,
    /// Non-symmetric solves that fell back to sparse LU (GMRES missed its tolerance, or the
    /// LU was chosen).
    pub lu_solves: usize,
}

/// The factorisation a [`Solver`] holds, for modified Newton's reuse.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Factored {
    Nothing,
    /// `LDL^T` of the (symmetric) tangent.
    Ldlt,
    /// `LDL^T` of a non-symmetric tangent's symmetric part (GMRES preconditioner).
    SymmetricPart,
    /// Sparse LU of the non-symmetric tangent.
    Lu,
}

/// Augmentation passes of the contributions per load step before the step is cut back.
const MAX_AUGMENTATIONS: usize = 50;

/// Modified Newton reuses the factorisation while each iteration multiplies the displacement
/// residual by at most this factor.
const MODIFIED_NEWTON_CONTRACTION: f64 = 0.25;

/// The solve's progress across load steps.
struct StepRun {
    report: SolveReport,
    /// Current unknowns (the last converged state between steps).
    z: Vec<f64>,
    /// Last converged load factor.
    lam: f64,
    /// The converged state before the last one (load factor and unknowns), for the predictor.
    previous: Option<(f64, Vec<f64>)>,
    /// The first load increment (the cap of the growth after a cut-back).
    dlam0: f64,
    /// The next load increment.
    dlam: f64,
    /// Accepted steps.
    step: usize,
    last_residual: Option<Vec<f64>>,
    checkpoints: Vec<State>,
    /// Unstable directions at the last accepted step (the start state: 0 at zero load, unknown
    /// for a solve continued from a loaded state).
    directions: Option<usize>,
    /// Cut-backs spent on gains of unstable directions.
    stability_cutbacks: usize,
    /// The increment of the first step the stability guard rejected: the step the solve
    /// retries with, unguarded, where the guard's smaller steps fail (once released,
    /// `report.stability_guard_released` says where, and no further step is checked).
    guard_retry: Option<f64>,
    /// Under a path-dependent contribution with [`Predictor::Extrapolate`]: the once-per-step
    /// retry of a step that failed from the last converged state, at the same size, from the
    /// extrapolation.
    extrapolated_retry: ExtrapolatedRetry,
}

/// The state of a step's retry from the extrapolation under a path-dependent contribution
/// (frictional contact starts each step from the last converged state; a step that fails from
/// there is tried once more from the extrapolation of the last two converged states before it
/// is halved: docs/contact.md, "A failed frictional step retries from the extrapolation").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ExtrapolatedRetry {
    /// Not used since the last accepted step.
    Available,
    /// The next attempt starts from the extrapolation.
    Next,
    /// Used by this step: a further failure halves it.
    Spent,
}

/// How a step's Newton iteration starts.
enum Begin {
    /// The linearised predictor with these increments of the prescribed dofs.
    Linearised(Vec<f64>),
    /// From the current unknowns, whose residual is already known.
    Residual(Vec<f64>),
    /// From the current unknowns.
    Plain,
}

/// The iteration state of one Newton solve.
struct NewtonState {
    it: usize,
    /// Residual over all unknowns at the current iterate.
    current: Vec<f64>,
    energy_norm: f64,
    alpha: f64,
    /// `|R_u|` of the iterates checked so far.
    history: Vec<f64>,
    /// Non-monotone line-search acceptances.
    nonmonotone: usize,
    /// Whether a factorisation of this Newton solve exists (modified Newton).
    factor_fresh: bool,
}

impl NewtonState {
    fn new(current: Vec<f64>) -> Self {
        Self {
            it: 0,
            current,
            energy_norm: 0.0,
            alpha: 1.0,
            history: Vec::new(),
            nonmonotone: 0,
            factor_fresh: false,
        }
    }
}

/// Load factors closer than this are the same load (the final load 1, a must-point).
const LOAD_FACTOR_TIE: f64 = 1e-12;

/// Whether `lam` is one of the `must_points`.
fn at_must_point(lam: f64, must_points: &[f64]) -> bool {
    must_points
        .iter()
        .any(|&m| (m - lam).abs() < LOAD_FACTOR_TIE)
}

/// The next load factor from `lam` with increment `dlam`: capped at 1 and at the first
/// must-point beyond `lam`.
fn next_load_factor(lam: f64, dlam: f64, must_points: &[f64]) -> f64 {
    let mut next = (lam + dlam).min(1.0);
    for &m in must_points {
        if m > lam + LOAD_FACTOR_TIE && m < next {
            next = m;
        }
    }
    next
}

fn report_time(report: &mut SolveReport, t0: Instant) {
    report.wall_time_s = t0.elapsed().as_secs_f64();
}

/// What the solver tells an observer (progress bars, logs).
#[derive(Clone, Debug)]
pub enum SolverEvent<'a> {
    /// A step towards `load_factor` starts.
    StepStarted {
        /// Step number.
        step: usize,
        /// Target load factor.
        load_factor: f64,
    },
    /// An iteration finished.
    Iteration(&'a IterationReport),
    /// A step was accepted.
    StepConverged(&'a StepReport),
    /// A step was rejected and will be retried smaller.
    CutBack {
        /// Load factor that failed.
        load_factor: f64,
        /// The failure of the step.
        cause: &'a MechanicsError,
    },
    /// A contribution augmented its multipliers after a converged Newton solve.
    Augmented {
        /// The contribution's name.
        contribution: String,
        /// Load factor of the step.
        load_factor: f64,
        /// What the pass did.
        pass: AugmentationPass,
    },
}

/// A progress callback.
pub type Observer<'a> = dyn FnMut(&SolverEvent<'_>) + Send + 'a;

/// A successful solve.
#[derive(Clone, Debug)]
pub struct Solution {
    /// The converged state at load factor 1.
    pub state: State,
    /// History.
    pub report: SolveReport,
    /// Residual over all unknowns at the converged state (reactions on constrained rows).
    pub residual: Vec<f64>,
    /// The converged states at the settings' `must_points`, in load order.
    pub checkpoints: Vec<State>,
}

/// A failed solve: the error and the last converged state.
#[derive(Clone, Debug)]
pub struct SolveFailure {
    /// What went wrong.
    pub error: MechanicsError,
    /// The last converged state (load factor < 1).
    pub last_converged: State,
    /// History up to the failure.
    pub report: SolveReport,
    /// The converged states at the settings' `must_points` reached before the failure.
    pub checkpoints: Vec<State>,
}

pub use crate::ordering::{node_block_ordering, node_block_ordering_with};

/// Reject a problem whose boundary conditions (and contributions) leave a rigid-body motion
/// free, naming the free motions, before any factorisation.
///
/// The six rigid modes (translations; rotations about the coordinate axes through the origin,
/// scaled by the body size so both kinds have comparable norms) are expressed on the mesh dofs:
/// a translation moves the node values, a rotation `w x` acts on every geometry coefficient
/// (values and arc-length derivatives). The Gram matrix of their constrained parts (plus the
/// translations that contributions resist, e.g. plate normals) is singular exactly when a
/// combination of rigid modes is not constrained.
pub fn check_rigid_body_modes(
    problem: &Problem,
    layout: &DofLayout,
    resisted: &[Vector3<f64>],
) -> Result<(), MechanicsError> {
    let mesh = &problem.mesh;
    let geo = mesh.geometry();
    let size = {
        let pos = mesh.node_positions();
        let (lo, hi) = pos.iter().fold(
            (
                Vector3::repeat(f64::INFINITY),
                Vector3::repeat(f64::NEG_INFINITY),
            ),
            |(lo, hi), p| (lo.inf(p), hi.sup(p)),
        );
        (hi - lo).norm().max(f64::MIN_POSITIVE)
    };
    let centre = {
        let pos = mesh.node_positions();
        pos.iter().sum::<Vector3<f64>>() / pos.len().max(1) as f64
    };
    let mode = |m: usize, k: usize| -> f64 {
        let (g, c) = (k / 3, k % 3);
        if m < 3 {
            if mesh.dofs()[g].order == 0 && c == m {
                1.0
            } else {
                0.0
            }
        } else {
            let w = Vector3::ith(m - 3, 1.0 / size);
            let x = if mesh.dofs()[g].order == 0 {
                geo[g] - centre
            } else {
                geo[g]
            };
            w.cross(&x)[c]
        }
    };
    let mut gram = nalgebra::Matrix6::<f64>::zeros();
    let mut norms = [0.0f64; 6];
    for k in 0..layout.n_u {
        let v: [f64; 6] = std::array::from_fn(|m| mode(m, k));
        for m in 0..6 {
            norms[m] += v[m] * v[m];
        }
        if layout.prescribed.contains_key(&k) {
            for a in 0..6 {
                for b in 0..6 {
                    gram[(a, b)] += v[a] * v[b];
                }
            }
        }
    }
    // a resisted translation n blocks the translation modes along n
    let n_values = mesh.n_nodes() as f64;
    for n in resisted {
        for a in 0..3 {
            for b in 0..3 {
                gram[(a, b)] += n[a] * n[b] * n_values;
            }
        }
    }
    for a in 0..6 {
        for b in 0..6 {
            gram[(a, b)] /= (norms[a] * norms[b]).sqrt().max(f64::MIN_POSITIVE);
        }
    }
    let eig = gram.symmetric_eigen();
    let mut free = Vec::new();
    for (i, &l) in eig.eigenvalues.iter().enumerate() {
        if l < 1e-10 {
            let v = eig.eigenvectors.column(i);
            let t = Vector3::new(v[0], v[1], v[2]);
            let r = Vector3::new(v[3], v[4], v[5]);
            let fmt = |u: &Vector3<f64>| {
                let u = u / u.norm();
                format!("({:.2}, {:.2}, {:.2})", u.x, u.y, u.z)
            };
            free.push(if r.norm() < 1e-6 {
                format!("translation along {}", fmt(&t))
            } else if t.norm() < 1e-6 {
                format!("rotation about {} through the body's centre", fmt(&r))
            } else {
                format!(
                    "rigid motion translation {} + rotation {}",
                    fmt(&t),
                    fmt(&r)
                )
            });
        }
    }
    if free.is_empty() {
        Ok(())
    } else {
        Err(MechanicsError::UnderConstrained {
            free: free.join("; "),
            hint: "add boundary conditions (fixed faces, symmetry planes) or plates that hold these motions".into(),
        })
    }
}

/// A zero pivot of the linear solver as [`MechanicsError::SingularAt`], naming the unknown and
/// node of its row; other errors unchanged.
fn singular_at(
    e: MechanicsError,
    layout: &DofLayout,
    mesh: &mamma_hermite::Mesh,
) -> MechanicsError {
    match e {
        MechanicsError::LinearSolver(crate::linsolve::LinearSolverError::ZeroPivot { row }) => {
            match layout.unknown_of_free(mesh, row) {
                Some(unknown) => MechanicsError::SingularAt {
                    unknown,
                    node: unknown.node(mesh),
                },
                None => e,
            }
        }
        e => e,
    }
}

/// The Newton solver of a problem.
pub struct Solver<'p> {
    problem: &'p Problem,
    assembler: Assembler,
    linear: Option<LdltSolver>,
    lu: Option<crate::linsolve::LuSolver>,
    /// The symmetric part of a non-symmetric tangent (the GMRES preconditioner's matrix).
    symmetric_part: SymmetricMatrix,
    /// Which factorisation the last `factor_and_solve` left (reused by modified Newton).
    factored: Factored,
    /// Unstable directions of the last `LDL^T` factorisation of the tangent in this step
    /// (`None`: none, or not known).
    unstable_directions: Option<usize>,
    contributions: Vec<Box<dyn Contribution>>,
    force_scale: f64,
    volume_scale: f64,
    interrupt: Option<Arc<AtomicBool>>,
}

impl std::fmt::Debug for Solver<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Solver")
            .field("assembler", &self.assembler)
            .finish()
    }
}

impl<'p> Solver<'p> {
    /// Prepare the solver: numbering, pattern, dead loads. `contributions` are extra virtual-work
    /// terms (e.g. contact plates).
    pub fn new(
        problem: &'p Problem,
        contributions: Vec<Box<dyn Contribution>>,
    ) -> Result<Self, MechanicsError> {
        let assembler = Assembler::with_contributions(problem, &contributions)?;
        let resisted: Vec<Vector3<f64>> = contributions
            .iter()
            .flat_map(|c| c.resisted_translations())
            .collect();
        check_rigid_body_modes(problem, &assembler.layout, &resisted)?;
        let v0 = problem.mesh.volume(problem.quadrature());
        let force_scale = problem.shear_modulus() * v0.powf(2.0 / 3.0);
        Ok(Self {
            problem,
            assembler,
            linear: None,
            lu: None,
            symmetric_part: SymmetricMatrix::default(),
            factored: Factored::Nothing,
            unstable_directions: None,
            contributions,
            force_scale,
            volume_scale: v0,
            interrupt: None,
        })
    }

    /// Stop at the next iteration when `flag` becomes true (Ctrl-C), returning the last
    /// converged state with [`MechanicsError::Interrupted`].
    pub fn set_interrupt(&mut self, flag: Arc<AtomicBool>) {
        self.interrupt = Some(flag);
    }

    /// The assembler (numbering, pattern, dead loads).
    pub fn assembler(&self) -> &Assembler {
        &self.assembler
    }

    /// Mutable access to the assembler (benchmarks).
    pub fn assembler_mut(&mut self) -> &mut Assembler {
        &mut self.assembler
    }

    /// The contributions.
    pub fn contributions(&self) -> &[Box<dyn Contribution>] {
        &self.contributions
    }

    /// Force scale `mu0 V0^(2/3)` \[N\] of the convergence test.
    pub fn force_scale(&self) -> f64 {
        self.force_scale
    }

    /// Unknown vector of a state (constrained values included as stored).
    pub fn unknowns_of(&self, state: &State) -> Vec<f64> {
        let l = &self.assembler.layout;
        let mut z = vec![0.0; l.n_total()];
        for (g, u) in state.displacement.iter().enumerate() {
            for c in 0..3 {
                z[3 * g + c] = u[c];
            }
        }
        for (i, p) in state.pressure.iter().enumerate() {
            z[l.n_u + i] = *p;
        }
        z
    }

    /// State of an unknown vector.
    pub fn state_of(&self, z: &[f64], load_factor: f64) -> State {
        let l = &self.assembler.layout;
        let (u, _) = split_displacement(self.problem, l, z);
        State {
            displacement: u,
            pressure: z[l.n_u..].to_vec(),
            load_factor,
        }
    }

    /// Reaction force \[N\] of each boundary condition (in problem order): the sum of the residual
    /// over the node-value dofs of its faces, i.e. the force the support exerts on the body,
    /// with the sign of the internal force (a compressing support pushing on the body in `-x`
    /// gives a positive `x` reaction... see `docs/mechanics.md`).
    pub fn reactions(&self, residual: &[f64]) -> Vec<Vector3<f64>> {
        self.assembler
            .layout
            .reaction_dofs
            .iter()
            .map(|d| Vector3::from_fn(|c, _| d[c].iter().map(|&k| residual[k]).sum()))
            .collect()
    }

    /// The contributions' [`Contribution::report`]s (plate forces, areas, ...) at `state`, in
    /// the order of [`Solver::contributions`].
    pub fn reports_at(&self, state: &State) -> Vec<crate::ContributionReport> {
        let x = state.geometry(self.problem);
        let ctx = ContributionContext {
            problem: self.problem,
            layout: &self.assembler.layout,
            displacement: &state.displacement,
            geometry: &x,
            load_factor: state.load_factor,
            tangent: false,
        };
        self.contributions.iter().map(|c| c.report(&ctx)).collect()
    }

    /// Assemble the residual at a state (for reactions and tests).
    pub fn residual_at(&mut self, state: &State) -> Result<Assembled, MechanicsError> {
        let z = self.unknowns_of(state);
        self.assembler.assemble(
            self.problem,
            &z,
            state.load_factor,
            false,
            None,
            &self.contributions,
        )
    }

    fn ctx_call<R>(
        &mut self,
        z: &[f64],
        lambda: f64,
        f: impl FnOnce(&mut Vec<Box<dyn Contribution>>, &ContributionContext<'_>) -> R,
    ) -> R {
        let (u, x) = split_displacement(self.problem, &self.assembler.layout, z);
        let ctx = ContributionContext {
            problem: self.problem,
            layout: &self.assembler.layout,
            displacement: &u,
            geometry: &x,
            load_factor: lambda,
            tangent: false,
        };
        f(&mut self.contributions, &ctx)
    }

    /// [`Assembler::assemble`] with its time and count recorded in `report`.
    fn assemble_timed(
        &mut self,
        z: &[f64],
        lambda: f64,
        tangent: bool,
        lift: Option<&[f64]>,
        report: &mut SolveReport,
    ) -> Result<Assembled, MechanicsError> {
        let t = Instant::now();
        let a =
            self.assembler
                .assemble(self.problem, z, lambda, tangent, lift, &self.contributions);
        let dt = t.elapsed().as_secs_f64();
        report.assembly_time_s += dt;
        let st = &mut report.stages;
        if tangent {
            st.tangent_assemblies += 1;
            st.tangent_assembly_s += dt;
        } else {
            st.residual_assemblies += 1;
            st.residual_assembly_s += dt;
        }
        if let Ok(a) = &a {
            st.contributions_s += a.contributions_time_s;
        }
        a
    }

    /// Let the contributions update their internal variables between Newton iterations
    /// ([`Contribution::between_iterations`]); `true` if any changed.
    fn between_iterations(
        &mut self,
        z: &[f64],
        lambda: f64,
        r: &[f64],
    ) -> Result<bool, MechanicsError> {
        let relative = self.norms(r).0 / self.force_scale;
        self.ctx_call(z, lambda, |cs, ctx| {
            let mut changed = false;
            for c in cs.iter_mut() {
                changed |= c.between_iterations(ctx, relative)?;
            }
            Ok(changed)
        })
    }

    fn norms(&self, r: &[f64]) -> (f64, f64) {
        let l = &self.assembler.layout;
        let (mut su, mut sp) = (0.0, 0.0);
        for (k, &f) in l.free_index.iter().enumerate() {
            if f != CONSTRAINED {
                if k < l.n_u {
                    su += r[k] * r[k];
                } else {
                    sp += r[k] * r[k];
                }
            }
        }
        (su.sqrt(), sp.sqrt())
    }

    fn merit(&self, r: &[f64]) -> f64 {
        let (a, b) = self.norms(r);
        (a / self.force_scale).powi(2) + (b / self.volume_scale).powi(2)
    }

    /// The relative residual tolerance of the load step towards `lambda`: the settings'
    /// `step_tolerance` before the final load and off the must-points when no contribution is
    /// path dependent ([`Contribution::path_dependent`]), `tolerance` otherwise.
    pub fn step_tolerance(&self, lambda: f64) -> f64 {
        let s = &self.problem.settings;
        let intermediate = lambda < 1.0 - LOAD_FACTOR_TIE && !at_must_point(lambda, &s.must_points);
        match s.step_tolerance {
            Some(t) if intermediate && !self.path_dependent() => t,
            _ => s.tolerance,
        }
    }

    /// Whether a contribution carries history between load steps
    /// ([`Contribution::path_dependent`]: frictional contact).
    fn path_dependent(&self) -> bool {
        self.contributions.iter().any(|c| c.path_dependent())
    }

    /// The Newton iterations a step accepted at the loose `step_tolerance` would still have
    /// needed to reach `tolerance`, so that the step size grows with the step's difficulty, not
    /// with the tolerance it stopped at: with quadratic convergence from the relative residual
    /// `r < 1`, `ceil(log2(ln tol / ln r))` (1 from `r = 1e-5` to `tol = 1e-10`, 2 from `1e-4`);
    /// 0 for a step converged to `tolerance`.
    fn iterations_to_full_tolerance(&self, residual: &[f64], lambda: f64) -> usize {
        if !self.loose_at(lambda) {
            return 0;
        }
        let (a, b) = self.norms(residual);
        quadratic_iterations_to(
            self.problem.settings.tolerance,
            (a / self.force_scale).max(b / self.volume_scale),
        )
    }

    /// Whether the step towards `lambda` converges to a looser tolerance than `tolerance`
    /// ([`Solver::step_tolerance`]).
    fn loose_at(&self, lambda: f64) -> bool {
        self.step_tolerance(lambda) != self.problem.settings.tolerance
    }

    /// Whether the converged step towards `lambda` is checked for a fold between the Gauss
    /// points ([`crate::SolverSettings::fold_check`]).
    pub fn checks_fold(&self, lambda: f64) -> bool {
        match self.problem.settings.fold_check {
            FoldCheck::Off => false,
            FoldCheck::LooseSteps => self.loose_at(lambda),
            FoldCheck::EveryStep => true,
        }
    }

    /// Reject the converged state `z` of the step towards `lambda` if the fold check applies
    /// to it and finds det F <= 0 on the [`FOLD_CHECK_POINTS`] lattice.
    fn check_fold(&self, z: &[f64], lambda: f64) -> Result<(), MechanicsError> {
        if !self.checks_fold(lambda) {
            return Ok(());
        }
        let state = self.state_of(z, lambda);
        match state.smallest_det_f(self.problem, FOLD_CHECK_POINTS) {
            Some(s) if s.det_f <= 0.0 => Err(MechanicsError::FoldedStep {
                load_factor: lambda,
                element: s.element,
                xi: s.xi,
                det_f: s.det_f,
            }),
            _ => Ok(()),
        }
    }

    /// Whether the residual `r` of the step towards `lambda` meets its tolerance
    /// ([`Solver::step_tolerance`]).
    fn converged(&self, r: &[f64], lambda: f64) -> bool {
        let tol = self.step_tolerance(lambda);
        let (a, b) = self.norms(r);
        a <= tol * self.force_scale && b <= tol * self.volume_scale
    }

    /// Factorise the assembled tangent and solve `rhs` in place: `LDL^T` for a symmetric
    /// tangent; for a non-symmetric one either GMRES preconditioned by the `LDL^T` of a
    /// symmetric approximation (the contributions' [`Contribution::symmetric_correction`], else
    /// the tangent's symmetric part), falling back to sparse LU where GMRES misses its
    /// tolerance, or sparse LU, as `settings.nonsymmetric` says.
    fn factor_and_solve(
        &mut self,
        rhs: &mut [f64],
        timing: &mut SolveReport,
    ) -> Result<(), MechanicsError> {
        let t = Instant::now();
        let result = match self.assembler.upper.as_ref() {
            None => {
                self.factor_ldlt(timing, false)?;
                self.factored = Factored::Ldlt;
                self.solve_ldlt(rhs, timing)
            }
            Some(_) if self.problem.settings.nonsymmetric == NonSymmetricSolver::Lu => {
                self.factor_lu(timing)?;
                self.solve_lu(rhs, timing)
            }
            Some(upper) => {
                if self.assembler.symmetric_approximation.is_none() {
                    symmetric_part_into(&self.assembler.matrix, upper, &mut self.symmetric_part);
                }
                self.factor_ldlt(timing, true)?;
                self.factored = Factored::SymmetricPart;
                if self.solve_gmres(rhs, timing)? {
                    Ok(())
                } else {
                    self.factor_lu(timing)?;
                    self.solve_lu(rhs, timing)
                }
            }
        };
        timing.solve_time_s += t.elapsed().as_secs_f64();
        result
    }

    /// Analyse (once) and factorise by `LDL^T` the assembled tangent, or with `symmetric_part`
    /// the symmetric approximation of a non-symmetric one (same pattern, same analysis).
    fn factor_ldlt(
        &mut self,
        timing: &mut SolveReport,
        symmetric_part: bool,
    ) -> Result<(), MechanicsError> {
        if self.linear.is_none() {
            let t = Instant::now();
            let l = &self.assembler.layout;
            let signs = if l.pressure == PressureLayout::None {
                None
            } else {
                let mut s = vec![1i8; l.n_free];
                for (k, &f) in l.free_index.iter().enumerate() {
                    if f != CONSTRAINED && k >= l.n_u {
                        s[f as usize] = -1;
                    }
                }
                Some(s)
            };
            let ordering = node_block_ordering(self.problem, l)?;
            timing.stages.ordering_s += t.elapsed().as_secs_f64();
            let ta = Instant::now();
            let mut solver = LdltSolver::analyse(&self.assembler.matrix, signs, Some(ordering), 1)?;
            let stats = solver.statistics();
            if self
                .problem
                .settings
                .parallel_factorization
                .parallel_for(stats.flops)
            {
                solver.set_threads(self.assembler.threads())?;
            }
            timing.stages.factor_threads = solver.threads();
            timing.stages.analysis_s += ta.elapsed().as_secs_f64();
            timing.factor_entries = stats.entries;
            timing.stages.factor_flops = stats.flops;
            timing.stages.supernodes = stats.supernodes;
            self.linear = Some(solver);
        }
        let lin = self.linear.as_mut().expect("analysed");
        let matrix = if symmetric_part {
            self.assembler
                .symmetric_approximation
                .as_ref()
                .unwrap_or(&self.symmetric_part)
        } else {
            &self.assembler.matrix
        };
        let tf = Instant::now();
        let layout = &self.assembler.layout;
        let mesh = &self.problem.mesh;
        lin.factorize(matrix)
            .map_err(|e| singular_at(e, layout, mesh))?;
        self.unstable_directions = if symmetric_part {
            None
        } else {
            lin.unstable_directions()
        };
        if let (Some(&row), None) = (lin.regularised_rows().first(), &timing.singular_tangent) {
            let unknown = layout.unknown_of_free(mesh, row);
            timing.singular_tangent = Some(SingularTangent {
                regularised_pivots: lin.regularised_pivots(),
                newton_iteration: timing.newton_iterations,
                unknown,
                node: unknown.map(|u| u.node(mesh)),
            });
        }
        timing.stages.factorisations += 1;
        timing.stages.factorisation_s += tf.elapsed().as_secs_f64();
        Ok(())
    }

    fn solve_ldlt(
        &mut self,
        rhs: &mut [f64],
        timing: &mut SolveReport,
    ) -> Result<(), MechanicsError> {
        let lin = self
            .linear
            .as_mut()
            .ok_or(crate::linsolve::LinearSolverError::NotFactored)?;
        let ts = Instant::now();
        lin.solve(&self.assembler.matrix, rhs, 4)?;
        timing.stages.linear_solves += 1;
        timing.stages.linear_solve_s += ts.elapsed().as_secs_f64();
        Ok(())
    }

    /// Analyse (once) and factorise the non-symmetric tangent by sparse LU.
    fn factor_lu(&mut self, timing: &mut SolveReport) -> Result<(), MechanicsError> {
        let upper = self
            .assembler
            .upper
            .as_ref()
            .ok_or(crate::linsolve::LinearSolverError::NotFactored)?;
        if self.lu.is_none() {
            self.lu = Some(crate::linsolve::LuSolver::analyse(&self.assembler.matrix)?);
        }
        let lu = self.lu.as_mut().expect("analysed");
        let tf = Instant::now();
        // faer's LU names an elimination step, not a row (its column ordering is its own):
        // no unknown to map it to
        lu.factorize(&self.assembler.matrix, upper)?;
        self.factored = Factored::Lu;
        self.unstable_directions = None;
        timing.stages.factorisations += 1;
        timing.stages.factorisation_s += tf.elapsed().as_secs_f64();
        Ok(())
    }

    fn solve_lu(
        &mut self,
        rhs: &mut [f64],
        timing: &mut SolveReport,
    ) -> Result<(), MechanicsError> {
        let lu = self
            .lu
            .as_mut()
            .ok_or(crate::linsolve::LinearSolverError::NotFactored)?;
        let ts = Instant::now();
        lu.solve(rhs, 4)?;
        timing.stages.linear_solves += 1;
        timing.stages.lu_solves += 1;
        timing.stages.linear_solve_s += ts.elapsed().as_secs_f64();
        Ok(())
    }

    /// GMRES on the non-symmetric tangent, right-preconditioned by the factorised symmetric
    /// part, in the factorisation's scaling (`D A D`, so displacement and pressure rows weigh
    /// alike in the residual norm). `rhs` becomes the solution when it converges (`true`);
    /// otherwise `rhs` is left as it was (`false`).
    fn solve_gmres(
        &mut self,
        rhs: &mut [f64],
        timing: &mut SolveReport,
    ) -> Result<bool, MechanicsError> {
        let upper = self
            .assembler
            .upper
            .as_ref()
            .ok_or(crate::linsolve::LinearSolverError::NotFactored)?;
        let lin = self
            .linear
            .as_mut()
            .ok_or(crate::linsolve::LinearSolverError::NotFactored)?;
        let ts = Instant::now();
        let info = solve_preconditioned(
            &self.assembler.matrix,
            upper,
            lin,
            rhs,
            &GmresOptions::default(),
        )?;
        timing.stages.linear_solves += 1;
        timing.stages.gmres_iterations += info.iterations;
        timing.stages.linear_solve_s += ts.elapsed().as_secs_f64();
        if !info.converged {
            return Ok(false);
        }
        timing.stages.gmres_solves += 1;
        Ok(true)
    }

    /// Solve with the current factorisation (modified Newton), without refactorising.
    fn solve_only(
        &mut self,
        rhs: &mut [f64],
        timing: &mut SolveReport,
    ) -> Result<(), MechanicsError> {
        let t = Instant::now();
        let result = match self.factored {
            Factored::Ldlt => self.solve_ldlt(rhs, timing),
            Factored::Lu => self.solve_lu(rhs, timing),
            Factored::SymmetricPart => {
                if self.solve_gmres(rhs, timing)? {
                    Ok(())
                } else {
                    self.factor_lu(timing)?;
                    self.solve_lu(rhs, timing)
                }
            }
            Factored::Nothing => Err(crate::linsolve::LinearSolverError::NotFactored.into()),
        };
        timing.solve_time_s += t.elapsed().as_secs_f64();
        result
    }

    /// Solve from the undeformed state to load factor 1.
    pub fn solve(&mut self, observer: &mut Observer<'_>) -> Result<Solution, Box<SolveFailure>> {
        let n_p = self.assembler.layout.n_p;
        let start = State::zero(self.problem, n_p);
        let threads = self.problem.settings.threads;
        if threads > 0 {
            match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
                Ok(pool) => pool.install(|| self.solve_from(start, observer)),
                Err(e) => Err(Box::new(SolveFailure {
                    error: MechanicsError::InvalidParameter {
                        name: "threads".into(),
                        value: threads.to_string(),
                        reason: format!("cannot build the thread pool: {e}"),
                    },
                    last_converged: start,
                    report: SolveReport::default(),
                    checkpoints: Vec::new(),
                })),
            }
        } else {
            self.solve_from(start, observer)
        }
    }

    /// Solve from a converged state `start` (its load factor) to load factor 1.
    pub fn solve_from(
        &mut self,
        start: State,
        observer: &mut Observer<'_>,
    ) -> Result<Solution, Box<SolveFailure>> {
        let t0 = Instant::now();
        let settings = self.problem.settings.clone();
        let mut run = StepRun {
            report: SolveReport {
                free_unknowns: self.assembler.layout.n_free,
                ..Default::default()
            },
            z: self.unknowns_of(&start),
            lam: start.load_factor,
            previous: None,
            dlam0: settings.first_step(),
            dlam: settings.first_step(),
            step: 0,
            last_residual: None,
            checkpoints: Vec::new(),
            directions: (start.load_factor == 0.0).then_some(0),
            stability_cutbacks: 0,
            guard_retry: None,
            extrapolated_retry: ExtrapolatedRetry::Available,
        };
        while run.lam < 1.0 - LOAD_FACTOR_TIE {
            let lam_new = next_load_factor(run.lam, run.dlam, &settings.must_points);
            if let Err(error) = self.attempt_step(&mut run, lam_new, observer) {
                report_time(&mut run.report, t0);
                return Err(self.failure(error, &run));
            }
        }
        let residual = match run.last_residual.take() {
            Some(r) => r,
            None => match self.assembler.assemble(
                self.problem,
                &run.z,
                run.lam,
                false,
                None,
                &self.contributions,
            ) {
                Ok(a) => a.residual,
                Err(e) => {
                    report_time(&mut run.report, t0);
                    return Err(self.failure(e, &run));
                }
            },
        };
        report_time(&mut run.report, t0);
        Ok(Solution {
            state: self.state_of(&run.z, 1.0f64.min(run.lam.max(start.load_factor))),
            report: run.report,
            residual,
            checkpoints: run.checkpoints,
        })
    }

    /// The failure of a solve: the error with the last converged state and the history.
    fn failure(&self, error: MechanicsError, run: &StepRun) -> Box<SolveFailure> {
        Box::new(SolveFailure {
            error,
            last_converged: self.state_of(&run.z, run.lam),
            report: run.report.clone(),
            checkpoints: run.checkpoints.clone(),
        })
    }

    /// One attempt at the step from `run.lam` to `lam_new`: accepted (the run advances, the
    /// step may grow) or cut back (the run is restored, the step halved). `Err` ends the solve.
    fn attempt_step(
        &mut self,
        run: &mut StepRun,
        lam_new: f64,
        observer: &mut Observer<'_>,
    ) -> Result<(), MechanicsError> {
        let z_old = run.z.clone();
        observer(&SolverEvent::StepStarted {
            step: run.step + 1,
            load_factor: lam_new,
        });
        self.unstable_directions = None;
        let outcome = self
            .ctx_call(&z_old, lam_new, |cs, ctx| {
                for c in cs.iter_mut() {
                    c.begin_step(ctx)?;
                }
                Ok::<(), MechanicsError>(())
            })
            .and_then(|_| {
                let begin = self.step_start(run, lam_new)?;
                let solved = self.solve_step(run, &z_old, lam_new, begin, observer)?;
                self.check_fold(&run.z, lam_new)?;
                self.check_stability(run, lam_new)?;
                Ok(solved)
            });
        match outcome {
            Ok((its, augs, residual)) => {
                self.ctx_call(&run.z, lam_new, |cs, ctx| {
                    for c in cs.iter_mut() {
                        c.end_step(ctx)?;
                    }
                    Ok::<(), MechanicsError>(())
                })
                .inspect_err(|_| run.z = z_old.clone())?;
                self.accept_step(run, z_old, lam_new, its, augs, residual, observer);
                Ok(())
            }
            Err(e) => {
                run.z = z_old;
                self.cut_back(run, lam_new, e, observer)
            }
        }
    }

    /// Reject a converged step whose tangent gained unstable directions over the last accepted
    /// step's, while the solve's budget `stability_cutbacks` lasts, the guard has not been
    /// released and the halved step stays above `min_step`
    /// ([`SolverSettings::stability_cutbacks`]).
    fn check_stability(&self, run: &mut StepRun, lam_new: f64) -> Result<(), MechanicsError> {
        let settings = &self.problem.settings;
        let (Some(before), Some(after)) = (run.directions, self.unstable_directions) else {
            return Ok(());
        };
        if after <= before
            || run.report.stability_guard_released.is_some()
            || run.stability_cutbacks >= settings.stability_cutbacks
            || halved_step(run.dlam, settings.min_step).is_none()
        {
            return Ok(());
        }
        run.stability_cutbacks += 1;
        run.guard_retry.get_or_insert(lam_new - run.lam);
        Err(MechanicsError::StabilityLost {
            load_factor: lam_new,
            before,
            after,
        })
    }

    /// Book-keeping of an accepted step: report, predictor history, checkpoint, next step.
    #[allow(clippy::too_many_arguments)]
    fn accept_step(
        &mut self,
        run: &mut StepRun,
        z_old: Vec<f64>,
        lam_new: f64,
        its: usize,
        augs: usize,
        residual: Vec<f64>,
        observer: &mut Observer<'_>,
    ) {
        let settings = &self.problem.settings;
        run.step += 1;
        run.extrapolated_retry = ExtrapolatedRetry::Available;
        run.report.largest_step = run.report.largest_step.max(lam_new - run.lam);
        run.previous = Some((run.lam, z_old));
        run.lam = lam_new;
        let sr = StepReport {
            step: run.step,
            load_factor: run.lam,
            iterations: its,
            augmentations: augs,
            unstable_directions: self.unstable_directions,
        };
        run.directions = sr.unstable_directions;
        if let (Some(directions @ 1..), None) = (sr.unstable_directions, &run.report.unstable_step)
        {
            run.report.unstable_step = Some(UnstableStep {
                step: sr.step,
                load_factor: sr.load_factor,
                directions,
            });
        }
        observer(&SolverEvent::StepConverged(&sr));
        run.report.steps.push(sr);
        let extra = self.iterations_to_full_tolerance(&residual, lam_new);
        run.last_residual = Some(residual);
        if at_must_point(run.lam, &settings.must_points) {
            run.checkpoints.push(self.state_of(&run.z, run.lam));
        }
        run.dlam = grown_step(run.dlam, run.dlam0, its + extra, settings);
    }

    /// A failed step: unrecoverable errors and interrupts end the solve; otherwise the step is
    /// halved, down to `min_step`.
    fn cut_back(
        &mut self,
        run: &mut StepRun,
        lam_new: f64,
        e: MechanicsError,
        observer: &mut Observer<'_>,
    ) -> Result<(), MechanicsError> {
        for c in self.contributions.iter_mut() {
            c.reject_step();
        }
        if let MechanicsError::Interrupted { .. } = e {
            return Err(MechanicsError::Interrupted {
                last_converged: run.lam,
            });
        }
        if !e.is_recoverable() {
            return Err(e);
        }
        run.report.cutbacks += 1;
        observer(&SolverEvent::CutBack {
            load_factor: lam_new,
            cause: &e,
        });
        if self.retries_from_extrapolation(run, &e) {
            return Ok(());
        }
        let min_step = self.problem.settings.min_step;
        if let Some(half) = halved_step(run.dlam, min_step) {
            run.dlam = half;
            return Ok(());
        }
        if let (Some(retry), None) = (run.guard_retry, run.report.stability_guard_released) {
            // The guard's smaller steps met a critical point that its first rejected step had
            // jumped over: go on unguarded with that step.
            run.report.stability_guard_released = Some(lam_new);
            run.dlam = retry;
            return Ok(());
        }
        Err(MechanicsError::StepTooSmall {
            min_step,
            attempted: lam_new,
            last_converged: run.lam,
            cause: Box::new(e),
        })
    }

    /// Whether the step that failed with `e` is retried at the same size from the extrapolation:
    /// under [`Predictor::Extrapolate`] and a path-dependent contribution, once per step, when
    /// there are two converged states and the failure is not the stability guard's (which asks
    /// for a smaller step).
    fn retries_from_extrapolation(&self, run: &mut StepRun, e: &MechanicsError) -> bool {
        let retry = self.problem.settings.predictor == Predictor::Extrapolate
            && self.path_dependent()
            && run.previous.is_some()
            && run.extrapolated_retry == ExtrapolatedRetry::Available
            && !matches!(e, MechanicsError::StabilityLost { .. });
        if retry {
            run.extrapolated_retry = ExtrapolatedRetry::Next;
        }
        retry
    }

    /// The start of a step's Newton iteration: the prescribed dofs move to their values at
    /// `lam_new`; with [`Predictor::Extrapolate`] and two converged states the free unknowns are
    /// extrapolated linearly in the load factor (falling back to the linearised predictor when
    /// the extrapolated state inverts an element), otherwise the linearised (consistent)
    /// predictor `K_fc du_c` is used. Under a path-dependent contribution the extrapolation is
    /// used only for the retry of a step that failed from the last converged state
    /// ([`ExtrapolatedRetry`]); if it inverts an element there, the attempt fails at once.
    fn step_start(&mut self, run: &mut StepRun, lam_new: f64) -> Result<Begin, MechanicsError> {
        let z_old = run.z.clone();
        let mut lift = vec![0.0; z_old.len()];
        let mut any_lift = false;
        for (&k, &v) in &self.assembler.layout.prescribed {
            let target = lam_new * v;
            lift[k] = target - z_old[k];
            any_lift |= lift[k] != 0.0;
        }
        let retry = run.extrapolated_retry == ExtrapolatedRetry::Next;
        if retry {
            run.extrapolated_retry = ExtrapolatedRetry::Spent;
        }
        if self.problem.settings.predictor == Predictor::Extrapolate
            && (retry || !self.path_dependent())
            && let Some((lam_prev, z_prev)) = &run.previous
            && run.lam - lam_prev > 0.0
        {
            let ratio = (lam_new - run.lam) / (run.lam - lam_prev);
            let z_pred: Vec<f64> = z_old
                .iter()
                .zip(z_prev)
                .map(|(a, b)| a + ratio * (a - b))
                .collect();
            let mut z_pred = z_pred;
            for (&k, &v) in &self.assembler.layout.prescribed {
                z_pred[k] = lam_new * v;
            }
            match self.assemble_timed(&z_pred, lam_new, false, None, &mut run.report) {
                Ok(a) => {
                    run.z = z_pred;
                    return Ok(Begin::Residual(a.residual));
                }
                Err(e) if e.is_recoverable() && !retry => {}
                Err(e) => return Err(e),
            }
        }
        for (&k, &v) in &self.assembler.layout.prescribed {
            run.z[k] = lam_new * v;
        }
        Ok(if any_lift {
            Begin::Linearised(lift)
        } else {
            Begin::Plain
        })
    }

    fn solve_step(
        &mut self,
        run: &mut StepRun,
        z_old: &[f64],
        lambda: f64,
        begin: Begin,
        observer: &mut Observer<'_>,
    ) -> Result<(usize, usize, Vec<f64>), MechanicsError> {
        let mut total_its = 0usize;
        let mut augs = 0usize;
        let mut begin = begin;
        let step = run.step + 1;
        loop {
            let b = std::mem::replace(&mut begin, Begin::Plain);
            let (its, residual) = self.newton(
                &mut run.z,
                z_old,
                lambda,
                step,
                b,
                &mut run.report,
                observer,
            )?;
            total_its += its;
            let (again, passes) = self.ctx_call(&run.z, lambda, |cs, ctx| {
                let mut again = false;
                let mut passes = Vec::new();
                for c in cs.iter_mut() {
                    again |= c.augment(ctx)?;
                    passes.extend(c.last_augmentation().map(|p| (c.name(), p)));
                }
                Ok::<_, MechanicsError>((again, passes))
            })?;
            for (contribution, pass) in passes {
                observer(&SolverEvent::Augmented {
                    contribution,
                    load_factor: lambda,
                    pass,
                });
            }
            if !again {
                return Ok((total_its, augs, residual));
            }
            augs += 1;
            if augs > MAX_AUGMENTATIONS {
                return Err(MechanicsError::Diverged {
                    load_factor: lambda,
                    iterations: total_its,
                    reason: format!(
                        "augmentations did not settle within {MAX_AUGMENTATIONS} passes"
                    ),
                });
            }
        }
    }

    /// Newton iterations at load factor `lambda` from `begin` until convergence (or stagnation
    /// below the stall tolerance); returns the iterations and the residual.
    #[allow(clippy::too_many_arguments)]
    fn newton(
        &mut self,
        z: &mut Vec<f64>,
        z_old: &[f64],
        lambda: f64,
        step: usize,
        begin: Begin,
        report: &mut SolveReport,
        observer: &mut Observer<'_>,
    ) -> Result<(usize, Vec<f64>), MechanicsError> {
        let mut ns = match begin {
            Begin::Linearised(lift) => {
                self.linearised_predictor(z, z_old, lambda, &lift, report)?
            }
            Begin::Residual(r) => NewtonState::new(r),
            Begin::Plain => NewtonState::new(
                self.assemble_timed(z, lambda, false, None, report)?
                    .residual,
            ),
        };
        loop {
            self.record_iteration(step, lambda, &ns, report, observer);
            if self.finished(&mut ns, lambda, report)? {
                return Ok((ns.it, ns.current));
            }
            let (dz, m0) = self.newton_direction(z, lambda, &mut ns, report)?;
            self.line_search(z, &dz, m0, lambda, &mut ns, report)?;
            if self.between_iterations(z, lambda, &ns.current)? {
                ns.current = self
                    .assemble_timed(z, lambda, false, None, report)?
                    .residual;
                ns.history.clear();
            }
        }
    }

    /// The consistent predictor from the converged state with the prescribed increments `lift`:
    /// one solve with `K_fc du_c` on the right-hand side (counted as the step's first iteration).
    fn linearised_predictor(
        &mut self,
        z: &mut Vec<f64>,
        z_old: &[f64],
        lambda: f64,
        lift: &[f64],
        report: &mut SolveReport,
    ) -> Result<NewtonState, MechanicsError> {
        let mut z_pred = z_old.to_vec();
        let a = self.assemble_timed(&z_pred, lambda, true, Some(lift), report)?;
        let mut rhs: Vec<f64> = self.assembler.free_part(&a.residual);
        rhs.iter_mut().for_each(|v| *v = -*v);
        let r0 = rhs.clone();
        self.factor_and_solve(&mut rhs, report)?;
        let energy_norm = rhs.iter().zip(&r0).map(|(a, b)| a * b).sum::<f64>().abs();
        self.apply_update(&mut z_pred, &rhs, 1.0);
        for (k, d) in lift.iter().enumerate() {
            if *d != 0.0 {
                z_pred[k] += d;
            }
        }
        let a = self.assemble_timed(&z_pred, lambda, false, None, report)?;
        *z = z_pred;
        report.newton_iterations += 1;
        let mut ns = NewtonState::new(a.residual);
        ns.it = 1;
        ns.energy_norm = energy_norm;
        Ok(ns)
    }

    fn record_iteration(
        &self,
        step: usize,
        lambda: f64,
        ns: &NewtonState,
        report: &mut SolveReport,
        observer: &mut Observer<'_>,
    ) {
        let (ru, rp) = self.norms(&ns.current);
        let rep = IterationReport {
            step,
            iteration: ns.it,
            load_factor: lambda,
            residual_displacement: ru,
            residual_pressure: rp,
            energy_norm: ns.energy_norm,
            line_search: ns.alpha,
        };
        observer(&SolverEvent::Iteration(&rep));
        report.iterations.push(rep);
    }

    /// Whether the iteration is done: converged, or stagnated below the stall tolerance (the
    /// displacement residual has not halved over the last three iterations). Errors for an
    /// interrupt and for too many iterations.
    fn finished(
        &self,
        ns: &mut NewtonState,
        lambda: f64,
        report: &mut SolveReport,
    ) -> Result<bool, MechanicsError> {
        if self.converged(&ns.current, lambda) {
            return Ok(true);
        }
        let settings = &self.problem.settings;
        let (ru, rp) = self.norms(&ns.current);
        ns.history.push(ru);
        let h = &ns.history;
        let st = settings.stall_tolerance;
        if st > 0.0
            && h.len() >= 4
            && ru > 0.5 * h[h.len() - 4]
            && ru <= st * self.force_scale
            && rp <= st * self.volume_scale
        {
            report.stagnated_steps += 1;
            return Ok(true);
        }
        if let Some(flag) = &self.interrupt
            && flag.load(Ordering::Relaxed)
        {
            return Err(MechanicsError::Interrupted {
                last_converged: f64::NAN,
            });
        }
        if ns.it >= settings.max_iterations {
            return Err(MechanicsError::Diverged {
                load_factor: lambda,
                iterations: ns.it,
                reason: format!(
                    "residual still {ru:.3e} N / {rp:.3e} m^3 after {} iterations",
                    ns.it
                ),
            });
        }
        Ok(false)
    }

    /// The Newton direction `dz = -K^-1 R` over the free unknowns and the merit of `R`. Modified
    /// Newton keeps the last factorisation while it still contracts the residual by 4x per
    /// iteration (no tangent assembly, no factorisation), unless the tangent is non-symmetric
    /// (frictional slip), where every iteration is a full one.
    fn newton_direction(
        &mut self,
        z: &[f64],
        lambda: f64,
        ns: &mut NewtonState,
        report: &mut SolveReport,
    ) -> Result<(Vec<f64>, f64), MechanicsError> {
        let h = &ns.history;
        // not with a non-symmetric (frictional) tangent: the stick/slip/open set changes between
        // iterations and a stale tangent then costs more iterations than it saves (docs/contact.md,
        // "Modified Newton and friction": ML level 2, mu = 0.2, 64 iterations against 11)
        let reuse = self.problem.settings.newton == NewtonKind::Modified
            && self.assembler.upper.is_none()
            && ns.factor_fresh
            && h.len() >= 2
            && h[h.len() - 1] < MODIFIED_NEWTON_CONTRACTION * h[h.len() - 2];
        let residual_now = if reuse {
            ns.current.clone()
        } else {
            self.assemble_timed(z, lambda, true, None, report)?.residual
        };
        let mut dz: Vec<f64> = self.assembler.free_part(&residual_now);
        dz.iter_mut().for_each(|v| *v = -*v);
        let r0 = dz.clone();
        if reuse {
            self.solve_only(&mut dz, report)?;
            report.reused_factorisations += 1;
        } else {
            self.factor_and_solve(&mut dz, report)?;
            ns.factor_fresh = true;
        }
        ns.energy_norm = dz.iter().zip(&r0).map(|(a, b)| a * b).sum::<f64>().abs();
        Ok((dz, self.merit(&residual_now)))
    }

    /// Backtracking line search along `dz` on the merit `m0` of the current residual: up to 6
    /// residual evaluations (trials that invert an element do not count, down to
    /// `alpha = 2^-11`). When no trial decreases the merit (contact activity changes make the
    /// residual non-smooth, and a monotone search then stalls at a kink although the full step
    /// is good) the best trial is taken if it is within 100x of `m0`, at most three times per
    /// step. Updates `z` and `ns`.
    fn line_search(
        &mut self,
        z: &mut Vec<f64>,
        dz: &[f64],
        m0: f64,
        lambda: f64,
        ns: &mut NewtonState,
        report: &mut SolveReport,
    ) -> Result<(), MechanicsError> {
        let settings = &self.problem.settings;
        let (tries, max_trials) = if settings.line_search {
            (LINE_SEARCH_EVALUATIONS, LINE_SEARCH_TRIALS)
        } else {
            (1, 1)
        };
        let line_search = settings.line_search;
        let mut alpha = 1.0;
        let mut accepted: Option<(Vec<f64>, Vec<f64>)> = None;
        let mut best: Option<(f64, f64, Vec<f64>, Vec<f64>)> = None;
        let mut last_err: Option<MechanicsError> = None;
        let mut evaluated = 0usize;
        for _ in 0..max_trials {
            if evaluated >= tries {
                break;
            }
            let mut z_try = z.clone();
            self.apply_update(&mut z_try, dz, alpha);
            match self.assemble_timed(&z_try, lambda, false, None, report) {
                Ok(r) => {
                    evaluated += 1;
                    let m = self.merit(&r.residual);
                    if !line_search || m <= (1.0 - ARMIJO * alpha) * m0 || m0 == 0.0 {
                        accepted = Some((z_try, r.residual));
                        break;
                    }
                    if best.as_ref().is_none_or(|b| m < b.0) {
                        best = Some((m, alpha, z_try, r.residual));
                    }
                }
                Err(e) if e.is_recoverable() => last_err = Some(e),
                Err(e) => return Err(e),
            }
            alpha *= LINE_SEARCH_BACKTRACK;
        }
        if accepted.is_none()
            && let Some((m, a, zt, r)) = best
            && m.is_finite()
            && m <= NONMONOTONE_GROWTH * m0
        {
            ns.nonmonotone += 1;
            if ns.nonmonotone <= 3 {
                alpha = a;
                accepted = Some((zt, r));
            }
        }
        ns.it += 1;
        report.newton_iterations += 1;
        ns.alpha = alpha;
        let (zt, r) = accepted.ok_or_else(|| {
            last_err.unwrap_or(MechanicsError::Diverged {
                load_factor: lambda,
                iterations: ns.it,
                reason: "line search found no decrease of the residual".into(),
            })
        })?;
        *z = zt;
        ns.current = r;
        Ok(())
    }

    fn apply_update(&self, z: &mut [f64], dz_free: &[f64], alpha: f64) {
        for (k, &f) in self.assembler.layout.free_index.iter().enumerate() {
            if f != CONSTRAINED {
                z[k] += alpha * dz_free[f as usize];
            }
        }
    }

    /// Norm helper for tests: Euclidean norm of a vector.
    pub fn norm(v: &[f64]) -> f64 {
        norm(v)
    }
}

/// The increment after a cut-back: half of `dlam`, or `None` where that falls below
/// `min_step` (the solve cannot go on smaller).
fn halved_step(dlam: f64, min_step: f64) -> Option<f64> {
    let half = 0.5 * dlam;
    (half >= min_step).then_some(half)
}

/// The next load increment after a step that converged in `its` Newton iterations.
///
/// * `its <= 4`: grow by 1.5 (up to `max_step`).
/// * otherwise, while recovering from a cut-back (`dlam < dlam0`, the initial increment): grow by
///   `min(1.5, sqrt(target / its))`, `target = max(4, max_iterations / 2)`, up to `dlam0`. A
///   Newton that converges linearly (the symmetrised slip tangent, a very stiff penalty) never
///   converges in 4 iterations; without this rule its steps stay at their smallest after the
///   first cut-back (docs/stability.md, failure 1b: 829 load steps).
/// * otherwise unchanged.
pub fn grown_step(dlam: f64, dlam0: f64, its: usize, settings: &crate::SolverSettings) -> f64 {
    if its <= 4 {
        return (dlam * 1.5).min(settings.max_step);
    }
    if dlam < dlam0 {
        let target = (settings.max_iterations as f64 / 2.0).max(4.0);
        let its = its as f64;
        if its < target {
            return (dlam * (target / its).sqrt().min(1.5)).min(dlam0);
        }
    }
    dlam
}

/// Newton iterations from the relative residual `rel` to `tol` if each squares it:
/// `ceil(log2(ln tol / ln rel))`, 0 at or below `tol`, at least 1 above it (1 when `rel >= 1`,
/// where no such estimate holds).
pub fn quadratic_iterations_to(tol: f64, rel: f64) -> usize {
    if rel <= tol {
        return 0;
    }
    if !(rel < 1.0) {
        return 1;
    }
    (tol.ln() / rel.ln()).log2().ceil().max(1.0) as usize
}

#[cfg(test)]
mod tests {
    use super::{grown_step, quadratic_iterations_to};
    use crate::SolverSettings;

    #[test]
    fn the_iterations_left_to_the_full_tolerance_follow_quadratic_convergence() {
        assert_eq!(quadratic_iterations_to(1e-10, 1e-11), 0);
        assert_eq!(quadratic_iterations_to(1e-10, 1e-5), 1);
        assert_eq!(quadratic_iterations_to(1e-10, 1e-4), 2);
        assert_eq!(quadratic_iterations_to(1e-10, 2e-6), 1);
        assert_eq!(quadratic_iterations_to(1e-10, 1e-2), 3);
        assert_eq!(quadratic_iterations_to(1e-10, 0.5), 6);
        assert_eq!(quadratic_iterations_to(1e-10, 3.0), 1);
        assert_eq!(quadratic_iterations_to(1e-10, f64::NAN), 1);
    }

    #[test]
    fn fast_steps_grow_by_one_and_a_half_up_to_max_step() {
        let s = SolverSettings::default();
        assert_eq!(grown_step(0.25, 0.25, 3, &s), 0.375);
        assert_eq!(grown_step(0.8, 0.25, 4, &s), 1.0);
    }

    #[test]
    fn slow_steps_grow_only_while_recovering_from_a_cut_back() {
        let s = SolverSettings::default(); // max_iterations 25: target 12.5
        // not after a cut-back: unchanged
        assert_eq!(grown_step(0.25, 0.25, 8, &s), 0.25);
        // after a cut-back: sqrt(12.5 / 8) = 1.25
        let g = grown_step(0.01, 0.25, 8, &s);
        assert!((g - 0.01 * (12.5f64 / 8.0).sqrt()).abs() < 1e-15, "{g}");
        // capped at 1.5 and at the initial increment
        assert_eq!(
            grown_step(0.01, 0.25, 5, &s),
            0.01 * (12.5f64 / 5.0).sqrt().min(1.5)
        );
        assert_eq!(grown_step(0.24, 0.25, 5, &s), 0.25);
        // at or above the target: unchanged
        assert_eq!(grown_step(0.01, 0.25, 13, &s), 0.01);
    }
}
