//! Rigid plates: geometry, motion and the normal gap.
//!
//! # Conventions
//!
//! A plate is a finite rectangle (or, without `size`, an effectively infinite plane) with a unit
//! normal `n` pointing **from the plate into the body**. At load factor `lambda` its surface passes
//! through `p(lambda) = point + lambda * travel * n`: a positive `travel` moves it into the body
//! (compression). The normal gap of a skin point `x` is
//!
//! ```text
//! g = n . (x - p(lambda))      g > 0 separated, g = 0 touching, g < 0 penetration.
//! ```
//!
//! The in-plane frame `(t1, t2, n)` is right-handed; `t1` is given or chosen perpendicular to `n`.

use crate::ContactError;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Scene-file description of a plate. Units: m.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlateSpec {
    /// Name used in reports (e.g. "cc-top").
    pub name: String,
    /// Normal pointing from the plate into the body (normalised on construction).
    pub normal: [f64; 3],
    /// A point of the plate surface at load factor 0, the centre of the rectangle \[m\].
    pub point: [f64; 3],
    /// Distance the plate moves along its normal between load factors 0 and 1 \[m\]; with `to`,
    /// leave it out (or 0).
    #[serde(default)]
    pub travel: f64,
    /// A point of the plate surface at load factor 1 \[m\] (alternative to `travel`: the travel
    /// is `n . (to - start)`).
    #[serde(default)]
    pub to: Option<[f64; 3]>,
    /// Move the starting position along the normal so that the plate just touches the body
    /// (the closest contact point has gap 0). Default false.
    #[serde(default)]
    pub start_touching: bool,
    /// Half-sizes of the rectangle along `t1`, `t2` \[m\]; omitted = unbounded.
    #[serde(default)]
    pub size: Option<[f64; 2]>,
    /// In-plane direction `t1` (projected onto the plane); omitted = chosen automatically.
    #[serde(default)]
    pub t1: Option<[f64; 3]>,
    /// Coulomb friction coefficient (0 = frictionless: no tangential terms are computed).
    #[serde(default)]
    pub friction: f64,
}

/// A validated plate.
#[derive(Clone, Debug, PartialEq)]
pub struct Plate {
    /// Name.
    pub name: String,
    /// Unit normal, plate to body.
    pub n: Vector3<f64>,
    /// In-plane unit vectors.
    pub t1: Vector3<f64>,
    /// Second in-plane unit vector `n x t1`.
    pub t2: Vector3<f64>,
    /// Centre at load factor 0 \[m\].
    pub point: Vector3<f64>,
    /// Travel along `n` \[m\].
    pub travel: f64,
    /// Half-sizes (infinite if unbounded) \[m\].
    pub half_size: [f64; 2],
    /// Friction coefficient.
    pub friction: f64,
    /// The final plane point when given by `to`.
    pub final_point: Option<Vector3<f64>>,
}

impl Plate {
    /// Move the starting plane by `shift` along the normal, keeping the final position when it
    /// was given by `to`.
    pub fn shift_start(&mut self, shift: f64) {
        self.point += self.n * shift;
        if let Some(to) = self.final_point {
            self.travel = self.n.dot(&(to - self.point));
        }
    }

