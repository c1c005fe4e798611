//! Cost of the contact layer per Newton iteration: `ContactSet::assemble` through the
//! `Contribution` trait (broad phase over the skin faces' element boxes, then the enforcement
//! points (control points) under the plate: gaps, tractions, element residuals and, with
//! `tangent`, the 3 x 3 point stiffnesses spread over the element's 192 x 192 block) into a fresh
//! `ElementSink`.
//!
//! * `contact/ml/L<level>/<tangent|residual>`: the demo's ML plate (`mamma_scene::Preset::PhantomMl`,
//!   frictionless, chest wall sliding) at its final position (load factor 1) on the converged
//!   compressed quarter phantom of that level, with the converged augmented-Lagrangian
//!   multipliers: the bench solves the scene during setup (about 3 s at level 1 and a minute at
//!   level 2; the state is then cached for `benches/tracking.rs`).
//! * `contact/far-plate/L<level>/tangent`: a plate normal to `x` that stays 50 mm from the body
//!   (it never touches): the cost of a plate that does nothing.
//!
//! * `contact-newton/ml/L2/<frictionless|mu-0.2>`: one whole Newton iteration (tangent assembly
//!   of the elements and the plate, factorisation, solve, residual assembly at the update) at the
//!   converged level-2 ML state, with the frictionless plate (symmetric: LDL^T) and the same plate
//!   with Coulomb friction mu = 0.2 (friction history at the reference state, so points stick and
//!   slip; the consistent slip tangent is not symmetric: sparse LU over both triangles).
//!
//! The number of candidate faces, touched elements and active points is printed during setup.

use criterion::{Criterion, criterion_group, criterion_main};
use mamma_benches::{
    MEASUREMENT_TIME, SAMPLE_SIZE, WARM_UP_TIME, demo_prepared_for_setup,
    displacement_and_geometry, solve_and_cache,
};
use mamma_benches::{apply_update, pivot_signs};
use mamma_contact::{ContactSet, ContactSettings, PlateSpec};
use mamma_mechanics::assembly::Assembler;
use mamma_mechanics::krylov::solve_preconditioned;
use mamma_mechanics::linsolve::{LdltSolver, LuSolver};
use mamma_mechanics::solver::node_block_ordering;
use mamma_mechanics::{
    Contribution, ContributionContext, DofLayout, ElementSink, NonSymmetricSolver,
};
use std::hint::black_box;

fn far_plate() -> PlateSpec {
    PlateSpec {
        name: "far".into(),
        normal: [-1.0, 0.0, 0.0],
        point: [0.100, 0.06, 0.04],
        travel: 0.0,
        to: Some([0.090, 0.06, 0.04]),
        start_touching: false,
        size: None,
        t1: None,
        friction: 0.0,
    }
}

fn contact(c: &mut Criterion) {
    let mut g = c.benchmark_group("contact");
    for level in [1, 2] {
        let (prepared, text, path) = demo_prepared_for_setup("ml", level);
        let problem = &prepared.problem;
        let (solver, state) = solve_and_cache(&prepared, &text, &path, "ml", level);
        let plate = &solver.contributions()[0];
        let far: Box<dyn Contribution> = Box::new(
            ContactSet::new(problem, &[far_plate()], &ContactSettings::default())
                .expect("far plate"),
        );
        let layout = DofLayout::new(problem).expect("layout");
        let (u, x) = displacement_and_geometry(problem, &state);
        let ctx = |tangent| ContributionContext {
            problem,
            layout: &layout,
            displacement: &u,
            geometry: &x,
            load_factor: 1.0,
            tangent,
        };
        let (ct, cr) = (ctx(true), ctx(false));
        let mut sink = ElementSink::default();
        plate.assemble(&ct, &mut sink).expect("contact");
        let rep = plate.report(&cr);
        let skin = problem.mesh.face_set("skin").expect("skin").len();
        let any: &dyn std::any::Any = plate.as_ref();
        let per_face = any
            .downcast_ref::<ContactSet>()
            .map_or(0, ContactSet::points_per_face);
        eprintln!(
            "contact/ml/L{level}: {skin} skin faces ({} enforcement points), {} touched elements, {} active points, plate force {:.3} N",
            per_face * skin,
            sink.entries.len(),
            rep.obstacles[0].active_points,
            rep.obstacles[0].normal_force
        );
        for (mode, cx) in [("tangent", &ct), ("residual", &cr)] {
            g.bench_function(format!("ml/L{level}/{mode}"), |b| {
                b.iter(|| {
                    let mut sink = ElementSink::default();
                    let e = plate.assemble(black_box(cx), &mut sink).expect("contact");
                    black_box((e, sink))
                })
            });
        }
        let mut sink = ElementSink::default();
        far.assemble(&ct, &mut sink).expect("far contact");
        assert!(sink.entries.is_empty(), "the far plate touches the body");
        g.bench_function(format!("far-plate/L{level}/tangent"), |b| {
            b.iter(|| {
                let mut sink = ElementSink::default();
                let e = far.assemble(black_box(&ct), &mut sink).expect("contact");
                black_box((e, sink))
            })
        });
    }
    g.finish();
}

