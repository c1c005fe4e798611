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
use crate::contribution::{Contribution, ContributionContext};
use crate::dofs::{CONSTRAINED, PressureLayout};
use crate::linsolve::{LdltSolver, norm};
use crate::problem::Problem;
use crate::state::State;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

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
}

/// The history of a solve.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SolveReport {
    /// Accepted steps.
    pub steps: Vec<StepReport>,
    /// Every iteration, including those of rejected steps.
    pub iterations: Vec<IterationReport>,
    /// Number of cut-backs.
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
        /// Why.
        reason: String,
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
}

/// The elimination order of the free unknowns: AMD on the graph of mesh nodes (two nodes are
/// adjacent when they share an element), each node expanded to its displacement unknowns and
/// then its pressure unknown (an element pressure goes after the element's last node). A
/// pressure is thus never eliminated before the displacements it constrains, so its pivot is a
/// (non-zero) Schur complement instead of the zero diagonal of the saddle point.
///
/// The node graph is ordered by `problem.settings.ordering`; [`node_block_ordering_with`] takes
/// it explicitly.
pub fn node_block_ordering(
    problem: &Problem,
    layout: &crate::dofs::DofLayout,
) -> Result<Vec<usize>, MechanicsError> {
    node_block_ordering_with(problem, layout, problem.settings.ordering)
}

/// [`node_block_ordering`] with the node-graph ordering given (to compare orderings on one
/// problem, e.g. in the benchmarks).
pub fn node_block_ordering_with(
    problem: &Problem,
    layout: &crate::dofs::DofLayout,
    ordering: crate::problem::Ordering,
) -> Result<Vec<usize>, MechanicsError> {
    let mesh = &problem.mesh;
    let nn = mesh.n_nodes();
    let mut adj: Vec<Vec<usize>> = vec![Vec::new(); nn];
    for el in mesh.elements() {
        for &a in el {
            for &b in el {
                if a != b {
                    adj[a].push(b);
                }
            }
        }
    }
    for a in adj.iter_mut() {
        a.sort_unstable();
        a.dedup();
    }
    let order = match ordering {
        crate::problem::Ordering::Amd => crate::linsolve::amd_order(&adj)?,
        crate::problem::Ordering::NestedDissection => {
            let pos: Vec<[f64; 3]> = mesh
                .node_positions()
                .iter()
                .map(|p| [p.x, p.y, p.z])
                .collect();
            crate::linsolve::nested_dissection_order(&adj, &pos, 64)?
        }
    };
    let mut rank = vec![0usize; nn];
    for (k, &n) in order.iter().enumerate() {
        rank[n] = k;
    }
    let mut keyed: Vec<(usize, u8, usize)> = Vec::with_capacity(layout.n_free);
    for (k, &f) in layout.free_index.iter().enumerate() {
        if f == CONSTRAINED {
            continue;
        }
        let key = if k < layout.n_u {
            (rank[mesh.dofs()[k / 3].node], 0u8, k)
        } else {
            let i = k - layout.n_u;
            let r = match layout.pressure {
                PressureLayout::Nodal => rank[i],
                _ => mesh.elements()[i]
                    .iter()
                    .map(|&n| rank[n])
                    .max()
                    .unwrap_or(0),
            };
            (r, 1u8, k)
        };
        keyed.push((key.0, key.1, f as usize));
    }
    keyed.sort_unstable();
    Ok(keyed.into_iter().map(|(_, _, f)| f).collect())
}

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
    layout: &crate::dofs::DofLayout,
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

