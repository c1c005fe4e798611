//! Bad input never panics: property-based fuzzing of the scene parser (`Scene::from_str_at`,
//! `Scene::prepare`, `Prepared::contributions`, `Solver::new`), the point-cloud readers
//! (`mamma_tracking::parse_csv`, `parse_xyz`, `parse_ply`) and the state loader
//! (`mamma_workflow::tools::load_state`).
//!
//! Inputs are random text and mutations of valid files (`examples/scenes/*.toml`, generated
//! point clouds, a solved `state.json`): deleted, duplicated and swapped lines, numbers replaced
//! by huge, negative, zero, NaN and infinite values, values of the wrong type, inserted keys,
//! flipped characters, truncation. Every input must give `Ok` or `Err`; a panic is caught with
//! `catch_unwind` and reported with the (shrunk) input.
//!
//! 256 cases per property by default (a few seconds in release mode); a longer run:
//!
//! ```text
//! PROPTEST_CASES=20000 cargo test --release -p mamma-workflow --test integration -- fuzz::
//! ```
//!
//! Scenes whose mesh would be large (more than [`MAX_ELEMENTS`] elements, estimated from the
//! `[mesh]` table before anything is built) are skipped, for speed: the library rejects meshes
//! above `mamma_hermite::MAX_ELEMENTS` (2e6 elements) before building them, but a mesh below that
//! limit can still take seconds to minutes to build and solve.

use mamma_hermite::{MeshSpec, PhantomPart};
use mamma_io::SavedState;
use mamma_mechanics::{Solver, SolverSettings};
use mamma_scene::Scene;
use mamma_workflow::tools::load_state;
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Largest mesh a fuzz case may build (for speed).
const MAX_ELEMENTS: u128 = 420;

fn config() -> ProptestConfig {
    // PROPTEST_CASES (default 256) is read by ProptestConfig::default(); no regression files
    // are written into the source tree
    ProptestConfig {
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// The properties that also solve: 64 cases unless PROPTEST_CASES is set (each case can take
/// up to a few tens of milliseconds).
fn solve_config() -> ProptestConfig {
    let mut c = config();
    if std::env::var_os("PROPTEST_CASES").is_none() {
        c.cases = 64;
    }
    c
}

fn panic_message(p: &Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<String>()
        .cloned()
        .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "non-string panic payload".into())
}

/// Run `f`, turning a panic into a test failure that names the input.
fn no_panic(what: &str, input: &str, f: impl FnOnce()) -> Result<(), TestCaseError> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(()) => Ok(()),
        Err(p) => Err(TestCaseError::fail(format!(
            "{what} panicked: {}\n--- input ---\n{input}\n-------------",
            panic_message(&p)
        ))),
    }
}

// ---------------------------------------------------------------------------------------------
// seeds
// ---------------------------------------------------------------------------------------------

fn scene_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes")
}

fn example_scenes() -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = std::fs::read_dir(scene_dir())
        .expect("examples/scenes")
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read_to_string(&p).unwrap(),
            )
        })
        .collect();
    v.sort();
    assert!(v.len() >= 5, "expected the example scenes");
    v
}

fn block_scene() -> String {
    std::fs::read_to_string(scene_dir().join("block.toml")).unwrap()
}

// ---------------------------------------------------------------------------------------------
// mutations of text
// ---------------------------------------------------------------------------------------------

#[derive(Clone, Debug)]
enum Mutation {
    Delete(usize),
    Duplicate(usize),
    Swap(usize, usize),
    /// Replace the k-th number of a line.
    Number(usize, usize, String),
    /// Replace the value of a `key = value` line.
    Value(usize, String),
    Insert(usize, String),
    /// Replace one character of a line.
    Flip(usize, usize, char),
    /// Cut the text at a fraction (per mille) of its length.
    Truncate(u16),
}

fn toml_float(f: f64) -> String {
    if f.is_nan() {
        "nan".into()
    } else if f.is_infinite() {
        if f > 0.0 { "inf".into() } else { "-inf".into() }
    } else {
        format!("{f:e}")
    }
}

fn number_strategy() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => prop::sample::select(vec![
            "0", "-0.0", "-1", "1", "2", "3", "17", "65", "0.5", "1e-320", "1e-12", "1e308",
            "-1e308", "1e400", "nan", "-nan", "inf", "-inf", "+inf", "100000", "1e9",
            "4294967296", "9223372036854775807", "-9223372036854775808",
            "18446744073709551616", "0x10", "1_000", "1.", ".5",
        ])
        .prop_map(String::from),
        1 => any::<f64>().prop_map(toml_float),
        1 => any::<i64>().prop_map(|i| i.to_string()),
        1 => (0i64..20).prop_map(|i| i.to_string()),
    ]
}

