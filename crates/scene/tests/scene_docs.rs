//! docs/scenes.md cannot rot: every code block fenced as ` ```toml scene ` (there and in
//! docs/quickstart.md) is a complete scene that parses, validates and sets up (mesh, problem,
//! contact, solver); every field and variant name of the scene-file types appears in the page;
//! the example scenes set up too and are described there.

use mamma_contact::{ContactSettings, PlateSpec};
use mamma_hermite::MeshSpec;
use mamma_material::MaterialSpec;
use mamma_mechanics::{
    BoundaryCondition, Gravity, Incompressibility, Solver, SolverSettings, Traction,
};
use mamma_scene::regions::{MATERIAL_ENTRY_FIELDS, REGION_ENTRY_FIELDS};
use mamma_scene::{
    LabelMaterial, MeshFileSpec, MeshSection, MirrorCopies, OutputSpec, RegionSelector, Scene,
    TissueClass, TrackedPoint,
};
use serde::de::DeserializeOwned;
use std::fs;
use std::path::{Path, PathBuf};

/// The workspace root (docs/, examples/).
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn docs() -> String {
    fs::read_to_string(root().join("docs/scenes.md")).expect("docs/scenes.md")
}

/// The ` ```toml scene ` blocks: (1-based line of the fence, text).
fn scene_blocks(doc: &str) -> Vec<(usize, String)> {
    let mut blocks = Vec::new();
    let mut current: Option<(usize, String)> = None;
    for (i, line) in doc.lines().enumerate() {
        let t = line.trim();
        match current.as_mut() {
            None if t.starts_with("```") => {
                let info: Vec<&str> = t.trim_start_matches('`').split_whitespace().collect();
                if info == ["toml", "scene"] {
                    current = Some((i + 1, String::new()));
                }
            }
            None => {}
            Some(_) if t == "```" => blocks.push(current.take().unwrap()),
            Some((_, text)) => {
                text.push_str(line);
                text.push('\n');
            }
        }
    }
    assert!(current.is_none(), "unterminated ```toml scene block");
    blocks
}

/// Parse, validate and set up a scene up to the solver (no solve); returns a one-line summary.
fn set_up(text: &str, path: &Path) -> String {
    let scene = Scene::from_str_at(text, path).unwrap_or_else(|e| panic!("{e}"));
    let name = scene.name.clone().unwrap_or_else(|| "(unnamed)".into());
    let prepared = scene.prepare(text, path).unwrap_or_else(|e| panic!("{e}"));
    let contributions = prepared
        .contributions(text, path)
        .unwrap_or_else(|e| panic!("{e}"));
    let n_contrib = contributions.len();
    let solver = Solver::new(&prepared.problem, contributions)
        .unwrap_or_else(|e| panic!("{}: solver set-up: {e}", path.display()));
    let mesh = &prepared.problem.mesh;
    format!(
        "{name}: {} elements, {} mesh dofs, {} free unknowns, {} contact set(s)",
        mesh.n_elements(),
        mesh.n_dofs(),
        solver.assembler().layout.n_free,
        n_contrib
    )
}

#[test]
fn every_scene_block_in_the_docs_sets_up() {
    for (page, at_least) in [("docs/scenes.md", 4), ("docs/quickstart.md", 1)] {
        let doc = fs::read_to_string(root().join(page)).expect(page);
        let blocks = scene_blocks(&doc);
        assert!(
            blocks.len() >= at_least,
            "{page}: only {} scene blocks",
            blocks.len()
        );
        for (line, text) in &blocks {
            let path = PathBuf::from(format!("{page} (block at line {line})"));
            println!("{page}:{line}: {}", set_up(text, &path));
        }
    }
}

