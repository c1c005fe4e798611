//! `mamma render`: a shaded picture of a saved state (or any solved state) as a PNG, drawn on
//! the CPU by `mamma-render`: the deformed skin from a chosen view, the whole breast for a part
//! model (its mirror copies, [`mirrors_of`]), element edges, the scene's plates as translucent
//! rectangles, a field on the skin with a colour bar, a point cloud as dots coloured by their
//! distance to the skin (the files of `mamma compare`), material points and a tumour tracked
//! into the state as spheres, and the direction of gravity. Conventions and pipeline:
//! `docs/render.md`.
//!
//! ```no_run
//! use mamma_workflow::render::{RenderRequest, SkinField, ViewDirection, render_state};
//!
//! let request = RenderRequest::new()
//!     .view(ViewDirection::Along([1.0, 0.0, 0.0]))
//!     .field(SkinField::VolumeRatio)
//!     .size(480, 380)
//!     .tumour([0.012, 0.060, 0.025]);
//! let report = render_state("out/cc/state.json".as_ref(), &request, "cc.png".as_ref())?;
//! println!("{} x {} pixels of {} m", report.size[0], report.size[1], report.pixel_size);
//! # Ok::<(), mamma_workflow::WorkflowError>(())
//! ```

use crate::error::WorkflowError;
use crate::tools::load_state;
use crate::track::track;
use mamma_contact::{ContactSet, Plate};
use mamma_hermite::faces::SKIN;
use mamma_io::write_atomic;
use mamma_mechanics::State;
use mamma_render::{
    Body, BodyOptions, Camera, Colour, ColourScale, LineStyle, Marker, Picture, PlateQuad,
    PointCloud, Quantity, Rendered, Style,
};
use mamma_scene::Prepared;
use mamma_tracking::{Configuration, SkinSurface, SurfaceComparison, read_point_cloud};
use nalgebra::Vector3;
use serde::Serialize;
use std::path::{Path, PathBuf};

pub use mamma_render::ColourMap;
pub use mamma_tracking::mirrors_of;

/// Default picture size \[pixels\].
pub const DEFAULT_SIZE: [u32; 2] = [640, 480];

/// Default opacity of the body against what is inside or behind it (markers, points): the
/// tumour is seen through the skin with 60 % of its colour.
pub const DEFAULT_OPACITY: f64 = 0.4;

/// Default supersampling (3 x 3 samples per pixel).
pub const DEFAULT_SUPERSAMPLING: u32 = 3;

/// Default quadrilaterals per face edge of the drawn skin.
pub const DEFAULT_SUBDIVISIONS: usize = mamma_render::body::DEFAULT_SUBDIVISIONS;

/// Radius of the sphere marking a `--point` \[m\] (the nipple's in docs/render.md).
pub const POINT_MARKER_RADIUS: f64 = 1.5e-3;

/// Sub-quads per face edge of the skin triangulation that starts the closest-point searches of
/// the point cloud's distances (as `mamma compare`).
const SKIN_SUBDIVISIONS: usize = 8;

/// What colours the skin. Names ([`std::str::FromStr`]): `displacement`, `j`, `pressure`,
/// `none`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SkinField {
    /// `|u|` \[m\], shown in mm (viridis).
    #[default]
    Displacement,
    /// `J = det F` (red-blue, centred on 1).
    #[serde(rename = "j")]
    VolumeRatio,
    /// Hydrostatic pressure \[Pa\] (plasma).
    Pressure,
    /// The plain skin colour.
    None,
}

impl SkinField {
    /// Every field, in the order of the names.
    pub const ALL: [SkinField; 4] = [
        SkinField::Displacement,
        SkinField::VolumeRatio,
        SkinField::Pressure,
        SkinField::None,
    ];

