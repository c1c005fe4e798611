//! Element residual = finite-difference gradient of the element energy; element tangent =
//! finite-difference Jacobian of the residual. Hermite and trilinear, mixed and penalty, several
//! laws, at a random (seeded) large deformation; and a mesh with several material regions (a law
//! and an incompressibility treatment per Gauss point, mixed and penalty points in one element).
use mamma_hermite::{Block, Dual8, ElementKind, mapped_block_mesh};
use mamma_material::{MaterialSpec, VolumetricForm};
use mamma_mechanics::kernel::{KernelMode, KernelTables, Workspace, element_kernel};
use mamma_mechanics::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn distorted(kind: ElementKind) -> mamma_hermite::Mesh {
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
        None,
        vec![],
        SolverSettings::default(),
    )
    .unwrap()
}

fn check(kind: ElementKind, inc: Incompressibility, law: &str) -> (f64, f64) {
    check_problem(
        &problem(kind, inc, law),
        &format!("{kind:?} {inc:?} {law:?}"),
    )
}

fn check_problem(problem: &Problem, label: &str) -> (f64, f64) {
    let layout = DofLayout::new(problem).unwrap();
    let tables = KernelTables::new(problem, layout.p_per_element);
    let mut ws = Workspace::new(&tables);
    let nl = layout.local_len;
    let nu = 3 * tables.nf;
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let e = 1;
    // element coefficients: a smooth-ish random deformation of ~10 % strain
    let mut q: Vec<f64> = (0..nl)
        .map(|i| {
            if i < nu {
                rng.random_range(-1.0..1.0) * 0.002
            } else {
                rng.random_range(-1.0..1.0) * 300.0
            }
        })
        .collect();
    // plus a large homogeneous compression along x: u_x = -0.3 X on the value coefficients
    let mut loc = Vec::new();
    layout.element_unknowns_into(&problem.mesh, e, &mut loc);
    let mut x0 = vec![nalgebra::Vector3::zeros(); tables.nf];
    problem
        .mesh
        .gather_into(e, problem.mesh.geometry(), &mut x0);
    for f in 0..tables.nf {
        q[3 * f] += -0.3 * x0[f][0];
        q[3 * f + 1] += 0.15 * x0[f][1];
    }
    element_kernel(problem, &tables, e, &q, KernelMode::Tangent, &mut ws).unwrap();
    let r = ws.r.clone();
    let k = ws.k.clone();
    let scale_u = 1e-6 * 0.05;
    let scale_p = 1e-3;
    let mut err_r: f64 = 0.0;
    let mut err_k: f64 = 0.0;
    let rmax = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let kmax = k.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for j in 0..nl {
        let h = if j < nu { scale_u } else { scale_p };
        let mut qp = q.clone();
        qp[j] += h;
        let ep = element_kernel(problem, &tables, e, &qp, KernelMode::Residual, &mut ws).unwrap();
        let rp = ws.r.clone();
        let mut qm = q.clone();
        qm[j] -= h;
        let em = element_kernel(problem, &tables, e, &qm, KernelMode::Residual, &mut ws).unwrap();
        let rm = ws.r.clone();
        err_r = err_r.max(((ep - em) / (2.0 * h) - r[j]).abs() / rmax);
        for i in 0..nl {
            err_k = err_k.max(((rp[i] - rm[i]) / (2.0 * h) - k[(i, j)]).abs() / kmax);
        }
    }
    // symmetry of the analytic tangent
    let asym = (0..nl)
        .flat_map(|i| (0..nl).map(move |j| (i, j)))
        .map(|(i, j)| (k[(i, j)] - k[(j, i)]).abs())
        .fold(0.0, f64::max)
        / kmax;
    println!(
        "{label}: residual vs FD of energy {err_r:.2e}, tangent vs FD of residual {err_k:.2e}, asymmetry {asym:.1e}"
    );
    assert!(asym < 1e-12);
    (err_r, err_k)
}

