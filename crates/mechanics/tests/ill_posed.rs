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

/// Two unit hexahedra (Gmsh 4.1 text) that share no node: element 1 on `[0, 1]^3` with its face
/// `x = 0` as the physical surface `fixed`, element 2 on `[2, 3] x [0, 1]^2`, held by nothing.
fn two_loose_hexahedra() -> String {
    let corners = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 1.0],
        [1.0, 1.0, 1.0],
        [0.0, 1.0, 1.0],
    ];
    let mut nodes = String::new();
    let mut coords = String::new();
    for (shift, base) in [(0.0, 1), (2.0, 9)] {
        for (k, c) in corners.iter().enumerate() {
            nodes += &format!("{}\n", base + k);
            coords += &format!("{} {} {}\n", c[0] + shift, c[1], c[2]);
        }
    }
    format!(
        "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$PhysicalNames\n1\n2 1 \"fixed\"\n$EndPhysicalNames\n\
         $Entities\n0 0 1 1\n1 0 0 0 0 1 1 1 1 0\n1 0 0 0 3 1 1 0 0\n$EndEntities\n\
         $Nodes\n1 16 1 16\n3 1 0 16\n{nodes}{coords}$EndNodes\n\
         $Elements\n2 3 1 3\n3 1 5 2\n1 1 2 3 4 5 6 7 8\n2 9 10 11 12 13 14 15 16\n\
         2 1 3 1\n3 1 4 8 5\n$EndElements\n"
    )
}

/// A piece of the body held by nothing (here a second element sharing no node with the
/// supported one) leaves the tangent singular although no global rigid motion is free: the
/// solver reports the regularised pivots and names a node of the loose piece.
#[test]
fn a_loose_piece_is_reported_as_a_singular_tangent_at_its_nodes() {
    let mesh =
        mamma_hermite::gmsh_from_text(&two_loose_hexahedra(), std::path::Path::new("loose.msh"))
            .unwrap();
    assert_eq!(mesh.n_elements(), 2);
    let loose: Vec<usize> = mesh.elements()[1].to_vec();
    let p = Problem::builder(mesh, law())
        .incompressibility(Incompressibility::Mixed)
        .boundary(BoundaryCondition::Fixed {
            faces: "fixed".into(),
        })
        .gravity(Gravity {
            density: 1000.0,
            acceleration: [0.0, -9.81, 0.0],
        })
        .build()
        .unwrap();
    let mut solver = Solver::new(&p, vec![]).expect("no global rigid motion is free");
    let report = match solver.solve(&mut |_| {}) {
        Ok(sol) => sol.report,
        Err(f) => {
            println!("failed as expected: {}", f.error);
            f.report
        }
    };
    let singular = report
        .singular_tangent
        .expect("the loose element makes the tangent singular");
    println!("{singular:?}");
    assert!(singular.regularised_pivots >= 1);
    let node = singular.node.expect("the pivot's row maps to a node");
    assert!(
        loose.contains(&node),
        "node {node} is not one of the loose element's {loose:?}"
    );
    assert_eq!(
        singular.newton_iteration, 0,
        "the first tangent is singular"
    );
}

/// A volume quadrature that leaves every element with zero-energy (hourglass) modes is refused
/// at setup, naming the field: 2 points per direction on tricubic Hermite elements (the block
/// "converged" there to an element inverted between its Gauss points), 1 on trilinear ones; the
/// smallest admissible rules build.
#[test]
fn under_integrated_elements_are_refused() {
    for (kind, q, ok) in [
        (ElementKind::Hermite, 2, false),
        (ElementKind::Hermite, 1, false),
        (ElementKind::Hermite, MIN_HERMITE_QUADRATURE, true),
        (ElementKind::Lagrange, 1, false),
        (ElementKind::Lagrange, MIN_LAGRANGE_QUADRATURE, true),
    ] {
        let mesh = BoxSpec::seed_block([1, 1, 1]).build(kind).unwrap();
        let built = Problem::new(
            mesh,
            law(),
            Incompressibility::Mixed,
            vec![],
            None,
            vec![],
            SolverSettings {
                quadrature: Some(q),
                ..Default::default()
            },
        );
        match (built, ok) {
            (Ok(_), true) => {}
            (
                Err(MechanicsError::InvalidField {
                    field: ProblemField::Solver("quadrature"),
                    value,
                    ..
                }),
                false,
            ) => assert_eq!(value, q.to_string()),
            (other, _) => panic!("{kind:?}, quadrature {q}: {:?}", other.err()),
        }
    }
}
