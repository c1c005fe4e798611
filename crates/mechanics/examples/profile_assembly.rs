//! Time one tangent assembly and one residual assembly of the phantom under gravity:
//! `cargo run --release -p mamma-mechanics --example profile_assembly -- LEVEL QUADRATURE`.
use mamma_hermite::{ElementKind, PhantomPart, PhantomSpec};
use mamma_material::NeoHookean;
use mamma_mechanics::*;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let level: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(2);
    let q: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(4);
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
        for _ in 0..3 {
            let t = Instant::now();
            a.assemble(&p, &z, 1.0, tangent, None, &[]).unwrap();
            best = best.min(t.elapsed().as_secs_f64());
        }
        println!(
            "level {level} q {q}: {} assembly {:.3} s = {:.3} ms/element ({} threads), nnz {}",
            if tangent { "tangent" } else { "residual" },
            best,
            best / ne as f64 * 1e3,
            rayon::current_num_threads(),
            a.matrix.nnz()
        );
    }
}
