//! The backward-displacement fixed point on the quarter phantom: solve prone gravity forward,
//! unload that shape with the same loads, compare with the original phantom.
use mamma_unload::{Acceleration, FixedPoint};

use crate::common;

/// Unload the prone level-1 phantom with each acceleration and check the round trip.
fn round_trip(accelerations: &[Acceleration]) {
    let (original, body) = common::loaded_phantom(1, common::G, common::DENSITY);
    let sag = common::round_trip_error(&original, &body.problem().mesh);
    println!(
        "prone sag: max node distance {:.3e} m, skin RMS {:.3e} m",
        sag.max_node_distance,
        sag.skin_rms.unwrap()
    );
    for &acc in accelerations {
        let un = FixedPoint::default()
            .acceleration(acc)
            .unload(&body)
            .unwrap_or_else(|f| panic!("{acc:?}: {}", f.error));
        let err = common::round_trip_error(&original, &un.reference);
        let hist: Vec<String> = un
            .report
            .fixed_point
            .iter()
            .map(|i| format!("{:.2e}", i.distance))
            .collect();
        println!(
            "{acc:?}: {} iterations ({} forward Newton iterations), {:.2} s; {}; distances {hist:?}",
            un.report.iterations,
            un.report.forward_newton_iterations,
            un.report.wall_time_s,
            common::describe(&err)
        );
        common::assert_round_trip(&format!("{acc:?}"), &err);
        // the sag itself is millimetres: the test can fail
        assert!(sag.max_node_distance > 1e3 * err.max_node_distance);
    }
}

#[test]
fn prone_level_1_round_trip_recovers_the_phantom_to_the_solver_tolerance() {
    round_trip(&[Acceleration::default()]);
}

/// The other accelerations (about 15-30 forward solves each):
/// `cargo test --release -p mamma-unload --test integration -- --ignored --nocapture fixed_point::`.
#[test]
#[ignore]
fn aitken_and_plain_round_trips() {
    round_trip(&[Acceleration::Aitken, Acceleration::None]);
}
