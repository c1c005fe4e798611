//! The backward-displacement fixed point (Sellier 2011; accelerated as Bols et al. 2013 do),
//! with the forward solver as a black box.
//!
//! With `x*` the loaded shape and `x(X)` the forward solution of the loads from reference `X`,
//! `X_{k+1} = X_k + (x* - x(X_k))`, starting from `X_0 = x*`. Every geometry coefficient moves
//! (node values and arc-length derivatives of a Hermite mesh). The update can be accelerated
//! ([`Acceleration`]). Converged when the forward image matches `x*` to `tolerance` \[m\] at the
//! sample points of every element ([`crate::compare::max_point_distance`]).

use crate::compare::max_point_distance;
use crate::{
    FixedPointIteration, LoadedBody, Method, UnloadError, UnloadFailure, UnloadReport, Unloaded,
};
use mamma_hermite::{Mesh, MeshError};
pub use mamma_mechanics::fixed_point::{Acceleration, DEFAULT_ANDERSON_DEPTH};
use mamma_mechanics::fixed_point::{INVALID_ANDERSON_DEPTH, Mixer};
use mamma_mechanics::{MechanicsError, Solver};
use nalgebra::{DVector, Vector3};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Default geometric tolerance of the fixed point \[m\].
pub const DEFAULT_TOLERANCE_M: f64 = 1e-9;

/// Times an update that inverts a reference element is halved before giving up.
const MAX_DAMPING_HALVINGS: usize = 6;

/// The fixed-point unloader: settings with defaults, set by the builder methods.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FixedPoint {
    /// Largest allowed distance of the forward image to the loaded shape \[m\]
    /// (default [`DEFAULT_TOLERANCE_M`]).
    pub tolerance: f64,
    /// Outer iterations (forward solves) before giving up (default 100).
    pub max_iterations: usize,
    /// The acceleration (default Anderson, depth 5).
    pub acceleration: Acceleration,
}

impl Default for FixedPoint {
    fn default() -> Self {
        Self {
            tolerance: DEFAULT_TOLERANCE_M,
            max_iterations: 100,
            acceleration: Acceleration::default(),
        }
    }
}

fn flatten(v: &[Vector3<f64>]) -> DVector<f64> {
    DVector::from_iterator(3 * v.len(), v.iter().flat_map(|p| [p.x, p.y, p.z]))
}

fn unflatten(v: &DVector<f64>) -> Vec<Vector3<f64>> {
    v.as_slice()
        .chunks_exact(3)
        .map(|c| Vector3::new(c[0], c[1], c[2]))
        .collect()
}

/// The forward image `x(X)` of a reference geometry, its pressures and Newton iterations.
type ForwardImage = (Vec<Vector3<f64>>, Vec<f64>, usize);

impl FixedPoint {
    /// Set the geometric tolerance \[m\].
    pub fn tolerance(mut self, metres: f64) -> Self {
        self.tolerance = metres;
        self
    }

    /// Set the iteration limit.
    pub fn max_iterations(mut self, n: usize) -> Self {
        self.max_iterations = n;
        self
    }

    /// Set the acceleration.
    pub fn acceleration(mut self, a: Acceleration) -> Self {
        self.acceleration = a;
        self
    }