    /// The field's name.
    pub fn name(self) -> &'static str {
        match self {
            SkinField::Displacement => "displacement",
            SkinField::VolumeRatio => "j",
            SkinField::Pressure => "pressure",
            SkinField::None => "none",
        }
    }

    /// The renderer's quantity, if any.
    pub fn quantity(self) -> Option<Quantity> {
        match self {
            SkinField::Displacement => Some(Quantity::DisplacementMagnitude),
            SkinField::VolumeRatio => Some(Quantity::VolumeRatio),
            SkinField::Pressure => Some(Quantity::Pressure),
            SkinField::None => None,
        }
    }
}

/// An unknown name of a [`SkinField`] or [`ViewDirection`].
#[derive(Debug, thiserror::Error)]
#[error("unknown {what} `{name}` (expected {expected})")]
pub struct UnknownName {
    /// What was named.
    pub what: &'static str,
    /// The name given.
    pub name: String,
    /// What is accepted.
    pub expected: String,
}

impl std::str::FromStr for SkinField {
    type Err = UnknownName;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|f| f.name() == s)
            .ok_or_else(|| UnknownName {
                what: "field",
                name: s.into(),
                expected: Self::ALL.map(SkinField::name).join(", "),
            })
    }
}

/// The camera's view direction (from the eye into the scene). Names ([`std::str::FromStr`]):
/// `auto`, `oblique`, `gravity`, an axis `x`, `-x`, `y`, `-y`, `z`, `-z`, or `X,Y,Z`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum ViewDirection {
    /// [`ViewDirection::GravityDown`] when the scene has gravity, else [`ViewDirection::Oblique`].
    #[default]
    Auto,
    /// `Camera::oblique()`: from the front, the side (`+x`) and above, cranial (`+z`) up.
    Oblique,
    /// `Camera::gravity_down(g)`: from the side with gravity down the screen (oblique without
    /// gravity).
    GravityDown,
    /// Along this vector (need not be normalised).
    Along([f64; 3]),
}

impl std::str::FromStr for ViewDirection {
    type Err = UnknownName;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let axis = |a: usize, sign: f64| {
            let mut v = [0.0; 3];
            v[a] = sign;
            ViewDirection::Along(v)
        };
        Ok(match s {
            "auto" => ViewDirection::Auto,
            "oblique" => ViewDirection::Oblique,
            "gravity" => ViewDirection::GravityDown,
            "x" | "+x" => axis(0, 1.0),
            "-x" => axis(0, -1.0),
            "y" | "+y" => axis(1, 1.0),
            "-y" => axis(1, -1.0),
            "z" | "+z" => axis(2, 1.0),
            "-z" => axis(2, -1.0),
            _ => crate::tools::parse_vec3(s)
                .map(ViewDirection::Along)
                .map_err(|_| UnknownName {
                    what: "view",
                    name: s.into(),
                    expected: "auto, oblique, gravity, x, -x, y, -y, z, -z or X,Y,Z".into(),
                })?,
        })
    }
}

/// Parse a picture size `WIDTHxHEIGHT` (e.g. `640x480`).
pub fn parse_size(s: &str) -> Result<[u32; 2], String> {
    let bad = || format!("`{s}`: expected WIDTHxHEIGHT in pixels, e.g. 640x480");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    Ok([w, h])
}

