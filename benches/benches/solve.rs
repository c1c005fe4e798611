//! Whole solves, as `mamma run` does them: the scene's contributions (a fresh contact set),
//! `Solver::new` (numbering, sparsity pattern, dead loads) and `Solver::solve` from the undeformed
//! state to load factor 1 (load stepping, Newton, augmentations), with the scene's default solver
//! settings (assembly on the ambient rayon pool, sequential factorisation). Mesh generation and
//! scene parsing are not timed.
//!
//! * `solve/block`: `examples/scenes/block.toml` (one Hermite element, the analytic block).
//! * `solve/phantom-<ml|cc|prone>/L1`: `mamma_scene::Preset` (the example scenes, level 1).
//! * `solve/phantom-<ml|cc|prone>/L2`: the same at level 2, only with `MAMMA_BENCH_LEVEL2=1`
//!   (one to two minutes per solve, so about 15-20 minutes per scene for criterion's minimum of
//!   ten samples plus warm-up).
//!
//! Each benchmark prints the solver's own report of its last run (load steps, Newton iterations,
//! time in assembly and in the linear solver).

use criterion::{BatchSize, Criterion, SamplingMode, criterion_group, criterion_main};
use mamma_benches::{
    MEASUREMENT_TIME, SLOW_SAMPLE_SIZE, WARM_UP_TIME, block_prepared, contributions, demo_prepared,
    level2_solves,
};
use mamma_mechanics::{SolveReport, Solver};

fn solves(c: &mut Criterion) {
    let mut g = c.benchmark_group("solve");
    g.sampling_mode(SamplingMode::Flat)
        .sample_size(SLOW_SAMPLE_SIZE);
    let mut scenes = vec![("block".to_string(), block_prepared())];
    let levels: &[usize] = if level2_solves() { &[1, 2] } else { &[1] };
    for &level in levels {
        for kind in ["ml", "cc", "prone"] {
            scenes.push((
                format!("phantom-{kind}/L{level}"),
                demo_prepared(kind, level),
            ));
        }
    }
    if !level2_solves() {
        eprintln!("solve/phantom-*/L2 skipped (set MAMMA_BENCH_LEVEL2=1)");
    }
    for (name, (prepared, text, path)) in &scenes {
        let mut last: Option<SolveReport> = None;
        g.bench_function(name.as_str(), |b| {
            b.iter_batched(
                || contributions(prepared, text, path),
                |c| {
                    let mut solver = Solver::new(&prepared.problem, c).expect("solver");
                    let sol = solver
                        .solve(&mut |_| {})
                        .unwrap_or_else(|f| panic!("{name}: {}", f.error));
                    last = Some(sol.report);
                },
                BatchSize::PerIteration,
            )
        });
        if let Some(r) = last {
            eprintln!(
                "{name}: {} free unknowns, {} factor entries, {} steps, {} Newton iterations, {} cut-backs; \
                 last run {:.3} s: assembly {:.3} s ({:.0} %), linear solver {:.3} s ({:.0} %)",
                r.free_unknowns,
                r.factor_entries,
                r.steps.len(),
                r.newton_iterations,
                r.cutbacks,
                r.wall_time_s,
                r.assembly_time_s,
                100.0 * r.assembly_time_s / r.wall_time_s,
                r.solve_time_s,
                100.0 * r.solve_time_s / r.wall_time_s
            );
        }
    }
    g.finish();
}

fn config() -> Criterion {
    Criterion::default()
        .measurement_time(MEASUREMENT_TIME)
        .warm_up_time(WARM_UP_TIME)
        .sample_size(SLOW_SAMPLE_SIZE)
}

criterion_group! {
    name = benches;
    config = config();
    targets = solves
}
criterion_main!(benches);
