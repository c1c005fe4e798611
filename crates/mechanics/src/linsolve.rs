//! Sparse symmetric matrices and the direct solver of the Newton systems.
//!
//! # Choice of factorisation
//!
//! The tangent of the penalty formulation is symmetric and (near stable equilibria) positive
//! definite; the mixed displacement-pressure tangent is a symmetric saddle-point matrix
//! `[[K, B^T], [B, 0]]` with a zero pressure block. Both are solved by a sparse `LDL^T`
//! factorisation of faer (0.24):
//!
//! * the ordering is chosen by the caller (`solver::node_block_ordering`: AMD on the mesh-node
//!   graph, each node's displacements before its pressure, so that no pressure is eliminated before
//!   the displacements it constrains); the symbolic analysis is computed once and reused by every
//!   Newton iteration and load step;
//! * the matrix is scaled symmetrically so that both blocks have pivots of order one, and tiny
//!   pivots are perturbed keeping their sign (static pivoting, as PARDISO does); pivot signs are
//!   not prescribed, since `K_uu` itself can be indefinite under pressure while the saddle point is
//!   not singular;
//! * iterative refinement against the scaled matrix removes the perturbation (relative residual
//!   1e-14).
//!
//! Non-symmetric tangents (consistent frictional slip) go to [`LuSolver`] (sparse LU).
//!
//! Measured alternatives on this machine (68k-dof u-p system, `../shared/crate-notes.md`): sparse LU
//! 58-85 s and 4.7 GB against 7-8 s and 0.85 GB for the regularised `LDL^T`; intranodal
//! Bunch-Kaufman produced NaN. `docs/mechanics.md` has the figures for mamma's own systems.

use crate::MechanicsError;
use faer::Par;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::{LdltError, LdltParams, LdltRegularization};
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Side, Spec};

/// A symmetric sparse matrix stored as its lower triangle in compressed sparse columns
/// (column `j` holds the rows `i >= j`, sorted).
#[derive(Clone, Debug, Default)]
pub struct SymmetricMatrix {
    /// Dimension.
    pub n: usize,
    /// Column pointers (length `n + 1`).
    pub col_ptr: Vec<usize>,
    /// Row indices.
    pub row_idx: Vec<usize>,
    /// Values.
    pub values: Vec<f64>,
}

impl SymmetricMatrix {
    /// Build the pattern from per-column sorted, deduplicated row lists (rows `>= j`).
    pub fn from_columns(columns: &[Vec<usize>]) -> Self {
        let n = columns.len();
        let mut col_ptr = Vec::with_capacity(n + 1);
        col_ptr.push(0);
        let mut row_idx = Vec::with_capacity(columns.iter().map(|c| c.len()).sum());
        for c in columns {
            row_idx.extend_from_slice(c);
            col_ptr.push(row_idx.len());
        }
        let nnz = row_idx.len();
        Self {
            n,
            col_ptr,
            row_idx,
            values: vec![0.0; nnz],
        }
    }

    /// Position in `values` of entry `(i, j)` (either order), if it is in the pattern.
    pub fn position(&self, i: usize, j: usize) -> Option<usize> {
        let (r, c) = if i >= j { (i, j) } else { (j, i) };
        let rows = &self.row_idx[self.col_ptr[c]..self.col_ptr[c + 1]];
        rows.binary_search(&r).ok().map(|p| self.col_ptr[c] + p)
    }

    /// Number of stored entries (lower triangle).
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// `y = A x` for the full symmetric matrix.
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        y.iter_mut().for_each(|v| *v = 0.0);
        for j in 0..self.n {
            for p in self.col_ptr[j]..self.col_ptr[j + 1] {
                let i = self.row_idx[p];
                let a = self.values[p];
                y[i] += a * x[j];
                if i != j {
                    y[j] += a * x[i];
                }
            }
        }
    }

    /// Diagonal entries.
    pub fn diagonal(&self) -> Vec<f64> {
        (0..self.n)
            .map(|j| {
                let p = self.col_ptr[j];
                if p < self.col_ptr[j + 1] && self.row_idx[p] == j {
                    self.values[p]
                } else {
                    0.0
                }
            })
            .collect()
    }

    fn faer_ref(&self) -> SparseColMatRef<'_, usize, f64> {
        let sym = SymbolicSparseColMatRef::new_checked(
            self.n,
            self.n,
            &self.col_ptr,
            None,
            &self.row_idx,
        );
        SparseColMatRef::new(sym, &self.values)
    }
}

