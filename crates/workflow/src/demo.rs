//! `mamma demo`: the seed's demonstration on the built-in phantom, with no input files, as
//! named stages a library user can call one at a time:
//!
//! 1. [`solve_state`]: one of the phantom presets (`examples/scenes/phantom-*.toml`: the quarter
//!    phantom, Hermite, neo-Hookean c1 = 426 Pa, exactly incompressible) solved: the CC (plate
//!    normal to z) and ML (normal to x) compressions, 37.5 %, frictionless plates, chest wall
//!    sliding; the prone and supine gravity states, chest wall fixed;
//! 2. [`render_view`]: the simulated mammogram of a compressed state with a spherical tumour at a
//!    material point (mirrored to the whole breast);
//! 3. [`localise_views`]: the tumour's region of interest detected in each mammogram,
//!    back-projected through the compressed body to the reference configuration, the candidate
//!    sets intersected: the localised tumour and its error against the true material point;
//!
//! With [`TumourModel::Region`] (the default) the tumour is a material region of every state's
//! scene ([`crate::imaging::with_tumour_region`]: 5x stiffer, carcinoma attenuation), solved
//! with the breast; stage 2 is [`render_region_view`] (attenuation per tissue, and the baseline
//! without the tumour's contrast) and stage 3 [`localise_rois`] on the ROIs by contrast
//! ([`contrast_rois`]); the inclusion channel is drawn as a diagnostic only.
//! [`TumourModel::Channel`] keeps the homogeneous breast and the renderer's tumour channel.
//!
//! 4. [`track_forward`]: the true and the localised tumour tracked into every state;
//! 5. [`draw_pictures`]: the reference breast and every state as a shaded 3D picture with the
//!    tumour marked, and the candidate sets in the reference breast (`crate::render`).
//!
//! [`demo`] runs them all (the CC solve, the longest, overlapped with the other states' solves,
//! the ML mammogram and the pictures that need no localisation) and writes `report.md` (with
//! the images), `summary.json`, the mammograms (PNG + JSON sidecars), a picture of the
//! candidate sets, the 3D pictures (`picture-*.png`), a state file and a VTU file per state.

pub use crate::demo_pictures::{
    DemoPicture, draw_candidates_picture, draw_pictures, draw_state_pictures,
};
use crate::error::WorkflowError;
use crate::images::{display_png, draw_candidates};
pub use crate::imaging::TumourModel;
use crate::imaging::{
    StateView, TUMOUR_MATERIAL, ViewKind, baseline_of, build_mesh, tumour as tumour_inclusion,
    tumour_points, with_tumour_region_on,
};
use crate::output::state_grid;
use crate::progress::Progress;
use crate::report::report;
use crate::run::solve_prepared;
use crate::summary::{PlateSummary, PointSummary, Warning, outside_warning};
use crate::track::{mirrored, track};
use mamma_hermite::Mesh;
use mamma_io::vtu::{SampledMesh, write_vtu};
use mamma_io::{SavedState, Staging, write_atomic, write_json_atomic};
use mamma_scene::{Prepared, Preset, Scene};
use mamma_tracking::{
    CandidateSet, Configuration, Inclusion, InverseMap, Mammogram, RenderOptions, Roi, detect_roi,
    detect_roi_contrast, localise,
};
use nalgebra::Vector3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::Instant;

/// The demo's default phantom semi-axes `[a, b, c]` \[m\]: half-width 40 mm, depth 120 mm,
/// half-height 80 mm (`examples/scenes/phantom-*.toml`, ../shared/benchmark-scenes.md).
pub const PHANTOM_SEMI_AXES: [f64; 3] = [0.040, 0.120, 0.080];

/// The demo's default tumour centre, a material point 16 mm below the skin \[m\].
pub const DEFAULT_TUMOUR: [f64; 3] = [0.012, 0.060, 0.025];

/// The demo's default tumour diameter \[m\].
pub const DEFAULT_TUMOUR_SIZE: f64 = 0.005;

/// The demo's default mammogram pixel size \[m\].
pub const DEFAULT_PIXEL: f64 = 0.5e-3;

/// Sampling spacing of the demo's candidate sets \[m\].
pub const CANDIDATE_SPACING: f64 = 0.5e-3;

/// The region of interest is where the tumour's path length exceeds a quarter of the smaller of
/// the tumour diameter and this \[m\].
const ROI_PATH_LENGTH: f64 = 0.002;

/// Options of `mamma demo`.
#[derive(Clone, Debug)]
pub struct DemoOptions {
    /// Output directory.
    pub out: PathBuf,
    /// Replace an existing result.
    pub force: bool,
    /// Tumour centre, a material point of the undeformed breast \[m\].
    pub tumour: [f64; 3],
    /// Tumour diameter \[m\].
    pub tumour_size: f64,
    /// Phantom semi-axes `[a, b, c]` \[m\].
    pub phantom: [f64; 3],
    /// Mesh level.
    pub level: usize,
    /// Mammogram pixel size \[m\].
    pub pixel: f64,
    /// How the tumour enters the model (default a material region).
    pub tumour_model: TumourModel,
}

