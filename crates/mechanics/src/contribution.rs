//! Hooks through which other layers (contact) add terms to the residual and tangent without
//! the mechanics layer depending on them.
//!
//! A [`Contribution`] sees the current state and writes *element-local* residuals and tangents
//! (in the displacement layout of one element, `3 * functions` entries, component fastest) into
//! an [`ElementSink`]; the assembler applies the element's dof weights and scatters them into the
//! fixed sparsity pattern, so a contribution coupling only dofs of one element (a rigid plate
//! acting on a skin face) needs no change of the pattern.
//!
//! Sign convention: the residual is `internal - external` force; a contribution adds its part of
//! `dPi/du` (e.g. a contact penalty force pushing the skin out of a plate enters with the sign of
//! the gradient of the penalty energy).

use crate::MechanicsError;
use crate::dofs::DofLayout;
use crate::problem::Problem;
use mamma_hermite::LocalFace;
use nalgebra::{DMatrix, Vector3};
use serde::{Deserialize, Serialize};

/// What a contribution sees.
pub struct ContributionContext<'a> {
    /// The problem.
    pub problem: &'a Problem,
    /// Unknown numbering.
    pub layout: &'a DofLayout,
    /// Current displacement coefficients, one per mesh dof \[m\].
    pub displacement: &'a [Vector3<f64>],
    /// Current geometry coefficients `X + u`, one per mesh dof \[m\].
    pub geometry: &'a [Vector3<f64>],
    /// Load factor of the step being solved (0 to 1).
    pub load_factor: f64,
    /// Whether tangents are requested.
    pub tangent: bool,
}

/// A contribution over explicit global unknowns: `(unknowns, residual, tangent)`.
pub type GlobalEntry = (Vec<usize>, Vec<f64>, Option<DMatrix<f64>>);

/// Collects contributions: element-local ones, and ones over explicit lists of global
/// displacement unknowns (for terms coupling several elements, declared beforehand through
/// [`Contribution::coupling_groups`] so that the sparsity pattern holds them).
#[derive(Default, Debug)]
pub struct ElementSink {
    /// `(element, residual, tangent)`; the residual has `3 * functions` entries, the tangent (when
    /// requested) is square of that size.
    pub entries: Vec<(usize, Vec<f64>, Option<DMatrix<f64>>)>,
    /// `(unknowns, residual, tangent)` in global unknown numbering (`3 * dof + component`).
    pub global: Vec<GlobalEntry>,
}

impl ElementSink {
    /// Add a local residual (and tangent) of element `e`.
    pub fn add(&mut self, e: usize, residual: Vec<f64>, tangent: Option<DMatrix<f64>>) {
        self.entries.push((e, residual, tangent));
    }

    /// Add a residual (and tangent) over explicit global displacement unknowns.
    pub fn add_global(
        &mut self,
        unknowns: Vec<usize>,
        residual: Vec<f64>,
        tangent: Option<DMatrix<f64>>,
    ) {
        self.global.push((unknowns, residual, tangent));
    }
}

/// A term added to the virtual work (contact with rigid plates, ...).
///
/// Reports reach callers typed, through [`Contribution::report`] and
/// [`Contribution::surface_pressure`]. A caller that built a concrete contribution and needs its
/// own API back (a test sampling the contact set's points) can upcast `&dyn Contribution` to
/// `&dyn Any` and downcast there; library layers above do not.
pub trait Contribution: std::any::Any + Send + Sync {
    /// A short name for reports.
    fn name(&self) -> String;

    /// Groups of mesh dofs whose displacement unknowns this contribution couples across elements
    /// (all pairs within a group enter the sparsity pattern). Default none.
    fn coupling_groups(&self, _problem: &Problem) -> Vec<Vec<usize>> {
        Vec::new()
    }

    /// Add this term's residual (and tangent when `ctx.tangent`) for the state in `ctx`; return
    /// its energy (or 0 if it has none) \[J\]. Must be a pure function of `ctx` and the
    /// contribution's state at the last [`Contribution::begin_step`] / [`Contribution::augment`].
    fn assemble(
        &self,
        ctx: &ContributionContext<'_>,
        sink: &mut ElementSink,
    ) -> Result<f64, MechanicsError>;

    /// A load step towards `ctx.load_factor` starts from the converged state in `ctx`.
    fn begin_step(&mut self, _ctx: &ContributionContext<'_>) -> Result<(), MechanicsError> {
        Ok(())
    }

    /// After Newton converged: update internal variables (augmented-Lagrangian multipliers...);
    /// return `true` if the state must be re-equilibrated with the new values.
    fn augment(&mut self, _ctx: &ContributionContext<'_>) -> Result<bool, MechanicsError> {
        Ok(false)
    }

    /// Between two Newton iterations of a load step, at the state in `ctx` whose displacement
    /// residual is `residual` (its norm over the solver's force scale `mu0 V0^(2/3)`): update
    /// internal variables early (augmented-Lagrangian multipliers interleaved with Newton rather
    /// than after it has converged); return `true` if they changed, and the solver then
    /// re-evaluates the residual before the next iteration. [`Contribution::augment`] is still
    /// called when Newton converges. Default: nothing (`false`).
    fn between_iterations(
        &mut self,
        _ctx: &ContributionContext<'_>,
        _residual: f64,
    ) -> Result<bool, MechanicsError> {
        Ok(false)
    }

