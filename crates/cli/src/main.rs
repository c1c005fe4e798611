//! `mamma`: the command-line interface of the mamma breast-biomechanics toolkit.
//!
//! A thin layer over [`mamma_workflow`]: it parses the command line, draws progress bars,
//! handles Ctrl-C and prints results; every command is a library function.

mod progress;

use clap::{Parser, Subcommand};
use mamma_scene::accuracy::parse_length;
use mamma_workflow::demo::{DemoOptions, demo};
use mamma_workflow::imaging::ViewKind;
use mamma_workflow::tools::{self, LocateView, MammogramSpec, parse_vec3};
use mamma_workflow::{RunOptions, WorkflowError, run_scene};
use progress::Bars;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Breast biomechanics: simulate mammographic compression of a (phantom) breast with tricubic
/// Hermite finite elasticity, render the mammograms, and locate a tumour seen in two views.
///
/// Start with `mamma demo`. Units are SI (metres, pascals) everywhere.
#[derive(Parser, Debug)]
#[command(name = "mamma", version, about, long_about)]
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
        /// Mesh level (1: 28 elements in the quarter model; 2: 224; 3: 756).
        #[arg(long, default_value_t = 1)]
        level: usize,
        /// Mammogram pixel size [m].
        #[arg(long, default_value_t = 0.5e-3)]
        pixel: f64,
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
    /// `mamma mammogram` fits for that state and view (see the PNG's JSON sidecar).
    Locate {
        /// STATE:VIEW:U0,V0,U1,V1 (repeat for each view).
        #[arg(long = "view", required = true)]
        views: Vec<String>,
        /// Pixel size of the fitted detector [m].
        #[arg(long, default_value_t = 0.5e-3)]
        pixel: f64,
        /// Sampling spacing of the candidate sets [m].
        #[arg(long, default_value_t = 0.5e-3)]
        spacing: f64,
    },
    /// Distances from a point cloud (CSV, XYZ or ASCII PLY) to the skin of a solved state.
    ///
    /// The points are in metres, in the frame of the state; prints the RMS, mean and largest
    /// distance [m] as JSON. The mesh needs a `skin` face set (the phantom has one).
    Compare {
        /// A state.json.
        state: PathBuf,
        /// The point cloud [m].
        #[arg(long)]
        points: PathBuf,
    },
}

