//! Load stepping: the extrapolating predictor and must-points reach the solution of the default
//! stepping; invalid stepping settings are typed errors; the METIS ordering needs fewer flops
//! than AMD on the level-3 phantom.
use mamma_hermite::{ElementKind, PhantomPart, PhantomSpec};
use mamma_mechanics::*;

mod common;

fn field_distance(a: &State, b: &State) -> f64 {
    common::field_distance(1, a, b)
}

fn solve(settings: SolverSettings) -> Solution {
    let p = common::gravity_phantom(1, 9.81, Incompressibility::Mixed, settings);
    Solver::new(&p, vec![]).unwrap().solve(&mut |_| {}).unwrap()
}

#[test]
fn extrapolating_predictor_reaches_the_linearised_predictor_solution() {
    let linearised = solve(SolverSettings::default());
    let extrapolated = solve(SolverSettings {
        predictor: Predictor::Extrapolate,
        ..Default::default()
    });
    let d = field_distance(&linearised.state, &extrapolated.state);
    println!(
        "linearised {} iterations, extrapolated {} iterations, field distance {d:.2e} m",
        linearised.report.newton_iterations, extrapolated.report.newton_iterations
    );
    assert!(d < 1e-8, "{d}");
}

#[test]
fn must_points_are_landed_on_and_returned() {
    let plain = solve(SolverSettings {
        load_steps: 1,
        ..Default::default()
    });
    let marked = solve(SolverSettings {
        load_steps: 1,
        must_points: vec![0.3, 0.7],
        ..Default::default()
    });
    let loads: Vec<f64> = marked.report.steps.iter().map(|s| s.load_factor).collect();
    assert!(loads.contains(&0.3) && loads.contains(&0.7), "{loads:?}");
    let at: Vec<f64> = marked.checkpoints.iter().map(|s| s.load_factor).collect();
    assert_eq!(at, vec![0.3, 0.7]);
    assert!(plain.checkpoints.is_empty());
    assert!(field_distance(&plain.state, &marked.state) < 1e-8);
    // the largest step is reported for the next solve's `initial_step`
    assert!((marked.report.largest_step - 0.4).abs() < 1e-12);
}

#[test]
fn invalid_stepping_settings_are_typed_errors() {
    for (settings, field) in [
        (
            SolverSettings {
                initial_step: Some(0.0),
                ..Default::default()
            },
            "initial_step",
        ),
        (
            SolverSettings {
                must_points: vec![0.5, 1.5],
                ..Default::default()
            },
            "must_points",
        ),
    ] {
        let mesh = PhantomSpec::level(PhantomPart::Quarter, 1)
            .build(ElementKind::Hermite)
            .unwrap();
        let err = Problem::new(
            mesh,
            Box::new(mamma_material::NeoHookean::new(426.0).unwrap()),
            Incompressibility::Mixed,
            vec![],
            None,
            vec![],
            settings,
        )
        .unwrap_err();
        match err {
            MechanicsError::InvalidField {
                field: ProblemField::Solver(name),
                ..
            } => assert_eq!(name, field),
            other => panic!("{field}: {other:?}"),
        }
    }
}

/// Nested dissection needs asymptotically fewer flops than minimum degree on 3D meshes
/// (George 1973; the separator of an `n^3` grid is `n^2`); at level 3 (988 nodes) the METIS
/// ordering must already beat AMD clearly (measured 0.53x, docs/performance.md).
#[test]
fn multilevel_nested_dissection_beats_amd_at_level_3() {
    let p = common::gravity_phantom(3, 9.81, Incompressibility::Mixed, SolverSettings::default());
    let a = assembly::Assembler::new(&p).unwrap();
    let flops = |o: Ordering| {
        let ord = solver::node_block_ordering_with(&p, &a.layout, o).unwrap();
        linsolve::symbolic_statistics(&a.matrix, &ord)
            .unwrap()
            .flops
    };
    let (amd, metis) = (
        flops(Ordering::Amd),
        flops(Ordering::MultilevelNestedDissection),
    );
    println!(
        "level 3: AMD {:.1} GFLOP, METIS nested dissection {:.1} GFLOP",
        amd * 1e-9,
        metis * 1e-9
    );
    assert!(metis < 0.75 * amd, "{metis} vs {amd}");
}
