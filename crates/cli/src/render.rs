//! `mamma render`: the flags of [`mamma_workflow::render::RenderRequest`].

use mamma_workflow::WorkflowError;
use mamma_workflow::render::{
    ColourMap, DEFAULT_OPACITY, DEFAULT_SUBDIVISIONS, DEFAULT_SUPERSAMPLING, RenderRequest,
    SkinField, ViewDirection, parse_size, render_state,
};
use mamma_workflow::tools::parse_vec3;
use std::path::PathBuf;

/// The flags of `mamma render` (documented on the subcommand).
#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// A state.json written by `mamma run` or `mamma demo`.
    state: PathBuf,
    /// Output PNG (written atomically).
    #[arg(long, short)]
    out: PathBuf,
    /// View direction, from the eye into the scene: auto (gravity down for a gravity scene,
    /// else oblique), oblique, gravity, an axis (x, -x, y, -y, z, -z) or X,Y,Z.
    #[arg(long, default_value = "auto", allow_hyphen_values = true)]
    view: ViewDirection,
    /// Up on the screen X,Y,Z (default: z, or y when looking along z; against gravity for
    /// gravity views).
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    up: Option<[f64; 3]>,
    /// Magnification of the fitted view (1: the body fills the picture less 5 % margins).
    #[arg(long, default_value_t = 1.0)]
    zoom: f64,
    /// Picture size WIDTHxHEIGHT [pixels].
    #[arg(long, value_parser = parse_size, default_value = "640x480")]
    size: [u32; 2],
    /// Field on the skin: displacement (|u|, mm), j (det F), pressure (Pa), none.
    #[arg(long, default_value = "displacement")]
    field: SkinField,
    /// Colour map: viridis, cividis, inferno, plasma, turbo, red-blue (default: the field's).
    #[arg(long)]
    colour_map: Option<ColourMap>,
    /// Do not draw the element edges.
    #[arg(long)]
    no_mesh_lines: bool,
    /// Do not draw the plates.
    #[arg(long)]
    no_plates: bool,
    /// Body opacity in [0, 1] against the markers and dots inside or behind it.
    #[arg(long, default_value_t = DEFAULT_OPACITY)]
    opacity: f64,
    /// Samples per pixel along each axis (1..8; 1 = no antialiasing, fastest).
    #[arg(long, default_value_t = DEFAULT_SUPERSAMPLING)]
    supersampling: u32,
    /// Quadrilaterals per face edge of the drawn skin.
    #[arg(long, default_value_t = DEFAULT_SUBDIVISIONS)]
    subdivisions: usize,
    /// A point cloud (CSV, XYZ or ASCII PLY, in m, the state's frame), drawn as dots coloured
    /// by their distance to the skin (needs a `skin` face set).
    #[arg(long)]
    points: Option<PathBuf>,
    /// A material point [m] X,Y,Z tracked into the state, marked black (repeatable).
    #[arg(long = "point", value_parser = parse_vec3, allow_hyphen_values = true)]
    markers: Vec<[f64; 3]>,
    /// The tumour's centre, a material point [m] X,Y,Z, marked red.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    tumour: Option<[f64; 3]>,
    /// The tumour's diameter [m].
    #[arg(long, default_value_t = mamma_workflow::demo::DEFAULT_TUMOUR_SIZE)]
    tumour_size: f64,
    /// A line of text in the upper left corner.
    #[arg(long)]
    caption: Option<String>,
}

impl RenderArgs {
    fn request(&self) -> RenderRequest {
        RenderRequest {
            view: self.view,
            up: self.up,
            zoom: self.zoom,
            size: self.size,
            field: self.field,
            colour_map: self.colour_map,
            mesh_lines: !self.no_mesh_lines,
            plates: !self.no_plates,
            opacity: self.opacity,
            supersampling: self.supersampling,
            subdivisions: self.subdivisions,
            points: self.points.clone(),
            markers: self.markers.clone(),
            tumour: self.tumour,
            tumour_size: self.tumour_size,
            caption: self.caption.clone(),
        }
    }
}

/// Render, print the report as JSON, and warn about marked points outside the body.
pub fn run(args: &RenderArgs) -> Result<(), WorkflowError> {
    let report = render_state(&args.state, &args.request(), &args.out)?;
    for m in report.markers.iter().filter(|m| m.deformed.is_none()) {
        eprintln!(
            "mamma: warning: {} {:?} m is outside the body: not drawn",
            m.kind, m.material
        );
    }
    crate::print::json(&report);
    Ok(())
}
