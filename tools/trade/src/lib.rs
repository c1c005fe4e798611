//! `mamma-trade`: the measured trade between speed and accuracy, a development tool that writes
//! `docs/trade.md` (run it with `cargo run --release -p mamma-trade -- --help`).
//!
//! A set of configurations of the analytic block and of the phantom ML and CC compressions is
//! generated (mesh level, element, quadrature, tangent, Newton tolerance, load steps,
//! incompressibility treatment, symmetry reduction, and the accuracy-targeted mode). Each one is
//! written as a scene file and solved by a separate child process of the `mamma` binary itself
//! (`mamma --quiet run SCENE --out DIR --force`; the binary is `--mamma`, by default the `mamma`
//! next to this tool's own executable), so that wall time and peak memory (`VmHWM`,
//! written by `run` into summary.json) belong to that configuration alone. The parent reads the
//! children's summary.json and state.json and measures the errors:
//!
//! * block: against the exact homogeneous solution (plate force, deformation gradient, corner);
//! * phantom: against the finest Hermite solution (the reference, level `max_level`): plate force,
//!   tracked points, and the RMS distance from sample points of the reference's deformed skin to
//!   the configuration's deformed skin. The reference's own error is estimated by Richardson
//!   extrapolation from the Hermite levels 1, 2, 3.
//!
//! It writes a markdown report (tables, Pareto fronts, the accuracy-mode check) and an SVG plot
//! of error against wall time. With `--cache DIR` every run (scene, output, process time) is kept
//! and reused while the generated scene text is unchanged; the cache knows nothing of the
//! binary, so after a solver change use `--fresh` or a new directory.

use mamma_contact::PlateSpec;
use mamma_hermite::faces::{CHEST_WALL, SYMMETRY_X};
use mamma_hermite::{ElementKind, MeshSpec, PhantomPart};
use mamma_io::AtomicError;
use mamma_mechanics::{BoundaryCondition, Incompressibility, TangentKind};
use mamma_scene::{AccuracySpec, Preset, Scene};
use mamma_workflow::accuracy::{
    AccuracyReport, SAMPLE_SUBDIVISIONS, extrapolate, observed_order, richardson_factor,
    surface_distances, surface_samples,
};
use mamma_workflow::tools::load_state;
use mamma_workflow::{RunStatus, Summary, WorkflowError};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Errors of the trade study.
#[derive(Debug, thiserror::Error)]
pub enum TradeError {
    /// Reading a run's state or measuring it failed.
    #[error(transparent)]
    Workflow(#[from] WorkflowError),
    /// The report or the plot could not be written.
    #[error(transparent)]
    Write(#[from] AtomicError),
    /// A configuration's scene cannot be written as TOML.
    #[error(transparent)]
    SceneToml(#[from] toml::ser::Error),
    /// A run directory could not be written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The directory or file.
        path: PathBuf,
        /// The error.
        #[source]
        source: std::io::Error,
    },
    /// The `mamma` binary could not be started.
    #[error("cannot run {} for {id}: {source}", exe.display())]
    Spawn {
        /// The binary.
        exe: PathBuf,
        /// The configuration.
        id: String,
        /// The error.
        #[source]
        source: std::io::Error,
    },
    /// A configuration the report needs wrote no summary.
    #[error("{id}: no summary")]
    NoSummary {
        /// The configuration.
        id: String,
    },
    /// An option is out of range.
    #[error("{0}")]
    InvalidOption(&'static str),
    /// Interrupted between runs.
    #[error("interrupted; the finished runs are in the cache")]
    Interrupted,
}

/// Options of `mamma-trade`.
#[derive(Clone, Debug)]
pub struct TradeOptions {
    /// The markdown report.
    pub out: PathBuf,
    /// The SVG plot.
    pub plot: PathBuf,
    /// Keep and reuse runs here; `None`: a temporary directory removed at the end.
    pub cache: Option<PathBuf>,
    /// The small subset.
    pub quick: bool,
    /// Finest Hermite phantom level (the reference).
    pub max_level: usize,
    /// Targets of the accuracy-mode demonstration \[m\].
    pub targets: Vec<f64>,
    /// Ignore cached runs.
    pub fresh: bool,
    /// The `mamma` binary run for every configuration.
    pub exe: PathBuf,
    /// Worker threads passed to the children (0: all cores).
    pub threads: usize,
    /// No progress lines.
    pub quiet: bool,
    /// The command line (arguments after the program name), quoted in the report.
    pub command: String,
    /// Set to stop after the current run.
    pub interrupt: Option<Arc<AtomicBool>>,
}

/// What `mamma-trade` did.
#[derive(Clone, Debug)]
pub struct TradeSummary {
    /// Configurations.
    pub runs: usize,
    /// Of which read from the cache.
    pub cached: usize,
    /// Wall time of the whole study \[s\].
    pub wall_time_s: f64,
    /// The plot written.
    pub plot: PathBuf,
}

/// The scene a configuration belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Case {
    /// The analytic block.
    Block,
    /// phantom-ml.
    Ml,
    /// phantom-cc.
    Cc,
}

impl Case {
    fn name(self) -> &'static str {
        match self {
            Case::Block => "block",
            Case::Ml => "phantom-ml",
            Case::Cc => "phantom-cc",
        }
    }
    fn short(self) -> &'static str {
        match self {
            Case::Block => "block",
            Case::Ml => "ml",
            Case::Cc => "cc",
        }
    }
}

/// One configuration of the study.
#[derive(Clone, Debug)]
struct Config {
    /// Stable name (the cache directory).
    id: String,
    case: Case,
    /// The axis it varies.
    group: &'static str,
    /// Human label.
    label: String,
    scene: Scene,
    /// Compare against this configuration instead of the reference (symmetry reduction).
    baseline: Option<String>,
    /// The case's reference solution.
    reference: bool,
    /// Hermite default-setting level (for the Richardson table).
    level: Option<usize>,
}

/// Block exact solution: stretch along x.
const LAMBDA: f64 = 0.625;
const C1: f64 = 426.0;
const BLOCK_SIZE: [f64; 3] = [0.080, 0.120, 0.160];

fn block_exact_force() -> f64 {
    2.0 * C1 * (LAMBDA.powi(-2) - LAMBDA) * BLOCK_SIZE[1] * BLOCK_SIZE[2]
}

fn block_exact_f() -> Matrix3<f64> {
    let t = 1.0 / LAMBDA.sqrt();
    Matrix3::from_diagonal(&Vector3::new(LAMBDA, t, t))
}

fn block_scene() -> Scene {
    let mut s = Preset::Block.scene();
    s.output.vtu = false;
    s
}

fn phantom(case: Case, level: usize, element: ElementKind) -> Scene {
    let preset = match case {
        Case::Ml => Preset::PhantomMl,
        _ => Preset::PhantomCc,
    };
    let mut s = preset.phantom(mamma_workflow::demo::PHANTOM_SEMI_AXES, level);
    if let Some(MeshSpec::Phantom { element: el, .. }) = s.mesh.generator_mut() {
        *el = element;
    }
    s.output.vtu = false;
    s
}

fn set_part(s: &mut Scene, p: PhantomPart) {
    if let Some(MeshSpec::Phantom { part, .. }) = s.mesh.generator_mut() {
        *part = p;
    }
}

fn penalty(k: f64) -> Incompressibility {
    Incompressibility::Penalty {
        kappa_over_mu: k,
        form: mamma_material::VolumetricForm::SimoTaylor,
    }
}

/// The mirror image of a plate through `x = 0` (axis 0) or `z = 0` (axis 2).
fn mirrored_plate(p: &PlateSpec, axis: usize) -> PlateSpec {
    let flip = |v: [f64; 3]| {
        let mut v = v;
        v[axis] = -v[axis];
        v
    };
    PlateSpec {
        name: format!("{}-mirror", p.name),
        normal: flip(p.normal),
        point: flip(p.point),
        to: p.to.map(flip),
        ..p.clone()
    }
}

fn fixed_chest_wall(s: &mut Scene) {
    for b in &mut s.boundary {
        if b.faces() == CHEST_WALL {
            *b = BoundaryCondition::Fixed {
                faces: CHEST_WALL.into(),
            };
        }
    }
}

fn sci(v: f64) -> String {
    format!("{v:.0e}")
}

/// The configurations being collected, in the report's order.
struct Configs {
    v: Vec<Config>,
    quick: bool,
}

impl Configs {
    /// Add a configuration (no baseline, no level; set them on the returned entry).
    fn add(
        &mut self,
        id: String,
        case: Case,
        group: &'static str,
        label: String,
        scene: Scene,
    ) -> &mut Config {
        self.v.push(Config {
            id,
            case,
            group,
            label,
            scene,
            baseline: None,
            reference: false,
            level: None,
        });
        let n = self.v.len();
        &mut self.v[n - 1]
    }
}

/// The block with `f` applied.
fn block_with(f: &dyn Fn(&mut Scene)) -> Scene {
    let mut s = block_scene();
    f(&mut s);
    s
}

fn set_elements(s: &mut Scene, n: usize, kind: ElementKind) {
    if let Some(MeshSpec::Box {
        elements, element, ..
    }) = s.mesh.generator_mut()
    {
        *elements = [n; 3];
        *element = kind;
    }
}

