//! Whole-program profile of one scene solve, stage by stage: what `mamma run` does (parse,
//! mesh, contributions, `Solver::solve`, summary) with the solver's [`StageStatistics`] printed as
//! one JSON object on stdout, for `docs/performance.md`'s before/after tables.
//!
//! ```text
//! cargo build --release -p mamma-benches --example stages
//! target/release/examples/stages examples/scenes/phantom-ml.toml --set mesh.level=2 \
//!     --set solver.load_steps=1 --state /tmp/ml-L2.json
//! target/release/examples/stages --compare /tmp/a.json /tmp/b.json
//! target/release/examples/stages --plot out.svg REFERENCE.json LABEL=RUN.json...
//! ```
//!
//! `--set TABLE.KEY=VALUE` overrides a scene field (TOML value syntax: numbers, `true`,
//! `"text"`); `--state FILE` writes the profile with the deformed skin sample and the tracked
//! points, which `--compare A B` reads to print the largest differences between two solves of
//! one scene: plate normal force (relative) and positions (skin sample and tracked points) \[m\].
//! Printed fields: free unknowns, steps, Newton iterations, cut-backs, factorisations, the stage
//! times \[s\], flops and entries of `L`, plate forces, peak resident memory \[bytes\].

use mamma_hermite::FaceQuadrature;
use mamma_mechanics::{Solver, StageStatistics, State};
use mamma_scene::Scene;
use mamma_workflow::summary::{add_solve_report, peak_memory_bytes, summarise};
use serde_json::{Value, json};
use std::path::PathBuf;

/// Skin sample points per face and direction (Gauss points of the face).
const SKIN_POINTS_PER_DIRECTION: usize = 3;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("--compare") {
        compare(&args[1], &args[2]);
        return;
    }
    if args.first().map(String::as_str) == Some("--plot") {
        plot(&args[1], &args[2], &args[3..]);
        return;
    }
    let (path, sets, state_out) = parse_args(&args);
    let text = scene_text(&path, &sets);
    let t0 = std::time::Instant::now();
    let scene = Scene::from_str_at(&text, &path).unwrap_or_else(|e| panic!("{e}"));
    let prepared = scene
        .prepare(&text, &path)
        .unwrap_or_else(|e| panic!("{e}"));
    let contributions = prepared
        .contributions(&text, &path)
        .unwrap_or_else(|e| panic!("{e}"));
    let t_setup = std::time::Instant::now();
    let mut solver = Solver::new(&prepared.problem, contributions).expect("solver");
    let solver_new_s = t_setup.elapsed().as_secs_f64();
    let sol = match solver.solve(&mut |_| {}) {
        Ok(s) => s,
        Err(f) => {
            println!(
                "{}",
                json!({"scene": path, "status": "failed", "error": f.error.to_string(),
                       "newton_iterations": f.report.newton_iterations})
            );
            std::process::exit(1);
        }
    };
    let mut summary = summarise(&prepared, &mut solver, &sol.state, &path).expect("summary");
    add_solve_report(&mut summary, &sol.report, sol.report.wall_time_s);
    let r = &sol.report;
    let out = json!({
        "scene": path,
        "overrides": sets,
        "free_unknowns": r.free_unknowns,
        "steps": r.steps.len(),
        "step_iterations": r.steps.iter().map(|s| (s.load_factor, s.iterations, s.augmentations)).collect::<Vec<_>>(),
        "step_unstable_directions": r.steps.iter().map(|s| s.unstable_directions).collect::<Vec<_>>(),
        "largest_step": r.largest_step,
        "newton_iterations": r.newton_iterations,
        "cutbacks": r.cutbacks,
        "reused_factorisations": r.reused_factorisations,
        "factor_entries": r.factor_entries,
        "matrix_entries": solver.assembler().matrix.nnz(),
        "solve_s": r.wall_time_s,
        "solver_new_s": solver_new_s,
        "program_s": t0.elapsed().as_secs_f64(),
        "stages": stage_json(&r.stages),
        "plates": summary.plates.iter().map(|p| json!({"name": p.name, "normal_force": p.normal_force})).collect::<Vec<_>>(),
        "points": summary.points.iter().map(|p| json!({"name": p.name, "deformed": p.deformed})).collect::<Vec<_>>(),
        "peak_memory_bytes": peak_memory_bytes(),
        "process_cpu_s": process_cpu_seconds(),
    });
    println!("{out}");
    if let Some(file) = state_out {
        let mut full = out.clone();
        full["skin"] = json!(skin_sample(&prepared.problem, &sol.state));
        full["iterations"] = json!(sol.report.iterations);
        std::fs::write(&file, full.to_string()).expect("write the state file");
    }
}

