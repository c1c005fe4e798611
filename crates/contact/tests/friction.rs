//! A block (80 x 120 x 160 mm, quarter in y and z) compressed by 20 % between two rough plates
//! (no symmetry constraint on the contact faces)
//! bulges instead of sliding: with friction the contact-face points stay put within the stick
//! tolerance while the mid-plane bulges; with mu = 0 they slide. The plate force rises with mu.
use crate::common;

use mamma_contact::*;
use mamma_hermite::{BoxSpec, ElementKind};
use mamma_mechanics::*;
use nalgebra::Vector3;

struct Pv {
    reference: Vector3<f64>,
}

struct Outcome {
    force: f64,
    report: SolveReport,
    face_slip: f64,
    mid_bulge: f64,
    face_bulge: f64,
}

fn compress(mu: f64) -> Outcome {
    compress_with(mu, NonSymmetricSolver::default())
}

fn compress_with(mu: f64, nonsymmetric: NonSymmetricSolver) -> Outcome {
    compress_stick(mu, nonsymmetric, ContactSettings::default(), 2)
}

/// The block at `mu` on `n x n x n` Hermite elements, with the stick penalty settings
/// (`tangential_*`) and the multiplier acceleration of `stick`.
fn compress_stick(
    mu: f64,
    nonsymmetric: NonSymmetricSolver,
    stick: ContactSettings,
    n: usize,
) -> Outcome {
    let mesh = BoxSpec::seed_block([n, n, n])
        .build(ElementKind::Hermite)
        .unwrap();
    let bcs = vec![
        BoundaryCondition::Symmetry {
            faces: "y_min".into(),
            component: None,
        },
        BoundaryCondition::Symmetry {
            faces: "z_min".into(),
            component: None,
        },
    ];
    let p = common::benchmark_problem(
        mesh,
        bcs,
        SolverSettings {
            load_steps: 8,
            max_iterations: 60,
            nonsymmetric,
            ..Default::default()
        },
    );
    let plate = |name: &str, nx: f64, x: f64| PlateSpec {
        name: name.into(),
        normal: [nx, 0.0, 0.0],
        point: [x, 0.06, 0.08],
        travel: 0.008,
        to: None,
        start_touching: false,
        size: None,
        t1: None,
        friction: mu,
    };
    // the free sides roll onto the plates as the block barrels: they can touch too
    let settings = ContactSettings {
        surfaces: vec![
            "x_min".into(),
            "x_max".into(),
            "y_max".into(),
            "z_max".into(),
        ],
        tangential_ratio: stick.tangential_ratio,
        tangential_min: stick.tangential_min,
        acceleration: stick.acceleration,
        ..Default::default()
    };
    let c = ContactSet::new(
        &p,
        &[plate("left", 1.0, 0.0), plate("right", -1.0, 0.080)],
        &settings,
    )
    .unwrap();
    let mut solver = Solver::new(&p, vec![Box::new(c)]).unwrap();
    let sol = match solver.solve(&mut |_| {}) {
        Ok(s) => s,
        Err(f) => panic!("mu = {mu}: {}", f.error),
    };
    let rep = solver.reports_at(&sol.state).swap_remove(0);
    let force = rep.obstacles[1].normal_force;
    // tangential motion of points of the right contact face, and the lateral bulge
    let mut face_slip: f64 = 0.0;
    let mut face_bulge: f64 = 0.0;
    let mut mid_bulge: f64 = 0.0;
    for e in 0..p.mesh.n_elements() {
        for xi in [
            [1.0, 0.3, 0.6],
            [1.0, 1.0, 1.0],
            [1.0, 0.8, 0.2],
            [0.0, 1.0, 1.0],
            [0.0, 0.5, 0.5],
        ] {
            // positions only: at mu = 1 the coarse mesh folds at the block's edges (det F < 0 at
            // an element corner where the side rolls onto the plate, not at a Gauss point)
            let reference = p.mesh.point(e, xi);
            let d = sol.state.deformed_point(&p, e, xi) - reference;
            let pv = Pv { reference };
            if (pv.reference.x - 0.08).abs() < 1e-12 {
                face_slip = face_slip.max(Vector3::new(0.0, d.y, d.z).norm());
            }
            if (pv.reference.y - 0.12).abs() < 1e-12 && (pv.reference.x - 0.08).abs() < 1e-12 {
                face_bulge = face_bulge.max(d.y);
            }
            if (pv.reference.y - 0.12).abs() < 1e-12 && (pv.reference.x - 0.04).abs() < 1e-12 {
                mid_bulge = mid_bulge.max(d.y);
            }
        }
    }
    println!(
        "mu = {mu}: plate force {force:.4} N, max tangential motion of contact-face points {:.4} mm, lateral bulge at the face {:.3} mm, at the mid-plane {:.3} mm ({} steps, {} iterations)",
        face_slip * 1e3,
        face_bulge * 1e3,
        mid_bulge * 1e3,
        sol.report.steps.len(),
        sol.report.newton_iterations
    );
    Outcome {
        force,
        report: sol.report,
        face_slip,
        mid_bulge,
        face_bulge,
    }
}

