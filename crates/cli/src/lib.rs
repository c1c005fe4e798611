//! # mamma-cli
//!
//! The library half of the `mamma` command-line tool: scene files, the `run` and `demo`
//! pipelines, the single-step tools and the VTU writer, usable from other programs and tested
//! on their own. The binary (`src/main.rs`) only parses the command line.
//!
//! * [`scene`]: TOML scene files (serde, unknown fields rejected, errors with file, line, field);
//! * [`run`]: `mamma run`: solve, write `summary.json`, `state.json`, VTU files atomically;
//! * [`demo`]: `mamma demo`: the CC/ML/prone/supine pipeline with mammograms and localisation;
//! * [`tools`]: `mamma mammogram`, `track`, `locate`, `compare` on saved states;
//! * [`accuracy`]: the accuracy-targeted mode of `mamma run` (`[accuracy]`, `--accuracy`): mesh
//!   levels solved until an a-posteriori (Richardson) estimate meets the target;
//! * [`trade`]: `mamma trade`: the measured speed/accuracy trade study (`docs/trade.md`);
//! * [`vtu`]: sampling of Hermite/Lagrange meshes into linear hexahedra and the VTK XML writers
//!   (`.vtu` unstructured grids, `.pvd` time series) for ParaView, meshio and vtkio.

pub mod accuracy;
pub mod demo;
pub mod run;
pub mod scene;
pub mod tools;
pub mod trade;
pub mod vtu;
