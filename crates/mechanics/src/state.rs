//! A solved state and what downstream layers ask of it: deformed positions, deformation
//! gradient, stresses at any material point.

use crate::MechanicsError;
use crate::kernel::constitutive;
use crate::problem::Problem;
use mamma_material::{StrainState, cauchy_from_pk2};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// The unknowns of a (converged) state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct State {
    /// Displacement coefficients, one per mesh dof \[m\] (node values and arc-length derivatives).
    pub displacement: Vec<Vector3<f64>>,
    /// Pressure unknowns (mixed formulation) \[Pa\]: per node (Hermite) or per element
    /// (trilinear); empty for the penalty formulation.
    pub pressure: Vec<f64>,
    /// Load factor reached (1 = the full load).
    pub load_factor: f64,
}

/// Field values at a material point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PointValues {
    /// Reference position X \[m\].
    pub reference: Vector3<f64>,
    /// Deformed position x \[m\].
    pub deformed: Vector3<f64>,
    /// Deformation gradient F = dx/dX.
    pub f: Matrix3<f64>,
    /// Volume ratio J = det F.
    pub j: f64,
    /// Cauchy stress sigma = J^-1 F S F^T \[Pa\].
    pub cauchy: Matrix3<f64>,
    /// Hydrostatic pressure \[Pa\]: the pressure field (mixed) or `-U'(J)` (penalty); positive in
    /// compression.
    pub pressure: f64,
}

/// Points per element direction of the fold check ([`State::smallest_det_f`]): the lattice
/// `xi in {0, 1/4, 1/2, 3/4, 1}^3`, element corners, edges and faces included. The solve sees
/// det F only at its Gauss points, which are interior: a C1 element can fold at a corner or
/// along an edge between them (the quarter phantom's CC compression on `core = [3, 3, 2]` does,
/// docs/mesh.md) and still converge.
pub const FOLD_CHECK_POINTS: usize = 5;

/// Where the volume ratio det F is smallest on the fold check's lattice of material points.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SmallestDetF {
    /// Element index.
    pub element: usize,
    /// Element coordinates of the point.
    pub xi: [f64; 3],
    /// Its reference position X \[m\].
    pub reference: [f64; 3],
    /// `det F = det(dx/dxi) / det(dX/dxi)` there: <= 0 is a fold (the element is inverted at
    /// that point); an incompressible solve is near 1 everywhere else.
    pub det_f: f64,
}

impl State {
    /// The undeformed state of a problem.
    pub fn zero(problem: &Problem, n_pressure: usize) -> Self {
        Self {
            displacement: vec![Vector3::zeros(); problem.mesh.n_dofs()],
            pressure: vec![0.0; n_pressure],
            load_factor: 0.0,
        }
    }

    /// Current geometry coefficients `X + u`, one per mesh dof \[m\].
    pub fn geometry(&self, problem: &Problem) -> Vec<Vector3<f64>> {
        problem
            .mesh
            .geometry()
            .iter()
            .zip(&self.displacement)
            .map(|(x, u)| x + u)
            .collect()
    }

    /// Deformed position of the material point `(e, xi)` \[m\].
    pub fn deformed_point(&self, problem: &Problem, e: usize, xi: [f64; 3]) -> Vector3<f64> {
        problem.mesh.point(e, xi) + problem.mesh.eval(&self.displacement, e, xi)
    }

    /// All field values at the material point `(e, xi)`.
    pub fn evaluate(
        &self,
        problem: &Problem,
        e: usize,
        xi: [f64; 3],
    ) -> Result<PointValues, MechanicsError> {
        let mesh = &problem.mesh;
        let (x0, j0) = mesh.point_and_jacobian(e, xi);
        let (u, ju) = mesh.eval_with_jacobian(&self.displacement, e, xi);
        let inv = j0.try_inverse().ok_or(MechanicsError::InvertedElement {
            element: e,
            gauss_point: usize::MAX,
            det_f: 0.0,
        })?;
        let f = Matrix3::identity() + ju * inv;
        let k = StrainState::from_deformation_gradient(&f).map_err(|_| {
            MechanicsError::InvertedElement {
                element: e,
                gauss_point: usize::MAX,
                det_f: f.determinant(),
            }
        })?;
        let p = self.pressure_at(problem, e, xi);
        let law = problem.law_of(problem.tissue_at(e, xi));
        let (_, s, _) = constitutive(law, &k, p, false);
        let cauchy = cauchy_from_pk2(&f, &s);
        let pressure = match (law.mixed, law.penalty) {
            (true, Some(pen)) => p - pen.dudj(k.j),
            (true, None) => p,
            (false, Some(pen)) => -pen.dudj(k.j),
            (false, None) => 0.0,
        };
        Ok(PointValues {
            reference: x0,
            deformed: x0 + u,
            f,
            j: k.j,
            cauchy,
            pressure,
        })
    }

