//! `mamma`: the command-line interface of the mamma breast-biomechanics toolkit.
//!
//! A thin layer over [`mamma_workflow`]: it parses the command line, draws progress bars,
//! handles Ctrl-C and prints results; every command is a library function.

mod exit;
mod print;
mod progress;
mod render;

use clap::{Parser, Subcommand};
use mamma_hermite::{FitSettings, PhantomPart, Smoothing};
use mamma_scene::accuracy::parse_length;
use mamma_workflow::chain::demo_from_prone;
use mamma_workflow::demo::{DemoOptions, TumourModel, demo};
use mamma_workflow::fit::{self, FitOptions, Template};
use mamma_workflow::imaging::ViewKind;
use mamma_workflow::tools::{self, LocateRoi, LocateView, MammogramSpec, parse_vec3};
use mamma_workflow::unload::{UnloadOptions, unload_scene};
use mamma_workflow::{ErrorClass, RunOptions, WorkflowError, run_scene};
use print::say;
use progress::Bars;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Breast biomechanics: simulate mammographic compression of a (phantom) breast with tricubic
/// Hermite finite elasticity, render the mammograms, and locate a tumour seen in two views.
///
/// Start with `mamma demo`. Units are SI (metres, pascals) everywhere.
#[derive(Parser, Debug)]
#[command(name = "mamma", version, about, long_about, after_help = exit::HELP)]
struct Cli {
    /// No progress bars.
    #[arg(long, short, global = true)]
    quiet: bool,
    /// Worker threads (default: all cores).
    #[arg(long, global = true, default_value_t = 0)]
    threads: usize,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Solve a scene file and write summary.json, state.json and VTU files for ParaView.
    ///
    /// Example: `mamma run examples/scenes/block.toml --out out/block`. The output directory is
    /// written atomically; an existing one is replaced only with --force. Scene files and
    /// outputs are in SI units (m, Pa, N, kg/m^3, m/s^2). See docs/scenes.md.
    Run {
        /// The scene (TOML).
        scene: PathBuf,
        /// Output directory.
        #[arg(long, short)]
        out: PathBuf,
        /// Replace an existing output directory.
        #[arg(long)]
        force: bool,
        /// Accuracy-targeted mode: solve increasing mesh levels until the estimated error of
        /// the tracked points and the skin is at most this (e.g. 0.1mm, 100um, 1e-4 = metres).
        /// Overrides the scene's `[accuracy] target`. See docs/trade.md.
        #[arg(long, value_parser = parse_length)]
        accuracy: Option<f64>,
        /// Print summary.json to stdout instead of the tables (for scripts; warnings still go to
        /// stderr). A failed run prints its failed summary.
        #[arg(long)]
        json: bool,
    },
    /// Recover the stress-free reference of a scene whose mesh is loaded (`[mesh] state =
    /// "loaded"`: the shape as imaged under the scene's gravity, tractions and supports).
    ///
    /// Writes DIR/reference.mesh.json (start any scene from it with `[mesh] file = ...`) and
    /// DIR/summary.json (status, method, iterations, residual, and the geometry error of the
    /// forward check: the loads solved again from the reference, against the imaged shape), in
    /// SI units (lengths in metres).
    /// Example: `mamma unload examples/scenes/phantom-prone-imaged.toml --out out/unloaded`.
    /// See docs/unload.md.
    Unload {
        /// The scene (TOML) with a loaded mesh.
        scene: PathBuf,
        /// Output directory.
        #[arg(long, short)]
        out: PathBuf,
        /// Replace an existing output directory.
        #[arg(long)]
        force: bool,
    },
    /// Fit a Hermite template mesh to a point cloud (least squares with Sobolev smoothing).
    ///
    /// Writes the mesh file OUT, OUT's NAME.fit.json (RMS and max distance per iteration, min
    /// det J, scaled Jacobian) and NAME.residual.png (the cloud coloured by its distance from
    /// the fitted skin); prints the iterations. Example: `mamma fit --points scan.csv
    /// --template phantom --part full --out breast.mesh.json`. See docs/mesh.md.
    Fit {
        /// The point cloud (CSV, XYZ, PLY or STL) [m].
        #[arg(long)]
        points: PathBuf,
        /// `phantom` (the ellipsoid phantom, see --semi-axes, --part, --level) or a mesh file.
        #[arg(long, default_value = "phantom")]
        template: String,
        /// The mesh file written: NAME.mesh.json (mamma mesh JSON) or NAME.exnode / NAME.exelem
        /// (the CMISS pair, for cmgui and OpenCMISS).
        #[arg(long, short)]
        out: PathBuf,
        /// Phantom template semi-axes [m]: half-width, depth, half-height.
        #[arg(long, value_parser = parse_vec3, default_value = "0.040,0.120,0.080")]
        semi_axes: [f64; 3],
        /// Phantom template part: quarter, half or full.
        #[arg(long, value_parser = fit::parse_part, default_value = "quarter")]
        part: PhantomPart,
        /// Phantom template mesh level.
        #[arg(long, default_value_t = 1)]
        level: usize,
        /// Fitted face set (repeatable).
        #[arg(long = "faces", default_value = "skin")]
        faces: Vec<String>,
        /// Smoothing weight on first derivatives (arc length).
        #[arg(long, default_value_t = mamma_hermite::fit::DEFAULT_ARC_LENGTH)]
        arc_length: f64,
        /// Smoothing weight on second derivatives along the face coordinates (arc curvature).
        #[arg(long, default_value_t = mamma_hermite::fit::DEFAULT_ARC_CURVATURE)]
        arc_curvature: f64,
        /// Smoothing weight on the cross derivative (surface curvature).
        #[arg(long, default_value_t = mamma_hermite::fit::DEFAULT_SURFACE_CURVATURE)]
        surface_curvature: f64,
        /// Fit iterations (project and solve) at most.
        #[arg(long, default_value_t = 10)]
        iterations: usize,
    },
    /// The demonstration on the built-in phantom: CC and ML compressions, mammograms with a
    /// tumour, localisation from the two views, forward tracking to prone and supine.
    ///
    /// Writes report.md, summary.json, the mammograms and VTU files; prints the localisation error.
    Demo {
        /// Output directory.
        #[arg(long, short, default_value = "demo-out")]
        out: PathBuf,
        /// Replace an existing output directory.
        #[arg(long)]
        force: bool,
        /// Tumour centre, a material point of the undeformed breast [m]: X,Y,Z.
        #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true, default_value = "0.012,0.060,0.025")]
        tumour: [f64; 3],
        /// Tumour diameter [m].
        #[arg(long, default_value_t = 0.005)]
        tumour_size: f64,
        /// Phantom semi-axes [m]: half-width, depth, half-height.
        #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true, default_value = "0.040,0.120,0.080")]
        phantom: [f64; 3],
        /// Mesh level (1: 102 elements in the quarter model; 2: 816; 3: 2754).
        #[arg(long, default_value_t = 1)]
        level: usize,
        /// Mammogram pixel size [m].
        #[arg(long, default_value_t = 0.5e-3)]
        pixel: f64,
        /// Start from an imaged prone shape: this loaded scene (e.g.
        /// examples/scenes/phantom-prone-imaged.toml, made from the phantom at --level) is
        /// unloaded, CC and ML are simulated from the recovered reference, the tumour located
        /// in them is tracked back into the prone image; prints the error there.
        #[arg(long, value_name = "SCENE")]
        from_prone: Option<PathBuf>,
        /// How the tumour enters the model: region (a material region 5x stiffer, carcinoma
        /// attenuation, solved with the breast, ROI by contrast) or channel (the renderer's
        /// inclusion channel on the homogeneous breast). --from-prone uses the channel.
        #[arg(long, default_value = "region")]
        tumour_model: TumourModel,
    },
    /// Render a simulated mammogram of a solved state (16-bit PNG + JSON sidecar).
    Mammogram {
        /// A state.json written by `mamma run` or `mamma demo`.
        state: PathBuf,
        /// View: ml (beam along x), cc (beam along z), or x, y, z.
        #[arg(long)]
        view: ViewKind,
        /// Tumour centre (material point) [m]: X,Y,Z.
        #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
        tumour: Option<[f64; 3]>,
        /// Tumour diameter [m].
        #[arg(long, default_value_t = 0.005)]
        tumour_size: f64,
        /// Pixel size [m].
        #[arg(long, default_value_t = 0.5e-3)]
        pixel: f64,
        /// Output PNG.
        #[arg(long, short)]
        out: PathBuf,
    },
    /// Map material points into a solved state (prints JSON, positions in m).
    Track {
        /// A state.json.
        state: PathBuf,
        /// Material point [m]: X,Y,Z (repeatable).
        #[arg(
            long = "point",
            value_parser = parse_vec3,
            allow_hyphen_values = true,
            required = true
        )]
        points: Vec<[f64; 3]>,
    },
    /// Locate a lesion from regions of interest in two or more views (prints JSON).
    ///
    /// Each --view is STATE:VIEW:U0,V0,U1,V1 with the ROI rectangle in mm on the detector that
    /// `mamma mammogram` fits for that state and view (see the PNG's JSON sidecar). Each
    /// --marked is STATE:VIEW:PNG:C0,R0,C1,R1, a pixel rectangle marked on a PNG that `mamma
    /// mammogram` or `mamma demo` wrote (columns C0..C1, rows R0..R1, half-open; the detector
    /// from the PNG's JSON sidecar). Each --contrast is STATE:VIEW:MATERIAL, the ROI a material
    /// region of the state's scene makes by its contrast alone (e.g. `tumour` in the states
    /// `mamma demo` writes). The views of all kinds are intersected.
    Locate {
        /// STATE:VIEW:U0,V0,U1,V1 (repeat for each view).
        #[arg(long = "view", required_unless_present_any = ["marked", "contrast"])]
        views: Vec<String>,
        /// STATE:VIEW:PNG:C0,R0,C1,R1 (repeat for each marked image).
        #[arg(long = "marked")]
        marked: Vec<String>,
        /// STATE:VIEW:MATERIAL (repeat for each view): the ROI by the material's contrast.
        #[arg(long = "contrast")]
        contrast: Vec<String>,
        /// Pixel size of the fitted detector [m].
        #[arg(long, default_value_t = 0.5e-3)]
        pixel: f64,
        /// Sampling spacing of the candidate sets [m].
        #[arg(long, default_value_t = 0.5e-3)]
        spacing: f64,
    },
    /// Distances from a point cloud (CSV, XYZ, PLY or STL) to the skin of a solved state (its
    /// deformed shape) or of a mesh file (its reference shape).
    ///
    /// The points are in metres, in the frame of the state or mesh; prints the RMS, mean and
    /// largest distance [m] as JSON. The mesh needs a `skin` face set (the phantom has one).
    Compare {
        /// A state.json, or a mesh file (.mesh.json, .exnode/.exelem, .msh).
        state: PathBuf,
        /// The point cloud [m].
        #[arg(long)]
        points: PathBuf,
    },
    /// Convert a mesh file to mamma JSON or the CMISS exnode/exelem pair.
    ///
    /// Reads any mesh file a scene reads (.mesh.json, .exnode/.exelem, .msh) and writes it in the format OUTPUT's name says (NAME.mesh.json or the CMISS pair
    /// NAME.exnode + NAME.exelem). Lengths are written in metres (SI; a mamma mesh file in mm
    /// is read into metres). Prints JSON: the files written, elements, nodes. See docs/mesh.md.
    Convert {
        /// The mesh file read.
        input: PathBuf,
        /// The mesh file written (format by extension).
        output: PathBuf,
    },
    /// Draw a solved state as a shaded picture (PNG) on the CPU, without ParaView.
    ///
    /// The deformed skin (the whole breast for a quarter model), element edges, the scene's plates,
    /// a field on the skin with a colour bar, and gravity. Example:
    /// `mamma render out/ml/state.json --out ml.png --tumour 0.012,0.060,0.025`. Prints JSON: the
    /// pixel size, the camera frame, where the marked points are in the picture, the field's range
    /// and the point cloud's distances. See docs/render.md.
    Render(Box<render::RenderArgs>),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if cli.threads > 0 {
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(cli.threads)
            .build_global();
    }
    let interrupt = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupt.clone();
        let _ = ctrlc::set_handler(move || {
            if flag.swap(true, Ordering::SeqCst) {
                std::process::exit(exit::INTERRUPTED);
            }
            eprintln!(
                "\nmamma: interrupted; stopping at the next iteration and keeping the last converged state (Ctrl-C again to abort)"
            );
        });
    }
    match execute(cli, interrupt) {
        Ok(()) => ExitCode::from(exit::SUCCESS as u8),
        Err(e) => {
            eprintln!("mamma: {e}");
            ExitCode::from(exit::code(e.class()) as u8)
        }
    }
}

