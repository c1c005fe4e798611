//! The simulated X-ray set-up shared by the demo and the tools: named views, the detector fitted
//! to a state, the simulated tumour (an inclusion channel of the renderer, or a material region
//! of the scene: [`TumourModel`]).

use crate::error::WorkflowError;
use crate::track::mirrored;
use mamma_hermite::Mesh;
use mamma_material::MaterialSpec;
use mamma_mechanics::Problem;
use mamma_scene::{
    MaterialEntry, MaterialInterface, MirrorCopies, RegionEntry, RegionSelector, Scene, TissueClass,
};
use mamma_tracking::{
    AttenuationMap, Configuration, DetectorSpec, Inclusion, Mammogram, Shape, View,
};
use nalgebra::Vector3;
use std::path::Path;

/// Margin of a fitted detector around the body's shadow on every side \[m\].
pub const DETECTOR_MARGIN: f64 = 0.005;

/// Linear attenuation coefficient of the simulated tumour \[1/m\]: 1.42 times the tissue's
/// default 60 /m (a 50 % glandular breast near 20 keV, `mamma_tracking::RenderOptions`), the value
/// of the tracking tests and docs/tracking.md.
pub const TUMOUR_ATTENUATION: f64 = 85.0;

/// Sub-quads per face edge of the deformed-surface triangulation a view casts its rays against.
pub const VIEW_SUBDIVISIONS: usize = 8;

/// A named beam direction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ViewKind {
    /// Mediolateral: the beam along x, detector columns along y.
    Ml,
    /// Cranio-caudal: the beam along z, detector columns along x.
    Cc,
    /// The beam along x (as `Ml`).
    X,
    /// The beam along y, detector columns along x.
    Y,
    /// The beam along z (as `Cc`).
    Z,
}

impl ViewKind {
    /// Beam direction and detector column axis.
    pub fn axes(self) -> (Vector3<f64>, Vector3<f64>) {
        match self {
            ViewKind::Ml | ViewKind::X => (Vector3::x(), Vector3::y()),
            ViewKind::Cc | ViewKind::Z => (Vector3::z(), Vector3::x()),
            ViewKind::Y => (Vector3::y(), Vector3::x()),
        }
    }

    /// The name on the command line (`ml`, `cc`, `x`, `y`, `z`).
    pub fn name(self) -> &'static str {
        match self {
            ViewKind::Ml => "ml",
            ViewKind::Cc => "cc",
            ViewKind::X => "x",
            ViewKind::Y => "y",
            ViewKind::Z => "z",
        }
    }
}

/// An unknown view name.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown view `{0}` (use ml, cc, x, y or z)")]
pub struct UnknownView(pub String);

impl std::str::FromStr for ViewKind {
    type Err = UnknownView;
    fn from_str(s: &str) -> Result<Self, UnknownView> {
        [
            ViewKind::Ml,
            ViewKind::Cc,
            ViewKind::X,
            ViewKind::Y,
            ViewKind::Z,
        ]
        .into_iter()
        .find(|v| v.name() == s)
        .ok_or_else(|| UnknownView(s.to_string()))
    }
}

/// A spherical tumour of `diameter` \[m\] at the material point `centre` \[m\].
pub fn tumour(centre: Vector3<f64>, diameter: f64) -> Inclusion {
    Inclusion {
        shape: Shape::Sphere {
            centre,
            radius: 0.5 * diameter,
        },
        mu: TUMOUR_ATTENUATION,
    }
}

/// A view of the deformed body `(mesh, x)` (mirror copies included) and its detector fitted with
/// `pixel` \[m\] and [`DETECTOR_MARGIN`].
pub struct StateView<'a> {
    /// The view (rays against the deformed surface).
    pub view: View<'a>,
    /// The detector.
    pub detector: DetectorSpec,
}

impl<'a> StateView<'a> {
    /// Set up the view `kind` of `(mesh, x)`.
    pub fn new(
        mesh: &'a Mesh,
        x: &'a [Vector3<f64>],
        kind: ViewKind,
        pixel: f64,
    ) -> Result<Self, WorkflowError> {
        let view = View::new(mirrored(Configuration::new(mesh, x)?)?, VIEW_SUBDIVISIONS)?;
        let (normal, u) = kind.axes();
        let detector = view.fit_detector(normal, u, pixel, DETECTOR_MARGIN)?;
        Ok(Self { view, detector })
    }
}

