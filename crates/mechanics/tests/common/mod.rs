//! Shared fixture of the mechanics integration tests.
use mamma_hermite::{ElementKind, PhantomPart, PhantomSpec};
use mamma_material::NeoHookean;
use mamma_mechanics::*;

/// The quarter phantom (Hermite, `level`) under gravity `[0, g, 0]` m/s^2 (`g > 0`: prone,
/// hanging along +y; `g < 0`: supine), neo-Hookean `c1 = 426 Pa`, density 1000 kg/m^3, chest
/// wall fixed, symmetry planes x = 0 and z = 0.
#[allow(dead_code)] // the block tests include this module for `block_conditions` only
pub fn gravity_phantom(
    level: usize,
    g: f64,
    inc: Incompressibility,
    settings: SolverSettings,
) -> Problem {
    let mesh = PhantomSpec::level(PhantomPart::Quarter, level)
        .build(ElementKind::Hermite)
        .unwrap();
    let bcs = vec![
        BoundaryCondition::Fixed {
            faces: "chest_wall".into(),
        },
        BoundaryCondition::Symmetry {
            faces: "symmetry_x".into(),
            component: None,
        },
        BoundaryCondition::Symmetry {
            faces: "symmetry_z".into(),
            component: None,
        },
    ];
    Problem::new(
        mesh,
        Box::new(NeoHookean::new(426.0).unwrap()),
        inc,
        bcs,
        Some(Gravity {
            density: 1000.0,
            acceleration: [0.0, g, 0.0],
        }),
        vec![],
        settings,
    )
    .unwrap()
}

/// Largest distance between two displacement fields on the level-`level` quarter phantom at three
/// points of every element \[m\]: fields, not raw dofs (the derivative dofs carry scale factors;
/// the triple cross derivatives at the core corner weigh ~5e-6, so a force-based tolerance
/// leaves their values loose while the field itself is determined).
#[allow(dead_code)] // not every test binary that includes this module compares fields
pub fn field_distance(level: usize, a: &State, b: &State) -> f64 {
    let mesh = PhantomSpec::level(PhantomPart::Quarter, level)
        .build(ElementKind::Hermite)
        .unwrap();
    let mut d: f64 = 0.0;
    for e in 0..mesh.n_elements() {
        for xi in [[0.5, 0.5, 0.5], [0.1, 0.9, 0.3], [1.0, 1.0, 1.0]] {
            let ua = mesh.eval(&a.displacement, e, xi);
            let ub = mesh.eval(&b.displacement, e, xi);
            d = d.max((ua - ub).norm());
        }
    }
    d
}

/// The conditions of the analytic block (the shared benchmark note): symmetry on `x_min`, `y_min`
/// and `z_min`, `x_max` moved by -30 mm along x (80 -> 50 mm).
#[allow(dead_code)] // not every test binary that includes this module solves the block
pub fn block_conditions() -> Vec<BoundaryCondition> {
    vec![
        BoundaryCondition::Symmetry {
            faces: "x_min".into(),
            component: None,
        },
        BoundaryCondition::Symmetry {
            faces: "y_min".into(),
            component: None,
        },
        BoundaryCondition::Symmetry {
            faces: "z_min".into(),
            component: None,
        },
        BoundaryCondition::Displacement {
            faces: "x_max".into(),
            value: [Some(-0.030), None, None],
        },
    ]
}
