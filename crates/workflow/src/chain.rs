//! The chain from an imaged prone shape (issue 15, item 3), as named stages:
//!
//! 1. [`unload_imaged`]: a loaded scene (`[mesh] state = "loaded"`, the breast as a prone MRI
//!    shows it, with the loads it carries) unloaded to its stress-free reference and checked by
//!    solving its loads forward again ([`crate::unload::unload_and_check`]);
//! 2. [`solve_compressions`]: the demo's CC and ML compressions (the phantom presets' plates,
//!    37.5 %, frictionless, chest wall sliding) solved from that reference, written as
//!    `reference.mesh.json` in the output directory and read back as `[mesh] file`;
//! 3. [`model_views`]: the mammograms (what the real compressions show) paired with the views of
//!    the simulated compressions, through which their regions of interest are back-projected;
//!    [`crate::demo::localise_views`] then intersects the candidate sets in the reference;
//! 4. [`track_back`]: the located tumour carried from the reference into the prone image, where
//!    a radiologist compares, with the error there and in the reference.
//!
//! [`demo_from_prone`] (`mamma demo --from-prone SCENE`) runs the chain on an imaged phantom
//! (`examples/scenes/phantom-prone-imaged.toml`): the true reference is the built-in phantom at
//! `--level`, whose CC and ML compressions give the mammograms; the tumour is the demo's material
//! point carried into the prone image. Beside the chain it runs the self-consistent demo's
//! localisation on the same mammograms (the true compressions, the true reference), so the
//! chain's error can be read against the localisation's own. Output (written atomically):
//! `summary.json` ([`ProneDemoSummary`]), `reference.mesh.json`, the mammograms, the candidate
//! sets, the 3D pictures (the reference, CC, ML and the prone state solved from the reference
//! with the tumour marked), and a state and VTU file per state.

