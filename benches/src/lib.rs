//! Shared fixtures of mamma's criterion benchmarks (the benchmarks themselves live in
//! `benches/benches/*.rs`; run them with `cargo bench -p mamma-benches`).
//!
//! Nothing here depends on criterion (a dev-dependency): the common measurement settings,
//! representative inputs for the per-point kernels, and the problems and states of the
//! per-layer benchmarks (the quarter phantom under gravity, smooth prone-like states, solved
//! compression states with an on-disk cache of their geometry). See `docs/performance.md` for the measured
//! figures.

use mamma_hermite::{ElementKind, PhantomPart, PhantomSpec};
use mamma_material::NeoHookean;
use mamma_mechanics::dofs::{CONSTRAINED, DofLayout, PressureLayout};
use mamma_mechanics::linsolve::SymmetricMatrix;
use mamma_mechanics::{
    BoundaryCondition, Contribution, Gravity, Incompressibility, Problem, SolverSettings, State,
};
use mamma_scene::{Prepared, Preset, Scene};
use nalgebra::{Matrix3, Vector3};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Measurement time per benchmark: short, so that `cargo bench` on the whole set stays within a
/// few minutes on the 2-core development machines. Criterion reports medians over the samples.
pub const MEASUREMENT_TIME: Duration = Duration::from_secs(2);

/// Warm-up time per benchmark.
pub const WARM_UP_TIME: Duration = Duration::from_millis(500);

/// Samples per benchmark.
pub const SAMPLE_SIZE: usize = 30;

/// Samples of the slow benchmarks (tens of milliseconds to seconds per iteration; criterion's
/// minimum), measured with flat sampling.
pub const SLOW_SAMPLE_SIZE: usize = 10;

/// A reference point inside the element, away from nodes and faces (no special values).
pub const XI: [f64; 3] = [0.31, 0.57, 0.83];

/// Semi-axes `[a, b, c]` of the default phantom \[m\] (the demo's).
pub const SEMI_AXES: [f64; 3] = [0.040, 0.120, 0.080];

/// The quarter-phantom mesh levels of the per-layer benchmarks (102, 816, 2754 elements).
pub const LEVELS: [usize; 3] = [1, 2, 3];

/// A deformation gradient typical of a Gauss point of a mammographic compression: 37.5 %
/// compression along `z` (stretch 0.625), the incompressible lateral expansion
/// `1 / sqrt(0.625)` in `x` and `y`, some shear (0.08 `xz`, 0.05 `yz`, 0.03 `xy`) and a volume
/// change of 0.2 % (a nearly incompressible penalty state).
pub fn compression_gradient() -> Matrix3<f64> {
    let lat = 1.0 / 0.625f64.sqrt();
    let f = Matrix3::new(lat, 0.03, 0.08, 0.0, lat, 0.05, 0.0, 0.0, 0.625);
    let s = (1.002 / f.determinant()).cbrt();
    f * s
}

/// The prone phantom of `crates/mechanics/tests/phantom_gravity.rs`: quarter phantom at `level`
/// (`kind` elements), neo-Hookean `c1 = 426 Pa`, mixed u-p, chest wall fixed, symmetry planes
/// `x = 0` and `z = 0`, gravity `9.81 m/s^2` along `+y` at `1000 kg/m^3`. Default solver
/// settings (threads 0 = the ambient rayon pool).
pub fn gravity_problem(level: usize, kind: ElementKind) -> Problem {
    let mesh = PhantomSpec::level(PhantomPart::Quarter, level)
        .build(kind)
        .expect("phantom mesh");
    let bcs = vec![
        BoundaryCondition::Fixed {
            faces: "chest_wall".into(),
        },
        BoundaryCondition::Symmetry {
            faces: "symmetry_x".into(),
            component: None,
        },
        BoundaryCondition::Symmetry {
            faces: "symmetry_z".into(),
            component: None,
        },
    ];
    Problem::new(
        mesh,
        Box::new(NeoHookean::new(426.0).expect("law")),
        Incompressibility::Mixed,
        bcs,
        Some(Gravity {
            density: 1000.0,
            acceleration: [0.0, 9.81, 0.0],
        }),
        vec![],
        SolverSettings::default(),
    )
    .expect("gravity problem")
}