    /// The step is accepted at the state in `ctx`.
    fn end_step(&mut self, _ctx: &ContributionContext<'_>) -> Result<(), MechanicsError> {
        Ok(())
    }

    /// The step was rejected (cut back): forget what `begin_step` / `augment` changed.
    fn reject_step(&mut self) {}

    /// Whether this contribution carries history from one accepted load step to the next
    /// (frictional slip), so that the answer depends on the path and every step must converge
    /// to the full tolerance (`SolverSettings::step_tolerance` is then not used). Default false.
    fn path_dependent(&self) -> bool {
        false
    }

    /// Whether this contribution's tangent is symmetric. A non-symmetric one (frictional slip with
    /// its consistent linearisation) makes the solver assemble both triangles and factorise with
    /// sparse LU instead of LDL^T. Default true.
    fn symmetric(&self) -> bool {
        true
    }

    /// For a non-symmetric tangent ([`Contribution::symmetric`] `false`): add to `sink`, per
    /// element, the correction `K_s - K` that turns the element tangent `K` added by
    /// [`Contribution::assemble`] at the state in `ctx` into a symmetric approximation `K_s`
    /// (frictional slip without its non-symmetric term). The solver factorises the tangent so
    /// corrected by `LDL^T` and uses it to precondition GMRES on the exact tangent
    /// ([`crate::NonSymmetricSolver::SymmetricPartGmres`]). Only element tangents are read
    /// (residuals and global entries are ignored). Return `false` when there is none (the
    /// default): the solver then preconditions with the tangent's symmetric part.
    fn symmetric_correction(
        &self,
        _ctx: &ContributionContext<'_>,
        _sink: &mut ElementSink,
    ) -> Result<bool, MechanicsError> {
        Ok(false)
    }

    /// Rigid translations this contribution resists (e.g. a plate along its normal), for the
    /// under-constraint check before the first solve. Default none.
    fn resisted_translations(&self) -> Vec<Vector3<f64>> {
        Vec::new()
    }

    /// What the last [`Contribution::augment`] pass did, reported by the solver to its observer
    /// ([`crate::SolverEvent::Augmented`]). Default `None`.
    fn last_augmentation(&self) -> Option<AugmentationPass> {
        None
    }

    /// Normal pressure \[Pa\] this contribution applies on the deformed surface at face
    /// coordinates `st` of the boundary face `(element, face)` at the state in `ctx` (contact
    /// pressure of a plate, for output); `None` when the face is not one of its surfaces.
    /// Default `None`.
    fn surface_pressure(
        &self,
        _ctx: &ContributionContext<'_>,
        _element: usize,
        _face: LocalFace,
        _st: [f64; 2],
    ) -> Option<f64> {
        None
    }

    /// A typed summary of the state in `ctx` (forces on the obstacles, contact areas,
    /// penetrations, boundary faces passing through an obstacle), for reports. Default empty.
    fn report(&self, _ctx: &ContributionContext<'_>) -> ContributionReport {
        ContributionReport::default()
    }
}

/// What a contribution reports about a (converged) state: one [`ObstacleReport`] per rigid
/// obstacle it models (a compression plate) and the boundary faces that pass through an
/// obstacle without being one of its contact surfaces.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ContributionReport {
    /// One report per obstacle, in the contribution's order.
    pub obstacles: Vec<ObstacleReport>,
    /// Boundary faces outside the contact surfaces that penetrate an obstacle.
    pub uncovered: Vec<UncoveredPenetration>,
}

/// Summary of one rigid obstacle (a compression plate) at a state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObstacleReport {
    /// Obstacle name.
    pub name: String,
    /// Force the body exerts on the obstacle \[N\] (3-vector).
    pub force: [f64; 3],
    /// Its component along the obstacle normal, pointing away from the body \[N\] (positive
    /// when compressing).
    pub normal_force: f64,
    /// Magnitude of the in-plane component \[N\].
    pub tangential_force: f64,
    /// Deformed skin area in contact \[m^2\].
    pub contact_area: f64,
    /// Deformed area of the sticking points \[m^2\] (all of `contact_area` when frictionless).
    pub stick_area: f64,
    /// Deformed area of the slipping points \[m^2\].
    pub slip_area: f64,
    /// Largest accumulated tangential slip of a point in contact \[m\].
    pub max_slip: f64,
    /// Largest penetration of the surface \[m\], checked on a grid of every contact face under
    /// the obstacle (0 when separated).
    pub max_penetration: f64,
    /// Largest penetration at the enforcement points \[m\].
    pub point_penetration: f64,
    /// Whether the surface penetration (`max_penetration`) is within the tolerance.
    pub tolerance_met: bool,
    /// Number of enforcement points in contact.
    pub active_points: usize,
    /// Obstacle centre at the state \[m\].
    pub position: [f64; 3],
}

/// Boundary faces that are not contact surfaces of an obstacle but pass through it: the state
/// is unphysical there (add their face set to the obstacle's surfaces).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UncoveredPenetration {
    /// Obstacle name.
    pub obstacle: String,
    /// Number of offending boundary faces.
    pub faces: usize,
    /// Largest depth below the obstacle surface \[m\].
    pub depth: f64,
}

/// What one augmentation pass of a contribution did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AugmentationPass {
    /// Largest penetration after the pass \[m\].
    pub worst_penetration: f64,
    /// The normal penalty of the next pass \[Pa/m\] (raised when the augmentation stalled).
    pub penalty: f64,
}