/// How the simulated tumour enters the model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TumourModel {
    /// A material region of the scene ([`with_tumour_region`]): a sphere
    /// [`TUMOUR_STIFFNESS_RATIO`] times stiffer than the tissue (neo-Hookean, the scene's
    /// incompressibility), carcinoma attenuation, solved with the breast; the mammograms rendered
    /// by attenuation per tissue, the ROI detected by its contrast alone. The default.
    #[default]
    Region,
    /// The renderer's inclusion channel on the homogeneous breast: the tumour has no stiffness,
    /// attenuates as [`TUMOUR_ATTENUATION`] and its ROI is read from its path length.
    Channel,
}

impl TumourModel {
    /// The name on the command line (`region`, `channel`).
    pub fn name(self) -> &'static str {
        match self {
            TumourModel::Region => "region",
            TumourModel::Channel => "channel",
        }
    }
}

/// An unknown tumour model name.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown tumour model `{0}` (use region or channel)")]
pub struct UnknownTumourModel(pub String);

impl std::str::FromStr for TumourModel {
    type Err = UnknownTumourModel;
    fn from_str(s: &str) -> Result<Self, UnknownTumourModel> {
        [TumourModel::Region, TumourModel::Channel]
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| UnknownTumourModel(s.to_string()))
    }
}

/// Shear modulus of the tumour region over the tissue's: 5, GIBBON's and FEBio's mammography
/// demo; malignant tumours are 3-6x fibroglandular tissue (Samani et al. 2007, Phys. Med. Biol.
/// 52:1565).
pub const TUMOUR_STIFFNESS_RATIO: f64 = 5.0;

/// Name of the tumour's material and region in a scene made by [`with_tumour_region`].
pub const TUMOUR_MATERIAL: &str = "tumour";

/// Gauss orders per axis tried for a scene with a tumour region, lowest first: the first whose
/// Gauss points inside the tumour are at least [`TUMOUR_MIN_POINTS`] and hold its volume to
/// [`TUMOUR_VOLUME_TOLERANCE`] is used (the level-1 phantom's elements are 10-40 mm, the
/// tumour 5 mm).
pub const TUMOUR_QUADRATURES: [usize; 6] = [4, 5, 6, 8, 10, 12];

/// Relative tolerance on the tumour's Gauss-point volume against the sphere's that picks the
/// quadrature ([`TUMOUR_QUADRATURES`]; the last is used when none meets it).
pub const TUMOUR_VOLUME_TOLERANCE: f64 = 0.5;

/// Gauss points the tumour must hold to count as resolved ([`TUMOUR_QUADRATURES`]): one point
/// stiffens its whole Gauss cell, which need not be near the sphere's shape.
pub const TUMOUR_MIN_POINTS: usize = 4;

/// `scene` with a spherical tumour of `diameter` \[m\] at the material point `centre` \[m\] as a
/// material region: neo-Hookean with [`TUMOUR_STIFFNESS_RATIO`] times the shear modulus of the
/// scene's law, the scene's incompressibility, carcinoma attenuation in the mirror copy that
/// holds `centre` only (a part model's region is the reflection of the tumour into the modelled
/// part; the model mirrors its stiffness, not its image), the last region (it overrides the
/// others); and the lowest of [`TUMOUR_QUADRATURES`] that resolves its volume (`path` names the
/// scene file, for errors). Returns the scene and the tumour's Gauss-point volume \[m^3\].
pub fn with_tumour_region(
    scene: Scene,
    centre: Vector3<f64>,
    diameter: f64,
    path: &Path,
) -> Result<(Scene, f64), WorkflowError> {
    let mesh = build_mesh(&scene, path)?;
    with_tumour_region_on(scene, &mesh, centre, diameter, path)
}

