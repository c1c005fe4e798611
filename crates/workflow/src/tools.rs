//! The single-step commands on saved states (`state.json` written by `mamma run` or
//! `mamma demo`): `mammogram`, `track`, `locate`, `compare`, as functions.

use crate::error::WorkflowError;
use crate::imaging::{StateView, ViewKind, baseline_of, tumour};
use crate::track::{mirrored, track};
use mamma_hermite::faces::SKIN;
use mamma_io::SavedState;
use mamma_scene::{Prepared, Scene};
use mamma_tracking::{
    CandidateSet, Configuration, InverseMap, RenderOptions, Roi, SkinSurface,
    candidates_from_marked_png, detect_roi_contrast, localise, read_point_cloud,
};
use nalgebra::Vector3;
use serde::Serialize;
use std::path::Path;

/// Sub-quads per face edge of the skin triangulation that starts `compare`'s closest-point
/// searches.
const SKIN_SUBDIVISIONS: usize = 8;

/// A saved state with its rebuilt problem.
pub struct Loaded {
    /// The scene and mesh.
    pub prepared: Prepared,
    /// The state.
    pub state: mamma_mechanics::State,
}

impl Loaded {
    /// The state's geometry field (deformed node values).
    pub fn geometry(&self) -> Vec<Vector3<f64>> {
        self.state.geometry(&self.prepared.problem)
    }
}

/// Load `state.json` and rebuild its problem; checks that the state fits the mesh.
pub fn load_state(path: &Path) -> Result<Loaded, WorkflowError> {
    let saved = SavedState::<Scene>::read(path)?;
    let scene_text = toml::to_string(&saved.scene)?;
    let prepared = saved.scene.prepare(&scene_text, path)?;
    let (state, mesh) = (
        saved.state.displacement.len(),
        prepared.problem.mesh.n_dofs(),
    );
    if state != mesh {
        return Err(WorkflowError::StateMismatch {
            path: path.to_path_buf(),
            state,
            mesh,
        });
    }
    Ok(Loaded {
        prepared,
        state: saved.state,
    })
}

/// Parse `x,y,z`.
pub fn parse_vec3(s: &str) -> Result<[f64; 3], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| format!("`{s}`: {e} (expected x,y,z)"))?;
    if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
        return Err(format!("`{s}`: expected three finite numbers x,y,z"));
    }
    Ok([v[0], v[1], v[2]])
}

/// A mammogram request: the view, an optional spherical tumour (material centre \[m\] and
/// diameter \[m\]) and the pixel size \[m\].
#[derive(Clone, Copy, Debug)]
pub struct MammogramSpec {
    /// The view.
    pub view: ViewKind,
    /// Tumour centre (material point) \[m\].
    pub tumour: Option<[f64; 3]>,
    /// Tumour diameter \[m\].
    pub tumour_size: f64,
    /// Pixel size \[m\].
    pub pixel: f64,
}

/// `mamma mammogram`: render a state to a 16-bit PNG (+ JSON sidecar). A state whose scene has
/// material regions is rendered by attenuation per tissue (`Scene::attenuation_map`), the
/// `--tumour` sphere then a diagnostic channel only (in the sidecar, not attenuating); without
/// regions the tissue attenuates homogeneously and the sphere as an inclusion.
pub fn mammogram(state: &Path, spec: &MammogramSpec, out: &Path) -> Result<(), WorkflowError> {
    let l = load_state(state)?;
    let mesh = &l.prepared.problem.mesh;
    let x = l.geometry();
    let ref_map = InverseMap::new(mirrored(Configuration::reference(mesh))?)?;
    let v = StateView::new(mesh, &x, spec.view, spec.pixel)?;
    let inclusions: Vec<_> = spec
        .tumour
        .map(|c| tumour(Vector3::from(c), spec.tumour_size))
        .into_iter()
        .collect();
    let opts = RenderOptions::default();
    let problem = &l.prepared.problem;
    let img = match problem.tissues() {
        Some(_) => {
            let map = l.prepared.scene.attenuation_map(problem)?;
            v.view
                .render_regions(&v.detector, &ref_map, &map, &inclusions, &opts)?
        }
        None => v.view.render(&v.detector, &ref_map, &inclusions, &opts)?,
    };
    img.write_png(out)?;
    Ok(())
}

