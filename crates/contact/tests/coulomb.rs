//! Coulomb's law in closed form: a block (height 20 or 10 mm, 40 x 10 mm, plane strain: u_z = 0 on both z faces)
//! stands on a fixed rough plate (normal +x at x = 0); its top face is pressed down by 5 % and
//! dragged along y. Dragged far enough (twice its height) the block slides as a whole: every point in
//! contact slips along +y and the tangential force is `mu` times the normal force, to round-off,
//! for any `mu` (0.1, 0.3, 1). Dragged a little (0.5 mm) at `mu = 5` the contact face sticks:
//! the points in stick do not move relative to the plate, to the tolerance, even with a soft
//! penalty (factor 10), since the tangential multipliers are augmented. The plate force and slip
//! converge as the penalty grows (a table, `--nocapture`).
use crate::common;

use mamma_contact::*;
use mamma_hermite::{BoxSpec, ElementKind};
use mamma_mechanics::*;

/// Block edge lengths \[m\]: length along the drag (y) and thickness (z).
const LENGTH: f64 = 0.040;
const THICKNESS: f64 = 0.010;
/// Compression of the top face, as a fraction of the height (5 %).
const PRESS: f64 = 0.05;

struct Outcome {
    report: PlateReport,
    samples: Vec<PointSample>,
    iterations: usize,
    steps: usize,
}

/// The block of height `height` pressed by `PRESS` and dragged by `drag` \[m\] on a plate
/// with friction `mu`.
fn drag(mu: f64, height: f64, drag: f64, settings: ContactSettings, kind: ElementKind) -> Outcome {
    let mesh = BoxSpec {
        size: [height, LENGTH, THICKNESS],
        // trilinear: finer, as the element is much softer per dof
        elements: match kind {
            ElementKind::Hermite => [1, 2, 1],
            ElementKind::Lagrange => [2, 4, 1],
        },
        origin: [0.0; 3],
        grading: Default::default(),
    }
    .build(kind)
    .unwrap();
    let bcs = vec![
        BoundaryCondition::Symmetry {
            faces: "z_min".into(),
            component: None,
        },
        BoundaryCondition::Symmetry {
            faces: "z_max".into(),
            component: None,
        },
        BoundaryCondition::Displacement {
            faces: "x_max".into(),
            value: [Some(-PRESS * height), Some(drag), None],
        },
    ];
    let p = common::benchmark_problem(
        mesh,
        bcs,
        SolverSettings {
            load_steps: 4,
            max_iterations: 40,
            ..Default::default()
        },
    );
    let plate = PlateSpec {
        name: "rough".into(),
        normal: [1.0, 0.0, 0.0],
        point: [0.0, 0.5 * LENGTH, 0.5 * THICKNESS],
        travel: 0.0,
        to: None,
        start_touching: false,
        size: None,
        t1: None,
        friction: mu,
    };
    let settings = ContactSettings {
        surfaces: vec!["x_min".into()],
        ..settings
    };
    let c = ContactSet::new(&p, &[plate], &settings).unwrap();
    let mut solver = Solver::new(&p, vec![Box::new(c)]).unwrap();
    let sol = match solver.solve(&mut |_| {}) {
        Ok(s) => s,
        Err(f) => panic!("mu = {mu}, drag {drag}: {}", f.error),
    };
    let layout = DofLayout::new(&p).unwrap();
    let u = sol.state.displacement.clone();
    let x: Vec<_> = p
        .mesh
        .geometry()
        .iter()
        .zip(&u)
        .map(|(a, b)| a + b)
        .collect();
    let ctx = ContributionContext {
        problem: &p,
        layout: &layout,
        displacement: &u,
        geometry: &x,
        load_factor: 1.0,
        tangent: false,
    };
    let any: &dyn std::any::Any = solver.contributions()[0].as_ref();
    let cs = any.downcast_ref::<ContactSet>().unwrap();
    Outcome {
        report: cs.plate_reports(&ctx).swap_remove(0),
        samples: cs.point_samples(&ctx),
        iterations: sol.report.newton_iterations,
        steps: sol.report.steps.len(),
    }
}

#[test]
fn sliding_block_carries_mu_times_the_normal_force() {
    // (element, mu, drag [m]) on the 20 mm block. At mu = 1 the friction's moment `mu N h`
    // exceeds `N L / 6`: the trailing edge lifts off, and on the trilinear 2 x 4 mesh a patch
    // still sticks at a drag of 20 mm (the Hermite block slides as a whole)
    let cases = [
        (ElementKind::Hermite, 0.1, 0.040),
        (ElementKind::Hermite, 0.3, 0.040),
        (ElementKind::Hermite, 1.0, 0.020),
        (ElementKind::Lagrange, 0.1, 0.040),
        (ElementKind::Lagrange, 0.3, 0.040),
    ];
    {
        for (kind, mu, d) in cases {
            let o = drag(mu, 0.020, d, ContactSettings::default(), kind);
            let r = &o.report;
            let ratio = r.tangential_force / r.normal_force;
            println!(
                "{kind:?} mu = {mu}: N = {:.6} N, T = {:.6} N, T/(mu N) - 1 = {:.2e}, slip area {:.3e} of {:.3e} m^2, max slip {:.3} mm ({} steps, {} iterations)",
                r.normal_force,
                r.tangential_force,
                ratio / mu - 1.0,
                r.slip_area,
                r.contact_area,
                r.max_slip * 1e3,
                o.steps,
                o.iterations
            );
            assert!(r.normal_force > 0.0);
            assert!((ratio / mu - 1.0).abs() < 1e-6, "{kind:?} mu {mu}: {ratio}");
            assert_eq!(
                r.stick_area, 0.0,
                "{kind:?} mu {mu}: the block slides as a whole"
            );
            // the force on the plate points along the drag
            assert!(r.force[1] > 0.0 && r.force[2].abs() < 1e-9 * r.force[1]);
        }
    }
}

#[test]
fn sticking_points_do_not_move_relative_to_the_plate() {
    let tol = 1e-8;
    println!(
        "| penalty factor | plate force [N] | tangential force [N] | stick area [mm^2] | largest slip of a sticking point [m] | iterations |"
    );
    println!("|---|---|---|---|---|---|");
    let mut forces = Vec::new();
    for factor in [10.0, 100.0, 1000.0, 10000.0] {
        let settings = ContactSettings {
            penalty_factor: factor,
            tolerance: tol,
            ..Default::default()
        };
        let o = drag(5.0, 0.020, 0.0005, settings, ElementKind::Hermite);
        let stuck: Vec<&PointSample> = o
            .samples
            .iter()
            .filter(|s| s.status == PointStatus::Stick)
            .collect();
        let worst = stuck.iter().map(|s| s.slip).fold(0.0f64, f64::max);
        println!(
            "| {factor} | {:.7} | {:.7} | {:.1} | {worst:.2e} | {} |",
            o.report.normal_force,
            o.report.tangential_force,
            o.report.stick_area * 1e6,
            o.iterations
        );
        assert!(stuck.len() > o.samples.len() / 2, "most points stick");
        // accumulated over the load steps, each within the tolerance
        assert!(
            worst <= o.steps as f64 * tol,
            "factor {factor}: slip {worst:.3e}"
        );
        forces.push(o.report.normal_force);
    }
    // the force does not depend on the penalty (to the tolerance's effect)
    let spread = forces
        .iter()
        .fold(0.0f64, |m, f| m.max((f - forces[3]).abs()));
    assert!(spread < 1e-4 * forces[3], "forces {forces:?}");
}