/// The block's axes: element, quadrature, tangent, tolerance, load steps, incompressibility.
fn block_configs(c: &mut Configs) {
    let quick = c.quick;
    c.add(
        "block-base".into(),
        Case::Block,
        "baseline",
        "Hermite 1x1x1, q 4, analytic, tol 1e-10, 4 steps, mixed".into(),
        block_scene(),
    );
    let block_elements = if quick {
        vec![(2, ElementKind::Lagrange)]
    } else {
        vec![
            (1, ElementKind::Lagrange),
            (2, ElementKind::Hermite),
            (2, ElementKind::Lagrange),
            (4, ElementKind::Lagrange),
        ]
    };
    for (n, kind) in block_elements {
        let name = if kind == ElementKind::Hermite {
            "Hermite"
        } else {
            "trilinear"
        };
        c.add(
            format!("block-{}{n}", &name[..1].to_lowercase()),
            Case::Block,
            "element",
            format!("{name} {n}x{n}x{n}"),
            block_with(&|s| set_elements(s, n, kind)),
        );
    }
    if !quick {
        // 2 points leave every tricubic element with hourglass modes and are refused at setup
        // (`MIN_HERMITE_QUADRATURE`); docs/trade.md keeps the row measured before that
        for q in [3, 5] {
            c.add(
                format!("block-q{q}"),
                Case::Block,
                "quadrature",
                format!("quadrature {q}"),
                block_with(&|s| s.solver.quadrature = Some(q)),
            );
        }
        c.add(
            "block-fd".into(),
            Case::Block,
            "tangent",
            "finite-difference tangent".into(),
            block_with(&|s| s.solver.tangent = TangentKind::FiniteDifference),
        );
    }
    let tols: &[f64] = if quick { &[1e-6] } else { &[1e-6, 1e-8] };
    for &t in tols {
        c.add(
            format!("block-tol{}", sci(t)),
            Case::Block,
            "tolerance",
            format!("tolerance {}", sci(t)),
            block_with(&|s| s.solver.tolerance = t),
        );
    }
    if !quick {
        for n in [1, 2, 8] {
            c.add(
                format!("block-steps{n}"),
                Case::Block,
                "load steps",
                format!("{n} load steps"),
                block_with(&|s| s.solver.load_steps = n),
            );
        }
    }
    let kappas: &[f64] = if quick { &[1e3] } else { &[1e2, 1e3, 1e4, 1e6] };
    for &k in kappas {
        c.add(
            format!("block-pen{}", sci(k)),
            Case::Block,
            "incompressibility",
            format!("penalty kappa/mu {}", sci(k)),
            block_with(&|s| s.incompressibility = penalty(k)),
        );
    }
}

/// A phantom's Hermite levels (the reference is the last) and trilinear levels.
fn phantom_mesh_configs(c: &mut Configs, case: Case, max_level: usize) {
    let short = case.short();
    for l in 1..=max_level {
        c.add(
            format!("{short}-h{l}"),
            case,
            "mesh (Hermite)",
            format!("Hermite L{l}"),
            phantom(case, l, ElementKind::Hermite),
        )
        .level = Some(l);
    }
    let tri_levels = if c.quick { 1..=2 } else { 1..=(max_level + 1) };
    for l in tri_levels {
        c.add(
            format!("{short}-t{l}"),
            case,
            "element",
            format!("trilinear L{l}"),
            phantom(case, l, ElementKind::Lagrange),
        );
    }
}

/// The Hermite phantom at level `l` with `f` applied.
fn phantom_with(case: Case, l: usize, f: &dyn Fn(&mut Scene)) -> Scene {
    let mut s = phantom(case, l, ElementKind::Hermite);
    f(&mut s);
    s
}

/// A phantom's settings axes at the levels below the reference: quadrature, tolerance, load
/// steps, incompressibility, tangent.
fn phantom_setting_configs(c: &mut Configs, case: Case, levels: &[usize]) {
    let short = case.short();
    for &l in levels {
        c.add(
            format!("{short}-h{l}-q3"),
            case,
            "quadrature",
            format!("L{l}, quadrature 3"),
            phantom_with(case, l, &|s| s.solver.quadrature = Some(3)),
        );
    }
    c.add(
        format!("{short}-h1-q5"),
        case,
        "quadrature",
        "L1, quadrature 5".into(),
        phantom_with(case, 1, &|s| s.solver.quadrature = Some(5)),
    );
    for &l in levels {
        for t in [1e-6, 1e-8] {
            c.add(
                format!("{short}-h{l}-tol{}", sci(t)),
                case,
                "tolerance",
                format!("L{l}, tolerance {}", sci(t)),
                phantom_with(case, l, &|s| s.solver.tolerance = t),
            );
        }
    }
    for &l in levels {
        let steps: &[usize] = if l == 1 { &[1, 2, 8] } else { &[1, 2] };
        for &n in steps {
            c.add(
                format!("{short}-h{l}-steps{n}"),
                case,
                "load steps",
                format!("L{l}, {n} load steps"),
                phantom_with(case, l, &|s| s.solver.load_steps = n),
            );
        }
    }
    for &l in levels {
        let ks: &[f64] = if l == 1 {
            &[1e2, 1e3, 1e4, 1e6]
        } else {
            &[1e3, 1e4]
        };
        for &k in ks {
            c.add(
                format!("{short}-h{l}-pen{}", sci(k)),
                case,
                "incompressibility",
                format!("L{l}, penalty kappa/mu {}", sci(k)),
                phantom_with(case, l, &|s| s.incompressibility = penalty(k)),
            );
        }
    }
    c.add(
        format!("{short}-h1-fd"),
        case,
        "tangent",
        "L1, finite-difference tangent".into(),
        phantom_with(case, 1, &|s| {
            s.solver.tangent = TangentKind::FiniteDifference
        }),
    );
}

/// Symmetry reduction at level 1: the half model (ML), the quarter and the full model with the
/// chest wall fixed, each compared with its own baseline.
fn symmetry_configs(c: &mut Configs, case: Case) {
    let short = case.short();
    if case == Case::Ml {
        let mut half = phantom(case, 1, ElementKind::Hermite);
        set_part(&mut half, PhantomPart::Half);
        half.boundary.retain(|b| b.faces() != SYMMETRY_X);
        let m = mirrored_plate(&half.plates[0], 0);
        half.plates.push(m);
        c.add(
            format!("{short}-half1"),
            case,
            "symmetry",
            "half model (z >= 0), two plates, sliding chest wall, L1".into(),
            half,
        )
        .baseline = Some(format!("{short}-h1"));
    }
    let mut qf = phantom(case, 1, ElementKind::Hermite);
    fixed_chest_wall(&mut qf);
    c.add(
        format!("{short}-quarter-fixed1"),
        case,
        "symmetry",
        "quarter model, chest wall fixed, L1".into(),
        qf.clone(),
    )
    .baseline = Some(format!("{short}-quarter-fixed1"));
    let mut full = qf;
    set_part(&mut full, PhantomPart::Full);
    full.boundary.retain(|b| b.faces() == CHEST_WALL);
    let axis = if case == Case::Ml { 0 } else { 2 };
    let m = mirrored_plate(&full.plates[0], axis);
    full.plates.push(m);
    c.add(
        format!("{short}-full-fixed1"),
        case,
        "symmetry",
        "full model, two plates, chest wall fixed, L1".into(),
        full,
    )
    .baseline = Some(format!("{short}-quarter-fixed1"));
}

/// The accuracy-targeted mode: the block to 1 um (quick), or each phantom to each target.
fn accuracy_configs(c: &mut Configs, targets: &[f64], max_level: usize) {
    if c.quick {
        let mut s = block_scene();
        s.accuracy = Some(AccuracySpec {
            target: 1e-6,
            max_level: Some(2),
            order: None,
        });
        c.add(
            "block-accuracy-1um".into(),
            Case::Block,
            "accuracy",
            "accuracy target 0.001 mm (refine)".into(),
            s,
        );
        return;
    }
    for case in [Case::Ml, Case::Cc] {
        for &t in targets {
            let mut s = phantom(case, 1, ElementKind::Hermite);
            s.accuracy = Some(AccuracySpec {
                target: t,
                max_level: Some(max_level),
                order: None,
            });
            c.add(
                format!("{}-accuracy-{}um", case.short(), (t * 1e6).round()),
                case,
                "accuracy",
                format!("accuracy target {} mm", t * 1e3),
                s,
            );
        }
    }
}

fn configurations(quick: bool, max_level: usize, targets: &[f64]) -> Vec<Config> {
    let mut c = Configs {
        v: Vec::new(),
        quick,
    };
    block_configs(&mut c);
    let max_level = if quick { 1 } else { max_level.max(1) };
    for case in [Case::Ml, Case::Cc] {
        phantom_mesh_configs(&mut c, case, max_level);
        if quick {
            c.add(
                format!("{}-h1-tol1e-6", case.short()),
                case,
                "tolerance",
                "L1, tolerance 1e-6".into(),
                phantom_with(case, 1, &|s| s.solver.tolerance = 1e-6),
            );
            continue;
        }
        let levels: Vec<usize> = (1..max_level.max(2)).take(2).collect();
        phantom_setting_configs(&mut c, case, &levels);
        symmetry_configs(&mut c, case);
    }
    accuracy_configs(&mut c, targets, max_level);
    for cfg in &mut c.v {
        if cfg.level == Some(max_level) && cfg.case != Case::Block {
            cfg.reference = true;
        }
    }
    c.v
}

