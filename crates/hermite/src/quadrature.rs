//! Gauss-Legendre quadrature on `[0, 1]`, and its tensor products on the reference hexahedron and
//! on its faces.
//!
//! An `n`-point rule integrates polynomials of degree `2 n - 1` exactly. Points and weights are
//! computed by Newton iteration on the Legendre polynomial `P_n` (to machine precision), so any
//! `n` in `1..=MAX_POINTS` is available.

use crate::MeshError;
use crate::topology::LocalFace;
use serde::{Deserialize, Serialize};

/// Largest number of points per direction offered.
pub const MAX_POINTS: usize = 16;

/// An `n`-point Gauss-Legendre rule on `[0, 1]` (weights sum to 1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GaussLegendre {
    /// Abscissae in `(0, 1)`, increasing.
    pub points: Vec<f64>,
    /// Weights, summing to 1.
    pub weights: Vec<f64>,
}

impl GaussLegendre {
    /// The `n`-point rule; `n` must be in `1..=MAX_POINTS`.
    pub fn new(n: usize) -> Result<Self, MeshError> {
        if n == 0 || n > MAX_POINTS {
            return Err(MeshError::InvalidParameter {
                name: "quadrature points",
                value: n as f64,
                reason: "must be between 1 and 16",
            });
        }
        let mut points = vec![0.0; n];
        let mut weights = vec![0.0; n];
        for i in 0..n.div_ceil(2) {
            // Initial guess (Tricomi) for the i-th root on [-1, 1], descending.
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 0.0;
            for _ in 0..100 {
                let (p, d) = legendre(n, x);
                dp = d;
                let dx = p / d;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            let (_, d) = legendre(n, x);
            if d != 0.0 {
                dp = d;
            }
            let w = 2.0 / ((1.0 - x * x) * dp * dp);
            // map to [0, 1]
            points[i] = 0.5 * (1.0 - x);
            points[n - 1 - i] = 0.5 * (1.0 + x);
            weights[i] = 0.5 * w;
            weights[n - 1 - i] = 0.5 * w;
        }
        Ok(Self { points, weights })
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Always false (a rule has at least one point).
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }
}

/// `P_n(x)` and `P_n'(x)` by the three-term recurrence.
fn legendre(n: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    if n == 0 {
        return (1.0, 0.0);
    }
    for k in 2..=n {
        let kf = k as f64;
        let p2 = ((2.0 * kf - 1.0) * x * p1 - (kf - 1.0) * p0) / kf;
        p0 = p1;
        p1 = p2;
    }
    let d = n as f64 * (x * p1 - p0) / (x * x - 1.0);
    (p1, d)
}

/// A tensor-product rule on `[0, 1]^3`: points `xi` and weights (summing to 1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VolumeQuadrature {
    /// Points per direction.
    pub order: [usize; 3],
    /// Quadrature points, xi1 fastest.
    pub points: Vec<[f64; 3]>,
    /// Weights (sum 1, the reference volume).
    pub weights: Vec<f64>,
}

impl VolumeQuadrature {
    /// `n x n x n` Gauss-Legendre points.
    pub fn gauss(n: usize) -> Result<Self, MeshError> {
        Self::gauss_anisotropic([n, n, n])
    }

    /// `n1 x n2 x n3` Gauss-Legendre points.
    pub fn gauss_anisotropic(order: [usize; 3]) -> Result<Self, MeshError> {
        let r = [
            GaussLegendre::new(order[0])?,
            GaussLegendre::new(order[1])?,
            GaussLegendre::new(order[2])?,
        ];
        let mut points = Vec::new();
        let mut weights = Vec::new();
        for k in 0..order[2] {
            for j in 0..order[1] {
                for i in 0..order[0] {
                    points.push([r[0].points[i], r[1].points[j], r[2].points[k]]);
                    weights.push(r[0].weights[i] * r[1].weights[j] * r[2].weights[k]);
                }
            }
        }
        Ok(Self {
            order,
            points,
            weights,
        })
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Always false.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }
}

/// A tensor-product rule on one face of the reference hexahedron: the points are given as full
/// 3D `xi` (the face's normal coordinate is 0 or 1) and as the face's own 2D coordinates.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FaceQuadrature {
    /// The face.
    pub face: LocalFace,
    /// Points in element `xi`.
    pub points: Vec<[f64; 3]>,
    /// Points in face coordinates `(xi_b, xi_c)`, see [`LocalFace::tangent_axes`].
    pub face_points: Vec<[f64; 2]>,
    /// Weights on the unit square (sum 1).
    pub weights: Vec<f64>,
}

impl FaceQuadrature {
    /// `n x n` Gauss-Legendre points on `face`.
    pub fn gauss(face: LocalFace, n: usize) -> Result<Self, MeshError> {
        let r = GaussLegendre::new(n)?;
        let [b, c] = face.tangent_axes();
        let mut points = Vec::new();
        let mut face_points = Vec::new();
        let mut weights = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let mut xi = [0.0; 3];
                xi[face.axis] = face.side as f64;
                xi[b] = r.points[i];
                xi[c] = r.points[j];
                points.push(xi);
                face_points.push([r.points[i], r.points[j]]);
                weights.push(r.weights[i] * r.weights[j]);
            }
        }
        Ok(Self {
            face,
            points,
            face_points,
            weights,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_integrates_monomials_up_to_degree_2n_minus_1() {
        for n in 1..=MAX_POINTS {
            let r = GaussLegendre::new(n).unwrap();
            for deg in 0..=(2 * n - 1) {
                let q: f64 = r
                    .points
                    .iter()
                    .zip(&r.weights)
                    .map(|(x, w)| w * x.powi(deg as i32))
                    .sum();
                let exact = 1.0 / (deg as f64 + 1.0);
                assert!((q - exact).abs() < 1e-14, "n={n} deg={deg}: {q} vs {exact}");
            }
            // and not degree 2n (the error is above roundoff for small n only)
            if n > 6 {
                continue;
            }
            let deg = 2 * n;
            let q: f64 = r
                .points
                .iter()
                .zip(&r.weights)
                .map(|(x, w)| w * x.powi(deg as i32))
                .sum();
            assert!((q - 1.0 / (deg as f64 + 1.0)).abs() > 1e-14, "n={n}");
        }
    }

    #[test]
    fn volume_rule_integrates_trivariate_monomials() {
        let q = VolumeQuadrature::gauss(3).unwrap();
        for (a, b, c) in [(5, 0, 0), (2, 3, 5), (5, 5, 5), (1, 4, 2)] {
            let s: f64 = q
                .points
                .iter()
                .zip(&q.weights)
                .map(|(p, w)| w * p[0].powi(a) * p[1].powi(b) * p[2].powi(c))
                .sum();
            let exact = 1.0 / ((a + 1) * (b + 1) * (c + 1)) as f64;
            assert!((s - exact).abs() < 1e-14);
        }
    }

    #[test]
    fn invalid_orders_are_errors() {
        assert!(GaussLegendre::new(0).is_err());
        assert!(GaussLegendre::new(MAX_POINTS + 1).is_err());
    }
}
