//! Voigt notation for symmetric second-order and minor-symmetric fourth-order tensors.
//!
//! # Convention
//!
//! Component order is `[11, 22, 33, 12, 23, 13]` (zero-based index pairs in
//! [`VOIGT_PAIRS`]).
//!
//! * Stress-like tensors (S, C, C^-1, ...) map **without** factors:
//!   `s_voigt = [S11, S22, S33, S12, S23, S13]` ([`to_voigt`]).
//! * Strain-like tensors (E, dE) map with **engineering shear**:
//!   `e_voigt = [E11, E22, E33, 2 E12, 2 E23, 2 E13]` ([`strain_to_voigt`]).
//! * A fourth-order tensor `CC_IJKL` with both minor symmetries maps to the 6x6 matrix
//!   `D[a][b] = CC_{I_a J_a K_b L_b}`, so that `dS_voigt = D * dE_voigt` reproduces
//!   `dS_IJ = CC_IJKL dE_KL` (the factor 2 of the engineering shear accounts for the two
//!   equal off-diagonal terms `dE_KL = dE_LK`). Major symmetry `CC_IJKL = CC_KLIJ` is
//!   `D = D^T`.
//!
//! With this convention a strain energy satisfies `dW = s_voigt . de_voigt`, and the
//! Voigt matrix of the dyadic product `A (x) B` is the outer product `a b^T` of the
//! stress-like vectors.

use nalgebra::{Matrix3, Matrix6, Vector6};

/// Zero-based `(row, column)` index pairs of the six Voigt components, in Voigt order
/// `[11, 22, 33, 12, 23, 13]`.
pub const VOIGT_PAIRS: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (0, 2)];

/// Voigt index (0..6) of the symmetric component `(i, j)` (either order), i, j in 0..3.
///
/// # Panics
/// If `i` or `j` is not in `0..3`.
#[inline]
pub fn voigt_index(i: usize, j: usize) -> usize {
    const TABLE: [[usize; 3]; 3] = [[0, 3, 5], [3, 1, 4], [5, 4, 2]];
    TABLE[i][j]
}

/// Stress-like Voigt vector `[m11, m22, m33, m12, m23, m13]` of a (nominally symmetric)
/// second-order tensor. The shear entries are the average of the two off-diagonal
/// entries, i.e. this maps the symmetric part `(M + M^T)/2`.
#[inline]
pub fn to_voigt(m: &Matrix3<f64>) -> Vector6<f64> {
    Vector6::new(
        m[(0, 0)],
        m[(1, 1)],
        m[(2, 2)],
        0.5 * (m[(0, 1)] + m[(1, 0)]),
        0.5 * (m[(1, 2)] + m[(2, 1)]),
        0.5 * (m[(0, 2)] + m[(2, 0)]),
    )
}

/// Symmetric second-order tensor from a stress-like Voigt vector (inverse of [`to_voigt`]).
#[inline]
pub fn from_voigt(v: &Vector6<f64>) -> Matrix3<f64> {
    Matrix3::new(
        v[0], v[3], v[5], //
        v[3], v[1], v[4], //
        v[5], v[4], v[2],
    )
}

/// Strain-like Voigt vector with engineering shear,
/// `[e11, e22, e33, 2 e12, 2 e23, 2 e13]` (of the symmetric part of `e`).
#[inline]
pub fn strain_to_voigt(e: &Matrix3<f64>) -> Vector6<f64> {
    Vector6::new(
        e[(0, 0)],
        e[(1, 1)],
        e[(2, 2)],
        e[(0, 1)] + e[(1, 0)],
        e[(1, 2)] + e[(2, 1)],
        e[(0, 2)] + e[(2, 0)],
    )
}

/// Symmetric strain tensor from an engineering-shear Voigt vector (inverse of
/// [`strain_to_voigt`]).
#[inline]
pub fn strain_from_voigt(v: &Vector6<f64>) -> Matrix3<f64> {
    let (g12, g23, g13) = (0.5 * v[3], 0.5 * v[4], 0.5 * v[5]);
    Matrix3::new(
        v[0], g12, g13, //
        g12, v[1], g23, //
        g13, g23, v[2],
    )
}

