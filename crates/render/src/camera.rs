//! Orthographic camera and the world-to-pixel projection.
//!
//! # Pixel convention
//!
//! Image pixel `(i, j)` is column `i` (left to right) and row `j` (**top to bottom**), and covers
//! the half-open square `[i, i + 1) x [j, j + 1)` of image coordinates; its centre is
//! `(i + 1/2, j + 1/2)`. A world point `p` has image coordinates
//!
//! ```text
//! x = cx + (p - c) . r / s,    y = cy - (p - c) . u / s,    depth = (p - c) . d
//! ```
//!
//! with `d` the unit view direction (from the eye into the scene), `u` the up vector made
//! orthogonal to `d`, `r = d x u` (right), `c` the look-at point, `(cx, cy)` its image position
//! and `s` the pixel size \[m\]. Larger depth is farther away. A surface covers a pixel when it
//! covers the pixel's centre (with supersampling `k`, each of the `k x k` sub-pixel centres
//! `(i + (a + 1/2) / k, j + (b + 1/2) / k)` is tested and the colours averaged); a centre exactly
//! on an edge belongs to the triangle on its left or upper side (the top-left rule), so an
//! axis-aligned rectangle from `x0` to `x1` covers the pixel columns whose centre satisfies
//! `x0 <= x < x1`, and two triangles sharing an edge never both cover, nor both miss, a centre.

use crate::error::{Result, direction, positive};
use nalgebra::Vector3;

/// Fraction of the image left free around a fitted body on each side.
pub const DEFAULT_FIT_MARGIN: f64 = 0.05;

/// View direction of [`Camera::oblique`].
pub const OBLIQUE_VIEW: [f64; 3] = [-0.55, -0.75, -0.45];

/// An orthographic camera: a view direction, an up vector and a zoom. By default the view is
/// fitted to the body (all mirror copies), centred, with [`DEFAULT_FIT_MARGIN`] free on each
/// side; `zoom = 2` shows it twice as large. [`Camera::centred_on`] and [`Camera::pixel_size`]
/// fix the view instead (as the tests do).
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    /// View direction, from the eye into the scene (need not be normalised).
    pub direction: Vector3<f64>,
    /// Up on the screen (made orthogonal to `direction`; must not be parallel to it).
    pub up: Vector3<f64>,
    /// Magnification of the fitted view (1 = fit).
    pub zoom: f64,
    /// Look-at point, drawn at the centre of the picture's drawing area; `None` = the centre of
    /// the body's projected bounds.
    pub centre: Option<Vector3<f64>>,
    /// Pixel size \[m\] before zoom; `None` = fit the body into the drawing area.
    pub pixel_size: Option<f64>,
    /// Free fraction of the drawing area on each side when fitting.
    pub margin: f64,
}

impl Camera {
    /// A fitted camera looking along `direction` with `up` pointing up on the screen.
    pub fn new(direction: Vector3<f64>, up: Vector3<f64>) -> Self {
        Self {
            direction,
            up,
            zoom: 1.0,
            centre: None,
            pixel_size: None,
            margin: DEFAULT_FIT_MARGIN,
        }
    }

    /// The oblique view of mamma's pictures of the phantom (axes: `x` medio-lateral, `y`
    /// anterior with the chest wall at `y = 0`, `z` cranio-caudal): from the front, the side
    /// (`+x`) and above, cranial (`+z`) up.
    pub fn oblique() -> Self {
        Self::new(OBLIQUE_VIEW.into(), Vector3::z())
    }

    /// A view with `gravity` (any non-zero vector) pointing down the screen: the oblique
    /// direction made orthogonal to gravity (so the breast is seen from the side; from the
    /// front when gravity is medio-lateral).
    pub fn gravity_down(gravity: Vector3<f64>) -> Self {
        let g = gravity.try_normalize(0.0).unwrap_or_else(Vector3::y);
        let side = |d: Vector3<f64>| d - g * g.dot(&d);
        let d = side(OBLIQUE_VIEW.into());
        let d = if d.norm() > 0.5 {
            d
        } else {
            side(-Vector3::y())
        };
        Self::new(d, -g)
    }

    /// Set the zoom (1 = fit, 2 = twice as large).
    pub fn zoom(mut self, zoom: f64) -> Self {
        self.zoom = zoom;
        self
    }

    /// Look at `centre` instead of the centre of the body's bounds.
    pub fn centred_on(mut self, centre: Vector3<f64>) -> Self {
        self.centre = Some(centre);
        self
    }

    /// Use a fixed pixel size \[m\] instead of fitting (zoom still divides it).
    pub fn pixel_size(mut self, size: f64) -> Self {
        self.pixel_size = Some(size);
        self
    }

    /// Set the free margin fraction used when fitting.
    pub fn margin(mut self, margin: f64) -> Self {
        self.margin = margin;
        self
    }

    /// The orthonormal frame `(right, up, direction)`.
    pub fn frame(&self) -> Result<[Vector3<f64>; 3]> {
        let d = direction("camera direction", &self.direction)?;
        let up = direction("camera up", &self.up)?;
        let u = up - d * d.dot(&up);
        let u = direction("camera up (orthogonal to the direction)", &u).map_err(|_| {
            crate::RenderError::InvalidParameter {
                name: "camera up",
                value: d.cross(&up).norm(),
                reason: "must not be parallel to the view direction",
            }
        })?;
        Ok([d.cross(&u), u, d])
    }

