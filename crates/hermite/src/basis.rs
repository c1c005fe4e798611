//! Interpolation bases: 1D cubic Hermite and linear Lagrange, and their tensor products on the
//! reference hexahedron `[0, 1]^3`.
//!
//! # Numbering
//!
//! Local nodes of a hexahedron are numbered `k = i + 2 j + 4 l` with `(i, j, l)` in `{0, 1}^3` the
//! node's position along `xi1`, `xi2`, `xi3` (xi1 fastest), as in CMISS/OpenCMISS.
//!
//! The 8 derivative parameters of a tricubic Hermite node follow the CMISS/exnode order
//! `d = d1 + 2 d2 + 4 d3`, `d_a = 1` meaning "differentiated once along xi_a":
//!
//! | d | parameter |
//! |---|-----------|
//! | 0 | value |
//! | 1 | d/ds1 |
//! | 2 | d/ds2 |
//! | 3 | d2/ds1ds2 |
//! | 4 | d/ds3 |
//! | 5 | d2/ds1ds3 |
//! | 6 | d2/ds2ds3 |
//! | 7 | d3/ds1ds2ds3 |
//!
//! The element function index is `f = k * derivs_per_node + d`. The element basis works on
//! derivatives with respect to `xi`; the mapping from arc-length nodal derivatives to `xi`
//! derivatives (scale factors) lives in the mesh's element dof map.

/// A one-dimensional interpolation basis on `[0, 1]` with `2 * per_end()` functions: for each end
/// (`xi = 0`, `xi = 1`) the value function and, for Hermite, the derivative function.
///
/// Function `j = end * per_end() + deriv`.
pub trait Basis1d: Send + Sync + std::fmt::Debug {
    /// Number of parameters at each end of the interval (1 Lagrange, 2 Hermite).
    fn per_end(&self) -> usize;

    /// Number of functions, `2 * per_end()`.
    fn n_functions(&self) -> usize {
        2 * self.per_end()
    }

    /// Polynomial degree of the basis.
    fn degree(&self) -> usize;

    /// Values, first and second derivatives (with respect to `xi`) of every function at `xi`,
    /// written into the first `n_functions()` entries of each slice.
    fn eval_into(&self, xi: f64, values: &mut [f64], d1: &mut [f64], d2: &mut [f64]);
}

/// The cubic Hermite basis on `[0, 1]`:
///
/// * `psi0 = 1 - 3 xi^2 + 2 xi^3` (value at 0),
/// * `psi1 = xi (xi - 1)^2` (derivative at 0),
/// * `psi2 = xi^2 (3 - 2 xi)` (value at 1),
/// * `psi3 = xi^2 (xi - 1)` (derivative at 1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CubicHermite;

impl Basis1d for CubicHermite {
    fn per_end(&self) -> usize {
        2
    }
    fn degree(&self) -> usize {
        3
    }
    fn eval_into(&self, x: f64, v: &mut [f64], d1: &mut [f64], d2: &mut [f64]) {
        let x2 = x * x;
        let x3 = x2 * x;
        v[0] = 1.0 - 3.0 * x2 + 2.0 * x3;
        v[1] = x3 - 2.0 * x2 + x;
        v[2] = 3.0 * x2 - 2.0 * x3;
        v[3] = x3 - x2;
        d1[0] = -6.0 * x + 6.0 * x2;
        d1[1] = 3.0 * x2 - 4.0 * x + 1.0;
        d1[2] = 6.0 * x - 6.0 * x2;
        d1[3] = 3.0 * x2 - 2.0 * x;
        d2[0] = -6.0 + 12.0 * x;
        d2[1] = 6.0 * x - 4.0;
        d2[2] = 6.0 - 12.0 * x;
        d2[3] = 6.0 * x - 2.0;
    }
}

/// The linear Lagrange basis on `[0, 1]`: `1 - xi` and `xi`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LinearLagrange;

impl Basis1d for LinearLagrange {
    fn per_end(&self) -> usize {
        1
    }
    fn degree(&self) -> usize {
        1
    }
    fn eval_into(&self, x: f64, v: &mut [f64], d1: &mut [f64], d2: &mut [f64]) {
        v[0] = 1.0 - x;
        v[1] = x;
        d1[0] = -1.0;
        d1[1] = 1.0;
        d2[0] = 0.0;
        d2[1] = 0.0;
    }
}

/// Maximum number of element functions of any basis in this crate (tricubic Hermite: 64).
pub const MAX_FUNCTIONS: usize = 64;

/// A scalar basis on the reference hexahedron `[0, 1]^3`.
///
/// Derivatives are with respect to `xi`. Hessians are stored as the 6 independent entries
/// `[11, 22, 33, 12, 23, 13]`.
pub trait ElementBasis: Send + Sync + std::fmt::Debug {
    /// Number of element functions (64 tricubic Hermite, 8 trilinear Lagrange).
    fn n_functions(&self) -> usize;

    /// Parameters per node (8 Hermite, 1 Lagrange).
    fn derivs_per_node(&self) -> usize;

    /// Polynomial degree per direction.
    fn degree(&self) -> usize;

    /// Values of all functions at `xi`.
    fn values_into(&self, xi: [f64; 3], values: &mut [f64]);

    /// Values and `xi`-gradients of all functions at `xi`.
    fn gradients_into(&self, xi: [f64; 3], values: &mut [f64], grads: &mut [[f64; 3]]);

    /// Values, gradients and Hessians (`[11, 22, 33, 12, 23, 13]`) of all functions at `xi`.
    fn hessians_into(
        &self,
        xi: [f64; 3],
        values: &mut [f64],
        grads: &mut [[f64; 3]],
        hessians: &mut [[f64; 6]],
    );
}

