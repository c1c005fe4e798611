//! Loaded meshes from scenes (issue 15 item 2): `mamma unload` on the imaged prone phantom
//! (`examples/scenes/phantom-prone-imaged.toml`, the solved shape of `phantom-prone.toml`)
//! recovers the phantom itself, and scenes start from the written reference.

use mamma_hermite::{Mesh, read_mesh_file};
use mamma_scene::Preset;
use mamma_workflow::unload::{REFERENCE_MESH_FILE, UnloadOptions, unload_scene};
use mamma_workflow::{RunOptions, RunStatus, Silent, WorkflowError, run_scene};
use std::fs;
use std::path::{Path, PathBuf};

/// Tolerance of the round trip: the forward solves' tolerance is 1e-8 relative; the geometry
/// then agrees to well below a micrometre (issue 15: "at the solver tolerance, <= 1e-6 m").
const ROUND_TRIP_M: f64 = 1e-6;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn scratch(name: &str) -> tempfile::TempDir {
    let dir = tempfile::Builder::new()
        .prefix(&format!("mamma-unload-{name}-"))
        .tempdir()
        .unwrap();
    dir
}

/// Largest distance between the node positions of two meshes of the same topology \[m\].
fn max_node_distance(a: &Mesh, b: &Mesh) -> f64 {
    let (pa, pb) = (a.node_positions(), b.node_positions());
    assert_eq!(pa.len(), pb.len());
    pa.iter()
        .zip(&pb)
        .map(|(p, q)| (p - q).norm())
        .fold(0.0, f64::max)
}

fn phantom() -> Mesh {
    Preset::PhantomProne
        .scene()
        .mesh
        .build(Path::new(""))
        .unwrap()
}

#[test]
fn unloading_the_imaged_prone_phantom_recovers_the_phantom_and_scenes_start_from_it() {
    let tmp = scratch("prone");
    let dir = tmp.path().to_path_buf();
    let imaged_scene = root().join("examples/scenes/phantom-prone-imaged.toml");
    let out = dir.join("unloaded");
    let s =
        unload_scene(&imaged_scene, &UnloadOptions::new(&out)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.status, RunStatus::Converged);
    let check = s.geometry_error_m.unwrap();
    assert!(check <= ROUND_TRIP_M, "forward check {check:e} m");
    let reference = read_mesh_file(out.join(REFERENCE_MESH_FILE)).unwrap();
    let d = max_node_distance(&reference, &phantom());
    println!(
        "{} iterations, forward check {check:.3e} m, reference vs phantom {d:.3e} m",
        s.iterations
    );
    assert!(d <= ROUND_TRIP_M, "reference vs phantom: {d:e} m");
    let written: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(written["status"], "converged");
    assert_eq!(written["method"], "inverse");

    // the prone scene started from the written reference gives the imaged shape back
    let prone = Preset::PhantomProne.text();
    let start = prone.find("[mesh]").unwrap();
    let end = prone.find("[material]").unwrap();
    let text = format!(
        "{}[mesh]\nfile = \"unloaded/{REFERENCE_MESH_FILE}\"\n\n{}",
        &prone[..start],
        &prone[end..]
    );
    let scene = dir.join("prone-from-reference.toml");
    fs::write(&scene, text).unwrap();
    let mut opts = RunOptions::new(dir.join("run"));
    opts.force = true;
    let r = run_scene(&scene, &opts, &Silent).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(r.summary.status, RunStatus::Converged);
    let imaged =
        read_mesh_file(root().join("examples/scenes/phantom-prone-imaged.mesh.json")).unwrap();
    let solved = read_mesh_file(r.out.join("deformed.mesh.json")).unwrap();
    let d = max_node_distance(&solved, &imaged);
    assert!(
        d <= ROUND_TRIP_M,
        "forward from the written reference: {d:e} m"
    );
    // its state.json reads its own copy of the reference
    let loaded = mamma_workflow::tools::load_state(&r.out.join("state.json")).unwrap();
    assert_eq!(
        loaded.prepared.problem.mesh.geometry(),
        reference.geometry()
    );
}

#[test]
fn running_a_loaded_scene_unloads_first_then_solves_forward() {
    let tmp = scratch("run");
    let dir = tmp.path().to_path_buf();
    let mut opts = RunOptions::new(dir.join("run"));
    opts.force = true;
    let scene = root().join("examples/scenes/phantom-prone-imaged.toml");
    let r = run_scene(&scene, &opts, &Silent).unwrap_or_else(|e| panic!("{e}"));
    let reference = read_mesh_file(r.out.join(REFERENCE_MESH_FILE)).unwrap();
    assert!(max_node_distance(&reference, &phantom()) <= ROUND_TRIP_M);
    let imaged =
        read_mesh_file(root().join("examples/scenes/phantom-prone-imaged.mesh.json")).unwrap();
    let solved = read_mesh_file(r.out.join("deformed.mesh.json")).unwrap();
    assert!(max_node_distance(&solved, &imaged) <= ROUND_TRIP_M);
    assert_eq!(r.summary.status, RunStatus::Converged);
    assert!(r.summary.points.iter().all(|p| p.deformed.is_some()));
}

#[test]
fn a_loaded_mesh_without_support_is_a_scene_error_at_its_state_line() {
    let tmp = scratch("nosupport");
    let dir = tmp.path().to_path_buf();
    let text = fs::read_to_string(root().join("examples/scenes/phantom-prone-imaged.toml"))
        .unwrap()
        .replace(
            "[[boundary]]\ntype = \"fixed\"\nfaces = \"chest_wall\"\n",
            "",
        )
        .replace(
            "[[boundary]]\ntype = \"symmetry\"\nfaces = \"symmetry_x\"\n",
            "",
        )
        .replace(
            "[[boundary]]\ntype = \"symmetry\"\nfaces = \"symmetry_z\"\n",
            "",
        );
    fs::copy(
        root().join("examples/scenes/phantom-prone-imaged.mesh.json"),
        dir.join("phantom-prone-imaged.mesh.json"),
    )
    .unwrap();
    let scene = dir.join("free.toml");
    fs::write(&scene, &text).unwrap();
    let e = unload_scene(&scene, &UnloadOptions::new(dir.join("out"))).unwrap_err();
    let WorkflowError::Scene(e) = e else {
        panic!("{e}")
    };
    assert_eq!(e.line, mamma_scene::find_line(&text, "state"), "{e}");
    assert!(!dir.join("out").exists());
}

#[test]
fn unloading_a_reference_mesh_is_refused() {
    let reference = scratch("reference");
    let e = unload_scene(
        &root().join("examples/scenes/phantom-prone.toml"),
        &UnloadOptions::new(reference.path().join("out")),
    )
    .unwrap_err();
    assert!(matches!(e, WorkflowError::Scene(_)), "{e}");
}