/// The process record of a run (`process.json` in its cache directory).
#[derive(Clone, Debug, Serialize, Deserialize)]
struct ProcessRecord {
    /// Whole child process wall time \[s\].
    wall_s: f64,
    /// Exit code.
    exit_code: Option<i32>,
    /// The end of its standard error.
    stderr: String,
}

/// A finished configuration.
struct Record {
    cfg: Config,
    summary: Option<Summary>,
    process: ProcessRecord,
    cached: bool,
    dir: PathBuf,
}

impl Record {
    fn converged(&self) -> bool {
        self.summary
            .as_ref()
            .is_some_and(|s| s.status == RunStatus::Converged)
    }
    fn state(&self) -> PathBuf {
        self.dir.join("out/state.json")
    }
}

fn run_config(cfg: &Config, root: &Path, opts: &TradeOptions) -> Result<Record, TradeError> {
    let dir = root.join(&cfg.id);
    let text = toml::to_string(&cfg.scene)?;
    let scene_file = dir.join("scene.toml");
    let io = |source: std::io::Error| TradeError::Io {
        path: dir.clone(),
        source,
    };
    let read_summary = || -> Option<Summary> {
        let t = std::fs::read_to_string(dir.join("out/summary.json")).ok()?;
        serde_json::from_str(&t).ok()
    };
    if !opts.fresh
        && std::fs::read_to_string(&scene_file).is_ok_and(|t| t == text)
        && let Some(summary) = read_summary()
        && let Some(process) = std::fs::read_to_string(dir.join("process.json"))
            .ok()
            .and_then(|t| serde_json::from_str::<ProcessRecord>(&t).ok())
    {
        return Ok(Record {
            cfg: cfg.clone(),
            summary: Some(summary),
            process,
            cached: true,
            dir,
        });
    }
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).map_err(io)?;
    std::fs::write(&scene_file, &text).map_err(io)?;
    let mut cmd = Command::new(&opts.exe);
    if opts.threads > 0 {
        cmd.arg("--threads").arg(opts.threads.to_string());
    }
    cmd.arg("--quiet")
        .arg("run")
        .arg(&scene_file)
        .arg("--out")
        .arg(dir.join("out"))
        .arg("--force")
        .stdin(Stdio::null());
    let t0 = Instant::now();
    let output = cmd.output().map_err(|source| TradeError::Spawn {
        exe: opts.exe.clone(),
        id: cfg.id.clone(),
        source,
    })?;
    let wall = t0.elapsed().as_secs_f64();
    let stderr = String::from_utf8_lossy(&output.stderr);
    let tail: String = stderr
        .lines()
        .rev()
        .take(5)
        .collect::<Vec<_>>()
        .into_iter()
        .rev()
        .collect::<Vec<_>>()
        .join("\n");
    let process = ProcessRecord {
        wall_s: wall,
        exit_code: output.status.code(),
        stderr: tail,
    };
    std::fs::write(
        dir.join("process.json"),
        serde_json::to_string_pretty(&process).unwrap_or_default(),
    )
    .map_err(io)?;
    Ok(Record {
        cfg: cfg.clone(),
        summary: read_summary(),
        process,
        cached: false,
        dir,
    })
}

/// Errors of a phantom configuration against its reference.
#[derive(Clone, Debug, Default)]
struct PhantomError {
    force: f64,
    force_rel: f64,
    points: BTreeMap<String, f64>,
    skin_rms: f64,
    skin_max: f64,
}

/// Errors of a block configuration against the exact solution.
#[derive(Clone, Debug, Default)]
struct BlockError {
    force: f64,
    force_rel: f64,
    f_max: f64,
    corner: f64,
}

/// Quarter-model equivalent plate force: the sum of the plates' normal forces over 4 x the
/// part's volume fraction (two plates on the full model each carry two quarters).
fn quarter_force(cfg: &Config, s: &Summary) -> f64 {
    let total: f64 = s.plates.iter().map(|p| p.normal_force).sum();
    match cfg.scene.mesh.generator() {
        Some(MeshSpec::Phantom { part, .. }) => total / (4.0 * part.volume_fraction()),
        _ => total,
    }
}

fn point(s: &Summary, name: &str) -> Option<Vector3<f64>> {
    s.points
        .iter()
        .find(|p| p.name == name)
        .and_then(|p| p.deformed)
        .map(Vector3::from)
}

/// A reference solution prepared for comparisons.
struct Reference {
    force: f64,
    summary: Summary,
    samples: Vec<Vector3<f64>>,
}

fn reference(rec: &Record) -> Result<Reference, TradeError> {
    let l = load_state(&rec.state())?;
    let x = l.state.geometry(&l.prepared.problem);
    let samples = surface_samples(&l.prepared.problem.mesh, &x, SAMPLE_SUBDIVISIONS);
    let summary = rec.summary.clone().ok_or_else(|| TradeError::NoSummary {
        id: rec.cfg.id.clone(),
    })?;
    Ok(Reference {
        force: quarter_force(&rec.cfg, &summary),
        summary,
        samples,
    })
}

fn phantom_error(rec: &Record, r: &Reference) -> Result<PhantomError, TradeError> {
    let s = rec.summary.as_ref().ok_or_else(|| TradeError::NoSummary {
        id: rec.cfg.id.clone(),
    })?;
    let l = load_state(&rec.state())?;
    let x = l.state.geometry(&l.prepared.problem);
    let c = surface_distances(&l.prepared.problem.mesh, &x, &r.samples)?;
    let force = quarter_force(&rec.cfg, s);
    let mut points = BTreeMap::new();
    for p in &r.summary.points {
        if let (Some(a), Some(b)) = (point(s, &p.name), point(&r.summary, &p.name)) {
            points.insert(p.name.clone(), (a - b).norm());
        }
    }
    Ok(PhantomError {
        force,
        force_rel: (force - r.force).abs() / r.force.abs(),
        points,
        skin_rms: c.rms,
        skin_max: c.max,
    })
}

fn block_error(rec: &Record) -> Result<BlockError, TradeError> {
    let s = rec.summary.as_ref().ok_or_else(|| TradeError::NoSummary {
        id: rec.cfg.id.clone(),
    })?;
    let l = load_state(&rec.state())?;
    let problem = &l.prepared.problem;
    let fex = block_exact_f();
    let mut f_max = 0.0f64;
    for e in 0..problem.mesh.n_elements() {
        for a in [0.1, 0.5, 0.9] {
            for b in [0.1, 0.5, 0.9] {
                for c in [0.1, 0.5, 0.9] {
                    // an under-integrated element can invert between its Gauss points in a
                    // state the solver accepted (it checks det F at the Gauss points only)
                    f_max = match l.state.evaluate(problem, e, [a, b, c]) {
                        Ok(pv) => f_max.max((pv.f - fex).abs().max()),
                        Err(_) => f64::INFINITY,
                    };
                }
            }
        }
    }
    let exact = block_exact_force();
    let force = quarter_force(&rec.cfg, s);
    let t = 1.0 / LAMBDA.sqrt();
    let corner_exact = Vector3::new(BLOCK_SIZE[0] * LAMBDA, BLOCK_SIZE[1] * t, BLOCK_SIZE[2] * t);
    Ok(BlockError {
        force,
        force_rel: (force - exact).abs() / exact,
        f_max,
        corner: point(s, "corner").map_or(f64::NAN, |p| (p - corner_exact).norm()),
    })
}

// ---------------------------------------------------------------- the machine and the date

fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    let mem = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("MemTotal:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|k| k.parse::<f64>().ok())
        })
        .map_or("? GiB".to_string(), |k| {
            format!("{:.0} GiB", k / 1024.0 / 1024.0)
        });
    format!("`{cpu}`, {cores} cores available, {mem} RAM")
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .map(|t| t.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|| "n/a".into())
}

/// UTC date and time of now, `YYYY-MM-DD HH:MM`.
fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs()) as i64;
    let (days, rem) = (secs.div_euclid(86400), secs.rem_euclid(86400));
    // civil date from days since 1970-01-01 (proleptic Gregorian, 400-year eras)
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02} UTC",
        rem / 3600,
        (rem % 3600) / 60
    )
}

// ---------------------------------------------------------------- formatting

fn e3(v: f64) -> String {
    if v.is_nan() {
        "n/a".into()
    } else if v == 0.0 {
        "0".into()
    } else {
        format!("{v:.2e}")
    }
}

fn mm(v: f64) -> String {
    if v.is_nan() {
        "n/a".into()
    } else if v == 0.0 {
        "0".into()
    } else if v * 1e3 >= 0.01 {
        format!("{:.3}", v * 1e3)
    } else {
        format!("{:.1e}", v * 1e3)
    }
}

