//! Errors of the rendering layer.

use std::path::PathBuf;

/// Result of a rendering operation.
pub type Result<T, E = RenderError> = std::result::Result<T, E>;

/// What can go wrong while building or rendering a picture. Every variant carries the offending
/// data; match on the variant, not the message.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RenderError {
    /// A numeric parameter is out of its range (zero image size, non-finite camera vector, ...).
    #[error("invalid {name} = {value}: {reason}")]
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// The value given (a norm for vectors).
        value: f64,
        /// Why it was rejected.
        reason: &'static str,
    },
    /// The geometry field does not have one entry per mesh dof.
    #[error("geometry field has {got} entries, the mesh has {expected} dofs")]
    GeometryLength {
        /// Number of mesh dofs.
        expected: usize,
        /// Entries given.
        got: usize,
    },
    /// A per-vertex or per-point value list does not match what it colours.
    #[error("{what}: {got} values for {expected} points")]
    ValueCount {
        /// The field or point cloud.
        what: &'static str,
        /// Points to colour.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// A name (of a colour map, a quantity) is not known.
    #[error("unknown {what} {name:?} (expected one of: {expected})")]
    UnknownName {
        /// What was named.
        what: &'static str,
        /// The name given.
        name: String,
        /// The names known.
        expected: String,
    },
    /// The mesh has no boundary face in any face set, so there is no skin to draw.
    #[error("the mesh has no boundary faces in its face sets: nothing to draw")]
    NoSurface,
    /// A geometry coordinate is not finite (a diverged state?).
    #[error("element {element}: the surface has a non-finite position")]
    NonFiniteGeometry {
        /// The element whose face produced it.
        element: usize,
    },
    /// The mirror planes are invalid (from `mamma_tracking::Configuration::with_mirrors`).
    #[error(transparent)]
    Tracking(#[from] mamma_tracking::TrackingError),
    /// A field could not be evaluated at a surface point.
    #[error("evaluating the field at element {element}: {source}")]
    Field {
        /// The element.
        element: usize,
        /// The mechanics error.
        #[source]
        source: mamma_mechanics::MechanicsError,
    },
    /// The PNG could not be encoded.
    #[error("encoding the PNG: {0}")]
    Encode(#[from] image::ImageError),
    /// Writing the picture failed (the destination is left as it was).
    #[error("writing {path:?}: {source}")]
    Io {
        /// The file being written.
        path: PathBuf,
        /// The error.
        #[source]
        source: std::io::Error,
    },
}

/// Check a vector is finite and non-zero.
pub(crate) fn direction(
    name: &'static str,
    v: &nalgebra::Vector3<f64>,
) -> Result<nalgebra::Vector3<f64>> {
    let n = v.norm();
    if !(n.is_finite() && n > 0.0) {
        return Err(RenderError::InvalidParameter {
            name,
            value: n,
            reason: "must be a finite non-zero vector",
        });
    }
    Ok(v / n)
}

/// Check a scalar is finite and positive.
pub(crate) fn positive(name: &'static str, v: f64) -> Result<f64> {
    if !(v.is_finite() && v > 0.0) {
        return Err(RenderError::InvalidParameter {
            name,
            value: v,
            reason: "must be finite and > 0",
        });
    }
    Ok(v)
}

/// The item of `all` called `s`, else [`RenderError::UnknownName`] listing the names.
pub(crate) fn by_name<T: Copy>(
    what: &'static str,
    all: &[T],
    name: fn(T) -> &'static str,
    s: &str,
) -> Result<T> {
    all.iter()
        .copied()
        .find(|t| name(*t) == s)
        .ok_or_else(|| RenderError::UnknownName {
            what,
            name: s.into(),
            expected: all.iter().map(|t| name(*t)).collect::<Vec<_>>().join(", "),
        })
}
