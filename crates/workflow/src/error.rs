//! The errors of the workflows: the layer errors (`#[from]`) and the few of the workflows' own,
//! each with the data to find the problem, and their [`ErrorClass`] (what a caller does next; the
//! command line's exit code).

use crate::accuracy::LevelParameter;
use mamma_contact::ContactError;
use mamma_hermite::{FitError, MeshError};
use mamma_io::{AtomicError, StagingError, StateFileError, vtu::VtuError};
use mamma_mechanics::MechanicsError;
use mamma_render::RenderError;
use mamma_scene::SceneError;
use mamma_tracking::TrackingError;
use mamma_unload::UnloadError;
use std::path::PathBuf;

/// What kind of failure an error is: what the caller does next.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorClass {
    /// The input is wrong (a scene, an option, a state or point file): fix it and run again.
    /// Nothing was written.
    BadInput,
    /// The solve failed; the output directory holds the failed summary and the last converged
    /// state.
    SolveFailed,
    /// The solve was interrupted by the caller; the last converged state is saved.
    Interrupted,
    /// A file could not be written (or a directory created or moved into place).
    Io,
}

/// Errors of the workflows.
#[derive(Debug, thiserror::Error)]
pub enum WorkflowError {
    /// A scene file problem (file, line, field).
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// An output directory could not be staged or moved into place.
    #[error(transparent)]
    Staging(#[from] StagingError),
    /// A file could not be written.
    #[error(transparent)]
    Write(#[from] AtomicError),
    /// A VTU/PVD file could not be sampled or written.
    #[error(transparent)]
    Vtu(#[from] VtuError),
    /// A state file could not be read.
    #[error(transparent)]
    StateFile(#[from] StateFileError),
    /// Tracking, imaging, point-cloud reading or localisation failed.
    #[error(transparent)]
    Tracking(#[from] TrackingError),
    /// Evaluating a solved state failed (a residual, a volume, a point value).
    #[error(transparent)]
    Mechanics(#[from] MechanicsError),
    /// A scene could not be written as TOML (the text its derived scenes are prepared from).
    #[error("the scene cannot be written as TOML: {0}")]
    SceneToml(#[from] toml::ser::Error),
    /// The solver could not be set up (an under-constrained or singular problem).
    #[error("the solve failed: {0}")]
    Setup(MechanicsError),
    /// The solve failed or was interrupted; the output directory holds the failed summary and the
    /// last converged state.
    #[error(
        "the solve failed: {}{error}; the last converged state (load factor {load_factor:.4}) is in {}",
        level_prefix(level),
        out.display()
    )]
    SolveFailed {
        /// The accuracy mode's level that failed, if any.
        level: Option<(LevelParameter, usize)>,
        /// The solver's error.
        error: MechanicsError,
        /// Load factor of the last converged state.
        load_factor: f64,
        /// The output directory.
        out: PathBuf,
    },
    /// A solve of the demo failed (nothing is written).
    #[error("the solve failed: {scene}: {error}")]
    DemoSolve {
        /// The demo state (`cc`, `ml`, `prone`, `supine`).
        scene: &'static str,
        /// The solver's error.
        error: MechanicsError,
    },
    /// An option is out of range.
    #[error("{message}")]
    InvalidOption {
        /// The option (`--tumour-size`).
        option: &'static str,
        /// What is wrong, naming the option.
        message: String,
    },
    /// A state file's unknowns do not fit its scene's mesh.
    #[error("{}: the state has {state} dofs but its mesh has {mesh}", path.display())]
    StateMismatch {
        /// The state file.
        path: PathBuf,
        /// Displacement unknowns in the file.
        state: usize,
        /// Dofs of the mesh its scene builds.
        mesh: usize,
    },
    /// `compare` needs a `skin` face set.
    #[error(
        "{}: `mamma compare` measures distances to the `skin` face set, which this mesh does not have (it has: {})",
        path.display(),
        face_sets.join(", ")
    )]
    NoSkin {
        /// The state file.
        path: PathBuf,
        /// The face sets the mesh has (sorted).
        face_sets: Vec<String>,
    },
    /// No region of interest was found in a simulated mammogram.
    #[error("{view}: ROI detection: {source}")]
    Roi {
        /// The view.
        view: String,
        /// The detection error.
        #[source]
        source: TrackingError,
    },
    /// A picture could not be written.
    #[error("cannot write {}: {source}", path.display())]
    Image {
        /// The file.
        path: PathBuf,
        /// The encoder's error.
        #[source]
        source: image::ImageError,
    },
    /// A mesh file could not be written or read, or a mesh not built.
    #[error(transparent)]
    Mesh(#[from] MeshError),
    /// Unloading a loaded mesh failed (`mamma unload` writes the last reference reached).
    #[error(
        "unloading failed: {error}{}",
        out.as_ref().map(|o| format!("; the last reference reached is in {}", o.display())).unwrap_or_default()
    )]
    Unload {
        /// The unloading's error.
        error: UnloadError,
        /// The output directory written, if any.
        out: Option<PathBuf>,
    },
    /// A fit failed (no points, an inverted fitted element, ...).
    #[error(transparent)]
    Fit(#[from] FitError),
    /// The residual picture of a fit could not be drawn or written.
    #[error("cannot draw {}: {source}", path.display())]
    FitPicture {
        /// The picture file.
        path: PathBuf,
        /// The renderer's error.
        #[source]
        source: Box<RenderError>,
    },
    /// A point to be carried between configurations lies outside the body.
    #[error("the {what} at ({:.2}, {:.2}, {:.2}) mm lies outside the body", point[0] * 1e3, point[1] * 1e3, point[2] * 1e3)]
    OutsideBody {
        /// What the point is (`tumour`, `located tumour`).
        what: &'static str,
        /// Where \[m\].
        point: [f64; 3],
    },
    /// Localisation needs two views or more.
    #[error("locate needs at least two views")]
    TooFewViews,
    /// A picture could not be drawn (a bad option: size, zoom, view, opacity, ...) or encoded.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// A saved scene's plates could not be rebuilt.
    #[error(transparent)]
    Contact(#[from] ContactError),
}

/// A rendering error's class: encoding or writing the picture is I/O, the rest bad input.
fn render_class(e: &RenderError) -> ErrorClass {
    match e {
        RenderError::Io { .. } | RenderError::Encode(_) => ErrorClass::Io,
        _ => ErrorClass::BadInput,
    }
}

fn level_prefix(level: &Option<(LevelParameter, usize)>) -> String {
    level.map_or(String::new(), |(p, l)| format!("{} {l}: ", p.name()))
}

impl WorkflowError {
    /// What kind of failure this is.
    pub fn class(&self) -> ErrorClass {
        match self {
            WorkflowError::SolveFailed {
                error: MechanicsError::Interrupted { .. },
                ..
            } => ErrorClass::Interrupted,
            WorkflowError::SolveFailed { .. } => ErrorClass::SolveFailed,
            WorkflowError::Staging(StagingError::Exists { .. }) => ErrorClass::BadInput,
            WorkflowError::Staging(_) | WorkflowError::Write(_) | WorkflowError::Image { .. } => {
                ErrorClass::Io
            }
            WorkflowError::Vtu(VtuError::Io { .. }) => ErrorClass::Io,
            WorkflowError::Mesh(MeshError::File { .. } | MeshError::Io { .. }) => ErrorClass::Io,
            WorkflowError::FitPicture { .. } => ErrorClass::Io,
            WorkflowError::Unload {
                error: UnloadError::InvalidParameter { .. } | UnloadError::Unsupported { .. },
                ..
            } => ErrorClass::BadInput,
            WorkflowError::Unload { .. } => ErrorClass::SolveFailed,
            WorkflowError::Setup(_) | WorkflowError::DemoSolve { .. } => ErrorClass::SolveFailed,
            WorkflowError::Vtu(_)
            | WorkflowError::SceneToml(_)
            | WorkflowError::Scene(_)
            | WorkflowError::StateFile(_)
            | WorkflowError::Tracking(_)
            | WorkflowError::Mechanics(_)
            | WorkflowError::Mesh(_)
            | WorkflowError::Fit(_)
            | WorkflowError::InvalidOption { .. }
            | WorkflowError::StateMismatch { .. }
            | WorkflowError::NoSkin { .. }
            | WorkflowError::Roi { .. }
            | WorkflowError::TooFewViews
            | WorkflowError::OutsideBody { .. }
            | WorkflowError::Contact(_) => ErrorClass::BadInput,
            WorkflowError::Render(e) => render_class(e),
        }
    }
}