/// Why a sparse factorisation or solve failed.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum LinearSolverError {
    /// A pivot was zero or non-finite even after the static regularisation (`LDL^T`), or no
    /// pivot could be found at an elimination step (LU): the matrix is singular there. `row` is
    /// the row of the matrix passed to the solver (the free-unknown index of the Newton system);
    /// [`crate::DofLayout::unknown_of_free`] names it.
    #[error("a zero pivot at row {row}: the matrix is singular")]
    ZeroPivot {
        /// Row of the matrix (free-unknown index) whose pivot vanished.
        row: usize,
    },
    /// The sparse LU found no pivot at elimination step `step` (its column ordering is faer's
    /// own, so the step is not mapped to a row).
    #[error("the matrix is structurally singular (no LU pivot at elimination step {step})")]
    StructurallySingular {
        /// Elimination step.
        step: usize,
    },
    /// The matrix holds NaN or infinite entries.
    #[error("non-finite matrix entries")]
    NonFiniteMatrix,
    /// The solve produced NaN or infinite values.
    #[error("the linear solve produced a non-finite result")]
    NonFiniteResult,
    /// A solve was requested before any factorisation.
    #[error("solve before factorisation")]
    NotFactored,
    /// A fill-reducing ordering is not a permutation of the rows.
    #[error("invalid ordering (not a permutation of 0..{rows})")]
    InvalidOrdering {
        /// Number of rows.
        rows: usize,
    },
    /// faer ran out of memory or overflowed its index type.
    #[error("{stage}: {source:?}")]
    Faer {
        /// Which stage failed.
        stage: SolverStage,
        /// faer's error.
        source: faer::sparse::FaerError,
    },
    /// METIS failed to bisect a graph of the nested-dissection ordering.
    #[error("METIS bisection failed ({0})")]
    Metis(MetisFailure),
}

/// A stage of the sparse solvers, for [`LinearSolverError::Faer`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolverStage {
    /// Symbolic `LDL^T` analysis.
    SymbolicCholesky,
    /// Symbolic LU analysis.
    SymbolicLu,
    /// Numeric LU factorisation.
    NumericLu,
    /// The approximate-minimum-degree ordering.
    Amd,
}

impl std::fmt::Display for SolverStage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            SolverStage::SymbolicCholesky => "symbolic LDLT analysis",
            SolverStage::SymbolicLu => "symbolic LU analysis",
            SolverStage::NumericLu => "numeric LU factorisation",
            SolverStage::Amd => "AMD ordering",
        })
    }
}

/// How a METIS call failed (the `metis` crate's error kinds).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MetisFailure {
    /// The input graph was rejected (METIS_ERROR_INPUT, or a malformed graph).
    Input,
    /// METIS ran out of memory.
    Memory,
    /// Any other METIS error.
    Other,
}

impl std::fmt::Display for MetisFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            MetisFailure::Input => "invalid input graph",
            MetisFailure::Memory => "out of memory",
            MetisFailure::Other => "METIS error",
        })
    }
}

/// Statistics of one factorisation and solve.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SolveInfo {
    /// Pivots replaced by the signed regularisation.
    pub regularised_pivots: usize,
    /// Iterative refinement steps taken.
    pub refinement_steps: usize,
    /// Final relative residual `|A x - b| / |b|`.
    pub relative_residual: f64,
}

/// Size and work of a sparse Cholesky-type factorisation (from its symbolic analysis).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FactorStatistics {
    /// Stored entries of `L` (the supernodal storage, diagonal blocks included).
    pub entries: usize,
    /// Supernodes (0 when faer chose the simplicial factorisation).
    pub supernodes: usize,
    /// Floating-point operations of one numeric factorisation: `sum_j c_j (c_j + 1)` over the
    /// columns of `L` (`c_j` entries below the diagonal: the rank-one updates, a multiply-add
    /// counted as two flops; `n^3 / 3` for a dense matrix).
    pub flops: f64,
}

impl FactorStatistics {
    /// The statistics of a symbolic factorisation.
    pub fn of(symbolic: &SymbolicCholesky<usize>) -> Self {
        let flops_of = |c: usize| (c * (c + 1)) as f64;
        match symbolic.raw() {
            SymbolicCholeskyRaw::Simplicial(l) => {
                let cp = l.col_ptr();
                let n = cp.len() - 1;
                Self {
                    entries: symbolic.len_val(),
                    supernodes: 0,
                    flops: (0..n).map(|j| flops_of(cp[j + 1] - cp[j] - 1)).sum(),
                }
            }
            SymbolicCholeskyRaw::Supernodal(l) => {
                let (begin, end, rows) = (
                    l.supernode_begin(),
                    l.supernode_end(),
                    l.col_ptr_for_row_idx(),
                );
                let mut flops = 0.0;
                for sn in 0..l.n_supernodes() {
                    let w = end[sn] - begin[sn];
                    let m = rows[sn + 1] - rows[sn];
                    flops += (0..w).map(|k| flops_of(w - 1 - k + m)).sum::<f64>();
                }
                Self {
                    entries: symbolic.len_val(),
                    supernodes: l.n_supernodes(),
                    flops,
                }
            }
        }
    }
}

/// The [`FactorStatistics`] of `a`'s factor under `ordering` (`ordering[k]` = the unknown
/// eliminated `k`-th) from a symbolic analysis alone, without allocating the factor.
pub fn symbolic_statistics(
    a: &SymmetricMatrix,
    ordering: &[usize],
) -> Result<FactorStatistics, MechanicsError> {
    let (fwd, inv) = permutation_pair(ordering, a.n)?;
    let symbolic = factorize_symbolic_cholesky(
        a.faer_ref().symbolic(),
        Side::Lower,
        SymmetricOrdering::Custom(faer::perm::PermRef::new_checked(&fwd, &inv, a.n)),
        CholeskySymbolicParams::default(),
    )
    .map_err(|source| LinearSolverError::Faer {
        stage: SolverStage::SymbolicCholesky,
        source,
    })?;
    Ok(FactorStatistics::of(&symbolic))
}