#[test]
fn the_example_scenes_set_up_and_are_documented() {
    let doc = docs();
    let dir = root().join("examples/scenes");
    let mut names: Vec<PathBuf> = fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    names.sort();
    assert_eq!(names.len(), 12, "{names:?}");
    for path in &names {
        let text = fs::read_to_string(path).unwrap();
        println!("{}: {}", path.display(), set_up(&text, path));
        let file = path.file_name().unwrap().to_string_lossy();
        assert!(
            doc.contains(&format!("`{file}`")),
            "docs/scenes.md does not describe {file}"
        );
    }
}

/// The names serde lists after "expected" in an unknown-field or unknown-variant message.
fn expected_names(message: &str) -> Vec<String> {
    let after = message.split("expected").nth(1).unwrap_or("");
    after
        .split('`')
        .skip(1)
        .step_by(2)
        .map(String::from)
        .collect()
}

/// The fields of `T` (deserialised from the table `base`), from serde's own unknown-field message.
fn fields<T: DeserializeOwned + std::fmt::Debug>(base: &str) -> Vec<String> {
    let text = format!("zz_probe = 1\n{base}");
    let e = toml::from_str::<T>(&text).expect_err("the probe field is rejected");
    let m = e.message();
    assert!(m.contains("unknown field `zz_probe`"), "{m}");
    expected_names(m)
}

/// A table holding one value `v` (to probe the variants of a unit enum).
#[derive(serde::Deserialize, Debug)]
#[allow(dead_code)]
struct Probe<T> {
    v: T,
}

/// Field names given by the type itself (for tables that flatten another type's fields).
fn own(names: &[&str]) -> Vec<String> {
    names.iter().map(|s| s.to_string()).collect()
}

/// The variants of a tagged or unit enum, from serde's unknown-variant message.
fn variants<T: DeserializeOwned + std::fmt::Debug>(text: &str) -> Vec<String> {
    let e = toml::from_str::<T>(text).expect_err("the probe variant is rejected");
    let m = e.message();
    assert!(m.contains("unknown variant `zz_probe`"), "{m}");
    expected_names(m)
}

/// The field names of every table of the schema, by group (the `[[regions]] select` variants'
/// fields included).
fn field_groups() -> Vec<(&'static str, Vec<String>)> {
    let groups: Vec<(&str, Vec<String>)> = vec![
        ("top level", fields::<Scene>("")),
        ("[mesh] box", fields::<MeshSpec>("generator = \"box\"")),
        (
            "[mesh] phantom",
            fields::<MeshSpec>("generator = \"phantom\""),
        ),
        (
            "[material] neo-hookean",
            fields::<MaterialSpec>("law = \"neo-hookean\""),
        ),
        (
            "[material] mooney-rivlin",
            fields::<MaterialSpec>("law = \"mooney-rivlin\""),
        ),
        ("[material] yeoh", fields::<MaterialSpec>("law = \"yeoh\"")),
        (
            "[material] veronda-westmann",
            fields::<MaterialSpec>("law = \"veronda-westmann\""),
        ),
        (
            "[material] exponential",
            fields::<MaterialSpec>("law = \"exponential\""),
        ),
        (
            "[incompressibility] penalty",
            fields::<Incompressibility>("mode = \"penalty\""),
        ),
        (
            "[[boundary]] fixed",
            fields::<BoundaryCondition>("type = \"fixed\""),
        ),
        (
            "[[boundary]] symmetry",
            fields::<BoundaryCondition>("type = \"symmetry\""),
        ),
        (
            "[[boundary]] displacement",
            fields::<BoundaryCondition>("type = \"displacement\""),
        ),
        ("[gravity]", fields::<Gravity>("")),
        ("[[traction]]", fields::<Traction>("")),
        ("[[plates]]", fields::<PlateSpec>("")),
        ("[contact]", fields::<ContactSettings>("")),
        ("[solver]", fields::<SolverSettings>("")),
        ("[[points]]", fields::<TrackedPoint>("")),
        ("[output]", fields::<OutputSpec>("")),
        ("[[materials]]", own(&MATERIAL_ENTRY_FIELDS)),
        ("[[regions]]", own(&REGION_ENTRY_FIELDS)),
        ("[[regions]] labels", fields::<LabelMaterial>("")),
        ("[mesh] file", fields::<MeshFileSpec>("file = \"m.json\"")),
        ("[unload]", fields::<mamma_unload::UnloadSettings>("")),
        (
            "[unload.fixed_point]",
            fields::<mamma_unload::FixedPoint>(""),
        ),
    ];
    let selectors = variants::<RegionSelector>("select = \"zz_probe\"");
    let groups: Vec<(&str, Vec<String>)> = groups
        .into_iter()
        .chain(selectors.iter().map(|v| {
            let base = format!("select = \"{v}\"");
            ("[[regions]] select", fields::<RegionSelector>(&base))
        }))
        .collect();
    groups
}

