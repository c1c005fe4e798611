//! Synthetic deformations for tests, demos and benchmarks while the mechanics layer has no solved
//! states: exact images of the reference geometry under an analytic map `phi`.
//!
//! [`mapped_field`] builds the field whose element data are the exact mixed `xi`-derivatives of
//! `phi(X(xi))` at the element corners (hyper-dual numbers through the element's reference map),
//! so the deformed Hermite geometry interpolates `phi o X` with the element's own (tricubic)
//! accuracy and stays C1 wherever the reference geometry is.

use mamma_hermite::{Dual8, Mesh};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// The geometry field `phi(X)` on `mesh` (from the reference geometry).
pub fn mapped_field(mesh: &Mesh, phi: impl Fn([Dual8; 3]) -> [Dual8; 3]) -> Vec<Vector3<f64>> {
    let geometry = mesh.geometry();
    mesh.field_from_element_data(|e, k| {
        let xi = [(k & 1) as f64, ((k >> 1) & 1) as f64, ((k >> 2) & 1) as f64];
        let md = mesh.mixed_derivatives(geometry, e, xi);
        let x: [Dual8; 3] = std::array::from_fn(|a| Dual8(std::array::from_fn(|m| md[m][a])));
        let y = phi(x);
        std::array::from_fn(|m| Vector3::new(y[0].0[m], y[1].0[m], y[2].0[m]))
    })
}

/// The isochoric affine compression `diag` with `lambda` along `axis` and `1 / sqrt(lambda)`
/// across (the homogeneous solution of the `block` benchmark scene for `lambda = 0.625`).
pub fn affine_compression(axis: usize, lambda: f64) -> Matrix3<f64> {
    let mut d = Vector3::repeat(1.0 / lambda.sqrt());
    d[axis.min(2)] = lambda;
    Matrix3::from_diagonal(&d)
}

/// A smooth, non-affine, nearly isochoric "plate compression" of the phantom along `axis` (0 for
/// an ML view along x, 2 for a CC view along z) that keeps the symmetry planes `x = 0`, `z = 0`
/// and the chest wall `y = 0` in place (sliding). With `c` the compressed axis, `o` the other
/// lateral axis and `s` the semi-axes:
///
/// ```text
/// x_c' = lambda x_c (1 + 0.1 y / s_y)
/// x_o' = x_o (1 + 0.25 (1 - 0.3 (y / s_y)^2))
/// y'   = y (1 + 0.12 (1 - 0.5 (x_c / s_c)^2))
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SmoothCompression {
    /// Compressed axis, 0 or 2.
    pub axis: usize,
    /// Stretch along the axis (e.g. 0.7).
    pub lambda: f64,
    /// Semi-axes of the phantom \[m\].
    pub semi_axes: [f64; 3],
}

impl SmoothCompression {
    /// The map on hyper-dual numbers.
    pub fn map(&self, p: [Dual8; 3]) -> [Dual8; 3] {
        let c = if self.axis == 0 { 0 } else { 2 };
        let o = 2 - c;
        let s = self.semi_axes;
        let yb = p[1] * (1.0 / s[1]);
        let xc = p[c] * (1.0 / s[c]);
        let mut out = p;
        out[c] = p[c] * self.lambda * (1.0 + 0.1 * yb);
        out[o] = p[o] * (1.0 + 0.25 * (1.0 - 0.3 * yb * yb));
        out[1] = p[1] * (1.0 + 0.12 * (1.0 - 0.5 * xc * xc));
        out
    }

    /// The map on a point.
    pub fn apply(&self, x: &Vector3<f64>) -> Vector3<f64> {
        let y = self.map([0, 1, 2].map(|a| Dual8::constant(x[a])));
        Vector3::new(y[0].re(), y[1].re(), y[2].re())
    }

    /// The deformed geometry field of `mesh`.
    pub fn field(&self, mesh: &Mesh) -> Vec<Vector3<f64>> {
        mapped_field(mesh, |p| self.map(p))
    }
}