    fn validate(&self) -> Result<(), UnloadError> {
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(UnloadError::InvalidParameter {
                name: "tolerance",
                value: self.tolerance.to_string(),
                reason: "must be finite and > 0 [m]",
            });
        }
        if self.max_iterations == 0 {
            return Err(UnloadError::InvalidParameter {
                name: "max_iterations",
                value: "0".into(),
                reason: "must be at least 1",
            });
        }
        if let Acceleration::Anderson { depth } = self.acceleration
            && !self.acceleration.is_valid()
        {
            return Err(UnloadError::InvalidParameter {
                name: "acceleration.depth",
                value: depth.to_string(),
                reason: INVALID_ANDERSON_DEPTH,
            });
        }
        Ok(())
    }

    /// Unload `body`: the reference from which the forward solve of its loads reproduces its
    /// mesh to [`FixedPoint::tolerance`].
    pub fn unload(&self, body: &LoadedBody) -> Result<Unloaded, Box<UnloadFailure>> {
        let t0 = Instant::now();
        let loaded = &body.problem().mesh;
        let mut report = UnloadReport::new(Method::FixedPoint);
        let fail = |error, last: &[Vector3<f64>], mut report: UnloadReport| {
            report.wall_time_s = t0.elapsed().as_secs_f64();
            let last = loaded
                .with_geometry(last.to_vec())
                .unwrap_or_else(|_| loaded.clone());
            Box::new(UnloadFailure {
                error,
                last,
                report,
            })
        };
        if let Err(e) = self.validate() {
            return Err(fail(e, loaded.geometry(), report));
        }
        let target = flatten(loaded.geometry());
        let mut mixer = Mixer::new(self.acceleration);
        let mut x_ref = target.clone();
        let mut distance = f64::INFINITY;
        for k in 0..self.max_iterations {
            let geometry = unflatten(&x_ref);
            let (image, pressure, its) = match forward_image(body, &geometry, k) {
                Ok(v) => v,
                Err(e) => return Err(fail(e, &geometry, report)),
            };
            report.forward_newton_iterations += its;
            report.iterations = k + 1;
            let r = &target - flatten(&image);
            distance = max_point_distance(loaded, &unflatten(&r));
            report.fixed_point.push(FixedPointIteration {
                iteration: k,
                distance,
                forward_iterations: its,
                relaxation: mixer.omega(),
            });
            if distance <= self.tolerance {
                report.wall_time_s = t0.elapsed().as_secs_f64();
                return match loaded.with_geometry(geometry.clone()) {
                    Ok(reference) => Ok(Unloaded {
                        reference,
                        pressure,
                        report,
                    }),
                    Err(e) => Err(fail(e.into(), &geometry, report)),
                };
            }
            x_ref = match admissible_update(body, &mut mixer, x_ref, r, k) {
                Ok(x) => x,
                Err(e) => return Err(fail(e, &geometry, report)),
            };
        }
        let err = UnloadError::NotConverged {
            method: Method::FixedPoint,
            iterations: report.iterations,
            residual: distance,
            tolerance: self.tolerance,
            unit: "m, largest distance of the forward image to the loaded shape",
            load_factor: 1.0,
            reason: format!("iteration limit {}", self.max_iterations),
        };
        Err(fail(err, &unflatten(&x_ref), report))
    }
}

/// The mixer's next reference, halved towards the current one while it inverts an element
/// (the acceleration memory is then dropped).
fn admissible_update(
    body: &LoadedBody,
    mixer: &mut Mixer,
    x_ref: DVector<f64>,
    r: DVector<f64>,
    iteration: usize,
) -> Result<DVector<f64>, UnloadError> {
    let mut next = mixer.next(x_ref.clone(), r);
    let q = body.problem().quadrature();
    for _ in 0..=MAX_DAMPING_HALVINGS {
        let mesh = body.problem().mesh.with_geometry(unflatten(&next))?;
        match mesh.check_orientation(q) {
            Ok(_) => return Ok(next),
            Err(MeshError::InvertedElement { element, det_j, .. }) => {
                mixer.reset();
                next = (&x_ref + &next) * 0.5;
                if next.iter().all(|v| v.is_finite()) && det_j.is_finite() {
                    continue;
                }
                return Err(inverted(element, det_j, iteration));
            }
            Err(e) => return Err(e.into()),
        }
    }
    let mesh = body.problem().mesh.with_geometry(unflatten(&next))?;
    let r = mesh.jacobian_report(q);
    Err(inverted(r.min_at.0, r.min_det, iteration))
}

fn inverted(element: usize, det: f64, iteration: usize) -> UnloadError {
    UnloadError::InvertedReference {
        method: Method::FixedPoint,
        element,
        gauss_point: usize::MAX,
        det,
        load_factor: 1.0,
        iteration,
        last_converged: 1.0,
    }
}

/// Solve the body's loads forward from the reference `geometry`.
fn forward_image(
    body: &LoadedBody,
    geometry: &[Vector3<f64>],
    iteration: usize,
) -> Result<ForwardImage, UnloadError> {
    let mesh: Mesh = body.problem().mesh.with_geometry(geometry.to_vec())?;
    let problem = match body.on_reference(mesh) {
        Ok(p) => p,
        Err(MechanicsError::Mesh(MeshError::InvertedElement { element, det_j, .. })) => {
            return Err(inverted(element, det_j, iteration));
        }
        Err(e) => return Err(e.into()),
    };
    let forward = |source| UnloadError::Forward { iteration, source };
    let mut solver = Solver::new(&problem, vec![]).map_err(forward)?;
    let sol = solver.solve(&mut |_| {}).map_err(|f| forward(f.error))?;
    let image = geometry
        .iter()
        .zip(&sol.state.displacement)
        .map(|(x, u)| x + u)
        .collect();
    Ok((image, sol.state.pressure, sol.report.newton_iterations))
}
