//! Modified Newton (reusing the factorisation while it contracts the residual) reaches the full
//! Newton solution; the counts of iterations, factorisations and the wall times are printed (the
//! speed/accuracy trade in docs/trade.md measures it on the benchmark scenes).
use mamma_hermite::{ElementKind, PhantomPart, PhantomSpec};
use mamma_mechanics::*;
use std::time::Instant;

use crate::common;

#[test]
fn modified_newton_reaches_the_full_newton_solution() {
    let mut out = Vec::new();
    for newton in [NewtonKind::Full, NewtonKind::Modified] {
        let p = common::gravity_phantom(
            1,
            -9.81,
            Incompressibility::Mixed,
            SolverSettings {
                newton,
                max_iterations: 60,
                ..Default::default()
            },
        );
        let t = Instant::now();
        let sol = Solver::new(&p, vec![]).unwrap().solve(&mut |_| {}).unwrap();
        println!(
            "{newton:?}: {} steps, {} iterations, {} reused factorisations, {:.2} s",
            sol.report.steps.len(),
            sol.report.newton_iterations,
            sol.report.reused_factorisations,
            t.elapsed().as_secs_f64()
        );
        out.push(sol);
    }
    assert!(out[1].report.reused_factorisations > 0);
    // compare the displacement fields at points (raw derivative dofs carry scale factors: the
    // triple cross derivatives at the core corner weigh ~5e-6, so a force-based tolerance leaves
    // their values loose while the field itself is determined)
    let mesh = PhantomSpec::level(PhantomPart::Quarter, 1)
        .build(ElementKind::Hermite)
        .unwrap();
    let mut d: f64 = 0.0;
    for e in 0..mesh.n_elements() {
        for xi in [
            [0.5, 0.5, 0.5],
            [0.1, 0.9, 0.3],
            [1.0, 1.0, 1.0],
            [0.0, 0.3, 0.7],
        ] {
            let ua = mesh.eval(&out[0].state.displacement, e, xi);
            let ub = mesh.eval(&out[1].state.displacement, e, xi);
            d = d.max((ua - ub).norm());
        }
    }
    println!("max |u_full - u_modified| at element points {d:.2e} m");
    assert!(d < 1e-8);
}
