//! A scene point outside the body is not tracked and says so: `deformed` is null and the summary
//! warns, naming the point (a position in mm instead of m is the usual cause); a point inside is
//! tracked without a warning.
use mamma_workflow::summary::outside_point_warning;

mod common;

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
    assert!(
        summary.warnings.contains(&warning),
        "{:?}",
        summary.warnings
    );
    assert!(
        !summary
            .warnings
            .contains(&outside_point_warning("corner", by_name("corner").material)),
        "{:?}",
        summary.warnings
    );
    assert_eq!(summary.warnings.len(), 1, "{:?}", summary.warnings);
}