fn secs(v: f64) -> String {
    if v < 10.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.1}")
    }
}

fn mib(s: &Summary) -> String {
    s.peak_memory_bytes
        .map_or("n/a".into(), |b| format!("{:.0}", b as f64 / 1048576.0))
}

fn status(r: &Record) -> String {
    match &r.summary {
        Some(s) if s.status == RunStatus::Converged => String::new(),
        Some(s) => format!(
            " **failed** at load {:.2}: {}",
            s.load_factor,
            s.error.clone().unwrap_or_default()
        ),
        None => format!(
            " **no result** (exit {:?}): {}",
            r.process.exit_code,
            r.process.stderr.replace('\n', " ")
        ),
    }
}

fn run_columns(r: &Record) -> String {
    match &r.summary {
        Some(s) => format!(
            "{} | {} | {} ({}) | {} | {} | {}",
            s.dofs,
            s.newton_iterations,
            s.load_steps,
            s.cutbacks,
            secs(r.process.wall_s),
            secs(s.wall_time_s),
            mib(s)
        ),
        None => format!("- | - | - | {} | - | -", secs(r.process.wall_s)),
    }
}

const RUN_HEADER: &str =
    "dofs | Newton its | steps (cut-backs) | wall [s] | solve [s] | peak [MiB]";
const RUN_RULE: &str = "---|---|---|---|---|---";

// ---------------------------------------------------------------- the plot

struct PlotPoint {
    case: Case,
    group: &'static str,
    time: f64,
    error: f64,
}

const GROUPS: [(&str, &str); 10] = [
    ("baseline", "#000000"),
    ("mesh (Hermite)", "#1f77b4"),
    ("element", "#ff7f0e"),
    ("quadrature", "#2ca02c"),
    ("tolerance", "#d62728"),
    ("load steps", "#9467bd"),
    ("incompressibility", "#8c564b"),
    ("tangent", "#e377c2"),
    ("symmetry", "#7f7f7f"),
    ("accuracy", "#17becf"),
];

fn colour(group: &str) -> &'static str {
    GROUPS
        .iter()
        .find(|(g, _)| *g == group)
        .map_or("#bcbd22", |(_, c)| c)
}

struct Axes {
    x0: f64,
    y0: f64,
    w: f64,
    h: f64,
    lx: (f64, f64),
    ly: (f64, f64),
}

impl Axes {
    fn new(x0: f64, y0: f64, w: f64, h: f64, xs: &[f64], ys: &[f64]) -> Self {
        let range = |v: &[f64]| {
            let lo = v
                .iter()
                .cloned()
                .filter(|x| *x > 0.0)
                .fold(f64::INFINITY, f64::min);
            let hi = v.iter().cloned().fold(0.0, f64::max);
            if !lo.is_finite() || hi <= 0.0 {
                (0.0, 1.0)
            } else {
                (
                    lo.log10().floor(),
                    hi.log10().ceil().max(lo.log10().floor() + 1.0),
                )
            }
        };
        Self {
            x0,
            y0,
            w,
            h,
            lx: range(xs),
            ly: range(ys),
        }
    }
    fn px(&self, x: f64) -> f64 {
        self.x0 + (x.log10() - self.lx.0) / (self.lx.1 - self.lx.0) * self.w
    }
    fn py(&self, y: f64) -> f64 {
        self.y0 + self.h - (y.log10() - self.ly.0) / (self.ly.1 - self.ly.0) * self.h
    }
    fn frame(&self, svg: &mut String, title: &str, xlabel: &str, ylabel: &str) {
        let _ = writeln!(
            svg,
            r##"<rect x="{}" y="{}" width="{}" height="{}" fill="none" stroke="#333"/>"##,
            self.x0, self.y0, self.w, self.h
        );
        let label = |k: f64| {
            if (-3.0..=3.0).contains(&k) {
                format!("{}", 10f64.powf(k))
            } else {
                format!("1e{k}")
            }
        };
        let mut k = self.lx.0;
        while k <= self.lx.1 + 1e-9 {
            let x = self.px(10f64.powf(k));
            let _ = writeln!(
                svg,
                r##"<line x1="{x:.1}" y1="{}" x2="{x:.1}" y2="{}" stroke="#ddd"/><text x="{x:.1}" y="{}" font-size="11" text-anchor="middle">{}</text>"##,
                self.y0,
                self.y0 + self.h,
                self.y0 + self.h + 14.0,
                label(k)
            );
            k += 1.0;
        }
        let mut k = self.ly.0;
        while k <= self.ly.1 + 1e-9 {
            let y = self.py(10f64.powf(k));
            let _ = writeln!(
                svg,
                r##"<line x1="{}" y1="{y:.1}" x2="{}" y2="{y:.1}" stroke="#ddd"/><text x="{}" y="{:.1}" font-size="11" text-anchor="end">{}</text>"##,
                self.x0,
                self.x0 + self.w,
                self.x0 - 4.0,
                y + 4.0,
                label(k)
            );
            k += 1.0;
        }
        let _ = writeln!(
            svg,
            r##"<text x="{}" y="{}" font-size="13" text-anchor="middle" font-weight="bold">{title}</text>"##,
            self.x0 + 0.5 * self.w,
            self.y0 - 8.0
        );
        let _ = writeln!(
            svg,
            r##"<text x="{}" y="{}" font-size="12" text-anchor="middle">{xlabel}</text>"##,
            self.x0 + 0.5 * self.w,
            self.y0 + self.h + 32.0
        );
        let _ = writeln!(
            svg,
            r##"<text x="{}" y="{}" font-size="12" text-anchor="middle" transform="rotate(-90 {} {})">{ylabel}</text>"##,
            self.x0 - 44.0,
            self.y0 + 0.5 * self.h,
            self.x0 - 44.0,
            self.y0 + 0.5 * self.h
        );
    }
}

fn marker(svg: &mut String, case: Case, x: f64, y: f64, fill: &str) {
    let _ = match case {
        Case::Ml => writeln!(
            svg,
            r##"<circle cx="{x:.1}" cy="{y:.1}" r="4.5" fill="{fill}" fill-opacity="0.8" stroke="#000" stroke-width="0.5"/>"##
        ),
        Case::Cc => writeln!(
            svg,
            r##"<rect x="{:.1}" y="{:.1}" width="8" height="8" fill="{fill}" fill-opacity="0.8" stroke="#000" stroke-width="0.5"/>"##,
            x - 4.0,
            y - 4.0
        ),
        Case::Block => writeln!(
            svg,
            r##"<path d="M {x:.1} {:.1} L {:.1} {:.1} L {:.1} {:.1} Z" fill="{fill}" fill-opacity="0.8" stroke="#000" stroke-width="0.5"/>"##,
            y - 5.0,
            x + 5.0,
            y + 4.0,
            x - 5.0,
            y + 4.0
        ),
    };
}

/// The non-dominated points (time ascending, error strictly falling).
fn front<T>(items: &[T], time: impl Fn(&T) -> f64, error: impl Fn(&T) -> f64) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..items.len()).collect();
    idx.sort_by(|&a, &b| time(&items[a]).total_cmp(&time(&items[b])));
    let mut best = f64::INFINITY;
    let mut out = Vec::new();
    for i in idx {
        let e = error(&items[i]);
        if e < best {
            best = e;
            out.push(i);
        }
    }
    out
}

