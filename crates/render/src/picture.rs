//! A picture of a body with its overlays, and the rendering pipeline.
//!
//! 1. **Body layer**: every triangle of every mirror copy, z-buffered, Gouraud-shaded
//!    (`ambient + diffuse |n . l|` at the corners, `l` the light direction fixed to the camera),
//!    coloured by the field (interpolated value, then the colour map) or the skin colour; then the
//!    element edges, depth-tested against the body with a bias towards the eye.
//! 2. **Content layer**: markers (shaded spheres) and point clouds (dots), z-buffered among
//!    themselves. In front of the body they are drawn as they are; behind it they are seen
//!    through the body with `1 - body_opacity` (so not at all with the default opaque body).
//!    [`Visibility::OnTop`] items go to a third layer drawn over everything.
//! 3. **Plates**: translucent rectangles, far to near, each blended where it is in front of the
//!    body and the content, with an opaque outline.
//! 4. Arrows and the gravity indicator on top; the `k x k` samples of each pixel averaged
//!    (supersampling); then the colour bar, its ticks and labels, and the caption at pixel level.

use crate::body::Body;
use crate::camera::{Camera, Projection};
use crate::colour::{Colour, ColourScale, Lut, ticks};
use crate::error::{RenderError, Result, positive};
use crate::overlay::{Arrow, DotColour, Marker, PlateQuad, PointCloud, Visibility};
use crate::raster::{Layer, Rgb, blend, cover_disc, cover_segment, cover_triangle};
use crate::text::{LINE_HEIGHT, char_width, draw_text, text_width};
use image::RgbImage;
use nalgebra::Vector3;
use std::path::Path;

/// Largest image side \[pixels\].
pub const MAX_IMAGE_SIDE: u32 = 16384;

/// Largest supersampling factor.
pub const MAX_SUPERSAMPLING: u32 = 8;

/// Most samples of a picture (`width x height x supersampling^2`): each costs 20 bytes per
/// layer, with up to three layers (body, content, on top), so at most 2 GB.
pub const MAX_SAMPLES: u64 = 1 << 25;

/// Smallest image height that has room for a colour bar \[pixels\] (the bar is 3/5 of it, with
/// the title line above).
pub const MIN_COLOUR_BAR_IMAGE_HEIGHT: u32 = 64;

/// Width of the colour bar \[pixels\].
pub const COLOUR_BAR_WIDTH: u32 = 16;

/// Length of the gravity indicator's arrow \[pixels\].
pub const GRAVITY_ARROW_PX: f64 = 60.0;

/// Element-edge lines.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineStyle {
    /// Colour.
    pub colour: Colour,
    /// Width \[pixels\].
    pub width_px: f64,
}

impl Default for LineStyle {
    fn default() -> Self {
        Self {
            colour: Colour::DARK_GREY,
            width_px: 1.0,
        }
    }
}

/// Colours, lighting and quality.
#[derive(Clone, Debug, PartialEq)]
pub struct Style {
    /// Background colour.
    pub background: Colour,
    /// Skin colour without a field.
    pub body_colour: Colour,
    /// Body opacity in `[0, 1]` against what is behind it (markers and points inside): 1 hides
    /// them, lower shows them through the skin with `1 - body_opacity` of their colour. The body
    /// is always opaque against the background.
    pub body_opacity: f64,
    /// Ambient light in `[0, 1]`.
    pub ambient: f64,
    /// Diffuse (Lambert) light in `[0, 1]`.
    pub diffuse: f64,
    /// Direction towards the light in camera coordinates `(right, up, towards the eye)`.
    pub light: [f64; 3],
    /// Element edges, if drawn.
    pub mesh_lines: Option<LineStyle>,
    /// Samples per pixel along each axis (1 = no antialiasing).
    pub supersampling: u32,
    /// Depth bias of the mesh lines and plates towards the eye, as a fraction of the body's size
    /// (its bounding-box diagonal).
    pub line_depth_bias: f64,
}

impl Default for Style {
    fn default() -> Self {
        Self {
            background: Colour::WHITE,
            body_colour: Colour::SKIN,
            body_opacity: 1.0,
            ambient: 0.35,
            diffuse: 0.65,
            light: [-0.3, 0.4, 1.0],
            mesh_lines: None,
            supersampling: 3,
            line_depth_bias: 5e-3,
        }
    }
}

