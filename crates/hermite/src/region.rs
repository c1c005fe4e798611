//! Tissue regions of the reference configuration: selectors of material points and the ordered
//! rules that assign a tissue (an index chosen by the caller, `0` = the default tissue) to every
//! point of a mesh.
//!
//! A point is labelled by its element and its reference position `X` \[m\]. The selectors:
//!
//! * [`Selector::Elements`]: every point of the listed elements;
//! * [`Selector::Within`]: the points inside an analytic [`Shape`] (sphere, axis-aligned
//!   ellipsoid, axis-aligned box, half-space), closed;
//! * [`Selector::SkinLayer`]: the points within `depth` of a face set, the distance measured to
//!   the closest point of the faces (the projection onto the face set: along the inward normal
//!   wherever the projection falls inside a face);
//! * [`Rule::Labels`]: a voxel label volume ([`LabelVolume`], e.g. a segmentation read from
//!   NIfTI), each label mapped to a tissue.
//!
//! Precedence is explicit: the rules are applied in order, a later rule overrides an earlier one
//! wherever it selects a point, and points no rule selects keep tissue `0`. Regions are tested at
//! points (the Gauss points of the mechanics layer, the ray samples of the renderer), so they need
//! not conform to the elements. Nothing here depends on a constitutive law or an attenuation:
//! the mechanics layer maps a tissue to a law, the tracking layer to an attenuation coefficient.

use crate::labels::LabelVolume;
use crate::{BoundaryFace, Mesh, MeshError, VolumeQuadrature};
use nalgebra::{Matrix2, Vector2, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::sync::Arc;

/// Everything that can go wrong defining or resolving tissue regions.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RegionError {
    /// A region whose selector selects no point (no Gauss point of the mesh).
    #[error("region `{region}` selects no point of the mesh")]
    EmptyRegion {
        /// Region name (`name:label` for one label of a label map).
        region: String,
    },
    /// Two label maps both assign a (non-background) label to the same point.
    #[error(
        "label maps `{first}` and `{second}` overlap at element {element}, Gauss point {gauss_point}"
    )]
    OverlappingLabelMaps {
        /// The earlier label map.
        first: String,
        /// The later label map.
        second: String,
        /// Element of the first shared point.
        element: usize,
        /// Gauss point of the first shared point.
        gauss_point: usize,
    },
    /// A label that occurs in the volume but is neither mapped to a tissue nor background.
    #[error("label map `{region}`: label {label} occurs in {voxels} voxels but is not mapped")]
    UnknownLabel {
        /// Region name.
        region: String,
        /// The label.
        label: i64,
        /// Number of voxels with this label.
        voxels: usize,
    },
    /// The same label mapped twice in one label map.
    #[error("label map `{region}`: label {label} is mapped twice")]
    DuplicateLabel {
        /// Region name.
        region: String,
        /// The label.
        label: i64,
    },
    /// A point of the mesh (a node or a Gauss point) outside the label volume's grid (more than
    /// half a voxel beyond its outer voxel centres).
    #[error("label map `{region}`: the volume does not cover element {element} at X = {point:?} m")]
    NotCovered {
        /// Region name.
        region: String,
        /// Element of the point.
        element: usize,
        /// The reference point \[m\].
        point: [f64; 3],
    },
    /// A selector parameter out of range (non-positive radius or depth, element index beyond
    /// the mesh, unknown face set, ...).
    #[error("region `{region}`: {reason}")]
    InvalidSelector {
        /// Region name.
        region: String,
        /// What is wrong.
        reason: String,
    },
    /// A mesh error while preparing a region's selector (an unknown face set of a skin layer).
    #[error("region `{region}`: {source}")]
    Mesh {
        /// Region name.
        region: String,
        /// The mesh error.
        source: MeshError,
    },
    /// A label volume file could not be read or written (the operating system's error kind).
    #[error("label volume {file}: cannot {action}: {kind}")]
    LabelIo {
        /// Path of the file.
        file: String,
        /// What was attempted.
        action: crate::FileAction,
        /// The operating system's error kind.
        kind: std::io::ErrorKind,
    },
    /// A label volume whose content is invalid (its grid or labels rejected), with its file.
    #[error("label volume {file}: {source}")]
    InLabelFile {
        /// Path of the file.
        file: String,
        /// The error.
        source: Box<RegionError>,
    },
    /// A label volume file that the NIfTI reader rejects, or whose values are not labels.
    #[error("label volume {file}: {message}")]
    LabelFile {
        /// Path of the file.
        file: String,
        /// What went wrong.
        message: String,
    },
}