fn parse_args(args: &[String]) -> (PathBuf, Vec<String>, Option<PathBuf>) {
    let mut path = None;
    let mut sets = Vec::new();
    let mut state = None;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--set" => sets.push(it.next().expect("--set KEY=VALUE").clone()),
            "--state" => state = Some(PathBuf::from(it.next().expect("--state FILE"))),
            _ => path = Some(PathBuf::from(a)),
        }
    }
    (
        path.expect("usage: stages SCENE.toml [--set T.K=V]... [--state FILE]"),
        sets,
        state,
    )
}

/// The scene text with the `--set` overrides applied.
fn scene_text(path: &PathBuf, sets: &[String]) -> String {
    let text = std::fs::read_to_string(path).expect("read the scene");
    let mut doc: toml::Table = text.parse().expect("scene TOML");
    for s in sets {
        let (key, value) = s.split_once('=').expect("KEY=VALUE");
        let (table, field) = key.split_once('.').expect("TABLE.KEY");
        let v: toml::Table = format!("v = {value}").parse().unwrap_or_else(|e| {
            panic!("--set {s}: the value is not TOML (quote strings: --set 'solver.newton=\"full\"'): {e}")
        });
        let t = doc
            .entry(table)
            .or_insert(toml::Value::Table(Default::default()));
        t.as_table_mut()
            .expect("a table")
            .insert(field.into(), v["v"].clone());
    }
    toml::to_string(&doc).expect("scene to TOML")
}

fn stage_json(s: &StageStatistics) -> Value {
    serde_json::to_value(s).expect("stage statistics to JSON")
}

/// User plus system CPU time of this process so far (`/proc/self/stat`, clock ticks of 10 ms)
/// \[s\]; the machine is shared, so CPU time is the steadier figure of a one-thread run.
fn process_cpu_seconds() -> Option<f64> {
    const TICKS_PER_SECOND: f64 = 100.0;
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let fields: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
    let ticks = |i: usize| fields.get(i)?.parse::<f64>().ok();
    Some((ticks(11)? + ticks(12)?) / TICKS_PER_SECOND)
}

/// Deformed positions at the Gauss points of every skin face \[m\].
fn skin_sample(problem: &mamma_mechanics::Problem, state: &State) -> Vec<[f64; 3]> {
    let mesh = &problem.mesh;
    let Ok(faces) = mesh.face_set("skin") else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for bf in faces {
        let fq = FaceQuadrature::gauss(bf.face, SKIN_POINTS_PER_DIRECTION).expect("face rule");
        for st in &fq.face_points {
            let x = state.deformed_point(problem, bf.element, bf.face.xi(*st));
            out.push([x.x, x.y, x.z]);
        }
    }
    out
}