/// Placement of the colour bar in the image, with the range it shows.
#[derive(Clone, Debug, PartialEq)]
pub struct ColourBarLayout {
    /// Left column of the bar.
    pub x: u32,
    /// Top row of the bar (the high end, `range[1]`).
    pub y: u32,
    /// Width \[pixels\].
    pub width: u32,
    /// Height \[pixels\]; the bottom row `y + height - 1` is the low end, `range[0]`.
    pub height: u32,
    /// The value range (data unit).
    pub range: [f64; 2],
}

/// A rendered picture and the projection that made it (to relate pixels and world points).
#[derive(Clone, Debug)]
pub struct Rendered {
    /// The image.
    pub image: RgbImage,
    /// World to image coordinates.
    pub projection: Projection,
    /// The colour bar, if one was drawn.
    pub colour_bar: Option<ColourBarLayout>,
}

impl Rendered {
    /// The PNG encoding of the image, at the encoder's default compression. `Best` spent 3-4x
    /// as long in deflate (0.37-0.47 s of a one-thread `mamma demo`, against 0.11 s) for files
    /// 1 % smaller (the demo's seven pictures: 397,974 against 402,098 bytes; 2026-12-24).
    pub fn png_bytes(&self) -> Result<Vec<u8>> {
        use image::ImageEncoder;
        use image::codecs::png::{CompressionType, FilterType, PngEncoder};
        let mut out = Vec::new();
        let (w, h) = self.image.dimensions();
        PngEncoder::new_with_quality(&mut out, CompressionType::Default, FilterType::Adaptive)
            .write_image(self.image.as_raw(), w, h, image::ExtendedColorType::Rgb8)?;
        Ok(out)
    }

    /// Write the PNG atomically: to a temporary file beside `path`, then renamed over it, so a
    /// reader sees the old file or the complete new one.
    pub fn write_png(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let bytes = self.png_bytes()?;
        let io = |source| RenderError::Io {
            path: path.to_path_buf(),
            source,
        };
        let name = path
            .file_name()
            .ok_or_else(|| io(std::io::ErrorKind::InvalidInput.into()))?;
        let tmp = path.with_file_name(format!(
            ".{}.tmp-{}",
            name.to_string_lossy(),
            std::process::id()
        ));
        let written = std::fs::write(&tmp, &bytes).and_then(|_| std::fs::rename(&tmp, path));
        if written.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        written.map_err(io)
    }
}

/// A picture of a body: camera, size, style, field and overlays. Build it, then [`render`].
///
/// [`render`]: Picture::render
#[derive(Clone, Debug)]
pub struct Picture<'a> {
    body: &'a Body,
    camera: Camera,
    size: [u32; 2],
    style: Style,
    field: Option<(Vec<f64>, ColourScale)>,
    plates: Vec<PlateQuad>,
    clouds: Vec<PointCloud>,
    markers: Vec<Marker>,
    arrows: Vec<Arrow>,
    gravity: Option<Vector3<f64>>,
    caption: Option<String>,
}

impl<'a> Picture<'a> {
    /// A 640 x 480 picture of `body` seen along `-z` with `y` up, default style.
    pub fn new(body: &'a Body) -> Self {
        Self {
            body,
            camera: Camera::new(-Vector3::z(), Vector3::y()),
            size: [640, 480],
            style: Style::default(),
            field: None,
            plates: Vec::new(),
            clouds: Vec::new(),
            markers: Vec::new(),
            arrows: Vec::new(),
            gravity: None,
            caption: None,
        }
    }

    /// Set the camera.
    pub fn camera(mut self, camera: Camera) -> Self {
        self.camera = camera;
        self
    }

