//! Shared fixture of the workflow integration tests.
use mamma_workflow::progress::Silent;
use mamma_workflow::run::{RunOptions, run_scene};
use mamma_workflow::summary::Summary;
use std::path::{Path, PathBuf};

/// Solve `examples/scenes/<example>` edited by `edit` (a scene text in, a scene text out) with
/// `mamma run` in a temporary directory named after `tag`, which is removed afterwards.
pub fn solve_edited_example(
    example: &str,
    tag: &str,
    edit: impl FnOnce(String) -> String,
) -> Summary {
    let dir = std::env::temp_dir().join(format!("mamma-wf-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let src = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/scenes")
        .join(example);
    let text = edit(std::fs::read_to_string(src).unwrap());
    let scene: PathBuf = dir.join("scene.toml");
    std::fs::write(&scene, text).unwrap();
    let report = run_scene(&scene, &RunOptions::new(dir.join("out")), &Silent).expect("solves");
    let _ = std::fs::remove_dir_all(&dir);
    report.summary
}