use crate::demo::{
    DemoOptions, DemoState, LocalisationSummary, Localised, RenderedView, StateSummary,
    draw_pictures, localise_views, phantom_jobs, render_view, scene_path, solve_scene_state,
    solve_scene_state_on, track_forward, validate, write_candidates, write_mammograms, write_state,
};
use crate::error::WorkflowError;
use crate::imaging::{StateView, VIEW_SUBDIVISIONS, tumour as tumour_inclusion};
use crate::progress::Progress;
use crate::run::read_scene;
use crate::track::mirrored;
use crate::unload::{REFERENCE_MESH_FILE, UnloadSummary, require_loaded, unload_and_check};
use mamma_hermite::{Mesh, write_mesh_file};
use mamma_io::{Staging, write_json_atomic};
use mamma_scene::{MeshSection, Preset};
use mamma_tracking::{Configuration, InverseMap, View, map_point};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Millimetres per metre (the chain's errors are reported in mm, as a radiologist reads them).
const MM_PER_M: f64 = 1e3;

/// The compressions of the chain, in the order their views are localised (CC, then ML).
pub const COMPRESSIONS: [Preset; 2] = [Preset::PhantomCc, Preset::PhantomMl];

fn v3(v: Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// A loaded scene unloaded (stage 1).
pub struct ImagedBody {
    /// The loaded scene file.
    pub scene: PathBuf,
    /// The mesh as imaged (the loaded geometry on the scene's topology).
    pub imaged: Mesh,
    /// The recovered reference (the same topology).
    pub reference: Mesh,
    /// Status, iterations, residual and the forward check's geometry error.
    pub summary: UnloadSummary,
}

/// Stage 1: read the loaded scene at `scene_path`, unload it with its `[unload]` settings and
/// check the reference forward. A scene that is not loaded is an error at its `[mesh]` line; a
/// failed unloading is [`WorkflowError::Unload`].
pub fn unload_imaged(scene_path: &Path) -> Result<ImagedBody, WorkflowError> {
    let (text, scene) = read_scene(scene_path)?;
    require_loaded(&scene, &text, scene_path)?;
    let prepared = scene.prepare(&text, scene_path)?;
    let (u, summary) = unload_and_check(prepared, &text, scene_path)?;
    let imaged = u.unloaded.reference.with_geometry(u.loaded)?;
    Ok(ImagedBody {
        scene: scene_path.to_path_buf(),
        imaged,
        reference: u.unloaded.reference,
        summary,
    })
}

/// Where the material point at `p` of configuration `from` lies in the configuration `to` of
/// the same mesh topology (geometry coefficients `to`), mirror copies included. A point outside
/// `from` is [`WorkflowError::OutsideBody`] naming `what`.
pub fn carry_point(
    from: &Mesh,
    to: &[Vector3<f64>],
    p: Vector3<f64>,
    what: &'static str,
) -> Result<Vector3<f64>, WorkflowError> {
    let map = InverseMap::new(mirrored(Configuration::reference(from))?)?;
    let target = mirrored(Configuration::new(from, to)?)?;
    map_point(&map, &target, &p)?.ok_or(WorkflowError::OutsideBody { what, point: v3(p) })
}

/// Stage 2: write `reference` as the mesh file `file` (e.g. [`REFERENCE_MESH_FILE`]) into `dir`
/// and solve the CC and ML presets (at the demo's semi-axes, which place the plates, and
/// `level`) from it.
pub fn solve_compressions(
    dir: &Path,
    reference: &Mesh,
    file: &str,
    phantom: [f64; 3],
    level: usize,
    progress: &dyn Progress,
) -> Result<Vec<DemoState>, WorkflowError> {
    write_mesh_file(reference, dir.join(file))?;
    COMPRESSIONS
        .iter()
        .map(|&preset| {
            let mut scene = preset.phantom(phantom, level);
            scene.mesh = MeshSection::file(file);
            let path = dir.join(preset.file_name());
            solve_scene_state(preset, scene, &path, progress)
        })
        .collect()
}

/// The imaged scene's own loads solved from the reference written into `dir` by
/// [`solve_compressions`] (what `mamma run` on the loaded scene does after unloading): the prone
/// state, for its picture and the tracked points (named `prone`).
pub fn solve_imaged_loads(
    dir: &Path,
    scene_path: &Path,
    progress: &dyn Progress,
) -> Result<DemoState, WorkflowError> {
    let (_, mut scene) = read_scene(scene_path)?;
    scene.mesh = MeshSection::file(REFERENCE_MESH_FILE);
    scene.unload = None;
    let path = dir.join(Preset::PhantomProne.file_name());
    solve_scene_state(Preset::PhantomProne, scene, &path, progress)
}

/// Stage 3: each mammogram of `images` with the view of the simulated compression of the same
/// kind in `model` (its detector kept): back-projecting these views' regions of interest maps
/// the real images through the model. A view without a model compression is
/// [`WorkflowError::TooFewViews`].
pub fn model_views<'a>(
    images: &[RenderedView<'_>],
    model: &'a [DemoState],
) -> Result<Vec<RenderedView<'a>>, WorkflowError> {
    images
        .iter()
        .map(|img| {
            let state = model
                .iter()
                .zip(COMPRESSIONS)
                .find(|(_, p)| img.kind.name() == p.short_name())
                .map(|(s, _)| s)
                .ok_or(WorkflowError::TooFewViews)?;
            let config = mirrored(Configuration::new(&state.prepared.problem.mesh, &state.x)?)?;
            let view = StateView {
                view: View::new(config, VIEW_SUBDIVISIONS)?,
                detector: img.view.detector,
            };
            Ok(RenderedView {
                kind: img.kind,
                view,
                image: img.image.clone(),
            })
        })
        .collect()
}

/// The located tumour in the prone image (stage 4).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TrackedBack {
    /// The tumour in the prone image \[m\].
    pub truth_prone: [f64; 3],
    /// The located centre carried into the prone image \[m\].
    pub estimate_prone: [f64; 3],
    /// Their distance \[mm\].
    pub error_prone_mm: f64,
    /// The localisation's error in the reference configuration \[mm\].
    pub error_reference_mm: f64,
}

/// Stage 4: carry the localised centre from the reference `reference` into the prone image
/// (geometry `imaged`) and measure it against the tumour there, `truth_prone`.
pub fn track_back(
    reference: &Mesh,
    imaged: &[Vector3<f64>],
    localisation: &LocalisationSummary,
    truth_prone: Vector3<f64>,
) -> Result<TrackedBack, WorkflowError> {
    let estimate = Vector3::from(localisation.estimate);
    let back = carry_point(reference, imaged, estimate, "located tumour")?;
    Ok(TrackedBack {
        truth_prone: v3(truth_prone),
        estimate_prone: v3(back),
        error_prone_mm: (back - truth_prone).norm() * MM_PER_M,
        error_reference_mm: localisation.error * MM_PER_M,
    })
}

