//! The stiff sphere in a block (Eshelby's inhomogeneity): the problem, the strain statistics of
//! the inclusion and the small-strain reference, shared by the test and the study example.
//!
//! An octant `[0, L]^3` of a cube with symmetry on the three coordinate planes holds an eighth
//! of a sphere of radius `a` centred at the origin, shear modulus `ratio` times the matrix's,
//! both incompressible neo-Hookean (mixed u-p); the face `x = L` is displaced by `-strain * L`,
//! the faces `y = L`, `z = L` are free: a remote uniaxial stress with axial strain `-strain`.
//!
//! Eshelby (1957) for an incompressible sphere in an incompressible matrix, small strain: the
//! strain inside the sphere is uniform and equals the remote deviatoric strain times
//! `1 / (1 + beta (ratio - 1))` with `beta = 2 (4 - 5 nu) / (15 (1 - nu)) = 2/5` at `nu = 1/2`,
//! i.e. `5 / (3 + 2 ratio)`. The finite block (`a / L`), the 1 % finite strain and the
//! non-conforming sphere surface (regions at Gauss points, C1 displacements across a strain jump)
//! all separate the finite-element value from it.

use crate::{
    BoundaryCondition, Incompressibility, MaterialRegions, MechanicsError, Problem, SolverSettings,
    State,
};
use mamma_hermite::region::Shape;
use mamma_hermite::{Block, Dual8, ElementKind, Selector, mapped_block_mesh};
use mamma_material::{MaterialSpec, NeoHookean};

/// The study's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EshelbySpec {
    /// Octant edge `L` \[m\].
    pub edge: f64,
    /// Sphere radius `a` \[m\].
    pub radius: f64,
    /// Inclusion over matrix shear modulus.
    pub ratio: f64,
    /// Remote compressive strain (0.01 = 1 %).
    pub strain: f64,
    /// Elements per direction.
    pub elements: usize,
    /// Gauss points per direction.
    pub quadrature: usize,
    /// Mesh grading: element size at the origin over the uniform size (`x = L u (g + (1 - g) u)`).
    pub grading: f64,
    /// Matrix `c1` \[Pa\].
    pub c1: f64,
}

impl Default for EshelbySpec {
    fn default() -> Self {
        Self {
            edge: 0.04,
            radius: 0.006,
            ratio: 5.0,
            strain: 0.01,
            elements: 2,
            quadrature: 4,
            grading: 0.4,
            c1: 426.0,
        }
    }
}

/// Strain statistics inside the inclusion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InclusionStrain {
    /// Volume-weighted mean of `F_xx - 1` over the inclusion's Gauss points.
    pub mean: f64,
    /// Volume-weighted standard deviation of `F_xx - 1` there.
    pub std_dev: f64,
    /// Number of inclusion Gauss points.
    pub points: usize,
    /// Eshelby's value `-strain * 5 / (3 + 2 ratio)`.
    pub eshelby: f64,
}

impl InclusionStrain {
    /// `(mean - eshelby) / eshelby`.
    pub fn relative_error(&self) -> f64 {
        (self.mean - self.eshelby) / self.eshelby
    }
}

impl EshelbySpec {
    /// Eshelby's small-strain inclusion strain `-strain * 5 / (3 + 2 ratio)`.
    pub fn eshelby_strain(&self) -> f64 {
        -self.strain * 5.0 / (3.0 + 2.0 * self.ratio)
    }

    /// The problem: graded octant mesh, symmetry planes, the displaced face, the sphere region.
    pub fn problem(&self) -> Result<Problem, MechanicsError> {
        let (l, g) = (self.edge, self.grading);
        let map = move |p: [Dual8; 3]| -> [Dual8; 3] { p.map(|u| u * (u * (1.0 - g) + g) * l) };
        let mesh = mapped_block_mesh(
            ElementKind::Hermite,
            Block::uniform(Box::new(map), [self.elements; 3]),
        )?;
        let sym = |f: &str| BoundaryCondition::Symmetry {
            faces: f.into(),
            component: None,
        };
        let bcs = vec![
            sym("x_min"),
            sym("y_min"),
            sym("z_min"),
            BoundaryCondition::Displacement {
                faces: "x_max".into(),
                value: [Some(-self.strain * l), None, None],
            },
        ];
        let settings = SolverSettings {
            quadrature: Some(self.quadrature),
            load_steps: 1,
            ..SolverSettings::default()
        };
        let regions = MaterialRegions::new()
            .material(
                "inclusion",
                MaterialSpec::NeoHookean {
                    c1: self.ratio * self.c1,
                },
                Incompressibility::Mixed,
            )
            .region(
                "sphere",
                Selector::Within(Shape::Sphere {
                    centre: [0.0; 3],
                    radius: self.radius,
                }),
                "inclusion",
            );
        Problem::new(
            mesh,
            Box::new(NeoHookean::new(self.c1)?),
            Incompressibility::Mixed,
            bcs,
            None,
            vec![],
            settings,
        )?
        .with_regions(regions)
    }

    /// Strain statistics of the inclusion's Gauss points in a solved state.
    pub fn inclusion_strain(
        &self,
        problem: &Problem,
        state: &State,
    ) -> Result<InclusionStrain, MechanicsError> {
        let q = problem.quadrature();
        let tissues = problem.tissues().map(|t| t.point_tissues());
        let (mut w, mut s1, mut s2, mut n) = (0.0, 0.0, 0.0, 0);
        for e in 0..problem.mesh.n_elements() {
            for (g, (xi, wg)) in q.points.iter().zip(&q.weights).enumerate() {
                if tissues.is_none_or(|t| t.at(e, g) != 1) {
                    continue;
                }
                let dv = problem.mesh.point_and_jacobian(e, *xi).1.determinant() * wg;
                let eps = state.evaluate(problem, e, *xi)?.f[(0, 0)] - 1.0;
                w += dv;
                s1 += eps * dv;
                s2 += eps * eps * dv;
                n += 1;
            }
        }
        let mean = s1 / w;
        Ok(InclusionStrain {
            mean,
            std_dev: (s2 / w - mean * mean).max(0.0).sqrt(),
            points: n,
            eshelby: self.eshelby_strain(),
        })
    }
}