/// An analytic region of the reference configuration (world coordinates \[m\]), closed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Shape {
    /// `|X - centre| <= radius`.
    Sphere {
        /// Centre \[m\].
        centre: [f64; 3],
        /// Radius \[m\], > 0.
        radius: f64,
    },
    /// `sum_i ((X_i - centre_i) / semi_axes_i)^2 <= 1` (axis-aligned).
    Ellipsoid {
        /// Centre \[m\].
        centre: [f64; 3],
        /// Semi-axes along x, y, z \[m\], each > 0.
        semi_axes: [f64; 3],
    },
    /// `min <= X <= max` component-wise (axis-aligned box).
    Box {
        /// Lower corner \[m\].
        min: [f64; 3],
        /// Upper corner \[m\], `>= min`.
        max: [f64; 3],
    },
    /// `(X - point) . normal >= 0`: the side the normal points to.
    HalfSpace {
        /// A point on the bounding plane \[m\].
        point: [f64; 3],
        /// Normal of the plane (any non-zero length), pointing into the selected side.
        normal: [f64; 3],
    },
}

impl Shape {
    /// Whether the reference point `x` lies in the shape.
    pub fn contains(&self, x: &Vector3<f64>) -> bool {
        match self {
            Shape::Sphere { centre, radius } => {
                (x - Vector3::from(*centre)).norm_squared() <= radius * radius
            }
            Shape::Ellipsoid { centre, semi_axes } => {
                (0..3)
                    .map(|i| ((x[i] - centre[i]) / semi_axes[i]).powi(2))
                    .sum::<f64>()
                    <= 1.0
            }
            Shape::Box { min, max } => (0..3).all(|i| min[i] <= x[i] && x[i] <= max[i]),
            Shape::HalfSpace { point, normal } => {
                (x - Vector3::from(*point)).dot(&Vector3::from(*normal)) >= 0.0
            }
        }
    }

    /// Volume \[m^3\] (infinite for a half-space).
    pub fn volume(&self) -> f64 {
        match self {
            Shape::Sphere { radius, .. } => 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3),
            Shape::Ellipsoid { semi_axes: a, .. } => {
                4.0 / 3.0 * std::f64::consts::PI * a[0] * a[1] * a[2]
            }
            Shape::Box { min, max } => (0..3).map(|i| max[i] - min[i]).product(),
            Shape::HalfSpace { .. } => f64::INFINITY,
        }
    }

    /// Check the parameters: finite coordinates, positive sizes, a non-zero normal.
    pub fn validate(&self) -> Result<(), String> {
        let finite = |v: &[f64]| v.iter().all(|c| c.is_finite());
        let ok = match self {
            Shape::Sphere { centre, radius } => {
                finite(centre) && radius.is_finite() && *radius > 0.0
            }
            Shape::Ellipsoid { centre, semi_axes } => {
                finite(centre) && finite(semi_axes) && semi_axes.iter().all(|&a| a > 0.0)
            }
            Shape::Box { min, max } => {
                finite(min) && finite(max) && (0..3).all(|i| min[i] <= max[i])
            }
            Shape::HalfSpace { point, normal } => {
                finite(point) && finite(normal) && Vector3::from(*normal).norm() > 0.0
            }
        };
        if ok {
            Ok(())
        } else {
            Err(format!(
                "invalid shape {self:?}: coordinates must be finite, sizes > 0, min <= max, the normal non-zero"
            ))
        }
    }
}

