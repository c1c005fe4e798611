//! # mamma-scene
//!
//! The scene file: one simulation described in TOML, its serde schema, its validation, and the
//! mechanics [`mamma_mechanics::Problem`] and contact contributions built from it. Errors name
//! the file, the 1-based line, the table and the field (`scene.toml:16: [material] c1: invalid
//! type: string "soft", expected f64`). A scene computes only what it declares: no `[[plates]]`,
//! no contact; no `[gravity]`, no body force. Units are SI throughout (m, Pa, kg/m^3, m/s^2, N).
//! The reference of every field is `docs/scenes.md`.
//!
//! * [`scene`]: [`Scene`] (the schema, embedding the lower crates' serde types: `MeshSpec`,
//!   `MaterialSpec`, `BoundaryCondition`, `PlateSpec`, `ContactSettings`, `SolverSettings`),
//!   [`Prepared`] (the built problem) and [`SceneError`];
//! * [`mesh`]: the `[mesh]` section ([`MeshSection`]): a generator or a mesh file (mamma JSON,
//!   CMISS, Gmsh, relative to the scene file), reference or loaded (`[unload]`);
//! * [`accuracy`]: the `[accuracy]` table of the accuracy-targeted mode;
//! * [`presets`]: the example scenes of `examples/scenes`, compiled in;
//! * [`regions`]: `[[materials]]` and `[[regions]]` (tissue regions), built with
//!   `Problem::with_regions`, and the scene's X-ray attenuation map;
//! * `locate` (private): where in the text an error belongs.
//!
//! Solving, summaries and output files are `mamma-workflow`'s; the file formats `mamma-io`'s.
//!
//! ```
//! use mamma_scene::{Preset, Scene};
//! use std::path::Path;
//!
//! let text = Preset::Block.text(); // examples/scenes/block.toml
//! let path = Path::new("block.toml");
//! let prepared = Scene::from_str_at(text, path)?.prepare(text, path)?;
//! let contributions = prepared.contributions(text, path)?; // the plate's contact
//! assert_eq!((prepared.problem.mesh.n_elements(), contributions.len()), (1, 1));
//!
//! let bad = text.replace("c1 = 426.0", "c1 = -1.0");
//! let e = Scene::from_str_at(&bad, path)?.prepare(&bad, path).err().expect("c1 < 0");
//! assert_eq!(e.line, Some(16)); // the line of `c1`
//! # Ok::<(), mamma_scene::SceneError>(())
//! ```

pub mod accuracy;
mod locate;
pub mod mesh;
pub mod presets;
pub mod regions;
pub mod scene;

pub use accuracy::AccuracySpec;
pub use locate::find_line;
pub use mesh::{MeshFileFormat, MeshFileSpec, MeshSection, MeshSource, MeshState};
pub use presets::Preset;
pub use regions::{
    LabelMaterial, MaterialEntry, MaterialInterface, MirrorCopies, RegionEntry, RegionIssue,
    RegionSceneError, RegionSelector, TissueClass,
};
pub use scene::{OutputSpec, Prepared, Scene, SceneError, TrackedPoint};