impl Default for DemoOptions {
    fn default() -> Self {
        Self {
            out: PathBuf::from("demo-out"),
            force: false,
            tumour: DEFAULT_TUMOUR,
            tumour_size: DEFAULT_TUMOUR_SIZE,
            phantom: PHANTOM_SEMI_AXES,
            level: 1,
            pixel: DEFAULT_PIXEL,
            tumour_model: TumourModel::default(),
        }
    }
}

/// Localisation part of the demo summary.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LocalisationSummary {
    /// True tumour centre (material point) \[m\].
    pub truth: [f64; 3],
    /// Localised centre \[m\].
    pub estimate: [f64; 3],
    /// Distance between them \[m\].
    pub error: f64,
    /// Volume of the intersection of the candidate sets \[m^3\].
    pub volume: f64,
    /// Bounding box of the intersection \[m\].
    pub bbox: [[f64; 3]; 2],
}

/// One state of the demo.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct StateSummary {
    /// Scene name.
    pub name: String,
    /// Unknowns.
    pub dofs: usize,
    /// Load steps.
    pub load_steps: usize,
    /// Newton iterations.
    pub newton_iterations: usize,
    /// Wall time \[s\].
    pub wall_time_s: f64,
    /// V/V0.
    pub volume_ratio: f64,
    /// Plates.
    pub plates: Vec<PlateSummary>,
    /// Tracked points (the scene's, then the tumour truth and estimate).
    pub points: Vec<PointSummary>,
    /// The state's warnings, as in `mamma run`'s summary.json, and a tumour point outside the
    /// body.
    #[serde(default)]
    pub warnings: Vec<Warning>,
}

/// The tumour region of the demo's scenes.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TumourRegionSummary {
    /// Gauss points per element axis of every state.
    pub quadrature: usize,
    /// Gauss points inside the tumour.
    pub points: usize,
    /// The Gauss-point volume of the tumour material \[m^3\].
    pub volume: f64,
    /// The sphere's volume \[m^3\].
    pub sphere_volume: f64,
}

/// `summary.json` of the demo.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DemoSummary {
    /// Phantom semi-axes \[m\].
    pub phantom: [f64; 3],
    /// Tumour diameter \[m\].
    pub tumour_size: f64,
    /// How the tumour entered the model (`region` or `channel`).
    #[serde(default)]
    pub tumour_model: String,
    /// The tumour region's Gauss-point volume \[m^3\] and the Gauss order per axis that
    /// resolves it (region model only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tumour_region: Option<TumourRegionSummary>,
    /// The four states.
    pub states: Vec<StateSummary>,
    /// The localisation.
    pub localisation: LocalisationSummary,
    /// Whole demo wall time \[s\].
    pub wall_time_s: f64,
}

/// One solved state of the demo.
pub struct DemoState {
    /// Which preset.
    pub preset: Preset,
    /// The scene solved (the preset at the demo's semi-axes and level).
    pub scene: Scene,
    /// Its problem.
    pub prepared: Prepared,
    /// The solution.
    pub state: mamma_mechanics::State,
    /// Its geometry field (deformed node values).
    pub x: Vec<Vector3<f64>>,
    /// Its summary.
    pub summary: StateSummary,
    /// The sampled VTU grid with the state's fields, when the scene asks for VTU output.
    pub grid: Option<SampledMesh>,
}

/// Stage 1: solve one phantom preset at the given semi-axes \[m\] and mesh level. A failed
/// solve is an error (the demo keeps nothing of it).
pub fn solve_state(
    preset: Preset,
    phantom: [f64; 3],
    level: usize,
    progress: &dyn Progress,
) -> Result<DemoState, WorkflowError> {
    let path = scene_path(preset);
    solve_scene_state(preset, preset.phantom(phantom, level), &path, progress)
}

/// The name a preset's built-in scene goes by in messages.
pub(crate) fn scene_path(preset: Preset) -> PathBuf {
    PathBuf::from(format!("<built-in phantom-{}>", preset.short_name()))
}

/// Stage 1 with the tumour as a material region ([`crate::imaging::with_tumour_region`]): the preset at the
/// given semi-axes and level with a tumour of `diameter` \[m\] at the material point `tumour`.
/// Returns the state and the tumour's Gauss-point summary.
pub fn solve_tumour_state(
    preset: Preset,
    phantom: [f64; 3],
    level: usize,
    tumour: Vector3<f64>,
    diameter: f64,
    progress: &dyn Progress,
) -> Result<(DemoState, TumourRegionSummary), WorkflowError> {
    let scene = preset.phantom(phantom, level);
    let mesh = build_mesh(&scene, &tumour_scene_path(preset))?;
    solve_tumour_state_on(preset, scene, mesh, tumour, diameter, progress)
}

/// The name a preset's scene with a tumour region goes by in messages.
fn tumour_scene_path(preset: Preset) -> PathBuf {
    let kind = preset.short_name();
    PathBuf::from(format!("<built-in phantom-{kind} with a tumour region>"))
}