/// What a region selects (one tissue).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "select", rename_all = "kebab-case")]
pub enum Selector {
    /// Every point of the listed elements (indices into the mesh).
    Elements {
        /// Element indices.
        elements: Vec<usize>,
    },
    /// The points inside an analytic shape of the reference configuration.
    Within(Shape),
    /// The points within `depth` \[m\] of the named face sets (distance to the closest face point).
    SkinLayer {
        /// Face set names (e.g. `["skin"]`).
        faces: Vec<String>,
        /// Layer thickness \[m\], > 0.
        depth: f64,
    },
}

/// One rule of a [`Regions`] list.
#[derive(Clone, Debug)]
pub enum Rule {
    /// A selector and the tissue it assigns.
    Select {
        /// What it selects.
        selector: Selector,
        /// The tissue assigned to the selected points (`>= 1`; 0 is the default).
        tissue: usize,
    },
    /// A label volume: each mapped label assigns its tissue; `background` labels select nothing
    /// (the points keep what earlier rules gave them). Every label present in the volume must be
    /// mapped or background ([`RegionError::UnknownLabel`]).
    Labels {
        /// The voxel labels.
        volume: Arc<LabelVolume>,
        /// Label to tissue (`>= 1`).
        tissues: BTreeMap<i64, usize>,
        /// Labels that select nothing (typically `0`, air or unlabelled).
        background: BTreeSet<i64>,
    },
}

/// A named rule.
#[derive(Clone, Debug)]
pub struct RegionRule {
    /// Name used in errors and reports.
    pub name: String,
    /// The rule.
    pub rule: Rule,
}

/// A boundary face prepared for closest-point queries: its element's padded box.
#[derive(Clone, Debug)]
struct PreparedFace {
    face: BoundaryFace,
    lo: Vector3<f64>,
    hi: Vector3<f64>,
}

/// A skin layer prepared on a mesh: the faces of the face sets with their boxes.
#[derive(Clone, Debug)]
pub struct SkinLayer {
    faces: Vec<PreparedFace>,
    depth: f64,
}

/// Start grid of the closest-point search on a face (`n x n` samples).
const FACE_START_SAMPLES: usize = 5;
/// Gauss-Newton iterations of the closest-point search on a face.
const FACE_PROJECTION_ITERATIONS: usize = 30;

impl SkinLayer {
    /// Prepare the layer of thickness `depth` \[m\] below the face sets `faces` of `mesh`.
    pub fn new(mesh: &Mesh, faces: &[String], depth: f64) -> Result<Self, MeshError> {
        crate::error::positive("depth", depth)?;
        let mut out = Vec::new();
        for name in faces {
            for f in mesh.face_set(name)? {
                let (lo, hi) = mesh.element_aabb(mesh.geometry(), f.element);
                let pad = Vector3::repeat(depth);
                out.push(PreparedFace {
                    face: *f,
                    lo: lo - pad,
                    hi: hi + pad,
                });
            }
        }
        Ok(Self { faces: out, depth })
    }

    /// Layer thickness \[m\].
    pub fn depth(&self) -> f64 {
        self.depth
    }

    /// Distance from `x` to the closest point of the face sets, or infinity when no face lies
    /// within `depth` of `x` (only faces whose padded element box contains `x` are searched).
    pub fn distance(&self, mesh: &Mesh, x: &Vector3<f64>) -> f64 {
        self.faces
            .iter()
            .filter(|f| (0..3).all(|i| f.lo[i] <= x[i] && x[i] <= f.hi[i]))
            .map(|f| face_distance(mesh, &f.face, x))
            .fold(f64::INFINITY, f64::min)
    }