/// [`with_tumour_region`] on `mesh`, the scene's mesh already built ([`build_mesh`]): the scene
/// is prepared once per quadrature tried, and the phantom is generated and fitted only once.
pub fn with_tumour_region_on(
    scene: Scene,
    mesh: &Mesh,
    centre: Vector3<f64>,
    diameter: f64,
    path: &Path,
) -> Result<(Scene, f64), WorkflowError> {
    let homogeneous = prepare_on(&scene, mesh, path)?;
    let mu0 = homogeneous.shear_modulus();
    // a part model: the region is the reflection into the modelled part, imaged in its copy
    let (centre, copy) = mirrored(Configuration::reference(&homogeneous.mesh))?.to_part(&centre);
    let copies = match copy {
        0 => MirrorCopies::ModelledPart,
        c => MirrorCopies::Copy(c),
    };
    let mut scene = scene;
    scene.materials.push(MaterialEntry {
        name: TUMOUR_MATERIAL.into(),
        // neo-Hookean: mu = 2 c1
        law: MaterialSpec::NeoHookean {
            c1: 0.5 * TUMOUR_STIFFNESS_RATIO * mu0,
        },
        incompressibility: None,
        tissue: Some(TissueClass::Carcinoma),
        attenuation: None,
        copies,
    });
    scene.regions.push(RegionEntry {
        name: TUMOUR_MATERIAL.into(),
        material: Some(TUMOUR_MATERIAL.into()),
        select: RegionSelector::Sphere {
            centre: centre.into(),
            radius: 0.5 * diameter,
        },
        interface: MaterialInterface::C1,
    });
    let sphere = std::f64::consts::PI / 6.0 * diameter.powi(3);
    let last = TUMOUR_QUADRATURES.len() - 1;
    for (k, q) in TUMOUR_QUADRATURES.into_iter().enumerate() {
        scene.solver.quadrature = Some(q);
        let problem = match prepare_on(&scene, mesh, path) {
            Ok(p) => p,
            Err(_) if k < last => continue,
            Err(e) => return Err(e),
        };
        let (points, volume) = tumour_points(&problem);
        let resolved =
            points >= TUMOUR_MIN_POINTS && (volume / sphere - 1.0).abs() <= TUMOUR_VOLUME_TOLERANCE;
        if resolved || k == last {
            return Ok((scene, volume));
        }
    }
    unreachable!("the last quadrature returns")
}

/// The mesh of `scene` (read from `path`: a mesh file is relative to it), generated, fitted or
/// read as [`Scene::build_mesh`] does.
pub fn build_mesh(scene: &Scene, path: &Path) -> Result<Mesh, WorkflowError> {
    let text = toml::to_string(scene)?;
    Ok(scene.build_mesh(&text, path)?)
}

/// The problem of `scene` (read from `path`) on its mesh `mesh`, already built.
fn prepare_on(scene: &Scene, mesh: &Mesh, path: &Path) -> Result<Problem, WorkflowError> {
    let text = toml::to_string(scene)?;
    Ok(scene.clone().prepare_on(mesh.clone(), &text, path)?.problem)
}

/// The Gauss points of the tumour material of `problem` and their volume \[m^3\] (none
/// without it).
pub fn tumour_points(problem: &Problem) -> (usize, f64) {
    let Some(t) = problem.tissues() else {
        return (0, 0.0);
    };
    let Some(i) = t.names().iter().position(|n| n == TUMOUR_MATERIAL) else {
        return (0, 0.0);
    };
    let table = &t.point_tissues().tissue;
    let n = table.iter().filter(|&&k| k as usize == i).count();
    (n, t.reference_volumes()[i])
}

/// The baseline of a contrast ROI: the attenuation of `scene` over `problem` with `material`
/// attenuating as the default tissue (the same view without that material's contrast).
pub fn region_baseline(
    scene: &Scene,
    problem: &Problem,
    material: &str,
) -> Result<AttenuationMap, WorkflowError> {
    let mut base = scene.clone();
    let mu = base.default_tissue.mu();
    for m in base.materials.iter_mut().filter(|m| m.name == material) {
        m.attenuation = Some(mu);
    }
    Ok(base.attenuation_map(problem)?)
}

/// The baseline of a contrast ROI from `image`, a region render of `problem` with `scene`'s
/// attenuation map: the same rays with `material` attenuating as the default tissue. Bit for
/// bit the render with [`region_baseline`]'s map and no inclusions, at the cost of a sum
/// ([`Mammogram::reweighted`]: the per-tissue path lengths do not depend on the attenuations).
pub fn baseline_of(
    image: &Mammogram,
    scene: &Scene,
    problem: &Problem,
    material: &str,
) -> Result<Mammogram, WorkflowError> {
    let base = region_baseline(scene, problem, material)?;
    let mu: Vec<f64> = (0..base.n_tissues()).map(|t| base.mu(t)).collect();
    Ok(image.reweighted(&mu)?)
}
