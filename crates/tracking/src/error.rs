//! The one error type of the tracking layer.

use mamma_hermite::MeshError;
use std::path::PathBuf;

/// Everything that can go wrong in the tracking layer. Every variant carries the data needed to
/// find the problem (file and line, parameter name and value, element, ...).
#[derive(Debug, thiserror::Error)]
pub enum TrackingError {
    /// A geometry field whose length is not the mesh's number of dofs.
    #[error("geometry field has {found} entries, the mesh has {expected} dofs")]
    FieldLength {
        /// `mesh.n_dofs()`.
        expected: usize,
        /// Length of the field given.
        found: usize,
    },
    /// A geometry field with a NaN or infinite coefficient.
    #[error("geometry field coefficient at dof {dof} is not finite: {value:?}")]
    NonFiniteField {
        /// The dof.
        dof: usize,
        /// Its value.
        value: [f64; 3],
    },
    /// An element whose bounding box in a configuration is not finite.
    #[error("element {element} has a non-finite bounding box in this configuration")]
    DegenerateElement {
        /// Element index.
        element: usize,
    },
    /// A numeric parameter out of range.
    #[error("invalid {name} = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// The offending value.
        value: f64,
        /// What it must be.
        reason: &'static str,
    },
    /// Mirror planes that cannot be used (zero normal, not mutually orthogonal, too many).
    #[error("invalid mirror planes: {0}")]
    Mirrors(String),
    /// Two configurations that must live on the same mesh (same dofs, same mirrors) do not.
    #[error("configurations do not match: {0}")]
    ConfigurationMismatch(String),
    /// A detector description that is not usable.
    #[error("invalid detector: {0}")]
    Detector(String),
    /// The boundary triangulation of a configuration is not closed, so path lengths through it
    /// are undefined.
    #[error(
        "the boundary triangulation is not closed: {open_edges} edges are not shared by exactly two oppositely oriented triangles (are all boundary faces in face sets?)"
    )]
    OpenSurface {
        /// Number of edges without a matching opposite edge.
        open_edges: usize,
    },
    /// A triangle mesh that parry could not build.
    #[error("triangle mesh: {0}")]
    TriMesh(String),
    /// An error of the mesh layer (e.g. an unknown face set).
    #[error(transparent)]
    Mesh(#[from] MeshError),
    /// A file that could not be read or written.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A malformed line in an input file.
    #[error("{file}:{line}: {message}")]
    Parse {
        /// The file (or the name given to an in-memory text).
        file: PathBuf,
        /// 1-based line number (0 when the problem is the end of the file).
        line: usize,
        /// What is wrong, naming the column or field.
        message: String,
    },
    /// An image that could not be encoded or written.
    #[error("{file}: {source}")]
    Image {
        /// The file.
        file: PathBuf,
        /// The underlying error.
        source: image::ImageError,
    },
    /// A JSON sidecar that could not be written or read.
    #[error("{file}: {source}")]
    Json {
        /// The file.
        file: PathBuf,
        /// The underlying error.
        source: serde_json::Error,
    },
    /// An inclusion none of whose surface samples lies in the body.
    #[error("inclusion {index} does not lie in the body (no surface sample could be located)")]
    InclusionOutside {
        /// Index of the inclusion in the list given.
        index: usize,
    },
    /// A region of interest that selects no pixel (or a pixel outside the detector).
    #[error("region of interest: {0}")]
    Roi(String),
    /// Candidate sets on different voxel grids.
    #[error("candidate grids differ: voxel sizes {a} and {b} m")]
    VoxelMismatch {
        /// Voxel size of the first grid.
        a: f64,
        /// Voxel size of the other grid.
        b: f64,
    },
    /// No candidate set was given, or their intersection is empty.
    #[error("localisation: {0}")]
    Localisation(String),
}

/// Result alias of the tracking layer.
pub type Result<T, E = TrackingError> = std::result::Result<T, E>;

pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(TrackingError::InvalidParameter {
            name,
            value,
            reason: "must be positive and finite",
        })
    }
}

pub(crate) fn finite_vec(name: &'static str, v: &nalgebra::Vector3<f64>) -> Result<()> {
    for c in v.iter() {
        if !c.is_finite() {
            return Err(TrackingError::InvalidParameter {
                name,
                value: *c,
                reason: "must be finite",
            });
        }
    }
    Ok(())
}
