//! The inverse element kernel against finite differences (the material crate's harness): the
//! residual is the gradient of the element energy in the loaded coefficients and pressures, the
//! tangent the Jacobian of the residual in the reference coefficients and pressures; and at load
//! factor 0 the residual and energy equal the forward kernel's at the same state. Hermite and
//! trilinear, mixed and penalty, three laws, gravity, a dead traction and a dead pressure, at a
//! large seeded deformation.
use mamma_hermite::{Block, Dual8, ElementKind, Mesh, mapped_block_mesh};
use mamma_material::testing::{SplitMix64, fd_gradient, fd_jacobian};
use mamma_material::{MaterialSpec, VolumetricForm};
use mamma_mechanics::kernel::{KernelMode, KernelTables, Workspace, element_kernel};
use mamma_mechanics::*;
use mamma_unload::kernel::{ElementInput, FaceLoad, FaceTables, InverseWorkspace, inverse_element};
use nalgebra::Vector3;

/// Element under test (touches the x_max and y_max faces of the 2 x 1 x 1 block).
const ELEMENT: usize = 1;

fn distorted(kind: ElementKind) -> Mesh {
    let map = |p: [Dual8; 3]| -> [Dual8; 3] {
        let [u, v, w] = p;
        [
            u * 0.04 + v * w * 0.004,
            v * 0.05 + u * u * 0.003,
            w * 0.06 + (u * 2.0).sin() * 0.004,
        ]
    };
    mapped_block_mesh(kind, Block::uniform(Box::new(map), [2, 1, 1])).unwrap()
}

fn problem(kind: ElementKind, inc: Incompressibility, law: &str) -> Problem {
    let material: MaterialSpec = toml::from_str(law).unwrap();
    Problem::new(
        distorted(kind),
        material.build().unwrap(),
        inc,
        vec![],
        Some(Gravity {
            density: 1000.0,
            acceleration: [3.0, 9.81, -2.0],
        }),
        vec![],
        SolverSettings::default(),
    )
    .unwrap()
}

/// The element's faces in a face set, with a load.
fn faces_of(mesh: &Mesh, set: &str, load: FaceLoad) -> Vec<(mamma_hermite::LocalFace, FaceLoad)> {
    mesh.face_set(set)
        .unwrap()
        .iter()
        .filter(|bf| bf.element == ELEMENT)
        .map(|bf| (bf.face, load))
        .collect()
}

/// Reference coefficients (the mesh's), loaded ones (30 % compression along x, 15 % stretch
/// along y, plus a seeded perturbation), pressures.
fn state(p: &Problem, np: usize) -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>, Vec<f64>) {
    let nf = p.mesh.n_element_functions();
    let mut xr = vec![Vector3::zeros(); nf];
    p.mesh.gather_into(ELEMENT, p.mesh.geometry(), &mut xr);
    let mut rng = SplitMix64::new(42);
    let xl = xr
        .iter()
        .map(|x| {
            Vector3::new(0.7 * x.x, 1.15 * x.y, x.z)
                + Vector3::from_fn(|_, _| rng.uniform_in(-1.0, 1.0) * 0.002)
        })
        .collect();
    let pr = (0..np).map(|_| rng.uniform_in(-1.0, 1.0) * 300.0).collect();
    (xr, xl, pr)
}

fn split(v: &[f64], nf: usize) -> (Vec<Vector3<f64>>, Vec<f64>) {
    let x = (0..nf)
        .map(|f| Vector3::new(v[3 * f], v[3 * f + 1], v[3 * f + 2]))
        .collect();
    (x, v[3 * nf..].to_vec())
}

fn join(x: &[Vector3<f64>], p: &[f64]) -> Vec<f64> {
    x.iter()
        .flat_map(|v| [v.x, v.y, v.z])
        .chain(p.iter().copied())
        .collect()
}