/// A smooth prone-like state of a phantom problem, as an unknown vector `z = [u; p]`: the exact
/// (element-accurate) interpolation of
///
/// ```text
/// u = eta(y) (-0.11 x, 0.0186 m, -0.10 z),   eta = (y / b) (2 - y / b),
/// p = 500 Pa (1 - y / b)    (nodal pressures; the element pressure at the centroid for trilinear)
/// ```
///
/// It satisfies the chest-wall (`u = 0` with its in-face derivatives at `y = 0`) and symmetry
/// conditions and is close to the converged level-1 prone state (nipple sag 18.6 mm, lateral
/// contraction about 1 mm). The element kernels do the same arithmetic for any state, so the
/// timings do not depend on it (`docs/performance.md` checks this against the converged state).
pub fn prone_like_unknowns(problem: &Problem, layout: &DofLayout) -> Vec<f64> {
    let mesh = &problem.mesh;
    let b = SEMI_AXES[1];
    let x = mamma_tracking::synthetic::mapped_field(mesh, |p| {
        let yb = p[1] * (1.0 / b);
        let eta = yb * (yb * -1.0 + 2.0);
        [
            p[0] + p[0] * eta * -0.11,
            p[1] + eta * 0.0186,
            p[2] + p[2] * eta * -0.10,
        ]
    });
    let mut z = vec![0.0; layout.n_total()];
    for (g, (xg, x0)) in x.iter().zip(mesh.geometry()).enumerate() {
        let u = xg - x0;
        for c in 0..3 {
            z[3 * g + c] = u[c];
        }
    }
    let pressure = |y: f64| 500.0 * (1.0 - y / b);
    match layout.pressure {
        PressureLayout::None => {}
        PressureLayout::Nodal => {
            for (n, pos) in mesh.node_positions().iter().enumerate() {
                z[layout.n_u + n] = pressure(pos.y);
            }
        }
        PressureLayout::PerElement => {
            for e in 0..mesh.n_elements() {
                z[layout.n_u + e] = pressure(mesh.point(e, [0.5; 3]).y);
            }
        }
    }
    // constrained unknowns keep their prescribed value (zero here)
    for (&k, &v) in &layout.prescribed {
        z[k] = v;
    }
    z
}

/// The pivot signs the solver gives the LDLT (+1 displacement, -1 pressure; `None` without a
/// pressure field), as in `Solver::factor_and_solve`.
pub fn pivot_signs(layout: &DofLayout) -> Option<Vec<i8>> {
    if layout.pressure == PressureLayout::None {
        return None;
    }
    let mut s = vec![1i8; layout.n_free];
    for (k, &f) in layout.free_index.iter().enumerate() {
        if f != CONSTRAINED && k >= layout.n_u {
            s[f as usize] = -1;
        }
    }
    Some(s)
}

/// `z + alpha dz` on the free unknowns (`dz` over the free unknowns), as the Newton update does.
pub fn apply_update(layout: &DofLayout, z: &[f64], dz_free: &[f64], alpha: f64) -> Vec<f64> {
    let mut out = z.to_vec();
    for (k, &f) in layout.free_index.iter().enumerate() {
        if f != CONSTRAINED {
            out[k] += alpha * dz_free[f as usize];
        }
    }
    out
}

/// Whether the optional heavy benchmarks run (`MAMMA_BENCH_HEAVY=1`: the level-3 Newton
/// iteration and parallel factorisation, each about 1.5 minutes).
pub fn heavy() -> bool {
    std::env::var("MAMMA_BENCH_HEAVY").is_ok_and(|v| v == "1")
}

/// Whether the level-2 whole solves run (`MAMMA_BENCH_LEVEL2=1`: one to two minutes per solve,
/// ten samples each).
pub fn level2_solves() -> bool {
    std::env::var("MAMMA_BENCH_LEVEL2").is_ok_and(|v| v == "1")
}

/// A rayon pool of `n` threads.
pub fn pool(n: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .expect("thread pool")
}

