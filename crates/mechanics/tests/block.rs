//! The analytic block: 80 x 120 x 160 mm, symmetry planes, x-face displaced to 37.5 %
//! compression, exactly incompressible neo-Hookean c1 = 426 Pa. Exact solution: homogeneous,
//! lambda_x = 0.625, lambda_y = lambda_z = 1/sqrt(0.625), plate force 31.6535 N.
use mamma_hermite::{BoxSpec, ElementKind};
use mamma_material::NeoHookean;
use mamma_mechanics::*;

use crate::common;

fn block_problem(
    n: [usize; 3],
    kind: ElementKind,
    inc: Incompressibility,
    settings: SolverSettings,
) -> Problem {
    block_problem_with(n, kind, inc, settings, common::block_conditions())
}

fn block_problem_with(
    n: [usize; 3],
    kind: ElementKind,
    inc: Incompressibility,
    settings: SolverSettings,
    bcs: Vec<BoundaryCondition>,
) -> Problem {
    let mesh = BoxSpec::seed_block(n).build(kind).unwrap();
    problem_on(mesh, inc, settings, bcs)
}

fn problem_on(
    mesh: mamma_hermite::Mesh,
    inc: Incompressibility,
    settings: SolverSettings,
    bcs: Vec<BoundaryCondition>,
) -> Problem {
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

/// Grading moves the nodes, not the solution: the homogeneous stretch lies in the element
/// space of any graded box (the displacement is `(F - I) X`, and `X` is in the space), so the
/// graded block is exact too.
#[test]
fn a_graded_block_reproduces_the_homogeneous_solution() {
    use mamma_hermite::{AxisGrading, GradingEnd};
    for kind in [ElementKind::Hermite, ElementKind::Lagrange] {
        let mesh = BoxSpec::seed_block([3, 2, 2])
            .with_grading([
                AxisGrading::new(GradingEnd::Both, 0.3),
                AxisGrading::new(GradingEnd::Max, 0.5),
                AxisGrading::new(GradingEnd::Min, 0.4),
            ])
            .build(kind)
            .unwrap();
        check_homogeneous(
            &problem_on(
                mesh,
                Incompressibility::Mixed,
                SolverSettings::default(),
                common::block_conditions(),
            ),
            &format!("graded {kind:?} 3x2x2"),
        );
    }
}

/// The block's conditions with its three symmetry planes as mirror planes.
fn mirrored(bcs: Vec<BoundaryCondition>) -> Vec<BoundaryCondition> {
    bcs.into_iter()
        .map(|bc| match bc {
            BoundaryCondition::Symmetry { faces, component } => {
                BoundaryCondition::Mirror { faces, component }
            }
            bc => bc,
        })
        .collect()
}

#[test]
fn block_with_mirror_planes_reproduces_the_homogeneous_solution() {
    // the homogeneous stretch has d u_t / d n = 0 on every plane, so the mirror condition is
    // consistent with it and must leave the exact solution in the discrete space
    for n in [1, 2] {
        let problem = block_problem_with(
            [n, n, n],
            ElementKind::Hermite,
            Incompressibility::Mixed,
            SolverSettings::default(),
            mirrored(common::block_conditions()),
        );
        check_homogeneous(&problem, &format!("Hermite {n}x{n}x{n}, mirror planes"));
    }
}

#[test]
fn a_mirror_plane_holds_the_tangential_across_derivatives_and_frees_the_normal_one() {
    let symmetric = block_problem(
        [2, 2, 2],
        ElementKind::Hermite,
        Incompressibility::Mixed,
        SolverSettings::default(),
    );
    let mirror = block_problem_with(
        [2, 2, 2],
        ElementKind::Hermite,
        Incompressibility::Mixed,
        SolverSettings::default(),
        mirrored(common::block_conditions()),
    );
    let (sym, mir) = (
        DofLayout::new(&symmetric).unwrap(),
        DofLayout::new(&mirror).unwrap(),
    );
    let mesh = &mirror.mesh;
    let faces = mesh.face_set("x_min").unwrap();
    let trace = mesh.trace_dofs_of(faces);
    let nodes: std::collections::BTreeSet<_> = trace.iter().map(|&g| mesh.dofs()[g].node).collect();
    let mut across = 0;
    for (g, dof) in mesh.dofs().iter().enumerate() {
        if !nodes.contains(&dof.node) || trace.contains(&g) {
            continue;
        }
        across += 1;
        for c in [1, 2] {
            assert_eq!(
                mir.free_index[3 * g + c],
                dofs::CONSTRAINED,
                "dof {g} comp {c}"
            );
        }
    }
    assert!(across > 0);
    assert!(mir.n_free < sym.n_free, "{} vs {}", mir.n_free, sym.n_free);
    // the normal component of an across derivative stays free at a node inside the face
    let inside = mesh
        .dofs()
        .iter()
        .enumerate()
        .filter(|(g, d)| nodes.contains(&d.node) && !trace.contains(g))
        .any(|(g, _)| mir.free_index[3 * g] != dofs::CONSTRAINED);
    assert!(inside);
}