/// [`solve_tumour_state`] of `scene` (a preset's scene) on `mesh`, its mesh already built.
pub fn solve_tumour_state_on(
    preset: Preset,
    scene: Scene,
    mesh: Mesh,
    tumour: Vector3<f64>,
    diameter: f64,
    progress: &dyn Progress,
) -> Result<(DemoState, TumourRegionSummary), WorkflowError> {
    let path = tumour_scene_path(preset);
    let (scene, volume) = with_tumour_region_on(scene, &mesh, tumour, diameter, &path)?;
    let quadrature = scene.solver.quadrature.unwrap_or_default();
    let s = solve_scene_state_on(preset, scene, mesh, &path, progress)?;
    let (points, v) = tumour_points(&s.prepared.problem);
    debug_assert_eq!(v, volume);
    let summary = TumourRegionSummary {
        quadrature,
        points,
        volume,
        sphere_volume: std::f64::consts::PI / 6.0 * diameter.powi(3),
    };
    Ok((s, summary))
}

/// Stage 1 on any scene of a preset's kind (the preset names the state and its view): solve
/// `scene`, read from `path` (a mesh file is relative to it). A failed solve is an error.
pub fn solve_scene_state(
    preset: Preset,
    scene: Scene,
    path: &Path,
    progress: &dyn Progress,
) -> Result<DemoState, WorkflowError> {
    let mesh = build_mesh(&scene, path)?;
    solve_scene_state_on(preset, scene, mesh, path, progress)
}

/// [`solve_scene_state`] on `mesh`, the scene's mesh already built ([`build_mesh`]).
pub fn solve_scene_state_on(
    preset: Preset,
    scene: Scene,
    mesh: Mesh,
    path: &Path,
    progress: &dyn Progress,
) -> Result<DemoState, WorkflowError> {
    let kind = preset.short_name();
    let text = toml::to_string(&scene)?;
    let path = path.to_path_buf();
    let prepared = scene.clone().prepare_on(mesh, &text, &path)?;
    let contributions = prepared.contributions(&text, &path)?;
    let o = solve_prepared(&prepared, contributions, &path, kind, progress, None)?;
    if let Some(error) = o.failure {
        return Err(WorkflowError::DemoSolve { scene: kind, error });
    }
    let output = &prepared.scene.output;
    let grid = match output.vtu {
        true => Some(state_grid(
            &prepared,
            &o.state,
            o.solver.contributions(),
            output.vtu_subdivisions,
        )?),
        false => None,
    };
    let (state, s) = (o.state, o.summary);
    let summary = StateSummary {
        name: kind.into(),
        dofs: s.dofs,
        load_steps: s.load_steps,
        newton_iterations: s.newton_iterations,
        wall_time_s: s.wall_time_s,
        volume_ratio: s.volume_ratio,
        plates: s.plates,
        points: s.points,
        warnings: s.warnings,
    };
    let x = state.geometry(&prepared.problem);
    Ok(DemoState {
        preset,
        scene,
        prepared,
        state,
        x,
        summary,
        grid,
    })
}

/// A compressed state seen along its view, and its simulated mammogram.
pub struct RenderedView<'a> {
    /// The view (`cc` or `ml`).
    pub kind: ViewKind,
    /// The view and its fitted detector.
    pub view: StateView<'a>,
    /// The mammogram.
    pub image: Mammogram,
}

/// The view of a compression preset: CC along z, ML along x.
fn view_of(preset: Preset) -> ViewKind {
    match preset {
        Preset::PhantomMl => ViewKind::Ml,
        _ => ViewKind::Cc,
    }
}

/// Stage 2: render the mammogram of a compressed state with `inclusions` (material regions;
/// [`crate::imaging::tumour`]), `reference_map` the inverse map of the reference configuration
/// (mirror copies included).
pub fn render_view<'a>(
    state: &'a DemoState,
    reference_map: &InverseMap<'_>,
    inclusions: &[Inclusion],
    pixel: f64,
) -> Result<RenderedView<'a>, WorkflowError> {
    let kind = view_of(state.preset);
    let view = StateView::new(&state.prepared.problem.mesh, &state.x, kind, pixel)?;
    let image = view.view.render(
        &view.detector,
        reference_map,
        inclusions,
        &RenderOptions::default(),
    )?;
    Ok(RenderedView { kind, view, image })
}

/// Stage 2 with the tumour as a material region: the mammogram of a compressed state rendered
/// by attenuation per tissue (its scene's map; `diagnostic` inclusions are computed, they do not
/// attenuate), and the baseline: the same view with the tumour attenuating as the default tissue.
pub fn render_region_view<'a>(
    state: &'a DemoState,
    reference_map: &InverseMap<'_>,
    diagnostic: &[Inclusion],
    pixel: f64,
) -> Result<(RenderedView<'a>, Mammogram), WorkflowError> {
    let kind = view_of(state.preset);
    let problem = &state.prepared.problem;
    let view = StateView::new(&problem.mesh, &state.x, kind, pixel)?;
    let opts = RenderOptions::default();
    let map = state.scene.attenuation_map(problem)?;
    let (det, v) = (&view.detector, &view.view);
    let image = v.render_regions(det, reference_map, &map, diagnostic, &opts)?;
    let baseline = baseline_of(&image, &state.scene, problem, TUMOUR_MATERIAL)?;
    Ok((RenderedView { kind, view, image }, baseline))
}

