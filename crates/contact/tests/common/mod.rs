//! Shared set-up of the contact tests.
pub mod phantom;

use mamma_hermite::Mesh;
use mamma_material::NeoHookean;
use mamma_mechanics::{BoundaryCondition, Incompressibility, Problem, SolverSettings};

/// The benchmark material (neo-Hookean, c1 = 426 Pa, exactly incompressible, mixed u-p) on
/// `mesh` with the conditions `bcs`, no body force or traction.
pub fn benchmark_problem(
    mesh: Mesh,
    bcs: Vec<BoundaryCondition>,
    settings: SolverSettings,
) -> Problem {
    Problem::new(
        mesh,
        Box::new(NeoHookean::new(426.0).unwrap()),
        Incompressibility::Mixed,
        bcs,
        None,
        vec![],
        settings,
    )
    .unwrap()
}
