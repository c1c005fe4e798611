//! The inverse formulation solved by Newton's method with load stepping and a line search.
//!
//! The load factor goes from 0 (where `X = x` and `p = 0` solve the equations when no support
//! is displaced) to 1; gravity, tractions and prescribed support displacements scale with it.
//! Each step is solved by Newton on the non-symmetric inverse tangent (sparse LU of the mechanics
//! layer) with a backtracking line search on the scaled residual; a step that fails (an inverted
//! reference element, a diverged or non-finite iteration, a singular matrix) is halved, one that
//! converged in at most [`FAST_STEP_ITERATIONS`] grows by [`STEP_GROWTH`]. The settings are the
//! problem's [`mamma_mechanics::SolverSettings`]: `tolerance`, `max_iterations`, `line_search`,
//! `load_steps`, `min_step`, `max_step`.
//!
//! Converged when `|R_u| <= tol mu0 V^(2/3)` \[N\] and `|R_p| <= tol V` \[m^3\] over the free
//! unknowns, `V` the loaded volume (the reference volume of an incompressible body). A step
//! whose residual stagnates below `stall_tolerance` of the scales (no halving over three
//! iterations: the round-off floor of a nearly singular tangent) is accepted before the full
//! load (counted in [`UnloadReport::stagnated_steps`]) and is an error at the full load.

use crate::assembly::InverseAssembler;
use crate::{LoadedBody, Method, UnloadError, UnloadFailure, UnloadReport, Unloaded};
use mamma_hermite::Mesh;
use mamma_mechanics::dofs::CONSTRAINED;
use mamma_mechanics::linsolve::LuSolver;
use mamma_mechanics::{IterationReport, MechanicsError};
use nalgebra::Vector3;
use std::time::Instant;

/// A step that converged in at most this many Newton iterations lets the next one grow.
pub const FAST_STEP_ITERATIONS: usize = 4;
/// Growth factor of the load step after a fast step.
pub const STEP_GROWTH: f64 = 1.5;
/// Line-search trials that evaluate a residual (trials that invert an element do not count).
const LINE_SEARCH_TRIALS: usize = 6;
/// Line-search halvings at most (down to `2^-11`).
const LINE_SEARCH_HALVINGS: usize = 12;
/// Iterative-refinement steps of each linear solve.
const REFINEMENT_STEPS: usize = 4;

/// The Newton solver of the inverse problem of one loaded body.
#[derive(Debug)]
pub struct InverseSolver<'b> {
    body: &'b LoadedBody,
    assembler: InverseAssembler,
    lu: Option<LuSolver>,
    force_scale: f64,
    volume_scale: f64,
}

/// Where a load step ended.
struct StepOutcome {
    iterations: usize,
}

impl<'b> InverseSolver<'b> {
    /// Numbering, pattern and scales for `body`.
    pub fn new(body: &'b LoadedBody) -> Result<Self, UnloadError> {
        let problem = body.problem();
        let assembler = InverseAssembler::new(problem)?;
        let v = problem.mesh.volume(problem.quadrature());
        Ok(Self {
            body,
            assembler,
            lu: None,
            force_scale: problem.shear_modulus() * v.powf(2.0 / 3.0),
            volume_scale: v,
        })
    }

    /// The assembler (numbering, pattern).
    pub fn assembler(&self) -> &InverseAssembler {
        &self.assembler
    }

    /// Mutable access to the assembler (tests, benchmarks).
    pub fn assembler_mut(&mut self) -> &mut InverseAssembler {
        &mut self.assembler
    }

    /// Force scale `mu0 V^(2/3)` \[N\] of the convergence test.
    pub fn force_scale(&self) -> f64 {
        self.force_scale
    }