fn svg_plot(phantom: &[PlotPoint], block: &[PlotPoint], targets: &[f64]) -> String {
    let mut svg = String::new();
    let (w, h) = (1000.0, 520.0);
    let _ = writeln!(
        svg,
        r##"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif">"##
    );
    let _ = writeln!(
        svg,
        r##"<rect x="0" y="0" width="{w}" height="{h}" fill="#fff"/>"##
    );
    // left: phantom skin RMS error [mm] against wall time
    let pts: Vec<&PlotPoint> = phantom.iter().filter(|p| p.error > 0.0).collect();
    let mut ys: Vec<f64> = pts.iter().map(|p| p.error).collect();
    ys.extend(targets.iter().map(|t| t * 1e3));
    let a = Axes::new(
        70.0,
        40.0,
        390.0,
        340.0,
        &pts.iter().map(|p| p.time).collect::<Vec<_>>(),
        &ys,
    );
    a.frame(
        &mut svg,
        "phantom: skin RMS error vs reference",
        "wall time of the run [s]",
        "skin RMS error [mm]",
    );
    for t in targets {
        let y = a.py(t * 1e3);
        let _ = writeln!(
            svg,
            r##"<line x1="{}" y1="{y:.1}" x2="{}" y2="{y:.1}" stroke="#999" stroke-dasharray="5,4"/><text x="{}" y="{:.1}" font-size="10" fill="#666" text-anchor="end">{} mm</text>"##,
            a.x0,
            a.x0 + a.w,
            a.x0 + a.w - 3.0,
            y - 3.0,
            t * 1e3
        );
    }
    for (case, stroke) in [(Case::Ml, "#1f3b73"), (Case::Cc, "#8b1a1a")] {
        let mine: Vec<&PlotPoint> = pts
            .iter()
            .copied()
            .filter(|p| p.case == case && p.group != "symmetry" && p.group != "accuracy")
            .collect();
        let f = front(&mine, |p| p.time, |p| p.error);
        let path: Vec<String> = f
            .iter()
            .map(|&i| format!("{:.1},{:.1}", a.px(mine[i].time), a.py(mine[i].error)))
            .collect();
        if path.len() > 1 {
            let _ = writeln!(
                svg,
                r##"<polyline points="{}" fill="none" stroke="{stroke}" stroke-width="1.5" stroke-dasharray="2,2"/>"##,
                path.join(" ")
            );
        }
    }
    for p in &pts {
        marker(
            &mut svg,
            p.case,
            a.px(p.time),
            a.py(p.error),
            colour(p.group),
        );
    }
    // right: block plate force relative error against wall time
    let floor = 1e-16;
    let bpts: Vec<(f64, f64, &PlotPoint)> = block
        .iter()
        .map(|p| (p.time, p.error.max(floor), p))
        .collect();
    let b = Axes::new(
        580.0,
        40.0,
        390.0,
        340.0,
        &bpts.iter().map(|p| p.0).collect::<Vec<_>>(),
        &bpts.iter().map(|p| p.1).collect::<Vec<_>>(),
    );
    b.frame(
        &mut svg,
        "block: plate force relative error vs exact",
        "wall time of the run [s]",
        "relative force error (floor 1e-16)",
    );
    for (t, e, p) in &bpts {
        marker(&mut svg, Case::Block, b.px(*t), b.py(*e), colour(p.group));
    }
    // legend: the axes in two rows of five
    for (k, (g, c)) in GROUPS.iter().enumerate() {
        let x = 70.0 + 180.0 * (k % 5) as f64;
        let y = 440.0 + 20.0 * (k / 5) as f64;
        let _ = writeln!(
            svg,
            r##"<rect x="{x}" y="{}" width="10" height="10" fill="{c}"/><text x="{}" y="{y}" font-size="11">{g}</text>"##,
            y - 9.0,
            x + 14.0,
        );
    }
    let y2 = 488.0;
    marker(&mut svg, Case::Ml, 75.0, y2 - 4.0, "#fff");
    marker(&mut svg, Case::Cc, 235.0, y2 - 4.0, "#fff");
    marker(&mut svg, Case::Block, 395.0, y2 - 4.0, "#fff");
    let _ = writeln!(
        svg,
        r##"<text x="85" y="{y2}" font-size="11">phantom-ml</text><text x="245" y="{y2}" font-size="11">phantom-cc</text><text x="405" y="{y2}" font-size="11">block</text><text x="500" y="{y2}" font-size="11">dotted: Pareto fronts (ml blue, cc red); dashed: targets</text>"##
    );
    let _ = writeln!(
        svg,
        r##"<text x="70" y="510" font-size="10" fill="#555">Generated by mamma-trade (docs/trade.md). Time and error axes logarithmic.</text>"##
    );
    svg.push_str("</svg>\n");
    svg
}

// ---------------------------------------------------------------- the study

/// The line after which a hand-written part of an existing report is kept on regeneration.
/// (The marker keeps the wording of the `mamma trade` command it came from, so that the notes of
/// an existing docs/trade.md are found.)
pub const NOTES_MARKER: &str =
    "<!-- notes: everything below this line is kept by `mamma trade` -->";

fn create_dir(path: &Path) -> Result<(), TradeError> {
    std::fs::create_dir_all(path).map_err(|source| TradeError::Io {
        path: path.to_path_buf(),
        source,
    })
}

fn interrupted(opts: &TradeOptions) -> bool {
    opts.interrupt
        .as_ref()
        .is_some_and(|f| f.load(Ordering::SeqCst))
}

/// Run the trade study and write the report and the plot.
pub fn trade(opts: &TradeOptions) -> Result<TradeSummary, TradeError> {
    let t0 = Instant::now();
    let load_start = load_average();
    if opts.max_level == 0 {
        return Err(TradeError::InvalidOption("--max-level must be at least 1"));
    }
    if opts.targets.iter().any(|t| !(t.is_finite() && *t > 0.0)) {
        return Err(TradeError::InvalidOption(
            "--targets must be finite and > 0",
        ));
    }
    let (root, temporary) = match &opts.cache {
        Some(d) => (d.clone(), false),
        None => (
            std::env::temp_dir().join(format!("mamma-trade-{}", std::process::id())),
            true,
        ),
    };
    create_dir(&root)?;
    let configs = configurations(opts.quick, opts.max_level, &opts.targets);
    // the references first: a long study then fails early if they cannot be solved
    let mut order: Vec<usize> = (0..configs.len()).collect();
    order.sort_by_key(|&i| !configs[i].reference);
    let mut records: Vec<Option<Record>> = (0..configs.len()).map(|_| None).collect();
    for (n, &i) in order.iter().enumerate() {
        if interrupted(opts) {
            return Err(TradeError::Interrupted);
        }
        let c = &configs[i];
        let r = run_config(c, &root, opts)?;
        if !opts.quiet {
            eprintln!(
                "[{:>2}/{}] {:<24} {:>8.1} s{}{}",
                n + 1,
                configs.len(),
                c.id,
                r.process.wall_s,
                if r.cached { " (cached)" } else { "" },
                if r.converged() { "" } else { "  NOT CONVERGED" }
            );
        }
        records[i] = Some(r);
    }
    let records: Vec<Record> = records.into_iter().flatten().collect();
    let load_end = load_average();
    let report = write_report(opts, &records, &load_start, &load_end, t0)?;
    if temporary {
        let _ = std::fs::remove_dir_all(&root);
    }
    Ok(report)
}

/// A phantom configuration compared with its reference.
struct Row<'a> {
    rec: &'a Record,
    err: PhantomError,
}

/// The report's parts collected over the phantom cases.
#[derive(Default)]
struct Parts {
    md: String,
    pareto_md: String,
    accuracy_md: String,
    symmetry_md: String,
    phantom_plot: Vec<PlotPoint>,
}

/// The title, how it was made (command, machine, date, load, method).
fn report_header(
    md: &mut String,
    opts: &TradeOptions,
    records: &[Record],
    load_start: &str,
    load_end: &str,
) {
    let cached = records.iter().filter(|r| r.cached).count();
    let total_process: f64 = records.iter().map(|r| r.process.wall_s).sum();
    let _ = writeln!(md, "# Speed against accuracy: the measured trade\n");
    let _ = writeln!(
        md,
        "Generated by `mamma-trade` (`tools/trade`): the tables and `{}` are \
         written by the tool; only the part after the notes marker at the end is hand-written. \
         Regenerate with\n\n```sh\ncargo build --release -p mamma-cli && cargo run --release -p mamma-trade -- {}\n```\n",
        opts.plot
            .file_name()
            .map_or("the plot".into(), |f| f.to_string_lossy().into_owned()),
        opts.command
    );
    let _ = writeln!(md, "- **Machine:** {}.", machine());
    let _ = writeln!(
        md,
        "- **Date:** {}; mamma {}; {} configurations, {} of them read from the cache (their \
         times are those of the run that produced them); the children's process times add up \
         to {:.1} min.",
        utc_now(),
        env!("CARGO_PKG_VERSION"),
        records.len(),
        cached,
        total_process / 60.0
    );
    let _ = writeln!(
        md,
        "- **Load average** (1, 5, 15 min) at the start: {load_start}; at the end: {load_end}. \
         On a shared machine the times carry that noise (compare ratios, not absolute times)."
    );
    let _ = writeln!(
        md,
        "- **Method:** every configuration is a generated scene solved by a separate child \
         process `mamma --quiet run SCENE --out DIR --force` (no VTU output). *wall* is the \
         child's whole process time (mesh, solve, summary, state.json), *solve* its Newton solve \
         (summary.json `wall_time_s`), *peak* its resident-memory high-water mark (`VmHWM`, \
         summary.json `peak_memory_bytes`). *Newton its* include rejected steps; *steps* are \
         accepted load steps with cut-backs in brackets.\n"
    );
    if opts.quick {
        let _ = writeln!(
            md,
            "> **Quick mode** (`--quick`): a small subset with the Hermite level-1 phantom as \
             its own reference, so the phantom errors below are differences from level 1, not \
             errors. Run without `--quick` for the study.\n"
        );
    }
}

