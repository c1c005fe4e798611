//! Analytic test shapes for fitting: the half-ellipsoid and a ptotic (sagging) breast, as
//! implicit surfaces with a parametrisation, and a seeded sampler of noisy point clouds with
//! outliers.
//!
//! Both shapes are images of the half-ellipsoid `(x/a)^2 + (y/b)^2 + (z/c)^2 = 1, y >= 0`
//! (chest wall `y = 0`, nipple direction `+y`) under a smooth map `P = Phi(E)` with a closed
//! inverse, so the implicit function is `f(P) = |Phi^-1(P)|_E^2 - 1` (negative inside). The
//! ptotic breast maps
//!
//! ```text
//! Phi(x, y, z) = (x, y, h(z) - sag (y/b)^2),   h(z) = z + k z^2 / (2c)
//! ```
//!
//! `h` stretches the lower pole (`k < 0`: `h(-c) = -c (1 - k/2)`) and compresses the upper one;
//! the shear `sag (y/b)^2` lowers the nipple by `sag` while keeping the chest wall. `h` is
//! monotone for `|k| < 1`; its inverse is `z = c/k (sqrt(1 + 2 k h / c) - 1)`.

use crate::dual::Dual8;
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// A closed surface given implicitly and by a parametrisation over the unit half-sphere
/// `u_y >= 0`.
pub trait AnalyticSurface: Send + Sync {
    /// `f(x)`: negative inside, zero on the surface, with its gradient.
    fn implicit(&self, x: &Vector3<f64>) -> (f64, Vector3<f64>);
    /// The surface point for the unit direction `u` (`u_y >= 0`).
    fn surface_point(&self, u: &Vector3<f64>) -> Vector3<f64>;

    /// First-order distance `|f| / |grad f|` of `x` from the surface \[m\] (exact to
    /// `O(d^2 / R)` for a curvature radius `R`).
    fn distance_estimate(&self, x: &Vector3<f64>) -> f64 {
        let (f, g) = self.implicit(x);
        f.abs() / g.norm().max(f64::MIN_POSITIVE)
    }

    /// The outward unit normal at (or near) `x`.
    fn normal(&self, x: &Vector3<f64>) -> Vector3<f64> {
        self.implicit(x).1.normalize()
    }
}

/// Evaluate `f(P) = |E|_E^2 - 1` with `E = inverse(P)` on hyper-dual numbers: value and
/// exact gradient.
fn implicit_of(
    semi_axes: [f64; 3],
    x: &Vector3<f64>,
    inverse: impl Fn([Dual8; 3]) -> [Dual8; 3],
) -> (f64, Vector3<f64>) {
    let p = [0, 1, 2].map(|a| Dual8::variable(x[a], a));
    let e = inverse(p);
    let mut f = Dual8::constant(-1.0);
    for a in 0..3 {
        let r = e[a] * (1.0 / semi_axes[a]);
        f = f + r * r;
    }
    (f.0[0], Vector3::new(f.0[1], f.0[2], f.0[4]))
}

/// The half-ellipsoid with semi-axes `[a, b, c]` \[m\].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Ellipsoid {
    /// Semi-axes \[m\].
    pub semi_axes: [f64; 3],
}

impl AnalyticSurface for Ellipsoid {
    fn implicit(&self, x: &Vector3<f64>) -> (f64, Vector3<f64>) {
        implicit_of(self.semi_axes, x, |p| p)
    }
    fn surface_point(&self, u: &Vector3<f64>) -> Vector3<f64> {
        Vector3::new(
            self.semi_axes[0] * u.x,
            self.semi_axes[1] * u.y,
            self.semi_axes[2] * u.z,
        )
    }
}

/// The ptotic breast of the module documentation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PtoticBreast {
    /// Semi-axes `[a, b, c]` of the underlying half-ellipsoid \[m\].
    pub semi_axes: [f64; 3],
    /// Drop of the nipple \[m\].
    pub sag: f64,
    /// Lower-pole fullness `k` (`|k| < 1`; negative: fuller lower pole).
    pub fullness: f64,
}

impl Default for PtoticBreast {
    /// 80 x 110 x 160 mm, nipple 20 mm low, lower pole 15 % fuller (`k = -0.3`).
    fn default() -> Self {
        Self {
            semi_axes: [0.040, 0.110, 0.080],
            sag: 0.020,
            fullness: -0.3,
        }
    }
}

impl PtoticBreast {
    fn h(&self, z: f64) -> f64 {
        z + self.fullness * z * z / (2.0 * self.semi_axes[2])
    }
}