fn value_strategy() -> impl Strategy<Value = String> {
    prop_oneof![
        2 => number_strategy(),
        2 => prop::sample::select(vec![
            "\"text\"", "\"\"", "true", "false", "[]", "[1.0, 2.0]", "[[1]]", "{}",
            "{ a = 1 }", "\"hermite\"", "\"lagrange\"", "\"quarter\"", "\"full\"", "\"half\"",
            "\"penalty\"", "\"mixed\"", "\"fixed\"", "\"symmetry\"", "\"displacement\"",
            "\"box\"", "\"phantom\"", "\"mooney-rivlin\"", "\"yeoh\"", "\"exponential\"",
            "\"veronda-westmann\"", "\"quadratic\"", "\"finite-difference\"",
            "1979-05-27T07:32:00Z", "[1.0, nan, 3.0]", "[0, 0, 0]", "[0.0, 0.0, 0.0]",
            "[1e308, 1e308, 1e308]", "[-1.0, 0.0, 0.0]", "[inf, 0.0, 0.0]", "[1, 2]",
            "[1, 2, 3, 4]", "[\"skin\", \"nope\"]", "[\"x_max\", \"x_max\"]", "\"skin\"",
            "\"chest_wall\"", "\"nope\"", "[3, 0, 0]", "[nan, nan, nan]",
        ])
        .prop_map(String::from),
        1 => prop::collection::vec(number_strategy(), 0..5)
            .prop_map(|v| format!("[{}]", v.join(", "))),
    ]
}

fn line_strategy() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => prop::sample::select(vec![
            "level = 3", "level = 0", "refine = 4", "refine = 5", "refine = 1",
            "elements = [2, 2, 2]", "elements = [0, 1, 1]", "core = [0, 1, 1]",
            "core = [1, 1, 1]", "radial = 0", "radial = 1", "quadrature = 16",
            "quadrature = 0", "quadrature = 1", "points = 16", "points = 0", "component = 7",
            "component = 1", "threads = 3", "max_iterations = 0", "load_steps = 0",
            "min_step = 2.0", "max_step = 0.0", "tolerance = 1.0", "stall_tolerance = -1",
            "friction = -1", "friction = 1.0", "start_touching = true", "size = [0.0, 1.0]",
            "size = [1.0, 1.0]", "[gravity]", "density = 1000.0",
            "acceleration = [0.0, 9.81, 0.0]", "[[plates]]", "[[boundary]]", "[[traction]]",
            "faces = \"x_max\"", "faces = \"skin\"", "pressure = 100.0", "pressure = nan",
            "traction = [1.0, 0.0, 0.0]", "type = \"displacement\"", "type = \"fixed\"",
            "type = \"symmetry\"", "value = [nan, 0.0, 0.0]", "value = [0.01, 0.0, 0.0]",
            "mode = \"penalty\"", "mode = \"mixed\"", "kappa_over_mu = 0",
            "kappa_over_mu = 1e300", "form = \"quadratic\"", "[contact]",
            "surfaces = [\"nope\"]", "surfaces = []", "penalty = 0", "penalty_factor = 1e300",
            "tangential_ratio = 0", "tangential_min = -1", "max_augmentations = 0", "augment_every_step = true",
            "[output]", "vtu_subdivisions = 0", "vtu_subdivisions = 17",
            "t1 = [-1.0, 0.0, 0.0]", "t1 = [0.0, 0.0, 0.0]", "to = [0.0, 0.0, 0.0]",
            "travel = 1e300", "travel = 0.01", "normal = [0.0, 0.0, 0.0]",
            "normal = [1e-300, 0.0, 0.0]", "point = [nan, 0.0, 0.0]", "[[points]]",
            "name = \"p\"", "material = [0.0, 0.0, 0.0]", "material = [inf, 0.0, 0.0]",
            "law = \"yeoh\"", "c1 = 0", "c2 = -1", "c3 = 1e308", "semi_axes = [0.0, 1.0, 1.0]",
            "core_fraction = [0.9, 0.9, 0.9]", "core_fraction = [0.0, 0.5, 0.4]",
            "part = \"full\"", "part = \"half\"", "element = \"lagrange\"",
            "origin = [nan, 0.0, 0.0]", "generator = \"phantom\"", "generator = \"box\"",
            "tangent = \"finite-difference\"", "parallel_factorization = true", "[solver]",
            "[mesh]", "[material]", "[incompressibility]", "[a.b]", "[[mesh]]", "x = 1",
            "= 1", "[", "]]", "\"", "'''", "#", "key = \"unterminated",
        ])
        .prop_map(String::from),
        1 => "[a-z_]{1,12} = [a-z0-9\\[\\]\", .-]{0,20}",
        1 => "\\PC{0,40}",
    ]
}

fn mutation_strategy() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        3 => any::<usize>().prop_map(Mutation::Delete),
        1 => any::<usize>().prop_map(Mutation::Duplicate),
        1 => (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::Swap(a, b)),
        5 => (any::<usize>(), any::<usize>(), number_strategy())
            .prop_map(|(l, k, s)| Mutation::Number(l, k, s)),
        3 => (any::<usize>(), value_strategy()).prop_map(|(l, s)| Mutation::Value(l, s)),
        2 => (any::<usize>(), line_strategy()).prop_map(|(l, s)| Mutation::Insert(l, s)),
        1 => (any::<usize>(), any::<usize>(), any::<char>())
            .prop_map(|(l, k, c)| Mutation::Flip(l, k, c)),
        1 => (0u16..1000).prop_map(Mutation::Truncate),
    ]
}

