//! Cost of the mechanics layer per Newton iteration, on the prone quarter phantom
//! ([`mamma_benches::gravity_problem`]: mixed u-p, neo-Hookean `c1 = 426 Pa`, chest wall fixed,
//! symmetry planes, gravity along `+y`) at the smooth prone-like state
//! [`mamma_benches::prone_like_unknowns`] (load factor 1).
//!
//! * `kernel/<basis>/tangent`, `kernel/<basis>/residual`: one `element_kernel` call (energy,
//!   residual and, for `tangent`, the analytic tangent) of the last (shell) element of the level-1
//!   mesh; `hermite` has 64 functions and 4x4x4 Gauss points (200 local unknowns with the 8
//!   nodal pressures), `trilinear` 8 functions and 2x2x2 points (25 with the element pressure).
//! * `kernel/<basis>/fd-tangent`: `element_fd_tangent` of the same element (2 n residuals,
//!   symmetrised), the finite-difference alternative (`TangentKind::FiniteDifference`).
//! * `assembly/<tangent|residual>-<n>t/L<level>`: one `Assembler::assemble(problem, z, 1, tangent,
//!   None, &[])` inside a rayon pool of `n` = 1 or 2 threads; `assembly/tangent-converged-2t/L1`
//!   is the same at the converged prone state, to check that the state does not matter;
//!   `assembly/fold-check-<n>t/L<level>`: `State::smallest_det_f` with `FOLD_CHECK_POINTS` (5^3
//!   points per element, elements in parallel) at the same state in a pool of `n` threads, the
//!   check of each step accepted at a loose tolerance.
//! * `ldlt/ordering/L<level>`: `solver::node_block_ordering` (the default ordering: METIS
//!   nested dissection of the node graph);
//!   `ldlt/analyse/L<level>`: `LdltSolver::analyse` with it (symbolic factorisation, workspaces);
//!   `ldlt/factorize/L<level>`: the numeric factorisation (scaling + faer's supernodal `LDL^T`,
//!   sequential as the solver does by default); `ldlt/factorize-par2/L<level>`: the same with
//!   `parallel_factorization` (2 threads); `ldlt/solve/L<level>`: one solve with up to 4
//!   iterative refinement steps, as in the solver. The setup prints the factor's size and flop
//!   count, and the same for the geometric nested-dissection ordering
//!   [`mamma_benches::nested_dissection_ordering`] (what a different ordering would gain;
//!   `crates/mechanics/examples/profile_factor.rs` compares all three with AMD).
//! * `newton/iteration/L<level>`: tangent assembly + factorisation + solve + the update + one
//!   residual assembly at the updated point (the step length the line search would accept first,
//!   found once in setup), 2 threads for assembly as the CLI's default.
//!
//! `newton/iteration/L3` and `ldlt/factorize-par2/L3` take about 1.5 minutes each and run only
//! with `MAMMA_BENCH_HEAVY=1`.
//!
//! Problem sizes and factor statistics are printed to stderr during setup.

use criterion::{
    BenchmarkGroup, BenchmarkId, Criterion, SamplingMode, Throughput, criterion_group,
    criterion_main, measurement::WallTime,
};
use mamma_benches::{
    LEVELS, MEASUREMENT_TIME, SAMPLE_SIZE, SLOW_SAMPLE_SIZE, WARM_UP_TIME, apply_update,
    factor_statistics, gravity_problem, heavy, nested_dissection_ordering, pivot_signs, pool,
    prone_like_unknowns,
};
use mamma_hermite::ElementKind;
use mamma_mechanics::assembly::Assembler;
use mamma_mechanics::kernel::{KernelMode, Workspace, element_fd_tangent, element_kernel};
use mamma_mechanics::linsolve::LdltSolver;
use mamma_mechanics::solver::node_block_ordering;
use mamma_mechanics::{FOLD_CHECK_POINTS, Problem, Solver};
use std::hint::black_box;

fn slow(g: &mut BenchmarkGroup<'_, WallTime>) {
    g.sampling_mode(SamplingMode::Flat)
        .sample_size(SLOW_SAMPLE_SIZE);
}

fn fast(g: &mut BenchmarkGroup<'_, WallTime>) {
    g.sampling_mode(SamplingMode::Auto).sample_size(SAMPLE_SIZE);
}