/// Contracts a Voigt tangent with a symmetric strain increment: returns the stress
/// increment tensor `dS = CC : dE`, i.e. `from_voigt(d * strain_to_voigt(de))`.
///
/// Units: `d` in Pa, `de` dimensionless, result in Pa.
#[inline]
pub fn contract_tangent(d: &Matrix6<f64>, de: &Matrix3<f64>) -> Matrix3<f64> {
    from_voigt(&(d * strain_to_voigt(de)))
}

/// The double contraction `A : CC : B = a_voigt^T D b_voigt_eng` of two symmetric tensors
/// with a Voigt tangent (`A` stress-like, i.e. a test/virtual strain, and `B` a strain
/// increment; both given as full tensors).
#[inline]
pub fn double_contract(a: &Matrix3<f64>, d: &Matrix6<f64>, b: &Matrix3<f64>) -> f64 {
    strain_to_voigt(a).dot(&(d * strain_to_voigt(b)))
}

/// Voigt matrix of the dyadic product `A (x) B` of two symmetric tensors given as
/// stress-like Voigt vectors: `D = a b^T`.
#[inline]
pub fn outer(a: &Vector6<f64>, b: &Vector6<f64>) -> Matrix6<f64> {
    a * b.transpose()
}

/// Adds `alpha (a b^T + b a^T)` to `d` (the Voigt form of `alpha (A (x) B + B (x) A)`),
/// keeping `d` symmetric.
#[inline]
pub fn add_sym_outer(d: &mut Matrix6<f64>, alpha: f64, a: &Vector6<f64>, b: &Vector6<f64>) {
    d.ger(alpha, a, b, 1.0);
    d.ger(alpha, b, a, 1.0);
}

/// Adds `alpha a a^T` to `d` (the Voigt form of `alpha A (x) A`).
#[inline]
pub fn add_outer_self(d: &mut Matrix6<f64>, alpha: f64, a: &Vector6<f64>) {
    d.ger(alpha, a, a, 1.0);
}

/// Voigt matrix of the symmetric product `I_A` of a symmetric tensor `A` with itself:
/// `(I_A)_IJKL = (A_IK A_JL + A_IL A_JK) / 2`.
///
/// This is `-d(C^-1)/dC` for `A = C^-1`. For `A = I` it is the symmetric fourth-order
/// identity [`sym_identity`], `diag(1, 1, 1, 1/2, 1/2, 1/2)`.
#[inline]
pub fn sym_product(a: &Matrix3<f64>) -> Matrix6<f64> {
    let mut d = Matrix6::zeros();
    add_sym_product(&mut d, 1.0, a);
    d
}

/// Adds `alpha I_A` (see [`sym_product`]) to `d` (`A` symmetric; its upper triangle is
/// used).
#[inline]
pub fn add_sym_product(d: &mut Matrix6<f64>, alpha: f64, a: &Matrix3<f64>) {
    let (a00, a11, a22) = (a[(0, 0)], a[(1, 1)], a[(2, 2)]);
    let (a01, a12, a02) = (a[(0, 1)], a[(1, 2)], a[(0, 2)]);
    let h = 0.5 * alpha;
    // Entry (p, q) = alpha (A_ik A_jl + A_il A_jk) / 2 for p = (i, j), q = (k, l).
    let upper = [
        (0, 0, alpha * a00 * a00),
        (0, 1, alpha * a01 * a01),
        (0, 2, alpha * a02 * a02),
        (0, 3, alpha * a00 * a01),
        (0, 4, alpha * a01 * a02),
        (0, 5, alpha * a00 * a02),
        (1, 1, alpha * a11 * a11),
        (1, 2, alpha * a12 * a12),
        (1, 3, alpha * a01 * a11),
        (1, 4, alpha * a11 * a12),
        (1, 5, alpha * a01 * a12),
        (2, 2, alpha * a22 * a22),
        (2, 3, alpha * a02 * a12),
        (2, 4, alpha * a12 * a22),
        (2, 5, alpha * a02 * a22),
        (3, 3, h * (a00 * a11 + a01 * a01)),
        (3, 4, h * (a01 * a12 + a02 * a11)),
        (3, 5, h * (a00 * a12 + a02 * a01)),
        (4, 4, h * (a11 * a22 + a12 * a12)),
        (4, 5, h * (a01 * a22 + a12 * a02)),
        (5, 5, h * (a00 * a22 + a02 * a02)),
    ];
    for (p, q, v) in upper {
        d[(p, q)] += v;
        if p != q {
            d[(q, p)] += v;
        }
    }
}

