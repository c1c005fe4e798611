//! `[[materials]]` and `[[regions]]`: parsing (unknown fields rejected), building through
//! `Problem::with_regions` (precedence, volumes, per-material incompressibility), the typed and
//! located errors, NIfTI label volumes relative to the scene file, and the attenuation map.

use mamma_hermite::{LabelVolume, RegionError};
use mamma_mechanics::Incompressibility;
use mamma_scene::{RegionIssue, RegionSceneError, Scene, TissueClass};
use nalgebra::Vector3;
use std::path::Path;

/// A 2 x 1 x 1 trilinear block `[0, 80] x [0, 120] x [0, 160]` mm (exact element volumes), no
/// loads, followed by `extra`.
fn block(extra: &str) -> String {
    format!(
        r#"
[mesh]
generator = "box"
size = [0.080, 0.120, 0.160]
elements = [2, 1, 1]
element = "lagrange"

[material]
law = "neo-hookean"
c1 = 426.0

[[boundary]]
type = "fixed"
faces = "x_min"
{extra}"#
    )
}

const STIFF: &str = r#"
[[materials]]
name = "stiff"
law = "neo-hookean"
c1 = 2130.0
tissue = "carcinoma"
"#;

fn prepare(text: &str, path: &Path) -> Result<mamma_scene::Prepared, mamma_scene::SceneError> {
    Scene::from_str_at(text, path)?.prepare(text, path)
}

