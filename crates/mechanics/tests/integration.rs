//! The integration tests of `mamma-mechanics`, linked into one test binary: each file of `tests/` is a
//! module here. One binary instead of one per file shortens the test build (one link per
//! crate) and lets the harness run the files' tests side by side on the cores it has.
//!
//! One file: `cargo test --release -p mamma-mechanics --test integration -- block::`.
//! `Cargo.toml` sets `autotests = false`, so a new file of `tests/` is compiled only once it
//! is listed below (`mamma-workflow`'s `every_test_file_of_the_workspace_is_compiled` checks).

mod common;

mod block;
mod convergence;
mod factor_parallelism;
mod fd_tangent;
mod fold_check;
mod free_components;
mod gmsh_block;
mod ill_posed;
mod inertia;
mod kernel_fd;
mod modified_newton;
mod phantom_gravity;
mod regions;
mod stepping;
