//! The demo's 3D pictures (stage 5 of [`crate::demo`]): each state with the tumour marked, and
//! the candidate sets in the reference breast (the paper's Figures 4 to 6), drawn with
//! [`crate::render`].

use crate::demo::{DemoState, Localised};
use crate::error::WorkflowError;
use crate::render::{RenderRequest, SkinField, StateScene, ViewDirection, mirrors_of};
use mamma_io::write_atomic;
use mamma_mechanics::State;
use mamma_render::{
    Body, BodyOptions, Camera, Colour, LineStyle, Marker, Picture, PointCloud, Style, Visibility,
};
use nalgebra::Vector3;
use rayon::prelude::*;
use std::path::Path;

/// Size of the demo's pictures \[pixels\].
pub const DEMO_PICTURE_SIZE: [u32; 2] = [480, 380];

/// Supersampling of the demo's pictures: 2 x 2 samples per pixel antialias the edges at 4/9 of
/// the cost of `mamma render`'s default 3 (the pictures are single-threaded; one run each,
/// 2026-12-17, 2 shared cores: the demo took 8.3 s without pictures, 12.5 s with them at 3 x 3,
/// 8.8 s at 2 x 2).
pub const DEMO_SUPERSAMPLING: u32 = 2;

/// View of the candidate-set picture: from the front (nipple towards the viewer), a little from
/// the side and above, so the CC set runs down the screen and the ML set across it.
const CANDIDATES_VIEW: [f64; 3] = [-0.3, -1.0, -0.25];

/// Radius of the localised estimate's marker \[m\].
const ESTIMATE_MARKER_RADIUS: f64 = 1e-3;

/// Body opacity of the candidate-set picture (the sets are inside the breast).
const CANDIDATES_OPACITY: f64 = 0.3;

/// One picture of the demo: its file (in the output directory) and what it shows.
#[derive(Clone, Debug, PartialEq)]
pub struct DemoPicture {
    /// File name.
    pub file: String,
    /// What it shows.
    pub caption: String,
}

/// Stage 5: draw the reference breast and every state with the tumour (material point
/// `tumour`, diameter `size`) marked, and the candidate sets of `located` in the reference
/// breast, into `dir`.
pub fn draw_pictures(
    dir: &Path,
    states: &[DemoState],
    located: &Localised,
    tumour: [f64; 3],
    size: f64,
) -> Result<Vec<DemoPicture>, WorkflowError> {
    let Some(first) = states.first() else {
        return Ok(Vec::new());
    };
    let states: Vec<&DemoState> = states.iter().collect();
    let mut pictures = draw_state_pictures(dir, Some(first), &states, tumour, size)?;
    pictures.push(draw_candidates_picture(dir, first, located)?);
    Ok(pictures)
}

/// The pictures of [`draw_pictures`] that need no localisation: with `reference`, the
/// reference breast (its problem undeformed, no plates), then each of `states`; drawn
/// concurrently, returned in this order.
pub fn draw_state_pictures(
    dir: &Path,
    reference: Option<&DemoState>,
    states: &[&DemoState],
    tumour: [f64; 3],
    size: f64,
) -> Result<Vec<DemoPicture>, WorkflowError> {
    let [w, h] = DEMO_PICTURE_SIZE;
    let base = RenderRequest::new()
        .size(w, h)
        .supersampling(DEMO_SUPERSAMPLING)
        .tumour(tumour)
        .tumour_size(size);
    let zero = reference.map(|r| State::zero(&r.prepared.problem, r.state.pressure.len()));
    let mut jobs = Vec::new();
    if let (Some(r), Some(zero)) = (reference, &zero) {
        let scene = StateScene {
            prepared: &r.prepared,
            state: zero,
            source: Path::new("<reference>"),
        };
        let request = base
            .clone()
            .view(ViewDirection::Oblique)
            .field(SkinField::None)
            .plates(false)
            .caption("reference: tumour red");
        jobs.push((scene, request, "reference"));
    }
    for s in states {
        let kind = s.preset.short_name();
        let scene = StateScene {
            prepared: &s.prepared,
            state: &s.state,
            source: Path::new(kind),
        };
        let caption = format!("{}: |u| on the skin, tumour red", kind.to_uppercase());
        jobs.push((scene, base.clone().caption(caption), kind));
    }
    // independent drawings into separate files: drawn concurrently, kept in this order
    jobs.par_iter()
        .map(|(scene, request, name)| draw(scene, request, dir, name))
        .collect()
}

fn draw(
    scene: &StateScene<'_>,
    request: &RenderRequest,
    dir: &Path,
    name: &str,
) -> Result<DemoPicture, WorkflowError> {
    let file = format!("picture-{name}.png");
    crate::render::render_scene(scene, request, &dir.join(&file))?;
    Ok(DemoPicture {
        file,
        caption: request.caption.clone().unwrap_or_default(),
    })
}

/// The candidate sets of the two views (red, blue) and their intersection (green, on top) in
/// the translucent reference breast (`state`'s mesh), with the estimate (black) and the truth
/// (red), into `dir/picture-candidates.png`.
pub fn draw_candidates_picture(
    dir: &Path,
    state: &DemoState,
    located: &Localised,
) -> Result<DemoPicture, WorkflowError> {
    let mesh = &state.prepared.problem.mesh;
    let body = Body::new(
        mesh,
        mesh.geometry(),
        &BodyOptions::mirrored(mirrors_of(mesh)),
    )?;
    let style = Style {
        body_opacity: CANDIDATES_OPACITY,
        supersampling: DEMO_SUPERSAMPLING,
        mesh_lines: Some(LineStyle::default()),
        ..Style::default()
    };
    let l = &located.localisation;
    let caption = "candidates: CC red, ML blue, both green; estimate black";
    let [w, h] = DEMO_PICTURE_SIZE;
    let mut picture = Picture::new(&body)
        .camera(Camera::new(CANDIDATES_VIEW.into(), Vector3::z()))
        .size(w, h)
        .style(style)
        .caption(caption);
    for (set, colour) in located.sets.iter().zip([Colour::RED, Colour::BLUE]) {
        picture = picture.points(PointCloud::uniform(set.points.clone(), colour).radius(1.0));
    }
    let rendered = picture
        .points(
            PointCloud::uniform(located.intersection.clone(), Colour::GREEN)
                .radius(1.5)
                .visibility(Visibility::OnTop),
        )
        .marker(
            Marker::sphere(l.estimate.into(), ESTIMATE_MARKER_RADIUS)
                .colour(Colour::BLACK)
                .visibility(Visibility::OnTop),
        )
        .render()?;
    let file = "picture-candidates.png".to_string();
    write_atomic(&dir.join(&file), &rendered.png_bytes()?)?;
    Ok(DemoPicture {
        file,
        caption: caption.into(),
    })
}

/// The report's section listing the pictures.
pub(crate) fn report_section(pictures: &[DemoPicture]) -> String {
    let mut r = String::from("\n## Pictures of the states\n\n");
    r.push_str(
        "Shaded with `mamma render` (whole breast from the quarter model, element edges, plates at \
         their final position, the tumour seen through the skin; `docs/render.md`):\n\n",
    );
    for p in pictures {
        r.push_str(&format!(
            "![{}]({})\n\n`{}`: {}\n\n",
            p.caption, p.file, p.file, p.caption
        ));
    }
    r
}