/// The tumour's ROI in each view by its contrast alone: the pixels whose line integral exceeds
/// the baseline's by `(mu_tumour - mu_tissue)` times a quarter of `min(size, 2 mm)` of path
/// (the threshold of the channel model's path-length ROI, in attenuation). `baselines[k]` is
/// the baseline of `views[k]`.
pub fn contrast_rois(
    views: &[RenderedView<'_>],
    baselines: &[Mammogram],
    contrast: f64,
    size: f64,
) -> Result<Vec<Roi>, WorkflowError> {
    views
        .iter()
        .zip(baselines)
        .map(|(v, b)| contrast_roi(v, b, contrast, size))
        .collect()
}

/// [`contrast_rois`] of one view.
fn contrast_roi(
    view: &RenderedView<'_>,
    baseline: &Mammogram,
    contrast: f64,
    size: f64,
) -> Result<Roi, WorkflowError> {
    let threshold = contrast * 0.25 * size.min(ROI_PATH_LENGTH);
    detect_roi_contrast(&view.image, baseline, threshold).map_err(|source| WorkflowError::Roi {
        view: view.kind.name().into(),
        source,
    })
}

/// The result of [`localise_views`].
pub struct Localised {
    /// Truth, estimate, error, intersection.
    pub localisation: LocalisationSummary,
    /// One line per view (detector, ROI and candidate-set sizes).
    pub notes: Vec<String>,
    /// The candidate set of each view (reference configuration).
    pub sets: Vec<CandidateSet>,
    /// The centres of the intersection's voxels (reference configuration) \[m\].
    pub intersection: Vec<Vector3<f64>>,
}

/// Stage 3: detect the tumour's ROI in each view (where its path length exceeds a quarter of
/// `min(size, 2 mm)`), back-project it to `reference` and intersect the candidate sets; the
/// error is measured against `truth`.
pub fn localise_views(
    views: &[RenderedView<'_>],
    reference: &Configuration<'_>,
    truth: Vector3<f64>,
    size: f64,
) -> Result<Localised, WorkflowError> {
    localise_rois(views, &channel_rois(views, size)?, reference, truth)
}

/// The tumour's ROI in each view from the inclusion channel: where its path length exceeds a
/// quarter of `min(size, 2 mm)`.
fn channel_rois(views: &[RenderedView<'_>], size: f64) -> Result<Vec<Roi>, WorkflowError> {
    views.iter().map(|v| channel_roi(v, size)).collect()
}

/// [`channel_rois`] of one view.
fn channel_roi(view: &RenderedView<'_>, size: f64) -> Result<Roi, WorkflowError> {
    detect_roi(&view.image, 0.25 * size.min(ROI_PATH_LENGTH)).map_err(|source| WorkflowError::Roi {
        view: view.kind.name().into(),
        source,
    })
}

/// Stage 3 from given ROIs (`rois[k]` of `views[k]`): back-project each to `reference` and
/// intersect the candidate sets; the error is measured against `truth`.
pub fn localise_rois(
    views: &[RenderedView<'_>],
    rois: &[Roi],
    reference: &Configuration<'_>,
    truth: Vector3<f64>,
) -> Result<Localised, WorkflowError> {
    let mut sets = Vec::new();
    let mut notes = Vec::new();
    for (v, roi) in views.iter().zip(rois) {
        let name = v.kind.name();
        let det = &v.view.detector;
        let npix = roi.pixels(det)?.len();
        let set = CandidateSet::from_roi(&v.view.view, reference, det, roi, CANDIDATE_SPACING)?;
        notes.push(format!(
            "{}: {} x {} pixels of {:.2} mm; ROI {} pixels; candidate set {} samples",
            name.to_uppercase(),
            det.extent[0],
            det.extent[1],
            det.pixel_size * 1e3,
            npix,
            set.points.len()
        ));
        sets.push(set);
    }
    let refs: Vec<&CandidateSet> = sets.iter().collect();
    let loc = localise(&refs, Some(truth))?;
    let v3 = |v: Vector3<f64>| [v.x, v.y, v.z];
    Ok(Localised {
        localisation: LocalisationSummary {
            truth: v3(truth),
            estimate: v3(loc.centroid),
            error: loc.truth_distance.unwrap_or(f64::NAN),
            volume: loc.volume,
            bbox: [v3(loc.bbox_min), v3(loc.bbox_max)],
        },
        notes,
        sets,
        intersection: loc
            .grid
            .cells()
            .iter()
            .map(|c| loc.grid.cell_centre(c))
            .collect(),
    })
}

/// Render each compressed state with a spherical tumour of diameter `size` at the material point
/// `tumour`, and localise it from the views (stages 2 and 3). With `out`, writes the mammograms
/// (16-bit PNG + sidecar and a display PNG) and the picture of the candidate sets.
pub fn locate_tumour(
    states: &[&DemoState],
    tumour: Vector3<f64>,
    size: f64,
    pixel: f64,
    out: Option<&Path>,
) -> Result<Localised, WorkflowError> {
    locate_tumour_as(TumourModel::Channel, states, tumour, size, pixel, out)
}

/// Stages 2 and 3 for either tumour model. With [`TumourModel::Region`] (the states solved by
/// [`solve_tumour_state`]) the views are rendered by attenuation ([`render_region_view`], the
/// tumour sphere as a diagnostic channel), the ROIs detected by contrast ([`contrast_rois`]) and
/// the tumour localised from them; the truth is used only to measure the error.
pub fn locate_tumour_as(
    model: TumourModel,
    states: &[&DemoState],
    tumour: Vector3<f64>,
    size: f64,
    pixel: f64,
    out: Option<&Path>,
) -> Result<Localised, WorkflowError> {
    let mesh = &states[0].prepared.problem.mesh;
    let reference = mirrored(Configuration::reference(mesh))?;
    let ref_map = InverseMap::new(reference.clone())?;
    let inclusion = [tumour_inclusion(tumour, size)];
    let views = states
        .iter()
        .map(|s| render_as(model, s, &ref_map, &inclusion, pixel))
        .collect::<Result<Vec<_>, _>>()?;
    locate_rendered(views, &reference, tumour, size, out)
}

/// A view rendered for a tumour model: the mammogram, and with [`TumourModel::Region`] its
/// baseline.
pub struct ModelView<'a> {
    /// The view and its mammogram.
    pub view: RenderedView<'a>,
    /// With [`TumourModel::Region`] only: the baseline and the tumour's contrast.
    pub baseline: Option<Baseline>,
}

/// The baseline of a region-model view: the same view with the tumour attenuating as the
/// default tissue.
pub struct Baseline {
    /// The baseline mammogram.
    pub image: Mammogram,
    /// The tumour's attenuation over the default tissue's \[1/m\].
    pub contrast: f64,
}

impl ModelView<'_> {
    /// The tumour's ROI: by contrast against the baseline ([`contrast_rois`]) or, with no
    /// baseline, from the inclusion channel's path length ([`localise_views`]); `size` is the
    /// tumour diameter \[m\].
    pub fn roi(&self, size: f64) -> Result<Roi, WorkflowError> {
        match &self.baseline {
            Some(b) => contrast_roi(&self.view, &b.image, b.contrast, size),
            None => channel_roi(&self.view, size),
        }
    }
}

/// Stage 2 for either tumour model: [`render_view`] with the tumour `inclusion` as the channel,
/// or [`render_region_view`] with it as a diagnostic, and the baseline.
pub fn render_as<'a>(
    model: TumourModel,
    state: &'a DemoState,
    reference_map: &InverseMap<'_>,
    inclusion: &[Inclusion],
    pixel: f64,
) -> Result<ModelView<'a>, WorkflowError> {
    Ok(match model {
        TumourModel::Channel => ModelView {
            view: render_view(state, reference_map, inclusion, pixel)?,
            baseline: None,
        },
        TumourModel::Region => {
            let (view, image) = render_region_view(state, reference_map, inclusion, pixel)?;
            let tissue = state.scene.default_tissue.mu();
            let contrast = mamma_scene::TissueClass::Carcinoma.mu() - tissue;
            ModelView {
                view,
                baseline: Some(Baseline { image, contrast }),
            }
        }
    })
}