/// faer's parallelism for `threads` (0: the ambient rayon pool's size): sequential for one
/// thread, so that a one-thread pool gives the sequential answer bit for bit.
fn par_of(threads: usize) -> Par {
    let threads = if threads == 0 {
        rayon::current_num_threads()
    } else {
        threads
    };
    if threads <= 1 {
        Par::Seq
    } else {
        Par::rayon(threads)
    }
}

/// The numeric factorisation's and the solve's scratch memory for `par`.
fn workspaces(
    symbolic: &SymbolicCholesky<usize>,
    par: Par,
) -> Result<(MemBuffer, MemBuffer), MechanicsError> {
    let req =
        symbolic.factorize_numeric_ldlt_scratch::<f64>(par, Spec::<LdltParams, f64>::default());
    let factor_mem = MemBuffer::try_new(req).map_err(|_| MechanicsError::OutOfMemory {
        what: "LDLT workspace",
    })?;
    let sreq = symbolic.solve_in_place_scratch::<f64>(1, par);
    let solve_mem = MemBuffer::try_new(sreq).map_err(|_| MechanicsError::OutOfMemory {
        what: "LDLT solve workspace",
    })?;
    Ok((factor_mem, solve_mem))
}

/// An ordering and its inverse, checked to be a permutation of `0..n`.
fn permutation_pair(
    ordering: &[usize],
    n: usize,
) -> Result<(Vec<usize>, Vec<usize>), MechanicsError> {
    let mut inv = vec![usize::MAX; ordering.len()];
    for (k, &i) in ordering.iter().enumerate() {
        if i >= inv.len() || inv[i] != usize::MAX {
            return Err(LinearSolverError::InvalidOrdering { rows: n }.into());
        }
        inv[i] = k;
    }
    if ordering.len() != n {
        return Err(LinearSolverError::InvalidOrdering { rows: n }.into());
    }
    Ok((ordering.to_vec(), inv))
}

/// A pivot of the scaled `LDL^T` factorisation smaller in magnitude than this is regularised
/// (static pivoting, as PARDISO does; scaled units, where a nonsingular tangent's pivots are of
/// order one).
pub const REGULARISATION_EPSILON: f64 = 1e-13;

/// The value (with the pivot's sign) a regularised pivot takes; iterative refinement removes
/// the perturbation when the tangent is nonsingular.
pub const REGULARISATION_DELTA: f64 = 1e-8;

/// Sparse `LDL^T` with a reusable symbolic analysis.
pub struct LdltSolver {
    symbolic: SymbolicCholesky<usize>,
    scaled: SymmetricMatrix,
    scale: Vec<f64>,
    l_values: Vec<f64>,
    signs: Option<Vec<i8>>,
    par: Par,
    factor_mem: MemBuffer,
    solve_mem: MemBuffer,
    regularised_rows: Vec<usize>,
    factored: bool,
}

impl std::fmt::Debug for LdltSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LdltSolver")
            .field("n", &self.symbolic.nrows())
            .field("factor_entries", &self.l_values.len())
            .field("signed", &self.signs.is_some())
            .finish()
    }
}

impl LdltSolver {
    /// Symbolic analysis of the pattern of `a` with a fill-reducing ordering: `ordering` (a
    /// permutation, `ordering[k]` = the unknown eliminated `k`-th) or faer's AMD when `None`.
    /// `signs` (one per row: +1 for a displacement, -1 for a pressure) marks the rows whose
    /// scaling uses the Schur-complement estimate (saddle-point systems). `threads = 0` uses the
    /// ambient rayon pool, 1 is sequential.
    pub fn analyse(
        a: &SymmetricMatrix,
        signs: Option<Vec<i8>>,
        ordering: Option<Vec<usize>>,
        threads: usize,
    ) -> Result<Self, MechanicsError> {
        let (fwd, inv) = match ordering {
            Some(fwd) => permutation_pair(&fwd, a.n)?,
            None => (Vec::new(), Vec::new()),
        };
        let ord = if fwd.is_empty() {
            SymmetricOrdering::Amd
        } else {
            SymmetricOrdering::Custom(faer::perm::PermRef::new_checked(&fwd, &inv, a.n))
        };
        let symbolic = factorize_symbolic_cholesky(
            a.faer_ref().symbolic(),
            Side::Lower,
            ord,
            CholeskySymbolicParams::default(),
        )
        .map_err(|source| LinearSolverError::Faer {
            stage: SolverStage::SymbolicCholesky,
            source,
        })?;
        let par = par_of(threads);
        let (factor_mem, solve_mem) = workspaces(&symbolic, par)?;
        let mut l_values = Vec::new();
        l_values
            .try_reserve_exact(symbolic.len_val())
            .map_err(|_| MechanicsError::OutOfMemory {
                what: "LDLT factor",
            })?;
        l_values.resize(symbolic.len_val(), 0.0);
        Ok(Self {
            symbolic,
            scaled: a.clone(),
            scale: vec![1.0; a.n],
            l_values,
            signs,
            par,
            factor_mem,
            solve_mem,
            regularised_rows: Vec::new(),
            factored: false,
        })
    }

