//! What is drawn with the body: plates, point clouds, markers and arrows.

use crate::body::Body;
use crate::colour::{Colour, ColourScale};
use crate::error::{RenderError, Result};
use mamma_contact::Plate;
use nalgebra::Vector3;

/// Default opacity of a plate.
pub const DEFAULT_PLATE_OPACITY: f64 = 0.25;

/// An unbounded plate is drawn over the body's extent in its plane plus this fraction.
pub const UNBOUNDED_PLATE_OVERHANG: f64 = 0.05;

/// Default dot radius of a point cloud \[pixels\].
pub const DEFAULT_DOT_RADIUS_PX: f64 = 2.0;

/// Default depth tolerance of dots and markers \[m\]: a point up to this far behind the visible
/// surface still counts as on it (scanned skin points lie on the skin to within the scan's
/// accuracy and the model's error).
pub const DEFAULT_DEPTH_TOLERANCE: f64 = 1e-3;

/// Whether something hidden behind the body is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Visibility {
    /// Depth-tested against the body: hidden behind it (seen through a translucent body with
    /// [`crate::Style::body_opacity`] < 1).
    #[default]
    DepthTested,
    /// Drawn on top of the body, always visible (an X-ray marker).
    OnTop,
}

/// A rectangle of a plate: centre, unit normal, unit in-plane axis `t1` (`t2 = n x t1`) and
/// half-sizes, drawn translucent with an opaque outline.
#[derive(Clone, Debug, PartialEq)]
pub struct PlateQuad {
    /// Centre \[m\].
    pub centre: Vector3<f64>,
    /// Unit normal.
    pub normal: Vector3<f64>,
    /// Unit in-plane axis.
    pub t1: Vector3<f64>,
    /// Half-sizes along `t1`, `t2` \[m\].
    pub half_size: [f64; 2],
    /// Fill colour.
    pub colour: Colour,
    /// Fill opacity in `[0, 1]`.
    pub opacity: f64,
}

impl PlateQuad {
    /// The rectangle of a contact plate at load factor `lambda` (its position `Plate::position`),
    /// with every distinct mirror copy of the body's mirrors (the quarter phantom's ML plate at
    /// `x = 0.625 a` gets its partner at `-0.625 a`; a mirror containing the plate normal maps an
    /// unbounded plate onto itself and adds nothing). An unbounded plate is drawn over the
    /// body's extent in its plane plus [`UNBOUNDED_PLATE_OVERHANG`].
    pub fn from_plate(plate: &Plate, lambda: f64, body: &Body) -> Vec<PlateQuad> {
        let (lo, hi) = body.bounds();
        let (mid, half) = ((lo + hi) * 0.5, (hi - lo) * 0.5);
        let centre = plate.position(lambda);
        let t2 = plate.n.cross(&plate.t1);
        let extent = |t: &Vector3<f64>| {
            (t.x.abs() * half.x + t.y.abs() * half.y + t.z.abs() * half.z)
                * (1.0 + UNBOUNDED_PLATE_OVERHANG)
        };
        let unbounded = !plate.half_size.iter().all(|h| h.is_finite());
        let base = PlateQuad {
            centre: if unbounded {
                // the body's centre projected onto the plane
                mid - plate.n * plate.n.dot(&(mid - centre))
            } else {
                centre
            },
            normal: plate.n,
            t1: plate.t1,
            half_size: if unbounded {
                [extent(&plate.t1), extent(&t2)]
            } else {
                plate.half_size
            },
            colour: Colour::PLATE,
            opacity: DEFAULT_PLATE_OPACITY,
        };
        let mut out: Vec<PlateQuad> = Vec::new();
        for copy in 0..body.n_copies() {
            let q = PlateQuad {
                centre: body.reflect(&base.centre, copy),
                normal: body.reflect_vector(&base.normal, copy),
                t1: body.reflect_vector(&base.t1, copy),
                ..base.clone()
            };
            let size = (hi - lo).norm();
            let same = |o: &PlateQuad| {
                (o.centre - q.centre).norm() <= 1e-9 * size
                    && o.normal.dot(&q.normal).abs() > 1.0 - 1e-12
            };
            let shifted_in_plane = unbounded
                && out.iter().any(|o| {
                    o.normal.dot(&q.normal).abs() > 1.0 - 1e-12
                        && o.normal.dot(&(o.centre - q.centre)).abs() <= 1e-9 * size
                });
            if !out.iter().any(same) && !shifted_in_plane {
                out.push(q);
            }
        }
        out
    }