/// What the chain computed, in SI units unless the name says mm.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ChainSummary {
    /// The loaded scene.
    pub scene: PathBuf,
    /// The unloading: status, iterations, residual, forward check.
    pub unload: UnloadSummary,
    /// The tumour's centre carried from the prone image into the recovered reference \[m\].
    pub tumour_reference: [f64; 3],
    /// The localisation in the recovered reference (truth: `tumour_reference`).
    pub localisation: LocalisationSummary,
    /// The located tumour in the prone image and the errors.
    pub prone: TrackedBack,
    /// The compressions simulated from the reference and the imaged loads solved from it
    /// (`prone`), with the tracked tumour.
    pub states: Vec<StateSummary>,
}

/// The same mammograms localised through the true compressions in the true reference: the
/// self-consistent demo, the error the chain would have with an exact unloading.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TruthCheck {
    /// The largest node distance between the recovered and the true reference \[m\].
    pub reference_error_m: f64,
    /// The self-consistent localisation (reference frame).
    pub localisation: LocalisationSummary,
    /// Its estimate carried into the prone image by the true prone map, and its errors.
    pub prone: TrackedBack,
}

/// `summary.json` of `mamma demo --from-prone`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ProneDemoSummary {
    /// Phantom semi-axes (the plates' placement) \[m\].
    pub phantom: [f64; 3],
    /// Tumour diameter \[m\].
    pub tumour_size: f64,
    /// The chain.
    pub chain: ChainSummary,
    /// Against the truth the demo knows.
    pub truth: TruthCheck,
    /// The same chain with the prone shape taken as the reference (no unloading): its error in
    /// the prone image is the sag the unloading removes.
    pub without_unloading: TrackedBack,
    /// Whole run \[s\].
    pub wall_time_s: f64,
}

/// The imaged mesh must be the phantom's topology at `--level` (the tumour's material point is
/// carried from the phantom into it).
fn check_same_topology(phantom: &Mesh, imaged: &Mesh, level: usize) -> Result<(), WorkflowError> {
    let (a, b) = (phantom.elements().len(), imaged.elements().len());
    if a == b && phantom.geometry().len() == imaged.geometry().len() {
        return Ok(());
    }
    Err(WorkflowError::InvalidOption {
        option: "--level",
        message: format!(
            "--from-prone: the imaged mesh has {b} elements, the phantom at --level {level} has {a}: \
             give the level the imaged shape was made at"
        ),
    })
}

/// The true compressions' mammograms of the tumour at the material point `tumour` of the true
/// reference, written into `dir`.
fn true_mammograms<'a>(
    truth: &'a [DemoState],
    reference_map: &InverseMap<'_>,
    tumour: Vector3<f64>,
    opts: &DemoOptions,
    dir: &Path,
) -> Result<Vec<RenderedView<'a>>, WorkflowError> {
    let inclusion = tumour_inclusion(tumour, opts.tumour_size);
    let views: Vec<RenderedView<'a>> = truth
        .iter()
        .map(|s| {
            render_view(
                s,
                reference_map,
                std::slice::from_ref(&inclusion),
                opts.pixel,
            )
        })
        .collect::<Result<_, _>>()?;
    write_mammograms(dir, &views)?;
    Ok(views)
}

/// The truth the demo knows: the phantom's CC and ML compressions at `opts.level`, the tumour
/// carried into the prone image, the mammograms, and the self-consistent localisation.
struct DemoTruth<'a> {
    views: Vec<RenderedView<'a>>,
    tumour_prone: Vector3<f64>,
    check: TruthCheck,
}

fn demo_truth<'a>(
    truth: &'a [DemoState],
    body: &ImagedBody,
    opts: &DemoOptions,
    dir: &Path,
) -> Result<DemoTruth<'a>, WorkflowError> {
    let phantom = &truth[0].prepared.problem.mesh;
    let imaged = body.imaged.geometry();
    let tumour = Vector3::from(opts.tumour);
    let tumour_prone = carry_point(phantom, imaged, tumour, "tumour")?;
    let reference = mirrored(Configuration::reference(phantom))?;
    let map = InverseMap::new(reference.clone())?;
    let views = true_mammograms(truth, &map, tumour, opts, dir)?;
    let own = localise_views(&views, &reference, tumour, opts.tumour_size)?;
    let prone = track_back(phantom, imaged, &own.localisation, tumour_prone)?;
    let reference_error_m = phantom
        .node_positions()
        .iter()
        .zip(body.reference.node_positions())
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    Ok(DemoTruth {
        views,
        tumour_prone,
        check: TruthCheck {
            reference_error_m,
            localisation: own.localisation,
            prone,
        },
    })
}

