//! Configurations of a body (a mesh and a geometry field on it) and the mirror planes that extend a
//! symmetric part model to the whole body.

use crate::error::{Result, TrackingError, finite_vec};
use mamma_hermite::Mesh;
use mamma_hermite::faces::{SYMMETRY_X, SYMMETRY_Z};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// A mirror plane `n . x = offset` (unit normal `n`). The modelled part lies on the side
/// `n . x >= offset`; its mirror image lies on the other side.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Mirror {
    normal: Vector3<f64>,
    offset: f64,
}

/// Mirror planes of a part model, from its symmetry face sets: `x = 0` when the mesh has
/// [`SYMMETRY_X`], `z = 0` when it has [`SYMMETRY_Z`] (the quarter phantom has both, the half
/// phantom the second, the full phantom none).
pub fn mirrors_of(mesh: &Mesh) -> Vec<Mirror> {
    [(SYMMETRY_X, 0), (SYMMETRY_Z, 2)]
        .into_iter()
        .filter(|(set, _)| mesh.face_sets().contains_key(*set))
        .filter_map(|(_, axis)| Mirror::coordinate(axis, 0.0).ok())
        .collect()
}

impl Mirror {
    /// The plane `normal . x = offset`; `normal` is normalised and points into the modelled part.
    pub fn new(normal: Vector3<f64>, offset: f64) -> Result<Self> {
        finite_vec("mirror normal", &normal)?;
        let n = normal.norm();
        if n == 0.0 || !offset.is_finite() {
            return Err(TrackingError::Mirrors(format!(
                "plane normal {normal:?} / offset {offset} must be finite and non-zero"
            )));
        }
        Ok(Self {
            normal: normal / n,
            offset,
        })
    }

    /// The coordinate plane `x[axis] = at`, the part on the side `x[axis] >= at`.
    pub fn coordinate(axis: usize, at: f64) -> Result<Self> {
        if axis > 2 {
            return Err(TrackingError::Mirrors(format!(
                "axis {axis} is not 0, 1 or 2"
            )));
        }
        let mut n = Vector3::zeros();
        n[axis] = 1.0;
        Self::new(n, at)
    }

    /// The planes `x = 0` and `z = 0` of the quarter phantom model (`x >= 0, z >= 0`).
    pub fn quarter_phantom() -> Vec<Mirror> {
        let plane = |axis: usize| {
            let mut normal = Vector3::zeros();
            normal[axis] = 1.0;
            Mirror {
                normal,
                offset: 0.0,
            }
        };
        vec![plane(0), plane(2)]
    }

    /// The plane `z = 0` of the half phantom model (`z >= 0`).
    pub fn half_phantom() -> Vec<Mirror> {
        vec![Mirror {
            normal: Vector3::z(),
            offset: 0.0,
        }]
    }

    /// Unit normal (pointing into the modelled part).
    pub fn normal(&self) -> Vector3<f64> {
        self.normal
    }

    /// Offset `d` of the plane `n . x = d` \[m\].
    pub fn offset(&self) -> f64 {
        self.offset
    }

    /// Signed distance of `p` from the plane, positive on the part's side \[m\].
    pub fn signed_distance(&self, p: &Vector3<f64>) -> f64 {
        self.normal.dot(p) - self.offset
    }

    /// Mirror image of a point. Exact for coordinate planes through the origin.
    pub fn reflect(&self, p: &Vector3<f64>) -> Vector3<f64> {
        p - self.normal * (2.0 * self.signed_distance(p))
    }

    /// Mirror image of a direction (the linear part of the reflection).
    pub fn reflect_vector(&self, v: &Vector3<f64>) -> Vector3<f64> {
        v - self.normal * (2.0 * self.normal.dot(v))
    }
}

/// A configuration of a body: a mesh and a geometry field on it (reference: `mesh.geometry()`;
/// deformed: `x = X + u`). Mirror planes extend a symmetric part model (quarter/half) to the whole
/// body for rendering and for tracking points given in the full body.
///
/// Points of the full body are written in world coordinates; a point of the mirror copy `c` (a
/// bit mask: bit `i` set means "reflected in `mirrors[i]`") is the image of a point of the part
/// under those reflections. Mirrors must be mutually orthogonal (so they commute and the
/// `2^k` copies tile the body), at most three. The deformed part must keep its symmetry faces on
/// the mirror planes (symmetry boundary conditions), as the mechanics layer's solved states do.
///
/// The configuration borrows the mesh and the field; construct it with [`Configuration::new`]
/// (which validates the field) or fill the public fields directly and call
/// [`Configuration::validate`].
#[derive(Clone, Debug)]
pub struct Configuration<'a> {
    /// The mesh.
    pub mesh: &'a Mesh,
    /// Geometry field, one entry per dof (`mesh.n_dofs()`) \[m, or m per m of arc length\].
    pub x: &'a [Vector3<f64>],
    /// Mirror planes (e.g. `x = 0` and `z = 0` for the quarter phantom); empty for a full model.
    pub mirrors: Vec<Mirror>,
}

impl<'a> Configuration<'a> {
    /// A configuration without mirrors; errors if `x` does not have `mesh.n_dofs()` finite entries.
    pub fn new(mesh: &'a Mesh, x: &'a [Vector3<f64>]) -> Result<Self> {
        let c = Self {
            mesh,
            x,
            mirrors: Vec::new(),
        };
        c.validate()?;
        Ok(c)
    }

