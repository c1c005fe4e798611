//! Shared fixture of the workflow integration tests.
#![allow(dead_code)] // each test binary uses part of it
use mamma_workflow::progress::Silent;
use mamma_workflow::run::{RunOptions, run_scene};
use mamma_workflow::summary::Summary;
use std::path::Path;

/// Solve `examples/scenes/<example>` edited by `edit` (a scene text in, a scene text out) with
/// `mamma run` in a temporary directory named after `tag`, removed when the call returns.
pub fn solve_edited_example(
    example: &str,
    tag: &str,
    edit: impl FnOnce(String) -> String,
) -> Summary {
    let dir = tempfile::Builder::new()
        .prefix(&format!("mamma-wf-{tag}-"))
        .tempdir()
        .unwrap();
    let src = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/scenes")
        .join(example);
    let text = edit(std::fs::read_to_string(src).unwrap());
    let scene = dir.path().join("scene.toml");
    std::fs::write(&scene, text).unwrap();
    let out = dir.path().join("out");
    run_scene(&scene, &RunOptions::new(out), &Silent)
        .expect("solves")
        .summary
}

/// A sphere of 5x stiffer tissue (c1 2130 Pa against the block's 426), 40 mm in radius, at the
/// centre of the analytic block: the `[[materials]]` and `[[regions]]` tables to append to
/// `block.toml`.
pub const STIFF_INCLUSION: &str = "
[[materials]]
name = \"inclusion\"
law = \"neo-hookean\"
c1 = 2130.0

[[regions]]
name = \"inclusion\"
material = \"inclusion\"
select = \"sphere\"
centre = [0.040, 0.060, 0.080]
radius = 0.040
";