    /// Set the image size \[pixels\].
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.size = [width, height];
        self
    }

    /// Set the style.
    pub fn style(mut self, style: Style) -> Self {
        self.style = style;
        self
    }

    /// Colour the skin by `values` (one per surface vertex, e.g. [`crate::Quantity::sample`] or
    /// [`Body::sample`]) with a colour bar.
    pub fn field(mut self, values: Vec<f64>, scale: ColourScale) -> Result<Self> {
        let n = self.body.surface().vertices.len();
        if values.len() != n {
            return Err(RenderError::ValueCount {
                what: "body field",
                expected: n,
                got: values.len(),
            });
        }
        self.field = Some((values, scale));
        Ok(self)
    }

    /// Add a plate rectangle.
    pub fn plate(mut self, plate: PlateQuad) -> Self {
        self.plates.push(plate);
        self
    }

    /// Add a contact plate at load factor `lambda` with its mirror copies
    /// ([`PlateQuad::from_plate`]).
    pub fn contact_plate(mut self, plate: &mamma_contact::Plate, lambda: f64) -> Self {
        self.plates
            .extend(PlateQuad::from_plate(plate, lambda, self.body));
        self
    }

    /// Add a point cloud.
    pub fn points(mut self, cloud: PointCloud) -> Self {
        self.clouds.push(cloud);
        self
    }

    /// Add a marker.
    pub fn marker(mut self, marker: Marker) -> Self {
        self.markers.push(marker);
        self
    }

    /// Add an arrow.
    pub fn arrow(mut self, arrow: Arrow) -> Self {
        self.arrows.push(arrow);
        self
    }

    /// Show the direction of gravity (an acceleration vector, any length): an arrow of
    /// [`GRAVITY_ARROW_PX`] labelled `g` in the lower left corner, along the vector's projection
    /// on the screen.
    pub fn gravity(mut self, acceleration: Vector3<f64>) -> Self {
        self.gravity = Some(acceleration);
        self
    }

    /// A line of text in the upper left corner.
    pub fn caption(mut self, text: impl Into<String>) -> Self {
        self.caption = Some(text.into());
        self
    }

    /// Render.
    pub fn render(&self) -> Result<Rendered> {
        self.validate()?;
        let [w, h] = self.size;
        let k = self.style.supersampling;
        let bar = self.colour_bar_source();
        let bar_labels = bar.map(|(values, scale)| bar_labels(values, scale));
        let reserve = bar_labels
            .as_ref()
            .filter(|l| h >= MIN_COLOUR_BAR_IMAGE_HEIGHT && w >= l.reserve)
            .map_or(0, |l| l.reserve);
        let top = if self.caption.is_some() {
            LINE_HEIGHT + 8
        } else {
            0
        };
        let area = [
            (w.saturating_sub(reserve)).max(1) as f64,
            (h - top.min(h - 1)) as f64,
        ];
        let centre = [0.5 * area[0], top.min(h - 1) as f64 + 0.5 * area[1]];
        let projection = self
            .camera
            .project(&self.body.all_vertices(), area, centre)?;
        let sampler = Sampler {
            p: projection,
            k: k as f64,
            w: (w * k) as usize,
            h: (h * k) as usize,
            area: [
                0.0,
                (h - area[1] as u32) as f64 * k as f64,
                area[0] * k as f64,
                (h * k) as f64,
            ],
        };
        let light = projection
            .camera_vector(self.style.light)
            .try_normalize(0.0)
            .unwrap_or(-projection.direction);
        let mut body = Layer::new(sampler.w, sampler.h, self.style.background.rgb());
        self.draw_body(&sampler, &light, &mut body);
        self.draw_mesh_lines(&sampler, &mut body);
        let (content, on_top) = self.draw_content(&sampler, &light);
        self.composite(&mut body, content.as_ref(), on_top.as_ref());
        let mut out = body;
        self.draw_plates(&sampler, &mut out);
        let gravity = self.gravity.map(|g| (g, gravity_arrow(&sampler, &g, &out)));
        self.draw_arrows(&sampler, &mut out, gravity);
        let mut image = resolve(&out, w, h, k);
        self.draw_labels(&sampler, &mut image, gravity.map(|(_, a)| a));
        let colour_bar = match (bar, bar_labels) {
            (Some((_, scale)), Some(labels))
                if h >= MIN_COLOUR_BAR_IMAGE_HEIGHT && w >= labels.reserve =>
            {
                Some(draw_colour_bar(&mut image, scale, &labels))
            }
            _ => None,
        };
        if let Some(c) = &self.caption {
            draw_text(&mut image, 6, 4, c, Colour::BLACK);
        }
        Ok(Rendered {
            image,
            projection,
            colour_bar,
        })
    }

    fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("image width", self.size[0]),
            ("image height", self.size[1]),
        ] {
            if v == 0 || v > MAX_IMAGE_SIDE {
                return Err(RenderError::InvalidParameter {
                    name,
                    value: v as f64,
                    reason: "must be between 1 and 16384 pixels",
                });
            }
        }
        let k = self.style.supersampling;
        if k == 0 || k > MAX_SUPERSAMPLING {
            return Err(RenderError::InvalidParameter {
                name: "supersampling",
                value: k as f64,
                reason: "must be between 1 and 8",
            });
        }
        let samples = self.size[0] as u64 * self.size[1] as u64 * (k * k) as u64;
        if samples > MAX_SAMPLES {
            return Err(RenderError::InvalidParameter {
                name: "width x height x supersampling^2",
                value: samples as f64,
                reason: "must be at most 2^25 samples (2 GB of buffers)",
            });
        }
        let s = &self.style;
        for (name, v) in [
            ("body opacity", s.body_opacity),
            ("ambient", s.ambient),
            ("diffuse", s.diffuse),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(RenderError::InvalidParameter {
                    name,
                    value: v,
                    reason: "must be in [0, 1]",
                });
            }
        }
        if let Some(l) = &s.mesh_lines {
            positive("mesh line width", l.width_px)?;
        }
        for c in &self.clouds {
            positive("dot radius", c.radius_px)?;
        }
        for m in &self.markers {
            positive("marker radius", m.radius)?;
        }
        if !(s.line_depth_bias.is_finite() && s.line_depth_bias >= 0.0) {
            return Err(RenderError::InvalidParameter {
                name: "line depth bias",
                value: s.line_depth_bias,
                reason: "must be finite and >= 0",
            });
        }
        Ok(())
    }

    /// The values and scale the colour bar shows: the body's field, else the first point cloud
    /// coloured by values.
    fn colour_bar_source(&self) -> Option<(&[f64], &ColourScale)> {
        self.field
            .as_ref()
            .map(|(v, s)| (v.as_slice(), s))
            .or_else(|| {
                self.clouds.iter().find_map(|c| match &c.colour {
                    DotColour::Values { values, scale } => Some((values.as_slice(), scale)),
                    DotColour::Uniform(_) => None,
                })
            })
    }

    fn draw_body(&self, s: &Sampler, light: &Vector3<f64>, layer: &mut Layer) {
        let surface = self.body.surface();
        let field = self
            .field
            .as_ref()
            .map(|(v, scale)| (v, Lut::new(scale, scale.resolve(v))));
        let base = self.style.body_colour.rgb();
        for copy in 0..self.body.n_copies() {
            let verts: Vec<[f64; 3]> = surface
                .vertices
                .iter()
                .map(|v| s.to_samples(&self.body.reflect(v, copy)))
                .collect();
            for (t, tri) in surface.triangles.iter().enumerate() {
                let v = tri.map(|i| verts[i as usize]);
                let shade = self.body.corner_normals()[t].map(|n| {
                    let n = self.body.reflect_vector(&n, copy);
                    self.style.ambient + self.style.diffuse * n.dot(light).abs()
                });
                let values = tri.map(|i| field.as_ref().map_or(0.0, |(f, _)| f[i as usize]));
                cover_triangle(s.w, s.h, v.map(|p| [p[0], p[1]]), |i, j, l| {
                    let z = l[0] * v[0][2] + l[1] * v[1][2] + l[2] * v[2][2];
                    let k = j * s.w + i;
                    if z < layer.depth[k] {
                        let light = (l[0] * shade[0] + l[1] * shade[1] + l[2] * shade[2]) as f32;
                        let c = match &field {
                            Some((_, lut)) => {
                                lut.rgb(l[0] * values[0] + l[1] * values[1] + l[2] * values[2])
                            }
                            None => base,
                        };
                        layer.test_and_set(k, z, c.map(|x| (x * light).min(1.0)));
                    }
                });
            }
        }
    }

    /// The depth bias of lines and plates \[m\].
    fn depth_bias(&self) -> f64 {
        let (lo, hi) = self.body.bounds();
        self.style.line_depth_bias * (hi - lo).norm()
    }

    fn draw_mesh_lines(&self, s: &Sampler, layer: &mut Layer) {
        let Some(style) = self.style.mesh_lines else {
            return;
        };
        let bias = self.depth_bias();
        let colour = style.colour.rgb();
        let hw = 0.5 * style.width_px * s.k;
        for copy in 0..self.body.n_copies() {
            for line in self.body.edges() {
                let pts: Vec<[f64; 3]> = line
                    .iter()
                    .map(|p| s.to_samples(&self.body.reflect(p, copy)))
                    .collect();
                for seg in pts.windows(2) {
                    let (a, b) = (seg[0], seg[1]);
                    cover_segment(s.w, s.h, [a[0], a[1]], [b[0], b[1]], hw, |i, j, t| {
                        let k = j * s.w + i;
                        let z = a[2] + t * (b[2] - a[2]) - bias;
                        if z <= layer.depth[k] && layer.depth[k].is_finite() {
                            layer.colour[k] = colour;
                        }
                    });
                }
            }
        }
    }

    /// The depth-tested and the on-top content layers (allocated only when used).
    fn draw_content(&self, s: &Sampler, light: &Vector3<f64>) -> (Option<Layer>, Option<Layer>) {
        let mut layers: [Option<Layer>; 2] = [None, None];
        fn layer<'l>(
            layers: &'l mut [Option<Layer>; 2],
            v: Visibility,
            s: &Sampler,
        ) -> &'l mut Layer {
            layers[(v == Visibility::OnTop) as usize]
                .get_or_insert_with(|| Layer::new(s.w, s.h, [0.0; 3]))
        }
        for m in &self.markers {
            draw_marker(
                s,
                m,
                light,
                &self.style,
                layer(&mut layers, m.visibility, s),
            );
        }
        for c in &self.clouds {
            draw_cloud(s, c, layer(&mut layers, c.visibility, s));
        }
        let [content, on_top] = layers;
        (content, on_top)
    }

    /// Compose the content into the body layer (in place): content in front of the body as it
    /// is, behind it seen through the body (`1 - body_opacity` of its colour); the on-top layer
    /// over everything. The body itself is opaque against the background. The depth kept is
    /// the nearest of body and content.
    fn composite(&self, body: &mut Layer, content: Option<&Layer>, on_top: Option<&Layer>) {
        let alpha = self.style.body_opacity as f32;
        if let Some(content) = content {
            for k in 0..body.colour.len() {
                let (bd, cd) = (body.depth[k], content.depth[k]);
                if cd < bd {
                    body.colour[k] = content.colour[k];
                    body.depth[k] = cd;
                } else if cd.is_finite() {
                    body.colour[k] = blend(content.colour[k], body.colour[k], alpha);
                }
            }
        }
        if let Some(top) = on_top {
            for k in 0..body.colour.len() {
                if top.depth[k].is_finite() {
                    body.colour[k] = top.colour[k];
                }
            }
        }
    }

    /// Plates far to near. A plate counts as in front of a surface up to the line depth bias
    /// behind it, so that the skin in contact (penetrating by the contact tolerance) is tinted
    /// evenly instead of z-fighting with the plate.
    fn draw_plates(&self, s: &Sampler, out: &mut Layer) {
        let mut order: Vec<&PlateQuad> = self.plates.iter().collect();
        let depth = |p: &PlateQuad| s.to_samples(&p.centre)[2];
        order.sort_by(|a, b| depth(b).total_cmp(&depth(a)));
        let bias = self.depth_bias();
        for plate in order {
            let c = plate.corners().map(|p| {
                let [x, y, z] = s.to_samples(&p);
                [x, y, z - bias]
            });
            let fill = plate.colour.rgb();
            let alpha = plate.opacity.clamp(0.0, 1.0) as f32;
            for tri in [[c[0], c[1], c[2]], [c[0], c[2], c[3]]] {
                cover_triangle(s.w, s.h, tri.map(|p| [p[0], p[1]]), |i, j, l| {
                    let k = j * s.w + i;
                    let z = l[0] * tri[0][2] + l[1] * tri[1][2] + l[2] * tri[2][2];
                    if z < out.depth[k] {
                        out.colour[k] = blend(out.colour[k], fill, alpha);
                    }
                });
            }
            let edge = fill.map(|x| x * 0.6);
            for e in 0..4 {
                let (a, b) = (c[e], c[(e + 1) % 4]);
                cover_segment(
                    s.w,
                    s.h,
                    [a[0], a[1]],
                    [b[0], b[1]],
                    0.75 * s.k,
                    |i, j, t| {
                        let k = j * s.w + i;
                        if a[2] + t * (b[2] - a[2]) < out.depth[k] {
                            out.colour[k] = edge;
                        }
                    },
                );
            }
        }
    }

    fn draw_arrows(&self, s: &Sampler, out: &mut Layer, gravity: Option<(Vector3<f64>, Segment)>) {
        for a in &self.arrows {
            let p = s.to_samples(&a.from);
            let q = s.to_samples(&(a.from + a.vector));
            let towards = a.vector.dot(&s.p.direction) < 0.0;
            draw_arrow_2d(
                s,
                out,
                [p[0], p[1]],
                [q[0], q[1]],
                a.width_px,
                a.colour.rgb(),
                towards,
            );
        }
        if let Some((g, (tail, head))) = gravity {
            let towards = g.dot(&s.p.direction) < 0.0;
            draw_arrow_2d(s, out, tail, head, 3.0, [0.0; 3], towards);
        }
    }

    /// Arrow labels above the tail; the gravity indicator's `g` beside its middle.
    fn draw_labels(&self, s: &Sampler, image: &mut RgbImage, gravity: Option<Segment>) {
        let mut labels: Vec<([f64; 2], &str)> = self
            .arrows
            .iter()
            .filter_map(|a| a.label.as_deref().map(|t| (s.to_samples(&a.from), t)))
            .map(|(p, t)| ([p[0], p[1]], t))
            .collect();
        if let Some((tail, head)) = gravity {
            let beside = [
                0.5 * (tail[0] + head[0]) + 6.0 * s.k,
                0.5 * (tail[1] + head[1]) + (0.5 * LINE_HEIGHT as f64 + 2.0) * s.k,
            ];
            labels.push((beside, "g"));
        }
        for (p, text) in labels {
            let (x, y) = (p[0] / s.k, p[1] / s.k);
            draw_text(
                image,
                x as i64 + 6,
                y as i64 - LINE_HEIGHT as i64 - 2,
                text,
                Colour::BLACK,
            );
        }
    }
}