/// Byte ranges of the numbers of a line (a digit, optionally signed, and what follows it that
/// can belong to a TOML number).
fn numbers(line: &str) -> Vec<(usize, usize)> {
    let b = line.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit()
            || ((b[i] == b'-' || b[i] == b'+') && i + 1 < b.len() && b[i + 1].is_ascii_digit());
        let in_word = i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        if starts && !in_word {
            let s = i;
            i += 1;
            while i < b.len()
                && (b[i].is_ascii_digit()
                    || matches!(b[i], b'.' | b'e' | b'E' | b'_')
                    || ((b[i] == b'-' || b[i] == b'+') && matches!(b[i - 1], b'e' | b'E')))
            {
                i += 1;
            }
            out.push((s, i));
        } else {
            i += 1;
        }
    }
    out
}

fn mutate(text: &str, muts: &[Mutation]) -> String {
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut truncate = None;
    for m in muts {
        let n = lines.len();
        match m {
            Mutation::Delete(i) if n > 0 => {
                lines.remove(i % n);
            }
            Mutation::Duplicate(i) if n > 0 => {
                let l = lines[i % n].clone();
                lines.insert(i % n, l);
            }
            Mutation::Swap(a, b) if n > 0 => lines.swap(a % n, b % n),
            Mutation::Number(i, k, s) if n > 0 => {
                // the k-th number of the first line at or after i that has one
                for d in 0..n {
                    let l = &mut lines[(i + d) % n];
                    let nums = numbers(l);
                    if !nums.is_empty() {
                        let (a, b) = nums[k % nums.len()];
                        l.replace_range(a..b, s);
                        break;
                    }
                }
            }
            Mutation::Value(i, s) if n > 0 => {
                for d in 0..n {
                    let l = &mut lines[(i + d) % n];
                    if let Some(eq) = l.find('=') {
                        l.replace_range(eq + 1.., &format!(" {s}"));
                        break;
                    }
                }
            }
            Mutation::Insert(i, s) => lines.insert(i % (n + 1), s.clone()),
            Mutation::Flip(i, k, c) if n > 0 => {
                let l = &mut lines[i % n];
                let idx: Vec<usize> = l.char_indices().map(|(p, _)| p).collect();
                if !idx.is_empty() {
                    let p = idx[k % idx.len()];
                    let len = l[p..].chars().next().map_or(0, char::len_utf8);
                    l.replace_range(p..p + len, &c.to_string());
                }
            }
            Mutation::Truncate(f) => truncate = Some(*f),
            _ => {}
        }
    }
    let mut out = lines.join("\n");
    if let Some(f) = truncate {
        let mut cut = out.len() * f as usize / 1000;
        while !out.is_char_boundary(cut) {
            cut -= 1;
        }
        out.truncate(cut);
    }
    out
}

// ---------------------------------------------------------------------------------------------
// the mesh-size guard
// ---------------------------------------------------------------------------------------------

/// The number of elements a mesh description asks for, computed without building anything
/// (saturating; the formulas of `mamma_hermite::PhantomSpec::build` and `BoxSpec::build`).
fn mesh_elements(spec: &MeshSpec) -> u128 {
    let refine = |r: usize| 8u128.saturating_pow(r.min(8) as u32);
    let prod = |v: [u128; 3]| v[0].saturating_mul(v[1]).saturating_mul(v[2]);
    match spec {
        MeshSpec::Box {
            elements,
            refine: r,
            ..
        } => prod(elements.map(|n| n as u128)).saturating_mul(refine(*r)),
        MeshSpec::Phantom {
            part,
            level,
            core,
            radial,
            refine: r,
            ..
        } => {
            let l = level.unwrap_or(1).max(1) as u128;
            let core: [u128; 3] = core
                .map(|c| c.map(|n| n as u128))
                .unwrap_or(mamma_hermite::DEFAULT_CORE.map(|n| n as u128 * l));
            let radial = radial.map(|n| n as u128).unwrap_or(2 * l);
            let mirror = match part {
                PhantomPart::Full => [true, false, true],
                PhantomPart::Half => [true, false, false],
                PhantomPart::Quarter => [false, false, false],
            };
            let ncore: [u128; 3] =
                std::array::from_fn(|a| if mirror[a] { 2 * core[a] } else { core[a] });
            let mut total = prod(ncore);
            let mut shells = vec![0usize, 1, 2];
            if mirror[0] {
                shells.push(0);
            }
            if mirror[2] {
                shells.push(2);
            }
            for axis in shells {
                let mut n = ncore;
                n[axis] = radial;
                total = total.saturating_add(prod(n));
            }
            total.saturating_mul(refine(*r))
        }
    }
}

static SKIPPED: AtomicUsize = AtomicUsize::new(0);

