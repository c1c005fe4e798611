//! The unloading study of docs/unload.md: round trips of the quarter phantom (solve gravity
//! forward, unload that shape with the same loads, compare with the phantom) with the inverse
//! formulation and the fixed point, prone and supine, at several levels and load ratios
//! `rho g L / mu` (`L` = 0.12 m, the phantom's depth from the chest wall; `mu = 2 c1`), varied by
//! the density.
//!
//! `cargo run --release -p mamma-unload --example round_trips -- LEVEL... [--sweep RATIO,...]
//! [--plain] [--inverse-only]` prints one markdown row per case and method (prone and supine at
//! each level: at the default density 1000 kg/m^3, then at each ratio of the sweep; `--plain` adds
//! the unaccelerated fixed point to the sweep, `--inverse-only` leaves the fixed point out,
//! `--fixed-point-only` the inverse formulation); `-- LEVEL... --timing` times one forward solve
//! and one inverse unloading of the prone phantom, alternately, `TIMING_REPEATS` times each, and
//! prints the fastest of each and their ratio.
use mamma_hermite::{ElementKind, Mesh, PhantomPart, PhantomSpec, VolumeQuadrature};
use mamma_mechanics::Solver;
use mamma_unload::{
    Acceleration, FixedPoint, InverseSolver, LoadedBody, UnloadFailure, Unloaded,
    compare_geometries,
};
use std::time::Instant;

const C1: f64 = 426.0;
const G: f64 = 9.81;
/// Depth of the phantom from the chest wall \[m\].
const DEPTH: f64 = 0.12;

#[path = "../tests/common/mod.rs"]
mod common;
use common::gravity_problem as problem;

fn row(
    case: &str,
    method: &str,
    original: &Mesh,
    forward_s: f64,
    out: Result<Unloaded, Box<UnloadFailure>>,
) {
    match out {
        Ok(un) => {
            let e = compare_geometries(
                original,
                original.geometry(),
                un.reference.geometry(),
                Some("skin"),
                &VolumeQuadrature::gauss(4).unwrap(),
            )
            .unwrap();
            let its = if un.report.forward_newton_iterations > 0 {
                format!(
                    "{} ({} forward Newton)",
                    un.report.iterations, un.report.forward_newton_iterations
                )
            } else {
                format!("{} ({} steps)", un.report.iterations, un.report.load_steps)
            };
            println!(
                "| {case} | {method} | {its} | {:.2} | {:.1} | {:.1e} | {:.1e} | {:.1e} |",
                un.report.wall_time_s,
                un.report.wall_time_s / forward_s,
                e.max_node_distance,
                e.skin_rms.unwrap(),
                e.relative_volume_change()
            );
        }
        Err(f) => println!(
            "| {case} | {method} | failed after {} ({:.2} s): {} | | | | | |",
            f.report.iterations, f.report.wall_time_s, f.error
        ),
    }
}

/// Which methods a run compares.
#[derive(Clone, Copy)]
struct Methods {
    inverse: bool,
    fixed_point: bool,
    plain: bool,
}

fn run_case(level: usize, g: f64, ratio: Option<f64>, methods: Methods) {
    let density = ratio.map_or(1000.0, |r| r * 2.0 * C1 / (G * DEPTH));
    let ratio = density * G * DEPTH / (2.0 * C1);
    let name = if g > 0.0 { "prone" } else { "supine" };
    let original = PhantomSpec::level(PhantomPart::Quarter, level)
        .build(ElementKind::Hermite)
        .unwrap();
    let fwd = problem(original.clone(), g, density);
    let t = Instant::now();
    let sol = match Solver::new(&fwd, vec![]).unwrap().solve(&mut |_| {}) {
        Ok(s) => s,
        Err(f) => {
            println!(
                "| L{level} {name} {ratio:.2} | forward | failed: {} |",
                f.error
            );
            return;
        }
    };
    let forward_s = t.elapsed().as_secs_f64();
    let case = format!("L{level} {name} {ratio:.2}");
    println!(
        "| {case} | forward | {} ({} steps) | {forward_s:.2} | 1 | | | |",
        sol.report.newton_iterations,
        sol.report.steps.len()
    );
    let loaded = original.with_geometry(sol.state.geometry(&fwd)).unwrap();
    let body = LoadedBody::new(problem(loaded, g, density)).unwrap();
    if methods.inverse {
        match InverseSolver::new(&body).and_then(|mut s| Ok(s.unload())) {
            Ok(out) => row(&case, "inverse", &original, forward_s, out),
            Err(e) => println!("| {case} | inverse | setup failed: {e} |"),
        }
    }
    if !methods.fixed_point {
        return;
    }
    let anderson = FixedPoint::default().unload(&body);
    row(
        &case,
        "fixed point (Anderson 5)",
        &original,
        forward_s,
        anderson,
    );
    if methods.plain {
        let p = FixedPoint::default()
            .acceleration(Acceleration::None)
            .unload(&body);
        row(&case, "fixed point (plain)", &original, forward_s, p);
    }
}

