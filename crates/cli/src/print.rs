//! What the commands print: the end-of-run tables of `mamma run`, the demo's line, JSON.

use mamma_workflow::Summary;
use mamma_workflow::accuracy::AccuracyReport;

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
            std::process::exit($crate::exit::IO_ERROR);
        }
    }};
}
pub(crate) use say;

/// A text table: a header row and rows of cells, printed with aligned columns.
pub struct Table {
    rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with these column headings.
    pub fn new(header: &[&str]) -> Self {
        Self {
            rows: vec![header.iter().map(|h| h.to_string()).collect()],
        }
    }

    /// Add a row.
    pub fn row(&mut self, cells: Vec<String>) {
        self.rows.push(cells);
    }

    /// The lines, columns padded to their widest cell and separated by two spaces.
    pub fn lines(&self) -> Vec<String> {
        let n = self.rows.iter().map(|r| r.len()).max().unwrap_or(0);
        let width: Vec<usize> = (0..n)
            .map(|c| {
                let cell = |r: &Vec<String>| r.get(c).map_or(0, |s| s.chars().count());
                self.rows.iter().map(cell).max().unwrap_or(0)
            })
            .collect();
        self.rows
            .iter()
            .map(|r| {
                let cells: Vec<String> = r
                    .iter()
                    .zip(&width)
                    .map(|(s, w)| format!("{s:<w$}"))
                    .collect();
                format!("  {}", cells.join("  ").trim_end())
            })
            .collect()
    }

    /// Print the lines.
    pub fn print(&self) {
        for l in self.lines() {
            say!("{l}");
        }
    }
}

fn mm(v: &[f64; 3]) -> String {
    format!("({:.3}, {:.3}, {:.3})", v[0] * 1e3, v[1] * 1e3, v[2] * 1e3)
}

/// The run table: status, load steps, Newton iterations, cut-backs, time, dofs, V/V0.
fn run_table(s: &Summary) -> Table {
    let mut t = Table::new(&[
        "status",
        "load steps",
        "iterations",
        "cut-backs",
        "time [s]",
        "dofs",
        "V/V0",
    ]);
    t.row(vec![
        s.status.name().into(),
        s.load_steps.to_string(),
        s.newton_iterations.to_string(),
        s.cutbacks.to_string(),
        format!("{:.2}", s.wall_time_s),
        s.dofs.to_string(),
        format!("{:.9}", s.volume_ratio),
    ]);
    t
}

/// The forces: every plate's normal force and penetration, every reaction.
fn force_table(s: &Summary) -> Table {
    let mut t = Table::new(&["force", "on", "[N]", "max penetration [m]"]);
    for p in &s.plates {
        let met = if p.tolerance_met {
            ""
        } else {
            " (tolerance not met)"
        };
        t.row(vec![
            "plate".into(),
            p.name.clone(),
            format!("{:.6} (normal)", p.normal_force),
            format!("{:.3e}{met}", p.max_penetration),
        ]);
    }
    for r in &s.reactions {
        let f = r.force;
        t.row(vec![
            format!("reaction ({})", r.kind.name()),
            r.faces.clone(),
            format!("[{:.6}, {:.6}, {:.6}]", f[0], f[1], f[2]),
            String::new(),
        ]);
    }
    t
}

/// The tracked points, in mm.
fn point_table(s: &Summary) -> Table {
    let mut t = Table::new(&["point", "material [mm]", "deformed [mm]"]);
    for p in &s.points {
        let d = p.deformed.map_or("outside the body".into(), |d| mm(&d));
        t.row(vec![p.name.clone(), mm(&p.material), d]);
    }
    t
}

/// The accuracy mode's line.
fn accuracy_line(a: &AccuracyReport) -> String {
    let est = a
        .estimated_error
        .map_or("n/a".to_string(), |e| format!("{:.4} mm", e * 1e3));
    format!(
        "  accuracy: {} = {} chosen ({} levels, {:.1} s in all): estimated error {est}, target {:.4} mm{}",
        a.parameter.name(),
        a.chosen_level,
        a.levels.len(),
        a.total_wall_time_s,
        a.target * 1e3,
        if a.met { "" } else { " (NOT met)" }
    )
}

/// The end of `mamma run`: the tables on stdout, the warnings on stderr.
pub fn run_summary(scene: &str, s: &Summary, out: &str) {
    say!("{scene}:");
    run_table(s).print();
    if !s.plates.is_empty() || !s.reactions.is_empty() {
        force_table(s).print();
    }
    if !s.points.is_empty() {
        point_table(s).print();
    }
    if let Some(a) = &s.accuracy {
        say!("{}", accuracy_line(a));
        if !a.met {
            eprintln!(
                "mamma: warning: the accuracy target {:.4} mm is not met at the highest level tried ({} = {}); raise [accuracy] max_level",
                a.target * 1e3,
                a.parameter.name(),
                a.chosen_level
            );
        }
    }
    warnings(None, &s.warnings);
    say!("results in {out}");
}

/// Warnings on stderr, each after `mamma: warning: ` and the state's name when given (the demo's
/// states: `ml: ...`).
pub fn warnings(state: Option<&str>, warnings: &[mamma_workflow::summary::Warning]) {
    let prefix = state.map_or(String::new(), |name| format!("{name}: "));
    for w in warnings {
        eprintln!("mamma: warning: {prefix}{w}");
    }
}

/// A value as pretty JSON on stdout.
pub fn json<T: serde::Serialize>(value: &T) {
    say!(
        "{}",
        serde_json::to_string_pretty(value).unwrap_or_default()
    );
}

/// `mamma unload`: one line with the method and its figures, and the output directory.
pub fn unload_summary(s: &mamma_workflow::unload::UnloadSummary, out: &str) {
    let mm = |v: Option<f64>| v.map_or("-".into(), |d| format!("{:.3e}", d * 1e3));
    say!(
        "mamma unload: {} ({}), {} iterations, residual {:.3e} {}, forward check: max node distance {} mm ({} mm at sample points), V/V_imaged - 1 = {:.3e}, {:.2} s + {:.2} s",
        s.status.name(),
        s.method,
        s.iterations,
        s.residual,
        s.residual_unit.symbol(),
        mm(s.geometry_error_m),
        mm(s.geometry_error_points_m),
        s.volume_change.unwrap_or(f64::NAN),
        s.unload_time_s,
        s.forward_time_s
    );
    say!("reference mesh: {out}/reference.mesh.json");
}

/// `mamma fit`: the iterations and the Jacobian of the fitted mesh.
pub fn fit_summary(s: &mamma_workflow::fit::FitSummary) {
    let mut t = Table::new(&["iteration", "RMS [mm]", "max [mm]", "used", "rejected"]);
    for it in &s.iterations {
        t.row(vec![
            it.iteration.to_string(),
            format!("{:.4}", it.rms * 1e3),
            format!("{:.4}", it.max * 1e3),
            it.used.to_string(),
            it.rejected.to_string(),
        ]);
    }
    for line in t.lines() {
        say!("{line}");
    }
    say!(
        "mamma fit: {} points, {} elements, stop {:?}, min det J {:.3e}, min scaled Jacobian {:.3}, {:.2} s",
        s.n_points,
        s.elements,
        s.stop,
        s.min_det_j,
        s.min_scaled_jacobian,
        s.time_s
    );
    let files: Vec<String> = s
        .mesh_files
        .iter()
        .map(|p| p.display().to_string())
        .collect();
    say!(
        "wrote {} (report {}, picture {})",
        files.join(" and "),
        s.report.display(),
        s.picture.display()
    );
}
