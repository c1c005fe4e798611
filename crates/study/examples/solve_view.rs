//! Solve one view of a study model and print the cut-backs:
//! `cargo run --release -p mamma-study --example solve_view -- mlo full 1 [steps]`.
use mamma_hermite::PhantomPart;
use mamma_mechanics::{SolverEvent, SolverSettings};
use mamma_study::{ModelSpec, ViewKind};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let kind = ViewKind::parse(args.get(1).map(|s| s.as_str()).unwrap_or("mlo")).expect("view");
    let part = match args.get(2).map(|s| s.as_str()).unwrap_or("full") {
        "quarter" => PhantomPart::Quarter,
        "half" => PhantomPart::Half,
        _ => PhantomPart::Full,
    };
    let level = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1);
    let steps = args.get(4).and_then(|s| s.parse().ok());
    let mut spec = ModelSpec {
        part,
        level,
        ..ModelSpec::default()
    };
    if let Some(n) = steps {
        spec.solver = SolverSettings {
            load_steps: n,
            ..spec.solver
        };
    }
    let t = Instant::now();
    let mut log = |e: &SolverEvent<'_>| {
        if let SolverEvent::CutBack { load_factor, cause } = e {
            eprintln!("cut back at {load_factor:.3}: {cause}");
        }
    };
    match spec.solve_observed(kind, &mut log) {
        Ok(v) => println!(
            "{} {part:?} level {level}: {} unknowns, {} steps, {} iterations, {} cut-backs, {:.1} s",
            kind.name(),
            v.report.free_unknowns,
            v.report.steps.len(),
            v.report.newton_iterations,
            v.report.cutbacks,
            t.elapsed().as_secs_f64()
        ),
        Err(e) => println!("FAILED after {:.1} s: {e}", t.elapsed().as_secs_f64()),
    }
}
