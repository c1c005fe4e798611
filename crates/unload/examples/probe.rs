use mamma_hermite::{ElementKind, PhantomPart, PhantomSpec};
use mamma_material::NeoHookean;
use mamma_mechanics::*;
use mamma_unload::*;
fn main() {
    let g: f64 = std::env::args().nth(1).unwrap().parse().unwrap();
    for ratio in [10.0, 30.0] {
        let density = ratio * 852.0 / (9.81 * 0.12);
        let mesh = PhantomSpec::level(PhantomPart::Quarter, 1)
            .build(ElementKind::Hermite)
            .unwrap();
        let sym = |faces: &str| BoundaryCondition::Symmetry {
            faces: faces.into(),
            component: None,
        };
        let p = Problem::new(
            mesh,
            Box::new(NeoHookean::new(426.0).unwrap()),
            Incompressibility::Mixed,
            vec![
                BoundaryCondition::Fixed {
                    faces: "chest_wall".into(),
                },
                sym("symmetry_x"),
                sym("symmetry_z"),
            ],
            Some(Gravity {
                density,
                acceleration: [0.0, g, 0.0],
            }),
            vec![],
            SolverSettings::default(),
        )
        .unwrap();
        let body = LoadedBody::new(p).unwrap();
        match InverseSolver::new(&body).unwrap().unload() {
            Ok(u) => println!(
                "{ratio}: ok {} its {} steps {} cutbacks",
                u.report.iterations, u.report.load_steps, u.report.cutbacks
            ),
            Err(f) => {
                println!(
                    "{ratio}: {} ({} its, {} cutbacks)",
                    f.error, f.report.iterations, f.report.cutbacks
                );
                for r in f.report.newton.iter().rev().take(8).rev() {
                    println!(
                        "{} {} {:.5} {:.3e} {:.3e} {:.3}",
                        r.step,
                        r.iteration,
                        r.load_factor,
                        r.residual_displacement / (852.0 * 0.000203f64.powf(2.0 / 3.0)),
                        r.residual_pressure / 0.000203,
                        r.line_search
                    );
                }
            }
        }
    }
}