    /// Whether `x` lies within the layer.
    pub fn contains(&self, mesh: &Mesh, x: &Vector3<f64>) -> bool {
        self.distance(mesh, x) <= self.depth
    }
}

/// Distance from `x` to the closest point of one boundary face: the best of a start grid, then
/// projected Gauss-Newton on the face parameters `(s, t)` in `[0, 1]^2`.
fn face_distance(mesh: &Mesh, f: &BoundaryFace, x: &Vector3<f64>) -> f64 {
    let n = FACE_START_SAMPLES;
    let at = |st: [f64; 2]| mesh.point_and_jacobian(f.element, f.face.xi(st));
    let mut best = ([0.0; 2], f64::INFINITY);
    for i in 0..n {
        for j in 0..n {
            let st = [i as f64 / (n - 1) as f64, j as f64 / (n - 1) as f64];
            let d = (at(st).0 - x).norm_squared();
            if d < best.1 {
                best = (st, d);
            }
        }
    }
    let [b, c] = f.face.tangent_axes();
    let mut st = best.0;
    for _ in 0..FACE_PROJECTION_ITERATIONS {
        let (p, j) = at(st);
        let (tb, tc) = (j.column(b).into_owned(), j.column(c).into_owned());
        let r = p - x;
        let h = Matrix2::new(tb.dot(&tb), tb.dot(&tc), tb.dot(&tc), tc.dot(&tc));
        let g = Vector2::new(tb.dot(&r), tc.dot(&r));
        let Some(step) = h.try_inverse().map(|hi| -(hi * g)) else {
            break;
        };
        let next = [
            (st[0] + step[0]).clamp(0.0, 1.0),
            (st[1] + step[1]).clamp(0.0, 1.0),
        ];
        let moved = (next[0] - st[0]).abs() + (next[1] - st[1]).abs();
        st = next;
        if moved < 1e-13 {
            break;
        }
    }
    (at(st).0 - x).norm().min(best.1.sqrt())
}

/// A rule prepared on a mesh.
#[derive(Clone, Debug)]
enum Prepared {
    Elements(Vec<bool>, usize),
    Within(Shape, usize),
    Skin(SkinLayer, usize),
    Labels {
        volume: Arc<LabelVolume>,
        tissues: BTreeMap<i64, usize>,
    },
}

/// An ordered list of tissue rules prepared on a mesh.
#[derive(Clone, Debug)]
pub struct Regions {
    names: Vec<String>,
    rules: Vec<Prepared>,
    n_tissues: usize,
}

/// The tissue of every Gauss point of a mesh, with what each rule selected.
#[derive(Clone, Debug, PartialEq)]
pub struct PointTissues {
    /// Gauss points per element.
    pub points_per_element: usize,
    /// Tissue of Gauss point `g` of element `e` at `e * points_per_element + g`.
    pub tissue: Vec<u16>,
    /// Reference volume per tissue \[m^3\] (quadrature weights times `det dX/dxi`).
    pub volumes: Vec<f64>,
}

impl PointTissues {
    /// The tissue of Gauss point `g` of element `e`.
    #[inline]
    pub fn at(&self, e: usize, g: usize) -> usize {
        self.tissue[e * self.points_per_element + g] as usize
    }
}

fn invalid(region: &str, reason: impl Into<String>) -> RegionError {
    RegionError::InvalidSelector {
        region: region.into(),
        reason: reason.into(),
    }
}

/// The largest tissue index a [`PointTissues`] table holds.
pub const MAX_TISSUES: usize = u16::MAX as usize;

