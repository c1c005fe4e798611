//! Frictionless plate compressing the seed-sized block: the homogeneous solution.
use crate::common;

use mamma_contact::*;
use mamma_hermite::{BoxSpec, ElementKind};
use mamma_mechanics::*;

fn problem(n: [usize; 3], kind: ElementKind) -> Problem {
    let mesh = BoxSpec::seed_block(n).build(kind).unwrap();
    let bcs = vec![
        BoundaryCondition::Symmetry {
            faces: "x_min".into(),
            component: None,
        },
        BoundaryCondition::Symmetry {
            faces: "y_min".into(),
            component: None,
        },
        BoundaryCondition::Symmetry {
            faces: "z_min".into(),
            component: None,
        },
    ];
    common::benchmark_problem(mesh, bcs, SolverSettings::default())
}

fn plate() -> PlateSpec {
    PlateSpec {
        name: "plate".into(),
        normal: [-1.0, 0.0, 0.0],
        point: [0.080, 0.06, 0.08],
        travel: 0.030,
        size: None,
        t1: None,
        friction: 0.0,
        to: None,
        start_touching: false,
    }
}

#[test]
fn frictionless_plate_gives_the_homogeneous_block_solution() {
    for (n, kind, rule) in [
        ([1, 1, 1], ElementKind::Hermite, ContactRule::ControlNet),
        ([2, 2, 2], ElementKind::Hermite, ContactRule::ControlNet),
        ([2, 2, 2], ElementKind::Lagrange, ContactRule::ControlNet),
        // the weighted gaps of a face in full contact vanish only where the gap does
        ([2, 2, 2], ElementKind::Hermite, ContactRule::Mortar),
        ([2, 2, 2], ElementKind::Hermite, ContactRule::MortarConstant),
    ] {
        let p = problem(n, kind);
        // a penetration tolerance of 1e-8 m: the stretches are then exact to ~1e-7
        let settings = ContactSettings {
            surfaces: vec!["x_max".into()],
            tolerance: 1e-8,
            rule,
            ..Default::default()
        };
        let contact = ContactSet::new(&p, &[plate()], &settings).unwrap();
        let eps = contact.normal_penalty();
        let mut solver = Solver::new(&p, vec![Box::new(contact)]).unwrap();
        let sol = match solver.solve(&mut |_| {}) {
            Ok(s) => s,
            Err(f) => panic!("{:?} {n:?}: {}", kind, f.error),
        };
        let lx = 0.625f64;
        let ly = 1.0 / lx.sqrt();
        let mut worst: f64 = 0.0;
        for e in 0..p.mesh.n_elements() {
            for xi in [[0.1, 0.2, 0.3], [0.5, 0.5, 0.5], [1.0, 1.0, 1.0]] {
                let f = sol.state.evaluate(&p, e, xi).unwrap().f;
                let ex = nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(lx, ly, ly));
                worst = worst.max((f - ex).abs().max());
            }
        }
        // the plate report at the converged state
        let rep = &solver.reports_at(&sol.state)[0];
        let force = rep.obstacles[0].normal_force;
        let pen = rep.obstacles[0].max_penetration;
        let exact = 2.0 * 426.0 * (lx.powi(-2) - lx) * 0.120 * 0.160;
        let rel = (force - exact) / exact;
        let augs: usize = sol.report.steps.iter().map(|s| s.augmentations).sum();
        println!(
            "{kind:?} {n:?} {rule:?}: penalty {eps:.3e} Pa/m, {} steps, {} iterations, {augs} augmentations; max |F - F_exact| {worst:.2e}; plate force {force:.5} N (exact {exact:.5}, rel {rel:.2e}); max penetration {:.2e} m",
            sol.report.steps.len(),
            sol.report.newton_iterations,
            pen
        );
        assert!(worst < 1e-6, "stretch error {worst}");
        assert!(rel.abs() < 1e-3, "force error {rel}");
        assert!(pen <= 1e-8);
    }
}

#[test]
fn plate_that_never_reaches_adds_nothing_and_plate_inside_is_an_error() {
    let p = problem([1, 1, 1], ElementKind::Hermite);
    let settings = ContactSettings {
        surfaces: vec!["x_max".into()],
        ..Default::default()
    };
    // inside
    let mut inside = plate();
    inside.point = [0.07, 0.06, 0.08];
    let err = ContactSet::new(&p, &[inside], &settings).unwrap_err();
    println!("{err}");
    assert!(matches!(err, ContactError::StartsInside { .. }));
    // far away: moves 10 mm towards a body 50 mm away
    let mut far = plate();
    far.point = [0.13, 0.06, 0.08];
    far.travel = 0.01;
    let contact = ContactSet::new(&p, &[far], &settings).unwrap();
    let u = vec![nalgebra::Vector3::zeros(); p.mesh.n_dofs()];
    let x = p.mesh.geometry().to_vec();
    let layout = DofLayout::new(&p).unwrap();
    let ctx = ContributionContext {
        problem: &p,
        layout: &layout,
        displacement: &u,
        geometry: &x,
        load_factor: 1.0,
        tangent: true,
    };
    let mut sink = ElementSink::default();
    let e = contact.assemble(&ctx, &mut sink).unwrap();
    assert_eq!(e, 0.0);
    assert!(
        sink.entries.is_empty(),
        "a plate that never reaches adds no entries"
    );
    // crossing plates
    let a = plate();
    let mut b = plate();
    b.name = "b".into();
    b.normal = [1.0, 0.0, 0.0];
    b.point = [0.0, 0.06, 0.08];
    b.travel = 0.06;
    let err = ContactSet::new(
        &p,
        &[a, b],
        &ContactSettings {
            surfaces: vec!["x_max".into(), "x_min".into()],
            ..Default::default()
        },
    )
    .unwrap_err();
    println!("{err}");
    assert!(matches!(err, ContactError::PlatesCross { .. }));
}