/// The block's table against the exact solution, and its plot points.
fn block_section(md: &mut String, records: &[Record]) -> Result<Vec<PlotPoint>, TradeError> {
    let _ = writeln!(md, "## Block (analytic)\n");
    let _ = writeln!(
        md,
        "The block of `../shared/benchmark-scenes.md` (`examples/scenes/block.toml`): exact \
         solution homogeneous, `lambda_x = {LAMBDA}`, plate force {:.4} N. Errors: plate force \
         relative to the exact one; the largest `abs(F_ij - F_exact_ij)` at 3 x 3 x 3 points per \
         element (the stretch error); the distance of the corner `(80, 120, 160) mm` from its \
         exact position. The baseline is Hermite 1x1x1, 4 Gauss points per direction, analytic \
         tangent, tolerance 1e-10, 4 initial load steps, mixed u-p; each row changes one \
         setting.\n",
        block_exact_force()
    );
    let _ = writeln!(
        md,
        "| configuration | axis | {RUN_HEADER} | force [N] | force rel. error | max abs(F - F_exact) | corner error [m] |"
    );
    let _ = writeln!(md, "|---|---|{RUN_RULE}|---|---|---|---|");
    let mut block_plot = Vec::new();
    for r in records.iter().filter(|r| r.cfg.case == Case::Block) {
        let errs = if r.converged() {
            Some(block_error(r)?)
        } else {
            None
        };
        let (f, fr, fm, ce) =
            errs.as_ref()
                .map_or(("-".into(), "-".into(), "-".into(), "-".into()), |e| {
                    (
                        format!("{:.6}", e.force),
                        e3(e.force_rel),
                        if e.f_max.is_infinite() {
                            "inverted between its Gauss points".into()
                        } else {
                            e3(e.f_max)
                        },
                        e3(e.corner),
                    )
                });
        let _ = writeln!(
            md,
            "| {}{} | {} | {} | {f} | {fr} | {fm} | {ce} |",
            r.cfg.label,
            status(r),
            r.cfg.group,
            run_columns(r)
        );
        if let Some(e) = errs {
            block_plot.push(PlotPoint {
                case: Case::Block,
                group: r.cfg.group,
                time: r.process.wall_s,
                error: e.force_rel,
            });
        }
    }
    for r in records
        .iter()
        .filter(|r| r.cfg.case == Case::Block && r.cfg.group == "accuracy")
    {
        if let Some(a) = r.summary.as_ref().and_then(|s| s.accuracy.as_ref()) {
            let _ = writeln!(
                md,
                "\nAccuracy-targeted mode on the block (`{}`): target {} mm, {} = {} chosen after \
                 {} levels, estimated error {} mm, met: {}.",
                r.cfg.label,
                a.target * 1e3,
                a.parameter.name(),
                a.chosen_level,
                a.levels.len(),
                a.estimated_error.map_or("n/a".into(), mm),
                a.met
            );
        }
    }
    let _ = writeln!(md);

    Ok(block_plot)
}

/// The reference's Hermite levels and their Richardson estimate; the estimated skin error of the
/// reference, if three levels were solved.
fn richardson_section(
    md: &mut String,
    rref: &Record,
    mine: &[&Record],
) -> Result<Option<f64>, TradeError> {
    let levels: Vec<&Record> = {
        let mut l: Vec<&Record> = mine
            .iter()
            .copied()
            .filter(|r| r.cfg.level.is_some() && r.converged())
            .collect();
        l.sort_by_key(|r| r.cfg.level);
        l
    };
    let mut reference_skin_error = None;
    let _ = writeln!(
        md,
        "### The reference and its own error\n\nReference: **{}** ({} dofs, {} wall). \
         Hermite levels with the default settings, and the differences between consecutive \
         levels (skin: RMS distance of sample points on the finer level's deformed skin from \
         the coarser's):\n",
        rref.cfg.label,
        rref.summary.as_ref().map_or(0, |s| s.dofs),
        secs(rref.process.wall_s)
    );
    let _ = writeln!(
        md,
        "| level | dofs | wall [s] | force [N] | nipple [mm] | interior [mm] | nipple step [mm] | interior step [mm] | skin step RMS [mm] |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|");
    let mut steps: Vec<(f64, f64, f64)> = Vec::new();
    let mut forces = Vec::new();
    let mut prev: Option<&Record> = None;
    for r in &levels {
        let Some(s) = r.summary.as_ref() else {
            continue;
        };
        let f = quarter_force(&r.cfg, s);
        forces.push(f);
        let fmt_p = |name: &str| {
            point(s, name).map_or("n/a".into(), |p| {
                format!("({:.3}, {:.3}, {:.3})", p.x * 1e3, p.y * 1e3, p.z * 1e3)
            })
        };
        let (dn, di, ds) = match prev {
            Some(p) if p.summary.is_some() => {
                let ps = p.summary.as_ref().unwrap_or(s);
                let d = |name: &str| match (point(s, name), point(ps, name)) {
                    (Some(a), Some(b)) => (a - b).norm(),
                    _ => f64::NAN,
                };
                let lf = load_state(&r.state())?;
                let xf = lf.state.geometry(&lf.prepared.problem);
                let samples = surface_samples(&lf.prepared.problem.mesh, &xf, SAMPLE_SUBDIVISIONS);
                let lc = load_state(&p.state())?;
                let xc = lc.state.geometry(&lc.prepared.problem);
                let c = surface_distances(&lc.prepared.problem.mesh, &xc, &samples)?;
                (d("nipple"), d("interior"), c.rms)
            }
            _ => (f64::NAN, f64::NAN, f64::NAN),
        };
        if prev.is_some() {
            steps.push((dn, di, ds));
        }
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.5} | {} | {} | {} | {} | {} |",
            r.cfg.level.unwrap_or(0),
            s.dofs,
            secs(r.process.wall_s),
            f,
            fmt_p("nipple"),
            fmt_p("interior"),
            if prev.is_some() { mm(dn) } else { "-".into() },
            if prev.is_some() { mm(di) } else { "-".into() },
            if prev.is_some() { mm(ds) } else { "-".into() },
        );
        prev = Some(r);
    }
    let top = levels.last().and_then(|r| r.cfg.level).unwrap_or(0);
    if levels.len() >= 3 && steps.len() >= 2 {
        let n = levels.len();
        let h: [f64; 3] =
            std::array::from_fn(|k| 1.0 / levels[n - 3 + k].cfg.level.unwrap_or(1) as f64);
        let q = [forces[n - 3], forces[n - 2], forces[n - 1]];
        let (pf, f_inf, ef) = extrapolate(h, q);
        let (s1, s2) = (steps[steps.len() - 2], steps[steps.len() - 1]);
        let est = |d01: f64, d12: f64| {
            let p = observed_order(h, d01, d12);
            let used = p.unwrap_or(mamma_workflow::accuracy::MIN_ORDER);
            (p, d12 * richardson_factor(h[1] / h[2], used))
        };
        let (pn, en) = est(s1.0, s2.0);
        let (pi, ei) = est(s1.1, s2.1);
        let (ps, es) = est(s1.2, s2.2);
        reference_skin_error = Some(es);
        let fo = |p: Option<f64>| p.map_or("none (not monotone)".into(), |p| format!("{p:.2}"));
        let _ = writeln!(
            md,
            "\nRichardson extrapolation from levels {}-{}-{} (mesh size ~ 1/level; the order \
             observed from the two steps; the error of level {top} is step x 1 / ((h_{}/h_{top})^p - 1)):\n",
            top - 2,
            top - 1,
            top,
            top - 1
        );
        let _ = writeln!(
            md,
            "| quantity | observed order | estimated error of level {top} |\n|---|---|---|"
        );
        let _ = writeln!(
            md,
            "| plate force | {} | {:.2e} N ({:.2e} relative; extrapolated force {:.5} N) |",
            fo(pf),
            ef,
            ef / f_inf.abs(),
            f_inf
        );
        let _ = writeln!(md, "| nipple position | {} | {} mm |", fo(pn), mm(en));
        let _ = writeln!(md, "| interior position | {} | {} mm |", fo(pi), mm(ei));
        let _ = writeln!(md, "| skin (RMS) | {} | {} mm |", fo(ps), mm(es));
        let _ = writeln!(
            md,
            "\nErrors below are against the reference, so an error much below these \
             estimates means *agrees with the reference*, not *is that accurate*.\n"
        );
    } else {
        let _ = writeln!(
            md,
            "\nFewer than three Hermite levels: no Richardson estimate of the reference's \
             own error.\n"
        );
    }
    Ok(reference_skin_error)
}

/// Every configuration of a case against the reference.
fn configuration_table<'r>(
    md: &mut String,
    case: Case,
    mine: &[&'r Record],
    reference_data: &Reference,
    phantom_plot: &mut Vec<PlotPoint>,
) -> Result<Vec<Row<'r>>, TradeError> {
    let _ = writeln!(
        md,
        "### All configurations\n\nErrors against the reference: plate force (quarter \
         model), nipple and interior point positions, skin = distances from {} sample points \
         on the reference's deformed skin to the configuration's deformed skin (RMS and \
         largest). Default settings: Hermite, quadrature 4, analytic tangent, tolerance \
         1e-10, 4 initial load steps, mixed u-p, quarter model, sliding chest wall.\n",
        reference_data.samples.len()
    );
    let _ = writeln!(
        md,
        "| configuration | axis | {RUN_HEADER} | force [N] | force rel. error | nipple error [mm] | interior error [mm] | skin RMS [mm] | skin max [mm] |"
    );
    let _ = writeln!(md, "|---|---|{RUN_RULE}|---|---|---|---|---|---|");
    let mut rows: Vec<Row> = Vec::new();
    for r in mine
        .iter()
        .copied()
        .filter(|r| r.cfg.baseline.is_none() && r.cfg.group != "accuracy")
    {
        let err = if r.converged() {
            Some(phantom_error(r, &reference_data)?)
        } else {
            None
        };
        let cols = err.as_ref().map_or("- | - | - | - | - | -".into(), |e| {
            format!(
                "{:.5} | {} | {} | {} | {} | {}",
                e.force,
                e3(e.force_rel),
                mm(*e.points.get("nipple").unwrap_or(&f64::NAN)),
                mm(*e.points.get("interior").unwrap_or(&f64::NAN)),
                mm(e.skin_rms),
                mm(e.skin_max)
            )
        });
        let _ = writeln!(
            md,
            "| {}{}{} | {} | {} | {cols} |",
            r.cfg.label,
            if r.cfg.reference { " (reference)" } else { "" },
            status(r),
            r.cfg.group,
            run_columns(r)
        );
        if let Some(e) = err {
            if !r.cfg.reference {
                phantom_plot.push(PlotPoint {
                    case,
                    group: r.cfg.group,
                    time: r.process.wall_s,
                    error: e.skin_rms * 1e3,
                });
            }
            rows.push(Row { rec: r, err: e });
        }
    }
    let _ = writeln!(md);
    Ok(rows)
}

