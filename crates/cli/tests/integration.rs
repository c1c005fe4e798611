//! The integration tests of `mamma-cli`, linked into one test binary: each file of `tests/` is a
//! module here. One binary instead of one per file shortens the test build (one link per
//! crate) and lets the harness run the files' tests side by side on the cores it has.
//!
//! One file: `cargo test --release -p mamma-cli --test integration -- demo::`.
//! `Cargo.toml` sets `autotests = false`, so a new file of `tests/` is compiled only once it
//! is listed below (`mamma-workflow`'s `every_test_file_of_the_workspace_is_compiled` checks).

mod common;

mod demo;
mod errors;
mod exit_codes;
mod help;
mod render;
mod run;
mod stability_cli;
mod trade_quick;