#[test]
fn element_residual_and_tangent_match_finite_differences() {
    let laws = [
        "law = \"neo-hookean\"\nc1 = 426.0",
        "law = \"mooney-rivlin\"\nc1 = 300.0\nc2 = 126.0",
        "law = \"exponential\"\nc1 = 426.0\nc2 = 2.0",
    ];
    let incs = [
        Incompressibility::Mixed,
        Incompressibility::StabilisedMixed {
            kappa_over_mu: 20.0,
        },
        Incompressibility::Penalty {
            kappa_over_mu: 50.0,
            form: VolumetricForm::SimoTaylor,
        },
        Incompressibility::Penalty {
            kappa_over_mu: 20.0,
            form: VolumetricForm::Quadratic,
        },
    ];
    for kind in [ElementKind::Hermite, ElementKind::Lagrange] {
        for inc in incs {
            for law in laws {
                let (er, ek) = check(kind, inc, law);
                assert!(er < 1e-7, "residual {er}");
                assert!(ek < 1e-6, "tangent {ek}");
            }
        }
    }
}

/// Four materials in element 1 of the distorted mesh: the default neo-Hookean (mixed), a stiff
/// Mooney-Rivlin sphere (mixed), an exponential half-space (Simo-Taylor penalty: the pressure field
/// does not act there) and a skin layer under `x_max` (stabilised mixed), later regions over
/// earlier ones; Hermite and trilinear.
#[test]
fn element_residual_and_tangent_match_finite_differences_with_regions() {
    use mamma_hermite::Selector;
    use mamma_hermite::region::Shape;
    for kind in [ElementKind::Hermite, ElementKind::Lagrange] {
        let regions = MaterialRegions::new()
            .material(
                "stiff",
                MaterialSpec::MooneyRivlin {
                    c1: 1500.0,
                    c2: 630.0,
                },
                Incompressibility::Mixed,
            )
            .material(
                "soft",
                MaterialSpec::Exponential { c1: 200.0, c2: 2.0 },
                Incompressibility::Penalty {
                    kappa_over_mu: 50.0,
                    form: VolumetricForm::SimoTaylor,
                },
            )
            .material(
                "skin",
                MaterialSpec::NeoHookean { c1: 7000.0 },
                Incompressibility::StabilisedMixed {
                    kappa_over_mu: 20.0,
                },
            )
            .region(
                "sphere",
                Selector::Within(Shape::Sphere {
                    centre: [0.03, 0.025, 0.03],
                    radius: 0.012,
                }),
                "stiff",
            )
            .region(
                "top",
                Selector::Within(Shape::HalfSpace {
                    point: [0.0, 0.0, 0.045],
                    normal: [0.0, 0.0, 1.0],
                }),
                "soft",
            )
            .region(
                "skin",
                Selector::SkinLayer {
                    faces: vec!["x_max".into()],
                    depth: 0.004,
                },
                "skin",
            );
        // 4 x 4 x 4 points for both element types, so that element 1 holds every material
        let settings = SolverSettings {
            quadrature: Some(4),
            ..SolverSettings::default()
        };
        let p = Problem::new(
            distorted(kind),
            Box::new(mamma_material::NeoHookean::new(426.0).unwrap()),
            Incompressibility::Mixed,
            vec![],
            None,
            vec![],
            settings,
        )
        .unwrap()
        .with_regions(regions)
        .unwrap();
        let t = p.tissues().unwrap().point_tissues();
        let ngp = t.points_per_element;
        let present: std::collections::BTreeSet<usize> = (0..ngp).map(|g| t.at(1, g)).collect();
        assert_eq!(
            present.len(),
            4,
            "element 1 holds all four materials: {present:?}"
        );
        let (er, ek) = check_problem(&p, &format!("{kind:?} with four materials"));
        assert!(er < 1e-7, "residual {er}");
        assert!(ek < 1e-6, "tangent {ek}");
    }
}