/// File name of the prone shape written as a reference mesh for the comparison without
/// unloading.
pub const PRONE_AS_REFERENCE_FILE: &str = "prone-as-reference.mesh.json";

/// A model of the reference configuration: its mesh, the file it is written to, and the tumour
/// in it.
pub struct ModelReference<'a> {
    /// The mesh.
    pub mesh: &'a Mesh,
    /// Its file name in the output directory.
    pub file: &'a str,
    /// The tumour's centre in it \[m\] (the error's truth).
    pub tumour: Vector3<f64>,
}

/// Stages 2 and 3: the compressions simulated from `model` and the mammograms `images`
/// localised through them into `model`'s reference.
pub fn locate_in_model(
    dir: &Path,
    model: &ModelReference<'_>,
    images: &[RenderedView<'_>],
    opts: &DemoOptions,
    progress: &dyn Progress,
) -> Result<(Vec<DemoState>, Localised), WorkflowError> {
    let (phantom, level) = (opts.phantom, opts.level);
    let states = solve_compressions(dir, model.mesh, model.file, phantom, level, progress)?;
    let located = {
        let views = model_views(images, &states)?;
        let reference = mirrored(Configuration::reference(model.mesh))?;
        localise_views(&views, &reference, model.tumour, opts.tumour_size)?
    };
    Ok((states, located))
}

/// `mamma demo --from-prone SCENE`: the chain on the imaged phantom `scene` (see the module
/// documentation), written into `opts.out`.
pub fn demo_from_prone(
    opts: &DemoOptions,
    scene: &Path,
    progress: &dyn Progress,
) -> Result<ProneDemoSummary, WorkflowError> {
    let t0 = Instant::now();
    validate(opts)?;
    let body = unload_imaged(scene)?;
    let jobs = phantom_jobs(&COMPRESSIONS, opts)?;
    check_same_topology(&jobs[0].2, &body.imaged, opts.level)?;
    let staging = Staging::new(&opts.out, opts.force)?;
    let dir = staging.dir.clone();
    let truth: Vec<DemoState> = jobs
        .into_iter()
        .map(|(p, scene, mesh)| solve_scene_state_on(p, scene, mesh, &scene_path(p), progress))
        .collect::<Result<_, _>>()?;
    let known = demo_truth(&truth, &body, opts, &dir)?;
    let imaged = body.imaged.geometry();
    let reference = &body.reference;
    let tumour_ref = carry_point(
        &body.imaged,
        reference.geometry(),
        known.tumour_prone,
        "tumour",
    )?;
    let model = ModelReference {
        mesh: reference,
        file: REFERENCE_MESH_FILE,
        tumour: tumour_ref,
    };
    let (mut model, located) = locate_in_model(&dir, &model, &known.views, opts, progress)?;
    let prone = track_back(reference, imaged, &located.localisation, known.tumour_prone)?;
    let naive = ModelReference {
        mesh: &body.imaged,
        file: PRONE_AS_REFERENCE_FILE,
        tumour: known.tumour_prone,
    };
    let (_, naive) = locate_in_model(&dir, &naive, &known.views, opts, progress)?;
    let without_unloading = track_back(
        &body.imaged,
        imaged,
        &naive.localisation,
        known.tumour_prone,
    )?;
    write_candidates(&dir, reference, &located, tumour_ref)?;
    model.push(solve_imaged_loads(&dir, scene, progress)?);
    track_forward(&mut model, v3(tumour_ref), located.localisation.estimate)?;
    draw_pictures(&dir, &model, &located, v3(tumour_ref), opts.tumour_size)?;
    for s in &model {
        write_state(&dir, s)?;
    }
    let summary = ProneDemoSummary {
        phantom: opts.phantom,
        tumour_size: opts.tumour_size,
        chain: ChainSummary {
            scene: body.scene,
            unload: body.summary,
            tumour_reference: v3(tumour_ref),
            localisation: located.localisation,
            prone,
            states: model.into_iter().map(|s| s.summary).collect(),
        },
        truth: known.check,
        without_unloading,
        wall_time_s: t0.elapsed().as_secs_f64(),
    };
    write_json_atomic(&dir.join("summary.json"), &summary)?;
    staging.commit()?;
    Ok(summary)
}