/// Parse, prepare and set up a scene; errors are fine, panics are not. With `solve`, also run
/// a bounded solve (1 load step, at most 3 Newton iterations, one cut-back). Returns the stage
/// reached (for the coverage statistics).
fn exercise_scene(text: &str, solve: bool) -> &'static str {
    let path = Path::new("fuzz.toml");
    let scene = match Scene::from_str_at(text, path) {
        Ok(s) => s,
        Err(e) => {
            let _ = e.to_string();
            return "parse error";
        }
    };
    // the library's count agrees with the estimate (they saturate differently above the guard)
    let Some(spec) = scene.mesh.generator() else {
        return "mesh file";
    };
    let elements = mesh_elements(spec);
    let n = spec.n_elements() as u128;
    if elements > MAX_ELEMENTS {
        assert!(
            n > MAX_ELEMENTS,
            "MeshSpec::n_elements = {n}, estimate {elements}"
        );
        SKIPPED.fetch_add(1, Ordering::Relaxed);
        return "skipped: mesh too large";
    }
    assert_eq!(n, elements, "MeshSpec::n_elements");
    let mut scene = scene;
    if solve {
        scene.solver = SolverSettings {
            load_steps: 1,
            max_iterations: scene.solver.max_iterations.clamp(1, 3),
            min_step: 0.5,
            max_step: 1.0,
            threads: 1,
            ..scene.solver.clone()
        };
    }
    let prepared = match scene.prepare(text, path) {
        Ok(p) => p,
        Err(e) => {
            let _ = e.to_string();
            return "prepare error";
        }
    };
    let contributions = match prepared.contributions(text, path) {
        Ok(c) => c,
        Err(e) => {
            let _ = e.to_string();
            return "contributions error";
        }
    };
    let mut solver = match Solver::new(&prepared.problem, contributions) {
        Ok(s) => s,
        Err(e) => {
            let _ = e.to_string();
            return "Solver::new error";
        }
    };
    if !solve {
        return "ready to solve";
    }
    match solver.solve(&mut |_| {}) {
        Ok(sol) => {
            let _ = sol.state.volume_ratio(&prepared.problem);
            "solved"
        }
        Err(f) => {
            let _ = f.error.to_string();
            assert!(
                f.last_converged
                    .displacement
                    .iter()
                    .all(|u| u.iter().all(|c| c.is_finite())),
                "non-finite last converged state after {}",
                f.error
            );
            "solve error"
        }
    }
}

/// Mutations of the TOML tree (the scene stays parseable TOML, so most of them reach
/// `prepare`): remove a key or array element, or replace a leaf by an extreme value of a
/// similar type.
#[derive(Clone, Debug)]
enum TreeMutation {
    Remove(usize),
    Leaf(usize, usize),
}

fn tree_mutation() -> impl Strategy<Value = TreeMutation> {
    prop_oneof![
        1 => any::<usize>().prop_map(TreeMutation::Remove),
        4 => (any::<usize>(), any::<usize>()).prop_map(|(k, v)| TreeMutation::Leaf(k, v)),
    ]
}

const FLOATS: [f64; 16] = [
    0.0,
    -0.0,
    -1.0,
    1e308,
    -1e308,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    1e-320,
    1e-12,
    1e12,
    0.5,
    2.0,
    0.999999,
    1.0,
    -1e-9,
];
const INTS: [i64; 12] = [0, -1, 1, 2, 3, 16, 17, 100, 100_000, i64::MAX, i64::MIN, 5];
const STRINGS: [&str; 12] = [
    "",
    "nope",
    "skin",
    "x_max",
    "x_min",
    "chest_wall",
    "hermite",
    "lagrange",
    "penalty",
    "full",
    "\u{0}",
    "symmetry_x",
];

fn toml_count(v: &toml::Value) -> usize {
    1 + match v {
        toml::Value::Array(a) => a.iter().map(toml_count).sum(),
        toml::Value::Table(t) => t.values().map(toml_count).sum(),
        _ => 0,
    }
}

fn toml_node(v: &mut toml::Value, k: &mut usize, f: &mut dyn FnMut(&mut toml::Value)) -> bool {
    if *k == 0 {
        f(v);
        return true;
    }
    *k -= 1;
    match v {
        toml::Value::Array(a) => a.iter_mut().any(|x| toml_node(x, k, f)),
        toml::Value::Table(t) => t.iter_mut().any(|(_, x)| toml_node(x, k, f)),
        _ => false,
    }
}

