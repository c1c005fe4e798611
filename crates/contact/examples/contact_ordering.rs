//! Diagnose the contact rules on the fitted phantom: solve the ML or CC compression with each
//! rule and print, per rule, the plate force, the reaction on the opposite symmetry plane (from
//! the residual rows of its constrained dofs, an independent equilibrium check), the total
//! potential energy, the augmentation history and the active points; then evaluate each
//! solution's energy and its gaps at the other rules' enforcement points (a solution feasible
//! for a rule with a lower energy than that rule's own solution means the rule's solve did not
//! find the minimiser).
//!
//! `cargo run --release -p mamma-contact --example contact_ordering -- cc 1`
use mamma_contact::*;
use mamma_mechanics::*;

// the fitted quarter phantom and its plates, shared with tests/rule_ordering.rs
#[path = "../tests/common/mod.rs"]
mod common;
use common::phantom::{plate, quarter_problem as problem};

fn settings(rule: ContactRule, subdivisions: usize) -> ContactSettings {
    ContactSettings {
        rule,
        subdivisions,
        ..Default::default()
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let view = args.get(1).map(|s| s.as_str()).unwrap_or("cc").to_string();
    let level: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let p = problem(level);
    // symmetry plane opposite the plate: z = 0 (index 2) for CC, x = 0 (index 1) for ML
    let (bc, axis) = if view == "ml" { (1, 0) } else { (2, 2) };
    let rules = [
        ("control-net s=1", settings(ContactRule::ControlNet, 1)),
        ("control-net s=2", settings(ContactRule::ControlNet, 2)),
        ("control-net s=4", settings(ContactRule::ControlNet, 4)),
        ("gauss 4", settings(ContactRule::Gauss, 1)),
    ];
    if args.get(3).map(|s| s.as_str()) == Some("curve") {
        force_curves(&view, level, &rules, bc, axis);
        return;
    }
    let states = solve_each(&p, &view, level, &rules, bc, axis);
    restart_each(&p, &view, &rules, &states);
    inspect_each(&p, &view, &rules, &states);
}

/// Solve with each rule; print its force, the reaction on the opposite symmetry plane, the
/// energy and the penetrations; return the solutions.
fn solve_each(
    p: &Problem,
    view: &str,
    level: usize,
    rules: &[(&str, ContactSettings)],
    bc: usize,
    axis: usize,
) -> Vec<(String, State)> {
    let mut states = Vec::new();
    for (name, s) in rules {
        let c = ContactSet::new(p, &[plate(view)], s).unwrap();
        let mut solver = Solver::new(p, vec![Box::new(c)]).unwrap();
        let t = std::time::Instant::now();
        let sol = match solver.solve(&mut |_| {}) {
            Ok(s) => s,
            Err(f) => {
                println!("{name}: FAILED {}", f.error);
                continue;
            }
        };
        let assembled = solver.residual_at(&sol.state).unwrap();
        let reaction = solver.reactions(&assembled.residual)[bc][axis];
        let rep = solver.reports_at(&sol.state).swap_remove(0);
        let o = &rep.obstacles[0];
        println!(
            "{view} L{level} {name}: {} its, {} steps, {:.1} s; force {:.5} N, reaction on the symmetry plane {:.5} N, energy {:.6e} J, surface pen {:.2e} m, point pen {:.2e}, active {}, met {}",
            sol.report.newton_iterations,
            sol.report.steps.len(),
            t.elapsed().as_secs_f64(),
            o.normal_force,
            reaction,
            assembled.energy,
            o.max_penetration,
            o.point_penetration,
            o.active_points,
            o.tolerance_met
        );
        states.push((name.to_string(), sol.state));
    }
    states
}

/// Each rule restarted from every other rule's solution (just before the full load).
fn restart_each(
    p: &Problem,
    view: &str,
    rules: &[(&str, ContactSettings)],
    states: &[(String, State)],
) {
    // each rule restarted from every other rule's solution (just before the full load)
    for (name, s) in rules {
        for (sname, state) in states {
            let c = ContactSet::new(p, &[plate(view)], s).unwrap();
            let mut solver = Solver::new(p, vec![Box::new(c)]).unwrap();
            let mut start = state.clone();
            start.load_factor = 1.0 - 1e-6;
            match solver.solve_from(start, &mut |_| {}) {
                Ok(sol) => {
                    let a = solver.residual_at(&sol.state).unwrap();
                    let rep = solver.reports_at(&sol.state).swap_remove(0);
                    // largest distance between the restarted and the starting solution's nodes
                    let moved = sol
                        .state
                        .displacement
                        .iter()
                        .zip(&state.displacement)
                        .zip(p.mesh.dofs())
                        .zip(p.mesh.geometry())
                        .filter(|((_, d), _)| d.order == 0)
                        .map(|(((a, b), _), x)| ((a - b).norm(), *x))
                        .fold((0.0f64, nalgebra::Vector3::zeros()), |m, v| {
                            if v.0 > m.0 { v } else { m }
                        });
                    let (moved, at) = moved;
                    print!(
                        "    (largest at the node {:.1?} mm) ",
                        (at * 1e3).as_slice()
                    );
                    println!(
                        "  {name} from {sname}: {} its, force {:.5} N, energy {:.6e} J, nodes moved up to {:.3} mm",
                        sol.report.newton_iterations,
                        rep.obstacles[0].normal_force,
                        a.energy,
                        moved * 1e3
                    );
                }
                Err(f) => println!("  {name} from {sname}: FAILED {}", f.error),
            }
        }
    }
}

/// Every solution's strain energy and its smallest gap at the points of every rule.
fn inspect_each(
    p: &Problem,
    view: &str,
    rules: &[(&str, ContactSettings)],
    states: &[(String, State)],
) {
    // every solution: its strain energy (no contact terms) and its smallest gap at the points
    // of every rule
    let mut elastic = Solver::new(p, vec![]).unwrap();
    let layout = DofLayout::new(p).unwrap();
    for (sname, state) in states {
        let e = elastic.residual_at(state).unwrap().energy;
        let x = state.geometry(p);
        let ctx = ContributionContext {
            problem: p,
            layout: &layout,
            displacement: &state.displacement,
            geometry: &x,
            load_factor: state.load_factor,
            tangent: false,
        };
        print!(
            "  {sname}: strain energy {e:.6e} J; faces at the s=1 net (all / some points within 2 um of the plate):"
        );
        {
            let c = ContactSet::new(p, &[plate(view)], &rules[0].1).unwrap();
            let samples = c.point_samples(&ctx);
            let mut faces: std::collections::BTreeMap<(usize, usize), (usize, usize)> =
                Default::default();
            for s in &samples {
                let e = faces.entry((s.element, s.face.index())).or_default();
                e.0 += 1;
                e.1 += usize::from(s.gap.abs() < 2e-6);
            }
            let mut gaps: std::collections::BTreeMap<(usize, usize), Vec<f64>> = Default::default();
            for s in &samples {
                gaps.entry((s.element, s.face.index()))
                    .or_default()
                    .push(s.gap);
            }
            for (k, g) in &gaps {
                let active = g.iter().filter(|g| g.abs() < 2e-6).count();
                if active > 0 {
                    let gs: Vec<String> = g.iter().map(|v| format!("{:.2}", v * 1e3)).collect();
                    print!(
                        "\n    face {k:?}: {active} active, gaps [mm] {}",
                        gs.join(" ")
                    );
                }
            }
            println!();
            let full = faces.values().filter(|(n, a)| a == n).count();
            let part = faces.values().filter(|(n, a)| *a > 0 && a < n).count();
            print!(" {full} / {part};");
        }
        print!(" smallest gap at the points of");
        for (name, s) in rules {
            let c = ContactSet::new(p, &[plate(view)], s).unwrap();
            let min_gap = c
                .point_samples(&ctx)
                .iter()
                .map(|s| s.gap)
                .fold(f64::INFINITY, f64::min);
            print!(" {name} {min_gap:.2e},");
        }
        println!(" m");
    }
}

/// Force and energy against the plate travel (must points every 0.1 of the load, every step
/// augmented), for each rule: the reaction on the opposite symmetry plane and the strain energy
/// of each checkpoint.
fn force_curves(
    view: &str,
    level: usize,
    rules: &[(&str, ContactSettings)],
    bc: usize,
    axis: usize,
) {
    let mut p = problem(level);
    p.settings.load_steps = 10;
    p.settings.must_points = (1..10).map(|k| k as f64 / 10.0).collect();
    p.settings.max_step = 0.1;
    for (name, s) in rules {
        let s = ContactSettings {
            augment_every_step: true,
            ..s.clone()
        };
        let c = ContactSet::new(&p, &[plate(view)], &s).unwrap();
        let mut solver = Solver::new(&p, vec![Box::new(c)]).unwrap();
        let sol = match solver.solve(&mut |_| {}) {
            Ok(s) => s,
            Err(f) => {
                println!("{name}: FAILED {}", f.error);
                continue;
            }
        };
        let mut elastic = Solver::new(&p, vec![]).unwrap();
        let mut line = format!("{view} L{level} {name}: lambda, reaction [N], energy [mJ]:");
        for st in sol.checkpoints.iter().chain(std::iter::once(&sol.state)) {
            let a = elastic.residual_at(st).unwrap();
            let f = elastic.reactions(&a.residual)[bc][axis];
            line += &format!(" ({:.1}, {f:.4}, {:.3})", st.load_factor, a.energy * 1e3);
        }
        println!("{line}");
    }
}
