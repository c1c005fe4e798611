//! The stiff sphere in a block against Eshelby's small-strain solution, at increasing mesh
//! levels and quadrature (docs/regions.md):
//!
//! ```sh
//! cargo run --release -p mamma-mechanics --example eshelby | tee /tmp/regions-eshelby.log
//! ```
//!
//! Prints, per stiffness ratio, elements per direction and Gauss points per direction: the
//! inclusion's Gauss points, the mean and spread of its strain `F_xx - 1`, Eshelby's value, the
//! relative error, the Newton iterations and the wall time.
use mamma_mechanics::Solver;
use mamma_mechanics::regions::eshelby::EshelbySpec;
use std::time::Instant;

fn main() {
    println!(
        "| ratio | elements | Gauss | inclusion points | mean strain | std / mean | Eshelby | rel. error | iterations | time [s] |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for ratio in [5.0, 20.0] {
        for (elements, quadrature) in [(2, 4), (2, 8), (4, 4), (4, 8), (8, 4), (8, 8)] {
            let spec = EshelbySpec {
                ratio,
                elements,
                quadrature,
                ..EshelbySpec::default()
            };
            let t = Instant::now();
            let problem = spec.problem().expect("problem");
            let mut solver = Solver::new(&problem, vec![]).expect("solver");
            let sol = solver.solve(&mut |_| {}).expect("solve");
            let s = spec.inclusion_strain(&problem, &sol.state).expect("strain");
            println!(
                "| {ratio} | {elements} | {quadrature} | {} | {:.6e} | {:.2e} | {:.6e} | {:+.3e} | {} | {:.1} |",
                s.points,
                s.mean,
                s.std_dev / s.mean.abs(),
                s.eshelby,
                s.relative_error(),
                sol.report.newton_iterations,
                t.elapsed().as_secs_f64()
            );
        }
    }
}