    /// Run the numeric factorisations and solves on `threads` (0: the ambient rayon pool, 1:
    /// sequential) from now on, e.g. once [`Self::statistics`] has shown the factor's size.
    pub fn set_threads(&mut self, threads: usize) -> Result<(), MechanicsError> {
        let par = par_of(threads);
        let (factor_mem, solve_mem) = workspaces(&self.symbolic, par)?;
        self.par = par;
        self.factor_mem = factor_mem;
        self.solve_mem = solve_mem;
        Ok(())
    }

    /// Threads the numeric factorisation and the solves run on (1: sequential).
    pub fn threads(&self) -> usize {
        self.par.degree()
    }

    /// The row of the matrix eliminated at step `k` of the factorisation (faer's ordering,
    /// the caller's fill-reducing ordering composed with its own post-ordering).
    fn original_row(&self, k: usize) -> usize {
        self.symbolic
            .perm()
            .map_or(k, |p| p.arrays().0.get(k).copied().unwrap_or(k))
    }

    /// Pivots of the last factorisation that the static regularisation replaced (magnitude
    /// below [`REGULARISATION_EPSILON`] in scaled units): 0 for a nonsingular tangent.
    pub fn regularised_pivots(&self) -> usize {
        self.regularised_rows.len()
    }

    /// Rows of the matrix (in the caller's numbering) whose pivots the last factorisation
    /// regularised, in elimination order.
    pub fn regularised_rows(&self) -> &[usize] {
        &self.regularised_rows
    }

    /// The pivots `D` of the factorisation in elimination order (scaled units), read from the
    /// factor's storage: the first entry of each column (simplicial) or the diagonal of each
    /// supernode's dense column-major block (supernodal).
    fn pivots(&self) -> Vec<f64> {
        match self.symbolic.raw() {
            SymbolicCholeskyRaw::Simplicial(l) => {
                let cp = l.col_ptr();
                (0..cp.len() - 1).map(|j| self.l_values[cp[j]]).collect()
            }
            SymbolicCholeskyRaw::Supernodal(l) => {
                let (begin, end, val) =
                    (l.supernode_begin(), l.supernode_end(), l.col_ptr_for_val());
                let mut d = Vec::with_capacity(self.scale.len());
                for s in 0..l.n_supernodes() {
                    let width = end[s] - begin[s];
                    let rows = (val[s + 1] - val[s]) / width;
                    d.extend((0..width).map(|k| self.l_values[val[s] + k * rows + k]));
                }
                d
            }
        }
    }

    /// Unstable directions of the last factorisation: its negative pivots beyond the rows marked
    /// negative at analysis (the pressures), `None` before a factorisation, when a pivot was
    /// regularised (the inertia is then not the matrix's) or when fewer pivots are negative than
    /// rows are marked.
    ///
    /// By Sylvester's law of inertia the pivots of `LDL^T` have the signs of the eigenvalues of
    /// the (scaled, congruent) matrix. For the saddle point `K = [A B^T; B -C]` with `m`
    /// pressures and `C` positive definite, the Haynsworth inertia additivity over the Schur
    /// complement of `-C` gives `n_-(K) = m + n_-(A + B^T C^-1 B)`; with `C = 0` and `B` of full
    /// rank, `n_-(K) = m + n_-(Z^T A Z)`, `Z` a basis of `ker B` (Gould 1985). Either way the count
    /// is the number of negative eigenvalues of the stiffness on the incompressible (or
    /// condensed) motions: 0 at a stable equilibrium, positive past a buckling or fold point.
    /// Without marked rows it is the number of negative eigenvalues of the matrix.
    pub fn unstable_directions(&self) -> Option<usize> {
        if !self.factored || !self.regularised_rows.is_empty() {
            return None;
        }
        let marked = self
            .signs
            .as_ref()
            .map_or(0, |s| s.iter().filter(|&&v| v < 0).count());
        let negative = self.pivots().iter().filter(|&&d| d < 0.0).count();
        negative.checked_sub(marked)
    }

    /// Number of stored entries of the factor.
    pub fn factor_len(&self) -> usize {
        self.l_values.len()
    }

    /// Size and flops of the factorisation.
    pub fn statistics(&self) -> FactorStatistics {
        FactorStatistics::of(&self.symbolic)
    }