/// The cheapest configuration reaching each skin target, and the non-dominated ones.
fn pareto_section(
    pareto_md: &mut String,
    case: Case,
    rows: &[Row<'_>],
    reference_skin_error: Option<f64>,
) {
    let cands: Vec<&Row> = rows.iter().filter(|r| !r.rec.cfg.reference).collect();
    let _ = writeln!(pareto_md, "### {}\n", case.name());
    let _ = writeln!(
        pareto_md,
        "| skin RMS target | cheapest setting reaching it | wall [s] | its skin RMS error [mm] | its nipple / interior error [mm] |\n|---|---|---|---|---|"
    );
    for t in [1e-3, 1e-4, 1e-5] {
        let best = cands
            .iter()
            .filter(|r| r.err.skin_rms <= t)
            .min_by(|a, b| a.rec.process.wall_s.total_cmp(&b.rec.process.wall_s));
        let resolvable = reference_skin_error.is_none_or(|e| e < 0.5 * t);
        match best {
            Some(b) => {
                let _ = writeln!(
                    pareto_md,
                    "| <= {} mm | {}{} | {} | {} | {} / {} |",
                    t * 1e3,
                    b.rec.cfg.label,
                    if resolvable {
                        String::new()
                    } else {
                        format!(
                            " (but the reference's own skin error is estimated at {} mm: \
                             not resolved)",
                            mm(reference_skin_error.unwrap_or(f64::NAN))
                        )
                    },
                    secs(b.rec.process.wall_s),
                    mm(b.err.skin_rms),
                    mm(*b.err.points.get("nipple").unwrap_or(&f64::NAN)),
                    mm(*b.err.points.get("interior").unwrap_or(&f64::NAN))
                );
            }
            None => {
                let _ = writeln!(
                    pareto_md,
                    "| <= {} mm | not reached by any setting below the reference{} | - | - | - |",
                    t * 1e3,
                    reference_skin_error.map_or(String::new(), |e| format!(
                        " (the reference itself: estimated {} mm)",
                        mm(e)
                    ))
                );
            }
        }
    }
    let f = front(&cands, |r| r.rec.process.wall_s, |r| r.err.skin_rms);
    let _ = writeln!(
        pareto_md,
        "\nThe non-dominated settings (no other setting is both faster and more accurate), \
         fastest first:\n"
    );
    let list: Vec<String> = f
        .iter()
        .map(|&i| {
            format!(
                "{} ({} s, {} mm)",
                cands[i].rec.cfg.label,
                secs(cands[i].rec.process.wall_s),
                mm(cands[i].err.skin_rms)
            )
        })
        .collect();
    let _ = writeln!(pareto_md, "{}.\n", list.join(" -> "));
}

/// The symmetry-reduced models against their quarter models.
fn symmetry_section(
    symmetry_md: &mut String,
    case: Case,
    mine: &[&Record],
    by_id: &BTreeMap<&str, &Record>,
) -> Result<(), TradeError> {
    let sym: Vec<&Record> = mine
        .iter()
        .copied()
        .filter(|r| r.cfg.baseline.is_some())
        .collect();
    if !sym.is_empty() {
        let _ = writeln!(symmetry_md, "### {}\n", case.name());
        let _ = writeln!(
            symmetry_md,
            "| model | {RUN_HEADER} | quarter-equivalent force [N] | vs its quarter model: force | nipple [mm] | interior [mm] | skin RMS [mm] |\n|---|{RUN_RULE}|---|---|---|---|---|"
        );
        for r in sym {
            let base = r
                .cfg
                .baseline
                .as_deref()
                .and_then(|b| by_id.get(b))
                .copied();
            let cols = match base {
                Some(b) if r.converged() && b.converged() => {
                    let rd = reference(b)?;
                    let e = phantom_error(r, &rd)?;
                    if b.cfg.id == r.cfg.id {
                        format!("{:.5} | (itself) | - | - | -", e.force)
                    } else {
                        format!(
                            "{:.5} | {} | {} | {} | {}",
                            e.force,
                            e3(e.force_rel),
                            mm(*e.points.get("nipple").unwrap_or(&f64::NAN)),
                            mm(*e.points.get("interior").unwrap_or(&f64::NAN)),
                            mm(e.skin_rms)
                        )
                    }
                }
                _ => "- | - | - | - | -".into(),
            };
            let _ = writeln!(
                symmetry_md,
                "| {}{} | {} | {cols} |",
                r.cfg.label,
                status(r),
                run_columns(r)
            );
        }
        let _ = writeln!(symmetry_md);
    }

    Ok(())
}

/// The accuracy-targeted runs: their estimates against the true errors.
fn accuracy_section(
    accuracy_md: &mut String,
    case: Case,
    mine: &[&Record],
    rref: &Record,
    reference_data: &Reference,
    phantom_plot: &mut Vec<PlotPoint>,
) -> Result<(), TradeError> {
    let acc: Vec<&Record> = mine
        .iter()
        .copied()
        .filter(|r| r.cfg.group == "accuracy")
        .collect();
    if !acc.is_empty() {
        let _ = writeln!(accuracy_md, "### {}\n", case.name());
        let _ = writeln!(
            accuracy_md,
            "| target [mm] | levels solved | chosen | estimated error [mm] (points / skin) | true error vs reference [mm] (points / skin) | estimate holds | mode wall [s] | fixed reference wall [s] |\n|---|---|---|---|---|---|---|---|"
        );
        for r in acc {
            let Some(a) = r.summary.as_ref().and_then(|s| s.accuracy.as_ref()) else {
                let _ = writeln!(
                    accuracy_md,
                    "| {} | {} | | | | | | |",
                    r.cfg.label,
                    status(r)
                );
                continue;
            };
            let chosen_is_reference = Some(a.chosen_level) == rref.cfg.level;
            let true_err = if r.converged() && !chosen_is_reference {
                Some(phantom_error(r, &reference_data)?)
            } else {
                None
            };
            let last = a.levels.last().and_then(|l| l.estimate.as_ref());
            let (ep, es) = last.map_or((f64::NAN, f64::NAN), |e| {
                (
                    e.points.as_ref().map_or(f64::NAN, |i| i.error),
                    e.skin_rms.as_ref().map_or(f64::NAN, |i| i.error),
                )
            });
            let (tp, ts) = true_err.as_ref().map_or((f64::NAN, f64::NAN), |e| {
                (e.points.values().cloned().fold(0.0, f64::max), e.skin_rms)
            });
            let holds = if chosen_is_reference {
                "chosen = reference level: not checkable".to_string()
            } else if true_err.is_some() {
                let ok_p = tp <= ep;
                let ok_s = ts <= es;
                match (ok_p, ok_s) {
                    (true, true) => "yes".into(),
                    (false, true) => format!("points: no ({:.1}x)", tp / ep),
                    (true, false) => format!("skin: no ({:.1}x)", ts / es),
                    (false, false) => format!("no ({:.1}x, {:.1}x)", tp / ep, ts / es),
                }
            } else {
                "n/a".into()
            };
            let _ = writeln!(
                accuracy_md,
                "| {} | {} | {} {}{} | {} ({} / {}) | {} / {} | {} | {} | {} |",
                a.target * 1e3,
                a.levels
                    .iter()
                    .map(|l| l.level.to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
                a.parameter.name(),
                a.chosen_level,
                if a.met { "" } else { " (target not met)" },
                a.estimated_error.map_or("n/a".into(), mm),
                mm(ep),
                mm(es),
                mm(tp),
                mm(ts),
                holds,
                secs(r.process.wall_s),
                secs(rref.process.wall_s)
            );
            if let Some(e) = true_err {
                phantom_plot.push(PlotPoint {
                    case,
                    group: "accuracy",
                    time: r.process.wall_s,
                    error: e.skin_rms * 1e3,
                });
            }
            accuracy_md.push_str(&accuracy_details(a));
        }
        let _ = writeln!(accuracy_md);
    }
    Ok(())
}

/// One phantom case: the reference's own error, every configuration, and its parts of the
/// Pareto, symmetry and accuracy sections.
fn phantom_section(
    parts: &mut Parts,
    case: Case,
    records: &[Record],
    by_id: &BTreeMap<&str, &Record>,
) -> Result<(), TradeError> {
    let md = &mut parts.md;
    let mine: Vec<&Record> = records.iter().filter(|r| r.cfg.case == case).collect();
    let Some(rref) = mine.iter().find(|r| r.cfg.reference).copied() else {
        return Ok(());
    };
    if !rref.converged() {
        let _ = writeln!(
            md,
            "## {}\n\nThe reference ({}) did not converge{}; no errors.\n",
            case.name(),
            rref.cfg.label,
            status(rref)
        );
        return Ok(());
    }
    let reference_data = reference(rref)?;
    let _ = writeln!(md, "## {}\n", case.name());
    let reference_skin_error = richardson_section(md, rref, &mine)?;
    let rows = configuration_table(md, case, &mine, &reference_data, &mut parts.phantom_plot)?;
    pareto_section(&mut parts.pareto_md, case, &rows, reference_skin_error);
    symmetry_section(&mut parts.symmetry_md, case, &mine, by_id)?;
    accuracy_section(
        &mut parts.accuracy_md,
        case,
        &mine,
        rref,
        &reference_data,
        &mut parts.phantom_plot,
    )?;
    Ok(())
}

/// The Pareto, symmetry and accuracy sections after the cases.
fn append_sections(opts: &TradeOptions, parts: &mut Parts) {
    let Parts {
        md,
        pareto_md,
        accuracy_md,
        symmetry_md,
        ..
    } = parts;
    if !pareto_md.is_empty() {
        let _ = writeln!(
            md,
            "## Pareto fronts\n\nFor each phantom scene the cheapest (wall time) configuration \
             whose skin RMS error against the reference is within each target, among all \
             configurations above except the reference itself; a target is *resolved* only if \
             the reference's own estimated skin error is below half of it.\n"
        );
        md.push_str(&pareto_md);
    }
    if !symmetry_md.is_empty() {
        let _ = writeln!(
            md,
            "## Symmetry reduction\n\nThe benchmark's full model with two plates, a sliding \
             chest wall and no symmetry planes is rejected by the rigid-body check before any \
             solve: the frictionless plates and the sliding wall leave the translation along the \
             plates (z for ML, x for CC) and the rotation about y free. Compared instead, at level \
             1: the half model `z >= 0` with two ML plates and the sliding chest wall (the \
             benchmark problem, exactly), and the quarter and full models with the chest wall \
             fixed (a different problem from the benchmark, well posed for both). Differences \
             are against the corresponding quarter model; the force is the quarter-equivalent \
             one (sum of the plate forces / (4 x volume fraction)).\n"
        );
        md.push_str(&symmetry_md);
    }
    if !accuracy_md.is_empty() {
        let _ = writeln!(
            md,
            "## Accuracy-targeted mode\n\n`mamma run` with `[accuracy] target = T` (or \
             `--accuracy T`) on the level-1 scene, `max_level = {}`: it solves levels 1, 2, ... \
             and stops at the first whose Richardson estimate (assumed order {}, or the observed \
             one when lower, from the third level on) is within the target. *true error* is the \
             chosen result against the reference (largest tracked-point error / skin RMS); *mode \
             wall* is the whole child process, all levels included, against the fixed finest \
             setting (the reference run alone).\n",
            opts.max_level,
            mamma_workflow::accuracy::DEFAULT_ORDER
        );
        md.push_str(&accuracy_md);
    }
}

/// The plot, the plot section, the study time and the kept notes; both files written.
fn write_files(
    opts: &TradeOptions,
    md: &mut String,
    phantom_plot: &[PlotPoint],
    block_plot: &[PlotPoint],
    t0: Instant,
) -> Result<(), TradeError> {
    let plot = svg_plot(phantom_plot, block_plot, &[1e-3, 1e-4, 1e-5]);
    if let Some(dir) = opts.plot.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| TradeError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
    }
    mamma_io::write_atomic(&opts.plot, plot.as_bytes())?;
    let rel_plot = relative(&opts.plot, &opts.out);
    let _ = writeln!(
        md,
        "## Plot\n\n![error against wall time]({rel_plot})\n\nLeft: skin RMS error of every \
         phantom configuration against its reference (the references themselves are left out) \
         against the child's wall time, with the Pareto fronts and the targets. Right: the block's \
         relative plate-force error against the exact solution.\n"
    );
    let _ = writeln!(
        md,
        "Study wall time {:.1} min.\n",
        t0.elapsed().as_secs_f64() / 60.0
    );
    // keep the hand-written notes of an existing report
    let notes = std::fs::read_to_string(&opts.out)
        .ok()
        .and_then(|t| t.find(NOTES_MARKER).map(|i| t[i..].to_string()))
        .unwrap_or_else(|| format!("{NOTES_MARKER}\n"));
    md.push_str(&notes);
    if let Some(dir) = opts.out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| TradeError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
    }
    mamma_io::write_atomic(&opts.out, md.as_bytes())?;
    Ok(())
}