/// What to draw, and how: a builder with the defaults of `mamma render`.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderRequest {
    /// View direction (default [`ViewDirection::Auto`]).
    pub view: ViewDirection,
    /// Up on the screen; `None`: `+z`, or `+y` when looking along z (for `Auto`, `Oblique` and
    /// `GravityDown`: the preset's own up, `+z` or against gravity).
    pub up: Option<[f64; 3]>,
    /// Magnification of the fitted view (1: the body fills the drawing area less 5 % margins).
    pub zoom: f64,
    /// Picture size \[pixels\].
    pub size: [u32; 2],
    /// The field on the skin.
    pub field: SkinField,
    /// Colour map of the field; `None`: the field's own (viridis, red-blue, plasma).
    pub colour_map: Option<ColourMap>,
    /// Draw the element edges.
    pub mesh_lines: bool,
    /// Draw the scene's plates (translucent, at the state's load factor).
    pub plates: bool,
    /// Body opacity in `[0, 1]` against markers and dots inside or behind it.
    pub opacity: f64,
    /// Samples per pixel along each axis (1..8).
    pub supersampling: u32,
    /// Quadrilaterals per face edge of the drawn skin.
    pub subdivisions: usize,
    /// A point cloud (CSV, XYZ, ASCII PLY, as `mamma compare`) in the state's frame \[m\], drawn
    /// as dots coloured by their distance to the skin.
    pub points: Option<PathBuf>,
    /// Material points (reference configuration) \[m\] tracked into the state, marked black.
    pub markers: Vec<[f64; 3]>,
    /// A tumour's centre (material point) \[m\], tracked into the state, marked red.
    pub tumour: Option<[f64; 3]>,
    /// The tumour's diameter \[m\].
    pub tumour_size: f64,
    /// A line of text in the upper left corner.
    pub caption: Option<String>,
}

impl Default for RenderRequest {
    fn default() -> Self {
        Self {
            view: ViewDirection::Auto,
            up: None,
            zoom: 1.0,
            size: DEFAULT_SIZE,
            field: SkinField::Displacement,
            colour_map: None,
            mesh_lines: true,
            plates: true,
            opacity: DEFAULT_OPACITY,
            supersampling: DEFAULT_SUPERSAMPLING,
            subdivisions: DEFAULT_SUBDIVISIONS,
            points: None,
            markers: Vec::new(),
            tumour: None,
            tumour_size: crate::demo::DEFAULT_TUMOUR_SIZE,
            caption: None,
        }
    }
}

impl RenderRequest {
    /// The defaults.
    pub fn new() -> Self {
        Self::default()
    }
    /// Set the view direction.
    pub fn view(mut self, view: ViewDirection) -> Self {
        self.view = view;
        self
    }
    /// Set the up vector.
    pub fn up(mut self, up: [f64; 3]) -> Self {
        self.up = Some(up);
        self
    }
    /// Set the zoom.
    pub fn zoom(mut self, zoom: f64) -> Self {
        self.zoom = zoom;
        self
    }
    /// Set the size \[pixels\].
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.size = [width, height];
        self
    }
    /// Set the field.
    pub fn field(mut self, field: SkinField) -> Self {
        self.field = field;
        self
    }
    /// Set the colour map.
    pub fn colour_map(mut self, map: ColourMap) -> Self {
        self.colour_map = Some(map);
        self
    }
    /// Draw the mesh lines or not.
    pub fn mesh_lines(mut self, on: bool) -> Self {
        self.mesh_lines = on;
        self
    }
    /// Draw the plates or not.
    pub fn plates(mut self, on: bool) -> Self {
        self.plates = on;
        self
    }
    /// Set the body opacity.
    pub fn opacity(mut self, opacity: f64) -> Self {
        self.opacity = opacity;
        self
    }
    /// Set the supersampling.
    pub fn supersampling(mut self, k: u32) -> Self {
        self.supersampling = k;
        self
    }
    /// Set the subdivisions per face edge.
    pub fn subdivisions(mut self, n: usize) -> Self {
        self.subdivisions = n;
        self
    }
    /// Draw a point cloud file.
    pub fn points(mut self, file: impl Into<PathBuf>) -> Self {
        self.points = Some(file.into());
        self
    }
    /// Mark a material point.
    pub fn point(mut self, material: [f64; 3]) -> Self {
        self.markers.push(material);
        self
    }
    /// Mark the tumour at a material point.
    pub fn tumour(mut self, material: [f64; 3]) -> Self {
        self.tumour = Some(material);
        self
    }
    /// Set the tumour's diameter \[m\].
    pub fn tumour_size(mut self, size: f64) -> Self {
        self.tumour_size = size;
        self
    }
    /// Set the caption.
    pub fn caption(mut self, text: impl Into<String>) -> Self {
        self.caption = Some(text.into());
        self
    }

    /// The camera for a scene with this gravity (acceleration \[m/s^2\]).
    pub fn camera(&self, gravity: Option<Vector3<f64>>) -> Camera {
        let preset = match (self.view, gravity) {
            (ViewDirection::Auto | ViewDirection::GravityDown, Some(g)) => Camera::gravity_down(g),
            (ViewDirection::Along(d), _) => {
                let d = Vector3::from(d);
                let z_like = d.normalize().z.abs() > 0.99;
                Camera::new(d, if z_like { Vector3::y() } else { Vector3::z() })
            }
            _ => Camera::oblique(),
        };
        let camera = match self.up {
            Some(up) => Camera {
                up: up.into(),
                ..preset
            },
            None => preset,
        };
        camera.zoom(self.zoom)
    }

    fn style(&self) -> Style {
        Style {
            mesh_lines: self.mesh_lines.then(LineStyle::default),
            body_opacity: self.opacity,
            supersampling: self.supersampling,
            ..Style::default()
        }
    }

    fn check(&self) -> Result<(), WorkflowError> {
        let invalid = |option, message| Err(WorkflowError::InvalidOption { option, message });
        if !(self.tumour_size.is_finite() && self.tumour_size > 0.0) {
            return invalid(
                "--tumour-size",
                format!("--tumour-size {} m must be > 0", self.tumour_size),
            );
        }
        if !(0.0..=1.0).contains(&self.opacity) {
            return invalid(
                "--opacity",
                format!("--opacity {} must be in [0, 1]", self.opacity),
            );
        }
        Ok(())
    }
}