    /// Resolve the camera for a `width x height` drawing area whose centre is at image position
    /// `area_centre`, fitting the points `bounds` (world positions) when no pixel size is given.
    pub fn project(
        &self,
        bounds: &[Vector3<f64>],
        area: [f64; 2],
        area_centre: [f64; 2],
    ) -> Result<Projection> {
        let [r, u, d] = self.frame()?;
        let zoom = positive("camera zoom", self.zoom)?;
        if !(self.margin.is_finite() && (0.0..0.5).contains(&self.margin)) {
            return Err(crate::RenderError::InvalidParameter {
                name: "camera margin",
                value: self.margin,
                reason: "must be in [0, 0.5)",
            });
        }
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in bounds {
            for (k, axis) in [r, u, d].iter().enumerate() {
                lo[k] = lo[k].min(p.dot(axis));
                hi[k] = hi[k].max(p.dot(axis));
            }
        }
        let fitted = lo[0] <= hi[0];
        let centre = match self.centre {
            Some(c) => c,
            None if fitted => r * (0.5 * (lo[0] + hi[0])) + u * (0.5 * (lo[1] + hi[1])) + d * lo[2],
            None => Vector3::zeros(),
        };
        let pixel = match self.pixel_size {
            Some(p) => positive("camera pixel size", p)?,
            None => {
                let free = 1.0 - 2.0 * self.margin;
                let span =
                    ((hi[0] - lo[0]) / (area[0] * free)).max((hi[1] - lo[1]) / (area[1] * free));
                if fitted && span > 0.0 { span } else { 1e-3 }
            }
        } / zoom;
        Ok(Projection {
            right: r,
            up: u,
            direction: d,
            centre,
            image_centre: area_centre,
            pixel_size: pixel,
        })
    }
}

/// A resolved orthographic projection (see the module documentation for the formulas).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projection {
    /// Unit right vector `r`.
    pub right: Vector3<f64>,
    /// Unit up vector `u`.
    pub up: Vector3<f64>,
    /// Unit view direction `d`.
    pub direction: Vector3<f64>,
    /// Look-at point `c` \[m\].
    pub centre: Vector3<f64>,
    /// Image position `(cx, cy)` of `c` \[pixels\].
    pub image_centre: [f64; 2],
    /// Pixel size `s` \[m\].
    pub pixel_size: f64,
}

impl Projection {
    /// Image coordinates `(x, y)` \[pixels\] and depth \[m\] of a world point.
    pub fn to_image(&self, p: &Vector3<f64>) -> [f64; 3] {
        let q = p - self.centre;
        [
            self.image_centre[0] + q.dot(&self.right) / self.pixel_size,
            self.image_centre[1] - q.dot(&self.up) / self.pixel_size,
            q.dot(&self.direction),
        ]
    }

    /// The pixel `(i, j)` containing a world point, if it falls inside a `width x height` image.
    pub fn pixel_of(&self, p: &Vector3<f64>, width: u32, height: u32) -> Option<(u32, u32)> {
        let [x, y, _] = self.to_image(p);
        let (i, j) = (x.floor(), y.floor());
        (i >= 0.0 && j >= 0.0 && i < width as f64 && j < height as f64)
            .then_some((i as u32, j as u32))
    }

    /// A direction in camera coordinates `(right, up, towards the eye)` as a world vector.
    pub fn camera_vector(&self, v: [f64; 3]) -> Vector3<f64> {
        self.right * v[0] + self.up * v[1] - self.direction * v[2]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn looking_down_minus_z_with_y_up_has_x_to_the_right() {
        let cam = Camera::new(-Vector3::z(), Vector3::y());
        let [r, u, _] = cam.frame().unwrap();
        assert_eq!(r, Vector3::x());
        assert_eq!(u, Vector3::y());
    }

    #[test]
    fn gravity_down_points_gravity_down_the_screen() {
        for g in [
            Vector3::y(),
            -Vector3::y(),
            Vector3::x() * 9.81,
            Vector3::new(0.0, 3.0, -4.0),
        ] {
            let [r, u, d] = Camera::gravity_down(g).frame().unwrap();
            let g = g.normalize();
            assert!((u.dot(&g) + 1.0).abs() < 1e-12, "up = -g");
            assert!(d.dot(&g).abs() < 1e-12 && r.dot(&g).abs() < 1e-12);
        }
    }

    #[test]
    fn up_parallel_to_the_direction_is_rejected() {
        let cam = Camera::new(Vector3::z(), Vector3::z() * 2.0);
        assert!(matches!(
            cam.frame(),
            Err(crate::RenderError::InvalidParameter {
                name: "camera up",
                ..
            })
        ));
    }

    #[test]
    fn fitted_view_keeps_the_margin_and_zoom_scales_it() {
        let pts = [Vector3::new(-1.0, -0.5, 0.0), Vector3::new(1.0, 0.5, 0.0)];
        let cam = Camera::new(-Vector3::z(), Vector3::y()).margin(0.1);
        let p = cam.project(&pts, [100.0, 100.0], [50.0, 50.0]).unwrap();
        // width 2 m over 80 free pixels
        assert!((p.pixel_size - 2.0 / 80.0).abs() < 1e-15);
        assert!((p.to_image(&pts[0])[0] - 10.0).abs() < 1e-12);
        assert!((p.to_image(&pts[1])[0] - 90.0).abs() < 1e-12);
        let z = cam
            .zoom(2.0)
            .project(&pts, [100.0, 100.0], [50.0, 50.0])
            .unwrap();
        assert!((z.pixel_size - 1.0 / 80.0).abs() < 1e-15);
    }
}
