//! Errors of the mesh layer.

/// What a file operation attempted, for [`MeshError::Io`] and [`crate::RegionError::LabelIo`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileAction {
    /// Reading a file.
    Read,
    /// Writing a file (a temporary file, then a rename).
    Write,
    /// Creating a directory.
    CreateDirectory,
}

impl std::fmt::Display for FileAction {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            FileAction::Read => "read it",
            FileAction::Write => "write it",
            FileAction::CreateDirectory => "create the directory",
        })
    }
}

impl MeshError {
    /// This error, located in file `path` at `line` ([`MeshError::InFile`]).
    pub fn in_file(self, path: &std::path::Path, line: usize) -> Self {
        MeshError::InFile {
            path: path.display().to_string(),
            line,
            source: Box::new(self),
        }
    }

    /// The [`MeshError::Io`] of `action` on `path` that failed with `e`.
    pub fn io(path: &std::path::Path, action: FileAction, e: &std::io::Error) -> Self {
        MeshError::Io {
            path: path.display().to_string(),
            action,
            kind: e.kind(),
        }
    }
}

/// Everything that can go wrong building, refining or querying a mesh.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    /// A numeric parameter is out of range (non-positive size, zero count, NaN...).
    #[error("invalid {name} = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name as written in a scene file.
        name: &'static str,
        /// The offending value.
        value: f64,
        /// What it must be.
        reason: &'static str,
    },
    /// A face set that the mesh does not have.
    #[error("unknown face set `{name}` (the mesh has: {available})")]
    UnknownFaceSet {
        /// Requested name.
        name: String,
        /// Comma-separated names that exist.
        available: String,
    },
    /// An element whose Jacobian determinant is not positive at a sampling point.
    #[error("element {element} is inverted or degenerate at xi = {xi:?}: det J = {det_j:e}")]
    InvertedElement {
        /// Element index.
        element: usize,
        /// Reference coordinates of the point.
        xi: [f64; 3],
        /// The determinant found.
        det_j: f64,
    },
    /// Inconsistent topology in user-supplied or generated data.
    #[error("invalid mesh topology: {0}")]
    Topology(String),
    /// A generator's fit to its analytic surface failed.
    #[error("fitting the generated mesh: {0}")]
    Fit(Box<FitError>),
    /// A mesh file with an error at a line (1-based; 0 when the error concerns the whole file).
    #[error("{path}:{line}: {message}")]
    Parse {
        /// Path of the file.
        path: String,
        /// The line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A mesh built from a file is invalid (connectivity, orientation...): the mesh error and
    /// the file and line it comes from (line 0: the whole file).
    #[error("{path}:{line}: {source}")]
    InFile {
        /// Path of the file.
        path: String,
        /// The line.
        line: usize,
        /// The mesh error.
        source: Box<MeshError>,
    },
    /// A file or directory could not be read, written or created (the operating system's
    /// error kind).
    #[error("{path}: cannot {action}: {kind}")]
    Io {
        /// Path of the file or directory.
        path: String,
        /// What was attempted.
        action: FileAction,
        /// The operating system's error kind.
        kind: std::io::ErrorKind,
    },
    /// A mesh file's content is not a mesh (not UTF-8 text, an unknown format...).
    #[error("mesh file {path}: {message}")]
    File {
        /// Path of the file.
        path: String,
        /// What went wrong.
        message: String,
    },
}

/// Everything that can go wrong fitting a mesh to surface data ([`crate::fit`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    /// The point cloud is empty.
    #[error("no data points to fit")]
    NoPoints,
    /// A data point with a non-finite coordinate.
    #[error("data point {index} is not finite")]
    NonFinitePoint {
        /// Index of the point in the cloud.
        index: usize,
    },
    /// A face set given as a plane is not planar.
    #[error("face set `{face_set}` is not a plane normal to axis {axis} (off by {deviation:e} m)")]
    NotPlanar {
        /// The face set.
        face_set: String,
        /// The axis.
        axis: usize,
        /// Largest deviation found \[m\].
        deviation: f64,
    },
    /// An unknown that neither data nor smoothing determine (zero diagonal).
    #[error(
        "the {system} system does not determine dof {dof} (node {node}): no data near it and no smoothing"
    )]
    Unsupported {
        /// `fit` (normal equations) or `interior` (Laplace).
        system: &'static str,
        /// The dof.
        dof: usize,
        /// Its node.
        node: usize,
    },
    /// The Cholesky factorisation failed.
    #[error("the {system} system is not positive definite")]
    NotPositiveDefinite {
        /// `fit` or `interior`.
        system: &'static str,
    },
    /// The fitted mesh has an element with det J <= 0.
    #[error("the fitted mesh is inverted: element {element} at xi = {xi:?}, det J = {det_j:e}")]
    Inverted {
        /// Element index.
        element: usize,
        /// Reference coordinates of the point.
        xi: [f64; 3],
        /// The determinant found.
        det_j: f64,
    },
    /// A mesh error (unknown face set, invalid parameter, ...).
    #[error(transparent)]
    Mesh(#[from] MeshError),
}

/// Check that a length-like parameter is finite and strictly positive.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64, MeshError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(MeshError::InvalidParameter {
            name,
            value,
            reason: "must be finite and > 0",
        })
    }
}

/// Check that a count is at least 1.
pub(crate) fn count(name: &'static str, value: usize) -> Result<usize, MeshError> {
    if value >= 1 {
        Ok(value)
    } else {
        Err(MeshError::InvalidParameter {
            name,
            value: value as f64,
            reason: "must be at least 1",
        })
    }
}

/// The `reason` of the [`MeshError::InvalidParameter`] for a mesh larger than
/// [`crate::MAX_ELEMENTS`].
pub(crate) const TOO_MANY_ELEMENTS: &str =
    "the mesh would have more than MAX_ELEMENTS = 2000000 elements";

/// The error for a mesh larger than [`crate::MAX_ELEMENTS`]: `name` is the field that asks for
/// it, `value` its value.
pub(crate) fn too_many_elements(name: &'static str, value: usize) -> MeshError {
    MeshError::InvalidParameter {
        name,
        value: value as f64,
        reason: TOO_MANY_ELEMENTS,
    }
}
