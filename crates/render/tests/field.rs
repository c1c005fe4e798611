//! Fields sampled on the skin against an affine deformation, where they are known exactly.

use mamma_hermite::{ElementKind, PhantomPart, PhantomSpec};
use mamma_material::NeoHookean;
use mamma_mechanics::{Incompressibility, Problem, SolverSettings, State};
use mamma_render::{Body, BodyOptions, Quantity};
use nalgebra::{Matrix3, Vector3};

#[test]
fn affine_state_gives_the_exact_displacement_volume_ratio_and_pressure() {
    let mesh = PhantomSpec::level(PhantomPart::Quarter, 1)
        .build(ElementKind::Hermite)
        .unwrap();
    let a = Matrix3::new(0.8, 0.1, 0.0, 0.0, 1.1, 0.05, 0.02, 0.0, 1.2);
    let b = Vector3::new(0.003, -0.002, 0.001);
    let x = mesh.affine_image(&a, &b);
    let n_nodes = mesh.n_nodes();
    let problem = Problem::new(
        mesh,
        Box::new(NeoHookean::new(426.0).unwrap()),
        Incompressibility::Mixed,
        vec![],
        None,
        vec![],
        SolverSettings::default(),
    )
    .unwrap();
    let state = State {
        displacement: x
            .iter()
            .zip(problem.mesh.geometry())
            .map(|(x, x0)| x - x0)
            .collect(),
        pressure: vec![250.0; n_nodes],
        load_factor: 1.0,
    };
    let body = Body::of_state(&problem, &state, &BodyOptions::default()).unwrap();
    let u = Quantity::DisplacementMagnitude.sample(&problem, &state, &body);
    let j = Quantity::VolumeRatio.sample(&problem, &state, &body);
    let p = Quantity::Pressure.sample(&problem, &state, &body);
    for (k, sp) in body.surface().sources.iter().enumerate() {
        let x0 = problem.mesh.point(sp.element, sp.xi);
        let exact = (a * x0 + b - x0).norm();
        assert!((u[k] - exact).abs() < 1e-12, "|u| {} vs {exact}", u[k]);
        assert!((j[k] - a.determinant()).abs() < 1e-10, "J {}", j[k]);
        assert!((p[k] - 250.0).abs() < 1e-9, "p {}", p[k]);
        // the body is drawn in the deformed geometry
        assert!((body.surface().vertices[k] - (a * x0 + b)).norm() < 1e-12);
    }
}
