//! A scene point outside the body is not tracked and says so: `deformed` is null and the summary
//! warns, naming the point (a position in mm instead of m is the usual cause); a point inside is
//! tracked without a warning.
use mamma_workflow::summary::{WarningKind, outside_point_warning};

use crate::common;

#[test]
fn a_point_outside_the_body_warns_and_one_inside_does_not() {
    let outside = [80.0, 120.0, 160.0]; // the block's corner, in mm by mistake
    let summary = common::solve_edited_example("block.toml", "point-warning", |text| {
        assert!(text.contains("\n[[points]]\n"), "the block's points");
        format!(
            "{text}\n[[points]]\nname = \"in-mm\"\nmaterial = [{}, {}, {}]\n",
            outside[0], outside[1], outside[2]
        )
    });
    println!("{:?}\n{:?}", summary.points, summary.warnings);
    let by_name = |n: &str| summary.points.iter().find(|p| p.name == n).expect(n);
    assert!(by_name("corner").deformed.is_some());
    assert!(by_name("in-mm").deformed.is_none());
    let warning = outside_point_warning("in-mm", outside);
    assert_eq!(warning.kind, WarningKind::PointOutside);
    assert_eq!(warning.subject.as_deref(), Some("in-mm"));
    let outside_points: Vec<_> = summary
        .warnings
        .iter()
        .filter(|w| w.kind == WarningKind::PointOutside)
        .map(|w| w.subject.as_deref())
        .collect();
    assert_eq!(outside_points, [Some("in-mm")], "{:?}", summary.warnings);
    assert!(
        summary.warnings.contains(&warning),
        "{:?}",
        summary.warnings
    );
    // the only warning about points is the one outside (the mixed Hermite block's equilibrium
    // also warns of its unstable directions: docs/mechanics.md, "Stability of the equilibrium")
    let about_points = summary
        .warnings
        .iter()
        .filter(|w| w.kind != WarningKind::UnstableEquilibrium)
        .count();
    assert_eq!(about_points, 1, "{:?}", summary.warnings);
}

/// summary.json `warnings` entries are `{ kind, subject, message }`; a summary written before
/// warnings had a kind (plain strings) still reads, as `unclassified`.
#[test]
fn warnings_round_trip_with_their_kind_and_old_string_warnings_still_read() {
    let w = outside_point_warning("nipple", [0.5, 0.12, 0.0]);
    let json = serde_json::to_value(&w).unwrap();
    assert_eq!(json["kind"], "point-outside");
    assert_eq!(json["subject"], "nipple");
    let back: mamma_workflow::summary::Warning = serde_json::from_value(json).unwrap();
    assert_eq!(back, w);
    let old: mamma_workflow::summary::Warning =
        serde_json::from_value(serde_json::json!("a warning of an older summary")).unwrap();
    assert_eq!(old.kind, WarningKind::Unclassified);
    assert_eq!(old.message, "a warning of an older summary");
}