impl Regions {
    /// Prepare and validate the rules on `mesh`: element indices in range, shapes valid, face
    /// sets present, tissues `1..=MAX_TISSUES`, labels of each volume mapped or background, the
    /// label volumes covering every node of the mesh.
    pub fn new(mesh: &Mesh, rules: Vec<RegionRule>) -> Result<Self, RegionError> {
        let mut names = Vec::new();
        let mut prepared = Vec::new();
        let mut n_tissues = 1;
        for RegionRule { name, rule } in rules {
            let p = prepare_rule(mesh, &name, rule)?;
            n_tissues = n_tissues.max(1 + p.max_tissue());
            names.push(name);
            prepared.push(p);
        }
        Ok(Self {
            names,
            rules: prepared,
            n_tissues,
        })
    }

    /// Number of tissues the rules can assign, the default included (`1 +` the largest index).
    pub fn n_tissues(&self) -> usize {
        self.n_tissues
    }

    /// Rule names, in order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The tissue of the point `x` (reference position \[m\]) of element `e`: that of the last
    /// rule selecting it, else 0. Label volumes are read at the voxel containing `x` (clamped to
    /// the grid).
    pub fn classify(&self, mesh: &Mesh, e: usize, x: &Vector3<f64>) -> usize {
        let mut tissue = 0;
        for rule in &self.rules {
            if let Some(t) = rule.select(mesh, e, x) {
                tissue = t;
            }
        }
        tissue
    }

    /// The tissue of every Gauss point of `q` in every element, checking that every rule (every
    /// mapped label) selects at least one point and that no two label maps overlap.
    pub fn classify_gauss_points(
        &self,
        mesh: &Mesh,
        q: &VolumeQuadrature,
    ) -> Result<PointTissues, RegionError> {
        let ngp = q.len();
        let mut tissue = vec![0u16; mesh.n_elements() * ngp];
        let mut volumes = vec![0.0; self.n_tissues];
        let mut hits: Vec<BTreeSet<Option<i64>>> = vec![BTreeSet::new(); self.rules.len()];
        for e in 0..mesh.n_elements() {
            for (g, xi) in q.points.iter().enumerate() {
                let (x, j) = mesh.point_and_jacobian(e, *xi);
                let t = self.classify_point(mesh, e, g, &x, &mut hits)?;
                tissue[e * ngp + g] = t as u16;
                volumes[t] += j.determinant() * q.weights[g];
            }
        }
        self.check_hits(&hits)?;
        Ok(PointTissues {
            points_per_element: ngp,
            tissue,
            volumes,
        })
    }

    /// [`Regions::classify`] at a Gauss point, recording what each rule selected and checking
    /// the label maps for overlap.
    fn classify_point(
        &self,
        mesh: &Mesh,
        e: usize,
        g: usize,
        x: &Vector3<f64>,
        hits: &mut [BTreeSet<Option<i64>>],
    ) -> Result<usize, RegionError> {
        let mut tissue = 0;
        let mut labelled: Option<usize> = None;
        for (r, rule) in self.rules.iter().enumerate() {
            if let Prepared::Labels { volume, .. } = rule
                && !volume.covers(x)
            {
                return Err(RegionError::NotCovered {
                    region: self.names[r].clone(),
                    element: e,
                    point: (*x).into(),
                });
            }
            let Some(t) = rule.select(mesh, e, x) else {
                continue;
            };
            if let Prepared::Labels { volume, .. } = rule {
                if let Some(first) = labelled {
                    return Err(RegionError::OverlappingLabelMaps {
                        first: self.names[first].clone(),
                        second: self.names[r].clone(),
                        element: e,
                        gauss_point: g,
                    });
                }
                labelled = Some(r);
                hits[r].insert(Some(volume.label_at(x)));
            } else {
                hits[r].insert(None);
            }
            tissue = t;
        }
        Ok(tissue)
    }

    fn check_hits(&self, hits: &[BTreeSet<Option<i64>>]) -> Result<(), RegionError> {
        for (r, rule) in self.rules.iter().enumerate() {
            let empty = |region: String| Err(RegionError::EmptyRegion { region });
            match rule {
                Prepared::Labels { tissues, .. } => {
                    for label in tissues.keys() {
                        if !hits[r].contains(&Some(*label)) {
                            return empty(format!("{}:{label}", self.names[r]));
                        }
                    }
                }
                _ if hits[r].is_empty() => return empty(self.names[r].clone()),
                _ => {}
            }
        }
        Ok(())
    }
}

