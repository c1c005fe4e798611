//! Solve the phantom ML or CC compression and print plate force, nipple, V/V0 and solver
//! statistics: `cargo run --release -p mamma-contact --example phantom_contact -- ml 2`.
use mamma_contact::*;
use mamma_hermite::{ElementKind, PhantomPart, PhantomSpec};
use mamma_material::NeoHookean;
use mamma_mechanics::*;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let view = args.get(1).map(|s| s.as_str()).unwrap_or("ml");
    let level: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let factor: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1000.0);
    let steps: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(8);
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
    let p = Problem::new(
        mesh,
        Box::new(NeoHookean::new(426.0).unwrap()),
        Incompressibility::Mixed,
        bcs,
        None,
        vec![],
        SolverSettings {
            load_steps: steps,
            ..Default::default()
        },
    )
    .unwrap();
    let (normal, point, to) = match view {
        "ml" => ([-1.0, 0.0, 0.0], [0.040, 0.06, 0.04], [0.025, 0.06, 0.04]),
        _ => ([0.0, 0.0, -1.0], [0.02, 0.06, 0.080], [0.02, 0.06, 0.050]),
    };
    let plate = PlateSpec {
        name: view.into(),
        normal,
        point,
        travel: 0.0,
        to: Some(to),
        start_touching: true,
        size: None,
        t1: None,
        friction: 0.0,
    };
    let c = ContactSet::new(
        &p,
        &[plate],
        &ContactSettings {
            penalty_factor: factor,
            ..Default::default()
        },
    )
    .unwrap();
    let mut solver = Solver::new(&p, vec![Box::new(c)]).unwrap();
    let t = std::time::Instant::now();
    let mut cuts = Vec::new();
    let sol = match solver.solve(&mut |ev| {
        if let SolverEvent::CutBack { load_factor, cause } = ev {
            cuts.push(format!("{load_factor:.3}: {cause}"))
        }
    }) {
        Ok(s) => s,
        Err(f) => {
            println!("FAILED: {} ({} cuts)", f.error, cuts.len());
            return;
        }
    };
    let rep = solver.reports_at(&sol.state).swap_remove(0);
    let augs: usize = sol.report.steps.iter().map(|s| s.augmentations).sum();
    println!(
        "{view} level {level} factor {factor}: {} unknowns, {} steps, {} its, {augs} augs, {} cut-backs, {:.1} s (assembly {:.1} s, solve {:.1} s); force {:.4} N; pen {:.2e}; V/V0-1 {:.1e}",
        sol.report.free_unknowns,
        sol.report.steps.len(),
        sol.report.newton_iterations,
        sol.report.cutbacks,
        t.elapsed().as_secs_f64(),
        sol.report.assembly_time_s,
        sol.report.solve_time_s,
        rep.obstacles[0].normal_force,
        rep.obstacles[0].max_penetration,
        sol.state.volume_ratio(&p).unwrap() - 1.0
    );
    for c in cuts.iter().take(5) {
        println!("   cut {c}");
    }
}