/// The variant names of every enum of the schema, by the key that selects them.
fn variant_kinds() -> Vec<(&'static str, Vec<String>)> {
    vec![
        (
            "generator",
            variants::<MeshSpec>("generator = \"zz_probe\""),
        ),
        (
            "element",
            variants::<MeshSpec>(
                "generator = \"box\"\nsize = [1.0, 1.0, 1.0]\nelements = [1, 1, 1]\nelement = \"zz_probe\"",
            ),
        ),
        (
            "part",
            variants::<MeshSpec>("generator = \"phantom\"\npart = \"zz_probe\""),
        ),
        (
            "state",
            variants::<MeshSection>("file = \"m.json\"\nstate = \"zz_probe\""),
        ),
        (
            "format",
            variants::<MeshSection>("file = \"m.json\"\nformat = \"zz_probe\""),
        ),
        (
            "method",
            variants::<mamma_unload::UnloadSettings>("method = \"zz_probe\""),
        ),
        (
            "acceleration",
            variants::<mamma_unload::FixedPoint>("acceleration = { kind = \"zz_probe\" }"),
        ),
        ("law", variants::<MaterialSpec>("law = \"zz_probe\"")),
        ("mode", variants::<Incompressibility>("mode = \"zz_probe\"")),
        (
            "form",
            variants::<Incompressibility>(
                "mode = \"penalty\"\nkappa_over_mu = 1.0\nform = \"zz_probe\"",
            ),
        ),
        ("type", variants::<BoundaryCondition>("type = \"zz_probe\"")),
        (
            "tangent",
            variants::<SolverSettings>("tangent = \"zz_probe\""),
        ),
        (
            "newton",
            variants::<SolverSettings>("newton = \"zz_probe\""),
        ),
        (
            "ordering",
            variants::<SolverSettings>("ordering = \"zz_probe\""),
        ),
        (
            "select",
            variants::<RegionSelector>("select = \"zz_probe\""),
        ),
        ("tissue", variants::<Probe<TissueClass>>("v = \"zz_probe\"")),
        (
            "copies",
            variants::<Probe<MirrorCopies>>("v = \"zz_probe\""),
        ),
    ]
}

#[test]
fn every_field_and_variant_is_documented() {
    let doc = docs();
    let groups = field_groups();
    let kinds = variant_kinds();
    let mut missing = Vec::new();
    let mut n = 0;
    for (group, names) in &groups {
        assert!(!names.is_empty(), "{group}: no fields found");
        for f in names {
            n += 1;
            // a field is named as `f`, or as the table `[f]` / `[[f]]` it introduces
            let named = [format!("`{f}`"), format!("`[{f}]`"), format!("`[[{f}]]`")];
            if !named.iter().any(|n| doc.contains(n)) {
                missing.push(format!("{group}: field `{f}`"));
            }
        }
    }
    for (kind, names) in &kinds {
        assert!(names.len() >= 2, "{kind}: {names:?}");
        for v in names {
            n += 1;
            if !doc.contains(&format!("\"{v}\"")) {
                missing.push(format!("{kind} = \"{v}\""));
            }
        }
    }
    println!("docs/scenes.md names all {n} fields and variants checked");
    assert!(
        missing.is_empty(),
        "docs/scenes.md does not document:\n{}",
        missing.join("\n")
    );
}
