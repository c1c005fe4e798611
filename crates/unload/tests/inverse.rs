//! The inverse formulation on the quarter phantom: solve prone (and supine) gravity forward,
//! unload that shape with the same loads by Newton on the inverse equations, compare with the
//! original phantom.
use mamma_unload::InverseSolver;

use crate::common;

#[test]
fn prone_and_supine_level_1_round_trips_recover_the_phantom_to_the_solver_tolerance() {
    for (name, g) in [("prone", common::G), ("supine", -common::G)] {
        let (original, body) = common::loaded_phantom(1, g, common::DENSITY);
        let mut solver = InverseSolver::new(&body).unwrap();
        let un = solver
            .unload()
            .unwrap_or_else(|f| panic!("{name}: {}", f.error));
        let err = common::round_trip_error(&original, &un.reference);
        let f = solver.force_scale();
        let res: Vec<String> = un
            .report
            .newton
            .iter()
            .map(|i| format!("{}:{:.1e}", i.step, i.residual_displacement / f))
            .collect();
        println!(
            "{name}: {} steps, {} Newton iterations, {} cut-backs, {:.2} s; max node distance {:.3e} m, max point distance {:.3e} m, skin RMS {:.3e} m, V/V0 - 1 = {:.2e}; residuals {res:?}",
            un.report.load_steps,
            un.report.iterations,
            un.report.cutbacks,
            un.report.wall_time_s,
            err.max_node_distance,
            err.max_point_distance,
            err.skin_rms.unwrap(),
            err.relative_volume_change()
        );
        assert!(err.max_point_distance <= 1e-6, "{name}: {err:?}");
        assert!(err.skin_rms.unwrap() <= 1e-6, "{name}: {err:?}");
        assert!(
            err.relative_volume_change().abs() <= 1e-6,
            "{name}: {err:?}"
        );
    }
}
