//! The inertia of the `LDL^T` factorisation as a stability indicator
//! (`LdltSolver::unstable_directions`, `StepReport::unstable_directions`): checked against dense
//! eigensolves of saddle-point matrices.
use mamma_hermite::{BoxSpec, ElementKind};
use mamma_material::NeoHookean;
use mamma_mechanics::dofs::CONSTRAINED;
use mamma_mechanics::linsolve::{LdltSolver, SymmetricMatrix};
use mamma_mechanics::*;
use nalgebra::{DMatrix, SymmetricEigen};
use rand::{Rng, SeedableRng};

use crate::common;

/// The lower triangle of a dense symmetric matrix, every entry stored.
fn sparse_of(k: &DMatrix<f64>) -> SymmetricMatrix {
    let n = k.nrows();
    let columns: Vec<Vec<usize>> = (0..n).map(|j| (j..n).collect()).collect();
    let mut a = SymmetricMatrix::from_columns(&columns);
    for j in 0..n {
        for i in j..n {
            let p = a.position(i, j).expect("dense pattern");
            a.values[p] = k[(i, j)];
        }
    }
    a
}

fn negative_eigenvalues(k: &DMatrix<f64>) -> usize {
    SymmetricEigen::new(k.clone())
        .eigenvalues
        .iter()
        .filter(|&&l| l < 0.0)
        .count()
}

/// An orthonormal basis of `ker B` (`B` of full row rank): the right singular vectors of `B`
/// padded square with zero rows, of its zero singular values.
fn kernel_basis(b: &DMatrix<f64>) -> DMatrix<f64> {
    let (m, nu) = b.shape();
    let mut padded = DMatrix::zeros(nu, nu);
    padded.view_mut((0, 0), (m, nu)).copy_from(b);
    let svd: nalgebra::SVD<f64, nalgebra::Dyn, nalgebra::Dyn> =
        nalgebra::SVD::new(padded, false, true);
    let vt = svd.v_t.expect("v^T");
    let mut order: Vec<usize> = (0..nu).collect();
    order.sort_by(|&x, &y| svd.singular_values[y].total_cmp(&svd.singular_values[x]));
    DMatrix::from_fn(nu, nu - m, |i, j| vt[(order[m + j], i)])
}

/// `K = [A B^T; B 0]` with `A = Q diag(d) Q^T` (`negative` of the `d` negative), `B` random of
/// full rank, and its count of negative eigenvalues of `A` on `ker B` (dense).
fn saddle(
    rng: &mut rand_chacha::ChaCha8Rng,
    nu: usize,
    m: usize,
    negative: usize,
) -> (DMatrix<f64>, usize) {
    let g = DMatrix::from_fn(nu, nu, |_, _| rng.random_range(-1.0..1.0));
    let q = g.qr().q();
    let d = DMatrix::from_diagonal(&nalgebra::DVector::from_fn(nu, |i, _| {
        let s = rng.random_range(0.5..2.0);
        if i < negative { -s } else { s }
    }));
    let a = &q * d * q.transpose();
    let b = DMatrix::from_fn(m, nu, |_, _| rng.random_range(-1.0..1.0));
    let mut k = DMatrix::zeros(nu + m, nu + m);
    k.view_mut((0, 0), (nu, nu)).copy_from(&a);
    k.view_mut((nu, 0), (m, nu)).copy_from(&b);
    k.view_mut((0, nu), (nu, m)).copy_from(&b.transpose());
    let z = kernel_basis(&b);
    let reduced = z.transpose() * a * z;
    (k, negative_eigenvalues(&reduced))
}

#[test]
fn unstable_directions_count_the_negative_eigenvalues_on_the_constraint() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
    let (nu, m) = (24, 7);
    for negative in [0, 1, 3, 6] {
        for _ in 0..5 {
            let (k, reduced_negative) = saddle(&mut rng, nu, m, negative);
            let a = sparse_of(&k);
            let signs: Vec<i8> = (0..nu + m).map(|i| if i < nu { 1 } else { -1 }).collect();
            let order: Vec<usize> = (0..nu + m).collect();
            let mut ldlt = LdltSolver::analyse(&a, Some(signs), Some(order), 1).unwrap();
            ldlt.factorize(&a).unwrap();
            // Gould 1985: In(K) = In(Z^T A Z) + (m, m, 0)
            assert_eq!(negative_eigenvalues(&k), reduced_negative + m);
            assert_eq!(ldlt.unstable_directions(), Some(reduced_negative));
        }
    }
}