/// The scene's plates with friction `mu` (the start already shifted by `start_touching`).
fn rough_plates(set: &ContactSet, mu: f64) -> Vec<PlateSpec> {
    set.plates()
        .iter()
        .map(|p| PlateSpec {
            name: p.name.clone(),
            normal: p.n.into(),
            point: p.point.into(),
            travel: p.travel,
            to: None,
            start_touching: false,
            size: p
                .half_size
                .iter()
                .all(|h| h.is_finite())
                .then_some(p.half_size),
            t1: Some(p.t1.into()),
            friction: mu,
        })
        .collect()
}

/// One Newton iteration at `z` with `contributions`: tangent assembly, factorisation (LDL^T
/// for a symmetric tangent; for the frictional one sparse LU, or the LDL^T of the symmetric slip
/// tangent with GMRES, the solver's default), solve, residual assembly at the full update.
fn newton_iteration(c: &mut Criterion) {
    let mut g = c.benchmark_group("contact-newton");
    let level = 2;
    let (prepared, text, path) = demo_prepared_for_setup("ml", level);
    let problem = &prepared.problem;
    let (solver, state) = solve_and_cache(&prepared, &text, &path, "ml", level);
    let z = solver.unknowns_of(&state);
    let any: &dyn std::any::Any = solver.contributions()[0].as_ref();
    let plate = any.downcast_ref::<ContactSet>().expect("the ML plate");
    let settings = prepared.scene.contact.clone().unwrap_or_default();
    let layout = DofLayout::new(problem).expect("layout");
    let (u0, x0) =
        displacement_and_geometry(problem, &mamma_mechanics::State::zero(problem, layout.n_p));
    for (name, mu, nonsymmetric) in [
        ("frictionless", 0.0, NonSymmetricSolver::default()),
        ("mu-0.2", 0.2, NonSymmetricSolver::Lu),
        ("mu-0.2-gmres", 0.2, NonSymmetricSolver::SymmetricPartGmres),
    ] {
        let mut set = ContactSet::new(problem, &rough_plates(plate, mu), &settings).expect("plate");
        set.begin_step(&ContributionContext {
            problem,
            layout: &layout,
            displacement: &u0,
            geometry: &x0,
            load_factor: 1.0,
            tangent: false,
        })
        .expect("history");
        let cs: Vec<Box<dyn Contribution>> = vec![Box::new(set)];
        let mut asm = Assembler::with_contributions(problem, &cs).expect("assembler");
        let a = asm
            .assemble(problem, &z, 1.0, true, None, &cs)
            .expect("assembly");
        let mut dz = asm.free_part(&a.residual);
        let symmetric = asm.upper.is_none();
        let gmres = !symmetric && nonsymmetric == NonSymmetricSolver::SymmetricPartGmres;
        let order = node_block_ordering(problem, &asm.layout).expect("ordering");
        let mut ldlt = (symmetric || gmres).then(|| {
            LdltSolver::analyse(&asm.matrix, pivot_signs(&asm.layout), Some(order), 1)
                .expect("analysis")
        });
        let mut lu =
            (!symmetric && !gmres).then(|| LuSolver::analyse(&asm.matrix).expect("analysis"));
        let gmres_iterations = std::cell::Cell::new(0);
        let mut step = |asm: &mut Assembler, dz: &mut Vec<f64>| {
            let a = asm
                .assemble(problem, black_box(&z), 1.0, true, None, &cs)
                .expect("tangent");
            *dz = asm.free_part(&a.residual);
            dz.iter_mut().for_each(|v| *v = -*v);
            if let (Some(l), true) = (ldlt.as_mut(), gmres) {
                // the solver's default for a frictional tangent
                let m = asm.symmetric_approximation.as_ref().expect("a correction");
                l.factorize(m).expect("LDL^T");
                let upper = asm.upper.as_deref().expect("both triangles");
                let info = solve_preconditioned(&asm.matrix, upper, l, dz, &Default::default())
                    .expect("GMRES");
                assert!(info.converged, "{info:?}");
                gmres_iterations.set(info.iterations);
            } else if let Some(l) = ldlt.as_mut() {
                l.factorize(&asm.matrix).expect("LDL^T");
                l.solve(&asm.matrix, dz, 4).expect("solve");
            }
            if let Some(l) = lu.as_mut() {
                l.factorize(&asm.matrix, asm.upper.as_deref().expect("both triangles"))
                    .expect("LU");
                l.solve(dz, 4).expect("solve");
            }
            let z1 = apply_update(&asm.layout, &z, dz, 1.0);
            asm.assemble(problem, &z1, 1.0, false, None, &cs).is_ok()
        };
        step(&mut asm, &mut dz);
        eprintln!(
            "contact-newton/ml/L{level}/{name}: {} free unknowns, {}",
            asm.layout.n_free,
            match (symmetric, gmres) {
                (true, _) => "LDL^T".to_string(),
                (false, true) => format!(
                    "GMRES, {} iterations, LDL^T of the symmetric slip tangent",
                    gmres_iterations.get()
                ),
                (false, false) => "LU".to_string(),
            }
        );
        g.bench_function(format!("ml/L{level}/{name}"), |b| {
            b.iter(|| black_box(step(&mut asm, &mut dz)))
        });
    }
    g.finish();
}

fn config() -> Criterion {
    Criterion::default()
        .measurement_time(MEASUREMENT_TIME)
        .warm_up_time(WARM_UP_TIME)
        .sample_size(SAMPLE_SIZE)
}

criterion_group! {
    name = benches;
    config = config();
    targets = contact, newton_iteration
}
criterion_main!(benches);