/// Where one rule can select points of the reference configuration (a superset: every point
/// it selects lies in it).
#[derive(Clone, Debug, PartialEq)]
pub enum RuleExtent {
    /// Inside the closed axis-aligned box `[lo, hi]` \[m\] (a sphere, an ellipsoid, a box, the
    /// labelled voxels of a label map).
    Box {
        /// Lower corner \[m\].
        lo: Vector3<f64>,
        /// Upper corner \[m\].
        hi: Vector3<f64>,
    },
    /// Inside the listed elements (an element set).
    Elements(Vec<usize>),
    /// Anywhere (a half-space, a skin layer, a label map whose labels reach the grid's edge:
    /// points beyond the grid read the edge voxel).
    Unbounded,
}

/// A rule's extent and the tissues it can assign.
#[derive(Clone, Debug, PartialEq)]
pub struct RuleBound {
    /// Where it can select points.
    pub extent: RuleExtent,
    /// The tissues it assigns (`>= 1`).
    pub tissues: Vec<usize>,
}

impl Regions {
    /// Per rule, in order: where it can select points and the tissues it assigns. Every point no
    /// rule's extent holds is tissue 0; a renderer need sample only the union of the extents.
    pub fn rule_bounds(&self) -> Vec<RuleBound> {
        self.rules.iter().map(Prepared::bound).collect()
    }
}

/// The reference box of an analytic shape, `None` for a half-space.
fn shape_box(shape: &Shape) -> Option<(Vector3<f64>, Vector3<f64>)> {
    match shape {
        Shape::Sphere { centre, radius } => {
            let c = Vector3::from(*centre);
            let r = Vector3::repeat(*radius);
            Some((c - r, c + r))
        }
        Shape::Ellipsoid { centre, semi_axes } => {
            let c = Vector3::from(*centre);
            let a = Vector3::from(*semi_axes);
            Some((c - a, c + a))
        }
        Shape::Box { min, max } => Some((Vector3::from(*min), Vector3::from(*max))),
        Shape::HalfSpace { .. } => None,
    }
}

/// The world box of the voxels of `volume` carrying a mapped label (their cells, half a voxel
/// around the centres), `None` when they reach the grid's edge (the clamped lookup extends the
/// edge voxels beyond the grid) or no voxel is mapped.
fn labelled_box(
    volume: &LabelVolume,
    tissues: &BTreeMap<i64, usize>,
) -> Option<(Vector3<f64>, Vector3<f64>)> {
    let d = volume.dims();
    let mut lo = [usize::MAX; 3];
    let mut hi = [0usize; 3];
    for (n, label) in volume.labels().iter().enumerate() {
        if !tissues.contains_key(label) {
            continue;
        }
        let ijk = [n % d[0], (n / d[0]) % d[1], n / (d[0] * d[1])];
        for a in 0..3 {
            lo[a] = lo[a].min(ijk[a]);
            hi[a] = hi[a].max(ijk[a]);
        }
    }
    if lo[0] == usize::MAX || (0..3).any(|a| lo[a] == 0 || hi[a] + 1 == d[a]) {
        return None;
    }
    let corner = |c: [usize; 3]| {
        let x = |a: usize| {
            if c[a] == 0 {
                lo[a] as f64 - 0.5
            } else {
                hi[a] as f64 + 0.5
            }
        };
        volume.world_point(&Vector3::new(x(0), x(1), x(2)))
    };
    let mut b = (corner([0, 0, 0]), corner([0, 0, 0]));
    for k in 0..8 {
        let p = corner([k & 1, k >> 1 & 1, k >> 2 & 1]);
        b = (b.0.inf(&p), b.1.sup(&p));
    }
    Some(b)
}