/// Largest differences between two `--state` files of one scene.
fn compare(a: &str, b: &str) {
    let read = |f: &str| -> Value {
        serde_json::from_str(&std::fs::read_to_string(f).expect("read")).expect("JSON")
    };
    let (a, b) = (read(a), read(b));
    let force = |v: &Value| v["plates"][0]["normal_force"].as_f64().unwrap_or(f64::NAN);
    let points = |v: &Value, key: &str| -> Vec<[f64; 3]> {
        v[key]
            .as_array()
            .map(|l| {
                l.iter()
                    .map(|p| {
                        let p = if key == "points" { &p["deformed"] } else { p };
                        std::array::from_fn(|c| p[c].as_f64().unwrap_or(f64::NAN))
                    })
                    .collect()
            })
            .unwrap_or_default()
    };
    let max_distance = |key: &str| {
        points(&a, key)
            .iter()
            .zip(points(&b, key))
            .map(|(p, q)| (0..3).map(|c| (p[c] - q[c]).powi(2)).sum::<f64>().sqrt())
            .fold(0.0, f64::max)
    };
    let (fa, fb) = (force(&a), force(&b));
    println!(
        "{}",
        json!({
            "force_a": fa, "force_b": fb,
            "force_relative_difference": (fb - fa).abs() / fa.abs(),
            "points_max_distance_m": max_distance("points"),
            "skin_max_distance_m": max_distance("skin"),
            "skin_points": points(&a, "skin").len(),
        })
    );
}

/// The P2-P1 Taylor-Hood reference solves of issue 17 (measured on this machine, 2 threads,
/// wall time): `(label, time [s], plate-force error [relative])`.
const P2P1_REFERENCE: [(&str, f64, f64); 3] = [
    ("P2-P1 ML h=15mm", 3.5, 7e-4),
    ("P2-P1 ML h=10mm", 12.0, 3e-4),
    ("P2-P1 CC h=10mm", 19.0, 1e-4),
];

/// A log-log SVG of CPU time against the plate-force error and the largest tracked-point error,
/// both relative to `reference` (the finest solve of the scene), one labelled marker per run.
fn plot(out: &str, reference: &str, runs: &[String]) {
    let read = |f: &str| -> Value {
        serde_json::from_str(&std::fs::read_to_string(f).expect("read")).expect("JSON")
    };
    let refs: Vec<Value> = reference.split(',').map(read).collect();
    let mut pts: Vec<(String, f64, f64, f64)> = Vec::new();
    for r in runs {
        let (label, file) = r.split_once('=').expect("LABEL=FILE");
        let v = read(file);
        let rf = refs
            .iter()
            .find(|x| x["plates"][0]["name"] == v["plates"][0]["name"])
            .expect("a reference of the same plate");
        let f = |x: &Value| x["plates"][0]["normal_force"].as_f64().unwrap_or(f64::NAN);
        let force_err = ((f(&v) - f(rf)) / f(rf)).abs();
        let point_err = v["points"]
            .as_array()
            .into_iter()
            .flatten()
            .zip(rf["points"].as_array().into_iter().flatten())
            .map(|(p, q)| {
                (0..3)
                    .map(|c| {
                        (p["deformed"][c].as_f64().unwrap_or(0.0)
                            - q["deformed"][c].as_f64().unwrap_or(0.0))
                        .powi(2)
                    })
                    .sum::<f64>()
                    .sqrt()
            })
            .fold(0.0, f64::max);
        let cpu = v["process_cpu_s"].as_f64().unwrap_or(f64::NAN);
        pts.push((label.to_string(), cpu, force_err, point_err * 1e3));
    }
    let mut svg = String::from(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"960\" height=\"420\" font-family=\"sans-serif\" font-size=\"11\">\n",
    );
    let force: Vec<(String, f64, f64)> = pts
        .iter()
        .map(|p| (p.0.clone(), p.1, p.2))
        .chain(P2P1_REFERENCE.iter().map(|r| (r.0.to_string(), r.1, r.2)))
        .collect();
    let points: Vec<(String, f64, f64)> = pts.iter().map(|p| (p.0.clone(), p.1, p.3)).collect();
    panel(
        &mut svg,
        0.0,
        "plate-force error vs finest level",
        "relative force error",
        &force,
    );
    panel(
        &mut svg,
        480.0,
        "tracked-point error vs finest level",
        "largest point error [mm]",
        &points,
    );
    svg.push_str("</svg>\n");
    std::fs::write(out, svg).expect("write the SVG");
}