/// A tracked point.
#[derive(Serialize)]
pub struct Tracked {
    /// Reference position \[m\].
    pub material: [f64; 3],
    /// Position in the state \[m\] (null: outside the body).
    pub deformed: Option<[f64; 3]>,
}

/// `mamma track`: material points into a state.
pub fn track_points(state: &Path, points: &[[f64; 3]]) -> Result<Vec<Tracked>, WorkflowError> {
    let l = load_state(state)?;
    let t = track(&l.prepared.problem.mesh, &l.geometry(), points)?;
    Ok(points
        .iter()
        .zip(t)
        .map(|(p, d)| Tracked {
            material: *p,
            deformed: d.map(|v| [v.x, v.y, v.z]),
        })
        .collect())
}

/// One view of `mamma locate`: a state, a view and the region of interest.
pub struct LocateView<'a> {
    /// State file.
    pub state: &'a Path,
    /// The view.
    pub view: ViewKind,
    /// The region of interest.
    pub roi: LocateRoi<'a>,
}

/// Where the region of interest of a `mamma locate` view is given.
#[derive(Clone, Copy, Debug)]
pub enum LocateRoi<'a> {
    /// A rectangle on the detector `mamma mammogram` fits for the state and view, in mm
    /// `[u0, v0, u1, v1]` (as in the mammogram's sidecar).
    DetectorMm([f64; 4]),
    /// A pixel rectangle marked on a PNG written by `mamma mammogram` (or `mamma demo`):
    /// columns `min[0]..max[0]`, rows `min[1]..max[1]`, half-open; the detector is read from the
    /// PNG's JSON sidecar, so the image may have any pixel size.
    MarkedPng {
        /// The PNG (its sidecar `*.json` beside it).
        png: &'a Path,
        /// First column and row.
        min: [usize; 2],
        /// One past the last column and row.
        max: [usize; 2],
    },
    /// The ROI a material region of the state's scene makes by its contrast alone (`tumour` in
    /// the states `mamma demo` writes): the pixels of the state's mammogram (rendered by
    /// attenuation per tissue on the fitted detector) whose line integral exceeds that of the
    /// same view with the material attenuating as the default tissue by its contrast times
    /// [`CONTRAST_PATH`].
    Contrast {
        /// The material's name.
        material: &'a str,
    },
}

/// Path through a material region above which a pixel is in its contrast ROI \[m\]: a quarter
/// of 2 mm, the demo's threshold for its 5 mm tumour (`demo::contrast_rois`).
pub const CONTRAST_PATH: f64 = 0.5e-3;

/// The contrast ROI of `material` in the view `sv` of the loaded state `l` ([`LocateRoi::Contrast`]).
fn contrast_roi(
    sv: &StateView<'_>,
    l: &Loaded,
    reference: &InverseMap<'_>,
    material: &str,
) -> Result<Roi, WorkflowError> {
    let (problem, scene) = (&l.prepared.problem, &l.prepared.scene);
    let names = problem.tissues().map_or(&[][..], |t| t.names());
    let t = names.iter().position(|n| n == material).filter(|&t| t > 0);
    let map = scene.attenuation_map(problem)?;
    let contrast = t.map_or(0.0, |t| map.mu(t) - map.mu(0));
    if !(contrast > 0.0) {
        return Err(WorkflowError::InvalidOption {
            option: "--contrast",
            message: format!(
                "--contrast: the state's scene has no material `{material}` attenuating more than its default tissue (materials: {names:?})"
            ),
        });
    }
    let opts = RenderOptions::default();
    let (det, view) = (&sv.detector, &sv.view);
    let image = view.render_regions(det, reference, &map, &[], &opts)?;
    let baseline = baseline_of(&image, scene, problem, material)?;
    Ok(detect_roi_contrast(
        &image,
        &baseline,
        contrast * CONTRAST_PATH,
    )?)
}

/// Result of `mamma locate`.
#[derive(Serialize)]
pub struct Located {
    /// Centroid of the intersection (reference configuration) \[m\].
    pub centroid: [f64; 3],
    /// Intersection volume \[m^3\].
    pub volume: f64,
    /// Bounding box \[m\].
    pub bbox: [[f64; 3]; 2],
}

