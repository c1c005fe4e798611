//! Symmetric positive definite solves with prescribed entries, on faer's sparse Cholesky, with
//! symmetric diagonal (Jacobi) scaling.
//!
//! Used by the surface fit (normal equations) and by the interior motion (Laplace). The scaling
//! matters for Hermite meshes: a derivative dof enters the element with its scale factor (an
//! element length), a cross derivative with its square, so unscaled columns differ by orders of
//! magnitude.
//!
//! The factorisation and the solve are sequential (`Par::Seq`, passed explicitly rather than
//! faer's process-wide default, which follows the ambient rayon pool): a mesh generated, fitted
//! or moved is then bitwise the same for any thread count.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{LltRef, factorize_symbolic_cholesky};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, Mat, Par, Side};

/// Why a constrained solve failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum SolveFailure {
    /// A free unknown with a zero (or negative) diagonal: nothing determines it.
    Unsupported {
        /// The unknown.
        index: usize,
    },
    /// The reduced matrix is not positive definite (the factorisation failed).
    NotPositiveDefinite,
}

/// Minimise `x^T A x / 2 - b^T x` with `x_i = fixed[i]` where `fixed[i]` is given, for several
/// right-hand sides at once (`rhs[c]`, one column each, the same fixed set): solves
/// `A_ff x_f = b_f - A_fp x_p`. `A` is given as (row, column, value) triplets of the *whole*
/// symmetric matrix (both triangles; duplicates are summed). Returns the full vectors.
pub(crate) fn solve_constrained(
    n: usize,
    triplets: &[(u32, u32, f64)],
    rhs: &[Vec<f64>],
    fixed: &[Option<f64>],
) -> Result<Vec<Vec<f64>>, SolveFailure> {
    let mut free_index = vec![usize::MAX; n];
    let mut free = Vec::new();
    for (i, f) in fixed.iter().enumerate() {
        if f.is_none() {
            free_index[i] = free.len();
            free.push(i);
        }
    }
    let nf = free.len();
    let mut out: Vec<Vec<f64>> = rhs
        .iter()
        .map(|_| (0..n).map(|i| fixed[i].unwrap_or(0.0)).collect())
        .collect();
    if nf == 0 {
        return Ok(out);
    }
    let mut diag = vec![0.0; nf];
    let mut b: Vec<Vec<f64>> = rhs
        .iter()
        .map(|r| free.iter().map(|&i| r[i]).collect())
        .collect();
    for &(i, j, v) in triplets {
        let (fi, fj) = (free_index[i as usize], free_index[j as usize]);
        match (fi != usize::MAX, fj != usize::MAX) {
            (true, true) if fi == fj => diag[fi] += v,
            (true, false) => {
                let xp = fixed[j as usize].unwrap_or(0.0);
                for bc in &mut b {
                    bc[fi] -= v * xp;
                }
            }
            _ => {}
        }
    }
    if let Some(k) = diag.iter().position(|&d| !(d > 0.0 && d.is_finite())) {
        return Err(SolveFailure::Unsupported { index: free[k] });
    }
    let scale: Vec<f64> = diag.iter().map(|d| 1.0 / d.sqrt()).collect();
    let entries: Vec<Triplet<usize, usize, f64>> = triplets
        .iter()
        .filter_map(|&(i, j, v)| {
            let (fi, fj) = (free_index[i as usize], free_index[j as usize]);
            (fi != usize::MAX && fj != usize::MAX)
                .then(|| Triplet::new(fi, fj, v * scale[fi] * scale[fj]))
        })
        .collect();
    let a = SparseColMat::<usize, f64>::try_new_from_triplets(nf, nf, &entries)
        .map_err(|_| SolveFailure::NotPositiveDefinite)?;
    let mut x = Mat::<f64>::from_fn(nf, b.len(), |i, c| b[c][i] * scale[i]);
    cholesky_solve_in_place(a.as_ref(), x.as_mut()).ok_or(SolveFailure::NotPositiveDefinite)?;
    for (c, o) in out.iter_mut().enumerate() {
        for (k, &i) in free.iter().enumerate() {
            let v = x[(k, c)] * scale[k];
            if !v.is_finite() {
                return Err(SolveFailure::NotPositiveDefinite);
            }
            o[i] = v;
        }
    }
    Ok(out)
}

/// `x = A^-1 x` for the symmetric positive definite `a` (both triangles stored; the lower one
/// is read): faer's sparse Cholesky with its AMD ordering, sequential. `None` when `a` is not
/// numerically positive definite or a workspace cannot be allocated.
fn cholesky_solve_in_place(
    a: faer::sparse::SparseColMatRef<'_, usize, f64>,
    mut x: faer::MatMut<'_, f64>,
) -> Option<()> {
    let par = Par::Seq;
    let symbolic = factorize_symbolic_cholesky(
        a.symbolic(),
        Side::Lower,
        Default::default(),
        Default::default(),
    )
    .ok()?;
    let mut values = Vec::new();
    values.try_reserve_exact(symbolic.len_val()).ok()?;
    values.resize(symbolic.len_val(), 0.0);
    let mut factor_mem =
        MemBuffer::try_new(symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default()))
            .ok()?;
    symbolic
        .factorize_numeric_llt(
            &mut values,
            a,
            Side::Lower,
            Default::default(),
            par,
            MemStack::new(&mut factor_mem),
            Default::default(),
        )
        .ok()?;
    let mut solve_mem =
        MemBuffer::try_new(symbolic.solve_in_place_scratch::<f64>(x.ncols(), par)).ok()?;
    LltRef::new(&symbolic, &values).solve_in_place_with_conj(
        Conj::No,
        x.as_mut(),
        par,
        MemStack::new(&mut solve_mem),
    );
    Some(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1D Laplacian `[-1 2 -1]` on 5 unknowns with both ends fixed: the solution is linear.
    #[test]
    fn a_fixed_end_laplacian_gives_the_linear_interpolant() {
        let n = 5;
        let mut t = Vec::new();
        for i in 0..n - 1 {
            let (a, b) = (i as u32, i as u32 + 1);
            // scale rows very differently: the Jacobi scaling must not change the answer
            let s = 10f64.powi(i as i32);
            t.extend([(a, a, s), (b, b, s), (a, b, -s), (b, a, -s)]);
        }
        let mut fixed = vec![None; n];
        fixed[0] = Some(1.0);
        fixed[n - 1] = Some(5.0);
        let x = solve_constrained(n, &t, &[vec![0.0; n]], &fixed).unwrap();
        // the graded springs make it non-uniform: check the equilibrium instead
        for i in 1..n - 1 {
            let (sl, sr) = (10f64.powi(i as i32 - 1), 10f64.powi(i as i32));
            let r = sl * (x[0][i] - x[0][i - 1]) - sr * (x[0][i + 1] - x[0][i]);
            assert!(r.abs() < 1e-9 * sr, "residual {r}");
        }
        assert_eq!((x[0][0], x[0][n - 1]), (1.0, 5.0));
    }

    #[test]
    fn an_unsupported_unknown_is_named() {
        let t = vec![(0u32, 0u32, 1.0)];
        let r = solve_constrained(2, &t, &[vec![0.0; 2]], &[None, None]);
        assert_eq!(r, Err(SolveFailure::Unsupported { index: 1 }));
    }
}