fn kernels(c: &mut Criterion) {
    let mut g = c.benchmark_group("kernel");
    for (kind, name) in [
        (ElementKind::Hermite, "hermite"),
        (ElementKind::Lagrange, "trilinear"),
    ] {
        let p = gravity_problem(1, kind);
        let asm = Assembler::new(&p).expect("assembler");
        let z = prone_like_unknowns(&p, &asm.layout);
        let e = p.mesh.n_elements() - 1;
        let mut loc = Vec::new();
        asm.layout.element_unknowns_into(&p.mesh, e, &mut loc);
        let q: Vec<f64> = loc.iter().map(|&(k, w)| w * z[k]).collect();
        let t = &asm.tables;
        eprintln!(
            "kernel/{name}: {} functions, {} Gauss points, {} local unknowns",
            t.nf,
            t.ngp,
            q.len()
        );
        let mut ws = Workspace::new(t);
        fast(&mut g);
        g.bench_function(format!("{name}/tangent"), |b| {
            b.iter(|| {
                element_kernel(&p, t, e, black_box(&q), KernelMode::Tangent, &mut ws)
                    .expect("kernel")
            })
        });
        g.bench_function(format!("{name}/residual"), |b| {
            b.iter(|| {
                element_kernel(&p, t, e, black_box(&q), KernelMode::Residual, &mut ws)
                    .expect("kernel")
            })
        });
        if kind == ElementKind::Hermite {
            slow(&mut g);
        }
        g.bench_function(format!("{name}/fd-tangent"), |b| {
            b.iter(|| element_fd_tangent(&p, t, e, black_box(&q), &mut ws).expect("fd kernel"))
        });
    }
    g.finish();
}

struct Level {
    level: usize,
    problem: Problem,
    z: Vec<f64>,
}

fn levels() -> Vec<Level> {
    LEVELS
        .iter()
        .map(|&level| {
            let problem = gravity_problem(level, ElementKind::Hermite);
            let asm = Assembler::new(&problem).expect("assembler");
            let z = prone_like_unknowns(&problem, &asm.layout);
            Level { level, problem, z }
        })
        .collect()
}

fn assembly(c: &mut Criterion) {
    let mut g = c.benchmark_group("assembly");
    slow(&mut g);
    for lv in levels() {
        let p = &lv.problem;
        let mut asm = Assembler::new(p).expect("assembler");
        let ne = p.mesh.n_elements();
        eprintln!(
            "L{}: {ne} elements, {} unknowns, {} free, {} stored entries of the tangent",
            lv.level,
            asm.layout.n_total(),
            asm.layout.n_free,
            asm.matrix.nnz()
        );
        g.throughput(Throughput::Elements(ne as u64));
        for threads in [1, 2] {
            let pool = pool(threads);
            for (mode, tangent) in [("tangent", true), ("residual", false)] {
                let id = BenchmarkId::new(format!("{mode}-{threads}t"), format!("L{}", lv.level));
                g.bench_function(id, |b| {
                    pool.install(|| {
                        b.iter(|| {
                            asm.assemble(p, black_box(&lv.z), 1.0, tangent, None, &[])
                                .expect("assembly")
                        })
                    })
                });
            }
        }
        // the fold check of an accepted loose step (`SolverSettings::fold_check`)
        let state = Solver::new(p, vec![]).expect("solver").state_of(&lv.z, 1.0);
        for threads in [1, 2] {
            let pool = pool(threads);
            g.bench_function(
                BenchmarkId::new(format!("fold-check-{threads}t"), format!("L{}", lv.level)),
                |b| {
                    pool.install(|| {
                        b.iter(|| black_box(&state).smallest_det_f(p, FOLD_CHECK_POINTS))
                    })
                },
            );
        }
        if lv.level == 1 {
            // the same assembly at the converged prone state
            let mut solver = Solver::new(p, vec![]).expect("solver");
            let sol = solver.solve(&mut |_| {}).expect("prone level 1");
            let z = solver.unknowns_of(&sol.state);
            let pool = pool(2);
            g.bench_function(BenchmarkId::new("tangent-converged-2t", "L1"), |b| {
                pool.install(|| {
                    b.iter(|| {
                        asm.assemble(p, black_box(&z), 1.0, true, None, &[])
                            .expect("assembly")
                    })
                })
            });
        }
    }
    g.finish();
}

