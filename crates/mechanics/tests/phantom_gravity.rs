//! The quarter phantom under gravity (prone and supine): convergence, exact incompressibility
//! of the mixed formulation (V/V0 = 1), quadratic Newton convergence, determinism across threads.
use mamma_mechanics::*;

use crate::common;

fn gravity_problem(level: usize, g: f64, inc: Incompressibility, threads: usize) -> Problem {
    common::gravity_phantom(
        level,
        g,
        inc,
        SolverSettings {
            threads,
            ..Default::default()
        },
    )
}

fn solve(p: &Problem) -> (Solution, Vec<f64>) {
    let mut s = Solver::new(p, vec![]).unwrap();
    let mut cut = Vec::new();
    let sol = match s.solve(&mut |ev| {
        if let SolverEvent::CutBack { load_factor, cause } = ev {
            cut.push(format!("{load_factor:.4}: {cause}"));
        }
    }) {
        Ok(s) => s,
        Err(f) => panic!("{} after cut-backs {cut:?}", f.error),
    };
    let r = sol.residual.clone();
    (sol, r)
}

#[test]
fn prone_and_supine_mixed_keep_the_volume_and_converge_quadratically() {
    for (name, g) in [("prone", 9.81), ("supine", -9.81)] {
        let p = gravity_problem(1, g, Incompressibility::Mixed, 0);
        let (sol, _) = solve(&p);
        let vr = sol.state.volume_ratio(&p).unwrap();
        let nip = sol
            .state
            .evaluate(&p, nipple_element(&p), nipple_xi(&p))
            .unwrap();
        println!(
            "{name}: {} free unknowns, {} steps, {} iterations, {} cut-backs, V/V0 - 1 = {:.2e}, nipple {:?} -> {:?} mm",
            sol.report.free_unknowns,
            sol.report.steps.len(),
            sol.report.newton_iterations,
            sol.report.cutbacks,
            vr - 1.0,
            (nip.reference * 1e3).as_slice(),
            (nip.deformed * 1e3).as_slice()
        );
        assert!((vr - 1.0).abs() < 1e-6, "{name}: V/V0 = {vr}");
        // quadratic convergence in the last step: the order estimate
        // log(e_{k+1}/e_k) / log(e_k/e_{k-1}) over the last three residuals above round-off
        let last = sol.report.steps.last().unwrap().step;
        let f = sol_force_scale(&p);
        let rel: Vec<f64> = sol
            .report
            .iterations
            .iter()
            .filter(|i| i.step == last)
            .map(|i| i.residual_displacement / f)
            .collect();
        println!("  last-step residuals / force scale: {rel:?}");
        let above: Vec<f64> = rel.iter().copied().filter(|r| *r > 1e-13).collect();
        assert!(above.len() >= 3, "{rel:?}");
        let n = above.len();
        let (a, b, c) = (above[n - 3], above[n - 2], above[n - 1]);
        let order = (c / b).ln() / (b / a).ln();
        let constant = c / (b * b);
        println!("  observed order {order:.2}, e_k+1 / e_k^2 = {constant:.2}");
        assert!(order > 1.6, "order {order}");
        assert!(constant < 1e2, "not quadratic: {constant}");
    }
}

fn sol_force_scale(p: &Problem) -> f64 {
    852.0 * p.mesh.volume(p.quadrature()).powf(2.0 / 3.0)
}

fn nipple_element(p: &Problem) -> usize {
    locate_reference(p, [0.0, 0.12, 0.0]).0
}
fn nipple_xi(p: &Problem) -> [f64; 3] {
    locate_reference(p, [0.0, 0.12, 0.0]).1
}
fn locate_reference(p: &Problem, x: [f64; 3]) -> (usize, [f64; 3]) {
    // the nipple is a node: find an element corner at it (the fitted skin puts the node within
    // 0.1 mm of the ellipsoid's tip)
    for (e, el) in p.mesh.elements().iter().enumerate() {
        for (k, &n) in el.iter().enumerate() {
            let pos = p.mesh.node_positions()[n];
            if (pos - nalgebra::Vector3::from(x)).norm() < 1e-4 {
                return (
                    e,
                    [(k & 1) as f64, ((k >> 1) & 1) as f64, ((k >> 2) & 1) as f64],
                );
            }
        }
    }
    panic!("not a node")
}

#[test]
fn one_and_two_threads_give_the_same_result() {
    let p1 = gravity_problem(1, 9.81, Incompressibility::Mixed, 1);
    let p2 = gravity_problem(1, 9.81, Incompressibility::Mixed, 2);
    let (s1, _) = solve(&p1);
    let (s2, _) = solve(&p2);
    let d = s1
        .state
        .displacement
        .iter()
        .zip(&s2.state.displacement)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    println!("max |u(1 thread) - u(2 threads)| = {d:.2e} m");
    assert!(d <= 1e-12);
}
