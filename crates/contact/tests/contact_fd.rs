//! Contact contributions to residual and tangent against finite differences: the residual is the
//! gradient of the contact energy (frictionless), the tangent the Jacobian of the residual
//! (frictionless and sticking friction), on a curved Hermite skin pressed into a tilted plate.
use crate::common;

use mamma_contact::*;
use mamma_hermite::ElementKind;
use mamma_material::testing::fd_jacobian;
use mamma_mechanics::*;
use nalgebra::Vector3;

/// Energy, global residual, global tangent and the touched unknowns with their weights.
type Evaluated = (
    f64,
    Vec<f64>,
    Option<nalgebra::DMatrix<f64>>,
    Vec<(usize, f64)>,
);

fn setup(friction: f64, rule: ContactRule) -> (Problem, ContactSet) {
    setup_with(friction, rule, false)
}

fn setup_with(friction: f64, rule: ContactRule, symmetric_friction: bool) -> (Problem, ContactSet) {
    // the former level-1 counts (28 elements): the FD check costs one residual per dof and the
    // kernels it checks do not depend on the counts
    let mesh = common::phantom::coarse_quarter()
        .build(ElementKind::Hermite)
        .unwrap();
    let p = common::benchmark_problem(mesh, vec![], SolverSettings::default());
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
    // a stick penalty as stiff as the normal one, so that the sliding case slips on every rule;
    // the constant mortar multipliers on 2 x 2 sub-squares (the face's mean gap does not slip,
    // and the sub-square indexing is checked too)
    let settings = ContactSettings {
        rule,
        subdivisions: if rule == ContactRule::MortarConstant {
            2
        } else {
            1
        },
        tangential_ratio: 1.0,
        symmetric_friction,
        ..Default::default()
    };
    let c = ContactSet::new(&p, &[plate], &settings).unwrap();
    (p, c)
}