fn linear(c: &mut Criterion) {
    let mut g = c.benchmark_group("ldlt");
    slow(&mut g);
    let pool2 = pool(2);
    for lv in levels() {
        let p = &lv.problem;
        let id = |name: &str| BenchmarkId::new(name, format!("L{}", lv.level));
        let mut asm = Assembler::new(p).expect("assembler");
        let a = pool2
            .install(|| asm.assemble(p, &lv.z, 1.0, true, None, &[]))
            .expect("assembly");
        let mut rhs0 = asm.free_part(&a.residual);
        rhs0.iter_mut().for_each(|v| *v = -*v);
        let signs = pivot_signs(&asm.layout);
        let order = node_block_ordering(p, &asm.layout).expect("ordering");
        let (len, supernodes, flops) = factor_statistics(&asm.matrix, &order);
        let nd = nested_dissection_ordering(p, &asm.layout);
        let (nd_len, nd_supernodes, nd_flops) = factor_statistics(&asm.matrix, &nd);
        eprintln!(
            "L{}: n = {}, nnz(lower A) = {}, nnz(L) = {len} ({:.1}x), {supernodes} supernodes, {:.3} GFLOP per factorisation",
            lv.level,
            asm.matrix.n,
            asm.matrix.nnz(),
            len as f64 / asm.matrix.nnz() as f64,
            flops * 1e-9
        );
        eprintln!(
            "L{}: geometric nested dissection: nnz(L) = {nd_len} ({:.1}x), {nd_supernodes} supernodes, {:.3} GFLOP per factorisation (default / geometric flops = {:.2})",
            lv.level,
            nd_len as f64 / asm.matrix.nnz() as f64,
            nd_flops * 1e-9,
            flops / nd_flops
        );
        g.bench_function(id("ordering"), |b| {
            b.iter(|| node_block_ordering(p, &asm.layout).expect("ordering"))
        });
        g.bench_function(id("analyse"), |b| {
            b.iter(|| {
                LdltSolver::analyse(&asm.matrix, signs.clone(), Some(order.clone()), 1)
                    .expect("analysis")
            })
        });
        let mut lin =
            LdltSolver::analyse(&asm.matrix, signs.clone(), Some(order.clone()), 1).expect("lin");
        g.bench_function(id("factorize"), |b| {
            b.iter(|| {
                lin.factorize(black_box(&asm.matrix))
                    .expect("factorisation")
            })
        });
        // (the factorize benchmark may have been filtered out)
        lin.factorize(&asm.matrix).expect("factorisation");
        let mut rhs = rhs0.clone();
        let first = lin.solve(&asm.matrix, &mut rhs, 0).expect("solve");
        rhs.copy_from_slice(&rhs0);
        let info = lin.solve(&asm.matrix, &mut rhs, 4).expect("solve");
        eprintln!(
            "L{}: solve: relative residual {:.1e} without refinement, {:.1e} after {} refinement steps",
            lv.level, first.relative_residual, info.relative_residual, info.refinement_steps
        );
        g.bench_function(id("solve"), |b| {
            b.iter(|| {
                rhs.copy_from_slice(&rhs0);
                lin.solve(&asm.matrix, black_box(&mut rhs), 4)
                    .expect("solve")
            })
        });
        if lv.level == 3 && !heavy() {
            eprintln!("ldlt/factorize-par2/L3 skipped (set MAMMA_BENCH_HEAVY=1)");
            continue;
        }
        let mut lin2 =
            LdltSolver::analyse(&asm.matrix, signs.clone(), Some(order.clone()), 2).expect("lin");
        g.bench_function(id("factorize-par2"), |b| {
            pool2.install(|| {
                b.iter(|| {
                    lin2.factorize(black_box(&asm.matrix))
                        .expect("factorisation")
                })
            })
        });
    }
    g.finish();
}

fn newton(c: &mut Criterion) {
    let mut g = c.benchmark_group("newton");
    slow(&mut g);
    let pool2 = pool(2);
    for lv in levels() {
        if lv.level == 3 && !heavy() {
            eprintln!("newton/iteration/L3 skipped (set MAMMA_BENCH_HEAVY=1)");
            continue;
        }
        let p = &lv.problem;
        let mut asm = Assembler::new(p).expect("assembler");
        let a = pool2
            .install(|| asm.assemble(p, &lv.z, 1.0, true, None, &[]))
            .expect("assembly");
        let order = node_block_ordering(p, &asm.layout).expect("ordering");
        let mut lin = LdltSolver::analyse(&asm.matrix, pivot_signs(&asm.layout), Some(order), 1)
            .expect("analysis");
        // the step length the line search would take first: the full Newton step from the smooth
        // state may invert an element, so halve until the residual can be evaluated
        let mut dz = asm.free_part(&a.residual);
        dz.iter_mut().for_each(|v| *v = -*v);
        lin.factorize(&asm.matrix).expect("factorisation");
        lin.solve(&asm.matrix, &mut dz, 4).expect("solve");
        let mut alpha = 1.0;
        while pool2
            .install(|| {
                let z1 = apply_update(&asm.layout, &lv.z, &dz, alpha);
                asm.assemble(p, &z1, 1.0, false, None, &[])
            })
            .is_err()
        {
            alpha *= 0.5;
            assert!(alpha > 1e-3, "no admissible step");
        }
        eprintln!("newton/iteration/L{}: step length {alpha}", lv.level);
        g.bench_function(
            BenchmarkId::new("iteration", format!("L{}", lv.level)),
            |b| {
                pool2.install(|| {
                    b.iter(|| {
                        let a = asm
                            .assemble(p, black_box(&lv.z), 1.0, true, None, &[])
                            .expect("tangent assembly");
                        let mut dz = asm.free_part(&a.residual);
                        dz.iter_mut().for_each(|v| *v = -*v);
                        lin.factorize(&asm.matrix).expect("factorisation");
                        lin.solve(&asm.matrix, &mut dz, 4).expect("solve");
                        let z1 = apply_update(&asm.layout, &lv.z, &dz, alpha);
                        asm.assemble(p, &z1, 1.0, false, None, &[])
                            .expect("residual assembly")
                    })
                })
            },
        );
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
    targets = kernels, assembly, linear, newton
}
criterion_main!(benches);
