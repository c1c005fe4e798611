//! Factor size and time with AMD and nested dissection, phantom under gravity:
//! `cargo run --release -p mamma-mechanics --example profile_factor -- LEVEL`.
use mamma_hermite::{ElementKind, PhantomPart, PhantomSpec};
use mamma_material::NeoHookean;
use mamma_mechanics::linsolve::LdltSolver;
use mamma_mechanics::*;
use std::time::Instant;

fn main() {
    let level: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(2);
    for ordering in [Ordering::Amd, Ordering::NestedDissection] {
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
                ordering,
                ..Default::default()
            },
        )
        .unwrap();
        let mut a = assembly::Assembler::new(&p).unwrap();
        let z = vec![0.0; a.layout.n_total()];
        a.assemble(&p, &z, 1.0, true, None, &[]).unwrap();
        let t = Instant::now();
        let ord = solver::node_block_ordering(&p, &a.layout).unwrap();
        let t_order = t.elapsed().as_secs_f64();
        let mut signs = vec![1i8; a.layout.n_free];
        for (k, &f) in a.layout.free_index.iter().enumerate() {
            if f != u32::MAX && k >= a.layout.n_u {
                signs[f as usize] = -1;
            }
        }
        let t = Instant::now();
        let mut s = LdltSolver::analyse(&a.matrix, Some(signs), Some(ord), 1).unwrap();
        let t_sym = t.elapsed().as_secs_f64();
        let mut best = f64::INFINITY;
        for _ in 0..3 {
            let t = Instant::now();
            s.factorize(&a.matrix).unwrap();
            best = best.min(t.elapsed().as_secs_f64());
        }
        let mut b = vec![1.0; a.layout.n_free];
        let info = s.solve(&a.matrix, &mut b, 4).unwrap();
        println!(
            "level {level} {ordering:?}: {} unknowns, A nnz {}, factor entries {}, ordering {:.3} s, symbolic {:.3} s, numeric {:.3} s, residual {:.1e}",
            a.layout.n_free,
            a.matrix.nnz(),
            s.factor_len(),
            t_order,
            t_sym,
            best,
            info.relative_residual
        );
    }
}
