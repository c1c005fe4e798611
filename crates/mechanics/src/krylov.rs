//! GMRES for the non-symmetric frictional tangent, right-preconditioned by the `LDL^T`
//! factorisation of its symmetric part.
//!
//! The consistent linearisation of Coulomb slip makes the tangent `A` non-symmetric, but only in
//! the rows and columns of the contact points that slip (`mu eps_N tau n^T` per point,
//! `docs/contact.md`); everything else (the elements, normal contact, stick) is symmetric. With
//! `S = (A + A^T) / 2` and `N = A - S` (skew, of the rank of those few rows), right
//! preconditioning by `S^-1` gives `A S^-1 = I + N S^-1`: an identity plus a low-rank matrix,
//! on which GMRES converges in at most `rank(N) + 1` iterations in exact arithmetic, in practice
//! a handful. The Newton step is then the exact one (to the tolerance) at the cost and memory of
//! the symmetric `LDL^T` used by frictionless solves, instead of a sparse LU of the whole
//! tangent. [`NonSymmetricSolver`](crate::NonSymmetricSolver) chooses between the two.

use crate::MechanicsError;
use crate::linsolve::{LdltSolver, SymmetricMatrix, norm};

/// Options of [`gmres_right`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GmresOptions {
    /// Largest number of iterations (Krylov vectors; no restart).
    pub max_iterations: usize,
    /// Stop when `|b - A x| <= relative_tolerance |b|`.
    pub relative_tolerance: f64,
}

impl Default for GmresOptions {
    /// 100 iterations, relative residual 1e-12 (the direct solves refine to 1e-14; Newton needs
    /// the step only well below its own tolerance).
    fn default() -> Self {
        Self {
            max_iterations: 100,
            relative_tolerance: 1e-12,
        }
    }
}

/// What a GMRES solve did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GmresInfo {
    /// Iterations (operator applications) taken.
    pub iterations: usize,
    /// The true relative residual `|b - A x| / |b|` of the returned `x`.
    pub relative_residual: f64,
    /// Whether the tolerance was met.
    pub converged: bool,
}

/// `y = A x` for the non-symmetric matrix whose lower triangle (with the diagonal) is `a` and
/// whose strict upper triangle is `upper` (`upper[p]` = `A_ji` for the lower position `p` of
/// `(i, j)`, `i > j`), as the assembler stores a non-symmetric tangent.
pub fn mul_nonsymmetric(a: &SymmetricMatrix, upper: &[f64], x: &[f64], y: &mut [f64]) {
    y.iter_mut().for_each(|v| *v = 0.0);
    for j in 0..a.n {
        for p in a.col_ptr[j]..a.col_ptr[j + 1] {
            let i = a.row_idx[p];
            y[i] += a.values[p] * x[j];
            if i != j {
                y[j] += upper[p] * x[i];
            }
        }
    }
}

/// The symmetric part `(A + A^T) / 2` of the matrix stored as `a` (lower) and `upper`, written
/// into `out` (which has `a`'s pattern).
pub fn symmetric_part_into(a: &SymmetricMatrix, upper: &[f64], out: &mut SymmetricMatrix) {
    if out.row_idx.len() != a.row_idx.len() {
        *out = a.clone();
    }
    for (p, v) in out.values.iter_mut().enumerate() {
        *v = 0.5 * (a.values[p] + upper[p]);
    }
    // the diagonal is its own transpose: keep it exact
    for j in 0..a.n {
        let p = a.col_ptr[j];
        if p < a.col_ptr[j + 1] && a.row_idx[p] == j {
            out.values[p] = a.values[p];
        }
    }
}