#[test]
fn rough_plates_make_the_block_bulge_and_raise_the_force() {
    let free = compress(0.0);
    let rough = compress(0.3);
    let sticky = compress(1.0);
    // frictionless: homogeneous, the faces slide by the full lateral expansion
    let l: f64 = 1.0 - 0.016 / 0.080;
    let exact = 2.0 * 426.0 * (l.powi(-2) - l) * 0.120 * 0.160;
    assert!(
        (free.force - exact).abs() / exact < 1e-3,
        "{} vs {exact}",
        free.force
    );
    let k = 1.0 / l.sqrt() - 1.0;
    let lateral = ((0.120 * k).powi(2) + (0.160 * k).powi(2)).sqrt();
    assert!((free.face_slip - lateral).abs() < 1e-4 * lateral.max(1.0));
    assert!((free.mid_bulge - free.face_bulge).abs() < 1e-6);
    // rough: the faces slide much less and the middle bulges (barrelling)
    assert!(
        rough.face_slip < 0.5 * free.face_slip,
        "slip {}",
        rough.face_slip
    );
    assert!(rough.mid_bulge > 2.0 * rough.face_bulge);
    // sticky (mu = 1): the contact faces barely slide (only near their edges, where the normal
    // traction falls to zero and slip is the physical outcome) while the middle bulges
    assert!(
        sticky.face_slip < 0.1 * free.face_slip,
        "slip {}",
        sticky.face_slip
    );
    assert!(sticky.mid_bulge > 10.0 * sticky.face_bulge);
    // force rises with mu
    assert!(free.force < rough.force && rough.force < sticky.force);
}

/// The non-symmetric frictional tangent solved by GMRES preconditioned with the symmetric slip
/// tangent's LDL^T (the default) takes the same Newton path as the sparse LU: the same
/// iterations and the same force, since both give the exact Newton step; no GMRES solve falls
/// back to LU here.
#[test]
fn gmres_and_lu_take_the_same_frictional_newton_path() {
    let gmres = compress_with(0.3, NonSymmetricSolver::SymmetricPartGmres);
    let lu = compress_with(0.3, NonSymmetricSolver::Lu);
    let (g, l) = (&gmres.report.stages, &lu.report.stages);
    println!(
        "GMRES: {} Newton iterations, {} GMRES solves ({} iterations, {:.1} per solve), {} LU; LU: {} Newton iterations; forces {:.9} / {:.9} N",
        gmres.report.newton_iterations,
        g.gmres_solves,
        g.gmres_iterations,
        g.gmres_iterations as f64 / g.gmres_solves.max(1) as f64,
        g.lu_solves,
        lu.report.newton_iterations,
        gmres.force,
        lu.force
    );
    assert_eq!(gmres.report.newton_iterations, lu.report.newton_iterations);
    assert!((gmres.force - lu.force).abs() <= 1e-8 * lu.force);
    assert!(g.gmres_solves > 0 && g.lu_solves == 0, "{g:?}");
    assert!(l.lu_solves > 0 && l.gmres_solves == 0, "{l:?}");
}