/// docs/stability.md, failure 1: a boundary face that is not a contact surface can pass
/// through a plate unnoticed; `uncovered_penetrations` names it.
#[test]
fn faces_that_are_not_contact_surfaces_behind_a_plate_are_reported() {
    let p = problem([2, 2, 2], ElementKind::Hermite);
    let plate = plate(); // normal -x at x = 80 mm, the body's x_max face
    let settings = |surfaces: &[&str]| ContactSettings {
        surfaces: surfaces.iter().map(|s| s.to_string()).collect(),
        ..Default::default()
    };
    // the y_max face bulges 50 mm along x at its middle line x = 40 mm (node values only), 10 mm
    // through the plate, while the contact surface x_max stays on it
    let mut x = p.mesh.geometry().to_vec();
    let nodes = p.mesh.node_positions();
    let mut moved = 0;
    for (k, &d) in p.mesh.node_value_dofs().iter().enumerate() {
        if (nodes[k].x - 0.04).abs() < 1e-9 && (nodes[k].y - 0.12).abs() < 1e-9 {
            x[d].x += 0.05;
            moved += 1;
        }
    }
    assert_eq!(moved, 3);
    let only_x_max =
        ContactSet::new(&p, std::slice::from_ref(&plate), &settings(&["x_max"])).unwrap();
    let found = only_x_max.uncovered_penetrations(&p, &x, 0.0);
    println!("{found:?}");
    assert_eq!(found.len(), 1);
    assert_eq!(found[0].obstacle, "plate");
    assert!(found[0].faces >= 1);
    // at least the 10 mm of the moved nodes (sampled), a little more between them (the cubic
    // overshoots with the nodal derivatives unchanged)
    assert!(
        found[0].depth >= 0.010 - 1e-12 && found[0].depth < 0.02,
        "{}",
        found[0].depth
    );
    // every free face a contact surface: nothing to report
    let all = ContactSet::new(&p, &[plate], &settings(&["x_max", "y_max", "z_max"])).unwrap();
    assert!(all.uncovered_penetrations(&p, &x, 0.0).is_empty());
    // the reference geometry: nothing behind the plate
    assert!(
        only_x_max
            .uncovered_penetrations(&p, p.mesh.geometry(), 0.0)
            .is_empty()
    );
    // a rigid shift into the plate: the contact surface penetrates as deep as its neighbours
    // (through the shared edges), which is the contact's own error, not an uncovered face
    let mut shifted = p.mesh.geometry().to_vec();
    for &d in p.mesh.node_value_dofs() {
        shifted[d].x += 0.005;
    }
    assert!(
        only_x_max
            .uncovered_penetrations(&p, &shifted, 0.0)
            .is_empty()
    );
}

/// docs/stability.md, failure 4: at 90 % compression the fixed penalty stalls the augmentation
/// (0.81 mm penetration, force 18 % low on one Hermite element); `penalty_growth` raises the
/// penalty at the last step until the tolerance is met.
#[test]
fn penalty_growth_meets_the_tolerance_at_90_percent() {
    let p = problem([1, 1, 1], ElementKind::Hermite);
    let mut plate = plate();
    plate.travel = 0.072; // x_max from 80 mm to 8 mm
    let l = 0.1f64;
    let exact = 2.0 * 426.0 * (l.powi(-2) - l) * 0.120 * 0.160;
    let mut results = Vec::new();
    for growth in [1.0, 100.0] {
        let settings = ContactSettings {
            surfaces: vec!["x_max".into()],
            tolerance: 1e-8,
            penalty_growth: growth,
            ..Default::default()
        };
        let contact = ContactSet::new(&p, std::slice::from_ref(&plate), &settings).unwrap();
        let mut solver = Solver::new(&p, vec![Box::new(contact)]).unwrap();
        let sol = solver.solve(&mut |_| {}).map_err(|f| f.error).unwrap();
        let rep = &solver.reports_at(&sol.state)[0];
        let force = rep.obstacles[0].normal_force;
        let pen = rep.obstacles[0].max_penetration;
        let met = rep.obstacles[0].tolerance_met;
        let rel = (force - exact) / exact;
        println!(
            "penalty_growth {growth}: {} iterations, force {force:.4} N (exact {exact:.4}, rel {rel:.2e}), penetration {pen:.2e} m, tolerance met {met}",
            sol.report.newton_iterations
        );
        results.push((rel, pen, met));
    }
    // without growth the augmentation stalls above the tolerance (interleaved with Newton it
    // gets to 5e-7 m and -1e-4 in the force; nested, it stalled at 8e-4 m and -18 %)
    assert!(!results[0].2 && results[0].1 > 1e-8);
    // with it the tolerance is met and the force is the homogeneous one
    assert!(results[1].2 && results[1].1 <= 1e-8, "{:?}", results[1]);
    assert!(results[1].0.abs() < 1e-5, "{:?}", results[1]);
}
