//! The integration tests of `mamma-workflow`, linked into one test binary: each file of `tests/` is a
//! module here. One binary instead of one per file shortens the test build (one link per
//! crate) and lets the harness run the files' tests side by side on the cores it has.
//!
//! One file: `cargo test --release -p mamma-workflow --test integration -- cc_level2_newton::`.
//! `Cargo.toml` sets `autotests = false`, so a new file of `tests/` is compiled only once it
//! is listed below (`mamma-workflow`'s `every_test_file_of_the_workspace_is_compiled` checks).

mod common;

mod cc_level2_newton;
mod chain;
mod fit_cli;
mod fold_warning;
mod friction_summary;
mod fuzz;
mod localisation_real;
mod point_warning;
mod region_demo;
mod regions;
mod render;
mod series;
mod stability;
mod stability_guard;
mod unload_scene;

/// Every crate of the workspace that sets `autotests = false` lists each file of its `tests/`
/// as a module of `tests/integration.rs`: a file left out would never be compiled or run.
#[test]
fn every_test_file_of_the_workspace_is_compiled() {
    let crates = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut checked = 0;
    for krate in std::fs::read_dir(&crates).expect("the crates directory") {
        let dir = krate.expect("a crate directory").path();
        let manifest = std::fs::read_to_string(dir.join("Cargo.toml")).unwrap_or_default();
        if !manifest.contains("autotests = false") {
            continue;
        }
        let root = std::fs::read_to_string(dir.join("tests/integration.rs"))
            .unwrap_or_else(|e| panic!("{}: tests/integration.rs: {e}", dir.display()));
        for file in std::fs::read_dir(dir.join("tests")).expect("a tests directory") {
            let path = file.expect("a test file").path();
            let Some(name) = path.file_stem().and_then(|s| s.to_str()) else {
                continue;
            };
            if path.extension().is_some_and(|e| e == "rs") && name != "integration" {
                assert!(
                    root.lines().any(|l| l == format!("mod {name};")),
                    "{} is not a module of tests/integration.rs",
                    path.display()
                );
                checked += 1;
            }
        }
    }
    assert!(
        checked >= 80,
        "only {checked} test files found under {}",
        crates.display()
    );
}