fn execute(cli: Cli, interrupt: Arc<AtomicBool>) -> Result<(), CliError> {
    let bars = Bars { quiet: cli.quiet };
    match cli.command {
        Command::Run {
            scene,
            out,
            force,
            accuracy,
            json,
        } => {
            let opts = RunOptions {
                out,
                force,
                threads: cli.threads,
                interrupt: Some(interrupt),
                accuracy,
            };
            run(&scene, &opts, json, &bars)?;
        }
        Command::Unload { scene, out, force } => {
            let opts = UnloadOptions {
                out,
                force,
                threads: cli.threads,
            };
            let s = unload_scene(&scene, &opts)?;
            print::unload_summary(&s, &opts.out.display().to_string());
        }
        Command::Demo {
            out,
            force,
            tumour,
            tumour_size,
            phantom,
            level,
            pixel,
            from_prone,
            tumour_model,
        } => {
            let opts = DemoOptions {
                out,
                force,
                tumour,
                tumour_size,
                phantom,
                level,
                pixel,
                tumour_model,
            };
            match from_prone {
                Some(scene) => run_prone_demo(&opts, &scene, &bars)?,
                None => run_demo(&opts, &bars)?,
            }
        }
        Command::Mammogram {
            state,
            view,
            tumour,
            tumour_size,
            pixel,
            out,
        } => {
            let spec = MammogramSpec {
                view,
                tumour,
                tumour_size,
                pixel,
            };
            tools::mammogram(&state, &spec, &out)?;
            say!("wrote {}", out.display());
        }
        Command::Track { state, points } => print::json(&tools::track_points(&state, &points)?),
        Command::Locate {
            views,
            marked,
            contrast,
            pixel,
            spacing,
        } => locate(&views, &marked, &contrast, pixel, spacing)?,
        Command::Render(args) => render::run(&args)?,
        Command::Compare { state, points } => print::json(&fit::compare(&state, &points)?),
        Command::Convert { input, output } => print::json(&fit::convert_mesh(&input, &output)?),
        Command::Fit {
            points,
            template,
            out,
            semi_axes,
            part,
            level,
            faces,
            arc_length,
            arc_curvature,
            surface_curvature,
            iterations,
        } => {
            let template = match template.as_str() {
                "phantom" => Template::Phantom {
                    semi_axes,
                    part,
                    level,
                },
                file => Template::File(file.into()),
            };
            let smoothing = Smoothing {
                arc_length,
                arc_curvature,
                surface_curvature,
                ..Smoothing::default()
            };
            let mut opts = FitOptions::new(points, template, out);
            opts.face_sets = faces;
            opts.settings = FitSettings::default()
                .with_smoothing(smoothing)
                .with_max_iterations(iterations);
            print::fit_summary(&fit::fit_points(&opts)?);
        }
    }
    Ok(())
}

