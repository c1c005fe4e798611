//! Distances between two geometries of one mesh (the same material points): the round-trip
//! error measures of unloading.

use mamma_hermite::{FaceQuadrature, Mesh, MeshError, VolumeQuadrature};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Sample points per direction and element of [`max_point_distance`]: `xi` in `{0, 1/2, 1}`
/// (corners, edge and face midpoints, centre).
pub const POINTS_PER_DIRECTION: usize = 3;

/// Gauss points per direction on a face for the skin RMS.
pub const SKIN_POINTS_PER_DIRECTION: usize = 4;

/// How far geometry `b` is from geometry `a` (both coefficient fields of one mesh) \[m\].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GeometryDifference {
    /// Largest distance between the node positions.
    pub max_node_distance: f64,
    /// Largest distance at the sample points of every element ([`POINTS_PER_DIRECTION`]).
    pub max_point_distance: f64,
    /// Area-weighted RMS distance over a face set (`skin`), at 4 x 4 Gauss points per face
    /// (weighted with the area of `a`); `None` when no face set was asked for.
    pub skin_rms: Option<f64>,
    /// Volume of `a` \[m^3\].
    pub volume_a: f64,
    /// Volume of `b` \[m^3\].
    pub volume_b: f64,
}

impl GeometryDifference {
    /// `V_b / V_a - 1`.
    pub fn relative_volume_change(&self) -> f64 {
        self.volume_b / self.volume_a - 1.0
    }
}

/// Compare the geometry coefficient fields `a` and `b` on the topology of `mesh`, with the skin
/// RMS over the face set `skin` if given and volumes by quadrature `q`.
pub fn compare_geometries(
    mesh: &Mesh,
    a: &[Vector3<f64>],
    b: &[Vector3<f64>],
    skin: Option<&str>,
    q: &VolumeQuadrature,
) -> Result<GeometryDifference, MeshError> {
    let diff: Vec<Vector3<f64>> = a.iter().zip(b).map(|(a, b)| b - a).collect();
    let max_node_distance = mesh
        .node_value_dofs()
        .iter()
        .map(|&g| diff[g].norm())
        .fold(0.0, f64::max);
    let skin_rms = match skin {
        Some(name) => Some(face_rms(mesh, a, &diff, name)?),
        None => None,
    };
    Ok(GeometryDifference {
        max_node_distance,
        max_point_distance: max_point_distance(mesh, &diff),
        skin_rms,
        volume_a: volume_of(mesh, a, q),
        volume_b: volume_of(mesh, b, q),
    })
}

/// Largest value of `|d(xi)|` of a vector field `d` at the sample points of every element.
pub fn max_point_distance(mesh: &Mesh, d: &[Vector3<f64>]) -> f64 {
    let n = POINTS_PER_DIRECTION;
    let t = |i: usize| i as f64 / (n - 1) as f64;
    let mut m = 0.0f64;
    for e in 0..mesh.n_elements() {
        for k in 0..n * n * n {
            let xi = [t(k % n), t((k / n) % n), t(k / (n * n))];
            m = m.max(mesh.eval(d, e, xi).norm());
        }
    }
    m
}

/// Volume `int det(dx/dxi) dxi` of the geometry field `x` on the topology of `mesh` \[m^3\].
pub fn volume_of(mesh: &Mesh, x: &[Vector3<f64>], q: &VolumeQuadrature) -> f64 {
    (0..mesh.n_elements())
        .map(|e| {
            q.points
                .iter()
                .zip(&q.weights)
                .map(|(xi, w)| mesh.eval_with_jacobian(x, e, *xi).1.determinant() * w)
                .sum::<f64>()
        })
        .sum()
}

fn face_rms(
    mesh: &Mesh,
    a: &[Vector3<f64>],
    diff: &[Vector3<f64>],
    set: &str,
) -> Result<f64, MeshError> {
    let (mut num, mut den) = (0.0, 0.0);
    for bf in mesh.face_set(set)? {
        let fq = FaceQuadrature::gauss(bf.face, SKIN_POINTS_PER_DIRECTION)?;
        for (st, w) in fq.face_points.iter().zip(&fq.weights) {
            let (_, da) = mesh.face_normal(a, bf.element, bf.face, *st);
            let d = mesh.eval(diff, bf.element, bf.face.xi(*st)).norm();
            num += d * d * da * w;
            den += da * w;
        }
    }
    Ok((num / den.max(f64::MIN_POSITIVE)).sqrt())
}
