//! Bad input gets a typed error before any solve: a loaded mesh with no support, supports that
//! leave the loads unbalanced, a body-force field, invalid settings.
use mamma_material::NeoHookean;
use mamma_mechanics::{
    BodyForce, BoundaryCondition, Gravity, Incompressibility, Problem, SolverSettings,
};
use mamma_unload::{FixedPoint, LoadedBody, UnloadError};
use std::sync::Arc;

use crate::common;

fn phantom_with(bcs: Vec<BoundaryCondition>) -> Problem {
    Problem::new(
        common::phantom(1),
        Box::new(NeoHookean::new(common::C1).unwrap()),
        Incompressibility::Mixed,
        bcs,
        Some(Gravity {
            density: common::DENSITY,
            acceleration: [0.0, common::G, 0.0],
        }),
        vec![],
        SolverSettings::default(),
    )
    .unwrap()
}

/// The weight of the level-1 quarter phantom \[N\].
fn weight(p: &Problem) -> f64 {
    common::DENSITY * common::G * p.mesh.volume(p.quadrature())
}

#[test]
fn a_loaded_mesh_without_support_is_rejected_with_its_load_resultant() {
    let p = phantom_with(vec![]);
    let w = weight(&p);
    match LoadedBody::new(p).unwrap_err() {
        UnloadError::NoSupport { load_resultant } => {
            assert!(
                (load_resultant[1] - w).abs() < 1e-12 * w,
                "{load_resultant:?}"
            );
            assert!(load_resultant[0].abs() + load_resultant[2].abs() < 1e-12 * w);
        }
        e => panic!("{e}"),
    }
}

#[test]
fn supports_that_leave_the_load_direction_free_are_rejected() {
    let sym = |faces: &str| BoundaryCondition::Symmetry {
        faces: faces.into(),
        component: None,
    };
    let p = phantom_with(vec![sym("symmetry_x"), sym("symmetry_z")]);
    let w = weight(&p);
    match LoadedBody::new(p).unwrap_err() {
        UnloadError::UnderConstrained {
            free,
            load_resultant,
        } => {
            // the free translation is along y (either sign)
            let direction: Vec<f64> = free
                .split_once("translation along (")
                .and_then(|(_, rest)| rest.split_once(')'))
                .map(|(v, _)| v.split(',').filter_map(|c| c.trim().parse().ok()).collect())
                .unwrap_or_default();
            assert!(
                direction.len() == 3
                    && direction[0].abs() < 0.01
                    && (direction[1].abs() - 1.0).abs() < 0.01
                    && direction[2].abs() < 0.01,
                "{free}"
            );
            assert!((load_resultant[1] - w).abs() < 1e-12 * w);
        }
        e => panic!("{e}"),
    }
}

#[test]
fn body_force_fields_are_not_supported() {
    let p = phantom_with(common::phantom_supports())
        .with_body_force(BodyForce(Arc::new(|_| [0.0, 1.0, 0.0])));
    assert!(matches!(
        LoadedBody::new(p).unwrap_err(),
        UnloadError::Unsupported { .. }
    ));
}

#[test]
fn invalid_fixed_point_settings_are_typed_errors() {
    let body = LoadedBody::new(phantom_with(common::phantom_supports())).unwrap();
    let f = FixedPoint::default()
        .tolerance(0.0)
        .unload(&body)
        .unwrap_err();
    assert!(matches!(
        f.error,
        UnloadError::InvalidParameter {
            name: "tolerance",
            ..
        }
    ));
    assert_eq!(f.last.geometry(), body.problem().mesh.geometry());
}

/// A loaded block of length `L` whose `x_max` support says it was displaced by `1.5 L`: its
/// reference would have length `-L/2`. The continuation follows the reference until it
/// degenerates (length `L (1 - 1.5 lambda)`, zero at `lambda = 2/3`) and reports the inverted
/// reference element with the last converged reference.
#[test]
fn a_reference_that_would_be_inverted_is_a_typed_error_with_the_last_converged_reference() {
    use mamma_hermite::{BoxSpec, ElementKind};
    let length = 0.05;
    let mesh = BoxSpec {
        size: [length; 3],
        elements: [1, 1, 1],
        origin: [0.0; 3],
        grading: Default::default(),
    }
    .build(ElementKind::Lagrange)
    .unwrap();
    let sym = |faces: &str| BoundaryCondition::Symmetry {
        faces: faces.into(),
        component: None,
    };
    let p = Problem::new(
        mesh,
        Box::new(NeoHookean::new(common::C1).unwrap()),
        Incompressibility::Mixed,
        vec![
            sym("x_min"),
            sym("y_min"),
            sym("z_min"),
            BoundaryCondition::Displacement {
                faces: "x_max".into(),
                value: [Some(1.5 * length), None, None],
            },
        ],
        None,
        vec![],
        SolverSettings::default(),
    )
    .unwrap();
    let body = LoadedBody::new(p).unwrap();
    let f = mamma_unload::InverseSolver::new(&body)
        .unwrap()
        .unload()
        .unwrap_err();
    println!("{}", f.error);
    match f.error {
        UnloadError::InvertedReference {
            load_factor,
            last_converged,
            ..
        } => {
            assert!(load_factor > 2.0 / 3.0, "{load_factor}");
            assert!(
                (0.6..2.0 / 3.0).contains(&last_converged),
                "{last_converged}"
            );
        }
        e => panic!("{e}"),
    }
    // the last converged reference is admissible and shorter than the loaded block
    let x_max = f
        .last
        .node_positions()
        .iter()
        .map(|p| p.x)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(x_max > 0.0 && x_max < length, "{x_max}");
}