/// The Newton solver of a problem.
pub struct Solver<'p> {
    problem: &'p Problem,
    assembler: Assembler,
    linear: Option<LdltSolver>,
    lu: Option<crate::linsolve::LuSolver>,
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
    pub fn reports_at(&self, state: &State) -> Vec<serde_json::Value> {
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

    fn converged(&self, r: &[f64]) -> bool {
        let tol = self.problem.settings.tolerance;
        let (a, b) = self.norms(r);
        a <= tol * self.force_scale && b <= tol * self.volume_scale
    }

    fn factor_and_solve(
        &mut self,
        rhs: &mut [f64],
        timing: &mut SolveReport,
    ) -> Result<(), MechanicsError> {
        let t = Instant::now();
        if let Some(upper) = self.assembler.upper.as_ref() {
            if self.lu.is_none() {
                self.lu = Some(crate::linsolve::LuSolver::analyse(&self.assembler.matrix)?);
            }
            let lu = self.lu.as_mut().expect("analysed");
            lu.factorize(&self.assembler.matrix, upper)?;
            lu.solve(rhs, 4)?;
            timing.solve_time_s += t.elapsed().as_secs_f64();
            return Ok(());
        }
        if self.linear.is_none() {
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
            let threads = if self.problem.settings.parallel_factorization {
                self.assembler.threads()
            } else {
                1
            };
            let solver =
                LdltSolver::analyse(&self.assembler.matrix, signs, Some(ordering), threads)?;
            timing.factor_entries = solver.factor_len();
            self.linear = Some(solver);
        }
        let lin = self.linear.as_mut().expect("analysed");
        lin.factorize(&self.assembler.matrix)?;
        lin.solve(&self.assembler.matrix, rhs, 4)?;
        timing.solve_time_s += t.elapsed().as_secs_f64();
        Ok(())
    }

    /// Solve with the current factorisation (modified Newton), without refactorising.
    fn solve_only(
        &mut self,
        rhs: &mut [f64],
        timing: &mut SolveReport,
    ) -> Result<(), MechanicsError> {
        let t = Instant::now();
        if let Some(lu) = self.lu.as_mut() {
            lu.solve(rhs, 4)?;
        } else if let Some(lin) = self.linear.as_mut() {
            lin.solve(&self.assembler.matrix, rhs, 4)?;
        } else {
            return Err(MechanicsError::LinearSolver(
                "no factorisation to reuse".into(),
            ));
        }
        timing.solve_time_s += t.elapsed().as_secs_f64();
        Ok(())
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
        let mut report = SolveReport {
            free_unknowns: self.assembler.layout.n_free,
            ..Default::default()
        };
        let mut z = self.unknowns_of(&start);
        let mut lam = start.load_factor;
        let dlam0 = (1.0 / settings.load_steps as f64).min(settings.max_step);
        let mut dlam = dlam0;
        let mut step = 0usize;
        let prescribed: Vec<(usize, f64)> = self
            .assembler
            .layout
            .prescribed
            .iter()
            .map(|(&k, &v)| (k, v))
            .collect();
        let mut last_residual: Option<Vec<f64>> = None;
        let fail =
            |error: MechanicsError, z: &[f64], lam: f64, report: &mut SolveReport, s: &Self| {
                report.wall_time_s = t0.elapsed().as_secs_f64();
                Box::new(SolveFailure {
                    error,
                    last_converged: s.state_of(z, lam),
                    report: report.clone(),
                })
            };
        while lam < 1.0 - 1e-12 {
            let lam_new = (lam + dlam).min(1.0);
            let z_old = z.clone();
            let mut lift = vec![0.0; z.len()];
            let mut any_lift = false;
            for &(k, v) in &prescribed {
                let target = lam_new * v;
                lift[k] = target - z_old[k];
                any_lift |= lift[k] != 0.0;
                z[k] = target;
            }
            observer(&SolverEvent::StepStarted {
                step: step + 1,
                load_factor: lam_new,
            });
            let begin = self.ctx_call(&z_old, lam_new, |cs, ctx| {
                for c in cs.iter_mut() {
                    c.begin_step(ctx)?;
                }
                Ok::<(), MechanicsError>(())
            });
            let outcome = begin.and_then(|_| {
                self.solve_step(
                    &mut z,
                    &z_old,
                    lam_new,
                    step + 1,
                    if any_lift { Some(lift) } else { None },
                    &mut report,
                    observer,
                )
            });
            match outcome {
                Ok((its, augs, residual)) => {
                    let end = self.ctx_call(&z, lam_new, |cs, ctx| {
                        for c in cs.iter_mut() {
                            c.end_step(ctx)?;
                        }
                        Ok::<(), MechanicsError>(())
                    });
                    if let Err(e) = end {
                        return Err(fail(e, &z_old, lam, &mut report, self));
                    }
                    step += 1;
                    lam = lam_new;
                    let sr = StepReport {
                        step,
                        load_factor: lam,
                        iterations: its,
                        augmentations: augs,
                    };
                    observer(&SolverEvent::StepConverged(&sr));
                    report.steps.push(sr);
                    last_residual = Some(residual);
                    dlam = grown_step(dlam, dlam0, its, &settings);
                }
                Err(e) => {
                    z = z_old;
                    for c in self.contributions.iter_mut() {
                        c.reject_step();
                    }
                    if let MechanicsError::Interrupted { .. } = e {
                        return Err(fail(
                            MechanicsError::Interrupted {
                                last_converged: lam,
                            },
                            &z,
                            lam,
                            &mut report,
                            self,
                        ));
                    }
                    if !e.is_recoverable() {
                        return Err(fail(e, &z, lam, &mut report, self));
                    }
                    report.cutbacks += 1;
                    observer(&SolverEvent::CutBack {
                        load_factor: lam_new,
                        reason: e.to_string(),
                    });
                    dlam *= 0.5;
                    if dlam < settings.min_step {
                        let err = MechanicsError::StepTooSmall {
                            min_step: settings.min_step,
                            attempted: lam_new,
                            last_converged: lam,
                            reason: e.to_string(),
                        };
                        return Err(fail(err, &z, lam, &mut report, self));
                    }
                }
            }
        }
        let residual = match last_residual {
            Some(r) => r,
            None => match self.assembler.assemble(
                self.problem,
                &z,
                lam,
                false,
                None,
                &self.contributions,
            ) {
                Ok(a) => a.residual,
                Err(e) => return Err(fail(e, &z, lam, &mut report, self)),
            },
        };
        report.wall_time_s = t0.elapsed().as_secs_f64();
        Ok(Solution {
            state: self.state_of(&z, 1.0f64.min(lam.max(start.load_factor))),
            report,
            residual,
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn solve_step(
        &mut self,
        z: &mut Vec<f64>,
        z_old: &[f64],
        lambda: f64,
        step: usize,
        lift: Option<Vec<f64>>,
        report: &mut SolveReport,
        observer: &mut Observer<'_>,
    ) -> Result<(usize, usize, Vec<f64>), MechanicsError> {
        let mut total_its = 0usize;
        let mut augs = 0usize;
        let mut lift = lift;
        loop {
            let (its, residual) =
                self.newton(z, z_old, lambda, step, lift.take(), report, observer)?;
            total_its += its;
            let again = self.ctx_call(z, lambda, |cs, ctx| {
                let mut again = false;
                for c in cs.iter_mut() {
                    again |= c.augment(ctx)?;
                }
                Ok::<bool, MechanicsError>(again)
            })?;
            if !again {
                return Ok((total_its, augs, residual));
            }
            augs += 1;
            if augs > 50 {
                return Err(MechanicsError::Diverged {
                    load_factor: lambda,
                    iterations: total_its,
                    reason: "augmentations did not settle within 50 passes".into(),
                });
            }
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn newton(
        &mut self,
        z: &mut Vec<f64>,
        z_old: &[f64],
        lambda: f64,
        step: usize,
        lift: Option<Vec<f64>>,
        report: &mut SolveReport,
        observer: &mut Observer<'_>,
    ) -> Result<(usize, Vec<f64>), MechanicsError> {
        let problem = self.problem;
        let settings = &problem.settings;
        let mut it = 0usize;
        let mut energy_norm = 0.0;
        let mut alpha = 1.0;
        let mut nonmonotone = 0usize;
        let mut current: Vec<f64>;
        let record = |s: &Self, it: usize, r: &[f64], en: f64, a: f64, report: &mut SolveReport| {
            let (ru, rp) = s.norms(r);
            let rep = IterationReport {
                step,
                iteration: it,
                load_factor: lambda,
                residual_displacement: ru,
                residual_pressure: rp,
                energy_norm: en,
                line_search: a,
            };
            report.iterations.push(rep.clone());
            rep
        };
        if let Some(lift) = lift {
            // consistent predictor from the converged state with the prescribed increments
            let mut z_pred = z_old.to_vec();
            let t = Instant::now();
            let a = self.assembler.assemble(
                problem,
                &z_pred,
                lambda,
                true,
                Some(&lift),
                &self.contributions,
            )?;
            report.assembly_time_s += t.elapsed().as_secs_f64();
            let mut rhs: Vec<f64> = self.assembler.free_part(&a.residual);
            rhs.iter_mut().for_each(|v| *v = -*v);
            let r0 = rhs.clone();
            self.factor_and_solve(&mut rhs, report)?;
            energy_norm = rhs.iter().zip(&r0).map(|(a, b)| a * b).sum::<f64>().abs();
            self.apply_update(&mut z_pred, &rhs, 1.0);
            for (k, d) in lift.iter().enumerate() {
                if *d != 0.0 {
                    z_pred[k] += d;
                }
            }
            let t = Instant::now();
            let a = self.assembler.assemble(
                problem,
                &z_pred,
                lambda,
                false,
                None,
                &self.contributions,
            )?;
            report.assembly_time_s += t.elapsed().as_secs_f64();
            *z = z_pred;
            current = a.residual;
            it = 1;
            report.newton_iterations += 1;
        } else {
            let t = Instant::now();
            current = self
                .assembler
                .assemble(problem, z, lambda, false, None, &self.contributions)?
                .residual;
            report.assembly_time_s += t.elapsed().as_secs_f64();
        }
        let debug = std::env::var("MAMMA_DEBUG_NEWTON").is_ok();
        let mut history: Vec<f64> = Vec::new();
        let mut factor_fresh_for_step = false;
        loop {
            let rep = record(self, it, &current, energy_norm, alpha, report);
            if debug {
                eprintln!(
                    "newton: lambda {lambda:.5} it {it} |R_u| {:.3e} |R_p| {:.3e} alpha {alpha:.3} energy {energy_norm:.3e}",
                    rep.residual_displacement, rep.residual_pressure
                );
            }
            observer(&SolverEvent::Iteration(&rep));
            if self.converged(&current) && it > 0 {
                return Ok((it, current));
            }
            if self.converged(&current) && it == 0 {
                return Ok((0, current));
            }
            // stagnation: no halving of |R_u| over the last three iterations, residual small
            let (ru, rp) = self.norms(&current);
            history.push(ru);
            let st = settings.stall_tolerance;
            if st > 0.0
                && history.len() >= 4
                && ru > 0.5 * history[history.len() - 4]
                && ru <= st * self.force_scale
                && rp <= st * self.volume_scale
            {
                report.stagnated_steps += 1;
                return Ok((it, current));
            }
            if let Some(flag) = &self.interrupt
                && flag.load(Ordering::Relaxed)
            {
                return Err(MechanicsError::Interrupted {
                    last_converged: f64::NAN,
                });
            }
            if it >= settings.max_iterations {
                let (ru, rp) = self.norms(&current);
                return Err(MechanicsError::Diverged {
                    load_factor: lambda,
                    iterations: it,
                    reason: format!(
                        "residual still {ru:.3e} N / {rp:.3e} m^3 after {it} iterations"
                    ),
                });
            }
            // modified Newton: keep the last factorisation while it still contracts the residual
            // by 4x per iteration (no tangent assembly, no factorisation)
            let reuse = settings.newton == crate::problem::NewtonKind::Modified
                && factor_fresh_for_step
                && history.len() >= 2
                && history[history.len() - 1] < 0.25 * history[history.len() - 2];
            let residual_now = if reuse {
                current.clone()
            } else {
                let t = Instant::now();
                let a =
                    self.assembler
                        .assemble(problem, z, lambda, true, None, &self.contributions)?;
                report.assembly_time_s += t.elapsed().as_secs_f64();
                a.residual
            };
            let mut dz: Vec<f64> = self.assembler.free_part(&residual_now);
            dz.iter_mut().for_each(|v| *v = -*v);
            let r0 = dz.clone();
            if reuse {
                self.solve_only(&mut dz, report)?;
                report.reused_factorisations += 1;
            } else {
                self.factor_and_solve(&mut dz, report)?;
                factor_fresh_for_step = true;
            }
            energy_norm = dz.iter().zip(&r0).map(|(a, b)| a * b).sum::<f64>().abs();
            let m0 = self.merit(&residual_now);
            alpha = 1.0;
            let mut accepted: Option<(Vec<f64>, Vec<f64>)> = None;
            // the best trial so far (smallest merit), used when no trial decreases the merit:
            // contact activity changes make the residual non-smooth, and a monotone line search
            // then stalls at a kink although the full step is good
            let mut best: Option<(f64, f64, Vec<f64>, Vec<f64>)> = None;
            let mut last_err: Option<MechanicsError> = None;
            // up to 6 residual evaluations; trials that fail recoverably (an inverted Gauss
            // point: the step is too long, not wrong) do not count, down to alpha = 2^-11
            let tries = if settings.line_search { 6 } else { 1 };
            let max_trials = if settings.line_search { 12 } else { 1 };
            let mut evaluated = 0usize;
            for _ in 0..max_trials {
                if evaluated >= tries {
                    break;
                }
                let mut z_try = z.clone();
                self.apply_update(&mut z_try, &dz, alpha);
                let t = Instant::now();
                let r = self.assembler.assemble(
                    problem,
                    &z_try,
                    lambda,
                    false,
                    None,
                    &self.contributions,
                );
                report.assembly_time_s += t.elapsed().as_secs_f64();
                match r {
                    Ok(r) => {
                        evaluated += 1;
                        let m = self.merit(&r.residual);
                        if !settings.line_search || m <= (1.0 - 1e-4 * alpha) * m0 || m0 == 0.0 {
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
                alpha *= 0.5;
            }
            if accepted.is_none()
                && let Some((m, a, zt, r)) = best
                && m.is_finite()
                && m <= 1e2 * m0
            {
                nonmonotone += 1;
                if nonmonotone <= 3 {
                    alpha = a;
                    accepted = Some((zt, r));
                }
            }
            it += 1;
            report.newton_iterations += 1;
            match accepted {
                Some((zt, r)) => {
                    *z = zt;
                    current = r;
                }
                None => {
                    return Err(last_err.unwrap_or(MechanicsError::Diverged {
                        load_factor: lambda,
                        iterations: it,
                        reason: "line search found no decrease of the residual".into(),
                    }));
                }
            }
        }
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

#[cfg(test)]
mod tests {
    use super::grown_step;
    use crate::SolverSettings;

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
