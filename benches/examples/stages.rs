//! Whole-program profile of one scene solve, stage by stage: what `mamma run` does (parse,
//! mesh, contributions, `Solver::solve`, summary) with the solver's [`StageStatistics`] printed as
//! one JSON object on stdout, for `docs/performance.md`'s before/after tables.
//!
//! ```text
//! cargo build --release -p mamma-benches --example stages
//! target/release/examples/stages examples/scenes/phantom-ml.toml --set mesh.level=2 \
//!     --set solver.load_steps=1 --state /tmp/ml-L2.json
//! target/release/examples/stages --compare /tmp/a.json /tmp/b.json
//! ```
//!
//! `--set TABLE.KEY=VALUE` overrides a scene field (TOML value syntax: numbers, `true`,
//! `"text"`); `--state FILE` writes the profile with the deformed skin sample and the tracked
//! points, which `--compare A B` reads to print the largest differences between two solves of
//! one scene: plate normal force (relative) and positions (skin sample and tracked points) \[m\].
//! Printed fields: free unknowns, steps, Newton iterations, cut-backs, factorisations, the stage
//! times \[s\], flops and entries of `L`, plate forces, peak resident memory \[bytes\].

use mamma_cli::run::{add_solve_report, peak_memory_bytes, summarise};
use mamma_cli::scene::Scene;
use mamma_hermite::FaceQuadrature;
use mamma_mechanics::{Solver, StageStatistics, State};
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
        let v: toml::Table = format!("v = {value}").parse().expect("a TOML value");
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
