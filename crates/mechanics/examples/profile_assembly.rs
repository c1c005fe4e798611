//! Time one tangent assembly and one residual assembly of the phantom under gravity (best wall
//! time of `REPS`, and the mean process CPU time per assembly, the steadier figure on a shared
//! machine; run with one thread for the CPU time to mean one core):
//! `cargo run --release -p mamma-mechanics --example profile_assembly -- LEVEL QUADRATURE [REPS]`.
use mamma_hermite::{ElementKind, PhantomPart, PhantomSpec};
use mamma_material::NeoHookean;
use mamma_mechanics::*;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let level: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(2);
    let q: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(4);
    let reps: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(3);
    let mesh = PhantomSpec::level(PhantomPart::Quarter, level)
        .build(ElementKind::Hermite)
        .unwrap();
    let bcs = vec![BoundaryCondition::Fixed {
        faces: "chest_wall".into(),
    }];
    let p = Problem::new(
        mesh,
        Box::new(NeoHookean::new(426.0).unwrap()),
        Incompressibility::Mixed,
        bcs,
        Some(Gravity {
            density: 1000.0,
            acceleration: [0.0, 9.81, 0.0],
        }),
        vec![],
        SolverSettings {
            quadrature: Some(q),
            ..Default::default()
        },
    )
    .unwrap();
    let mut a = assembly::Assembler::new(&p).unwrap();
    let z = vec![0.0; a.layout.n_total()];
    let ne = p.mesh.n_elements();
    for tangent in [true, false] {
        let mut best = f64::INFINITY;
        let cpu0 = process_cpu_seconds();
        for _ in 0..reps {
            let t = Instant::now();
            a.assemble(&p, &z, 1.0, tangent, None, &[]).unwrap();
            best = best.min(t.elapsed().as_secs_f64());
        }
        let cpu = (process_cpu_seconds() - cpu0) / reps as f64;
        println!(
            "level {level} q {q}: {} assembly {:.3} s = {:.3} ms/element, CPU {:.3} s per assembly ({} threads), nnz {}",
            if tangent { "tangent" } else { "residual" },
            best,
            best / ne as f64 * 1e3,
            cpu,
            rayon::current_num_threads(),
            a.matrix.nnz()
        );
    }
}

/// User plus system CPU time of this process (`/proc/self/stat`, 10 ms ticks) \[s\].
fn process_cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let fields: Vec<&str> = stat
        .rsplit_once(')')
        .map(|(_, r)| r.split_whitespace().collect())
        .unwrap_or_default();
    let ticks = |i: usize| {
        fields
            .get(i)
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    (ticks(11) + ticks(12)) / 100.0
}
