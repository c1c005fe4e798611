//! The quarter phantom compressed by a frictionless plate, ML (along x) and CC (along z), 37.5 %,
//! chest wall sliding, symmetry planes, at the coarse level (the three-level study is in
//! `docs/contact.md`, from the `phantom_contact` example).
use crate::common;

use mamma_contact::*;
use mamma_hermite::{ElementKind, PhantomPart, PhantomSpec};
use mamma_mechanics::*;

fn phantom_problem(level: usize) -> Problem {
    let mesh = PhantomSpec::level(PhantomPart::Quarter, level)
        .build(ElementKind::Hermite)
        .unwrap();
    let bcs = vec![
        BoundaryCondition::Symmetry {
            faces: "chest_wall".into(),
            component: Some(1),
        },
        BoundaryCondition::Symmetry {
            faces: "symmetry_x".into(),
            component: None,
        },
        BoundaryCondition::Symmetry {
            faces: "symmetry_z".into(),
            component: None,
        },
    ];
    common::benchmark_problem(mesh, bcs, SolverSettings::default())
}

fn view_plate(view: &str) -> PlateSpec {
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

#[test]
fn phantom_ml_and_cc_converge_at_the_coarse_level() {
    for view in ["ml", "cc"] {
        let p = phantom_problem(1);
        let c = ContactSet::new(&p, &[view_plate(view)], &ContactSettings::default()).unwrap();
        let mut solver = Solver::new(&p, vec![Box::new(c)]).unwrap();
        let sol = match solver.solve(&mut |_| {}) {
            Ok(s) => s,
            Err(f) => panic!("{view}: {}", f.error),
        };
        let rep = solver.reports_at(&sol.state).swap_remove(0);
        let force = rep.obstacles[0].normal_force;
        let pen = rep.obstacles[0].max_penetration;
        let vr = sol.state.volume_ratio(&p).unwrap();
        println!(
            "{view} level 1: {} unknowns, {} steps, {} iterations, {} cut-backs, plate force {force:.4} N, max penetration {pen:.2e} m, V/V0 - 1 = {:.1e}",
            sol.report.free_unknowns,
            sol.report.steps.len(),
            sol.report.newton_iterations,
            sol.report.cutbacks,
            vr - 1.0
        );
        assert!(force > 1.0 && force < 10.0);
        assert!(pen < 2e-5, "penetration {pen}");
        assert!((vr - 1.0).abs() < 1e-6);
        // the plate reached its final position and the body lies behind it
        let pos = rep.obstacles[0].position;
        let axis = if view == "ml" { 0 } else { 2 };
        assert!((pos[axis] - [0.025, 0.0, 0.050][axis]).abs() < 1e-12);
    }
}