impl Prepared {
    fn bound(&self) -> RuleBound {
        let boxed = |b: Option<(Vector3<f64>, Vector3<f64>)>| match b {
            Some((lo, hi)) => RuleExtent::Box { lo, hi },
            None => RuleExtent::Unbounded,
        };
        let (extent, tissues) = match self {
            Prepared::Elements(mask, t) => {
                let list = (0..mask.len()).filter(|&e| mask[e]).collect();
                (RuleExtent::Elements(list), vec![*t])
            }
            Prepared::Within(shape, t) => (boxed(shape_box(shape)), vec![*t]),
            Prepared::Skin(_, t) => (RuleExtent::Unbounded, vec![*t]),
            Prepared::Labels { volume, tissues } => (
                boxed(labelled_box(volume, tissues)),
                tissues.values().copied().collect(),
            ),
        };
        RuleBound { extent, tissues }
    }

    fn select(&self, mesh: &Mesh, e: usize, x: &Vector3<f64>) -> Option<usize> {
        let hit = |yes: bool, t: usize| if yes { Some(t) } else { None };
        match self {
            Prepared::Elements(mask, t) => hit(mask[e], *t),
            Prepared::Within(shape, t) => hit(shape.contains(x), *t),
            Prepared::Skin(layer, t) => hit(layer.contains(mesh, x), *t),
            Prepared::Labels { volume, tissues } => tissues.get(&volume.label_at(x)).copied(),
        }
    }

    fn max_tissue(&self) -> usize {
        match self {
            Prepared::Elements(_, t) | Prepared::Within(_, t) | Prepared::Skin(_, t) => *t,
            Prepared::Labels { tissues, .. } => tissues.values().copied().max().unwrap_or(0),
        }
    }
}

fn check_tissue(name: &str, t: usize) -> Result<usize, RegionError> {
    if (1..=MAX_TISSUES).contains(&t) {
        Ok(t)
    } else {
        Err(invalid(
            name,
            format!("tissue {t} must be in 1..={MAX_TISSUES}"),
        ))
    }
}

fn prepare_rule(mesh: &Mesh, name: &str, rule: Rule) -> Result<Prepared, RegionError> {
    match rule {
        Rule::Select { selector, tissue } => {
            let t = check_tissue(name, tissue)?;
            prepare_selector(mesh, name, selector, t)
        }
        Rule::Labels {
            volume,
            tissues,
            background,
        } => {
            for (&label, &t) in &tissues {
                check_tissue(name, t)?;
                if background.contains(&label) {
                    return Err(RegionError::DuplicateLabel {
                        region: name.into(),
                        label,
                    });
                }
            }
            volume.check_labels(name, &tissues, &background)?;
            volume.check_covers(name, mesh)?;
            Ok(Prepared::Labels { volume, tissues })
        }
    }
}

fn prepare_selector(
    mesh: &Mesh,
    name: &str,
    selector: Selector,
    t: usize,
) -> Result<Prepared, RegionError> {
    match selector {
        Selector::Elements { elements } => {
            let mut mask = vec![false; mesh.n_elements()];
            for e in elements {
                let slot = mask.get_mut(e).ok_or_else(|| {
                    invalid(
                        name,
                        format!("element {e} beyond the mesh's {}", mesh.n_elements()),
                    )
                })?;
                *slot = true;
            }
            Ok(Prepared::Elements(mask, t))
        }
        Selector::Within(shape) => {
            shape.validate().map_err(|r| invalid(name, r))?;
            Ok(Prepared::Within(shape, t))
        }
        Selector::SkinLayer { faces, depth } => {
            let layer =
                SkinLayer::new(mesh, &faces, depth).map_err(|source| RegionError::Mesh {
                    region: name.to_string(),
                    source,
                })?;
            Ok(Prepared::Skin(layer, t))
        }
    }
}