    /// Find the reference: from `U = 0` at load factor 0 to load factor 1.
    pub fn unload(&mut self) -> Result<Unloaded, Box<UnloadFailure>> {
        let t0 = Instant::now();
        let settings = self.body.problem().settings.clone();
        let mut report = UnloadReport::new(Method::Inverse);
        report.free_unknowns = self.assembler.layout.n_free;
        let mut z = vec![0.0; self.assembler.layout.n_total()];
        let (mut lam, dlam0) = (
            0.0,
            (1.0 / settings.load_steps as f64).min(settings.max_step),
        );
        let mut dlam = dlam0;
        // the first inverted reference since the last accepted step: the most telling failure
        // of a cut-back cascade (smaller steps then fail for the nearly degenerate reference)
        let mut inverted: Option<(MechanicsError, f64)> = None;
        while lam < 1.0 - 1e-12 {
            let lam_new = (lam + dlam).min(1.0);
            let (mut z_new, lift) = self.with_prescribed(&z, lam_new);
            match self.solve_step(&mut z_new, &z, lam_new, lift, &mut report) {
                Ok(out) => {
                    z = z_new;
                    lam = lam_new;
                    inverted = None;
                    report.load_steps += 1;
                    if out.iterations <= FAST_STEP_ITERATIONS {
                        dlam = (dlam * STEP_GROWTH).min(settings.max_step);
                    }
                }
                Err(e) if e.is_recoverable() => {
                    report.cutbacks += 1;
                    dlam *= 0.5;
                    if inverted.is_none() && matches!(e, MechanicsError::InvertedElement { .. }) {
                        inverted = Some((e.clone(), lam_new));
                    }
                    if dlam < settings.min_step {
                        let (e, at) = inverted.take().unwrap_or((e, lam_new));
                        let err = self.final_error(e, lam, at, &report);
                        return Err(self.failure(err, &z, report, t0));
                    }
                }
                Err(e) => {
                    let err = self.final_error(e, lam, lam_new, &report);
                    return Err(self.failure(err, &z, report, t0));
                }
            }
        }
        report.wall_time_s = t0.elapsed().as_secs_f64();
        let n_u = self.assembler.layout.n_u;
        match self.reference_mesh(&z) {
            Ok(reference) => Ok(Unloaded {
                reference,
                pressure: z[n_u..].to_vec(),
                report,
            }),
            Err(e) => Err(self.failure(e, &z, report, t0)),
        }
    }

    /// The reference mesh `X = x - U` of an unknown vector.
    pub fn reference_mesh(&self, z: &[f64]) -> Result<Mesh, UnloadError> {
        let mesh = &self.body.problem().mesh;
        let x: Vec<Vector3<f64>> = mesh
            .geometry()
            .iter()
            .enumerate()
            .map(|(g, x)| x - Vector3::new(z[3 * g], z[3 * g + 1], z[3 * g + 2]))
            .collect();
        Ok(mesh.with_geometry(x)?)
    }

    /// `z` with the constrained unknowns at their values for load factor `lambda`, and the
    /// increments (the lift of the consistent predictor) when any is non-zero.
    fn with_prescribed(&self, z: &[f64], lambda: f64) -> (Vec<f64>, Option<Vec<f64>>) {
        let mut z_new = z.to_vec();
        let mut lift = vec![0.0; z.len()];
        let mut any = false;
        for (&k, &v) in &self.assembler.layout.prescribed {
            lift[k] = lambda * v - z[k];
            any |= lift[k] != 0.0;
            z_new[k] = lambda * v;
        }
        (z_new, any.then_some(lift))
    }

    fn failure(
        &self,
        error: UnloadError,
        z: &[f64],
        mut report: UnloadReport,
        t0: Instant,
    ) -> Box<UnloadFailure> {
        report.wall_time_s = t0.elapsed().as_secs_f64();
        let last = self
            .reference_mesh(z)
            .unwrap_or_else(|_| self.body.problem().mesh.clone());
        Box::new(UnloadFailure {
            error,
            last,
            report,
        })
    }