/// The candidate set of one view's ROI, back-projected to the reference configuration.
fn candidate_set(
    v: &LocateView<'_>,
    l: &Loaded,
    pixel: f64,
    spacing: f64,
) -> Result<CandidateSet, WorkflowError> {
    let mesh = &l.prepared.problem.mesh;
    let reference = mirrored(Configuration::reference(mesh))?;
    let x = l.geometry();
    let sv = StateView::new(mesh, &x, v.view, pixel)?;
    let r = match v.roi {
        LocateRoi::DetectorMm(r) => r,
        LocateRoi::MarkedPng { png, min, max } => {
            return Ok(candidates_from_marked_png(
                &sv.view, &reference, png, min, max, spacing,
            )?);
        }
        LocateRoi::Contrast { material } => {
            let ref_map = InverseMap::new(reference.clone())?;
            let roi = contrast_roi(&sv, l, &ref_map, material)?;
            let set = CandidateSet::from_roi(&sv.view, &reference, &sv.detector, &roi, spacing)?;
            return Ok(set);
        }
    };
    let roi = Roi::DetectorRect {
        min: [r[0].min(r[2]) * 1e-3, r[1].min(r[3]) * 1e-3],
        max: [r[0].max(r[2]) * 1e-3, r[1].max(r[3]) * 1e-3],
    };
    Ok(CandidateSet::from_roi(
        &sv.view,
        &reference,
        &sv.detector,
        &roi,
        spacing,
    )?)
}

/// `mamma locate`: intersect the back-projected ROIs of two or more views (pixel size of the
/// fitted detectors and sampling spacing of the candidate sets \[m\]).
pub fn locate(
    views: &[LocateView<'_>],
    pixel: f64,
    spacing: f64,
) -> Result<Located, WorkflowError> {
    if views.len() < 2 {
        return Err(WorkflowError::TooFewViews);
    }
    let loaded: Vec<Loaded> = views
        .iter()
        .map(|v| load_state(v.state))
        .collect::<Result<_, _>>()?;
    let sets: Vec<CandidateSet> = views
        .iter()
        .zip(&loaded)
        .map(|(v, l)| candidate_set(v, l, pixel, spacing))
        .collect::<Result<_, _>>()?;
    let refs: Vec<&CandidateSet> = sets.iter().collect();
    let loc = localise(&refs, None)?;
    Ok(Located {
        centroid: [loc.centroid.x, loc.centroid.y, loc.centroid.z],
        volume: loc.volume,
        bbox: [
            [loc.bbox_min.x, loc.bbox_min.y, loc.bbox_min.z],
            [loc.bbox_max.x, loc.bbox_max.y, loc.bbox_max.z],
        ],
    })
}

/// `mamma compare`: distances from a point cloud to the skin of a state.
#[derive(Serialize)]
pub struct Compared {
    /// Points compared.
    pub points: usize,
    /// RMS distance \[m\].
    pub rms: f64,
    /// Largest distance \[m\].
    pub max: f64,
    /// Mean distance \[m\].
    pub mean: f64,
}

/// `mamma compare STATE --points FILE`: distances from a point cloud \[m\] to the `skin` of a
/// state.
pub fn compare(state: &Path, points: &Path) -> Result<Compared, WorkflowError> {
    let l = load_state(state)?;
    let pts = read_point_cloud(points)?;
    skin_distances(&l.prepared.problem.mesh, &l.geometry(), &pts, state)
}

/// Distances from `points` \[m\] to the `skin` of `mesh` in the geometry `x` (mirror copies of
/// a part model included); `path` names the mesh's file in the error of a mesh without skin.
pub fn skin_distances(
    mesh: &mamma_hermite::Mesh,
    x: &[Vector3<f64>],
    points: &[Vector3<f64>],
    path: &Path,
) -> Result<Compared, WorkflowError> {
    if !mesh.face_sets().contains_key(SKIN) {
        let mut face_sets: Vec<String> = mesh.face_sets().keys().cloned().collect();
        face_sets.sort_unstable();
        return Err(WorkflowError::NoSkin {
            path: path.to_path_buf(),
            face_sets,
        });
    }
    let skin = SkinSurface::skin(mirrored(Configuration::new(mesh, x)?)?, SKIN_SUBDIVISIONS)?;
    let c = skin.compare(points)?;
    Ok(Compared {
        points: c.n,
        rms: c.rms,
        max: c.max,
        mean: c.mean,
    })
}