/// Repetitions of each timed solve (the fastest counts: the machine is shared).
const TIMING_REPEATS: usize = 3;

fn time_case(level: usize) {
    let original = PhantomSpec::level(PhantomPart::Quarter, level)
        .build(ElementKind::Hermite)
        .unwrap();
    let fwd = problem(original.clone(), G, 1000.0);
    let (mut t_fwd, mut t_inv) = (f64::INFINITY, f64::INFINITY);
    let mut loaded = None;
    let mut its = (0, 0);
    let (mut error, mut free, mut split) = (None, 0, (0.0, 0.0));
    for _ in 0..TIMING_REPEATS {
        let t = Instant::now();
        let sol = Solver::new(&fwd, vec![])
            .unwrap()
            .solve(&mut |_| {})
            .unwrap();
        t_fwd = t_fwd.min(t.elapsed().as_secs_f64());
        its.0 = sol.report.newton_iterations;
        let mesh =
            loaded.get_or_insert_with(|| original.with_geometry(sol.state.geometry(&fwd)).unwrap());
        let body = LoadedBody::new(problem(mesh.clone(), G, 1000.0)).unwrap();
        let t = Instant::now();
        let un = InverseSolver::new(&body).unwrap().unload().unwrap();
        t_inv = t_inv.min(t.elapsed().as_secs_f64());
        its.1 = un.report.iterations;
        error = compare_geometries(
            &original,
            original.geometry(),
            un.reference.geometry(),
            Some("skin"),
            &VolumeQuadrature::gauss(4).unwrap(),
        )
        .ok();
        free = un.report.free_unknowns;
        split = (un.report.assembly_time_s, un.report.solve_time_s);
    }
    let e = error.expect("compared");
    println!(
        "| {level} | {} | {free} | {t_fwd:.2} ({} its) | {t_inv:.2} ({} its) | {:.2} / {:.2} | {:.2} | {:.1e} | {:.1e} | {:.1e} |",
        fwd.mesh.n_elements(),
        its.0,
        its.1,
        split.0,
        split.1,
        t_inv / t_fwd,
        e.max_node_distance,
        e.skin_rms.unwrap(),
        e.relative_volume_change()
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let at = args.iter().position(|a| a == "--sweep");
    let sweep: Vec<f64> = at
        .and_then(|i| args.get(i + 1))
        .map(|r| r.split(',').filter_map(|v| v.parse().ok()).collect())
        .unwrap_or_default();
    let has = |flag: &str| args.iter().any(|a| a == flag);
    let methods = Methods {
        inverse: !has("--fixed-point-only"),
        fixed_point: !has("--inverse-only"),
        plain: has("--plain"),
    };
    let levels: Vec<usize> = args
        .iter()
        .enumerate()
        .filter(|(i, _)| at.is_none_or(|s| *i != s + 1))
        .filter_map(|(_, a)| a.parse().ok())
        .collect();
    if args.iter().any(|a| a == "--timing") {
        println!(
            "| level | elements | free unknowns | forward [s] | inverse [s] | inverse assembly / LU [s] | inverse / forward | max node distance [m] | skin RMS [m] | V/V0 - 1 |"
        );
        println!("|---|---|---|---|---|---|---|---|---|---|");
        for &level in &levels {
            time_case(level);
        }
        return;
    }
    println!(
        "| case (level, position, rho g L / mu) | method | iterations | time [s] | / forward | max node distance [m] | skin RMS [m] | V/V0 - 1 |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for &level in &levels {
        for g in [G, -G] {
            run_case(
                level,
                g,
                None,
                Methods {
                    plain: false,
                    ..methods
                },
            );
        }
    }
    for &level in &levels {
        for &ratio in &sweep {
            for g in [G, -G] {
                run_case(level, g, Some(ratio), methods);
            }
        }
    }
}
