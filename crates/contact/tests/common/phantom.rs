//! The fitted quarter phantom's ML and CC compressions as in `examples/scenes/phantom-*.toml`
//! (benchmark material, sliding chest wall, the scenes' two load steps with the extrapolating
//! predictor, plates from touching to 37.5 %), shared by the rule tests and the
//! `contact_ordering` example. Not every test binary that includes `common` uses it.
#![allow(dead_code)]

use mamma_contact::PlateSpec;
use mamma_hermite::{ElementKind, PhantomPart, PhantomSpec};
use mamma_mechanics::{BoundaryCondition, Predictor, Problem, SolverSettings};

/// The quarter phantom at `level` with the scenes' supports and solver settings.
pub fn quarter_problem(level: usize) -> Problem {
    quarter_problem_of(PhantomSpec::level(PhantomPart::Quarter, level))
}

/// The quarter phantom's element counts before stop 29 (`core = [1, 3, 2]`, radial 2: 28
/// elements, one across x), whose coarse contact faces the rule tests were written on.
pub fn coarse_quarter() -> PhantomSpec {
    PhantomSpec {
        core: [1, 3, 2],
        radial: 2,
        ..PhantomSpec::level(PhantomPart::Quarter, 1)
    }
}

/// The phantom `spec` (a quarter) with the scenes' supports and solver settings.
pub fn quarter_problem_of(spec: PhantomSpec) -> Problem {
    let mesh = spec.build(ElementKind::Hermite).unwrap();
    let sym = |faces: &str, component| BoundaryCondition::Symmetry {
        faces: faces.into(),
        component,
    };
    let bcs = vec![
        sym("chest_wall", Some(1)),
        sym("symmetry_x", None),
        sym("symmetry_z", None),
    ];
    let settings = SolverSettings {
        load_steps: 2,
        predictor: Predictor::Extrapolate,
        ..Default::default()
    };
    super::benchmark_problem(mesh, bcs, settings)
}

/// The scene's frictionless plate of `view` (`"ml"`, anything else CC).
pub fn plate(view: &str) -> PlateSpec {
    let (normal, point, to) = match view {
        "ml" => ([-1.0, 0.0, 0.0], [0.040, 0.06, 0.04], [0.025, 0.06, 0.04]),
        _ => ([0.0, 0.0, -1.0], [0.02, 0.06, 0.080], [0.02, 0.06, 0.050]),
    };
    PlateSpec {
        name: view.into(),
        normal,
        point,
        travel: 0.0,
        to: Some(to),
        start_touching: true,
        size: None,
        t1: None,
        friction: 0.0,
    }
}
