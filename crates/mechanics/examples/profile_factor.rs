//! Factor size and flops of the node orderings on the quarter phantom (mixed u-p, chest wall
//! fixed, the solver's node-block expansion), from the symbolic analysis; with `--numeric`
//! also the time of one numeric factorisation of the tangent at the undeformed state
//! (1 and 2 threads, best of 3, with the solution differences between thread counts); with
//! `--leaves` the flops of the multilevel nested dissection for several leaf sizes:
//! `cargo run --release -p mamma-mechanics --example profile_factor -- [--numeric] [--leaves] LEVEL...`.
use mamma_hermite::{ElementKind, PhantomPart, PhantomSpec};
use mamma_material::NeoHookean;
use mamma_mechanics::linsolve::{LdltSolver, symbolic_statistics};
use mamma_mechanics::*;
use std::time::Instant;

fn phantom(level: usize) -> Problem {
    let mesh = PhantomSpec::level(PhantomPart::Quarter, level)
        .build(ElementKind::Hermite)
        .expect("phantom mesh");
    let bcs = vec![BoundaryCondition::Fixed {
        faces: "chest_wall".into(),
    }];
    Problem::new(
        mesh,
        Box::new(NeoHookean::new(426.0).expect("law")),
        Incompressibility::Mixed,
        bcs,
        None,
        vec![],
        SolverSettings::default(),
    )
    .expect("phantom problem")
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let numeric = args.iter().any(|a| a == "--numeric");
    let leaves = args.iter().any(|a| a == "--leaves");
    let levels: Vec<usize> = args.iter().filter_map(|s| s.parse().ok()).collect();
    for level in if levels.is_empty() { vec![2] } else { levels } {
        let p = phantom(level);
        let mut a = assembly::Assembler::new(&p).expect("assembler");
        if numeric {
            let z = vec![0.0; a.layout.n_total()];
            a.assemble(&p, &z, 1.0, true, None, &[]).expect("tangent");
        }
        if leaves {
            leaf_sweep(&p, &a);
        }
        let mut amd_flops = f64::NAN;
        for ordering in [
            Ordering::Amd,
            Ordering::NestedDissection,
            Ordering::MultilevelNestedDissection,
        ] {
            let t = Instant::now();
            let ord = solver::node_block_ordering_with(&p, &a.layout, ordering).expect("order");
            let t_order = t.elapsed().as_secs_f64();
            let st = symbolic_statistics(&a.matrix, &ord).expect("symbolic");
            if ordering == Ordering::Amd {
                amd_flops = st.flops;
            }
            let numeric_s = if numeric {
                numeric_factorisations(&a, &ord)
            } else {
                [f64::NAN; 4]
            };
            println!(
                "level {level} {ordering:?}: {} nodes, {} free unknowns, nnz(A) lower {}, nnz(L) {} ({:.2}x), {} supernodes, {:.3} GFLOP ({:.2}x AMD), ordering {:.4} s, numeric 1 thread {:.3} s, 2 threads {:.3} s; relative solution differences: 2 threads twice {:.1e}, 1 vs 2 threads {:.1e}",
                p.mesh.n_nodes(),
                a.layout.n_free,
                a.matrix.nnz(),
                st.entries,
                st.entries as f64 / a.matrix.nnz() as f64,
                st.supernodes,
                st.flops * 1e-9,
                st.flops / amd_flops,
                t_order,
                numeric_s[0],
                numeric_s[1],
                numeric_s[2],
                numeric_s[3]
            );
        }
    }
}

/// Best-of-3 numeric factorisation times with 1 and 2 threads, and the largest differences of
/// the solutions of one right-hand side, relative to the solution's largest entry: two 2-thread
/// factorisations, and 1 against 2 threads.
fn numeric_factorisations(a: &assembly::Assembler, ord: &[usize]) -> [f64; 4] {
    let mut signs = vec![1i8; a.layout.n_free];
    for (k, &f) in a.layout.free_index.iter().enumerate() {
        if f != dofs::CONSTRAINED && k >= a.layout.n_u {
            signs[f as usize] = -1;
        }
    }
    let rhs: Vec<f64> = (0..a.layout.n_free).map(|i| (i as f64).sin()).collect();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        pool.install(|| {
            let mut s =
                LdltSolver::analyse(&a.matrix, Some(signs.clone()), Some(ord.to_vec()), threads)
                    .expect("analyse");
            let best = (0..3)
                .map(|_| {
                    let t = Instant::now();
                    s.factorize(&a.matrix).expect("factorise");
                    t.elapsed().as_secs_f64()
                })
                .fold(f64::INFINITY, f64::min);
            let mut x = rhs.clone();
            s.solve(&a.matrix, &mut x, 0).expect("solve");
            (best, x)
        })
    };
    // relative to the solution's largest entry (the `sin` right-hand side's solution is large)
    let max_diff = |x: &[f64], y: &[f64]| {
        let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        x.iter()
            .zip(y)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
            / scale
    };
    let (t1, x1) = run(1);
    let (t2, x2) = run(2);
    let (_, x2b) = run(2);
    [t1, t2, max_diff(&x2, &x2b), max_diff(&x1, &x2)]
}

/// Flops and factor entries of the multilevel nested dissection for leaf sizes 8 to 256 nodes.
fn leaf_sweep(p: &Problem, a: &assembly::Assembler) {
    let graph = ordering::node_graph(&p.mesh);
    for leaf in [8, 16, 32, 64, 128, 256] {
        let nodes = ordering::multilevel_nested_dissection(&graph, leaf).expect("order");
        let ord = ordering::expand_node_order(p, &a.layout, &nodes);
        let st = symbolic_statistics(&a.matrix, &ord).expect("symbolic");
        println!(
            "  leaf {leaf}: nnz(L) {}, {:.3} GFLOP",
            st.entries,
            st.flops * 1e-9
        );
    }
}
