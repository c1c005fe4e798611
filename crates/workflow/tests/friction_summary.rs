//! `summary.json` of a frictional scene carries what a user needs to judge the friction state
//! per plate: the tangential force, the stick and slip areas and the largest slip (issue 20,
//! item 3). The frictional block of examples/scenes/block-friction.toml (Hermite 2 x 2 x 2),
//! and the same scene without friction.
use crate::common;

fn solved(name: &str, friction: &str) -> mamma_workflow::summary::Summary {
    common::solve_edited_example("block-friction.toml", &format!("friction-{name}"), |text| {
        text.replace("friction = 0.3", friction)
    })
}

#[test]
fn the_summary_reports_tangential_force_stick_and_slip_per_plate() {
    let rough = solved("rough", "friction = 0.3");
    let smooth = solved("smooth", "friction = 0.0");
    for (s, mu) in [(&rough, 0.3), (&smooth, 0.0)] {
        for p in &s.plates {
            println!(
                "mu = {mu}, {}: normal {:.6} N, tangential {:.6} N, contact {:.3e} = stick {:.3e} + slip {:.3e} m^2, largest slip {:.3} mm",
                p.name,
                p.normal_force,
                p.tangential_force,
                p.contact_area,
                p.stick_area,
                p.slip_area,
                p.max_slip * 1e3
            );
            // every touching point is either sticking or slipping
            assert!((p.stick_area + p.slip_area - p.contact_area).abs() <= 1e-9 * p.contact_area);
            // Coulomb: the in-plane force cannot exceed mu times the normal one
            assert!(p.tangential_force <= mu * p.normal_force * (1.0 + 1e-9) + 1e-12);
        }
    }
    for p in &rough.plates {
        assert!(p.tangential_force > 1e-3 * p.normal_force, "{}", p.name);
        assert!(p.max_slip > 0.0 && p.slip_area > 0.0, "{}", p.name);
    }
    // frictionless: no tangential force, everything "sticks" (no slip is tracked)
    for p in &smooth.plates {
        assert!(p.tangential_force <= 1e-9 * p.normal_force, "{}", p.name);
        assert_eq!(p.slip_area, 0.0);
    }
}