    /// Numeric factorisation of `a` (same pattern as at analysis).
    ///
    /// The matrix is first scaled symmetrically, `D A D`: rows with a positive expected pivot by
    /// `1/sqrt(|a_ii|)`, pressure rows (expected negative pivot, zero diagonal) by
    /// `1/sqrt(sum_j a_ij^2 / a_jj)`, an estimate of the Schur complement's diagonal. Both blocks
    /// then have pivots of order one, so the regularisation (`delta = 1e-8`, `epsilon = 1e-13`
    /// in scaled units) is a small perturbation whatever the units of the unknowns.
    pub fn factorize(&mut self, a: &SymmetricMatrix) -> Result<(), MechanicsError> {
        let n = a.n;
        let diag = a.diagonal();
        let mut d = vec![1.0; n];
        let negative = |i: usize| self.signs.as_ref().is_some_and(|s| s[i] < 0);
        for i in 0..n {
            if !negative(i) && diag[i].abs() > 0.0 {
                d[i] = 1.0 / diag[i].abs().sqrt();
            }
        }
        if self.signs.is_some() {
            let mut schur = vec![0.0; n];
            for j in 0..n {
                for p in a.col_ptr[j]..a.col_ptr[j + 1] {
                    let i = a.row_idx[p];
                    let v = a.values[p];
                    if negative(i) && !negative(j) && diag[j] != 0.0 {
                        schur[i] += v * v / diag[j].abs();
                    } else if negative(j) && !negative(i) && diag[i] != 0.0 {
                        schur[j] += v * v / diag[i].abs();
                    }
                }
            }
            for i in 0..n {
                if negative(i) && schur[i] > 0.0 {
                    d[i] = 1.0 / schur[i].sqrt();
                }
            }
        }
        if d.iter().any(|v| !v.is_finite()) {
            return Err(LinearSolverError::NonFiniteMatrix.into());
        }
        for j in 0..n {
            for p in a.col_ptr[j]..a.col_ptr[j + 1] {
                self.scaled.values[p] = a.values[p] * d[a.row_idx[p]] * d[j];
            }
        }
        self.scale = d;
        // Static pivot perturbation (as PARDISO does): a pivot of magnitude below 1e-13 (scaled
        // units) keeps its sign and becomes 1e-8; iterative refinement removes the perturbation.
        // Pivot signs are not prescribed: with the node-block ordering a displacement pivot may
        // legitimately be negative (K_uu is indefinite under pressure) while the saddle-point
        // system is not singular.
        let reg = LdltRegularization {
            dynamic_regularization_signs: None,
            dynamic_regularization_delta: REGULARISATION_DELTA,
            dynamic_regularization_epsilon: REGULARISATION_EPSILON,
        };
        let stack = MemStack::new(&mut self.factor_mem);
        let r = self.symbolic.factorize_numeric_ldlt(
            &mut self.l_values,
            self.scaled.faer_ref(),
            Side::Lower,
            reg,
            self.par,
            stack,
            Spec::<LdltParams, f64>::default(),
        );
        match r {
            Ok(_) => {
                self.factored = true;
                // a regularised pivot is exactly +-delta (faer's count is not returned by the
                // high-level factorisation): read them back from the factor
                let pivots = self.pivots();
                self.regularised_rows = (0..pivots.len())
                    .filter(|&k| pivots[k].abs() == REGULARISATION_DELTA)
                    .map(|k| self.original_row(k))
                    .collect();
                Ok(())
            }
            Err(LdltError::ZeroPivot { index }) => {
                self.factored = false;
                self.regularised_rows.clear();
                // faer's simplicial factorisation reports the step one-based
                let simplicial = matches!(self.symbolic.raw(), SymbolicCholeskyRaw::Simplicial(_));
                let k = index.saturating_sub(simplicial as usize);
                Err(LinearSolverError::ZeroPivot {
                    row: self.original_row(k),
                }
                .into())
            }
        }
    }

    /// The symmetric scaling `D` (one entry per row) of the last factorisation: the factor is
    /// that of `D a D`.
    pub fn scale(&self) -> &[f64] {
        &self.scale
    }

    /// Apply the factorisation's inverse to `b` in place (`b <- D (D a D)^-1 D b`, no iterative
    /// refinement): a preconditioner application, exact but for the static regularisation of
    /// tiny pivots.
    pub fn apply_inverse(&mut self, b: &mut [f64]) -> Result<(), MechanicsError> {
        if !self.factored {
            return Err(LinearSolverError::NotFactored.into());
        }
        let n = b.len();
        b.iter_mut().zip(&self.scale).for_each(|(v, d)| *v *= d);
        let ldlt = faer::sparse::linalg::cholesky::LdltRef::new(&self.symbolic, &self.l_values);
        let stack = MemStack::new(&mut self.solve_mem);
        let m = MatMut::from_column_major_slice_mut(b, n, 1);
        ldlt.solve_in_place_with_conj(Conj::No, m, self.par, stack);
        b.iter_mut().zip(&self.scale).for_each(|(v, d)| *v *= d);
        if b.iter().any(|v| !v.is_finite()) {
            return Err(LinearSolverError::NonFiniteResult.into());
        }
        Ok(())
    }

    /// Solve `a x = b` in place (`b` becomes `x`): the scaled system `(D a D) y = D b` is solved
    /// with the factorisation and iterative refinement against `D a D` (up to `max_refinement`
    /// steps, stopping at relative residual 1e-14), then `x = D y`.
    pub fn solve(
        &mut self,
        _a: &SymmetricMatrix,
        b: &mut [f64],
        max_refinement: usize,
    ) -> Result<SolveInfo, MechanicsError> {
        if !self.factored {
            return Err(LinearSolverError::NotFactored.into());
        }
        let mut info = SolveInfo {
            regularised_pivots: self.regularised_rows.len(),
            ..Default::default()
        };
        let Self {
            symbolic,
            scaled,
            scale,
            l_values,
            par,
            solve_mem,
            ..
        } = self;
        scaled_refined_solve(
            scale,
            b,
            max_refinement,
            &mut info,
            |x, y| scaled.mul_vec(x, y),
            |x| {
                let n = x.len();
                let ldlt = faer::sparse::linalg::cholesky::LdltRef::new(symbolic, l_values);
                let stack = MemStack::new(solve_mem);
                let m = MatMut::from_column_major_slice_mut(x, n, 1);
                ldlt.solve_in_place_with_conj(Conj::No, m, *par, stack);
            },
        )?;
        Ok(info)
    }
}