    /// The typed error of a solve that stopped at `attempted` with `last` converged.
    fn final_error(
        &self,
        e: MechanicsError,
        last: f64,
        attempted: f64,
        report: &UnloadReport,
    ) -> UnloadError {
        let iteration = report.newton.len();
        match e {
            MechanicsError::InvertedElement {
                element,
                gauss_point,
                det_f,
            } => UnloadError::InvertedReference {
                method: Method::Inverse,
                element,
                gauss_point,
                det: det_f,
                load_factor: attempted,
                iteration,
                last_converged: last,
            },
            e if e.is_recoverable() => {
                let residual = report
                    .newton
                    .last()
                    .map(|r| r.residual_displacement / self.force_scale)
                    .unwrap_or(f64::NAN);
                UnloadError::NotConverged {
                    method: Method::Inverse,
                    iterations: iteration,
                    residual,
                    tolerance: self.body.problem().settings.tolerance,
                    unit: "|R_u| / (mu0 V^(2/3)) of the last iteration",
                    load_factor: last,
                    reason: e.to_string(),
                }
            }
            e => e.into(),
        }
    }

    /// Newton for one load step from the converged `z_old` (constrained values already in `z`).
    fn solve_step(
        &mut self,
        z: &mut Vec<f64>,
        z_old: &[f64],
        lambda: f64,
        lift: Option<Vec<f64>>,
        report: &mut UnloadReport,
    ) -> Result<StepOutcome, MechanicsError> {
        let problem = self.body.problem();
        let settings = &problem.settings;
        let step = report.load_steps + 1;
        let mut it = 0;
        if let Some(lift) = lift {
            // consistent predictor: linearise about the converged state with the increments
            let mut z_pred = z_old.to_vec();
            let t = Instant::now();
            let a = self
                .assembler
                .assemble(problem, &z_pred, lambda, true, Some(&lift))?;
            report.assembly_time_s += t.elapsed().as_secs_f64();
            let mut dz = self.assembler.free_part(&a.residual);
            self.factor_and_solve(&mut dz, report)?;
            self.apply(&mut z_pred, &dz, 1.0);
            for (k, d) in lift.iter().enumerate() {
                z_pred[k] += d;
            }
            *z = z_pred;
            it = 1;
        }
        let (mut energy_norm, mut alpha) = (0.0, 1.0);
        let mut history = Vec::new();
        loop {
            let t = Instant::now();
            let a = self.assembler.assemble(problem, z, lambda, true, None)?;
            report.assembly_time_s += t.elapsed().as_secs_f64();
            let (ru, rp) = self.norms(&a.residual);
            report.newton.push(IterationReport {
                step,
                iteration: it,
                load_factor: lambda,
                residual_displacement: ru,
                residual_pressure: rp,
                energy_norm,
                line_search: alpha,
            });
            report.iterations = report.newton.len();
            if self.converged(ru, rp) {
                return Ok(StepOutcome { iterations: it });
            }
            history.push(ru);
            if self.stalled(&history, ru, rp) {
                if lambda < 1.0 {
                    report.stagnated_steps += 1;
                    return Ok(StepOutcome { iterations: it });
                }
                return Err(MechanicsError::Diverged {
                    load_factor: lambda,
                    iterations: it,
                    reason: format!("stagnated at {ru:.3e} N / {rp:.3e} m^3 at the full load"),
                });
            }
            if it >= settings.max_iterations {
                return Err(MechanicsError::Diverged {
                    load_factor: lambda,
                    iterations: it,
                    reason: format!("residual still {ru:.3e} N / {rp:.3e} m^3"),
                });
            }
            let r0 = self.assembler.free_part(&a.residual);
            let mut dz = r0.clone();
            self.factor_and_solve(&mut dz, report)?;
            energy_norm = dz.iter().zip(&r0).map(|(a, b)| a * b).sum::<f64>().abs();
            let t = Instant::now();
            let searched = self.line_search(z, &dz, lambda, self.merit(ru, rp));
            report.assembly_time_s += t.elapsed().as_secs_f64();
            alpha = searched?;
            it += 1;
        }
    }