/// The symmetric fourth-order identity `II_IJKL = (d_IK d_JL + d_IL d_JK)/2` in Voigt form,
/// `diag(1, 1, 1, 1/2, 1/2, 1/2)` (so that `II : dE = dE`).
#[inline]
pub fn sym_identity() -> Matrix6<f64> {
    Matrix6::from_diagonal(&Vector6::new(1.0, 1.0, 1.0, 0.5, 0.5, 0.5))
}

/// Expands a Voigt tangent into the full fourth-order tensor `CC[i][j][k][l]` (both minor
/// symmetries are built in). Mainly for tests and for callers that need index notation.
pub fn tangent_to_tensor(d: &Matrix6<f64>) -> [[[[f64; 3]; 3]; 3]; 3] {
    let mut t = [[[[0.0; 3]; 3]; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            for k in 0..3 {
                for l in 0..3 {
                    t[i][j][k][l] = d[(voigt_index(i, j), voigt_index(k, l))];
                }
            }
        }
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_and_contraction() {
        let m = Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 5.0, 3.0, 5.0, 6.0);
        assert_eq!(from_voigt(&to_voigt(&m)), m);
        assert_eq!(strain_from_voigt(&strain_to_voigt(&m)), m);
        // II : dE = dE
        assert_eq!(contract_tangent(&sym_identity(), &m), m);
        assert_eq!(sym_product(&Matrix3::identity()), sym_identity());
        // energy pairing: S : E = s_voigt . e_voigt
        let s = Matrix3::new(7.0, -1.0, 0.5, -1.0, 2.0, 3.0, 0.5, 3.0, -4.0);
        let full = s.component_mul(&m).sum();
        assert!((to_voigt(&s).dot(&strain_to_voigt(&m)) - full).abs() < 1e-12);
        for (a, &(i, j)) in VOIGT_PAIRS.iter().enumerate() {
            assert_eq!(voigt_index(i, j), a);
            assert_eq!(voigt_index(j, i), a);
        }
    }

    #[test]
    fn sym_product_matches_index_formula() {
        let a = Matrix3::new(2.0, 0.3, -0.7, 0.3, 1.5, 0.2, -0.7, 0.2, 0.9);
        let d = sym_product(&a);
        for (p, &(i, j)) in VOIGT_PAIRS.iter().enumerate() {
            for (q, &(k, l)) in VOIGT_PAIRS.iter().enumerate() {
                let v = 0.5 * (a[(i, k)] * a[(j, l)] + a[(i, l)] * a[(j, k)]);
                assert!((d[(p, q)] - v).abs() < 1e-15, "({p}, {q})");
            }
        }
        let b = Vector6::new(1.0, -2.0, 3.0, 0.5, 0.25, -1.0);
        let c = Vector6::new(0.1, 0.2, 0.3, 0.4, 0.5, 0.6);
        let mut m = Matrix6::zeros();
        add_sym_outer(&mut m, 2.0, &b, &c);
        add_outer_self(&mut m, 3.0, &b);
        let e = (b * c.transpose() + c * b.transpose()) * 2.0 + b * b.transpose() * 3.0;
        assert!((m - e).abs().max() < 1e-14);
        assert_eq!(outer(&b, &c), b * c.transpose());
    }
}
