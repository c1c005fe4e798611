//! The fold check of `State::smallest_det_f`: det F on a lattice of material points that
//! includes the element corners, where a C1 element can invert between the solve's Gauss points.
use mamma_hermite::{BoxSpec, ElementKind};
use mamma_material::NeoHookean;
use mamma_mechanics::*;
use nalgebra::Matrix3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::common;

fn one_element_block() -> Problem {
    let mesh = BoxSpec::seed_block([1, 1, 1])
        .build(ElementKind::Hermite)
        .unwrap();
    Problem::new(
        mesh,
        Box::new(NeoHookean::new(426.0).unwrap()),
        Incompressibility::Mixed,
        common::block_conditions(),
        None,
        vec![],
        SolverSettings::default(),
    )
    .unwrap()
}

/// The state `x = F X`: every dof (values and derivatives) maps linearly.
fn homogeneous(problem: &Problem, f: Matrix3<f64>) -> State {
    let mut state = State::zero(problem, 0);
    for (u, x) in state.displacement.iter_mut().zip(problem.mesh.geometry()) {
        *u = (f - Matrix3::identity()) * x;
    }
    state
}

#[test]
fn smallest_det_f_of_a_homogeneous_stretch_is_its_determinant() {
    let problem = one_element_block();
    let f = Matrix3::new(1.5, 0.2, 0.0, 0.0, 0.8, 0.1, 0.0, 0.0, 1.1);
    let s = homogeneous(&problem, f)
        .smallest_det_f(&problem, FOLD_CHECK_POINTS)
        .expect("one element");
    assert!((s.det_f - f.determinant()).abs() < 1e-12, "{s:?}");
}

#[test]
fn a_fold_at_a_corner_between_the_gauss_points_is_found() {
    let problem = one_element_block();
    let mut state = homogeneous(&problem, Matrix3::identity());
    // turn the xi1-derivative of local node 0 (dof k * 8 + d, d = d1 + 2 d2 + 4 d3) back on itself
    let dof = problem.mesh.element_dofs(0)[1] as usize;
    state.displacement[dof] = -1.3 * problem.mesh.geometry()[dof];
    let s = state
        .smallest_det_f(&problem, FOLD_CHECK_POINTS)
        .expect("one element");
    assert_eq!((s.element, s.xi), (0, [0.0, 0.0, 0.0]), "{s:?}");
    assert!(s.det_f < 0.0, "{s:?}");
    // the solve's Gauss points do not see it
    for xi in &problem.quadrature().points {
        let j = state.evaluate(&problem, 0, *xi).unwrap().j;
        assert!(j > 0.0, "det F = {j} at the Gauss point {xi:?}");
    }
}

/// The tabulated, element-parallel lattice finds the point, and the exact det F, that a direct
/// scan in (element, lattice) order with `Mesh::eval_with_jacobian` finds, on a seeded random
/// deformation of the level-1 quarter phantom (102 elements).
#[test]
fn the_parallel_fold_check_finds_what_a_sequential_scan_finds() {
    let problem =
        common::gravity_phantom(1, 9.81, Incompressibility::Mixed, SolverSettings::default());
    let mesh = &problem.mesh;
    let mut state = State::zero(&problem, 0);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for (u, x) in state.displacement.iter_mut().zip(mesh.geometry()) {
        *u = x.map(|c| c * 0.3 * rng.random_range(-1.0..1.0));
    }
    let n = FOLD_CHECK_POINTS;
    let deformed = state.geometry(&problem);
    let t = |i: usize| i as f64 / (n - 1) as f64;
    let mut direct: Option<(usize, [f64; 3], f64)> = None;
    for e in 0..mesh.n_elements() {
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    let xi = [t(i), t(j), t(k)];
                    let det0 = mesh.point_and_jacobian(e, xi).1.determinant();
                    if det0.is_nan() || det0 <= 0.0 {
                        continue;
                    }
                    let det_f = mesh.eval_with_jacobian(&deformed, e, xi).1.determinant() / det0;
                    if direct.is_none_or(|(_, _, d)| det_f < d) {
                        direct = Some((e, xi, det_f));
                    }
                }
            }
        }
    }
    let (element, xi, det_f) = direct.expect("elements");
    let s = state.smallest_det_f(&problem, n).expect("elements");
    println!("smallest det F {det_f} at element {element}, xi {xi:?}");
    assert!(
        det_f < 0.0,
        "the random deformation should fold somewhere: {det_f}"
    );
    assert_eq!((s.element, s.xi), (element, xi));
    assert_eq!(
        s.det_f.to_bits(),
        det_f.to_bits(),
        "{} against {det_f}",
        s.det_f
    );
}