/// The range of the field on the skin.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FieldRange {
    /// The field.
    pub field: SkinField,
    /// Smallest value at the skin vertices (SI units; NaN-free).
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

/// A marked material point in the picture.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MarkerReport {
    /// `point` or `tumour`.
    pub kind: &'static str,
    /// Material point \[m\].
    pub material: [f64; 3],
    /// Its position in the state \[m\] (null: outside the body, not drawn).
    pub deformed: Option<[f64; 3]>,
    /// Its image position `(x, y)` \[pixels, from the top left corner\] (null: not drawn).
    pub image: Option<[f64; 2]>,
}

/// The distances of the drawn point cloud to the skin (as `mamma compare`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PointsReport {
    /// The file.
    pub file: PathBuf,
    /// Points drawn.
    pub points: usize,
    /// RMS distance \[m\].
    pub rms: f64,
    /// Mean distance \[m\].
    pub mean: f64,
    /// Largest distance \[m\].
    pub max: f64,
}

/// What [`render_state`] drew, with what relates pixels to world points.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RenderReport {
    /// The PNG written.
    pub out: PathBuf,
    /// Picture size \[pixels\].
    pub size: [u32; 2],
    /// Pixel size \[m\].
    pub pixel_size: f64,
    /// The view direction `d` and the screen's right `r` and up `u` (unit vectors): a world
    /// point `p` is at `x = cx + (p - c).r / s`, `y = cy - (p - c).u / s`.
    pub frame: [[f64; 3]; 3],
    /// Look-at point `c` \[m\].
    pub centre: [f64; 3],
    /// The look-at point's image position `(cx, cy)` \[pixels\].
    pub image_centre: [f64; 2],
    /// The field's range on the skin.
    pub field: Option<FieldRange>,
    /// Plate rectangles drawn (mirror copies included).
    pub plates: usize,
    /// The marked points.
    pub markers: Vec<MarkerReport>,
    /// The point cloud's distances.
    pub points: Option<PointsReport>,
}

/// A solved state to draw: its scene and problem (the plates, gravity and mirror planes come
/// from them) and the state.
pub struct StateScene<'a> {
    /// The scene and its problem.
    pub prepared: &'a Prepared,
    /// The state.
    pub state: &'a State,
    /// Where it came from (the state file; in messages).
    pub source: &'a Path,
}

