//! # mamma-io
//!
//! Files in and out of mamma, independent of the scene schema and of the command line:
//!
//! * [`vtu`]: sampling of Hermite/Lagrange meshes into linear hexahedra and the VTK XML writers
//!   (`.vtu` unstructured grids, `.pvd` time series) for ParaView, meshio and vtkio;
//! * [`atomic`]: files written through a temporary file and a rename, and output directories
//!   staged beside their destination ([`atomic::Staging`]) so that a failed run leaves no partial
//!   result;
//! * [`state`]: `state.json`, a solved [`mamma_mechanics::State`] with the scene that made it
//!   (the scene type is a parameter);
//! * [`regions`]: the tissue (material region) id of every VTU cell, per sub-cell and per
//!   element.
//!
//! Mesh files (the fitted meshes of the fitting work) belong here too, beside [`vtu`].
//!
//! ```
//! use mamma_io::vtu::{sample_mesh, write_vtu};
//! use mamma_hermite::{ElementKind, PhantomPart, PhantomSpec};
//!
//! let mesh = PhantomSpec::level(PhantomPart::Quarter, 1).build(ElementKind::Hermite)?;
//! let (grid, _sources) = sample_mesh(&mesh, mesh.geometry(), 2)?;
//! let path = std::env::temp_dir().join(format!("mamma-io-{}.vtu", std::process::id()));
//! write_vtu(&path, &grid)?;
//! assert!(std::fs::metadata(&path)?.len() > 0);
//! # std::fs::remove_file(&path)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod atomic;
pub mod regions;
pub mod state;
pub mod vtu;

pub use atomic::{AtomicError, Staging, StagingError, write_atomic, write_json_atomic};
pub use state::{SavedState, StateFileError};
