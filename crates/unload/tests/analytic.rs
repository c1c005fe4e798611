//! The analytic case: an incompressible neo-Hookean block under a dead uniform traction.
//!
//! On the reference box `[0, L]^3` with symmetry planes `x = 0`, `y = 0`, `z = 0` and the dead
//! traction `t0 e_x` (per reference area) on `x = Lx`, the homogeneous deformation
//! `F = diag(l, l^-1/2, l^-1/2)` is the solution: with `P = 2 c1 (F - I1/3 F^-T) - p F^-T`,
//! `P22 = P33 = 0` gives `p = 2 c1 (1/l - I1/3)`, `I1 = l^2 + 2/l`, and then
//! `P11 = 2 c1 (l - l^-2) = t0`. Given the loaded box `[0, l Lx] x [0, Ly/sqrt(l)] x
//! [0, Lz/sqrt(l)]`, unloading must return the reference box and the uniform pressure `p`. Both
//! element types represent the linear map exactly, so the error is round-off.
use mamma_hermite::{BoxSpec, ElementKind, VolumeQuadrature};
use mamma_material::NeoHookean;
use mamma_mechanics::{BoundaryCondition, Incompressibility, Problem, SolverSettings, Traction};
use mamma_unload::{FixedPoint, InverseSolver, LoadedBody, UnloadError, compare_geometries};
use nalgebra::{Matrix3, Vector3};

const C1: f64 = 426.0;
/// Reference edge lengths \[m\] (the seed's block).
const SIZE: [f64; 3] = [0.080, 0.120, 0.160];

fn loaded_block(kind: ElementKind, stretch: f64) -> LoadedBody {
    let l = stretch;
    let t0 = 2.0 * C1 * (l - 1.0 / (l * l));
    let mesh = BoxSpec {
        size: [SIZE[0] * l, SIZE[1] / l.sqrt(), SIZE[2] / l.sqrt()],
        elements: [2, 2, 2],
        origin: [0.0; 3],
        grading: Default::default(),
    }
    .build(kind)
    .unwrap();
    let sym = |faces: &str| BoundaryCondition::Symmetry {
        faces: faces.into(),
        component: None,
    };
    let problem = Problem::new(
        mesh,
        Box::new(NeoHookean::new(C1).unwrap()),
        Incompressibility::Mixed,
        vec![sym("x_min"), sym("y_min"), sym("z_min")],
        None,
        vec![Traction {
            faces: "x_max".into(),
            traction: [t0, 0.0, 0.0],
            pressure: None,
        }],
        SolverSettings::default(),
    )
    .unwrap();
    LoadedBody::new(problem).unwrap()
}

/// The exact reference of the loaded block.
fn exact_reference(body: &LoadedBody, stretch: f64) -> Vec<Vector3<f64>> {
    let inv = Matrix3::from_diagonal(&Vector3::new(1.0 / stretch, stretch.sqrt(), stretch.sqrt()));
    body.problem().mesh.affine_image(&inv, &Vector3::zeros())
}

#[test]
fn the_fixed_point_recovers_the_exact_reference_too() {
    let stretch = 1.25;
    let body = loaded_block(ElementKind::Lagrange, stretch);
    let un = FixedPoint::default()
        .unload(&body)
        .unwrap_or_else(|f| panic!("{}", f.error));
    let err = compare_geometries(
        &body.problem().mesh,
        &exact_reference(&body, stretch),
        un.reference.geometry(),
        None,
        &VolumeQuadrature::gauss(2).unwrap(),
    )
    .unwrap();
    println!(
        "fixed point: {} forward solves; max point distance {:.2e} m",
        un.report.iterations, err.max_point_distance
    );
    assert!(err.max_point_distance < 1e-8, "{err:?}");
}

#[test]
fn too_few_fixed_point_iterations_is_a_typed_error_that_says_how_far_it_got() {
    let body = loaded_block(ElementKind::Lagrange, 1.25);
    let f = FixedPoint::default()
        .acceleration(mamma_unload::Acceleration::None)
        .max_iterations(2)
        .unload(&body)
        .unwrap_err();
    match f.error {
        UnloadError::NotConverged {
            iterations,
            residual,
            tolerance,
            ..
        } => {
            assert_eq!(iterations, 2);
            assert!(residual > tolerance);
            assert_eq!(f.report.fixed_point.len(), 2);
            assert_eq!(f.report.fixed_point[1].distance, residual);
        }
        e => panic!("{e}"),
    }
}

#[test]
fn block_under_a_dead_traction_is_unloaded_to_its_exact_reference() {
    for kind in [ElementKind::Hermite, ElementKind::Lagrange] {
        for stretch in [1.25, 0.75] {
            let body = loaded_block(kind, stretch);
            let un = InverseSolver::new(&body)
                .unwrap()
                .unload()
                .unwrap_or_else(|f| panic!("{kind:?} {stretch}: {}", f.error));
            let loaded = &body.problem().mesh;
            let exact = exact_reference(&body, stretch);
            let err = compare_geometries(
                loaded,
                &exact,
                un.reference.geometry(),
                None,
                &VolumeQuadrature::gauss(4).unwrap(),
            )
            .unwrap();
            let i1 = stretch * stretch + 2.0 / stretch;
            let p_exact = 2.0 * C1 * (1.0 / stretch - i1 / 3.0);
            let p_err = un
                .pressure
                .iter()
                .map(|p| (p - p_exact).abs())
                .fold(0.0, f64::max)
                / p_exact.abs();
            println!(
                "{kind:?} stretch {stretch}: {} Newton iterations in {} steps; max point distance {:.2e} m, reference volume {:.9e} (exact {:.9e}) m^3, pressure {p_exact:.6} Pa, max rel. error {p_err:.2e}",
                un.report.iterations,
                un.report.load_steps,
                err.max_point_distance,
                err.volume_b,
                SIZE.iter().product::<f64>()
            );
            assert!(err.max_point_distance < 1e-9, "{kind:?} {stretch}: {err:?}");
            assert!(p_err < 1e-6, "{kind:?} {stretch}: pressure error {p_err}");
        }
    }
}