/// `println!` that ends the program quietly when stdout is a closed pipe (`mamma track ... |
/// head -1`) instead of panicking; the results on disk are complete by then.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        if let Err(e) = writeln!(std::io::stdout(), $($arg)*) {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                std::process::exit(0);
            }
            eprintln!("mamma: cannot write to stdout: {e}");
            std::process::exit(1);
        }
    }};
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
                std::process::exit(130);
            }
            eprintln!(
                "\nmamma: interrupted; stopping at the next iteration and keeping the last converged state (Ctrl-C again to abort)"
            );
        });
    }
    match execute(cli, interrupt) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("mamma: {e}");
            ExitCode::FAILURE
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
        } => {
            let opts = RunOptions {
                out: out.clone(),
                force,
                threads: cli.threads,
                interrupt: Some(interrupt),
                accuracy,
            };
            let s = run_scene(&scene, &opts, &bars)?.summary;
            say!(
                "{}: converged in {} load steps, {} Newton iterations, {:.2} s; {} dofs; V/V0 = {:.9}",
                scene.display(),
                s.load_steps,
                s.newton_iterations,
                s.wall_time_s,
                s.dofs,
                s.volume_ratio
            );
            for p in &s.plates {
                say!(
                    "  plate {}: force {:.6} N (normal), max penetration {:.3e} m",
                    p.name,
                    p.normal_force,
                    p.max_penetration
                );
            }
            for r in &s.reactions {
                say!(
                    "  reaction on {} ({}): [{:.6}, {:.6}, {:.6}] N",
                    r.faces,
                    r.kind.name(),
                    r.force[0],
                    r.force[1],
                    r.force[2]
                );
            }
            for p in &s.points {
                match p.deformed {
                    Some(d) => say!(
                        "  point {}: ({:.3}, {:.3}, {:.3}) mm -> ({:.3}, {:.3}, {:.3}) mm",
                        p.name,
                        p.material[0] * 1e3,
                        p.material[1] * 1e3,
                        p.material[2] * 1e3,
                        d[0] * 1e3,
                        d[1] * 1e3,
                        d[2] * 1e3
                    ),
                    None => say!("  point {}: outside the body", p.name),
                }
            }
            if let Some(a) = &s.accuracy {
                let est = a
                    .estimated_error
                    .map_or("n/a".to_string(), |e| format!("{:.4} mm", e * 1e3));
                say!(
                    "  accuracy: {} = {} chosen ({} levels, {:.1} s in all): estimated error {est}, target {:.4} mm{}",
                    a.parameter.name(),
                    a.chosen_level,
                    a.levels.len(),
                    a.total_wall_time_s,
                    a.target * 1e3,
                    if a.met { "" } else { " (NOT met)" }
                );
                if !a.met {
                    eprintln!(
                        "mamma: warning: the accuracy target {:.4} mm is not met at the highest level tried ({} = {}); raise [accuracy] max_level",
                        a.target * 1e3,
                        a.parameter.name(),
                        a.chosen_level
                    );
                }
            }
            for w in &s.warnings {
                eprintln!("mamma: warning: {w}");
            }
            say!("results in {}", out.display());
        }
        Command::Demo {
            out,
            force,
            tumour,
            tumour_size,
            phantom,
            level,
            pixel,
        } => {
            let opts = DemoOptions {
                out: out.clone(),
                force,
                tumour,
                tumour_size,
                phantom,
                level,
                pixel,
            };
            let s = demo(&opts, &bars)?;
            let l = &s.localisation;
            say!(
                "mamma demo: tumour at ({:.2}, {:.2}, {:.2}) mm located at ({:.2}, {:.2}, {:.2}) mm: localisation error {:.3} mm ({:.1} s)",
                l.truth[0] * 1e3,
                l.truth[1] * 1e3,
                l.truth[2] * 1e3,
                l.estimate[0] * 1e3,
                l.estimate[1] * 1e3,
                l.estimate[2] * 1e3,
                l.error * 1e3,
                s.wall_time_s
            );
            say!("report: {}", out.join("report.md").display());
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
        Command::Track { state, points } => {
            let t = tools::track_points(&state, &points)?;
            say!("{}", serde_json::to_string_pretty(&t).unwrap_or_default());
        }
        Command::Locate {
            views,
            pixel,
            spacing,
        } => {
            let parsed: Vec<(PathBuf, ViewKind, [f64; 4])> = views
                .iter()
                .map(|v| parse_view(v))
                .collect::<Result<_, _>>()?;
            let lv: Vec<LocateView<'_>> = parsed
                .iter()
                .map(|(s, v, r)| LocateView {
                    state: s,
                    view: *v,
                    roi_mm: *r,
                })
                .collect();
            let l = tools::locate(&lv, pixel, spacing)?;
            say!("{}", serde_json::to_string_pretty(&l).unwrap_or_default());
        }
        Command::Compare { state, points } => {
            let c = tools::compare(&state, &points)?;
            say!("{}", serde_json::to_string_pretty(&c).unwrap_or_default());
        }
    }
    Ok(())
}

fn parse_view(s: &str) -> Result<(PathBuf, ViewKind, [f64; 4]), CliError> {
    let bad = || CliError::View(s.to_string());
    let mut parts = s.rsplitn(3, ':');
    let roi = parts.next().ok_or_else(bad)?;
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
    Ok((PathBuf::from(state), view, [r[0], r[1], r[2], r[3]]))
}

/// Errors of the command line: the workflows' and the malformed options clap cannot check.
#[derive(Debug, thiserror::Error)]
enum CliError {
    /// A workflow failed.
    #[error(transparent)]
    Workflow(#[from] WorkflowError),
    /// A `--view` of `locate` is not STATE:VIEW:U0,V0,U1,V1.
    #[error("--view `{0}`: expected STATE:VIEW:U0,V0,U1,V1")]
    View(String),
    /// An unknown view name.
    #[error(transparent)]
    UnknownView(#[from] mamma_workflow::imaging::UnknownView),
}
