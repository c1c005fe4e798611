//! # mamma-study
//!
//! Localisation studies beyond the self-consistent demo: the *truth* mammograms come from one model
//! (a finer mesh, friction, offset plates, another `c1`), the location is estimated with another
//! (by default the coarse, homogeneous, frictionless quarter phantom), from any two or three
//! non-parallel views (CC, ML, MLO), with the region of interest read from the renderer's tumour
//! channel or detected in a noisy image, the intersection reported as a confidence region, and the
//! clinical baseline (nipple-relative, scaled by the plate separation) beside it.
//!
//! - [`model`]: the phantom models and their compressions ([`ModelSpec::solve`]).
//! - [`pipeline`]: render the truth views, find the ROIs, back-project through the estimate views,
//!   intersect ([`Pair::localise`]), the confidence region and the clinical baseline.
//! - [`study`]: mismatches, sites, tables, the detection study against the noise level.
//!
//! Units SI. `docs/tracking.md` ("The study") states the constructions and the measured results.

pub mod model;
pub mod pipeline;
pub mod study;
pub mod svg;

pub use model::{ChestWall, ModelSpec, SolvedView, StiffTumour, ViewKind};
pub use pipeline::{CaseResult, Pair, PipelineOptions, RoiSource, Tumour, ViewResult, find_roi};
pub use study::{Mismatch, NoisePoint, Row, depths, mismatch_rows, noise_study, solve_views};

use mamma_contact::ContactError;
use mamma_hermite::MeshError;
use mamma_material::MaterialError;
use mamma_mechanics::MechanicsError;
use mamma_tracking::{DetectionError, TrackingError};

/// Everything that can go wrong in a study.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The mesh could not be built.
    #[error(transparent)]
    Mesh(#[from] MeshError),
    /// The material is invalid.
    #[error(transparent)]
    Material(#[from] MaterialError),
    /// The mechanics problem is invalid.
    #[error(transparent)]
    Mechanics(#[from] MechanicsError),
    /// The plates are invalid.
    #[error(transparent)]
    Contact(#[from] ContactError),
    /// A tracking step failed.
    #[error(transparent)]
    Tracking(#[from] TrackingError),
    /// A view did not converge.
    #[error("{view:?}: the solve failed: {message}")]
    Solve {
        /// The view.
        view: ViewKind,
        /// The solver's error.
        message: String,
    },
    /// The lesion was not detected in a view.
    #[error("{view:?}: {source}")]
    Detection {
        /// The view.
        view: ViewKind,
        /// Why.
        source: DetectionError,
    },
    /// A combination the study cannot run (e.g. MLO on a symmetric part).
    #[error("unsupported: {0}")]
    Unsupported(String),
}