fn mutate_tree(text: &str, muts: &[TreeMutation]) -> String {
    let table: toml::Table = toml::from_str(text).expect("seed scenes are TOML");
    let mut v = toml::Value::Table(table);
    for m in muts {
        let n = toml_count(&v);
        match m {
            TreeMutation::Remove(k) => {
                let mut k = k % n;
                toml_node(&mut v, &mut k, &mut |node| match node {
                    toml::Value::Array(a) if !a.is_empty() => {
                        a.pop();
                    }
                    toml::Value::Table(t) => {
                        if let Some(key) = t.keys().next().cloned() {
                            t.remove(&key);
                        }
                    }
                    _ => {}
                });
            }
            TreeMutation::Leaf(k, j) => {
                let mut k = k % n;
                toml_node(&mut v, &mut k, &mut |node| {
                    let new = match &*node {
                        toml::Value::Float(_) => toml::Value::Float(FLOATS[j % FLOATS.len()]),
                        toml::Value::Integer(_) => toml::Value::Integer(INTS[j % INTS.len()]),
                        toml::Value::String(_) => {
                            toml::Value::String(STRINGS[j % STRINGS.len()].into())
                        }
                        toml::Value::Boolean(b) => toml::Value::Boolean(!b),
                        toml::Value::Array(a) => {
                            let mut a = a.clone();
                            if j % 2 == 0 {
                                a.push(toml::Value::Float(FLOATS[j / 2 % FLOATS.len()]));
                            } else {
                                a.pop();
                            }
                            toml::Value::Array(a)
                        }
                        other => other.clone(),
                    };
                    *node = new;
                });
            }
        }
    }
    toml::to_string(&v).unwrap_or_default()
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn mutated_example_scenes_never_panic(
        which in 0usize..5,
        muts in prop::collection::vec(mutation_strategy(), 1..6),
    ) {
        let seeds = example_scenes();
        let text = mutate(&seeds[which % seeds.len()].1, &muts);
        no_panic("scene", &text, || { exercise_scene(&text, false); })?;
    }

    #[test]
    fn tree_mutated_example_scenes_never_panic(
        which in 0usize..5,
        muts in prop::collection::vec(tree_mutation(), 1..5),
    ) {
        let seeds = example_scenes();
        let text = mutate_tree(&seeds[which % seeds.len()].1, &muts);
        no_panic("scene", &text, || { exercise_scene(&text, false); })?;
    }

    #[test]
    fn random_text_scenes_never_panic(
        text in prop_oneof![
            "\\PC{0,300}",
            "([a-z_]{1,10} = [-a-z0-9.\\[\\], \"]{0,16}\n|\\[[a-z]{1,10}\\]\n|\\[\\[[a-z]{1,10}\\]\\]\n){0,20}",
        ]
    ) {
        no_panic("scene", &text, || { exercise_scene(&text, false); })?;
    }
}

proptest! {
    #![proptest_config(solve_config())]

    #[test]
    fn mutated_block_scene_solves_or_fails_without_panic(
        muts in prop::collection::vec(mutation_strategy(), 1..4),
    ) {
        let text = mutate(&block_scene(), &muts);
        no_panic("scene solve", &text, || { exercise_scene(&text, true); })?;
    }

    #[test]
    fn tree_mutated_block_scene_solves_or_fails_without_panic(
        muts in prop::collection::vec(tree_mutation(), 1..4),
    ) {
        let text = mutate_tree(&block_scene(), &muts);
        no_panic("scene solve", &text, || { exercise_scene(&text, true); })?;
    }
}

/// How far the mutated scenes get (not a check: shows that the mutations reach every stage).
/// `cargo test --release -p mamma-workflow --test integration -- --ignored --nocapture fuzz::stage_statistics`
#[test]
#[ignore = "statistics only"]
fn stage_statistics() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let seeds = example_scenes();
    let n: usize = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2000);
    for (label, solve, max) in [
        ("example scenes", false, 6usize),
        ("block scene, bounded solve", true, 4),
    ] {
        let mut runner = TestRunner::new(config());
        let strategy = (
            0usize..5,
            prop::collection::vec(mutation_strategy(), 1..max),
        );
        let mut hist = std::collections::BTreeMap::new();
        for _ in 0..n {
            let (which, muts) = strategy.new_tree(&mut runner).unwrap().current();
            let seed = if solve {
                block_scene()
            } else {
                seeds[which].1.clone()
            };
            let text = mutate(&seed, &muts);
            let stage =
                catch_unwind(AssertUnwindSafe(|| exercise_scene(&text, solve))).unwrap_or("PANIC");
            *hist.entry(stage).or_insert(0usize) += 1;
        }
        println!("{label}, {n} line mutants: {hist:?}");
        let strategy = (0usize..5, prop::collection::vec(tree_mutation(), 1..max));
        let mut hist = std::collections::BTreeMap::new();
        for _ in 0..n {
            let (which, muts) = strategy.new_tree(&mut runner).unwrap().current();
            let seed = if solve {
                block_scene()
            } else {
                seeds[which].1.clone()
            };
            let text = mutate_tree(&seed, &muts);
            let stage =
                catch_unwind(AssertUnwindSafe(|| exercise_scene(&text, solve))).unwrap_or("PANIC");
            *hist.entry(stage).or_insert(0usize) += 1;
        }
        println!("{label}, {n} tree mutants: {hist:?}");
    }
}

#[test]
fn example_scenes_prepare_and_a_huge_mesh_is_recognised_before_building() {
    for (name, text) in example_scenes() {
        let path = scene_dir().join(&name);
        let scene = Scene::from_str_at(&text, &path).unwrap();
        if let Some(spec) = scene.mesh.generator() {
            assert!(mesh_elements(spec) <= 408, "{name}"); // the quarter phantom (102) and the full one of the MLO view (408)
            assert_eq!(spec.n_elements() as u128, mesh_elements(spec), "{name}");
        }
        let p = scene.prepare(&text, &path).unwrap();
        p.contributions(&text, &path).unwrap();
    }
    // 1e9 elements parse fine (`prepare` rejects them, `regression_scene_1e9_elements_aborts`)
    let text = block_scene().replace("elements = [1, 1, 1]", "elements = [1000, 1000, 1000]");
    let scene = Scene::from_str_at(&text, Path::new("big.toml")).unwrap();
    let spec = scene.mesh.generator().unwrap();
    assert_eq!(mesh_elements(spec), 1_000_000_000);
    assert_eq!(spec.n_elements(), 1_000_000_000);
    println!(
        "scenes skipped by the mesh-size guard so far: {}",
        SKIPPED.load(Ordering::Relaxed)
    );
}