    /// The four corners, counter-clockwise about the normal.
    pub fn corners(&self) -> [Vector3<f64>; 4] {
        let t2 = self.normal.cross(&self.t1);
        let (a, b) = (self.t1 * self.half_size[0], t2 * self.half_size[1]);
        [
            self.centre - a - b,
            self.centre + a - b,
            self.centre + a + b,
            self.centre - a + b,
        ]
    }
}

/// How the dots of a point cloud are coloured.
#[derive(Clone, Debug, PartialEq)]
pub enum DotColour {
    /// One colour.
    Uniform(Colour),
    /// A value per point through a colour scale (shown in the colour bar when the body has no
    /// field).
    Values {
        /// One value per point.
        values: Vec<f64>,
        /// The scale.
        scale: ColourScale,
    },
}

/// Points drawn as dots of a fixed screen radius.
#[derive(Clone, Debug, PartialEq)]
pub struct PointCloud {
    /// Positions \[m\].
    pub points: Vec<Vector3<f64>>,
    /// Colouring.
    pub colour: DotColour,
    /// Dot radius \[pixels\].
    pub radius_px: f64,
    /// Depth tolerance \[m\] (see [`DEFAULT_DEPTH_TOLERANCE`]).
    pub depth_tolerance: f64,
    /// Depth test against the body or always on top.
    pub visibility: Visibility,
}

impl PointCloud {
    /// Dots of one colour, depth-tested.
    pub fn uniform(points: Vec<Vector3<f64>>, colour: Colour) -> Self {
        Self {
            points,
            colour: DotColour::Uniform(colour),
            radius_px: DEFAULT_DOT_RADIUS_PX,
            depth_tolerance: DEFAULT_DEPTH_TOLERANCE,
            visibility: Visibility::DepthTested,
        }
    }

    /// Dots coloured by a value each (e.g. the distance to the skin from
    /// `mamma_tracking::SkinSurface::compare`).
    pub fn coloured(
        points: Vec<Vector3<f64>>,
        values: Vec<f64>,
        scale: ColourScale,
    ) -> Result<Self> {
        if values.len() != points.len() {
            return Err(RenderError::ValueCount {
                what: "point cloud values",
                expected: points.len(),
                got: values.len(),
            });
        }
        Ok(Self {
            colour: DotColour::Values { values, scale },
            ..Self::uniform(points, Colour::BLACK)
        })
    }

    /// Set the dot radius \[pixels\].
    pub fn radius(mut self, px: f64) -> Self {
        self.radius_px = px;
        self
    }

    /// Set the visibility.
    pub fn visibility(mut self, v: Visibility) -> Self {
        self.visibility = v;
        self
    }
}

/// A marked material point (a tumour): a shaded sphere of a world radius, at least
/// `min_radius_px` on screen, with a dark outline.
#[derive(Clone, Debug, PartialEq)]
pub struct Marker {
    /// Centre \[m\].
    pub centre: Vector3<f64>,
    /// Radius \[m\].
    pub radius: f64,
    /// Smallest drawn radius \[pixels\].
    pub min_radius_px: f64,
    /// Colour.
    pub colour: Colour,
    /// Depth test against the body or always on top.
    pub visibility: Visibility,
}

impl Marker {
    /// A depth-tested red sphere.
    pub fn sphere(centre: Vector3<f64>, radius: f64) -> Self {
        Self {
            centre,
            radius,
            min_radius_px: 3.0,
            colour: Colour::RED,
            visibility: Visibility::DepthTested,
        }
    }

    /// Set the colour.
    pub fn colour(mut self, c: Colour) -> Self {
        self.colour = c;
        self
    }

    /// Set the visibility.
    pub fn visibility(mut self, v: Visibility) -> Self {
        self.visibility = v;
        self
    }
}

/// An arrow drawn on top of everything (e.g. the direction of gravity): from a world point
/// along a world vector, projected onto the screen. An arrow along the view direction is drawn
/// as a circle with a cross (pointing away) or a dot (pointing at the viewer).
#[derive(Clone, Debug, PartialEq)]
pub struct Arrow {
    /// Tail \[m\].
    pub from: Vector3<f64>,
    /// Tail to head \[m\].
    pub vector: Vector3<f64>,
    /// Colour.
    pub colour: Colour,
    /// Line width \[pixels\].
    pub width_px: f64,
    /// Text drawn beside the tail (e.g. "g").
    pub label: Option<String>,
}

impl Arrow {
    /// A black arrow, 3 pixels wide.
    pub fn new(from: Vector3<f64>, vector: Vector3<f64>) -> Self {
        Self {
            from,
            vector,
            colour: Colour::BLACK,
            width_px: 3.0,
            label: None,
        }
    }
}