/// The projection in sample coordinates (`k` samples per pixel), with the drawing area
/// `[x0, y0, x1, y1]` (the image less the caption and the colour bar) in samples.
struct Sampler {
    p: Projection,
    k: f64,
    w: usize,
    h: usize,
    area: [f64; 4],
}

/// Tail and head of an arrow in sample coordinates.
type Segment = ([f64; 2], [f64; 2]);

/// The gravity indicator: an arrow of [`GRAVITY_ARROW_PX`] along the acceleration's projection
/// on the screen, in the corner of the drawing area where the picture so far (`occupied`) has
/// the fewest drawn samples (lower left, upper left, lower right, upper right on ties).
fn gravity_arrow(s: &Sampler, g: &Vector3<f64>, occupied: &Layer) -> Segment {
    let d = [g.dot(&s.p.right), -g.dot(&s.p.up)];
    let len = d[0].hypot(d[1]);
    let d = if len > 1e-9 * g.norm() {
        [d[0] / len, d[1] / len]
    } else {
        [0.0, 0.0]
    };
    let l = GRAVITY_ARROW_PX * s.k;
    let inset = 0.62 * l;
    let [x0, y0, x1, y1] = s.area;
    let corners = [
        [x0 + inset, y1 - inset],
        [x0 + inset, y0 + inset],
        [x1 - inset, y1 - inset],
        [x1 - inset, y0 + inset],
    ];
    let drawn = |c: &[f64; 2]| {
        let (i0, j0) = (
            (c[0] - 0.5 * l).max(0.0) as usize,
            (c[1] - 0.5 * l).max(0.0) as usize,
        );
        let (i1, j1) = (
            ((c[0] + 0.5 * l) as usize).min(s.w),
            ((c[1] + 0.5 * l) as usize).min(s.h),
        );
        (j0..j1)
            .flat_map(|j| (i0..i1).map(move |i| j * s.w + i))
            .filter(|&k| occupied.depth[k].is_finite())
            .count()
    };
    let c = corners
        .iter()
        .min_by_key(|c| drawn(c))
        .copied()
        .unwrap_or(corners[0]);
    (
        [c[0] - 0.5 * l * d[0], c[1] - 0.5 * l * d[1]],
        [c[0] + 0.5 * l * d[0], c[1] + 0.5 * l * d[1]],
    )
}