    /// Validate a specification.
    pub fn new(spec: &PlateSpec) -> Result<Self, ContactError> {
        let bad = |field: &'static str, reason: &'static str| ContactError::InvalidPlate {
            plate: spec.name.clone(),
            field,
            reason,
        };
        let n = Vector3::from(spec.normal);
        if !n.iter().all(|v| v.is_finite()) || n.norm() < 1e-12 {
            return Err(bad("normal", "must be a finite non-zero vector"));
        }
        let n = n.normalize();
        if !spec.point.iter().all(|v| v.is_finite()) {
            return Err(bad("point", "must be finite"));
        }
        if !spec.travel.is_finite() {
            return Err(bad("travel", "must be finite"));
        }
        if let Some(to) = spec.to {
            if !to.iter().all(|v| v.is_finite()) {
                return Err(bad("to", "must be finite"));
            }
            if spec.travel != 0.0 {
                return Err(bad("travel", "give either `travel` or `to`, not both"));
            }
        }
        if !(spec.friction.is_finite() && spec.friction >= 0.0) {
            return Err(bad("friction", "must be finite and >= 0"));
        }
        let half_size = match spec.size {
            Some(s) => {
                if !s.iter().all(|v| v.is_finite() && *v > 0.0) {
                    return Err(bad("size", "half-sizes must be finite and > 0"));
                }
                s
            }
            None => [f64::INFINITY; 2],
        };
        let t1 = match spec.t1 {
            Some(t) => {
                let t = Vector3::from(t);
                let t = t - n * n.dot(&t);
                if !t.iter().all(|v| v.is_finite()) || t.norm() < 1e-9 {
                    return Err(bad("t1", "must not be parallel to the normal"));
                }
                t.normalize()
            }
            None => {
                let a = if n.x.abs() < 0.9 {
                    Vector3::x()
                } else {
                    Vector3::y()
                };
                (a - n * n.dot(&a)).normalize()
            }
        };
        let t2 = n.cross(&t1);
        let point = Vector3::from(spec.point);
        let travel = match spec.to {
            Some(to) => n.dot(&(Vector3::from(to) - point)),
            None => spec.travel,
        };
        Ok(Self {
            name: spec.name.clone(),
            n,
            t1,
            t2,
            point,
            travel,
            final_point: spec.to.map(Vector3::from),
            half_size,
            friction: spec.friction,
        })
    }

    /// Centre of the plate at load factor `lambda` \[m\].
    pub fn position(&self, lambda: f64) -> Vector3<f64> {
        self.point + self.n * (lambda * self.travel)
    }

    /// Normal gap of `x` at load factor `lambda` \[m\] (negative = penetration).
    pub fn gap(&self, x: &Vector3<f64>, lambda: f64) -> f64 {
        self.n.dot(&(x - self.position(lambda)))
    }

    /// Whether `x` projects inside the rectangle.
    pub fn covers(&self, x: &Vector3<f64>, lambda: f64) -> bool {
        let d = x - self.position(lambda);
        d.dot(&self.t1).abs() <= self.half_size[0] && d.dot(&self.t2).abs() <= self.half_size[1]
    }

    /// The tangential projector `I - n n^T`.
    pub fn tangential(&self, v: &Vector3<f64>) -> Vector3<f64> {
        v - self.n * self.n.dot(v)
    }

    /// The parry3d cuboid of the region where contact can occur at `lambda`: the rectangle,
    /// from `margin` in front of the plate to `depth` behind it, and its axis-aligned box.
    pub fn region_aabb(
        &self,
        lambda: f64,
        margin: f64,
        depth: f64,
    ) -> parry3d_f64::bounding_volume::Aabb {
        use parry3d_f64::math::{Pose, Rotation, Vector};
        use parry3d_f64::shape::Cuboid;
        let big = 1e3;
        let hx = self.half_size[0].min(big);
        let hy = self.half_size[1].min(big);
        let hz = 0.5 * (margin + depth);
        // centre: the slab spans g in [-depth, margin]
        let c = self.position(lambda) + self.n * (0.5 * (margin - depth));
        let m = parry3d_f64::math::Matrix::from_cols(
            Vector::new(self.t1.x, self.t1.y, self.t1.z),
            Vector::new(self.t2.x, self.t2.y, self.t2.z),
            Vector::new(self.n.x, self.n.y, self.n.z),
        );
        let rot = Rotation::from_mat3(&m);
        let pose = Pose::from_parts(Vector::new(c.x, c.y, c.z), rot);
        Cuboid::new(Vector::new(hx, hy, hz)).aabb(&pose)
    }
}