/// Right-preconditioned GMRES (Saad's algorithm 6.9, modified Gram-Schmidt, Givens rotations)
/// for `A x = b` from `x = 0`: `apply(v, out)` computes `out = A v`, `precondition(v)` replaces
/// `v` by `M^-1 v`. The iterate is `x = M^-1 V y` with the Krylov basis `V` of `A M^-1`, so the
/// residual minimised is the true (unpreconditioned) one. Stops when the recurrence's residual
/// estimate meets `opts.relative_tolerance`, then reports the true residual of `x`.
pub fn gmres_right(
    mut apply: impl FnMut(&[f64], &mut [f64]),
    mut precondition: impl FnMut(&mut [f64]) -> Result<(), MechanicsError>,
    b: &[f64],
    x: &mut [f64],
    opts: &GmresOptions,
) -> Result<GmresInfo, MechanicsError> {
    let n = b.len();
    x.iter_mut().for_each(|v| *v = 0.0);
    let beta = norm(b);
    if beta == 0.0 {
        return Ok(GmresInfo {
            converged: true,
            ..Default::default()
        });
    }
    let m = opts.max_iterations.max(1);
    let mut basis: Vec<Vec<f64>> = vec![b.iter().map(|v| v / beta).collect()];
    let mut preconditioned: Vec<Vec<f64>> = Vec::with_capacity(m);
    // Hessenberg columns after the rotations (upper triangular), the rotations, and `g`
    let mut h: Vec<Vec<f64>> = Vec::with_capacity(m);
    let mut rotations: Vec<(f64, f64)> = Vec::with_capacity(m);
    let mut g = vec![beta];
    let mut w = vec![0.0; n];
    for j in 0..m {
        let mut z = basis[j].clone();
        precondition(&mut z)?;
        apply(&z, &mut w);
        preconditioned.push(z);
        let mut col = vec![0.0; j + 2];
        for (i, v) in basis.iter().enumerate() {
            let hij = dot(&w, v);
            col[i] = hij;
            w.iter_mut().zip(v).for_each(|(wk, vk)| *wk -= hij * vk);
        }
        let hnext = norm(&w);
        col[j + 1] = hnext;
        for (i, &(c, s)) in rotations.iter().enumerate() {
            let (a, b2) = (col[i], col[i + 1]);
            col[i] = c * a + s * b2;
            col[i + 1] = -s * a + c * b2;
        }
        let r = col[j].hypot(col[j + 1]);
        let (c, s) = if r == 0.0 {
            (1.0, 0.0)
        } else {
            (col[j] / r, col[j + 1] / r)
        };
        col[j] = r;
        col[j + 1] = 0.0;
        rotations.push((c, s));
        g.push(-s * g[j]);
        g[j] *= c;
        h.push(col);
        let estimate = g[j + 1].abs() / beta;
        if estimate <= opts.relative_tolerance || hnext == 0.0 || j + 1 == m {
            break;
        }
        basis.push(w.iter().map(|v| v / hnext).collect());
    }
    // back substitution `H y = g`, then x = sum y_j z_j
    let k = h.len();
    let mut y = vec![0.0; k];
    for i in (0..k).rev() {
        let mut s = g[i];
        for (l, yl) in y.iter().enumerate().skip(i + 1) {
            s -= h[l][i] * yl;
        }
        y[i] = if h[i][i] != 0.0 { s / h[i][i] } else { 0.0 };
    }
    for (z, yj) in preconditioned.iter().zip(&y) {
        x.iter_mut().zip(z).for_each(|(xk, zk)| *xk += yj * zk);
    }
    apply(x, &mut w);
    let residual: Vec<f64> = b.iter().zip(&w).map(|(bk, wk)| bk - wk).collect();
    let relative_residual = norm(&residual) / beta;
    if !relative_residual.is_finite() {
        return Err(crate::linsolve::LinearSolverError::NonFiniteResult.into());
    }
    Ok(GmresInfo {
        iterations: k,
        relative_residual,
        converged: relative_residual <= opts.relative_tolerance,
    })
}