    /// Backtracking on the scaled residual norm: `z += alpha dz` for the first `alpha` (halving
    /// from 1) that decreases the merit; returns `alpha`.
    fn line_search(
        &mut self,
        z: &mut [f64],
        dz: &[f64],
        lambda: f64,
        m0: f64,
    ) -> Result<f64, MechanicsError> {
        let problem = self.body.problem();
        let search = problem.settings.line_search;
        let (mut alpha, mut evaluated) = (1.0, 0);
        let mut last_err = None;
        let mut best: Option<(f64, f64)> = None;
        for _ in 0..LINE_SEARCH_HALVINGS {
            if evaluated >= LINE_SEARCH_TRIALS {
                break;
            }
            let mut z_try = z.to_vec();
            self.apply(&mut z_try, dz, alpha);
            match self
                .assembler
                .assemble(problem, &z_try, lambda, false, None)
            {
                Ok(a) => {
                    evaluated += 1;
                    let (ru, rp) = self.norms(&a.residual);
                    let m = self.merit(ru, rp);
                    if !search || m <= (1.0 - 1e-4 * alpha) * m0 {
                        z.copy_from_slice(&z_try);
                        return Ok(alpha);
                    }
                    if best.is_none_or(|b| m < b.0) {
                        best = Some((m, alpha));
                    }
                }
                Err(e) if e.is_recoverable() => last_err = Some(e),
                Err(e) => return Err(e),
            }
            alpha *= 0.5;
        }
        Err(last_err.unwrap_or(MechanicsError::Diverged {
            load_factor: lambda,
            iterations: 0,
            reason: format!(
                "line search found no decrease of the residual (best trial {:?})",
                best
            ),
        }))
    }

    /// Solve `K dz = rhs` in place for the current tangent, then negate (Newton: `K dz = -R`).
    fn factor_and_solve(
        &mut self,
        rhs: &mut [f64],
        report: &mut UnloadReport,
    ) -> Result<(), MechanicsError> {
        let t = Instant::now();
        if self.lu.is_none() {
            self.lu = Some(LuSolver::analyse(&self.assembler.lower)?);
        }
        let lu = self.lu.as_mut().expect("analysed");
        lu.factorize(&self.assembler.lower, &self.assembler.upper)?;
        lu.solve(rhs, REFINEMENT_STEPS)?;
        rhs.iter_mut().for_each(|v| *v = -*v);
        report.solve_time_s += t.elapsed().as_secs_f64();
        Ok(())
    }

    fn apply(&self, z: &mut [f64], dz_free: &[f64], alpha: f64) {
        for (k, &f) in self.assembler.layout.free_index.iter().enumerate() {
            if f != CONSTRAINED {
                z[k] += alpha * dz_free[f as usize];
            }
        }
    }

    /// Norms of the displacement and pressure residuals over the free unknowns.
    fn norms(&self, r: &[f64]) -> (f64, f64) {
        let l = &self.assembler.layout;
        let (mut su, mut sp) = (0.0, 0.0);
        for (k, &f) in l.free_index.iter().enumerate() {
            if f == CONSTRAINED {
                continue;
            }
            if k < l.n_u {
                su += r[k] * r[k];
            } else {
                sp += r[k] * r[k];
            }
        }
        (su.sqrt(), sp.sqrt())
    }

    fn merit(&self, ru: f64, rp: f64) -> f64 {
        (ru / self.force_scale).powi(2) + (rp / self.volume_scale).powi(2)
    }

    /// No halving of `|R_u|` over the last three iterations, below the stagnation tolerance
    /// (`SolverSettings::stall_tolerance`) of the scales: the round-off floor of an
    /// ill-conditioned tangent.
    fn stalled(&self, history: &[f64], ru: f64, rp: f64) -> bool {
        let st = self.body.problem().settings.stall_tolerance;
        let n = history.len();
        st > 0.0
            && n >= 4
            && ru > 0.5 * history[n - 4]
            && ru <= st * self.force_scale
            && rp <= st * self.volume_scale
    }

    fn converged(&self, ru: f64, rp: f64) -> bool {
        let tol = self.body.problem().settings.tolerance;
        ru <= tol * self.force_scale && rp <= tol * self.volume_scale
    }
}
