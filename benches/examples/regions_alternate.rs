//! The per-point law lookup's share of a tangent assembly, measured by alternation: one
//! tangent assembly of the level-2 prone quarter phantom (1 thread) with 1 material and with
//! the 3 regions of `benches/benches/regions.rs`, alternated `ROUNDS` times so that the shared
//! machine's load drifts equally over both; prints the median time of each and the median of
//! the per-round ratios.
//!
//! ```sh
//! cargo run --release -p mamma-benches --example regions_alternate | tee /tmp/regions-alternate.log
//! ```
use mamma_benches::{gravity_problem, pool, prone_like_unknowns, three_regions};
use mamma_hermite::ElementKind;
use mamma_mechanics::assembly::Assembler;
use std::time::Instant;

/// Alternated rounds (each one assembly of each problem).
const ROUNDS: usize = 25;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let problems = [
        gravity_problem(2, ElementKind::Hermite),
        three_regions(gravity_problem(2, ElementKind::Hermite)),
    ];
    let mut asm: Vec<Assembler> = problems
        .iter()
        .map(|p| Assembler::new(p).expect("assembler"))
        .collect();
    let z: Vec<Vec<f64>> = problems
        .iter()
        .zip(&asm)
        .map(|(p, a)| prone_like_unknowns(p, &a.layout))
        .collect();
    let mut times = [Vec::new(), Vec::new()];
    pool(1).install(|| {
        for round in 0..=ROUNDS {
            for k in 0..2 {
                let t = Instant::now();
                asm[k]
                    .assemble(&problems[k], &z[k], 1.0, true, None, &[])
                    .expect("assembly");
                // round 0 warms up
                if round > 0 {
                    times[k].push(t.elapsed().as_secs_f64());
                }
            }
        }
    });
    let ratios: Vec<f64> = times[1].iter().zip(&times[0]).map(|(b, a)| b / a).collect();
    println!(
        "tangent assembly, {ROUNDS} alternated rounds: 1 region {:.1} ms, 3 regions {:.1} ms (medians); median ratio 3/1 = {:.4}",
        median(times[0].clone()) * 1e3,
        median(times[1].clone()) * 1e3,
        median(ratios)
    );
}