impl AnalyticSurface for PtoticBreast {
    fn implicit(&self, x: &Vector3<f64>) -> (f64, Vector3<f64>) {
        let [_, b, c] = self.semi_axes;
        let (sag, k) = (self.sag, self.fullness);
        implicit_of(self.semi_axes, x, |p| {
            let yb = p[1] * (1.0 / b);
            let hz = p[2] + yb * yb * sag;
            // z = c/k (sqrt(1 + 2 k h / c) - 1)
            let z = ((hz * (2.0 * k / c) + 1.0).sqrt() - 1.0) * (c / k);
            [p[0], p[1], z]
        })
    }
    fn surface_point(&self, u: &Vector3<f64>) -> Vector3<f64> {
        let [a, b, c] = self.semi_axes;
        let (x, y, z) = (a * u.x, b * u.y, c * u.z);
        Vector3::new(x, y, self.h(z) - self.sag * (y / b).powi(2))
    }
}

/// Options of [`sample_surface`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SampleSettings {
    /// Number of points (outliers included).
    pub points: usize,
    /// Standard deviation of the Gaussian noise along the normal \[m\].
    pub noise: f64,
    /// Fraction of the points that are outliers (0..1).
    pub outlier_fraction: f64,
    /// Outliers lie this far off the surface along the normal, on either side, uniformly
    /// \[m\]. Default 5..30 mm.
    pub outlier_range: [f64; 2],
    /// Seed of the random generator (ChaCha8).
    pub seed: u64,
}

impl Default for SampleSettings {
    fn default() -> Self {
        Self {
            points: 5000,
            noise: 0.0,
            outlier_fraction: 0.0,
            outlier_range: [0.005, 0.030],
            seed: 1,
        }
    }
}

/// A sampled point cloud.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SampledCloud {
    /// The points (noise and outliers included) \[m\].
    pub points: Vec<Vector3<f64>>,
    /// The noise-free surface point each was made from \[m\].
    pub clean: Vec<Vector3<f64>>,
    /// Whether each point is an outlier.
    pub outlier: Vec<bool>,
}

/// Candidates drawn to estimate the largest area density.
const DENSITY_PROBES: usize = 2000;
/// Safety factor on the estimated largest area density.
const DENSITY_MARGIN: f64 = 1.5;

/// Surface area per solid angle of the parametrisation at `u` (central differences).
fn area_density(s: &dyn AnalyticSurface, u: &Vector3<f64>) -> f64 {
    const H: f64 = 1e-5;
    let t1 = if u.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::z()
    };
    let t1 = (t1 - u * u.dot(&t1)).normalize();
    let t2 = u.cross(&t1);
    let d = |t: &Vector3<f64>| {
        (s.surface_point(&(u + t * H).normalize()) - s.surface_point(&(u - t * H).normalize()))
            / (2.0 * H)
    };
    d(&t1).cross(&d(&t2)).norm()
}

fn random_direction(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    loop {
        let v = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(0.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        let n = v.norm();
        if n > 1e-3 && n <= 1.0 {
            return v / n;
        }
    }
}

/// A standard normal number (Box-Muller).
fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random_range(f64::MIN_POSITIVE..1.0);
    let u2: f64 = rng.random_range(0.0..1.0);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Sample `settings.points` points uniformly by area on the surface (`y >= 0`; rejection on
/// the parametrisation's area density), add Gaussian noise along the normal, and replace a
/// fraction by outliers. Deterministic for a seed.
pub fn sample_surface(s: &dyn AnalyticSurface, settings: &SampleSettings) -> SampledCloud {
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    let bound = (0..DENSITY_PROBES)
        .map(|_| area_density(s, &random_direction(&mut rng)))
        .fold(0.0, f64::max)
        * DENSITY_MARGIN;
    let n_out = (settings.outlier_fraction.clamp(0.0, 1.0) * settings.points as f64).round();
    let mut out = SampledCloud {
        points: Vec::with_capacity(settings.points),
        clean: Vec::with_capacity(settings.points),
        outlier: Vec::with_capacity(settings.points),
    };
    while out.points.len() < settings.points {
        let u = random_direction(&mut rng);
        if rng.random_range(0.0..bound) > area_density(s, &u) {
            continue;
        }
        let p = s.surface_point(&u);
        let n = s.normal(&p);
        let is_out = (out.points.len() as f64) < n_out;
        let offset = if is_out {
            let [lo, hi] = settings.outlier_range;
            let side = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            side * rng.random_range(lo..=hi.max(lo))
        } else {
            settings.noise * gaussian(&mut rng)
        };
        out.points.push(p + n * offset);
        out.clean.push(p);
        out.outlier.push(is_out);
    }
    out
}
