//! Convergence study on a non-homogeneous problem with a manufactured solution: the block
//! 80 x 120 x 160 mm with u = A sin(pi X/Lx) sin(pi Y/Ly) sin(pi Z/Lz) (1, 0.6, 0.4),
//! A = 5 mm (strains up to ~20 %), fixed on all faces, nearly incompressible neo-Hookean
//! (kappa = 10 mu, Simo-Taylor), body force b = -Div P(F(X)) by central differences of the
//! analytic first Piola-Kirchhoff stress. Observed L2 displacement-error orders for trilinear
//! and tricubic Hermite elements (docs/mechanics.md).
use mamma_hermite::{BoxSpec, ElementKind, VolumeQuadrature};
use mamma_material::{NeoHookean, StrainState, VolumetricForm};
use mamma_mechanics::kernel::constitutive;
use mamma_mechanics::*;
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::PI;
use std::sync::Arc;

const L: [f64; 3] = [0.080, 0.120, 0.160];
const A: f64 = 0.005;
const D: [f64; 3] = [1.0, 0.6, 0.4];

fn exact_u(x: [f64; 3]) -> Vector3<f64> {
    let s = (PI * x[0] / L[0]).sin() * (PI * x[1] / L[1]).sin() * (PI * x[2] / L[2]).sin();
    Vector3::from(D) * (A * s)
}

fn exact_grad(x: [f64; 3]) -> Matrix3<f64> {
    let (s0, c0) = (PI * x[0] / L[0]).sin_cos();
    let (s1, c1) = (PI * x[1] / L[1]).sin_cos();
    let (s2, c2) = (PI * x[2] / L[2]).sin_cos();
    let g = Vector3::new(
        PI / L[0] * c0 * s1 * s2,
        PI / L[1] * s0 * c1 * s2,
        PI / L[2] * s0 * s1 * c2,
    );
    Vector3::from(D) * g.transpose() * A
}

fn problem(kind: ElementKind, n: usize) -> Problem {
    let mesh = BoxSpec::seed_block([n, n, n]).build(kind).unwrap();
    let bcs = ["x_min", "x_max", "y_min", "y_max", "z_min", "z_max"]
        .iter()
        .map(|f| BoundaryCondition::Fixed {
            faces: f.to_string(),
        })
        .collect();
    let inc = Incompressibility::Penalty {
        kappa_over_mu: 10.0,
        form: VolumetricForm::SimoTaylor,
    };
    let settings = SolverSettings {
        quadrature: Some(if kind == ElementKind::Hermite { 5 } else { 3 }),
        load_steps: 2,
        ..Default::default()
    };
    let p = Problem::new(
        mesh,
        Box::new(NeoHookean::new(426.0).unwrap()),
        inc,
        bcs,
        None,
        vec![],
        settings,
    )
    .unwrap();
    // the body force needs the constitutive law: evaluate it with a twin problem
    let twin = Arc::new(
        Problem::new(
            BoxSpec::seed_block([1, 1, 1])
                .build(ElementKind::Lagrange)
                .unwrap(),
            Box::new(NeoHookean::new(426.0).unwrap()),
            inc,
            vec![],
            None,
            vec![],
            SolverSettings::default(),
        )
        .unwrap(),
    );
    let pk1 = move |x: [f64; 3]| -> Matrix3<f64> {
        let f = Matrix3::identity() + exact_grad(x);
        let k = StrainState::from_deformation_gradient(&f).unwrap();
        let (_, s, _) = constitutive(twin.law_of(0), &k, 0.0, false);
        f * s
    };
    let body = move |x: [f64; 3]| -> [f64; 3] {
        // b = -Div P, central differences
        let h = 1e-6;
        let mut div: Vector3<f64> = Vector3::zeros();
        for j in 0..3 {
            let mut xp = x;
            xp[j] += h;
            let mut xm = x;
            xm[j] -= h;
            let dp = (pk1(xp) - pk1(xm)) / (2.0 * h);
            for i in 0..3 {
                div[i] += dp[(i, j)];
            }
        }
        [-div.x, -div.y, -div.z]
    };
    p.with_body_force(BodyForce(Arc::new(body)))
}

fn l2_error(p: &Problem, s: &State) -> f64 {
    let q = VolumeQuadrature::gauss(6).unwrap();
    let (mut e2, mut u2) = (0.0, 0.0);
    for e in 0..p.mesh.n_elements() {
        for (xi, w) in q.points.iter().zip(&q.weights) {
            let (x0, j0) = p.mesh.point_and_jacobian(e, *xi);
            let dv = j0.determinant() * w;
            let uh = p.mesh.eval(&s.displacement, e, *xi);
            let ue = exact_u([x0.x, x0.y, x0.z]);
            e2 += (uh - ue).norm_squared() * dv;
            u2 += ue.norm_squared() * dv;
        }
    }
    (e2 / u2).sqrt()
}

#[test]
fn manufactured_solution_convergence_orders() {
    for (kind, levels, min_order) in [
        (ElementKind::Lagrange, [2usize, 4, 8], 1.8),
        (ElementKind::Hermite, [1usize, 2, 4], 3.5),
    ] {
        let mut errs = Vec::new();
        println!(
            "{kind:?}: elements per direction, free unknowns, relative L2 error of u, observed order"
        );
        for n in levels {
            let p = problem(kind, n);
            let mut solver = Solver::new(&p, vec![]).unwrap();
            let sol = match solver.solve(&mut |_| {}) {
                Ok(s) => s,
                Err(f) => panic!("{kind:?} n = {n}: {}", f.error),
            };
            let e = l2_error(&p, &sol.state);
            let order = errs.last().map(|&prev: &f64| (prev / e).ln() / 2f64.ln());
            println!(
                "  {n:2} {:6} {e:.3e} {}",
                sol.report.free_unknowns,
                order
                    .map(|o| format!("{o:.2}"))
                    .unwrap_or_else(|| "-".into())
            );
            errs.push(e);
        }
        let last = (errs[1] / errs[2]).ln() / 2f64.ln();
        assert!(
            last > min_order,
            "{kind:?}: observed order {last:.2} < {min_order}"
        );
    }
}