impl StateScene<'_> {
    /// The scene's plates (with the contact set's start shift), none without plates.
    fn plates(&self) -> Result<Vec<Plate>, WorkflowError> {
        let scene = &self.prepared.scene;
        if scene.plates.is_empty() {
            return Ok(Vec::new());
        }
        let settings = scene.contact.clone().unwrap_or_default();
        let set = ContactSet::new(&self.prepared.problem, &scene.plates, &settings)?;
        Ok(set.plates().to_vec())
    }

    fn gravity(&self) -> Option<Vector3<f64>> {
        self.prepared
            .problem
            .gravity
            .as_ref()
            .map(|g| Vector3::from(g.acceleration))
    }
}

/// `mamma render STATE --out PNG`: load a `state.json` (of `mamma run` or `mamma demo`), draw
/// it as `request` says, and write the PNG atomically.
pub fn render_state(
    state: &Path,
    request: &RenderRequest,
    out: &Path,
) -> Result<RenderReport, WorkflowError> {
    request.check()?;
    let loaded = load_state(state)?;
    let scene = StateScene {
        prepared: &loaded.prepared,
        state: &loaded.state,
        source: state,
    };
    render_scene(&scene, request, out)
}

/// Draw a solved state as `request` says and write the PNG atomically.
pub fn render_scene(
    scene: &StateScene<'_>,
    request: &RenderRequest,
    out: &Path,
) -> Result<RenderReport, WorkflowError> {
    request.check()?;
    let (rendered, mut report) = draw(scene, request)?;
    write_atomic(out, &rendered.png_bytes()?)?;
    report.out = out.to_path_buf();
    Ok(report)
}

/// The picture and its report (without the output path).
fn draw(
    scene: &StateScene<'_>,
    request: &RenderRequest,
) -> Result<(Rendered, RenderReport), WorkflowError> {
    let problem = &scene.prepared.problem;
    let options = BodyOptions {
        subdivisions: request.subdivisions,
        ..BodyOptions::mirrored(mirrors_of(&problem.mesh))
    };
    let body = Body::of_state(problem, scene.state, &options)?;
    let mut picture = Picture::new(&body)
        .camera(request.camera(scene.gravity()))
        .size(request.size[0], request.size[1])
        .style(request.style());
    let mut field = None;
    if let Some(q) = request.field.quantity() {
        let values = q.sample(problem, scene.state, &body);
        field = finite_range(&values).map(|[min, max]| FieldRange {
            field: request.field,
            min,
            max,
        });
        let scale = match request.colour_map {
            Some(map) => q.scale().map(map),
            None => q.scale(),
        };
        picture = picture.field(values, scale)?;
    }
    let mut n_plates = 0;
    if request.plates {
        for p in &scene.plates()? {
            n_plates += PlateQuad::from_plate(p, scene.state.load_factor, &body).len();
            picture = picture.contact_plate(p, scene.state.load_factor);
        }
    }
    if let Some(g) = scene.gravity() {
        picture = picture.gravity(g);
    }
    if let Some(c) = &request.caption {
        picture = picture.caption(c.clone());
    }
    let markers = markers(scene, request)?;
    for m in markers.iter().filter_map(|(_, m)| m.clone()) {
        picture = picture.marker(m);
    }
    let points = match &request.points {
        Some(file) => {
            let (cloud, report) = point_cloud(scene, file)?;
            picture = picture.points(cloud);
            Some(report)
        }
        None => None,
    };
    let rendered = picture.render()?;
    let report = report_of(&rendered, request, field, n_plates, &markers, points);
    Ok((rendered, report))
}

/// The smallest and largest finite value.
fn finite_range(values: &[f64]) -> Option<[f64; 2]> {
    values
        .iter()
        .filter(|v| v.is_finite())
        .fold(None, |r, &v| match r {
            None => Some([v, v]),
            Some([lo, hi]) => Some([lo.min(v), hi.max(v)]),
        })
}