/// `mamma run`: the tables (or summary.json with `--json`); a failed run's summary is printed
/// too before the error.
fn run(scene: &Path, opts: &RunOptions, json: bool, bars: &Bars) -> Result<(), CliError> {
    match run_scene(scene, opts, bars) {
        Ok(r) if json => {
            print::warnings(None, &r.summary.warnings);
            print::json(&r.summary);
        }
        Ok(r) => print::run_summary(
            &scene.display().to_string(),
            &r.summary,
            &r.out.display().to_string(),
        ),
        Err(e) => {
            if let (true, WorkflowError::SolveFailed { out, .. }) = (json, &e)
                && let Ok(text) = std::fs::read_to_string(out.join("summary.json"))
            {
                say!("{}", text.trim_end());
            }
            return Err(e.into());
        }
    }
    Ok(())
}

/// `mamma demo`: one line with the localisation.
fn run_demo(opts: &DemoOptions, bars: &Bars) -> Result<(), CliError> {
    let s = demo(opts, bars)?;
    for state in &s.states {
        print::warnings(Some(&state.name), &state.warnings);
    }
    let l = &s.localisation;
    let mm = |v: &[f64; 3]| format!("({:.2}, {:.2}, {:.2})", v[0] * 1e3, v[1] * 1e3, v[2] * 1e3);
    say!(
        "mamma demo: tumour at {} mm located at {} mm: localisation error {:.3} mm ({:.1} s)",
        mm(&l.truth),
        mm(&l.estimate),
        l.error * 1e3,
        s.wall_time_s
    );
    say!("report: {}", opts.out.join("report.md").display());
    Ok(())
}