/// A demonstration scene (`mamma_scene::Preset::phantom`: `ml`, `cc`, `prone`, `supine`) of the
/// default phantom at `level`, prepared (mesh and problem built), with the TOML text and the
/// pseudo path that `Prepared::contributions` wants.
pub fn demo_prepared(kind: &str, level: usize) -> (Prepared, String, PathBuf) {
    let preset = match kind {
        "ml" => Preset::PhantomMl,
        "cc" => Preset::PhantomCc,
        "prone" => Preset::PhantomProne,
        _ => Preset::PhantomSupine,
    };
    let scene = preset.phantom(SEMI_AXES, level);
    let text = toml::to_string(&scene).expect("scene to TOML");
    let path = PathBuf::from(format!("<built-in phantom-{kind}>"));
    let prepared = scene.prepare(&text, &path).expect("prepare the demo scene");
    (prepared, text, path)
}

/// The `block` example scene (`examples/scenes/block.toml`), prepared.
pub fn block_prepared() -> (Prepared, String, PathBuf) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/scenes/block.toml");
    let text = std::fs::read_to_string(&path).expect("read examples/scenes/block.toml");
    let scene = Scene::from_str_at(&text, &path).expect("parse block.toml");
    let prepared = scene.prepare(&text, &path).expect("prepare block.toml");
    (prepared, text, path)
}

/// The scene's contributions (a fresh contact set for scenes with plates).
pub fn contributions(prepared: &Prepared, text: &str, path: &Path) -> Vec<Box<dyn Contribution>> {
    prepared
        .contributions(text, path)
        .expect("scene contributions")
}

/// Directory of the solved-state cache: `target/mamma-bench-cache` (or under
/// `CARGO_TARGET_DIR`).
fn cache_dir() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../target"));
    target.join("mamma-bench-cache")
}

/// FNV-1a of a text: the cache key of a scene.
fn fnv1a(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The cache file of a demo scene's converged state (keyed by the scene's TOML text and the mamma
/// version).
fn cache_file(kind: &str, level: usize, text: &str) -> PathBuf {
    let key = format!(
        "{:016x}-{}",
        fnv1a(text),
        env!("CARGO_PKG_VERSION").replace('.', "_")
    );
    cache_dir().join(format!("{kind}-L{level}-{key}.json"))
}

/// Solve a prepared demo scene (ambient pool, parallel factorisation: this is setup, not a
/// measurement), store its state in the cache read by [`solved_state`], and return the solver
/// (whose contributions hold the converged contact multipliers) with the state.
pub fn solve_and_cache<'p>(
    prepared: &'p Prepared,
    text: &str,
    path: &Path,
    kind: &str,
    level: usize,
) -> (mamma_mechanics::Solver<'p>, State) {
    let c = contributions(prepared, text, path);
    let t = std::time::Instant::now();
    let mut solver = mamma_mechanics::Solver::new(&prepared.problem, c).expect("solver");
    let sol = solver
        .solve(&mut |_| {})
        .unwrap_or_else(|f| panic!("phantom-{kind} level {level}: {}", f.error));
    let file = cache_file(kind, level, text);
    eprintln!(
        "solved phantom-{kind} level {level} for the benchmarks in {:.1} s ({} Newton iterations); state cached in {}",
        t.elapsed().as_secs_f64(),
        sol.report.newton_iterations,
        file.display()
    );
    if std::fs::create_dir_all(cache_dir()).is_ok() {
        let tmp = file.with_extension("tmp");
        let json = serde_json::to_string(&sol.state).expect("state to JSON");
        if std::fs::write(&tmp, json).is_ok() {
            let _ = std::fs::rename(&tmp, &file);
        }
    }
    (solver, sol.state)
}

/// The demo scene `kind` at `level` prepared for the setup solves: parallel factorisation.
pub fn demo_prepared_for_setup(kind: &str, level: usize) -> (Prepared, String, PathBuf) {
    let (mut prepared, text, path) = demo_prepared(kind, level);
    prepared.problem.settings.parallel_factorization = mamma_mechanics::FactorParallelism::On;
    (prepared, text, path)
}

/// The converged state of a demo scene at `level`, from the cache in `target/mamma-bench-cache/`
/// (JSON, keyed by the scene's TOML text and the mamma version) or solved once and cached, so that
/// several benchmark binaries and repeated runs share one solve (a level-2 compression takes about
/// a minute). `MAMMA_BENCH_RESOLVE=1` ignores the cache.
pub fn solved_state(kind: &str, level: usize) -> State {
    let (prepared, text, path) = demo_prepared_for_setup(kind, level);
    let file = cache_file(kind, level, &text);
    let resolve = std::env::var("MAMMA_BENCH_RESOLVE").is_ok_and(|v| v == "1");
    if !resolve
        && let Ok(s) = std::fs::read_to_string(&file)
        && let Ok(state) = serde_json::from_str::<State>(&s)
        && state.load_factor == 1.0
    {
        return state;
    }
    solve_and_cache(&prepared, &text, &path, kind, level).1
}