/// Stage 3 on views rendered by [`render_as`]: each view's ROI ([`ModelView::roi`]),
/// back-projected to `reference` and intersected. With `out`, writes the mammograms and the
/// picture of the candidate sets.
pub fn locate_rendered(
    views: Vec<ModelView<'_>>,
    reference: &Configuration<'_>,
    tumour: Vector3<f64>,
    size: f64,
    out: Option<&Path>,
) -> Result<Localised, WorkflowError> {
    let rois = views
        .iter()
        .map(|v| v.roi(size))
        .collect::<Result<Vec<_>, _>>()?;
    let views: Vec<RenderedView<'_>> = views.into_iter().map(|v| v.view).collect();
    if let Some(dir) = out {
        write_mammograms(dir, &views)?;
    }
    let located = localise_rois(&views, &rois, reference, tumour)?;
    if let Some(dir) = out {
        write_candidates(dir, reference.mesh, &located, tumour)?;
    }
    Ok(located)
}

/// Write each view's mammogram into `dir` (`mammogram-{view}.png`, 16-bit with its sidecar, and
/// `mammogram-{view}-display.png`).
pub(crate) fn write_mammograms(
    dir: &Path,
    views: &[RenderedView<'_>],
) -> Result<(), WorkflowError> {
    for v in views {
        let kind = v.kind.name();
        v.image
            .write_png(dir.join(format!("mammogram-{kind}.png")))?;
        display_png(&v.image, &dir.join(format!("mammogram-{kind}-display.png")))?;
    }
    Ok(())
}

/// The first two candidate sets of `located` (CC, ML) drawn over the extent of the reference
/// `mesh` into `dir/candidates.png`, with the estimate and `truth`; nothing with fewer sets.
pub(crate) fn write_candidates(
    dir: &Path,
    mesh: &Mesh,
    located: &Localised,
    truth: Vector3<f64>,
) -> Result<(), WorkflowError> {
    if located.sets.len() < 2 {
        return Ok(());
    }
    let pos = mesh.node_positions();
    let extent: [f64; 3] = std::array::from_fn(|a| pos.iter().map(|p| p[a]).fold(0.0, f64::max));
    draw_candidates(
        &dir.join("candidates.png"),
        extent,
        &located.sets[0].points,
        &located.sets[1].points,
        &Vector3::from(located.localisation.estimate),
        &truth,
    )
}

/// Stage 4: the true and the localised tumour tracked into every state (appended to each
/// state's points as `tumour (truth)` and `tumour (estimate)`); one outside the body is not
/// tracked and warns (`WarningKind::PointOutside`).
pub fn track_forward(
    states: &mut [DemoState],
    truth: [f64; 3],
    estimate: [f64; 3],
) -> Result<(), WorkflowError> {
    for s in states {
        let t = track(&s.prepared.problem.mesh, &s.x, &[truth, estimate])?;
        for (name, material, d) in [
            ("tumour (truth)", truth, t[0]),
            ("tumour (estimate)", estimate, t[1]),
        ] {
            if d.is_none() {
                s.summary.warnings.push(outside_warning(
                    name,
                    material,
                    "the localised region lies outside the phantom",
                ));
            }
            s.summary.points.push(PointSummary {
                name: name.into(),
                material,
                deformed: d.map(|v| [v.x, v.y, v.z]),
            });
        }
    }
    Ok(())
}

fn invalid(option: &'static str, message: String) -> WorkflowError {
    WorkflowError::InvalidOption { option, message }
}

/// Check the options before anything is solved or written, naming the option.
pub fn validate(opts: &DemoOptions) -> Result<(), WorkflowError> {
    let [a, b, c] = opts.phantom;
    if !(opts.tumour_size.is_finite() && opts.tumour_size > 0.0) {
        return Err(invalid("--tumour-size", "--tumour-size must be > 0".into()));
    }
    if !opts.phantom.iter().all(|v| v.is_finite() && *v > 0.0) {
        return Err(invalid(
            "--phantom",
            format!(
                "--phantom {:?} m: the semi-axes must be finite and > 0",
                opts.phantom
            ),
        ));
    }
    if opts.level == 0 {
        return Err(invalid(
            "--level",
            "--level must be at least 1 (1: 102 elements in the quarter model)".into(),
        ));
    }
    if !(opts.pixel.is_finite() && opts.pixel > 0.0) {
        return Err(invalid(
            "--pixel",
            format!("--pixel {} m must be finite and > 0", opts.pixel),
        ));
    }
    let t = opts.tumour;
    let e2: f64 = (0..3).map(|i| (t[i] / opts.phantom[i]).powi(2)).sum();
    if !(t.iter().all(|v| v.is_finite())) || e2 >= 1.0 || t[1] <= 0.0 {
        return Err(invalid(
            "--tumour",
            format!(
                "--tumour {:?} m is not inside the phantom (x/a)^2 + (y/b)^2 + (z/c)^2 < 1, y > 0 with a, b, c = {a}, {b}, {c} m",
                opts.tumour
            ),
        ));
    }
    Ok(())
}

/// Write a solved state's VTU grid and state file into `dir` (`{kind}.vtu`,
/// `{kind}-state.json`).
pub(crate) fn write_state(dir: &Path, s: &DemoState) -> Result<(), WorkflowError> {
    let kind = s.preset.short_name();
    if let Some(grid) = &s.grid {
        write_vtu(dir.join(format!("{kind}.vtu")), grid)?;
    }
    SavedState {
        scene: s.scene.clone(),
        state: s.state.clone(),
    }
    .save(&dir.join(format!("{kind}-state.json")))?;
    Ok(())
}

/// The report's notes: how the tumour entered the model, then the views'.
fn tumour_notes(summary: &DemoSummary, views: &[String]) -> Vec<String> {
    let model = match &summary.tumour_region {
        Some(r) => format!(
            "Tumour: a material region {}x stiffer than the tissue, carcinoma attenuation, {}^3 Gauss points per element, {} in the tumour ({:.1} mm^3 of Gauss-point volume for the sphere's {:.1} mm^3); ROI by contrast alone",
            crate::imaging::TUMOUR_STIFFNESS_RATIO,
            r.quadrature,
            r.points,
            r.volume * 1e9,
            r.sphere_volume * 1e9
        ),
        None => "Tumour: the renderer's inclusion channel (no stiffness); ROI from its path length"
            .into(),
    };
    std::iter::once(model)
        .chain(views.iter().cloned())
        .collect()
}

/// A state of the demo solved, with its tumour's Gauss-point summary under
/// [`TumourModel::Region`].
pub type SolvedState = (DemoState, Option<TumourRegionSummary>);

/// Stage 1 for every state of the demo ([`Preset::PHANTOM_STATES`], in that order), solved
/// concurrently on the current rayon pool: the solves are independent and each is bitwise
/// independent of the thread count (docs/performance.md, "Determinism"), so the result is that of
/// solving them one after the other. With [`TumourModel::Region`] each state comes with its
/// tumour's Gauss-point summary. The first failed state (in the preset order) is the error.
pub fn solve_demo_states(
    opts: &DemoOptions,
    progress: &dyn Progress,
) -> Result<Vec<SolvedState>, WorkflowError> {
    let results: Vec<Result<_, WorkflowError>> = demo_jobs(opts)?
        .into_par_iter()
        .map(|job| solve_demo_state(opts, job, progress))
        .collect();
    results.into_iter().collect()
}

/// One state of the demo to solve: its preset, scene and built mesh.
pub(crate) type DemoJob = (Preset, Scene, Mesh);

/// The demo's states ([`Preset::PHANTOM_STATES`], in that order) at its semi-axes and level,
/// each distinct mesh built once ([`shared_meshes`]).
fn demo_jobs(opts: &DemoOptions) -> Result<Vec<DemoJob>, WorkflowError> {
    phantom_jobs(&Preset::PHANTOM_STATES, opts)
}

/// `presets` at the demo's semi-axes and level, in that order, each distinct mesh built once
/// ([`shared_meshes`]).
pub(crate) fn phantom_jobs(
    presets: &[Preset],
    opts: &DemoOptions,
) -> Result<Vec<DemoJob>, WorkflowError> {
    let scenes: Vec<Scene> = presets
        .iter()
        .map(|p| p.phantom(opts.phantom, opts.level))
        .collect();
    let meshes = shared_meshes(presets, &scenes)?;
    Ok(presets
        .iter()
        .copied()
        .zip(scenes)
        .zip(meshes)
        .map(|((p, s), m)| (p, s, m))
        .collect())
}

/// Stage 1 of one demo state by the demo's tumour model.
fn solve_demo_state(
    opts: &DemoOptions,
    (preset, scene, mesh): DemoJob,
    progress: &dyn Progress,
) -> Result<SolvedState, WorkflowError> {
    match opts.tumour_model {
        TumourModel::Channel => {
            solve_scene_state_on(preset, scene, mesh, &scene_path(preset), progress)
                .map(|s| (s, None))
        }
        TumourModel::Region => {
            let tumour = Vector3::from(opts.tumour);
            solve_tumour_state_on(preset, scene, mesh, tumour, opts.tumour_size, progress)
                .map(|(s, r)| (s, Some(r)))
        }
    }
}

/// The meshes of `scenes`, each distinct `[mesh]` section built (generated and fitted) once:
/// the four phantom states share one mesh, so the demo fits the phantom once, not four times.
pub(crate) fn shared_meshes(
    presets: &[Preset],
    scenes: &[Scene],
) -> Result<Vec<Mesh>, WorkflowError> {
    let mut out: Vec<Mesh> = Vec::with_capacity(scenes.len());
    for (i, scene) in scenes.iter().enumerate() {
        let mesh = match scenes[..i].iter().position(|s| s.mesh == scene.mesh) {
            Some(j) => out[j].clone(),
            None => build_mesh(scene, &scene_path(presets[i]))?,
        };
        out.push(mesh);
    }
    Ok(out)
}

/// How the demo renders a compressed state: the tumour model, the reference configuration's
/// inverse map (mirror copies included), the tumour inclusion and the pixel size \[m\].
struct ViewSetup<'r> {
    model: TumourModel,
    reference_map: &'r InverseMap<'r>,
    inclusion: [Inclusion; 1],
    pixel: f64,
}