impl Sampler {
    fn to_samples(&self, p: &Vector3<f64>) -> [f64; 3] {
        let [x, y, z] = self.p.to_image(p);
        [x * self.k, y * self.k, z]
    }
}

fn draw_marker(s: &Sampler, m: &Marker, light: &Vector3<f64>, style: &Style, layer: &mut Layer) {
    let [x, y, z] = s.to_samples(&m.centre);
    let r_px = (m.radius / s.p.pixel_size).max(m.min_radius_px);
    let r = r_px * s.k;
    let r_world = r_px * s.p.pixel_size;
    let l = [
        light.dot(&s.p.right),
        light.dot(&s.p.up),
        -light.dot(&s.p.direction),
    ];
    let base = m.colour.rgb();
    cover_disc(s.w, s.h, [x, y], r, |i, j, dx, dy| {
        let (u, v) = (dx / r, -dy / r);
        let rho2 = (u * u + v * v).min(1.0);
        let h = (1.0 - rho2).sqrt();
        let lambert = (u * l[0] + v * l[1] + h * l[2]).max(0.0);
        let shade = (style.ambient + style.diffuse * lambert) as f32;
        let c = if rho2 > MARKER_OUTLINE * MARKER_OUTLINE {
            [0.1; 3]
        } else {
            base.map(|b| (b * shade).min(1.0))
        };
        layer.test_and_set(j * s.w + i, z - r_world * h, c);
    });
}