/// Displacement and current geometry coefficients of a state (what a
/// [`mamma_mechanics::ContributionContext`] holds).
pub fn displacement_and_geometry(
    problem: &Problem,
    state: &State,
) -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
    (state.displacement.clone(), state.geometry(problem))
}

/// The solver's node-block elimination order with the geometric **nested dissection** of the
/// node graph (`ordering = "nested-dissection"`) instead of the default AMD, for
/// `benches/mechanics.rs` to measure what that ordering gains or loses on the same problem.
pub fn nested_dissection_ordering(problem: &Problem, layout: &DofLayout) -> Vec<usize> {
    mamma_mechanics::solver::node_block_ordering_with(
        problem,
        layout,
        mamma_mechanics::Ordering::NestedDissection,
    )
    .expect("nested-dissection ordering")
}

/// Size of the sparse `LDL^T` factor of `a` under `ordering` (the symbolic analysis that
/// `LdltSolver::analyse` does): `(stored entries of L, supernodes, flops)`, the flop count of
/// [`mamma_mechanics::linsolve::FactorStatistics`]. `supernodes` is 0 when faer chose the
/// simplicial factorisation.
pub fn factor_statistics(a: &SymmetricMatrix, ordering: &[usize]) -> (usize, usize, f64) {
    let s = mamma_mechanics::linsolve::symbolic_statistics(a, ordering).expect("symbolic analysis");
    (s.entries, s.supernodes, s.flops)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compression_gradient_is_as_documented() {
        let f = compression_gradient();
        assert!((f.determinant() - 1.002).abs() < 1e-12);
        assert!((f[(2, 2)] - 0.625).abs() < 1e-3);
    }

    #[test]
    fn prone_like_state_is_admissible_and_sags() {
        let p = gravity_problem(1, ElementKind::Hermite);
        let layout = DofLayout::new(&p).unwrap();
        let z = prone_like_unknowns(&p, &layout);
        for (&k, &v) in &layout.prescribed {
            assert_eq!(z[k], v);
        }
        let max_uy = (0..layout.n_u / 3)
            .filter(|&g| p.mesh.dofs()[g].order == 0)
            .map(|g| z[3 * g + 1])
            .fold(0.0, f64::max);
        assert!((max_uy - 0.0186).abs() < 1e-3, "{max_uy}");
    }
}

/// The problem `p` with the regions benchmark's three materials (`benches/benches/regions.rs`):
/// a gland ellipsoid (3.4x), a 1.5 mm skin layer (18x) and the demo's 5 mm tumour (5x),
/// neo-Hookean mixed, over the default material (`c1` = 426 Pa).
pub fn three_regions(p: Problem) -> Problem {
    const C1: f64 = 426.0;
    use mamma_hermite::Selector;
    use mamma_hermite::region::Shape;
    use mamma_material::MaterialSpec;
    use mamma_mechanics::MaterialRegions;
    let nh = |ratio: f64| MaterialSpec::NeoHookean { c1: ratio * C1 };
    let regions = MaterialRegions::new()
        .material("gland", nh(3.4), Incompressibility::Mixed)
        .material("skin", nh(18.0), Incompressibility::Mixed)
        .material("tumour", nh(5.0), Incompressibility::Mixed)
        .region(
            "gland",
            Selector::Within(Shape::Ellipsoid {
                centre: [0.0, 0.05, 0.0],
                semi_axes: [0.025, 0.04, 0.05],
            }),
            "gland",
        )
        .region(
            "skin",
            Selector::SkinLayer {
                faces: vec!["skin".into()],
                depth: 1.5e-3,
            },
            "skin",
        )
        .region(
            "tumour",
            Selector::Within(Shape::Sphere {
                centre: [0.012, 0.060, 0.025],
                radius: 2.5e-3,
            }),
            "tumour",
        );
    p.with_regions(regions).expect("regions")
}