impl ViewSetup<'_> {
    /// Stage 2 of `state` ([`render_as`]).
    fn render<'a>(&self, state: &'a DemoState) -> Result<ModelView<'a>, WorkflowError> {
        render_as(
            self.model,
            state,
            self.reference_map,
            &self.inclusion,
            self.pixel,
        )
    }
}

/// What [`solve_overlapped`] gives: the CC state, the ML view (its state is the first of the
/// others), and the pictures of the reference and the other states.
struct Overlapped<'a> {
    cc: SolvedState,
    ml: ModelView<'a>,
    pictures: Vec<DemoPicture>,
}

/// Stages 1, 2 and 5 overlapped on the current rayon pool. The CC compression (`jobs[0]`, the
/// longest solve: 19 Newton iterations at level 1) runs on one branch; the other solves the
/// remaining states (ML first) into `others`, renders the ML mammogram, writes those states
/// into `dir` and draws the reference's and their pictures while CC is still solving. Each
/// piece is the computation it is alone, so the result does not depend on the overlap. A
/// failed CC solve is the error before any other.
fn solve_overlapped<'a>(
    opts: &DemoOptions,
    mut jobs: Vec<DemoJob>,
    setup: &ViewSetup<'_>,
    dir: &Path,
    others: &'a OnceLock<Vec<SolvedState>>,
    progress: &dyn Progress,
) -> Result<Overlapped<'a>, WorkflowError> {
    let cc = jobs.remove(0);
    let (cc, rest) = rayon::join(
        || solve_demo_state(opts, cc, progress),
        || -> Result<_, WorkflowError> {
            let solved = jobs
                .into_par_iter()
                .map(|job| solve_demo_state(opts, job, progress))
                .collect::<Result<Vec<_>, _>>()?;
            let solved = others.get_or_init(|| solved);
            let states: Vec<&DemoState> = solved.iter().map(|(s, _)| s).collect();
            let ml = setup.render(states[0])?;
            for s in &states {
                write_state(dir, s)?;
            }
            let pictures =
                draw_state_pictures(dir, Some(states[0]), &states, opts.tumour, opts.tumour_size)?;
            Ok((ml, pictures))
        },
    );
    let cc = cc?;
    let (ml, pictures) = rest?;
    Ok(Overlapped { cc, ml, pictures })
}