/// Markers are outlined beyond this fraction of their radius.
const MARKER_OUTLINE: f64 = 0.85;

fn draw_cloud(s: &Sampler, c: &PointCloud, layer: &mut Layer) {
    let r = c.radius_px * s.k;
    let (values, scale) = match &c.colour {
        DotColour::Values { values, scale } => (Some(values), Some(scale)),
        DotColour::Uniform(_) => (None, None),
    };
    let range = values.zip(scale).map(|(v, sc)| sc.resolve(v));
    for (n, p) in c.points.iter().enumerate() {
        let colour = match (&c.colour, range) {
            (DotColour::Values { values, scale }, Some(range)) => scale.colour(range, values[n]),
            (DotColour::Uniform(col), _) => *col,
            _ => Colour::NO_DATA,
        }
        .rgb();
        let [x, y, z] = s.to_samples(p);
        let z = z - c.depth_tolerance;
        cover_disc(s.w, s.h, [x, y], r, |i, j, _, _| {
            layer.test_and_set(j * s.w + i, z, colour);
        });
    }
}

/// An arrow from `tail` to `head` (sample coordinates), or the symbol of an arrow along the
/// view direction (a circle with a dot when it points at the viewer, a cross otherwise).
fn draw_arrow_2d(
    s: &Sampler,
    out: &mut Layer,
    tail: [f64; 2],
    head: [f64; 2],
    width_px: f64,
    c: Rgb,
    towards: bool,
) {
    let hw = 0.5 * width_px * s.k;
    let d = [head[0] - tail[0], head[1] - tail[1]];
    let len = d[0].hypot(d[1]);
    let mut put = |i: usize, j: usize| out.colour[j * s.w + i] = c;
    if len < 4.0 * s.k {
        let mid = [0.5 * (tail[0] + head[0]), 0.5 * (tail[1] + head[1])];
        let r = 10.0 * s.k;
        cover_disc(s.w, s.h, mid, r, |i, j, dx, dy| {
            let rho = dx.hypot(dy);
            let on_cross = !towards && (dx.abs() - dy.abs()).abs() < hw * std::f64::consts::SQRT_2;
            if rho > r - 2.0 * hw || (towards && rho < 3.0 * hw) || on_cross {
                put(i, j);
            }
        });
        return;
    }
    let u = [d[0] / len, d[1] / len];
    let head_len = (5.0 * width_px * s.k).min(0.5 * len);
    let base = [head[0] - u[0] * head_len, head[1] - u[1] * head_len];
    cover_segment(s.w, s.h, tail, base, hw, |i, j, _| put(i, j));
    let n = [-u[1] * 0.5 * head_len, u[0] * 0.5 * head_len];
    let tri = [
        head,
        [base[0] + n[0], base[1] + n[1]],
        [base[0] - n[0], base[1] - n[1]],
    ];
    cover_triangle(s.w, s.h, tri, |i, j, _| put(i, j));
}

