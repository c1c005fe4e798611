//! The finite-difference tangent option (element-local central differences) reaches the same
//! solution as the analytic tangent; its cost is printed (the criterion bench in benches/ measures
//! the element-level ratio).
use mamma_hermite::{BoxSpec, ElementKind};
use mamma_material::NeoHookean;
use mamma_mechanics::*;
use std::time::Instant;

use crate::common;

fn gravity(tangent: TangentKind) -> Problem {
    common::gravity_phantom(
        1,
        9.81,
        Incompressibility::Mixed,
        SolverSettings {
            tangent,
            ..Default::default()
        },
    )
}

#[test]
fn finite_difference_tangent_reaches_the_analytic_solution() {
    let mut out = Vec::new();
    for tangent in [TangentKind::Analytic, TangentKind::FiniteDifference] {
        let p = gravity(tangent);
        let t = Instant::now();
        let sol = Solver::new(&p, vec![]).unwrap().solve(&mut |_| {}).unwrap();
        let dt = t.elapsed().as_secs_f64();
        println!(
            "{tangent:?}: {} steps, {} Newton iterations, {:.2} s (assembly {:.2} s)",
            sol.report.steps.len(),
            sol.report.newton_iterations,
            dt,
            sol.report.assembly_time_s
        );
        out.push((sol, dt));
    }
    // compare fields at points (raw derivative dofs carry scale factors)
    let d = common::field_distance(1, &out[0].0.state, &out[1].0.state);
    println!(
        "max |u_analytic - u_fd| = {d:.2e} m; wall-time ratio FD / analytic = {:.1}",
        out[1].1 / out[0].1
    );
    // both stop at the residual tolerance: the iterates differ at that level
    assert!(d < 1e-8);
    // the block too, exact solution
    let mesh = BoxSpec::seed_block([1, 1, 1])
        .build(ElementKind::Hermite)
        .unwrap();
    let bcs = common::block_conditions();
    let p = Problem::new(
        mesh,
        Box::new(NeoHookean::new(426.0).unwrap()),
        Incompressibility::Mixed,
        bcs,
        None,
        vec![],
        SolverSettings {
            tangent: TangentKind::FiniteDifference,
            ..Default::default()
        },
    )
    .unwrap();
    let mut s = Solver::new(&p, vec![]).unwrap();
    let sol = s.solve(&mut |_| {}).unwrap();
    let f = s.reactions(&sol.residual)[3][0].abs();
    println!("block with FD tangent: plate force {f:.6} N");
    assert!((f - 31.6535).abs() / 31.6535 < 1e-5);
}