/// The requested material points tracked into the state, with their markers (none outside).
fn markers(
    scene: &StateScene<'_>,
    request: &RenderRequest,
) -> Result<Vec<(MarkerReport, Option<Marker>)>, WorkflowError> {
    let kinds: Vec<(&'static str, [f64; 3])> = request
        .markers
        .iter()
        .map(|p| ("point", *p))
        .chain(request.tumour.map(|t| ("tumour", t)))
        .collect();
    if kinds.is_empty() {
        return Ok(Vec::new());
    }
    let problem = &scene.prepared.problem;
    let material: Vec<[f64; 3]> = kinds.iter().map(|(_, p)| *p).collect();
    let deformed = track(&problem.mesh, &scene.state.geometry(problem), &material)?;
    Ok(kinds
        .iter()
        .zip(deformed)
        .map(|((kind, material), d)| {
            let marker = d.map(|c| match *kind {
                "tumour" => Marker::sphere(c, 0.5 * request.tumour_size),
                _ => Marker::sphere(c, POINT_MARKER_RADIUS).colour(Colour::BLACK),
            });
            let report = MarkerReport {
                kind,
                material: *material,
                deformed: d.map(|v| [v.x, v.y, v.z]),
                image: None,
            };
            (report, marker)
        })
        .collect())
}

/// A point cloud file as dots coloured by their distance to the state's `skin` \[mm\].
fn point_cloud(
    scene: &StateScene<'_>,
    file: &Path,
) -> Result<(PointCloud, PointsReport), WorkflowError> {
    let points = read_point_cloud(file)?;
    let c = skin_distances(scene, &points)?;
    let scale = ColourScale::new("distance [mm]")
        .display_scale(1e3)
        .range(0.0, c.max.max(f64::MIN_POSITIVE));
    let report = PointsReport {
        file: file.to_path_buf(),
        points: c.n,
        rms: c.rms,
        mean: c.mean,
        max: c.max,
    };
    Ok((PointCloud::coloured(points, c.distances, scale)?, report))
}

/// Distances of `points` to the skin of the state (with the mirror copies).
fn skin_distances(
    scene: &StateScene<'_>,
    points: &[Vector3<f64>],
) -> Result<SurfaceComparison, WorkflowError> {
    let problem = &scene.prepared.problem;
    let mesh = &problem.mesh;
    if !mesh.face_sets().contains_key(SKIN) {
        let mut face_sets: Vec<String> = mesh.face_sets().keys().cloned().collect();
        face_sets.sort_unstable();
        return Err(WorkflowError::NoSkin {
            path: scene.source.to_path_buf(),
            face_sets,
        });
    }
    let x = scene.state.geometry(problem);
    let config = Configuration::new(mesh, &x)?.with_mirrors(mirrors_of(mesh))?;
    Ok(SkinSurface::skin(config, SKIN_SUBDIVISIONS)?.compare(points)?)
}

fn report_of(
    r: &Rendered,
    request: &RenderRequest,
    field: Option<FieldRange>,
    plates: usize,
    markers: &[(MarkerReport, Option<Marker>)],
    points: Option<PointsReport>,
) -> RenderReport {
    let p = &r.projection;
    let v3 = |v: Vector3<f64>| [v.x, v.y, v.z];
    let markers = markers
        .iter()
        .map(|(m, _)| MarkerReport {
            image: m.deformed.map(|d| {
                let [x, y, _] = p.to_image(&Vector3::from(d));
                [x, y]
            }),
            ..m.clone()
        })
        .collect();
    RenderReport {
        out: PathBuf::new(),
        size: request.size,
        pixel_size: p.pixel_size,
        frame: [v3(p.direction), v3(p.right), v3(p.up)],
        centre: v3(p.centre),
        image_centre: p.image_centre,
        field,
        plates,
        markers,
        points,
    }
}
