//! The integration tests of `mamma-hermite`, linked into one test binary: each file of `tests/` is a
//! module here. One binary instead of one per file shortens the test build (one link per
//! crate) and lets the harness run the files' tests side by side on the cores it has.
//!
//! One file: `cargo test --release -p mamma-hermite --test integration -- basis::`.
//! `Cargo.toml` sets `autotests = false`, so a new file of `tests/` is compiled only once it
//! is listed below (`mamma-workflow`'s `every_test_file_of_the_workspace_is_compiled` checks).

mod common;

mod basis;
mod breast_fit;
mod cmiss;
mod continuity;
mod fit;
mod grading;
mod limits;
mod meshfile;
mod phantom;
mod projection;
mod refinement;
mod regions;
mod thread_count;
