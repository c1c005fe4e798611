//! A small driver for profilers (`perf record`, `valgrind --tool=callgrind`): repeats one
//! operation of `benches/mechanics.rs` on the prone phantom at the smooth prone-like state,
//! without criterion's machinery, and prints the mean time per call.
//!
//! ```text
//! cargo build --release -p mamma-benches --example profile
//! perf record -e cpu-clock -F 4000 target/release/examples/profile tangent 8000
//! perf report --no-children --sort sym        # or --sort srcline
//! ```
//!
//! Usage: `profile WHAT [REPETITIONS] [LEVEL]` with `WHAT` one of `tangent`, `residual` (the
//! element kernel of the last element), `assembly` (one tangent assembly on one thread),
//! `factorize` (the numeric LDLT factorisation), `ordering` (factor size and flops under the
//! solver's AMD node-block ordering and the experimental nested dissection).

use mamma_benches::{
    factor_statistics, gravity_problem, nested_dissection_ordering, pivot_signs, pool,
    prone_like_unknowns,
};
use mamma_hermite::ElementKind;
use mamma_mechanics::assembly::Assembler;
use mamma_mechanics::kernel::{KernelMode, Workspace, element_kernel};
use mamma_mechanics::linsolve::LdltSolver;
use mamma_mechanics::solver::node_block_ordering;
use std::hint::black_box;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let what = args.get(1).map(String::as_str).unwrap_or("tangent");
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let level: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1);
    let p = gravity_problem(level, ElementKind::Hermite);
    let mut asm = Assembler::new(&p).expect("assembler");
    let z = prone_like_unknowns(&p, &asm.layout);
    let one = pool(1);
    let t = std::time::Instant::now();
    match what {
        "tangent" | "residual" => {
            let e = p.mesh.n_elements() - 1;
            let mut loc = Vec::new();
            asm.layout.element_unknowns_into(&p.mesh, e, &mut loc);
            let q: Vec<f64> = loc.iter().map(|&(k, w)| w * z[k]).collect();
            let mut ws = Workspace::new(&asm.tables);
            let mode = if what == "tangent" {
                KernelMode::Tangent
            } else {
                KernelMode::Residual
            };
            for _ in 0..n {
                black_box(element_kernel(&p, &asm.tables, e, &q, mode, &mut ws).expect("kernel"));
            }
        }
        "assembly" => one.install(|| {
            for _ in 0..n {
                black_box(
                    asm.assemble(&p, &z, 1.0, true, None, &[])
                        .expect("assembly"),
                );
            }
        }),
        "factorize" | "ordering" => {
            one.install(|| asm.assemble(&p, &z, 1.0, true, None, &[]))
                .expect("assembly");
            let amd = node_block_ordering(&p, &asm.layout).expect("ordering");
            if what == "ordering" {
                let nd = nested_dissection_ordering(&p, &asm.layout);
                for (name, o) in [("amd", &amd), ("nested dissection", &nd)] {
                    let (len, sn, flops) = factor_statistics(&asm.matrix, o);
                    println!("L{level} {name}: nnz(L) {len}, {sn} supernodes, {flops:.3e} flops");
                }
                return;
            }
            let mut lin = LdltSolver::analyse(&asm.matrix, pivot_signs(&asm.layout), Some(amd), 1)
                .expect("analysis");
            let t = std::time::Instant::now();
            for _ in 0..n {
                lin.factorize(&asm.matrix).expect("factorisation");
            }
            eprintln!(
                "factorize: {:.3} ms per call",
                t.elapsed().as_secs_f64() * 1e3 / n as f64
            );
            return;
        }
        _ => panic!("unknown operation `{what}`"),
    }
    eprintln!(
        "{what}: {:.3} ms per call",
        t.elapsed().as_secs_f64() * 1e3 / n as f64
    );
}
