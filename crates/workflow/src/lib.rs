//! # mamma-workflow
//!
//! The pipelines of mamma as library functions: a scene file solved into its output directory
//! and a typed summary, the accuracy-targeted solve with its Richardson estimate, the phantom
//! demo as stages, and the single-step tools on saved states. The command line (`mamma-cli`) is
//! a thin layer over these; nothing here parses arguments, draws progress bars or handles
//! Ctrl-C (progress goes through [`Progress`], interruption through an `AtomicBool`).
//!
//! * [`run`]: [`run_scene`] (`mamma run`), [`solve_prepared`] (one solve and its summary);
//! * [`summary`]: `summary.json` ([`Summary`], [`RunStatus`]);
//! * [`output`]: `state.json` and the VTU files of a solved state;
//! * [`accuracy`]: the accuracy-targeted mode and the Richardson estimator;
//! * [`demo`]: `mamma demo` as stages: [`demo::solve_state`], [`demo::render_view`],
//!   [`demo::localise_views`], [`demo::track_forward`];
//! * [`tools`]: `mammogram`, `track`, `locate`, `compare` on saved states;
//! * [`render`]: `mamma render`, a shaded picture of a state ([`render::render_state`]);
//! * [`imaging`], [`track`]: the X-ray set-up and material-point tracking with mirror copies;
//! * [`fit`]: `mamma fit` (a template fitted to a point cloud, report and picture) and
//!   `mamma compare` against a mesh file;
//! * [`unload`]: `mamma unload` and the loaded meshes of scenes ([`unload::unload_scene`]);
//! * [`chain`]: the chain from an imaged prone shape (unload, compress, locate, track back;
//!   `mamma demo --from-prone`, [`chain::demo_from_prone`]);
//! * [`error`]: [`WorkflowError`] and its [`ErrorClass`].
//!
//! Run a scene file from Rust:
//!
//! ```no_run
//! use mamma_workflow::{RunOptions, RunStatus, Silent, run_scene};
//!
//! let opts = RunOptions::new("out/block"); // force: false, threads: all, no interrupt
//! let report = run_scene("examples/scenes/block.toml".as_ref(), &opts, &Silent)?;
//! let s = &report.summary;
//! assert_eq!(s.status, RunStatus::Converged);
//! println!("{} steps, plate force {:.6} N", s.load_steps, s.plates[0].normal_force);
//! for p in &s.points {
//!     println!("{} -> {:?} m", p.name, p.deformed);
//! }
//! # Ok::<(), mamma_workflow::WorkflowError>(())
//! ```

pub mod accuracy;
pub mod chain;
pub mod demo;
mod demo_pictures;
pub mod error;
pub mod fit;
mod images;
pub mod imaging;
pub mod output;
pub mod progress;
pub mod render;
mod report;
pub mod run;
pub mod summary;
pub mod tools;
pub mod track;
pub mod unload;

pub use error::{ErrorClass, WorkflowError};
pub use progress::{Progress, Silent, SolveObserver};
pub use run::{Outcome, RunOptions, RunReport, read_scene, run_scene, solve_prepared};
pub use summary::{PlateSummary, PointSummary, ReactionSummary, RunStatus, Summary};