/// `mamma demo --from-prone`: the unloading and the errors in the prone and reference frames.
fn run_prone_demo(opts: &DemoOptions, scene: &Path, bars: &Bars) -> Result<(), CliError> {
    let s = demo_from_prone(opts, scene, bars)?;
    for state in &s.chain.states {
        print::warnings(Some(&state.name), &state.warnings);
    }
    let (c, u) = (&s.chain, &s.chain.unload);
    say!(
        "mamma demo --from-prone: unloaded in {} iterations (forward check {:.3e} mm); located tumour: error {:.3} mm in the prone image, {:.3} mm in the reference (self-consistent demo: {:.3} mm; without unloading: {:.3} mm) ({:.1} s)",
        u.iterations,
        u.geometry_error_m.unwrap_or(f64::NAN) * 1e3,
        c.prone.error_prone_mm,
        c.prone.error_reference_mm,
        s.truth.prone.error_prone_mm,
        s.without_unloading.error_prone_mm,
        s.wall_time_s
    );
    say!("summary: {}", opts.out.join("summary.json").display());
    Ok(())
}

/// `mamma locate`: the parsed `--view`s, `--marked` images and `--contrast` regions, their
/// candidate sets intersected, as JSON.
fn locate(
    views: &[String],
    marked: &[String],
    contrast: &[String],
    pixel: f64,
    spacing: f64,
) -> Result<(), CliError> {
    let parsed: Vec<(PathBuf, ViewKind, Rect)> = views
        .iter()
        .map(|v| parse_view(v, 3))
        .chain(marked.iter().map(|v| parse_view(v, 4)))
        .chain(contrast.iter().map(|v| parse_contrast(v)))
        .collect::<Result<_, _>>()?;
    let lv: Vec<LocateView<'_>> = parsed
        .iter()
        .map(|(s, v, r)| LocateView {
            state: s,
            view: *v,
            roi: match r {
                Rect::Mm(r) => LocateRoi::DetectorMm(*r),
                Rect::Pixels(png, r) => LocateRoi::MarkedPng {
                    png,
                    min: [r[0], r[1]],
                    max: [r[2], r[3]],
                },
                Rect::Contrast(material) => LocateRoi::Contrast { material },
            },
        })
        .collect();
    print::json(&tools::locate(&lv, pixel, spacing)?);
    Ok(())
}

