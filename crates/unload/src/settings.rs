//! How a scene asks for unloading: the method and its settings, serde with defaults (the scene
//! layer embeds this type).

use crate::{FixedPoint, InverseSolver, LoadedBody, Method, UnloadFailure, UnloadReport, Unloaded};
use serde::{Deserialize, Serialize};

/// The unloading of a scene: `method = "inverse"` (default) or `"fixed-point"`, and the
/// fixed-point settings. The inverse formulation takes its Newton and load-stepping settings from
/// the problem's `SolverSettings`.
///
/// ```
/// let s: mamma_unload::UnloadSettings = toml::from_str(
///     "method = \"fixed-point\"\n[fixed_point]\ntolerance = 1e-8\nacceleration = { kind = \"aitken\" }",
/// ).unwrap();
/// assert_eq!(s.method, mamma_unload::Method::FixedPoint);
/// assert_eq!(s.fixed_point.acceleration, mamma_unload::Acceleration::Aitken);
/// assert_eq!(s.fixed_point.max_iterations, 100);
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UnloadSettings {
    /// The method (default the inverse formulation).
    pub method: Method,
    /// Settings of the fixed point (used when `method = "fixed-point"`).
    pub fixed_point: FixedPoint,
}

impl Default for UnloadSettings {
    fn default() -> Self {
        Self {
            method: Method::Inverse,
            fixed_point: FixedPoint::default(),
        }
    }
}

impl UnloadSettings {
    /// Unload `body` with the chosen method.
    pub fn unload(&self, body: &LoadedBody) -> Result<Unloaded, Box<UnloadFailure>> {
        match self.method {
            Method::FixedPoint => self.fixed_point.unload(body),
            Method::Inverse => match InverseSolver::new(body) {
                Ok(mut solver) => solver.unload(),
                Err(error) => Err(Box::new(UnloadFailure {
                    error,
                    last: body.problem().mesh.clone(),
                    report: UnloadReport::new(Method::Inverse),
                })),
            },
        }
    }
}
