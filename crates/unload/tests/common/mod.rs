//! Shared fixtures of the unloading tests: the quarter phantom under gravity, solved forward,
//! and the loaded body made of its solution.
#![allow(dead_code)]

use mamma_hermite::{ElementKind, Mesh, PhantomPart, PhantomSpec, VolumeQuadrature};
use mamma_material::NeoHookean;
use mamma_mechanics::{
    BoundaryCondition, Gravity, Incompressibility, Problem, Solver, SolverSettings,
};
use mamma_unload::{GeometryDifference, LoadedBody, compare_geometries};

/// Neo-Hookean `c1` of the benchmark phantom \[Pa\].
pub const C1: f64 = 426.0;
/// Density of the benchmark phantom \[kg/m^3\].
pub const DENSITY: f64 = 1000.0;
/// Standard gravity \[m/s^2\].
pub const G: f64 = 9.81;

/// The supports of the quarter phantom: chest wall fixed, two symmetry planes.
pub fn phantom_supports() -> Vec<BoundaryCondition> {
    let sym = |faces: &str| BoundaryCondition::Symmetry {
        faces: faces.into(),
        component: None,
    };
    vec![
        BoundaryCondition::Fixed {
            faces: "chest_wall".into(),
        },
        sym("symmetry_x"),
        sym("symmetry_z"),
    ]
}

/// The quarter phantom's problem on `mesh`: gravity `[0, g, 0]` (prone `g > 0`), density
/// `density`, neo-Hookean `C1`, mixed u-p.
pub fn gravity_problem(mesh: Mesh, g: f64, density: f64) -> Problem {
    Problem::new(
        mesh,
        Box::new(NeoHookean::new(C1).unwrap()),
        Incompressibility::Mixed,
        phantom_supports(),
        Some(Gravity {
            density,
            acceleration: [0.0, g, 0.0],
        }),
        vec![],
        SolverSettings::default(),
    )
    .unwrap()
}

/// The phantom mesh at `level`.
pub fn phantom(level: usize) -> Mesh {
    PhantomSpec::level(PhantomPart::Quarter, level)
        .build(ElementKind::Hermite)
        .unwrap()
}

/// Solve `problem` forward and return the loaded mesh (same topology, deformed geometry).
pub fn solve_forward(problem: &Problem) -> Mesh {
    let mut solver = Solver::new(problem, vec![]).unwrap();
    let sol = solver
        .solve(&mut |_| {})
        .unwrap_or_else(|f| panic!("{}", f.error));
    let x = sol.state.geometry(problem);
    problem.mesh.with_geometry(x).unwrap()
}

/// The phantom at `level` solved forward under gravity `g`, as a loaded body with the same
/// loads; with the original mesh.
pub fn loaded_phantom(level: usize, g: f64, density: f64) -> (Mesh, LoadedBody) {
    let original = phantom(level);
    let loaded = solve_forward(&gravity_problem(original.clone(), g, density));
    let body = LoadedBody::new(gravity_problem(loaded, g, density)).unwrap();
    (original, body)
}

/// Round-trip error of a recovered reference against the original mesh.
pub fn round_trip_error(original: &Mesh, recovered: &Mesh) -> GeometryDifference {
    compare_geometries(
        original,
        original.geometry(),
        recovered.geometry(),
        Some("skin"),
        &VolumeQuadrature::gauss(4).unwrap(),
    )
    .unwrap()
}

/// The round-trip error in words.
pub fn describe(err: &GeometryDifference) -> String {
    format!(
        "max node distance {:.3e} m, max point distance {:.3e} m, skin RMS {:.3e} m, V/V0 - 1 = {:.2e}",
        err.max_node_distance,
        err.max_point_distance,
        err.skin_rms.unwrap_or(f64::NAN),
        err.relative_volume_change()
    )
}

/// Assert the round trip is at the solver tolerance: points within 1e-6 m, and the volume
/// within what a 1e-6 m surface error can move it.
pub fn assert_round_trip(name: &str, err: &GeometryDifference) {
    assert!(err.max_point_distance <= 1e-6, "{name}: {err:?}");
    assert!(err.skin_rms.unwrap() <= 1e-6, "{name}: {err:?}");
    assert!(
        err.relative_volume_change().abs() <= 1e-6,
        "{name}: {err:?}"
    );
}