// ---------------------------------------------------------------------------------------------
// point clouds
// ---------------------------------------------------------------------------------------------

fn coord() -> impl Strategy<Value = f64> {
    prop_oneof![4 => -1.0f64..1.0, 1 => any::<f64>()]
}

fn cloud_strategy() -> impl Strategy<Value = Vec<[f64; 3]>> {
    prop::collection::vec([coord(), coord(), coord()], 0..12)
}

fn csv_of(p: &[[f64; 3]], header: bool) -> String {
    let mut s = if header {
        "x,y,z\n".to_string()
    } else {
        String::new()
    };
    for q in p {
        s += &format!("{},{},{}\n", q[0], q[1], q[2]);
    }
    s
}

fn xyz_of(p: &[[f64; 3]]) -> String {
    p.iter()
        .map(|q| format!("{} {} {} 0 0 1\n", q[0], q[1], q[2]))
        .collect()
}

fn ply_of(p: &[[f64; 3]]) -> String {
    let mut s = format!(
        "ply\nformat ascii 1.0\ncomment fuzz\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n",
        p.len()
    );
    for q in p {
        s += &format!("{} {} {}\n", q[0], q[1], q[2]);
    }
    s += "3 0 1 2\n";
    s
}

fn exercise_clouds(text: &str) -> Result<(), TestCaseError> {
    let f = Path::new("fuzz.txt");
    no_panic("parse_csv", text, || {
        let _ = mamma_tracking::parse_csv(text, f).map_err(|e| e.to_string());
    })?;
    no_panic("parse_xyz", text, || {
        let _ = mamma_tracking::parse_xyz(text, f).map_err(|e| e.to_string());
    })?;
    no_panic("parse_ply", text, || {
        let _ = mamma_tracking::parse_ply(text, f).map_err(|e| e.to_string());
    })?;
    Ok(())
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn random_bytes_never_panic_the_point_cloud_readers(
        bytes in prop::collection::vec(any::<u8>(), 0..400),
    ) {
        let text = String::from_utf8_lossy(&bytes).into_owned();
        exercise_clouds(&text)?;
    }

    #[test]
    fn mutated_point_clouds_never_panic(
        cloud in cloud_strategy(),
        format in 0usize..4,
        muts in prop::collection::vec(mutation_strategy(), 0..5),
    ) {
        let text = match format {
            0 => csv_of(&cloud, false),
            1 => csv_of(&cloud, true),
            2 => xyz_of(&cloud),
            _ => ply_of(&cloud),
        };
        let text = mutate(&text, &muts);
        exercise_clouds(&text)?;
    }

    #[test]
    fn valid_point_clouds_read_back(cloud in prop::collection::vec([-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0], 1..12)) {
        let f = Path::new("ok");
        for (text, parsed) in [
            (csv_of(&cloud, true), mamma_tracking::parse_csv(&csv_of(&cloud, true), f)),
            (xyz_of(&cloud), mamma_tracking::parse_xyz(&xyz_of(&cloud), f)),
            (ply_of(&cloud), mamma_tracking::parse_ply(&ply_of(&cloud), f)),
        ] {
            let parsed = parsed.map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
            prop_assert_eq!(parsed.len(), cloud.len());
            for (p, q) in parsed.iter().zip(&cloud) {
                prop_assert_eq!([p.x, p.y, p.z], *q);
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// state files
// ---------------------------------------------------------------------------------------------

/// A solved state of the block scene (one element), as `mamma run` writes it.
fn block_state_json() -> &'static str {
    static JSON: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    JSON.get_or_init(|| {
        let text = block_scene();
        let path = Path::new("block.toml");
        let scene = Scene::from_str_at(&text, path).unwrap();
        let prepared = scene.clone().prepare(&text, path).unwrap();
        let c = prepared.contributions(&text, path).unwrap();
        let mut solver = Solver::new(&prepared.problem, c).unwrap();
        let sol = solver.solve(&mut |_| {}).unwrap();
        serde_json::to_string_pretty(&SavedState {
            scene,
            state: sol.state,
        })
        .unwrap()
    })
}

static COUNTER: AtomicUsize = AtomicUsize::new(0);

fn temp_path(ext: &str) -> PathBuf {
    std::env::temp_dir().join(format!(
        "mamma-fuzz-{}-{}.{ext}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ))
}

/// The mesh a state file would build, if its scene can be read at all.
fn state_mesh_elements(text: &str) -> Option<u128> {
    let v: serde_json::Value = serde_json::from_str(text).ok()?;
    let mesh: MeshSpec = serde_json::from_value(v.get("scene")?.get("mesh")?.clone()).ok()?;
    Some(mesh_elements(&mesh))
}

fn exercise_state(text: &str) -> Result<(), TestCaseError> {
    if state_mesh_elements(text).is_some_and(|n| n > MAX_ELEMENTS) {
        SKIPPED.fetch_add(1, Ordering::Relaxed);
        return Ok(());
    }
    let path = temp_path("json");
    std::fs::write(&path, text).unwrap();
    let r = no_panic("load_state", text, || {
        if let Ok(l) = load_state(&path) {
            // what the tools do next with a loaded state
            let _ = l.state.geometry(&l.prepared.problem);
            let _ = mamma_workflow::tools::track_points(&path, &[[0.01, 0.01, 0.01]]);
        }
    });
    let _ = std::fs::remove_file(&path);
    r
}

/// Structural mutations of the JSON tree.
#[derive(Clone, Debug)]
enum JsonMutation {
    /// Remove the k-th key/element found in a walk.
    Remove(usize),
    /// Replace the k-th leaf by a value.
    Replace(usize, serde_json::Value),
    /// Truncate the k-th array.
    Shorten(usize, usize),
}

fn json_value() -> impl Strategy<Value = serde_json::Value> {
    use serde_json::{Value, json};
    prop_oneof![
        Just(Value::Null),
        Just(json!(true)),
        Just(json!("text")),
        Just(json!([])),
        Just(json!({})),
        Just(json!(0)),
        Just(json!(-1)),
        Just(json!(1e308)),
        Just(json!(-1e308)),
        Just(json!(u64::MAX)),
        Just(json!(i64::MIN)),
        Just(json!(1e-320)),
        Just(json!([1.0, 2.0])),
        Just(json!([1.0, 2.0, 3.0, 4.0])),
        Just(json!(1000)),
        any::<f64>().prop_filter_map("finite", |f| serde_json::Number::from_f64(f)
            .map(Value::Number)),
    ]
}

fn json_mutation() -> impl Strategy<Value = JsonMutation> {
    prop_oneof![
        1 => any::<usize>().prop_map(JsonMutation::Remove),
        3 => (any::<usize>(), json_value()).prop_map(|(k, v)| JsonMutation::Replace(k, v)),
        1 => (any::<usize>(), any::<usize>()).prop_map(|(k, n)| JsonMutation::Shorten(k, n)),
    ]
}

fn count_nodes(v: &serde_json::Value) -> usize {
    1 + match v {
        serde_json::Value::Array(a) => a.iter().map(count_nodes).sum(),
        serde_json::Value::Object(o) => o.values().map(count_nodes).sum(),
        _ => 0,
    }
}

/// Apply `f` to the k-th node (pre-order).
fn with_node(
    v: &mut serde_json::Value,
    k: &mut usize,
    f: &mut dyn FnMut(&mut serde_json::Value),
) -> bool {
    if *k == 0 {
        f(v);
        return true;
    }
    *k -= 1;
    match v {
        serde_json::Value::Array(a) => a.iter_mut().any(|x| with_node(x, k, f)),
        serde_json::Value::Object(o) => o.values_mut().any(|x| with_node(x, k, f)),
        _ => false,
    }
}

fn mutate_json(text: &str, muts: &[JsonMutation]) -> String {
    let mut v: serde_json::Value = serde_json::from_str(text).unwrap();
    for m in muts {
        let n = count_nodes(&v);
        match m {
            JsonMutation::Remove(k) => {
                let mut k = k % n;
                with_node(&mut v, &mut k, &mut |node| match node {
                    serde_json::Value::Array(a) if !a.is_empty() => {
                        a.pop();
                    }
                    serde_json::Value::Object(o) => {
                        if let Some(key) = o.keys().next().cloned() {
                            o.remove(&key);
                        }
                    }
                    _ => {}
                });
            }
            JsonMutation::Replace(k, val) => {
                let mut k = k % n;
                with_node(&mut v, &mut k, &mut |node| {
                    if !node.is_object() && !node.is_array()
                        || node.as_array().is_some_and(|a| a.len() <= 3)
                    {
                        *node = val.clone();
                    }
                });
            }
            JsonMutation::Shorten(k, len) => {
                let mut k = k % n;
                with_node(&mut v, &mut k, &mut |node| {
                    if let serde_json::Value::Array(a) = node {
                        let l = a.len();
                        a.truncate(if l == 0 { 0 } else { len % l });
                    }
                });
            }
        }
    }
    serde_json::to_string(&v).unwrap()
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn mutated_state_files_never_panic(muts in prop::collection::vec(json_mutation(), 1..5)) {
        let text = mutate_json(block_state_json(), &muts);
        exercise_state(&text)?;
    }

    #[test]
    fn mutated_state_text_never_panics(muts in prop::collection::vec(mutation_strategy(), 1..5)) {
        let text = mutate(block_state_json(), &muts);
        exercise_state(&text)?;
    }

    #[test]
    fn random_state_text_never_panics(bytes in prop::collection::vec(any::<u8>(), 0..300)) {
        let text = String::from_utf8_lossy(&bytes).into_owned();
        exercise_state(&text)?;
    }
}

#[test]
fn the_unmutated_state_loads() {
    let path = temp_path("json");
    std::fs::write(&path, block_state_json()).unwrap();
    let l = load_state(&path).unwrap();
    assert_eq!(l.state.displacement.len(), l.prepared.problem.mesh.n_dofs());
    let _ = std::fs::remove_file(&path);
}

// ---------------------------------------------------------------------------------------------
// regressions: inputs that panicked or aborted the process (docs/stability.md, "Findings")
// ---------------------------------------------------------------------------------------------

/// Run the test `name` of this binary again in a child process limited to 4 GB of address
/// space, with `MAMMA_FUZZ_CHILD` set: an abort (failed allocation) in the child is then a
/// failed status here instead of the end of the whole test run, and an allocation that would
/// succeed but exhaust the machine fails fast. The child runs one rayon thread and at most two
/// malloc arenas, so that its own address space stays far below the limit on machines with many
/// cores. If `ulimit -v` is refused (a lower hard limit), the child runs under that limit.
fn in_child(name: &str) {
    // the harness names a test by its path below the crate root (`fuzz::name`)
    let name = match module_path!().split_once("::") {
        Some((_, module)) => format!("{module}::{name}"),
        None => name.to_string(),
    };
    let name = name.as_str();
    let exe = std::env::current_exe().unwrap();
    let out = std::process::Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 4000000; exec \"$0\" --exact \"$1\" --include-ignored --nocapture --test-threads 1")
        .arg(exe)
        .arg(name)
        .env("MAMMA_FUZZ_CHILD", "1")
        .env("RAYON_NUM_THREADS", "1")
        .env("MALLOC_ARENA_MAX", "2")
        .output()
        .expect("run the child");
    assert!(
        out.status.success(),
        "the child died: {:?}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    // the child ran the test (a filter matching nothing would pass vacuously)
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("test result: ok. 1 passed"),
        "the child did not run `{name}`:\n{stdout}"
    );
}

fn is_child() -> bool {
    std::env::var_os("MAMMA_FUZZ_CHILD").is_some()
}

fn ply_with_vertex_count(count: &str) -> String {
    format!(
        "ply\nformat ascii 1.0\nelement vertex {count}\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n"
    )
}

/// The error `parse_ply` must return for `ply_with_vertex_count`: the file ends after one row.
fn assert_truncated(r: &mamma_tracking::Result<Vec<nalgebra::Vector3<f64>>>) {
    match r {
        Err(mamma_tracking::TrackingError::Parse {
            file,
            line,
            message,
        }) => {
            assert_eq!(file, Path::new("huge.ply"));
            assert_eq!(*line, 9, "{message}");
            assert!(
                message.starts_with("truncated: element `vertex` declares"),
                "{message}"
            );
        }
        other => panic!("expected the truncation error, got {other:?}"),
    }
}

/// `element vertex 18446744073709551615`: `Vec::with_capacity(count)` in
/// `crates/tracking/src/pointcloud.rs` (`parse_ply`) panicked with "capacity overflow" instead of
/// returning the "truncated" error. Fixed: the preallocation is capped by the text length.
#[test]
fn regression_ply_vertex_count_capacity_overflow() {
    let text = ply_with_vertex_count("18446744073709551615");
    let r = catch_unwind(|| mamma_tracking::parse_ply(&text, Path::new("huge.ply")));
    match r {
        Ok(res) => assert_truncated(&res),
        Err(p) => panic!("parse_ply panicked: {}", panic_message(&p)),
    }
}

/// `element vertex 1000000000` (a 3-line file): the same preallocation asked for 24 GB and the
/// process aborted ("memory allocation of 24000000000 bytes failed"): not even `catch_unwind`
/// helps, hence the child process.
#[test]
fn regression_ply_huge_vertex_count_aborts() {
    if is_child() {
        let text = ply_with_vertex_count("1000000000");
        assert_truncated(&mamma_tracking::parse_ply(&text, Path::new("huge.ply")));
        return;
    }
    in_child("regression_ply_huge_vertex_count_aborts");
}

/// A scene asking for 1e9 elements (`elements = [1000, 1000, 1000]`): nothing bounded the mesh
/// size, `mesh_blocks` (`crates/hermite/src/blocks.rs`) allocated 192 GB for the nodal
/// derivatives and the process aborted. Fixed: `MeshSpec::build` rejects more than
/// `mamma_hermite::MAX_ELEMENTS` before building, and the scene error names `elements` and its
/// line; the same for a state file carrying such a scene (`load_state`).
#[test]
fn regression_scene_1e9_elements_aborts() {
    if is_child() {
        let text = block_scene().replace("elements = [1, 1, 1]", "elements = [1000, 1000, 1000]");
        let path = Path::new("big.toml");
        let scene = Scene::from_str_at(&text, path).unwrap();
        let err = match scene.prepare(&text, path) {
            Ok(_) => panic!("a mesh of 1e9 elements was prepared"),
            Err(e) => e,
        };
        let line = text
            .lines()
            .position(|l| l.trim_start().starts_with("elements"))
            .map(|k| k + 1);
        assert_eq!(err.line, line, "{err}");
        assert!(
            err.message.contains("[mesh] invalid elements = 1000000000")
                && err.message.contains("MAX_ELEMENTS"),
            "{err}"
        );
        // a state file carrying that scene
        let mut v: serde_json::Value = serde_json::from_str(block_state_json()).unwrap();
        v["scene"]["mesh"]["elements"] = serde_json::json!([1000, 1000, 1000]);
        let state = temp_path("json");
        std::fs::write(&state, v.to_string()).unwrap();
        let r = load_state(&state);
        let _ = std::fs::remove_file(&state);
        match r {
            Ok(_) => panic!("a state of 1e9 elements was loaded"),
            Err(e) => assert!(e.to_string().contains("invalid elements"), "{e}"),
        }
        return;
    }
    in_child("regression_scene_1e9_elements_aborts");
}