/// The analytic block (37.5 %, symmetry planes, free faces `y_max` and `z_max`) on `n`
/// elements per direction, neo-Hookean `c1 = 426 Pa`.
fn block_problem(n: usize, kind: ElementKind, inc: Incompressibility) -> Problem {
    block_problem_with(n, kind, inc, SolverSettings::default())
}

fn block_problem_with(
    n: usize,
    kind: ElementKind,
    inc: Incompressibility,
    settings: SolverSettings,
) -> Problem {
    let mesh = BoxSpec::seed_block([n; 3]).build(kind).unwrap();
    Problem::new(
        mesh,
        Box::new(NeoHookean::new(426.0).unwrap()),
        inc,
        common::block_conditions(),
        None,
        vec![],
        settings,
    )
    .unwrap()
}

/// The full dense form of a symmetric matrix stored by its lower triangle.
fn dense_of(a: &SymmetricMatrix) -> DMatrix<f64> {
    let mut k = DMatrix::zeros(a.n, a.n);
    for j in 0..a.n {
        for p in a.col_ptr[j]..a.col_ptr[j + 1] {
            k[(a.row_idx[p], j)] = a.values[p];
            k[(j, a.row_idx[p])] = a.values[p];
        }
    }
    k
}

/// The rows of the free displacement and of the free pressure unknowns in the solver's
/// numbering.
fn free_rows(l: &DofLayout) -> (Vec<usize>, Vec<usize>) {
    let (mut urows, mut prows) = (vec![], vec![]);
    for (i, &f) in l.free_index.iter().enumerate() {
        if f != CONSTRAINED {
            if i < l.n_u { &mut urows } else { &mut prows }.push(f as usize);
        }
    }
    (urows, prows)
}

/// The analytic block's tangent at its last factorisation, eigen-decomposed densely.
fn block_check(n: usize, kind: ElementKind) -> (Option<usize>, usize) {
    let problem = block_problem(n, kind, Incompressibility::Mixed);
    let mut solver = Solver::new(&problem, vec![]).unwrap();
    let sol = solver.solve(&mut |_| {}).unwrap();
    let reported = sol.report.steps.last().unwrap().unstable_directions;
    let k = dense_of(&solver.assembler().matrix);
    let pressures = free_rows(&solver.assembler().layout).1.len();
    let mut ev: Vec<f64> = SymmetricEigen::new(k).eigenvalues.iter().copied().collect();
    ev.sort_by(f64::total_cmp);
    let negative = ev.iter().filter(|&&l| l < 0.0).count();
    println!(
        "{n:?} {kind:?}: reported {reported:?}, dense {negative} negative of {} ({pressures} pressures); lowest {:?}",
        ev.len(),
        &ev[..ev.len().min(pressures + 4)]
    );
    (reported, negative - pressures)
}

#[test]
fn the_block_tangent_inertia_matches_a_dense_eigensolve() {
    for (n, kind) in [
        (1, ElementKind::Hermite),
        (2, ElementKind::Hermite),
        (2, ElementKind::Lagrange),
    ] {
        let (reported, dense) = block_check(n, kind);
        assert_eq!(reported, Some(dense), "{n:?} {kind:?}");
    }
}

/// The analytic block solved with `inc` on `n` Hermite elements per direction:
/// the unstable directions per step and the plate reaction.
fn solved_block(n: usize, inc: Incompressibility) -> (Vec<Option<usize>>, f64) {
    let problem = block_problem(n, ElementKind::Hermite, inc);
    let mut solver = Solver::new(&problem, vec![]).unwrap();
    let sol = solver.solve(&mut |_| {}).unwrap();
    let force = solver.reactions(&sol.residual)[3][0];
    let steps = sol.report.steps.iter().map(|s| s.unstable_directions);
    (steps.collect(), force)
}

#[test]
fn the_mixed_hermite_block_is_a_saddle_and_a_bulk_penalty_makes_it_a_minimum() {
    // docs/mechanics.md, "Stability of the equilibrium": the same exact answer, but the pure
    // mixed form has negative directions at the last step (2 at n = 1, 6 at n = 2)
    for (n, expected) in [(1, 2), (2, 6)] {
        let (mixed, f_mixed) = solved_block(n, Incompressibility::Mixed);
        let stabilised = Incompressibility::StabilisedMixed { kappa_over_mu: 1.0 };
        let (stable, f_stable) = solved_block(n, stabilised);
        assert_eq!(mixed.last(), Some(&Some(expected)), "n = {n}: {mixed:?}");
        assert!(stable.iter().all(|&u| u == Some(0)), "n = {n}: {stable:?}");
        assert!(
            ((f_mixed - f_stable) / f_mixed).abs() < 1e-9,
            "{f_mixed} {f_stable}"
        );
    }
}

