//! Interior motion: the displacement of some dofs (a fitted boundary) extended into the mesh by
//! a Laplace solve, so that interior nodes follow the boundary.
//!
//! Each displacement component `u_c` minimises `int_Omega |grad u_c|^2 dX` over the reference
//! (template) geometry, with the prescribed dofs as Dirichlet data (per component: a symmetry
//! plane fixes only its normal component). For the Hermite element every dof (values and
//! derivatives) is an unknown of the same quadratic form, so the extension is C1 where the mesh
//! is. The mesh quality is checked afterwards by the caller (Jacobian).

use crate::MAX_FUNCTIONS;
use crate::mesh::Mesh;
use crate::quadrature::VolumeQuadrature;
use crate::sparse::{SolveFailure, solve_constrained};
use nalgebra::Vector3;
use rayon::prelude::*;

/// Gauss points per direction of the Laplace stiffness (exact enough for the tricubic map).
const LAPLACE_GAUSS: usize = 4;

/// The scalar Laplace stiffness `K_ij = int grad N_i . grad N_j dX` of the mesh's dofs, as
/// (row, column, value) triplets of both triangles, element by element in element order (the
/// elements in parallel when `parallel`; the triplets are the same either way).
pub(crate) fn laplace_triplets(mesh: &Mesh, parallel: bool) -> Vec<(u32, u32, f64)> {
    let q = VolumeQuadrature::gauss(LAPLACE_GAUSS).expect("a valid Gauss order");
    let element = |e: usize| element_laplace_triplets(mesh, &q, e);
    let per_element: Vec<Vec<(u32, u32, f64)>> = if parallel {
        (0..mesh.n_elements())
            .into_par_iter()
            .map(element)
            .collect()
    } else {
        (0..mesh.n_elements()).map(element).collect()
    };
    per_element.concat()
}

/// The triplets of element `e`'s Laplace stiffness (`nf^2`, both triangles; the lower triangle
/// computed, the upper mirrored).
fn element_laplace_triplets(mesh: &Mesh, q: &VolumeQuadrature, e: usize) -> Vec<(u32, u32, f64)> {
    let nf = mesh.n_element_functions();
    let mut v = [0.0; MAX_FUNCTIONS];
    let mut g = [[0.0; 3]; MAX_FUNCTIONS];
    let mut grad = [Vector3::zeros(); MAX_FUNCTIONS];
    let mut ke = vec![0.0; nf * nf];
    for (xi, w) in q.points.iter().zip(&q.weights) {
        let j = mesh.point_and_jacobian(e, *xi).1;
        let det = j.determinant();
        let Some(jinv) = j.try_inverse() else {
            continue;
        };
        mesh.basis().gradients_into(*xi, &mut v[..nf], &mut g[..nf]);
        let jit = jinv.transpose();
        for f in 0..nf {
            grad[f] = jit * Vector3::from(g[f]);
        }
        let dv = det.abs() * w;
        for a in 0..nf {
            for b in 0..=a {
                ke[a * nf + b] += grad[a].dot(&grad[b]) * dv;
            }
        }
    }
    let dofs = mesh.element_dofs(e);
    let wts = mesh.element_weights(e);
    let mut out = Vec::with_capacity(nf * nf);
    for a in 0..nf {
        for b in 0..nf {
            let k = if b <= a {
                ke[a * nf + b]
            } else {
                ke[b * nf + a]
            };
            out.push((dofs[a], dofs[b], k * wts[a] * wts[b]));
        }
    }
    out
}

/// Extend the prescribed displacements (per component: `Some(value)` for a prescribed dof)
/// harmonically: every other dof takes the Laplace solution. On failure, the component and the
/// failure.
pub(crate) fn harmonic_extension(
    mesh: &Mesh,
    stiffness: &[(u32, u32, f64)],
    prescribed: &[Vec<Option<f64>>; 3],
    parallel: bool,
) -> Result<Vec<Vector3<f64>>, (usize, SolveFailure)> {
    let n = mesh.n_dofs();
    let component = |c: usize| {
        solve_constrained(n, stiffness, &[vec![0.0; n]], &prescribed[c]).map_err(|f| (c, f))
    };
    // three independent solves (each component has its own prescribed set)
    let solved: Vec<_> = if parallel {
        (0..3).into_par_iter().map(component).collect()
    } else {
        (0..3).map(component).collect()
    };
    let mut u = vec![Vector3::zeros(); n];
    for (c, x) in solved.into_iter().enumerate() {
        let x = x?;
        for (ui, xi) in u.iter_mut().zip(&x[0]) {
            ui[c] = *xi;
        }
    }
    Ok(u)
}