/// One log-log panel at horizontal offset `x0`: axes with decade ticks, one marker and label
/// per point (`after` runs filled, `before` runs open, P2-P1 squares).
fn panel(svg: &mut String, x0: f64, title: &str, ylabel: &str, pts: &[(String, f64, f64)]) {
    use std::fmt::Write;
    let (w, h, left, top) = (400.0, 320.0, x0 + 60.0, 40.0);
    let finite: Vec<&(String, f64, f64)> = pts
        .iter()
        .filter(|p| p.1 > 0.0 && p.2 > 0.0 && p.1.is_finite() && p.2.is_finite())
        .collect();
    let decade = |v: f64, up: bool| {
        if up {
            v.log10().ceil()
        } else {
            v.log10().floor()
        }
    };
    let (tx0, tx1) = (
        decade(
            finite.iter().map(|p| p.1).fold(f64::INFINITY, f64::min),
            false,
        ),
        decade(finite.iter().map(|p| p.1).fold(0.0, f64::max), true),
    );
    let (ty0, ty1) = (
        decade(
            finite.iter().map(|p| p.2).fold(f64::INFINITY, f64::min),
            false,
        ),
        decade(finite.iter().map(|p| p.2).fold(0.0, f64::max), true),
    );
    let sx = |t: f64| left + (t.log10() - tx0) / (tx1 - tx0).max(1.0) * w;
    let sy = |e: f64| top + h - (e.log10() - ty0) / (ty1 - ty0).max(1.0) * h;
    let _ = writeln!(
        svg,
        "<text x=\"{}\" y=\"20\" font-size=\"13\">{title}</text>",
        left
    );
    let _ = writeln!(
        svg,
        "<rect x=\"{left}\" y=\"{top}\" width=\"{w}\" height=\"{h}\" fill=\"none\" stroke=\"black\"/>"
    );
    for d in (tx0 as i32)..=(tx1 as i32) {
        let x = sx(10f64.powi(d));
        grid_line(svg, [x, top, x, top + h], [x, top + h + 14.0], "middle", d);
    }
    for d in (ty0 as i32)..=(ty1 as i32) {
        let y = sy(10f64.powi(d));
        grid_line(svg, [left, y, left + w, y], [left - 4.0, y + 4.0], "end", d);
    }
    let _ = writeln!(
        svg,
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">CPU time of the solve [s] (P2-P1: wall time)</text>",
        left + w / 2.0,
        top + h + 32.0
    );
    let _ = writeln!(
        svg,
        "<text x=\"{}\" y=\"{}\" transform=\"rotate(-90 {} {})\" text-anchor=\"middle\">{ylabel}</text>",
        x0 + 14.0,
        top + h / 2.0,
        x0 + 14.0,
        top + h / 2.0
    );
    for p in finite {
        let (x, y) = (sx(p.1), sy(p.2));
        let shape = if p.0.starts_with("P2-P1") {
            format!(
                "<rect x=\"{}\" y=\"{}\" width=\"8\" height=\"8\" fill=\"#2a7\"/>",
                x - 4.0,
                y - 4.0
            )
        } else if p.0.starts_with("after") {
            format!("<circle cx=\"{x}\" cy=\"{y}\" r=\"4\" fill=\"#c33\"/>")
        } else {
            format!(
                "<circle cx=\"{x}\" cy=\"{y}\" r=\"4\" fill=\"none\" stroke=\"#36c\" stroke-width=\"1.5\"/>"
            )
        };
        let _ = writeln!(
            svg,
            "{shape}<text x=\"{}\" y=\"{}\">{}</text>",
            x + 6.0,
            y - 4.0,
            p.0
        );
    }
}

/// A grid line of a decade `10^d` with its label at `at`.
fn grid_line(svg: &mut String, line: [f64; 4], at: [f64; 2], anchor: &str, d: i32) {
    use std::fmt::Write;
    let [x1, y1, x2, y2] = line;
    let _ = writeln!(
        svg,
        "<line x1=\"{x1}\" y1=\"{y1}\" x2=\"{x2}\" y2=\"{y2}\" stroke=\"#ddd\"/><text x=\"{}\" y=\"{}\" text-anchor=\"{anchor}\">1e{d}</text>",
        at[0], at[1]
    );
}
