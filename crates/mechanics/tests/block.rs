//! The analytic block: 80 x 120 x 160 mm, symmetry planes, x-face displaced to 37.5 %
//! compression, exactly incompressible neo-Hookean c1 = 426 Pa. Exact solution: homogeneous,
//! lambda_x = 0.625, lambda_y = lambda_z = 1/sqrt(0.625), plate force 31.6535 N.
use mamma_hermite::{BoxSpec, ElementKind};
use mamma_material::NeoHookean;
use mamma_mechanics::*;

mod common;

fn block_problem(
    n: [usize; 3],
    kind: ElementKind,
    inc: Incompressibility,
    settings: SolverSettings,
) -> Problem {
    let mesh = BoxSpec::seed_block(n).build(kind).unwrap();
    let bcs = common::block_conditions();
    Problem::new(
        mesh,
        Box::new(NeoHookean::new(426.0).unwrap()),
        inc,
        bcs,
        None,
        vec![],
        settings,
    )
    .unwrap()
}

fn check_homogeneous(problem: &Problem, n_levels: &str) {
    let mut solver = Solver::new(problem, vec![]).unwrap();
    let mut log = Vec::new();
    let sol = match solver.solve(&mut |ev| {
        if let SolverEvent::CutBack { load_factor, cause } = ev {
            log.push(format!("cut back at {load_factor}: {cause}"));
        }
    }) {
        Ok(s) => s,
        Err(f) => panic!("{n_levels}: {} (after {:?})", f.error, log),
    };
    for l in &log {
        println!("  {l}");
    }
    for it in sol.report.iterations.iter().rev().take(6).rev() {
        println!(
            "  step {} it {} lambda {:.3} |R_u| {:.3e} |R_p| {:.3e}",
            it.step, it.iteration, it.load_factor, it.residual_displacement, it.residual_pressure
        );
    }
    let lx = 0.625f64;
    let ly = 1.0 / lx.sqrt();
    let mut worst: f64 = 0.0;
    for e in 0..problem.mesh.n_elements() {
        for xi in [
            [0.1, 0.2, 0.3],
            [0.5, 0.5, 0.5],
            [0.9, 0.7, 0.05],
            [0.0, 1.0, 0.0],
        ] {
            let pv = sol.state.evaluate(problem, e, xi).unwrap();
            let f = pv.f;
            let expect = nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(lx, ly, ly));
            worst = worst.max((f - expect).abs().max());
        }
    }
    let reactions = solver.reactions(&sol.residual);
    let fx = reactions[3][0];
    let exact = 2.0 * 426.0 * (lx - lx.powi(-2)) * 0.120 * 0.160;
    let rel = (fx.abs() - exact.abs()) / exact.abs();
    let vr = sol.state.volume_ratio(problem).unwrap();
    println!(
        "{n_levels}: {} free unknowns, {} steps, {} Newton iterations; max |F - F_exact| = {worst:.2e}; plate force {fx:.6} N (exact {:.6} N, rel. error {rel:.2e}); V/V0 - 1 = {:.2e}",
        sol.report.free_unknowns,
        sol.report.steps.len(),
        sol.report.newton_iterations,
        exact.abs(),
        vr - 1.0
    );
    assert!(worst < 1e-9, "stretch error {worst}");
    assert!(rel.abs() < 1e-6, "force error {rel}");
}

#[test]
fn block_hermite_mixed_reproduces_the_homogeneous_solution_coarse_and_refined() {
    check_homogeneous(
        &block_problem(
            [1, 1, 1],
            ElementKind::Hermite,
            Incompressibility::Mixed,
            SolverSettings::default(),
        ),
        "Hermite 1x1x1",
    );
    check_homogeneous(
        &block_problem(
            [2, 2, 2],
            ElementKind::Hermite,
            Incompressibility::Mixed,
            SolverSettings::default(),
        ),
        "Hermite 2x2x2",
    );
}

#[test]
fn block_trilinear_mixed_reproduces_the_homogeneous_solution() {
    check_homogeneous(
        &block_problem(
            [2, 2, 2],
            ElementKind::Lagrange,
            Incompressibility::Mixed,
            SolverSettings::default(),
        ),
        "trilinear 2x2x2",
    );
}
