//! What an unloading returns: the reference mesh and the history of the iteration.

use crate::{Method, UnloadError};
use mamma_hermite::Mesh;
use mamma_mechanics::IterationReport;
use serde::{Deserialize, Serialize};

/// One outer iteration of the fixed point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FixedPointIteration {
    /// Iteration (0 = the loaded shape taken as reference).
    pub iteration: usize,
    /// Largest distance between the forward image of the current reference and the loaded
    /// shape, at the sample points of every element \[m\].
    pub distance: f64,
    /// Newton iterations of this forward solve.
    pub forward_iterations: usize,
    /// Relaxation factor of the update that follows (Aitken), or 1.
    pub relaxation: f64,
}

/// The history of an unloading.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UnloadReport {
    /// The method.
    pub method: Method,
    /// Outer iterations (fixed point) or Newton iterations in total (inverse formulation).
    pub iterations: usize,
    /// Newton iterations of all forward solves (fixed point; 0 for the inverse formulation).
    pub forward_newton_iterations: usize,
    /// Accepted load steps (inverse formulation; 0 for the fixed point).
    pub load_steps: usize,
    /// Cut-backs of the load step (inverse formulation).
    pub cutbacks: usize,
    /// Load steps before the full load accepted on stagnation below `stall_tolerance`
    /// (inverse formulation).
    pub stagnated_steps: usize,
    /// Free unknowns of one linear system.
    pub free_unknowns: usize,
    /// The fixed-point iterations (empty for the inverse formulation).
    pub fixed_point: Vec<FixedPointIteration>,
    /// Every Newton iteration of the inverse formulation (empty for the fixed point), in the
    /// mechanics layer's format.
    pub newton: Vec<IterationReport>,
    /// Wall time \[s\].
    pub wall_time_s: f64,
    /// Time in the inverse assembly (residuals and tangents) \[s\] (inverse formulation).
    pub assembly_time_s: f64,
    /// Time in the LU factorisations and solves \[s\] (inverse formulation).
    pub solve_time_s: f64,
}

impl UnloadReport {
    pub(crate) fn new(method: Method) -> Self {
        Self {
            method,
            iterations: 0,
            forward_newton_iterations: 0,
            load_steps: 0,
            cutbacks: 0,
            stagnated_steps: 0,
            free_unknowns: 0,
            fixed_point: Vec::new(),
            newton: Vec::new(),
            wall_time_s: 0.0,
            assembly_time_s: 0.0,
            solve_time_s: 0.0,
        }
    }
}

/// A successful unloading.
#[derive(Clone, Debug)]
pub struct Unloaded {
    /// The reference (unloaded) mesh: the loaded mesh's topology with the recovered geometry.
    pub reference: Mesh,
    /// The pressure unknowns of the loaded state (mixed formulation) \[Pa\], in the layout of the
    /// mechanics layer (per node for Hermite, per element for trilinear meshes); empty otherwise.
    pub pressure: Vec<f64>,
    /// History.
    pub report: UnloadReport,
}

/// A failed unloading: the error, and the last reference reached (the last converged load step
/// of the inverse formulation, the last iterate of the fixed point), so nothing is lost.
#[derive(Clone, Debug)]
pub struct UnloadFailure {
    /// What went wrong.
    pub error: UnloadError,
    /// The last reference reached (the loaded mesh itself if nothing converged).
    pub last: Mesh,
    /// History up to the failure.
    pub report: UnloadReport,
}