/// Call `f` with the contribution context of displacement `u` at load factor 1.
fn at_state<R>(
    p: &Problem,
    u: &[Vector3<f64>],
    tangent: bool,
    f: impl FnOnce(&ContributionContext<'_>) -> R,
) -> R {
    let layout = DofLayout::new(p).unwrap();
    let x: Vec<Vector3<f64>> = p
        .mesh
        .geometry()
        .iter()
        .zip(u)
        .map(|(a, b)| a + b)
        .collect();
    f(&ContributionContext {
        problem: p,
        layout: &layout,
        displacement: u,
        geometry: &x,
        load_factor: 1.0,
        tangent,
    })
}

fn eval(p: &Problem, c: &ContactSet, u: &[Vector3<f64>], tangent: bool) -> Evaluated {
    let mut sink = ElementSink::default();
    let e = at_state(p, u, tangent, |ctx| c.assemble(ctx, &mut sink).unwrap());
    let (r, k, touched) = scattered(p, &sink, tangent);
    (e, r, k, touched)
}

/// The global residual and tangent over displacement unknowns of a sink's entries, and the
/// touched unknowns with their weights.
fn scattered(
    p: &Problem,
    sink: &ElementSink,
    tangent: bool,
) -> (Vec<f64>, Option<nalgebra::DMatrix<f64>>, Vec<(usize, f64)>) {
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
    (r, k, touched)
}

/// A smooth displacement field (a bit of compression along x) that slides the skin along the
/// tilted plate.
fn sliding_field(p: &Problem) -> Vec<Vector3<f64>> {
    p.mesh
        .geometry()
        .iter()
        .zip(p.mesh.dofs())
        .map(|(x, d)| {
            let s = if d.order == 0 { 1.0 } else { 0.0 };
            Vector3::new(-0.02 * x[0] + 1e-4 * s, 0.01 * x[1], 0.005 * x[2])
        })
        .collect()
}

fn reports(p: &Problem, c: &ContactSet, u: &[Vector3<f64>]) -> Vec<PlateReport> {
    at_state(p, u, false, |ctx| c.plate_reports(ctx))
}

#[test]
fn contact_residual_and_tangent_match_finite_differences() {
    // (friction, slip): frictionless; sticking friction; slipping friction (consistent,
    // non-symmetric tangent)
    let cases = [(0.0, false), (0.5, false), (0.5, true)];
    for (rule, (friction, slip)) in [
        ContactRule::ControlNet,
        ContactRule::Gauss,
        ContactRule::Mortar,
        ContactRule::MortarConstant,
    ]
    .into_iter()
    .flat_map(|r| cases.map(|c| (r, c)))
    {
        let (p, mut c) = setup(friction, rule);
        // frictionless: a smooth displacement field (a bit of compression along x);
        // with friction: a rigid motion along the plate normal, so every point sticks
        let n = c.plates()[0].n;
        let u: Vec<Vector3<f64>> = if friction == 0.0 || slip {
            sliding_field(&p)
        } else {
            p.mesh
                .dofs()
                .iter()
                .map(|d| -n * if d.order == 0 { 0.001 } else { 0.0 })
                .collect()
        };
        // the friction history starts from the undeformed state
        let u0 = vec![Vector3::zeros(); p.mesh.n_dofs()];
        at_state(&p, &u0, false, |ctx| c.begin_step(ctx).unwrap());
        let (_, r, k, touched) = eval(&p, &c, &u, true);
        let k = k.unwrap();
        let rep = reports(&p, &c, &u).swap_remove(0);
        // the branch under test is the one the points are in
        if friction > 0.0 && slip {
            assert!(rep.slip_area > 0.0, "{rule:?}: no point slips");
        } else {
            assert!(
                rep.slip_area == 0.0 && rep.stick_area > 0.0,
                "{rule:?}: {rep:?}"
            );
        }
        assert!(!touched.is_empty(), "plate must touch");
        let rmax = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let kmax = k.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        // every 7th touched unknown, perturbed through the harness's five-point stencil
        let probe: Vec<usize> = touched.iter().step_by(7).map(|t| t.0).collect();
        let at = |y: &[f64]| {
            let mut up = u.clone();
            for (&g, v) in probe.iter().zip(y) {
                up[g / 3][g % 3] = *v;
            }
            eval(&p, &c, &up, false)
        };
        let y0: Vec<f64> = probe.iter().map(|&g| u[g / 3][g % 3]).collect();
        let h = 1e-8;
        let steps = vec![h; y0.len()];
        let fd_r = fd_jacobian(|y| vec![at(y).0], &y0, &steps);
        let fd_k = fd_jacobian(|y| at(y).1, &y0, &steps);
        let (mut er, mut ek) = (0.0f64, 0.0f64);
        for (col, &g) in probe.iter().enumerate() {
            if friction == 0.0 {
                er = er.max((fd_r[(0, col)] - r[g]).abs() / rmax);
            }
            for i in 0..r.len() {
                ek = ek.max((fd_k[(i, col)] - k[(i, g)]).abs() / kmax);
            }
        }
        println!(
            "{rule:?}, friction {friction}, slip {slip}: stick area {:.3e}, slip area {:.3e} m^2, {} touched unknowns, residual vs FD energy {er:.2e}, tangent vs FD residual {ek:.2e}",
            rep.stick_area,
            rep.slip_area,
            touched.len()
        );
        assert!(er < 1e-6 && ek < 1e-5);
    }
}

/// The symmetric correction that preconditions GMRES (`Contribution::symmetric_correction`):
/// at a slipping state, the consistent tangent plus the correction is exactly the tangent of
/// `symmetric_friction = true` (the slip tangent without `mu eps_N tau n^T`), which is
/// symmetric; the correction is not zero (the tangent is non-symmetric there), and a set whose
/// tangent is already symmetric gives none.
#[test]
fn the_symmetric_correction_gives_the_symmetric_slip_tangent() {
    for rule in [
        ContactRule::ControlNet,
        ContactRule::Gauss,
        ContactRule::Mortar,
        ContactRule::MortarConstant,
    ] {
        let (p, mut c) = setup_with(0.5, rule, false);
        let (_, mut cs) = setup_with(0.5, rule, true);
        let u = sliding_field(&p);
        let u0 = vec![Vector3::zeros(); p.mesh.n_dofs()];
        at_state(&p, &u0, false, |ctx| c.begin_step(ctx).unwrap());
        at_state(&p, &u0, false, |ctx| cs.begin_step(ctx).unwrap());
        assert!(reports(&p, &c, &u)[0].slip_area > 0.0, "{rule:?}: no slip");
        let k = eval(&p, &c, &u, true).2.unwrap();
        let ks = eval(&p, &cs, &u, true).2.unwrap();
        let mut sink = ElementSink::default();
        let given = at_state(&p, &u, true, |ctx| {
            c.symmetric_correction(ctx, &mut sink).unwrap()
        });
        assert!(given, "{rule:?}: a frictional set gives a correction");
        let corr = scattered(&p, &sink, true).1.unwrap();
        let scale = ks.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let off = (&k + &corr - &ks)
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()))
            / scale;
        let asym = (&ks - ks.transpose())
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()))
            / scale;
        let size = corr.iter().fold(0.0f64, |m, v| m.max(v.abs())) / scale;
        println!(
            "{rule:?}: |K + C - K_sym| {off:.1e}, |K_sym - K_sym^T| {asym:.1e}, |C| {size:.1e} (relative to max |K_sym|)"
        );
        assert!(off < 1e-12 && asym < 1e-12 && size > 1e-3, "{rule:?}");
        let mut unused = ElementSink::default();
        let none = at_state(&p, &u, true, |ctx| {
            cs.symmetric_correction(ctx, &mut unused).unwrap()
        });
        assert!(
            !none && unused.entries.is_empty(),
            "{rule:?}: a symmetric set gives none"
        );
    }
}