    /// The reference configuration `mesh.geometry()`, without mirrors.
    pub fn reference(mesh: &'a Mesh) -> Self {
        Self {
            mesh,
            x: mesh.geometry(),
            mirrors: Vec::new(),
        }
    }

    /// The same configuration with mirror planes (validated: unit normals, mutually orthogonal,
    /// at most three).
    pub fn with_mirrors(mut self, mirrors: Vec<Mirror>) -> Result<Self> {
        self.mirrors = mirrors;
        self.validate()?;
        Ok(self)
    }

    /// Check the field length, finiteness and the mirror planes.
    pub fn validate(&self) -> Result<()> {
        if self.x.len() != self.mesh.n_dofs() {
            return Err(TrackingError::FieldLength {
                expected: self.mesh.n_dofs(),
                found: self.x.len(),
            });
        }
        if let Some((dof, v)) = self
            .x
            .iter()
            .enumerate()
            .find(|(_, v)| !v.iter().all(|c| c.is_finite()))
        {
            return Err(TrackingError::NonFiniteField {
                dof,
                value: [v.x, v.y, v.z],
            });
        }
        if self.mirrors.len() > 3 {
            return Err(TrackingError::Mirrors(format!(
                "{} planes given, at most 3 supported",
                self.mirrors.len()
            )));
        }
        for (i, a) in self.mirrors.iter().enumerate() {
            if (a.normal.norm() - 1.0).abs() >= 1e-12 || !a.offset.is_finite() {
                return Err(TrackingError::Mirrors(format!(
                    "plane {i} has no unit normal"
                )));
            }
            for (j, b) in self.mirrors.iter().enumerate().skip(i + 1) {
                if a.normal.dot(&b.normal).abs() > 1e-12 {
                    return Err(TrackingError::Mirrors(format!(
                        "planes {i} and {j} are not orthogonal"
                    )));
                }
            }
        }
        Ok(())
    }

    /// Number of copies of the part in the full body, `2^mirrors.len()`.
    pub fn n_copies(&self) -> u32 {
        1 << self.mirrors.len()
    }

    /// Reflect a full-body point into the part: the reflections in every mirror on whose far
    /// side the point lies. Returns the part point and the copy mask.
    pub fn to_part(&self, p: &Vector3<f64>) -> (Vector3<f64>, u32) {
        let mut q = *p;
        let mut copy = 0;
        for (i, m) in self.mirrors.iter().enumerate() {
            if m.signed_distance(&q) < 0.0 {
                q = m.reflect(&q);
                copy |= 1 << i;
            }
        }
        (q, copy)
    }

    /// Map a part point into mirror copy `copy` (inverse of [`Configuration::to_part`]).
    pub fn from_part(&self, p: &Vector3<f64>, copy: u32) -> Vector3<f64> {
        let mut q = *p;
        for (i, m) in self.mirrors.iter().enumerate() {
            if copy >> i & 1 == 1 {
                q = m.reflect(&q);
            }
        }
        q
    }

    /// Map a direction into mirror copy `copy` (linear part of [`Configuration::from_part`]).
    pub fn vector_from_part(&self, v: &Vector3<f64>, copy: u32) -> Vector3<f64> {
        let mut q = *v;
        for (i, m) in self.mirrors.iter().enumerate() {
            if copy >> i & 1 == 1 {
                q = m.reflect_vector(&q);
            }
        }
        q
    }

    /// Position of a located material point in this configuration (world, full body) \[m\].
    pub fn point(&self, loc: &Location) -> Vector3<f64> {
        self.from_part(&self.mesh.eval(self.x, loc.element, loc.xi), loc.copy)
    }

    /// Check that `other` lives on the same mesh (same dofs and elements) with the same number of
    /// mirrors, so that a [`Location`] found in one can be evaluated in the other.
    pub fn check_compatible(&self, other: &Configuration<'_>) -> Result<()> {
        let same_mesh = std::ptr::eq(self.mesh, other.mesh)
            || (self.mesh.n_dofs() == other.mesh.n_dofs()
                && self.mesh.n_elements() == other.mesh.n_elements()
                && self.mesh.kind() == other.mesh.kind());
        if !same_mesh {
            return Err(TrackingError::ConfigurationMismatch(format!(
                "meshes differ ({} vs {} dofs, {} vs {} elements)",
                self.mesh.n_dofs(),
                other.mesh.n_dofs(),
                self.mesh.n_elements(),
                other.mesh.n_elements()
            )));
        }
        if self.mirrors.len() != other.mirrors.len() {
            return Err(TrackingError::ConfigurationMismatch(format!(
                "{} vs {} mirror planes",
                self.mirrors.len(),
                other.mirrors.len()
            )));
        }
        Ok(())
    }
}

/// Where a point lies: element, element coordinates `xi` in `[0, 1]^3` and the mirror copy
/// (bit mask, see [`Configuration`]). A location is a material label: evaluating it in another
/// configuration of the same mesh gives the same material point there.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Location {
    /// Element index.
    pub element: usize,
    /// Element reference coordinates, clamped into `[0, 1]^3`.
    pub xi: [f64; 3],
    /// Mirror copy mask (0 for the modelled part itself).
    pub copy: u32,
}
