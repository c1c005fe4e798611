//! Cost of the contact layer per Newton iteration: `ContactSet::assemble` through the
//! `Contribution` trait (broad phase over the skin faces' element boxes, then the skin Gauss
//! points under the plate: gaps, tractions, element residuals and, with `tangent`, the 3 x 3
//! point stiffnesses spread over the element's 192 x 192 block) into a fresh `ElementSink`.
//!
//! * `contact/ml/L<level>/<tangent|residual>`: the demo's ML plate (`mamma_scene::Preset::PhantomMl`,
//!   frictionless, chest wall sliding) at its final position (load factor 1) on the converged
//!   compressed quarter phantom of that level, with the converged augmented-Lagrangian
//!   multipliers: the bench solves the scene during setup (about 3 s at level 1 and a minute at
//!   level 2; the state is then cached for `benches/tracking.rs`).
//! * `contact/far-plate/L<level>/tangent`: a plate normal to `x` that stays 50 mm from the body
//!   (it never touches): the cost of a plate that does nothing.
//!
//! The number of candidate faces, touched elements and active points is printed during setup.

use criterion::{Criterion, criterion_group, criterion_main};
use mamma_benches::{
    MEASUREMENT_TIME, SAMPLE_SIZE, WARM_UP_TIME, demo_prepared_for_setup,
    displacement_and_geometry, solve_and_cache,
};
use mamma_contact::{ContactSet, ContactSettings, PlateSpec};
use mamma_mechanics::{Contribution, ContributionContext, DofLayout, ElementSink};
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
        eprintln!(
            "contact/ml/L{level}: {skin} skin faces ({} Gauss points), {} touched elements, {} active points, plate force {:.3} N",
            16 * skin,
            sink.entries.len(),
            rep[0]["active_points"],
            rep[0]["normal_force"].as_f64().unwrap_or(f64::NAN)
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

fn config() -> Criterion {
    Criterion::default()
        .measurement_time(MEASUREMENT_TIME)
        .warm_up_time(WARM_UP_TIME)
        .sample_size(SAMPLE_SIZE)
}

criterion_group! {
    name = benches;
    config = config();
    targets = contact
}
criterion_main!(benches);