/// Sparse LU for non-symmetric tangents (frictional slip with its consistent linearisation):
/// both triangles from the assembler (`matrix` lower, `upper` the transposed entries), symmetric
/// diagonal scaling, faer's sparse LU (COLAMD ordering, partial pivoting) with the symbolic
/// analysis reused, and iterative refinement. About 7-10x slower than LDL^T with 5x its memory
/// on large u-p systems (crate notes), so it is used only when a contribution is non-symmetric.
/// Sequential (`Par::Seq`, passed to faer explicitly): the same answer for any thread count.
pub struct LuSolver {
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    /// For each full entry: index into the lower values, and whether it comes from `upper`.
    src: Vec<(usize, bool)>,
    values: Vec<f64>,
    scale: Vec<f64>,
    symbolic: faer::sparse::linalg::lu::SymbolicLu<usize>,
    /// The numeric factors, once [`LuSolver::factorize`] has succeeded.
    lu: Option<faer::sparse::linalg::lu::NumericLu<usize, f64>>,
}

impl std::fmt::Debug for LuSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LuSolver")
            .field("n", &self.n)
            .field("nnz", &self.values.len())
            .finish()
    }
}

impl LuSolver {
    /// Symbolic analysis of the full pattern of `a` (lower triangle given).
    pub fn analyse(a: &SymmetricMatrix) -> Result<Self, MechanicsError> {
        let n = a.n;
        let mut trip: Vec<(usize, usize, usize, bool)> = Vec::with_capacity(2 * a.nnz());
        for j in 0..n {
            for p in a.col_ptr[j]..a.col_ptr[j + 1] {
                let i = a.row_idx[p];
                trip.push((j, i, p, false));
                if i != j {
                    trip.push((i, j, p, true));
                }
            }
        }
        trip.sort_unstable_by_key(|t| (t.0, t.1));
        let mut col_ptr = vec![0usize; n + 1];
        let mut row_idx = Vec::with_capacity(trip.len());
        let mut src = Vec::with_capacity(trip.len());
        for &(c, r, p, u) in &trip {
            col_ptr[c + 1] += 1;
            row_idx.push(r);
            src.push((p, u));
        }
        for j in 0..n {
            col_ptr[j + 1] += col_ptr[j];
        }
        let sym = SymbolicSparseColMatRef::new_checked(n, n, &col_ptr, None, &row_idx);
        let symbolic = faer::sparse::linalg::lu::factorize_symbolic_lu(sym, Default::default())
            .map_err(|source| LinearSolverError::Faer {
                stage: SolverStage::SymbolicLu,
                source,
            })?;
        let nnz = row_idx.len();
        Ok(Self {
            n,
            col_ptr,
            row_idx,
            src,
            values: vec![0.0; nnz],
            scale: vec![1.0; n],
            symbolic,
            lu: None,
        })
    }

