//! A plate that ends beyond a node the supports hold in place along its normal is a setup error
//! that names the plate, the node and the overlap; a plate bounded short of the support, or a
//! support that leaves the plate's direction free, is accepted.
use crate::common;

use mamma_contact::*;
use mamma_hermite::{BoxSpec, ElementKind};
use mamma_mechanics::*;

/// The seed block with `x_min` under `support`.
fn block(support: BoundaryCondition) -> Problem {
    let mesh = BoxSpec::seed_block([2, 1, 1])
        .build(ElementKind::Hermite)
        .unwrap();
    common::benchmark_problem(mesh, vec![support], SolverSettings::default())
}

/// A plate pressing the top face `z = 160 mm` down by 10 mm; `size` bounds it in x and y.
fn top_plate(size: Option<[f64; 2]>, centre_x: f64) -> PlateSpec {
    PlateSpec {
        name: "top".into(),
        normal: [0.0, 0.0, -1.0],
        point: [centre_x, 0.06, 0.160],
        travel: 0.010,
        size,
        t1: Some([1.0, 0.0, 0.0]),
        friction: 0.0,
        to: None,
        start_touching: false,
    }
}

fn settings() -> ContactSettings {
    ContactSettings {
        surfaces: vec!["z_max".into()],
        ..Default::default()
    }
}

#[test]
fn a_plate_ending_beyond_a_fixed_node_is_a_setup_error() {
    let fixed = block(BoundaryCondition::Fixed {
        faces: "x_min".into(),
    });
    let err = ContactSet::new(&fixed, &[top_plate(None, 0.04)], &settings()).unwrap_err();
    println!("{err}");
    let ContactError::HeldBehindPlate {
        plate,
        node,
        overlap,
    } = err
    else {
        panic!("expected HeldBehindPlate, got {err:?}");
    };
    assert_eq!(plate, "top");
    let x = fixed.mesh.node_positions()[node];
    assert!(
        x.x.abs() < 1e-12 && (x.z - 0.160).abs() < 1e-12,
        "node {node} at {x:?}"
    );
    assert!((overlap - 0.010).abs() < 1e-12, "overlap {overlap}");
    // bounded short of the support (x in [10, 80] mm): accepted
    let bounded = top_plate(Some([0.035, 0.1]), 0.045);
    assert!(ContactSet::new(&fixed, &[bounded], &settings()).is_ok());
    // a symmetry plane on x_min holds x only: the plate moves its nodes along z freely
    let sliding = block(BoundaryCondition::Symmetry {
        faces: "x_min".into(),
        component: None,
    });
    assert!(ContactSet::new(&sliding, &[top_plate(None, 0.04)], &settings()).is_ok());
}