    /// The smallest det F over `n` x `n` x `n` equally spaced points `xi in [0, 1]^3` of every
    /// element (`n >= 2`: corners included; [`FOLD_CHECK_POINTS`] is the default of the
    /// summaries). None for a mesh without elements. A point where the reference Jacobian is not
    /// positive (a degenerate corner of the mesh itself) is skipped.
    pub fn smallest_det_f(&self, problem: &Problem, n: usize) -> Option<SmallestDetF> {
        use rayon::prelude::*;
        let mesh = &problem.mesh;
        let x = self.geometry(problem);
        let lattice = FoldLattice::new(mesh, n.max(2));
        // per element in parallel, then in element order: the first smallest point in (element,
        // lattice) order, as a sequential scan would find it, for any thread count
        let per_element: Vec<Option<SmallestDetF>> = (0..mesh.n_elements())
            .into_par_iter()
            .map(|element| lattice.smallest_in(mesh, &x, element))
            .collect();
        let smallest = per_element.into_iter().flatten().fold(None, keep_smaller);
        smallest.map(|s| {
            let x = mesh.point(s.element, s.xi);
            SmallestDetF {
                reference: [x.x, x.y, x.z],
                ..s
            }
        })
    }

    /// Interpolated pressure field at `(e, xi)` (0 for the penalty formulation).
    pub fn pressure_at(&self, problem: &Problem, e: usize, xi: [f64; 3]) -> f64 {
        if self.pressure.is_empty() {
            return 0.0;
        }
        let mesh = &problem.mesh;
        if self.pressure.len() == mesh.n_elements()
            && mesh.kind() == mamma_hermite::ElementKind::Lagrange
        {
            return self.pressure[e];
        }
        let mut v = [0.0; 8];
        mamma_hermite::ElementKind::trilinear().values_into(xi, &mut v);
        mesh.elements()[e]
            .iter()
            .zip(v)
            .map(|(&n, w)| self.pressure[n] * w)
            .sum()
    }

    /// Deformed volume over reference volume, `int J dV0 / V0`, with the problem's quadrature.
    pub fn volume_ratio(&self, problem: &Problem) -> Result<f64, MechanicsError> {
        let mesh = &problem.mesh;
        let q = problem.quadrature();
        let x = self.geometry(problem);
        let mut v = 0.0;
        let mut v0 = 0.0;
        for e in 0..mesh.n_elements() {
            for (xi, w) in q.points.iter().zip(&q.weights) {
                let (_, j0) = mesh.point_and_jacobian(e, *xi);
                let (_, j) = mesh.eval_with_jacobian(&x, e, *xi);
                v0 += j0.determinant() * w;
                v += j.determinant() * w;
            }
        }
        Ok(v / v0)
    }
}

/// The fold check's running minimum: `candidate` replaces `best` when its det F ranks lower,
/// i.e. is smaller, or NaN (a non-finite state is reported, not skipped) where `best`'s is not;
/// on ties the earlier point stays.
fn keep_smaller(best: Option<SmallestDetF>, candidate: SmallestDetF) -> Option<SmallestDetF> {
    let (a, b) = match best {
        None => return Some(candidate),
        Some(b) => (candidate.det_f, b.det_f),
    };
    if a < b || (a.is_nan() && !b.is_nan()) {
        Some(candidate)
    } else {
        best
    }
}

/// The fold check's `n x n x n` lattice of equally spaced points `xi in [0, 1]^3` with the
/// element basis's gradients tabulated once for all elements.
struct FoldLattice {
    points: Vec<[f64; 3]>,
    /// `gradients[p * nf + f]`: `dN_f/dxi` at point `p`.
    gradients: Vec<[f64; 3]>,
    nf: usize,
}

impl FoldLattice {
    fn new(mesh: &mamma_hermite::Mesh, n: usize) -> Self {
        let nf = mesh.n_element_functions();
        let t = |i: usize| i as f64 / (n - 1) as f64;
        let points: Vec<[f64; 3]> = (0..n)
            .flat_map(|i| (0..n).flat_map(move |j| (0..n).map(move |k| [t(i), t(j), t(k)])))
            .collect();
        let mut gradients = vec![[0.0; 3]; points.len() * nf];
        let mut values = vec![0.0; nf];
        for (p, xi) in points.iter().enumerate() {
            mesh.basis()
                .gradients_into(*xi, &mut values, &mut gradients[p * nf..(p + 1) * nf]);
        }
        Self {
            points,
            gradients,
            nf,
        }
    }

    /// The smallest det F of `element` on the lattice (the first in lattice order on ties),
    /// skipping points where the reference Jacobian is not positive; `x` is the deformed
    /// geometry.
    fn smallest_in(
        &self,
        mesh: &mamma_hermite::Mesh,
        x: &[Vector3<f64>],
        element: usize,
    ) -> Option<SmallestDetF> {
        let nf = self.nf;
        let mut reference = [Vector3::zeros(); mamma_hermite::MAX_FUNCTIONS];
        let mut deformed = [Vector3::zeros(); mamma_hermite::MAX_FUNCTIONS];
        mesh.gather_into(element, mesh.geometry(), &mut reference[..nf]);
        mesh.gather_into(element, x, &mut deformed[..nf]);
        let mut smallest: Option<SmallestDetF> = None;
        for (p, xi) in self.points.iter().enumerate() {
            let g = &self.gradients[p * nf..(p + 1) * nf];
            let det0 = mamma_hermite::jacobian_from(&reference[..nf], g).determinant();
            if det0.is_nan() || det0 <= 0.0 {
                continue;
            }
            let det_f = mamma_hermite::jacobian_from(&deformed[..nf], g).determinant() / det0;
            let candidate = SmallestDetF {
                element,
                xi: *xi,
                reference: [0.0; 3],
                det_f,
            };
            smallest = keep_smaller(smallest, candidate);
        }
        smallest
    }
}