/// Average the `k x k` samples of each pixel.
fn resolve(layer: &Layer, w: u32, h: u32, k: u32) -> RgbImage {
    let (k, sw) = (k as usize, layer.w);
    let norm = 1.0 / (k * k) as f32;
    RgbImage::from_fn(w, h, |i, j| {
        let mut acc = [0f32; 3];
        for b in 0..k {
            for a in 0..k {
                let c = layer.colour[(j as usize * k + b) * sw + i as usize * k + a];
                for m in 0..3 {
                    acc[m] += c[m];
                }
            }
        }
        image::Rgb(acc.map(|v| (v * norm * 255.0).round().clamp(0.0, 255.0) as u8))
    })
}

/// Tick labels of a colour bar and the image width they need on the right.
struct BarLabels {
    range: [f64; 2],
    ticks: Vec<(f64, String)>,
    reserve: u32,
}

fn bar_labels(values: &[f64], scale: &ColourScale) -> BarLabels {
    let range = scale.resolve(values);
    let f = scale.display_scale;
    let (lo, hi) = if f >= 0.0 {
        (range[0] * f, range[1] * f)
    } else {
        (range[1] * f, range[0] * f)
    };
    let (values, decimals) = ticks(lo, hi);
    let ticks: Vec<(f64, String)> = values
        .into_iter()
        .map(|v| (v / f, format!("{v:.decimals$}")))
        .collect();
    let widest = ticks.iter().map(|(_, t)| text_width(t)).max().unwrap_or(0);
    BarLabels {
        range,
        ticks,
        reserve: 12 + COLOUR_BAR_WIDTH + 6 + widest + 2 * char_width(),
    }
}

