//! The exit codes of `mamma` (documented in `mamma --help` and docs/scenes.md).

use mamma_workflow::ErrorClass;

/// The command succeeded (a run converged).
pub const SUCCESS: i32 = 0;
/// A bad scene, option, state or point file: nothing was written (also clap's usage errors).
pub const BAD_INPUT: i32 = 2;
/// The solve failed; the output directory holds the failed summary.json and the last converged
/// state.
pub const SOLVE_FAILED: i32 = 3;
/// A file could not be written, a directory created or moved into place.
pub const IO_ERROR: i32 = 4;
/// Interrupted (Ctrl-C, SIGINT: 128 + 2); a run keeps its last converged state.
pub const INTERRUPTED: i32 = 130;

/// The text of `mamma --help` listing them.
pub const HELP: &str = "Exit codes: 0 success; 2 bad scene, option or input file (nothing written); \
3 the solve failed (the output directory holds the failed summary and the last converged state); \
4 I/O error; 130 interrupted (the last converged state is kept).";

/// The exit code of an error class.
pub fn code(class: ErrorClass) -> i32 {
    match class {
        ErrorClass::BadInput => BAD_INPUT,
        ErrorClass::SolveFailed => SOLVE_FAILED,
        ErrorClass::Io => IO_ERROR,
        ErrorClass::Interrupted => INTERRUPTED,
    }
}
