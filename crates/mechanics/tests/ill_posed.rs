//! Ill-posed problems are diagnosed, not solved into garbage: free rigid-body motions are named
//! before any factorisation; inverted and zero-volume input meshes are rejected.
use mamma_hermite::{
    Block, BoxSpec, Dual8, ElementKind, PhantomPart, PhantomSpec, mapped_block_mesh,
};
use mamma_material::NeoHookean;
use mamma_mechanics::*;

fn law() -> Box<NeoHookean> {
    Box::new(NeoHookean::new(426.0).unwrap())
}

#[test]
fn under_constrained_scenes_name_the_free_motions() {
    // gravity on a phantom held by nothing: all six rigid motions are free
    let mesh = PhantomSpec::level(PhantomPart::Quarter, 1)
        .build(ElementKind::Hermite)
        .unwrap();
    let g = Some(Gravity {
        density: 1000.0,
        acceleration: [0.0, 9.81, 0.0],
    });
    let p = Problem::new(
        mesh,
        law(),
        Incompressibility::Mixed,
        vec![],
        g,
        vec![],
        SolverSettings::default(),
    )
    .unwrap();
    let err = Solver::new(&p, vec![]).unwrap_err();
    println!("{err}");
    match &err {
        MechanicsError::UnderConstrained { free, .. } => {
            assert_eq!(
                free.matches("translation").count() + free.matches("rotation").count(),
                6,
                "{free}"
            );
        }
        e => panic!("expected UnderConstrained, got {e}"),
    }
    // a block on one symmetry plane x = 0: translations along y and z and the rotation about x
    // stay free
    let mesh = BoxSpec::seed_block([1, 1, 1])
        .build(ElementKind::Hermite)
        .unwrap();
    let bcs = vec![BoundaryCondition::Symmetry {
        faces: "x_min".into(),
        component: None,
    }];
    let p = Problem::new(
        mesh,
        law(),
        Incompressibility::Mixed,
        bcs,
        None,
        vec![Traction::pressure("x_max", 100.0)],
        SolverSettings::default(),
    )
    .unwrap();
    let err = Solver::new(&p, vec![]).unwrap_err();
    println!("{err}");
    let MechanicsError::UnderConstrained { free, .. } = &err else {
        panic!("{err}")
    };
    assert_eq!(free.split(';').count(), 3, "{free}");
    // the block of the benchmark (three symmetry planes) is fine
    let mesh = BoxSpec::seed_block([1, 1, 1])
        .build(ElementKind::Hermite)
        .unwrap();
    let bcs = ["x_min", "y_min", "z_min"]
        .iter()
        .map(|f| BoundaryCondition::Symmetry {
            faces: f.to_string(),
            component: None,
        })
        .collect();
    let p = Problem::new(
        mesh,
        law(),
        Incompressibility::Mixed,
        bcs,
        None,
        vec![],
        SolverSettings::default(),
    )
    .unwrap();
    assert!(Solver::new(&p, vec![]).is_ok());
}

#[test]
fn inverted_and_zero_volume_meshes_are_errors() {
    // a left-handed map: every element inverted
    let inverted = mapped_block_mesh(
        ElementKind::Hermite,
        Block::uniform(
            Box::new(|p: [Dual8; 3]| [-(p[0] * 0.1), p[1] * 0.1, p[2] * 0.1]),
            [1, 1, 1],
        ),
    )
    .unwrap();
    let err = Problem::new(
        inverted,
        law(),
        Incompressibility::Mixed,
        vec![],
        None,
        vec![],
        SolverSettings::default(),
    )
    .unwrap_err();
    println!("{err}");
    assert!(err.to_string().contains("inverted"), "{err}");
    // a flat element (zero thickness): rejected by the mesh builder or the orientation check
    let flat = mapped_block_mesh(
        ElementKind::Lagrange,
        Block::uniform(
            Box::new(|p: [Dual8; 3]| [p[0] * 0.1, p[1] * 0.1, p[2] * 1e-30]),
            [1, 1, 1],
        ),
    );
    match flat {
        Err(e) => println!("{e}"),
        Ok(m) => {
            let err = Problem::new(
                m,
                law(),
                Incompressibility::Mixed,
                vec![],
                None,
                vec![],
                SolverSettings::default(),
            )
            .unwrap_err();
            println!("{err}");
            assert!(err.to_string().contains("inverted or degenerate"), "{err}");
        }
    }
}
