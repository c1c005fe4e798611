//! `[mesh] file = "..."`: a scene reads its mesh from a mamma mesh file or a CMISS pair
//! (relative to the scene file), bad files are errors that name the mesh file and its line, and
//! `[mesh] state` / `[unload]` are validated.

use mamma_hermite::{BoxSpec, ElementKind, Mesh, write_cmiss, write_mesh_file};
use mamma_scene::{MeshState, Preset, Scene, SceneError};
use std::fs;
use std::path::Path;

/// A fresh directory for one test.
fn scratch(name: &str) -> tempfile::TempDir {
    let dir = tempfile::Builder::new()
        .prefix(&format!("mamma-scene-{name}-"))
        .tempdir()
        .unwrap();
    fs::create_dir_all(dir.path().join("meshes")).unwrap();
    dir
}

/// The block scene with its `[mesh]` table replaced by `mesh` (TOML lines).
fn block_scene(mesh: &str) -> String {
    let text = Preset::Block.text();
    let start = text.find("[mesh]").unwrap();
    let end = start + text[start..].find("[material]").unwrap();
    format!("{}[mesh]\n{mesh}\n\n{}", &text[..start], &text[end..])
}

fn prepare(text: &str, path: &Path) -> Result<mamma_scene::Prepared, SceneError> {
    Scene::from_str_at(text, path)?.prepare(text, path)
}

fn block_mesh() -> Mesh {
    BoxSpec {
        size: [0.080, 0.120, 0.160],
        elements: [2, 1, 1],
        origin: [0.0; 3],
        grading: Default::default(),
    }
    .build(ElementKind::Hermite)
    .unwrap()
}

#[test]
fn a_mamma_mesh_file_relative_to_the_scene_is_read_with_its_face_sets() {
    let tmp = scratch("json");
    let dir = tmp.path().to_path_buf();
    let mesh = block_mesh();
    write_mesh_file(&mesh, dir.join("meshes/block.mesh.json")).unwrap();
    let path = dir.join("scene.toml");
    let text = block_scene("file = \"meshes/block.mesh.json\"");
    let p = prepare(&text, &path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(p.problem.mesh.geometry(), mesh.geometry());
    assert_eq!(p.problem.mesh.n_elements(), 2);
    assert_eq!(p.contributions(&text, &path).unwrap().len(), 1);
    assert_eq!(p.scene.mesh.state, MeshState::Reference);
}

#[test]
fn a_cmiss_pair_is_read_from_either_file() {
    let tmp = scratch("cmiss");
    let dir = tmp.path().to_path_buf();
    let mesh = block_mesh();
    let (node, elem) = (dir.join("meshes/b.exnode"), dir.join("meshes/b.exelem"));
    write_cmiss(&mesh, &node, &elem).unwrap();
    // the exelem carries the face sets (cmgui face groups): the box's own `x_min` is fixed
    let text = Preset::Block.text();
    let end = text.find("[incompressibility]").unwrap();
    for file in ["meshes/b.exnode", "meshes/b.exelem"] {
        let scene = format!(
            "[mesh]\nfile = \"{file}\"\n\n{}\n[[boundary]]\ntype = \"fixed\"\nfaces = \"x_min\"\n",
            &text[text.find("[material]").unwrap()..end]
        );
        let p = prepare(&scene, &dir.join("s.toml")).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(p.problem.mesh.geometry(), mesh.geometry(), "{file}");
        assert_eq!(p.problem.mesh.face_sets(), mesh.face_sets(), "{file}");
    }
    fs::remove_file(&elem).unwrap();
    let scene = format!(
        "[mesh]\nfile = \"meshes/b.exnode\"\n\n{}",
        &text[text.find("[material]").unwrap()..]
    );
    let e = prepare(&scene, &dir.join("s.toml"))
        .err()
        .expect("no exelem");
    assert_eq!(
        (e.line, e.file.clone()),
        (Some(2), dir.join("s.toml")),
        "{e}"
    );
    assert!(e.message.contains("b.exelem"), "{e}");
}

#[test]
fn a_missing_file_is_an_error_at_the_file_line_of_the_scene() {
    let tmp = scratch("missing");
    let dir = tmp.path().to_path_buf();
    let path = dir.join("scene.toml");
    let text = block_scene("file = \"meshes/none.mesh.json\"");
    let e = prepare(&text, &path).err().expect("missing");
    assert_eq!(e.file, path);
    assert_eq!(e.line, mamma_scene::find_line(&text, "file"));
    assert!(e.message.contains("[mesh] file"), "{e}");
}

#[test]
fn a_broken_mesh_file_is_an_error_naming_that_file_and_its_line() {
    let tmp = scratch("broken");
    let dir = tmp.path().to_path_buf();
    let good = mamma_hermite::mesh_to_json(&block_mesh());
    // the first element's first node out of range
    let lines: Vec<&str> = good.lines().collect();
    let at = lines
        .iter()
        .position(|l| l.contains("\"elements\""))
        .unwrap()
        + 1;
    let bad: String = lines
        .iter()
        .enumerate()
        .map(|(i, l)| {
            if i == at {
                let (_, rest) = l.split_once(',').unwrap();
                format!("    [999,{rest}")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let mesh_path = dir.join("meshes/bad.mesh.json");
    fs::write(&mesh_path, bad).unwrap();
    let text = block_scene("file = \"meshes/bad.mesh.json\"");
    let e = prepare(&text, &dir.join("scene.toml")).err().expect("bad");
    assert_eq!(e.file, mesh_path, "{e}");
    assert_eq!(e.line, Some(at + 1), "{e}");
}

#[test]
fn an_unknown_format_asks_for_the_format_field() {
    let tmp = scratch("format");
    let dir = tmp.path().to_path_buf();
    fs::write(dir.join("meshes/m.dat"), "hello\n").unwrap();
    let text = block_scene("file = \"meshes/m.dat\"");
    let e = prepare(&text, &dir.join("scene.toml"))
        .err()
        .expect("format");
    assert!(e.message.contains("format = "), "{e}");
    assert_eq!(e.line, mamma_scene::find_line(&text, "file"));
}

#[test]
fn unload_settings_need_a_loaded_mesh_and_are_parsed() {
    let path = Path::new("prone.toml");
    let prone = Preset::PhantomProne.text();
    let with = |mesh_extra: &str, unload: &str| {
        prone.replace(
            "element = \"hermite\"\n",
            &format!("element = \"hermite\"\n{mesh_extra}"),
        ) + unload
    };
    let text = with("", "\n[unload]\nmethod = \"fixed-point\"\n");
    let e = prepare(&text, path)
        .err()
        .expect("[unload] without a loaded mesh");
    assert_eq!(e.line, mamma_scene::find_line(&text, "method"), "{e}");
    let text = with(
        "state = \"loaded\"\n",
        "\n[unload]\nmethod = \"fixed-point\"\n[unload.fixed_point]\ntolerance = 1e-9\n",
    );
    let p = prepare(&text, path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(p.scene.mesh.state, MeshState::Loaded);
    let u = p.scene.unload.unwrap();
    assert_eq!(u.method, mamma_unload::Method::FixedPoint);
    assert_eq!(u.fixed_point.tolerance, 1e-9);
    let text = with("state = \"imaged\"\n", "");
    let e = Scene::from_str_at(&text, path)
        .err()
        .expect("unknown state");
    assert!(e.message.contains("imaged"), "{e}");
}