/// Solve the non-symmetric system `A x = rhs` (`a` lower, `upper` the transposed entries, as
/// the assembler stores it) in place by [`gmres_right`], preconditioned by `ldlt`, the
/// factorisation of a symmetric approximation of `A` (same pattern), in the factorisation's
/// scaling `D` (GMRES on `D A D`, so displacement and pressure rows weigh alike in the residual
/// norm). `rhs` becomes the solution only when GMRES converges (see the returned info).
pub fn solve_preconditioned(
    a: &SymmetricMatrix,
    upper: &[f64],
    ldlt: &mut LdltSolver,
    rhs: &mut [f64],
    opts: &GmresOptions,
) -> Result<GmresInfo, MechanicsError> {
    let d = ldlt.scale().to_vec();
    let b: Vec<f64> = rhs.iter().zip(&d).map(|(r, di)| r * di).collect();
    let mut x = vec![0.0; b.len()];
    let mut scratch = vec![0.0; b.len()];
    let info = gmres_right(
        |v, out| {
            // out = D A D v
            scratch
                .iter_mut()
                .zip(v.iter().zip(&d))
                .for_each(|(s, (vi, di))| *s = vi * di);
            mul_nonsymmetric(a, upper, &scratch, out);
            out.iter_mut().zip(&d).for_each(|(o, di)| *o *= di);
        },
        |v| {
            // v <- D^-1 M^-1 D^-1 v
            v.iter_mut().zip(&d).for_each(|(vi, di)| *vi /= di);
            ldlt.apply_inverse(v)?;
            v.iter_mut().zip(&d).for_each(|(vi, di)| *vi /= di);
            Ok(())
        },
        &b,
        &mut x,
        opts,
    )?;
    if info.converged {
        rhs.iter_mut()
            .zip(x.iter().zip(&d))
            .for_each(|(r, (xi, di))| *r = xi * di);
    }
    Ok(info)
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A banded SPD matrix plus a skew part confined to `rank` rows/columns: the frictional
    /// tangent's structure. Returns (lower, upper).
    fn frictional_like(n: usize, rank: usize, seed: u64) -> (SymmetricMatrix, Vec<f64>) {
        let mut state = seed;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let cols: Vec<Vec<usize>> = (0..n).map(|j| (j..n.min(j + 4)).collect()).collect();
        let mut a = SymmetricMatrix::from_columns(&cols);
        let mut upper = vec![0.0; a.nnz()];
        for j in 0..n {
            for p in a.col_ptr[j]..a.col_ptr[j + 1] {
                let i = a.row_idx[p];
                let v = if i == j { 4.0 + next() } else { 0.5 * next() };
                a.values[p] = v;
                upper[p] = v;
                if i != j && i < rank {
                    // the slip rows: A_ij and A_ji differ
                    let skew = 2.0 * next();
                    a.values[p] += skew;
                    upper[p] -= skew;
                }
            }
        }
        (a, upper)
    }

    /// GMRES on `(a, upper)` preconditioned by the LDL^T of its symmetric part, from `x = 0`.
    fn solve_by_symmetric_part(
        a: &SymmetricMatrix,
        upper: &[f64],
        b: &[f64],
        x: &mut [f64],
    ) -> GmresInfo {
        let mut s = SymmetricMatrix::default();
        symmetric_part_into(a, upper, &mut s);
        let mut ldlt = LdltSolver::analyse(&s, None, None, 1).unwrap();
        ldlt.factorize(&s).unwrap();
        gmres_right(
            |v, out| mul_nonsymmetric(a, upper, v, out),
            |v| ldlt.solve(&s, v, 2).map(|_| ()),
            b,
            x,
            &GmresOptions::default(),
        )
        .unwrap()
    }

    /// Preconditioned by the LDL^T of the symmetric part, GMRES solves the non-symmetric system
    /// to the tolerance in at most rank(N) + 1 iterations (here the skew part touches 3 rows and
    /// their band neighbours), and the solution satisfies the full system.
    #[test]
    fn symmetric_part_preconditioning_converges_in_few_iterations() {
        let n = 60;
        let (a, upper) = frictional_like(n, 3, 7);
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut x = vec![0.0; n];
        let info = solve_by_symmetric_part(&a, &upper, &b, &mut x);
        assert!(info.converged, "{info:?}");
        // the skew part lives in rows 0..3 and their band columns 0..6: rank <= 12
        assert!(info.iterations <= 13, "{info:?}");
        let mut ax = vec![0.0; n];
        mul_nonsymmetric(&a, &upper, &x, &mut ax);
        let r: f64 = ax
            .iter()
            .zip(&b)
            .map(|(p, q)| (p - q).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(r <= 1e-11 * norm(&b), "residual {r}");
        assert!((info.relative_residual - r / norm(&b)).abs() <= 1e-15);
    }

    /// A symmetric matrix (no slip anywhere) is solved in one iteration: the preconditioner is
    /// then the exact inverse.
    #[test]
    fn a_symmetric_tangent_takes_one_iteration() {
        let n = 40;
        let (a, _) = frictional_like(n, 0, 3);
        let upper = a.values.clone();
        let b = vec![1.0; n];
        let mut x = vec![0.0; n];
        let info = solve_by_symmetric_part(&a, &upper, &b, &mut x);
        assert_eq!(info.iterations, 1, "{info:?}");
        assert!(info.converged);
    }

    /// Without enough iterations GMRES says so (the caller then falls back to LU): an
    /// unpreconditioned strongly non-normal system with 2 iterations does not converge.
    #[test]
    fn too_few_iterations_are_reported_not_hidden() {
        let n = 30;
        let (a, upper) = frictional_like(n, 10, 11);
        let b = vec![1.0; n];
        let mut x = vec![0.0; n];
        let info = gmres_right(
            |v, out| mul_nonsymmetric(&a, &upper, v, out),
            |_| Ok(()),
            &b,
            &mut x,
            &GmresOptions {
                max_iterations: 2,
                relative_tolerance: 1e-12,
            },
        )
        .unwrap();
        assert_eq!(info.iterations, 2);
        assert!(!info.converged);
        assert!(info.relative_residual > 1e-6);
    }
}