fn write_report(
    opts: &TradeOptions,
    records: &[Record],
    load_start: &str,
    load_end: &str,
    t0: Instant,
) -> Result<TradeSummary, TradeError> {
    let by_id: BTreeMap<&str, &Record> = records.iter().map(|r| (r.cfg.id.as_str(), r)).collect();
    let mut parts = Parts::default();
    report_header(&mut parts.md, opts, records, load_start, load_end);
    let block_plot = block_section(&mut parts.md, records)?;
    for case in [Case::Ml, Case::Cc] {
        phantom_section(&mut parts, case, records, &by_id)?;
    }
    append_sections(opts, &mut parts);
    write_files(opts, &mut parts.md, &parts.phantom_plot, &block_plot, t0)?;
    Ok(TradeSummary {
        runs: records.len(),
        cached: records.iter().filter(|r| r.cached).count(),
        wall_time_s: t0.elapsed().as_secs_f64(),
        plot: opts.plot.clone(),
    })
}

/// The per-level ingredients of an accuracy run, as a markdown list.
fn accuracy_details(a: &AccuracyReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "\n<details><summary>target {} mm: the levels and the estimate's ingredients</summary>\n",
        a.target * 1e3
    );
    let _ = writeln!(
        s,
        "| {} | dofs | solve [s] | max point step [mm] | order (source) | factor | point estimate [mm] | skin step RMS [mm] | order (source) | skin estimate [mm] |\n|---|---|---|---|---|---|---|---|---|---|",
        a.parameter.name()
    );
    for l in &a.levels {
        let ing = |i: Option<&mamma_workflow::accuracy::Ingredient>| {
            i.map_or(("-".into(), "-".into(), "-".into(), "-".into()), |i| {
                (
                    mm(i.difference),
                    format!("{:.2} ({})", i.order, i.order_source.name()),
                    format!("{:.3}", i.factor),
                    mm(i.error),
                )
            })
        };
        let (pd, po, pf, pe) = ing(l.estimate.as_ref().and_then(|e| e.points.as_ref()));
        let (sd, so, _, se) = ing(l.estimate.as_ref().and_then(|e| e.skin_rms.as_ref()));
        let _ = writeln!(
            s,
            "| {} | {} | {} | {pd} | {po} | {pf} | {pe} | {sd} | {so} | {se} |",
            l.level,
            l.dofs,
            secs(l.wall_time_s)
        );
    }
    let _ = writeln!(s, "\n</details>\n");
    s
}

/// `target` relative to the directory of `from` when it is inside it, else as given.
fn relative(target: &Path, from: &Path) -> String {
    let dir = from.parent().unwrap_or(Path::new(""));
    target
        .strip_prefix(dir)
        .unwrap_or(target)
        .display()
        .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_dates_are_civil() {
        let d = utc_now();
        assert_eq!(d.len(), "2026-01-01 00:00 UTC".len(), "{d}");
        assert!(d.starts_with("20"), "{d}");
    }

    #[test]
    fn the_configurations_are_valid_scenes() {
        for quick in [true, false] {
            let cs = configurations(quick, 2, &[1e-3, 2e-4]);
            let mut ids: Vec<&str> = cs.iter().map(|c| c.id.as_str()).collect();
            ids.sort_unstable();
            let n = ids.len();
            ids.dedup();
            assert_eq!(ids.len(), n, "ids are unique");
            assert_eq!(
                cs.iter().filter(|c| c.reference).count(),
                2,
                "one reference per phantom scene"
            );
            for c in &cs {
                let text = toml::to_string(&c.scene).unwrap();
                let s = Scene::from_str_at(&text, Path::new(&c.id)).unwrap();
                assert_eq!(s, c.scene, "{}", c.id);
                s.prepare(&text, Path::new(&c.id))
                    .unwrap_or_else(|e| panic!("{}: {e}", c.id));
            }
        }
    }

    #[test]
    fn the_block_constants_are_the_benchmark() {
        assert!((block_exact_force() - 31.6535).abs() < 1e-4);
    }

    #[test]
    fn the_front_keeps_the_non_dominated_points() {
        let pts = [(1.0, 5.0), (2.0, 6.0), (3.0, 1.0), (0.5, 9.0), (4.0, 1.0)];
        let f = front(&pts, |p| p.0, |p| p.1);
        assert_eq!(f, vec![3, 0, 2]);
    }
}