/// Run the demonstration: every stage, with the outputs written into `opts.out` atomically.
pub fn demo(opts: &DemoOptions, progress: &dyn Progress) -> Result<DemoSummary, WorkflowError> {
    let t0 = Instant::now();
    validate(opts)?;
    let staging = Staging::new(&opts.out, opts.force)?;
    let dir = staging.dir.clone();
    let tumour = Vector3::from(opts.tumour);
    let jobs = demo_jobs(opts)?;
    let reference_mesh = jobs[0].2.clone();
    let reference = mirrored(Configuration::reference(&reference_mesh))?;
    let setup = ViewSetup {
        model: opts.tumour_model,
        reference_map: &InverseMap::new(reference.clone())?,
        inclusion: [tumour_inclusion(tumour, opts.tumour_size)],
        pixel: opts.pixel,
    };
    let others = OnceLock::new();
    let early = solve_overlapped(opts, jobs, &setup, &dir, &others, progress)?;
    let (cc, cc_region) = early.cc;
    write_state(&dir, &cc)?;
    let views = vec![setup.render(&cc)?, early.ml];
    let located = locate_rendered(views, &reference, tumour, opts.tumour_size, Some(&dir))?;
    let pictures = with_cc_pictures(&dir, early.pictures, &cc, &located, opts)?;
    let mut solved = vec![(cc, cc_region)];
    solved.extend(others.into_inner().unwrap_or_default());
    let (mut solved, regions): (Vec<DemoState>, Vec<Option<TumourRegionSummary>>) =
        solved.into_iter().unzip();
    let region = regions.into_iter().flatten().last();
    let loc = located.localisation.clone();
    track_forward(&mut solved, opts.tumour, loc.estimate)?;
    let summary = DemoSummary {
        phantom: opts.phantom,
        tumour_size: opts.tumour_size,
        tumour_model: opts.tumour_model.name().into(),
        tumour_region: region,
        states: solved.into_iter().map(|s| s.summary).collect(),
        localisation: loc,
        wall_time_s: t0.elapsed().as_secs_f64(),
    };
    write_json_atomic(&dir.join("summary.json"), &summary)?;
    write_atomic(
        &dir.join("report.md"),
        (report(&summary, &tumour_notes(&summary, &located.notes))
            + &crate::demo_pictures::report_section(&pictures))
            .as_bytes(),
    )?;
    staging.commit()?;
    Ok(summary)
}