/// The rectangle of a `--view` (mm on the fitted detector) or a `--marked` image (pixels), or
/// the material of a `--contrast` ROI.
enum Rect {
    Mm([f64; 4]),
    Pixels(PathBuf, [usize; 4]),
    Contrast(String),
}

/// Parse STATE:VIEW:MATERIAL.
fn parse_contrast(s: &str) -> Result<(PathBuf, ViewKind, Rect), CliError> {
    let bad = || CliError::View(s.to_string());
    let mut parts = s.rsplitn(3, ':');
    let material = parts.next().filter(|m| !m.is_empty()).ok_or_else(bad)?;
    let view: ViewKind = parts.next().ok_or_else(bad)?.parse()?;
    let state = parts.next().ok_or_else(bad)?;
    Ok((PathBuf::from(state), view, Rect::Contrast(material.into())))
}

/// Parse STATE:VIEW:U0,V0,U1,V1 (`fields` 3) or STATE:VIEW:PNG:C0,R0,C1,R1 (`fields` 4).
fn parse_view(s: &str, fields: usize) -> Result<(PathBuf, ViewKind, Rect), CliError> {
    let bad = || CliError::View(s.to_string());
    let mut parts = s.rsplitn(fields, ':');
    let roi = parts.next().ok_or_else(bad)?;
    let png = if fields == 4 {
        Some(PathBuf::from(parts.next().ok_or_else(bad)?))
    } else {
        None
    };
    let view: ViewKind = parts.next().ok_or_else(bad)?.parse()?;
    let state = parts.next().ok_or_else(bad)?;
    let r: Vec<f64> = roi
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| bad())?;
    if r.len() != 4 || r.iter().any(|v| !v.is_finite()) {
        return Err(bad());
    }
    let rect = match png {
        None => Rect::Mm([r[0], r[1], r[2], r[3]]),
        Some(png) => {
            if r.iter().any(|v| *v < 0.0 || v.fract() != 0.0) {
                return Err(bad());
            }
            Rect::Pixels(png, [r[0], r[1], r[2], r[3]].map(|v| v as usize))
        }
    };
    Ok((PathBuf::from(state), view, rect))
}

/// Errors of the command line: the workflows' and the malformed options clap cannot check.
#[derive(Debug, thiserror::Error)]
enum CliError {
    /// A workflow failed.
    #[error(transparent)]
    Workflow(#[from] WorkflowError),
    /// A `--view` of `locate` is not STATE:VIEW:U0,V0,U1,V1 (or a `--marked` not
    /// STATE:VIEW:PNG:C0,R0,C1,R1 with pixel indices).
    #[error(
        "`{0}`: expected STATE:VIEW:U0,V0,U1,V1 (--view), STATE:VIEW:PNG:C0,R0,C1,R1 (--marked) or STATE:VIEW:MATERIAL (--contrast)"
    )]
    View(String),
    /// An unknown view name.
    #[error(transparent)]
    UnknownView(#[from] mamma_workflow::imaging::UnknownView),
}

impl CliError {
    fn class(&self) -> ErrorClass {
        match self {
            CliError::Workflow(e) => e.class(),
            CliError::View(_) | CliError::UnknownView(_) => ErrorClass::BadInput,
        }
    }
}