/// Tensor product of a 1D basis in the three `xi` directions, with the numbering described in the
/// module documentation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TensorBasis<B: Basis1d>(pub B);

/// The tricubic Hermite element basis (64 functions).
pub type TricubicHermite = TensorBasis<CubicHermite>;
/// The trilinear Lagrange element basis (8 functions).
pub type TrilinearLagrange = TensorBasis<LinearLagrange>;

/// Index of the 1D function used along axis `axis` by element function `(node, deriv)`.
#[inline]
pub fn one_d_index(per_end: usize, node: usize, deriv: usize, axis: usize) -> usize {
    let end = (node >> axis) & 1;
    let d = if per_end == 2 { (deriv >> axis) & 1 } else { 0 };
    end * per_end + d
}

impl<B: Basis1d> TensorBasis<B> {
    fn tables(&self, xi: [f64; 3]) -> [[[f64; 4]; 3]; 3] {
        // t[axis][order][function]
        let mut t = [[[0.0; 4]; 3]; 3];
        for a in 0..3 {
            let [v, d1, d2] = &mut t[a];
            self.0.eval_into(xi[a], v, d1, d2);
        }
        t
    }

    /// For every element function, its three 1D function indices.
    fn factors(&self) -> impl Iterator<Item = [usize; 3]> + '_ {
        let pe = self.0.per_end();
        let nd = self.derivs_per_node();
        (0..8).flat_map(move |k| {
            (0..nd).map(move |d| {
                [
                    one_d_index(pe, k, d, 0),
                    one_d_index(pe, k, d, 1),
                    one_d_index(pe, k, d, 2),
                ]
            })
        })
    }
}

impl<B: Basis1d> ElementBasis for TensorBasis<B> {
    fn n_functions(&self) -> usize {
        8 * self.derivs_per_node()
    }

    fn derivs_per_node(&self) -> usize {
        if self.0.per_end() == 2 { 8 } else { 1 }
    }

    fn degree(&self) -> usize {
        self.0.degree()
    }

    fn values_into(&self, xi: [f64; 3], values: &mut [f64]) {
        let t = self.tables(xi);
        for (f, [i, j, l]) in self.factors().enumerate() {
            values[f] = t[0][0][i] * t[1][0][j] * t[2][0][l];
        }
    }

    fn gradients_into(&self, xi: [f64; 3], values: &mut [f64], grads: &mut [[f64; 3]]) {
        let t = self.tables(xi);
        for (f, [i, j, l]) in self.factors().enumerate() {
            let (a, b, c) = (t[0][0][i], t[1][0][j], t[2][0][l]);
            values[f] = a * b * c;
            grads[f] = [t[0][1][i] * b * c, a * t[1][1][j] * c, a * b * t[2][1][l]];
        }
    }

    fn hessians_into(
        &self,
        xi: [f64; 3],
        values: &mut [f64],
        grads: &mut [[f64; 3]],
        hessians: &mut [[f64; 6]],
    ) {
        let t = self.tables(xi);
        for (f, [i, j, l]) in self.factors().enumerate() {
            let (a, b, c) = (t[0][0][i], t[1][0][j], t[2][0][l]);
            let (da, db, dc) = (t[0][1][i], t[1][1][j], t[2][1][l]);
            values[f] = a * b * c;
            grads[f] = [da * b * c, a * db * c, a * b * dc];
            hessians[f] = [
                t[0][2][i] * b * c,
                a * t[1][2][j] * c,
                a * b * t[2][2][l],
                da * db * c,
                a * db * dc,
                da * b * dc,
            ];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_1d_fd(b: &dyn Basis1d) {
        let n = b.n_functions();
        let h = 1e-6;
        for &x in &[0.0, 0.13, 0.5, 0.77, 1.0] {
            let (mut v, mut d1, mut d2) = ([0.0; 4], [0.0; 4], [0.0; 4]);
            let (mut vp, mut d1p, mut d2p) = ([0.0; 4], [0.0; 4], [0.0; 4]);
            let (mut vm, mut d1m, mut d2m) = ([0.0; 4], [0.0; 4], [0.0; 4]);
            b.eval_into(x, &mut v, &mut d1, &mut d2);
            b.eval_into(x + h, &mut vp, &mut d1p, &mut d2p);
            b.eval_into(x - h, &mut vm, &mut d1m, &mut d2m);
            for j in 0..n {
                assert!(((vp[j] - vm[j]) / (2.0 * h) - d1[j]).abs() < 1e-8);
                assert!(((d1p[j] - d1m[j]) / (2.0 * h) - d2[j]).abs() < 1e-7);
            }
        }
    }

    #[test]
    fn one_d_derivatives_match_finite_differences() {
        check_1d_fd(&CubicHermite);
        check_1d_fd(&LinearLagrange);
    }

    #[test]
    fn hermite_interpolation_property() {
        let (mut v, mut d1, mut d2) = ([0.0; 4], [0.0; 4], [0.0; 4]);
        CubicHermite.eval_into(0.0, &mut v, &mut d1, &mut d2);
        assert_eq!(v, [1.0, 0.0, 0.0, 0.0]);
        assert_eq!(d1, [0.0, 1.0, 0.0, 0.0]);
        CubicHermite.eval_into(1.0, &mut v, &mut d1, &mut d2);
        assert_eq!(v, [0.0, 0.0, 1.0, 0.0]);
        assert_eq!(d1, [0.0, 0.0, 0.0, 1.0]);
    }
}