/// Worst relative errors: residual vs FD of the energy, tangent vs FD of the residual, and the
/// residual and energy at load factor 0 against the forward kernel.
fn check(kind: ElementKind, inc: Incompressibility, law: &str) -> [f64; 4] {
    let p = problem(kind, inc, law);
    let layout = DofLayout::new(&p).unwrap();
    let tables = KernelTables::new(&p, layout.p_per_element);
    let faces = FaceTables::new(&p).unwrap();
    let (nf, np) = (tables.nf, tables.np);
    let (xr, xl, pr) = state(&p, np);
    let mut loads = faces_of(
        &p.mesh,
        "x_max",
        FaceLoad::Traction(Vector3::new(-40.0, 15.0, 5.0)),
    );
    loads.extend(faces_of(&p.mesh, "y_max", FaceLoad::Pressure(25.0)));
    assert_eq!(loads.len(), 2);
    let eval =
        |xl: &[Vector3<f64>], xr: &[Vector3<f64>], pr: &[f64], lambda: f64, tangent: bool| {
            let mut ws = InverseWorkspace::new(&tables);
            let input = ElementInput {
                element: ELEMENT,
                loaded: xl,
                reference: xr,
                pressure: pr,
                load_factor: lambda,
                faces: &loads,
            };
            let e = inverse_element(&p, &tables, &faces, &input, tangent, &mut ws).unwrap();
            (e, ws)
        };
    let (_, ws) = eval(&xl, &xr, &pr, 1.0, true);
    let size = 0.05;
    let mu = p.material.shear_modulus();
    let steps: Vec<f64> = (0..3 * nf + np)
        .map(|j| if j < 3 * nf { 1e-3 * size } else { 1e-3 * mu })
        .collect();
    // residual = d(energy)/d(loaded, p) at fixed reference
    let grad = fd_gradient(
        |v| {
            let (x, q) = split(v, nf);
            eval(&x, &xr, &q, 1.0, false).0
        },
        &join(&xl, &pr),
        &steps,
    );
    let rmax = ws.r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let err_r = grad
        .iter()
        .zip(&ws.r)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
        / rmax;
    // tangent = d(residual)/d(reference, p)
    let jac = fd_jacobian(
        |v| {
            let (x, q) = split(v, nf);
            eval(&xl, &x, &q, 1.0, false).1.r
        },
        &join(&xr, &pr),
        &steps,
    );
    let err_k = (&jac - &ws.k).amax() / ws.k.amax();
    // load factor 0: the forward kernel at the same state
    let (e_inv, ws0) = eval(&xl, &xr, &pr, 0.0, false);
    let mut fws = Workspace::new(&tables);
    let q: Vec<f64> = join(
        &xl.iter().zip(&xr).map(|(a, b)| a - b).collect::<Vec<_>>(),
        &pr,
    );
    let e_fwd = element_kernel(&p, &tables, ELEMENT, &q, KernelMode::Residual, &mut fws).unwrap();
    let err_fwd = ws0
        .r
        .iter()
        .zip(&fws.r)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
        / fws.r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let err_e = (e_inv - e_fwd).abs() / e_fwd.abs();
    println!(
        "{kind:?} {inc:?} {law:?}: residual vs FD of energy {err_r:.2e}, tangent vs FD of residual {err_k:.2e}, forward residual {err_fwd:.2e}, forward energy {err_e:.2e}"
    );
    [err_r, err_k, err_fwd, err_e]
}

const LAWS: [&str; 3] = [
    "law = \"neo-hookean\"\nc1 = 426.0",
    "law = \"mooney-rivlin\"\nc1 = 300.0\nc2 = 126.0",
    "law = \"exponential\"\nc1 = 426.0\nc2 = 2.0",
];

const PENALTY: Incompressibility = Incompressibility::Penalty {
    kappa_over_mu: 50.0,
    form: VolumetricForm::SimoTaylor,
};

fn assert_small([er, ek, ef, ee]: [f64; 4]) {
    assert!(er < 1e-8, "residual {er}");
    assert!(ek < 1e-8, "tangent {ek}");
    assert!(ef < 1e-12, "forward residual {ef}");
    assert!(ee < 1e-12, "forward energy {ee}");
}

/// Every trilinear case and the Hermite mixed neo-Hookean case (the adaptive FD of a
/// 200-unknown Hermite element costs 10-30 s per case).
#[test]
fn inverse_residual_and_tangent_match_finite_differences_and_the_forward_kernel() {
    for inc in [Incompressibility::Mixed, PENALTY] {
        for law in LAWS {
            assert_small(check(ElementKind::Lagrange, inc, law));
        }
    }
    assert_small(check(
        ElementKind::Hermite,
        Incompressibility::Mixed,
        LAWS[0],
    ));
}

/// The remaining Hermite cases:
/// `cargo test --release -p mamma-unload --test integration -- --ignored --nocapture inverse_kernel::`.
#[test]
#[ignore]
fn all_hermite_cases() {
    for law in &LAWS[1..] {
        assert_small(check(ElementKind::Hermite, Incompressibility::Mixed, law));
    }
    for law in LAWS {
        assert_small(check(ElementKind::Hermite, PENALTY, law));
    }
}
