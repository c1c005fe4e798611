//! The fold check of `State::smallest_det_f`: det F on a lattice of material points that
//! includes the element corners, where a C1 element can invert between the solve's Gauss points.
use mamma_hermite::{BoxSpec, ElementKind};
use mamma_material::NeoHookean;
use mamma_mechanics::*;
use nalgebra::Matrix3;

mod common;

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
