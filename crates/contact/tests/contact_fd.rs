//! Contact contributions to residual and tangent against finite differences: the residual is the
//! gradient of the contact energy (frictionless), the tangent the Jacobian of the residual
//! (frictionless and sticking friction), on a curved Hermite skin pressed into a tilted plate.
use mamma_contact::*;
use mamma_hermite::{ElementKind, PhantomPart, PhantomSpec};
use mamma_material::NeoHookean;
use mamma_mechanics::*;
use nalgebra::Vector3;

/// Energy, global residual, global tangent and the touched unknowns with their weights.
type Evaluated = (
    f64,
    Vec<f64>,
    Option<nalgebra::DMatrix<f64>>,
    Vec<(usize, f64)>,
);

fn setup(friction: f64) -> (Problem, ContactSet) {
    let mesh = PhantomSpec::level(PhantomPart::Quarter, 1)
        .build(ElementKind::Hermite)
        .unwrap();
    let p = Problem::new(
        mesh,
        Box::new(NeoHookean::new(426.0).unwrap()),
        Incompressibility::Mixed,
        vec![],
        None,
        vec![],
        SolverSettings::default(),
    )
    .unwrap();
    // a tilted plate touching the side of the phantom, moving 4 mm in
    let n = Vector3::new(-1.0, -0.2, -0.1).normalize();
    let plate = PlateSpec {
        name: "tilted".into(),
        normal: [n.x, n.y, n.z],
        point: [
            0.0405 - 0.0045 * n.x,
            0.01 - 0.0045 * n.y,
            0.005 - 0.0045 * n.z,
        ],
        travel: 0.0085,
        size: None,
        t1: None,
        friction,
        to: None,
        start_touching: false,
    };
    let c = ContactSet::new(&p, &[plate], &ContactSettings::default()).unwrap();
    (p, c)
}

fn eval(p: &Problem, c: &ContactSet, u: &[Vector3<f64>], tangent: bool) -> Evaluated {
    // global residual over displacement unknowns by scattering the element entries
    let layout = DofLayout::new(p).unwrap();
    let x: Vec<Vector3<f64>> = p
        .mesh
        .geometry()
        .iter()
        .zip(u)
        .map(|(a, b)| a + b)
        .collect();
    let ctx = ContributionContext {
        problem: p,
        layout: &layout,
        displacement: u,
        geometry: &x,
        load_factor: 1.0,
        tangent,
    };
    let mut sink = ElementSink::default();
    let e = c.assemble(&ctx, &mut sink).unwrap();
    let n = 3 * p.mesh.n_dofs();
    let mut r = vec![0.0; n];
    let mut k = if tangent {
        Some(nalgebra::DMatrix::zeros(n, n))
    } else {
        None
    };
    let mut touched = Vec::new();
    for (el, re, ke) in &sink.entries {
        let dofs = p.mesh.element_dofs(*el);
        let w = p.mesh.element_weights(*el);
        for a in 0..dofs.len() {
            for i in 0..3 {
                let ga = 3 * dofs[a] as usize + i;
                r[ga] += w[a] * re[3 * a + i];
                touched.push((ga, w[a]));
                if let (Some(k), Some(ke)) = (k.as_mut(), ke.as_ref()) {
                    for b in 0..dofs.len() {
                        for j in 0..3 {
                            let gb = 3 * dofs[b] as usize + j;
                            k[(ga, gb)] += w[a] * w[b] * ke[(3 * a + i, 3 * b + j)];
                        }
                    }
                }
            }
        }
    }
    for (unknowns, re, ke) in &sink.global {
        for (a, &ga) in unknowns.iter().enumerate() {
            r[ga] += re[a];
            touched.push((ga, 1.0));
            if let (Some(k), Some(ke)) = (k.as_mut(), ke.as_ref()) {
                for (b, &gb) in unknowns.iter().enumerate() {
                    k[(ga, gb)] += ke[(a, b)];
                }
            }
        }
    }
    touched.sort_by_key(|a| a.0);
    touched.dedup_by_key(|a| a.0);
    (e, r, k, touched)
}

#[test]
fn contact_residual_and_tangent_match_finite_differences() {
    // (friction, slip): frictionless; sticking friction; slipping friction (consistent,
    // non-symmetric tangent)
    for (friction, slip) in [(0.0, false), (0.5, false), (0.5, true)] {
        let (p, mut c) = setup(friction);
        // frictionless: a smooth displacement field (a bit of compression along x);
        // with friction: a rigid motion along the plate normal, so every point sticks
        let n = c.plates()[0].n;
        let u: Vec<Vector3<f64>> = p
            .mesh
            .geometry()
            .iter()
            .zip(p.mesh.dofs())
            .map(|(x, d)| {
                let s = if d.order == 0 { 1.0 } else { 0.0 };
                if friction == 0.0 || slip {
                    Vector3::new(-0.02 * x[0] + 1e-4 * s, 0.01 * x[1], 0.005 * x[2])
                } else {
                    -n * (0.001 * s)
                }
            })
            .collect();
        // the friction history starts from the undeformed state
        {
            let layout = DofLayout::new(&p).unwrap();
            let u0 = vec![Vector3::zeros(); p.mesh.n_dofs()];
            let x0 = p.mesh.geometry().to_vec();
            let ctx = ContributionContext {
                problem: &p,
                layout: &layout,
                displacement: &u0,
                geometry: &x0,
                load_factor: 1.0,
                tangent: false,
            };
            c.begin_step(&ctx).unwrap();
        }
        let (_, r, k, touched) = eval(&p, &c, &u, true);
        let k = k.unwrap();
        assert!(!touched.is_empty(), "plate must touch");
        let rmax = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let kmax = k.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let h = 1e-8;
        let (mut er, mut ek) = (0.0f64, 0.0f64);
        for &(g, _) in touched.iter().step_by(7) {
            let mut up = u.clone();
            up[g / 3][g % 3] += h;
            let mut um = u.clone();
            um[g / 3][g % 3] -= h;
            let (ep, rp, _, _) = eval(&p, &c, &up, false);
            let (em, rm, _, _) = eval(&p, &c, &um, false);
            if friction == 0.0 {
                er = er.max(((ep - em) / (2.0 * h) - r[g]).abs() / rmax);
            }
            for i in 0..r.len() {
                ek = ek.max(((rp[i] - rm[i]) / (2.0 * h) - k[(i, g)]).abs() / kmax);
            }
        }
        println!(
            "friction {friction}: {} touched unknowns, residual vs FD energy {er:.2e}, tangent vs FD residual {ek:.2e}",
            touched.len()
        );
        assert!(er < 1e-6 && ek < 1e-5);
    }
}