#[test]
fn the_negative_modes_of_the_mixed_hermite_block_lie_on_its_free_y_face() {
    let problem = block_problem(1, ElementKind::Hermite, Incompressibility::Mixed);
    let mut solver = Solver::new(&problem, vec![]).unwrap();
    solver.solve(&mut |_| {}).unwrap();
    let k = dense_of(&solver.assembler().matrix);
    let l = &solver.assembler().layout;
    let (urows, prows) = free_rows(l);
    let (nu, m) = (urows.len(), prows.len());
    // the displacement rows scaled to a unit diagonal, so that the modes compare across the
    // node values and the derivatives
    let s: Vec<f64> = urows
        .iter()
        .map(|&r| 1.0 / k[(r, r)].abs().sqrt())
        .collect();
    let am = DMatrix::from_fn(nu, nu, |i, j| k[(urows[i], urows[j])] * s[i] * s[j]);
    let bm = DMatrix::from_fn(m, nu, |i, j| k[(prows[i], urows[j])] * s[j]);
    let z = kernel_basis(&bm);
    let reduced = SymmetricEigen::new(z.transpose() * &am * &z);
    let negative: Vec<usize> = (0..nu - m)
        .filter(|&i| reduced.eigenvalues[i] < 0.0)
        .collect();
    assert_eq!(negative.len(), 2, "{:?}", reduced.eigenvalues);
    let positions = problem.mesh.node_positions();
    let y_max = positions.iter().map(|x| x.y).fold(f64::MIN, f64::max);
    for &mode in &negative {
        let v = &z * reduced.eigenvectors.column(mode);
        let on_face: f64 = (0..nu)
            .filter(|&i| {
                let node = l
                    .unknown_of_free(&problem.mesh, urows[i])
                    .unwrap()
                    .node(&problem.mesh);
                (positions[node].y - y_max).abs() < 1e-12
            })
            .map(|i| v[i] * v[i])
            .sum();
        // unit eigenvector: the share of the mode on the y_max face's nodes
        assert!(on_face > 0.9, "mode {mode}: {on_face:.3} on y_max");
    }
}

/// The guard of `SolverSettings::stability_cutbacks` on a path that is unstable by itself: the
/// mixed Hermite block gains 2 directions that no step size avoids, so the solve spends its
/// whole budget of cut-backs (each for `StabilityLost`), then accepts the gain, and the answer
/// is that of the unguarded solve; the guard never halves below `min_step`.
#[test]
fn the_stability_guard_spends_its_budget_on_an_unavoidable_gain_and_keeps_the_answer() {
    let solve = |cutbacks: usize, load_steps: usize, min_step: f64| {
        let settings = SolverSettings {
            stability_cutbacks: cutbacks,
            load_steps,
            min_step,
            ..Default::default()
        };
        let problem =
            block_problem_with(1, ElementKind::Hermite, Incompressibility::Mixed, settings);
        let mut solver = Solver::new(&problem, vec![]).unwrap();
        let mut causes = vec![];
        let sol = solver
            .solve(&mut |e| {
                if let SolverEvent::CutBack { cause, .. } = e {
                    causes.push(matches!(
                        cause,
                        MechanicsError::StabilityLost {
                            before: 0,
                            after: 2,
                            ..
                        }
                    ));
                }
            })
            .unwrap();
        // every step converges: nothing to release the guard
        assert_eq!(sol.report.stability_guard_released, None);
        let force = solver.reactions(&sol.residual)[3][0];
        let last = sol.report.steps.last().unwrap().unstable_directions;
        (sol.report.cutbacks, causes, force, last)
    };
    let (none, _, f0, last0) = solve(0, 4, 1e-4);
    assert_eq!((none, last0), (0, Some(2)));
    for budget in [1, 3] {
        let (cutbacks, causes, f, last) = solve(budget, 4, 1e-4);
        println!("budget {budget}: {cutbacks} cut-backs, force {f} (unguarded {f0})");
        assert_eq!(cutbacks, budget);
        assert!(causes.iter().all(|&c| c), "{causes:?}");
        assert_eq!(last, Some(2));
        assert!(((f - f0) / f0).abs() < 1e-9, "{f} {f0}");
    }
    // one load step: halving it would go below min_step = 0.6, so the gain is accepted
    let (cutbacks, _, f, last) = solve(3, 1, 0.6);
    assert_eq!((cutbacks, last), (0, Some(2)));
    assert!(((f - f0) / f0).abs() < 1e-9, "{f} {f0}");
}