/// A stick penalty as stiff as the normal one (10x the default) makes Newton stall at small
/// line-search fractions; the stall watch softens it (`tangential_min`) and the block then
/// takes the default's 8-step load path without a cut-back and reaches the same force: the
/// augmentation makes stick exact whatever the penalty. (Measured with `mamma run`: softening
/// off, the stiff stick cut back 4 times and the changed load path moved the force by 2.6e-4.)
#[test]
fn a_stalled_stiff_stick_is_softened_and_gives_the_default_force() {
    let default = compress(0.3);
    let stiff = compress_stick(
        0.3,
        NonSymmetricSolver::default(),
        ContactSettings {
            tangential_ratio: 1.0,
            ..Default::default()
        },
        2,
    );
    let rel = (stiff.force - default.force).abs() / default.force;
    println!(
        "default stick: {:.9} N, {} iterations, {} cut-backs; stiff stick: {:.9} N, {} iterations, {} cut-backs; difference {rel:.2e}",
        default.force,
        default.report.newton_iterations,
        default.report.cutbacks,
        stiff.force,
        stiff.report.newton_iterations,
        stiff.report.cutbacks
    );
    assert_eq!(stiff.report.cutbacks, 0);
    assert_eq!(stiff.report.steps.len(), default.report.steps.len());
    assert!(rel < 1e-4, "{rel:.3e}");
}

/// The single-element block at mu = 0.3: with the stick stiff (softening off) its first load
/// step failed (line search without decrease down to a step of 1e-4); the stall watch softens
/// the stick and all 8 steps converge without a cut-back.
#[test]
fn the_one_element_frictional_block_converges_in_its_eight_steps() {
    let one = compress_stick(
        0.3,
        NonSymmetricSolver::default(),
        ContactSettings::default(),
        1,
    );
    println!(
        "1 x 1 x 1, mu = 0.3: {:.6} N, {} iterations, {} steps, {} cut-backs",
        one.force,
        one.report.newton_iterations,
        one.report.steps.len(),
        one.report.cutbacks
    );
    assert_eq!(one.report.cutbacks, 0);
    assert_eq!(one.report.steps.len(), 8);
}

/// Anderson mixing of the multiplier passes (the default) against the plain Uzawa update, on
/// the single-element block at mu = 0.3 with a soft stick (`eps_T = 1e-3 eps_N`, whose plain
/// passes contract slowly, about `k / (k + eps_T)` each): the same fixed point, so the same
/// force to the constraint tolerance, in fewer Newton iterations.
#[test]
fn anderson_mixed_passes_reach_the_plain_force_in_fewer_iterations() {
    let soft = |acceleration| ContactSettings {
        tangential_ratio: 1e-3,
        tangential_min: 1e-3,
        acceleration,
        ..Default::default()
    };
    let run = |a| compress_stick(0.3, NonSymmetricSolver::default(), soft(a), 1);
    let plain = run(Acceleration::None);
    let mixed = run(Acceleration::default());
    let rel = (mixed.force - plain.force).abs() / plain.force;
    println!(
        "soft stick, 1 x 1 x 1: plain {:.9} N in {} iterations ({} cut-backs), Anderson {:.9} N in {} ({} cut-backs), difference {rel:.2e}",
        plain.force,
        plain.report.newton_iterations,
        plain.report.cutbacks,
        mixed.force,
        mixed.report.newton_iterations,
        mixed.report.cutbacks
    );
    assert!(rel < 1e-4, "{rel:.3e}");
    assert!(
        mixed.report.newton_iterations < plain.report.newton_iterations,
        "Anderson {} against plain {} iterations",
        mixed.report.newton_iterations,
        plain.report.newton_iterations
    );
}