fn draw_colour_bar(
    image: &mut RgbImage,
    scale: &ColourScale,
    labels: &BarLabels,
) -> ColourBarLayout {
    let (w, h) = image.dimensions();
    let height = (h * 3 / 5).max(2);
    let x = w.saturating_sub(labels.reserve) + 12;
    let y = (h - height) / 2;
    let layout = ColourBarLayout {
        x,
        y,
        width: COLOUR_BAR_WIDTH,
        height,
        range: labels.range,
    };
    let put = |image: &mut RgbImage, i: u32, j: u32, c: Colour| {
        if i < w && j < h {
            image.put_pixel(i, j, image::Rgb(c.0));
        }
    };
    for r in 0..height {
        let t = (height - 1 - r) as f64 / (height - 1) as f64;
        let c = scale.map.at(t);
        for i in x..x + COLOUR_BAR_WIDTH {
            put(image, i, y + r, c);
        }
    }
    for i in x - 1..=x + COLOUR_BAR_WIDTH {
        put(image, i, y - 1, Colour::DARK_GREY);
        put(image, i, y + height, Colour::DARK_GREY);
    }
    for r in y..y + height {
        put(image, x - 1, r, Colour::DARK_GREY);
        put(image, x + COLOUR_BAR_WIDTH, r, Colour::DARK_GREY);
    }
    let [lo, hi] = labels.range;
    for (v, text) in &labels.ticks {
        let t = (v - lo) / (hi - lo);
        let row = y + ((1.0 - t) * (height - 1) as f64).round() as u32;
        for i in x + COLOUR_BAR_WIDTH..x + COLOUR_BAR_WIDTH + 5 {
            put(image, i, row, Colour::DARK_GREY);
        }
        let tx = (x + COLOUR_BAR_WIDTH + 7) as i64;
        draw_text(
            image,
            tx,
            row as i64 - (LINE_HEIGHT / 2) as i64,
            text,
            Colour::BLACK,
        );
    }
    let title_x = (x as i64)
        .min(w as i64 - text_width(&scale.label) as i64 - 2)
        .max(0);
    draw_text(
        image,
        title_x,
        y as i64 - LINE_HEIGHT as i64 - 6,
        &scale.label,
        Colour::BLACK,
    );
    layout
}