    /// Numeric factorisation of the matrix given by `a` (lower) and `upper` (transposed
    /// entries).
    pub fn factorize(&mut self, a: &SymmetricMatrix, upper: &[f64]) -> Result<(), MechanicsError> {
        let diag = a.diagonal();
        self.scale = diag
            .iter()
            .map(|d| {
                if d.abs() > 0.0 {
                    1.0 / d.abs().sqrt()
                } else {
                    1.0
                }
            })
            .collect();
        for j in 0..self.n {
            for q in self.col_ptr[j]..self.col_ptr[j + 1] {
                let i = self.row_idx[q];
                let (p, u) = self.src[q];
                let v = if u { upper[p] } else { a.values[p] };
                self.values[q] = v * self.scale[i] * self.scale[j];
            }
        }
        if self.values.iter().any(|v| !v.is_finite()) {
            return Err(LinearSolverError::NonFiniteMatrix.into());
        }
        let sym = SymbolicSparseColMatRef::new_checked(
            self.n,
            self.n,
            &self.col_ptr,
            None,
            &self.row_idx,
        );
        let mat = SparseColMatRef::new(sym, &self.values);
        let mut lu = self.lu.take().unwrap_or_default();
        let mut mem = MemBuffer::try_new(
            self.symbolic
                .factorize_numeric_lu_scratch::<f64>(Par::Seq, Default::default()),
        )
        .map_err(|_| MechanicsError::OutOfMemory {
            what: "LU workspace",
        })?;
        self.symbolic
            .factorize_numeric_lu(
                &mut lu,
                mat,
                Par::Seq,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .map_err(|e| lu_error(e, SolverStage::NumericLu))?;
        self.lu = Some(lu);
        Ok(())
    }

    fn mul(&self, x: &[f64], y: &mut [f64]) {
        y.iter_mut().for_each(|v| *v = 0.0);
        for j in 0..self.n {
            for q in self.col_ptr[j]..self.col_ptr[j + 1] {
                y[self.row_idx[q]] += self.values[q] * x[j];
            }
        }
    }

    /// Solve in place with iterative refinement (as [`LdltSolver::solve`]).
    pub fn solve(
        &mut self,
        b: &mut [f64],
        max_refinement: usize,
    ) -> Result<SolveInfo, MechanicsError> {
        let Some(numeric) = self.lu.as_ref() else {
            return Err(LinearSolverError::NotFactored.into());
        };
        let lu = faer::sparse::linalg::lu::LuRef::new_unchecked(&self.symbolic, numeric);
        let mut mem = MemBuffer::try_new(self.symbolic.solve_in_place_scratch::<f64>(1, Par::Seq))
            .map_err(|_| MechanicsError::OutOfMemory {
                what: "LU solve workspace",
            })?;
        let mut info = SolveInfo::default();
        let n = self.n;
        scaled_refined_solve(
            &self.scale,
            b,
            max_refinement,
            &mut info,
            |x, y| self.mul(x, y),
            |x| {
                lu.solve_in_place_with_conj(
                    Conj::No,
                    MatMut::from_column_major_slice_mut(x, n, 1),
                    Par::Seq,
                    MemStack::new(&mut mem),
                )
            },
        )?;
        Ok(info)
    }
}

/// The scaled solve with iterative refinement shared by [`LdltSolver`] and [`LuSolver`]: with
/// `A_s = D A D` (`D = diag(scale)`), `b <- D b`, `y = A_s^-1 b` by `inverse`, then up to
/// `max_refinement` refinement steps `y += A_s^-1 (b - A_s y)` (`mul`: `out = A_s x`), stopping
/// at a relative residual of 1e-14; finally `b <- D y`. Fills `info.relative_residual` and
/// `info.refinement_steps`; a non-finite residual is an error.
fn scaled_refined_solve(
    scale: &[f64],
    b: &mut [f64],
    max_refinement: usize,
    info: &mut SolveInfo,
    mul: impl Fn(&[f64], &mut [f64]),
    mut inverse: impl FnMut(&mut [f64]),
) -> Result<(), MechanicsError> {
    let n = b.len();
    for i in 0..n {
        b[i] *= scale[i];
    }
    let bnorm = norm(b).max(f64::MIN_POSITIVE);
    let rhs = b.to_vec();
    inverse(b);
    let mut r = vec![0.0; n];
    for step in 0..=max_refinement {
        mul(b, &mut r);
        for i in 0..n {
            r[i] = rhs[i] - r[i];
        }
        info.relative_residual = norm(&r) / bnorm;
        info.refinement_steps = step;
        if info.relative_residual < 1e-14 || step == max_refinement {
            break;
        }
        inverse(&mut r);
        for i in 0..n {
            b[i] += r[i];
        }
    }
    for i in 0..n {
        b[i] *= scale[i];
    }
    if !info.relative_residual.is_finite() {
        return Err(LinearSolverError::NonFiniteResult.into());
    }
    Ok(())
}

/// A faer LU error as a [`LinearSolverError`].
fn lu_error(e: faer::sparse::linalg::LuError, stage: SolverStage) -> MechanicsError {
    match e {
        faer::sparse::linalg::LuError::SymbolicSingular { index } => {
            LinearSolverError::StructurallySingular { step: index }.into()
        }
        faer::sparse::linalg::LuError::Generic(source) => {
            LinearSolverError::Faer { stage, source }.into()
        }
    }
}

/// Approximate-minimum-degree ordering of a graph given by its adjacency lists (faer's AMD);
/// returns `order[k]` = the vertex eliminated `k`-th.
pub fn amd_order(adjacency: &[Vec<usize>]) -> Result<Vec<usize>, MechanicsError> {
    use faer::sparse::linalg::amd;
    let n = adjacency.len();
    let mut col_ptr = Vec::with_capacity(n + 1);
    let mut row_idx = Vec::new();
    col_ptr.push(0usize);
    for (j, adj) in adjacency.iter().enumerate() {
        let mut rows: Vec<usize> = adj.iter().copied().filter(|&i| i <= j).collect();
        rows.push(j);
        rows.sort_unstable();
        rows.dedup();
        row_idx.extend(rows);
        col_ptr.push(row_idx.len());
    }
    let sym = SymbolicSparseColMatRef::new_checked(n, n, &col_ptr, None, &row_idx);
    let mut perm = vec![0usize; n];
    let mut perm_inv = vec![0usize; n];
    let req = amd::order_scratch::<usize>(n, row_idx.len());
    let mut mem = MemBuffer::try_new(req).map_err(|_| MechanicsError::OutOfMemory {
        what: "AMD workspace",
    })?;
    amd::order(
        &mut perm,
        &mut perm_inv,
        sym,
        amd::Control::default(),
        MemStack::new(&mut mem),
    )
    .map_err(|source| LinearSolverError::Faer {
        stage: SolverStage::Amd,
        source,
    })?;
    Ok(perm)
}

/// Geometric nested dissection ([`crate::ordering::geometric_nested_dissection`]).
pub fn nested_dissection_order(
    adjacency: &[Vec<usize>],
    coords: &[[f64; 3]],
    leaf: usize,
) -> Result<Vec<usize>, MechanicsError> {
    crate::ordering::geometric_nested_dissection(adjacency, coords, leaf)
}

/// Euclidean norm.
pub fn norm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A symmetric matrix from its dense lower triangle (entries with `|a| > 0` stored).
    fn sparse_of(dense: &[Vec<f64>]) -> SymmetricMatrix {
        let n = dense.len();
        let cols: Vec<Vec<usize>> = (0..n)
            .map(|j| (j..n).filter(|&i| i == j || dense[i][j] != 0.0).collect())
            .collect();
        let mut a = SymmetricMatrix::from_columns(&cols);
        for (j, rows) in cols.iter().enumerate() {
            for &i in rows {
                let p = a.position(i, j).unwrap();
                a.values[p] = dense[i][j];
            }
        }
        a
    }