/// The demo's pictures in [`draw_pictures`]' order: `early` (the reference's, then ML's,
/// prone's and supine's) with CC's after the reference, and the candidate sets last; CC's
/// and the candidates' drawn concurrently.
fn with_cc_pictures(
    dir: &Path,
    mut early: Vec<DemoPicture>,
    cc: &DemoState,
    located: &Localised,
    opts: &DemoOptions,
) -> Result<Vec<DemoPicture>, WorkflowError> {
    let (cc_picture, candidates) = rayon::join(
        || draw_state_pictures(dir, None, &[cc], opts.tumour, opts.tumour_size),
        || draw_candidates_picture(dir, cc, located),
    );
    let at = early.len().min(1);
    early.splice(at..at, cc_picture?);
    early.push(candidates?);
    Ok(early)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The demo's states share one fitted mesh, and it is the mesh each state's scene builds
    /// alone; a scene with another `[mesh]` section gets its own.
    #[test]
    fn shared_meshes_build_each_distinct_mesh_once_and_equal_the_separate_builds() {
        let presets = [Preset::PhantomCc, Preset::PhantomProne, Preset::PhantomMl];
        let mut scenes: Vec<Scene> = presets
            .iter()
            .map(|p| p.phantom(PHANTOM_SEMI_AXES, 1))
            .collect();
        scenes[2] = Preset::PhantomMl.phantom([0.05, 0.12, 0.08], 1);
        let shared = shared_meshes(&presets, &scenes).unwrap();
        for (scene, mesh) in scenes.iter().zip(&shared) {
            assert_eq!(mesh, &build_mesh(scene, Path::new("alone")).unwrap());
        }
        assert_eq!(shared[0], shared[1]);
        assert_ne!(shared[0], shared[2]);
    }
}
