//! The loaded body: a mechanics [`Problem`] whose mesh is the configuration as imaged (under its
//! loads), and the same loads on any other reference mesh.

use crate::UnloadError;
use mamma_hermite::{FaceQuadrature, Mesh};
use mamma_material::{Hyperelastic, StrainState};
use mamma_mechanics::solver::check_rigid_body_modes;
use mamma_mechanics::{DofLayout, MechanicsError, Problem};
use nalgebra::{Matrix3, Matrix6, Vector3};
use std::sync::Arc;

/// A law shared between the problems of several reference meshes (a [`Problem`] owns its law as
/// a `Box`; this delegates to one shared instance).
#[derive(Debug, Clone)]
pub struct SharedLaw(pub Arc<dyn Hyperelastic>);

impl Hyperelastic for SharedLaw {
    fn name(&self) -> &'static str {
        self.0.name()
    }
    fn shear_modulus(&self) -> f64 {
        self.0.shear_modulus()
    }
    fn energy(&self, k: &StrainState) -> f64 {
        self.0.energy(k)
    }
    fn stress(&self, k: &StrainState) -> Matrix3<f64> {
        self.0.stress(k)
    }
    fn stress_and_tangent(&self, k: &StrainState) -> (Matrix3<f64>, Matrix6<f64>) {
        self.0.stress_and_tangent(k)
    }
}

/// A body as imaged under its loads: the problem's mesh is the **loaded** configuration `x`;
/// its law, incompressibility, supports (boundary conditions), gravity (density per reference
/// volume) and dead tractions (per reference area) are the loads it carries. Unloading finds the
/// reference `X` from which these loads give `x`.
#[derive(Debug)]
pub struct LoadedBody {
    law: Arc<dyn Hyperelastic>,
    problem: Problem,
}

impl LoadedBody {
    /// Take a problem defined on the loaded mesh. Rejects body-force fields (functions of the
    /// unknown reference position), a body without supports and supports that leave rigid-body
    /// motions free, before any solve.
    pub fn new(problem: Problem) -> Result<Self, UnloadError> {
        if problem.body_force.is_some() {
            return Err(UnloadError::Unsupported {
                what: "body-force fields (functions of the unknown reference position); use gravity",
            });
        }
        let Problem {
            mesh,
            material,
            incompressibility,
            boundary_conditions,
            gravity,
            tractions,
            settings,
            ..
        } = problem;
        let law: Arc<dyn Hyperelastic> = Arc::from(material);
        let problem = Problem::new(
            mesh,
            Box::new(SharedLaw(law.clone())),
            incompressibility,
            boundary_conditions,
            gravity,
            tractions,
            settings,
        )?;
        let body = Self { law, problem };
        body.check_supports()?;
        Ok(body)
    }

    /// The problem on the loaded mesh.
    pub fn problem(&self) -> &Problem {
        &self.problem
    }

    /// The loaded geometry coefficients `x`, one per mesh dof \[m\].
    pub fn loaded_geometry(&self) -> &[Vector3<f64>] {
        self.problem.mesh.geometry()
    }

    /// The same loads and supports on a reference mesh (same topology), e.g. to solve forward
    /// from an unloaded reference. Errors when the mesh is inverted.
    pub fn on_reference(&self, mesh: Mesh) -> Result<Problem, MechanicsError> {
        let p = &self.problem;
        Problem::new(
            mesh,
            Box::new(SharedLaw(self.law.clone())),
            p.incompressibility,
            p.boundary_conditions.clone(),
            p.gravity,
            p.tractions.clone(),
            p.settings.clone(),
        )
    }

    /// Resultant of the dead loads at full load \[N\]: gravity `rho g V` and tractions
    /// `int t dA`, measured on the loaded mesh (equal to the reference measures for an
    /// incompressible body's volume; an estimate for the traction areas).
    pub fn load_resultant(&self) -> Result<Vector3<f64>, UnloadError> {
        let p = &self.problem;
        let mut r = Vector3::zeros();
        if let Some(g) = &p.gravity {
            r += Vector3::from(g.acceleration) * g.density * p.mesh.volume(p.quadrature());
        }
        for t in &p.tractions {
            for bf in p.mesh.face_set(&t.faces)? {
                let fq = FaceQuadrature::gauss(bf.face, 4)?;
                for (st, w) in fq.face_points.iter().zip(&fq.weights) {
                    let (n, da) = p
                        .mesh
                        .face_normal(p.mesh.geometry(), bf.element, bf.face, *st);
                    let tr = match t.pressure {
                        Some(pi) => -pi * n,
                        None => Vector3::from(t.traction),
                    };
                    r += tr * (da * w);
                }
            }
        }
        Ok(r)
    }

    fn check_supports(&self) -> Result<(), UnloadError> {
        let layout = DofLayout::new(&self.problem)?;
        let resultant = || self.load_resultant().map(|r| [r.x, r.y, r.z]);
        if self.problem.boundary_conditions.is_empty() {
            return Err(UnloadError::NoSupport {
                load_resultant: resultant()?,
            });
        }
        match check_rigid_body_modes(&self.problem, &layout, &[]) {
            Ok(()) => Ok(()),
            Err(MechanicsError::UnderConstrained { free, .. }) => {
                Err(UnloadError::UnderConstrained {
                    free,
                    load_resultant: resultant()?,
                })
            }
            Err(e) => Err(e.into()),
        }
    }
}