    /// A singular tangent is reported, not hidden by the static regularisation: the rows whose
    /// pivots were regularised are named in the caller's numbering, through faer's ordering,
    /// for the simplicial and the supernodal factor.
    #[test]
    fn regularised_pivots_name_the_singular_rows() {
        // simplicial: a diagonal matrix with one zero, and a pure Neumann 1D Laplacian (rank n-1,
        // null vector of ones: exactly one pivot vanishes, up to rounding)
        let mut diag = vec![vec![0.0; 6]; 6];
        for (i, row) in diag.iter_mut().enumerate() {
            row[i] = if i == 4 { 0.0 } else { 1.0 + i as f64 };
        }
        let a = sparse_of(&diag);
        let mut s = LdltSolver::analyse(&a, None, None, 1).unwrap();
        s.factorize(&a).unwrap();
        assert_eq!(s.regularised_rows(), &[4]);
        let n = 30;
        let mut lap = vec![vec![0.0; n]; n];
        for i in 0..n {
            lap[i][i] = if i == 0 || i == n - 1 { 1.0 } else { 2.0 };
            if i + 1 < n {
                lap[i + 1][i] = -1.0;
            }
        }
        let a = sparse_of(&lap);
        let mut s = LdltSolver::analyse(&a, None, None, 1).unwrap();
        s.factorize(&a).unwrap();
        assert_eq!(s.regularised_pivots(), 1, "{:?}", s.regularised_rows());
        // the same Laplacian with a Dirichlet end is nonsingular: nothing regularised
        lap[0][0] = 2.0;
        let a = sparse_of(&lap);
        let mut s = LdltSolver::analyse(&a, None, None, 1).unwrap();
        s.factorize(&a).unwrap();
        assert_eq!(s.regularised_pivots(), 0);
        // supernodal: a dense SPD matrix (B B^T + n I) with row and column 37 removed
        let (n, r) = (120, 37);
        let b: Vec<Vec<f64>> = (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| ((i * 7 + j * 13) % 17) as f64 / 17.0 - 0.5)
                    .collect()
            })
            .collect();
        let mut dense = vec![vec![0.0; n]; n];
        for i in 0..n {
            for j in 0..=i {
                let v: f64 = (0..n).map(|k| b[i][k] * b[j][k]).sum();
                dense[i][j] = if i == r || j == r { 0.0 } else { v }
                    + if i == j && i != r { n as f64 } else { 0.0 };
            }
        }
        let a = sparse_of(&dense);
        let mut s = LdltSolver::analyse(&a, None, None, 1).unwrap();
        assert!(
            s.statistics().supernodes > 0,
            "expected a supernodal factor"
        );
        s.factorize(&a).unwrap();
        assert_eq!(s.regularised_rows(), &[r]);
    }

    /// 1D Laplacian (SPD) and a small saddle point system.
    #[test]
    fn ldlt_solves_spd_and_saddle_point_systems() {
        // SPD: tridiagonal 2, -1
        let n = 50;
        let cols: Vec<Vec<usize>> = (0..n)
            .map(|j| if j + 1 < n { vec![j, j + 1] } else { vec![j] })
            .collect();
        let mut a = SymmetricMatrix::from_columns(&cols);
        for j in 0..n {
            let p = a.position(j, j).unwrap();
            a.values[p] = 2.0;
            if j + 1 < n {
                let p = a.position(j + 1, j).unwrap();
                a.values[p] = -1.0;
            }
        }
        let mut s = LdltSolver::analyse(&a, None, None, 1).unwrap();
        s.factorize(&a).unwrap();
        let x0: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        let mut b = vec![0.0; n];
        a.mul_vec(&x0, &mut b);
        let info = s.solve(&a, &mut b, 2).unwrap();
        let err: f64 = b
            .iter()
            .zip(&x0)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-12 && info.relative_residual < 1e-13);

        // saddle point [[K, B^T], [B, 0]] with K = diag(1..4), B = [1 1 0 0; 0 0 1 1]
        let cols = vec![
            vec![0, 4],
            vec![1, 4],
            vec![2, 5],
            vec![3, 5],
            vec![4],
            vec![5],
        ];
        let mut a = SymmetricMatrix::from_columns(&cols);
        for j in 0..4 {
            let p = a.position(j, j).unwrap();
            a.values[p] = (j + 1) as f64;
        }
        for (i, j) in [(4, 0), (4, 1), (5, 2), (5, 3)] {
            let p = a.position(i, j).unwrap();
            a.values[p] = 1.0;
        }
        let signs = vec![1, 1, 1, 1, -1, -1];
        // pressure after the displacements it constrains
        let mut s = LdltSolver::analyse(&a, Some(signs), Some(vec![0, 1, 4, 2, 3, 5]), 1).unwrap();
        s.factorize(&a).unwrap();
        let x0 = [0.3, -0.2, 0.5, 1.0, 2.0, -1.0];
        let mut b = vec![0.0; 6];
        a.mul_vec(&x0, &mut b);
        let info = s.solve(&a, &mut b, 5).unwrap();
        let err: f64 = b
            .iter()
            .zip(&x0)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-12, "{err} {info:?}");
    }
}