/// The typed error of the regions of a scene that parses and builds otherwise.
fn region_error(text: &str, path: &Path) -> RegionSceneError {
    let scene = Scene::from_str_at(text, path).unwrap_or_else(|e| panic!("{e}"));
    let mesh = scene
        .mesh
        .build(path.parent().unwrap_or(Path::new(".")))
        .unwrap();
    let material = scene.material.build().unwrap();
    let problem = mamma_mechanics::Problem::builder(mesh, material)
        .build()
        .unwrap();
    scene
        .apply_regions(problem, text, path)
        .err()
        .expect("a region error")
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

#[test]
fn a_box_region_on_an_element_boundary_gets_exactly_half_the_volume() {
    let text = block(&format!(
        "{STIFF}
[[regions]]
name = \"right half\"
material = \"stiff\"
select = \"box\"
min = [0.040, -1.0, -1.0]
max = [1.0, 1.0, 1.0]
"
    ));
    let p = prepare(&text, Path::new("half.toml")).unwrap_or_else(|e| panic!("{e}"));
    let t = p.problem.tissues().expect("regions built");
    assert_eq!(t.names(), ["default", "stiff"]);
    let half = 0.040 * 0.120 * 0.160;
    for v in t.reference_volumes() {
        assert!((v - half).abs() < 1e-15, "{v} against {half}");
    }
    // the volume average of mu0 = 2 c1: (852 + 4260) / 2
    assert!((p.problem.shear_modulus() - 2556.0).abs() < 1e-9);
    // a point of element 1 is stiff, element 0 default
    assert_eq!(p.problem.tissue_at(1, [0.5; 3]), 1);
    assert_eq!(p.problem.tissue_at(0, [0.5; 3]), 0);
}

#[test]
fn a_later_region_overrides_an_earlier_one_and_default_can_be_assigned() {
    let text = block(&format!(
        "{STIFF}
[[regions]]
name = \"all\"
material = \"stiff\"
select = \"half-space\"
point = [0.0, 0.0, 0.0]
normal = [1.0, 0.0, 0.0]

[[regions]]
name = \"back to default\"
material = \"default\"
select = \"elements\"
elements = [0]
"
    ));
    let p = prepare(&text, Path::new("order.toml")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(p.problem.tissue_at(0, [0.5; 3]), 0);
    assert_eq!(p.problem.tissue_at(1, [0.5; 3]), 1);
}

#[test]
fn a_material_takes_the_scene_incompressibility_unless_it_has_its_own() {
    let text = block(&format!(
        "{STIFF}
[[materials]]
name = \"soft\"
law = \"mooney-rivlin\"
c1 = 200.0
c2 = 10.0
incompressibility = {{ mode = \"penalty\", kappa_over_mu = 100.0 }}

[[regions]]
name = \"r\"
material = \"soft\"
select = \"elements\"
elements = [0]

[[regions]]
name = \"s\"
material = \"stiff\"
select = \"elements\"
elements = [1]
"
    ));
    let scene = Scene::from_str_at(&text, Path::new("inc.toml")).unwrap();
    assert_eq!(scene.materials[0].incompressibility, None);
    assert!(matches!(
        scene.materials[1].incompressibility,
        Some(Incompressibility::Penalty { kappa_over_mu, .. }) if kappa_over_mu == 100.0
    ));
    let p = scene.prepare(&text, Path::new("inc.toml")).unwrap();
    assert!(!p.problem.law_at(0, 0).mixed, "soft is a penalty material");
    assert!(
        p.problem.law_at(1, 0).mixed,
        "stiff follows the scene: mixed"
    );
    assert!(p.problem.law_at(0, 0).penalty.is_some());
}

#[test]
fn unknown_fields_in_materials_and_regions_are_rejected_with_their_line() {
    let path = Path::new("unknown.toml");
    let bad_material = block(&STIFF.replace("tissue", "colour = 1\ntissue"));
    let e = Scene::from_str_at(&bad_material, path)
        .err()
        .expect("colour");
    assert!(e.message.contains("colour"), "{}", e.message);
    let bad_region = block(&format!(
        "{STIFF}
[[regions]]
name = \"t\"
material = \"stiff\"
select = \"sphere\"
centre = [0.0, 0.0, 0.0]
radius = 0.01
colour = 3
"
    ));
    let e = Scene::from_str_at(&bad_region, path).err().expect("colour");
    assert!(e.message.contains("colour"), "{}", e.message);
    println!("{e}");
    assert_eq!(e.line, Some(line_of(&bad_region, "colour")), "{e}");
    let mixed_with_kappa = block(&STIFF.replace(
        "tissue",
        "incompressibility = { mode = \"mixed\", kappa_over_mu = 3.0 }\ntissue",
    ));
    let e = Scene::from_str_at(&mixed_with_kappa, path)
        .err()
        .expect("kappa with mixed");
    assert!(e.message.contains("kappa_over_mu"), "{}", e.message);
    assert_eq!(e.line, Some(line_of(&mixed_with_kappa, "mode = \"mixed\"")));
    let bad_class = block(&STIFF.replace("carcinoma", "bone"));
    assert!(Scene::from_str_at(&bad_class, path).is_err());
}

#[test]
fn an_unknown_material_is_typed_and_located() {
    let text = block(&format!(
        "{STIFF}
[[regions]]
name = \"t\"
material = \"stif\"
select = \"sphere\"
centre = [0.0, 0.0, 0.0]
radius = 0.01
"
    ));
    let path = Path::new("unknown-material.toml");
    let e = region_error(&text, path);
    assert_eq!(e.line, Some(line_of(&text, "material = \"stif\"")));
    match &e.issue {
        RegionIssue::UnknownMaterial {
            region, material, ..
        } => assert_eq!((region.as_str(), material.as_str()), ("t", "stif")),
        other => panic!("{other:?}"),
    }
    // the same through prepare, as a located SceneError
    let s = prepare(&text, path).err().expect("unknown material");
    assert_eq!(s.line, e.line);
}

#[test]
fn a_region_that_selects_nothing_is_typed_and_located() {
    let text = block(&format!(
        "{STIFF}
[[regions]]
name = \"outside\"
material = \"stiff\"
select = \"sphere\"
centre = [1.0, 1.0, 1.0]
radius = 0.01
"
    ));
    let e = region_error(&text, Path::new("empty.toml"));
    assert!(
        matches!(&e.issue, RegionIssue::Region(RegionError::EmptyRegion { region }) if region == "outside"),
        "{e}"
    );
    assert_eq!(e.line, Some(line_of(&text, "radius = 0.01")));
}

#[test]
fn a_missing_material_field_and_a_duplicate_material_are_typed() {
    let no_material = block(
        "
[[regions]]
name = \"t\"
select = \"elements\"
elements = [0]
",
    );
    let e = region_error(&no_material, Path::new("m.toml"));
    assert!(matches!(e.issue, RegionIssue::MaterialField { .. }), "{e}");
    let twice = block(&format!("{STIFF}{STIFF}"));
    let e = region_error(&twice, Path::new("m.toml"));
    assert!(
        matches!(&e.issue, RegionIssue::DuplicateMaterial { name } if name == "stiff"),
        "{e}"
    );
    let bad_law = block(&STIFF.replace("2130.0", "-1.0"));
    let e = region_error(&bad_law, Path::new("m.toml"));
    assert!(
        matches!(e.issue, RegionIssue::InvalidMaterial { .. }),
        "{e}"
    );
}

/// A scratch directory of this test binary.
fn scratch(name: &str) -> tempfile::TempDir {
    let dir = tempfile::Builder::new()
        .prefix(&format!("mamma-scene-regions-{name}-"))
        .tempdir()
        .unwrap();
    dir
}

/// Labels on 5 mm voxels over `[lo, hi]` (m): 1 for x < 40 mm, 2 above; `extra` labels the
/// voxel containing the origin.
fn write_labels(path: &Path, lo: f64, hi: [f64; 3], origin_label: i64) {
    let h = 0.005;
    let dims = hi.map(|m| ((m - lo) / h).round() as usize + 1);
    let v = LabelVolume::from_fn(Vector3::repeat(lo), [h; 3], dims, |x| {
        if x.norm() < 1e-9 {
            origin_label
        } else if x.x < 0.040 {
            1
        } else {
            2
        }
    })
    .unwrap();
    v.write_nifti(path).unwrap();
}

fn nifti_scene(file: &str, labels: &str) -> String {
    block(&format!(
        "{STIFF}
[[regions]]
name = \"segmentation\"
select = \"nifti\"
file = \"{file}\"
labels = [{labels}]
"
    ))
}

#[test]
fn a_nifti_label_volume_beside_the_scene_assigns_materials() {
    let tmp = scratch("ok");
    let dir = tmp.path().to_path_buf();
    // voxel centres at 0, 5, ..., 160 mm: every point within half a voxel
    write_labels(&dir.join("labels.nii"), 0.0, [0.080, 0.120, 0.160], 1);
    let text = nifti_scene(
        "labels.nii",
        "{ label = 1, material = \"default\" }, { label = 2, material = \"stiff\" }",
    );
    let path = dir.join("scene.toml");
    let p = prepare(&text, &path).unwrap_or_else(|e| panic!("{e}"));
    let t = p.problem.tissues().unwrap();
    let half = 0.040 * 0.120 * 0.160;
    assert!((t.reference_volumes()[1] - half).abs() < 1e-15);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_unknown_label_and_an_uncovered_mesh_are_typed() {
    let tmp = scratch("bad");
    let dir = tmp.path().to_path_buf();
    write_labels(&dir.join("labels.nii"), 0.0, [0.080, 0.120, 0.160], 7);
    let text = nifti_scene(
        "labels.nii",
        "{ label = 1, material = \"default\" }, { label = 2, material = \"stiff\" }",
    );
    let e = region_error(&text, &dir.join("scene.toml"));
    assert!(
        matches!(
            e.issue,
            RegionIssue::Region(RegionError::UnknownLabel { label: 7, .. })
        ),
        "{e}"
    );
    assert_eq!(e.line, Some(line_of(&text, "file = ")));
    // a volume that ends at y = 60 mm does not cover the block
    write_labels(&dir.join("short.nii"), 0.0, [0.080, 0.060, 0.160], 1);
    let text = nifti_scene(
        "short.nii",
        "{ label = 1, material = \"default\" }, { label = 2, material = \"stiff\" }",
    );
    let e = region_error(&text, &dir.join("scene.toml"));
    assert!(
        matches!(e.issue, RegionIssue::Region(RegionError::NotCovered { .. })),
        "{e}"
    );
    let e = region_error(&nifti_scene("missing.nii", ""), &dir.join("scene.toml"));
    assert!(
        matches!(e.issue, RegionIssue::Region(RegionError::LabelFile { .. })),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_attenuation_map_takes_the_classes_and_explicit_values() {
    let text = format!(
        "default_tissue = \"gland\"\n{}",
        block(&format!(
            "{STIFF}
[[materials]]
name = \"custom\"
law = \"neo-hookean\"
c1 = 426.0
attenuation = 50.0

[[regions]]
name = \"a\"
material = \"stiff\"
select = \"elements\"
elements = [1]

[[regions]]
name = \"b\"
material = \"custom\"
select = \"box\"
min = [0.0, 0.0, 0.0]
max = [0.040, 0.120, 0.080]
"
        ))
    );
    let path = Path::new("mu.toml");
    let p = prepare(&text, path).unwrap_or_else(|e| panic!("{e}"));
    let map = p.scene.attenuation_map(&p.problem).unwrap();
    assert_eq!(map.mu(0), TissueClass::Gland.mu());
    assert_eq!(map.mu(1), TissueClass::Carcinoma.mu());
    assert_eq!(map.mu(2), 50.0);
    let homogeneous = prepare(&block(""), path).unwrap();
    let map = homogeneous
        .scene
        .attenuation_map(&homogeneous.problem)
        .unwrap();
    assert!(map.is_homogeneous());
    assert_eq!(map.mu(0), TissueClass::Fat.mu());
}

/// `interface = "c0"` on an element-set region versions the derivatives across its boundary (a
/// Hermite 2 x 1 x 1 block split at x = 40 mm: 4 nodes x 4 derivatives across), and is refused,
/// typed and located, on a region that does not select elements or names an element the mesh
/// does not have.
#[test]
fn a_c0_interface_versions_the_element_set_boundary_and_is_typed_elsewhere() {
    let hermite = |regions: &str| {
        block(&format!("{STIFF}{regions}"))
            .replace("element = \"lagrange\"", "element = \"hermite\"")
    };
    let elements = |interface: &str| {
        hermite(&format!(
            "
[[regions]]
name = \"right half\"
material = \"stiff\"
select = \"elements\"
elements = [1]
{interface}
"
        ))
    };
    let path = Path::new("c0.toml");
    let dofs = |text: &str| {
        prepare(text, path)
            .unwrap_or_else(|e| panic!("{e}"))
            .problem
            .mesh
            .n_dofs()
    };
    assert_eq!(
        dofs(&elements("interface = \"c0\"")),
        dofs(&elements("")) + 16
    );
    assert_eq!(dofs(&elements("interface = \"c1\"")), dofs(&elements("")));
    let typed = |text: &str| {
        let scene = Scene::from_str_at(text, path).unwrap_or_else(|e| panic!("{e}"));
        let mesh = scene.mesh.build(Path::new(".")).unwrap();
        scene
            .version_interfaces(mesh, text, path)
            .err()
            .expect("an error")
    };
    let sphere = hermite(
        "
[[regions]]
name = \"ball\"
material = \"stiff\"
select = \"sphere\"
centre = [0.04, 0.06, 0.08]
radius = 0.01
interface = \"c0\"
",
    );
    let e = typed(&sphere);
    assert!(matches!(&e.issue, RegionIssue::InterfaceNeedsElements { region } if region == "ball"));
    assert_eq!(e.line, Some(line_of(&sphere, "interface")));
    let outside = elements("interface = \"c0\"").replace("elements = [1]", "elements = [1, 7]");
    let e = typed(&outside);
    assert!(matches!(
        &e.issue,
        RegionIssue::ElementOutOfRange {
            element: 7,
            elements: 2,
            ..
        }
    ));
    assert_eq!(e.line, Some(line_of(&outside, "elements = [1, 7]")));
}
