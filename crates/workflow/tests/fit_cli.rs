//! `mamma fit` and `mamma compare` against a mesh file, as library calls: an ellipsoid stretched
//! away from the template's semi-axes is sampled (quarter, seeded, no noise), fitted from the
//! quarter phantom template, and the written mesh file, report and picture are checked.

use mamma_hermite::{
    Ellipsoid, PhantomPart, PhantomSpec, SampleSettings, read_mesh_file, sample_surface,
};
use mamma_workflow::WorkflowError;
use mamma_workflow::fit::{
    FitOptions, FitSummary, MeshOutFormat, Template, compare, convert_mesh, fit_points,
    is_mesh_file,
};
use nalgebra::Vector3;
use std::fs;
use std::path::{Path, PathBuf};

/// The template phantom's semi-axes and the sampled ellipsoid's (5 % wider, 5 % flatter) \[m\].
const TEMPLATE_AXES: [f64; 3] = [0.040, 0.120, 0.080];
const SHAPE_AXES: [f64; 3] = [0.042, 0.120, 0.076];
/// The level-1 quarter phantom (102 elements since stop 29) fits the sampled ellipsoid to
/// 0.011 mm RMS by the fit's own distances (this test, 2026-12-24). The bound leaves margin for
/// the independent `compare` and is far below the 1.6 mm the template starts at.
const FIT_RMS_BOUND_M: f64 = 0.2e-3;

fn scratch(name: &str) -> tempfile::TempDir {
    let dir = tempfile::Builder::new()
        .prefix(&format!("mamma-fit-{name}-"))
        .tempdir()
        .unwrap();
    dir
}

/// The quarter `x >= 0, z >= 0` of a sampled ellipsoid, as CSV in `dir`.
fn cloud(dir: &Path) -> PathBuf {
    let c = sample_surface(
        &Ellipsoid {
            semi_axes: SHAPE_AXES,
        },
        &SampleSettings {
            points: 1500,
            seed: 7,
            ..SampleSettings::default()
        },
    );
    let mut s = String::from("x,y,z\n");
    for p in &c.points {
        let q = Vector3::new(p.x.abs(), p.y, p.z.abs());
        s.push_str(&format!("{},{},{}\n", q.x, q.y, q.z));
    }
    let path = dir.join("cloud.csv");
    fs::write(&path, s).unwrap();
    path
}

fn fit(dir: &Path) -> (PathBuf, FitSummary) {
    let points = cloud(dir);
    let template = Template::Phantom {
        semi_axes: TEMPLATE_AXES,
        part: PhantomPart::Quarter,
        level: 1,
    };
    let out = dir.join("meshes/fitted.mesh.json");
    let s = fit_points(&FitOptions::new(&points, template, &out)).unwrap_or_else(|e| panic!("{e}"));
    (points, s)
}

#[test]
fn a_fit_writes_the_mesh_its_report_and_picture_and_compares_against_the_cloud() {
    let tmp = scratch("ellipsoid");
    let dir = tmp.path().to_path_buf();
    let (points, s) = fit(&dir);
    let first = s.iterations.first().unwrap();
    let last = s.iterations.last().unwrap();
    println!(
        "rms {:.4} -> {:.4} mm over {} iterations, min det J {:.3e}, scaled {:.3}",
        first.rms * 1e3,
        last.rms * 1e3,
        s.iterations.len(),
        s.min_det_j,
        s.min_scaled_jacobian
    );
    assert!(first.rms > 5.0 * FIT_RMS_BOUND_M, "the template starts off");
    assert!(s.min_det_j > 0.0 && s.min_scaled_jacobian > 0.0);
    let mesh = read_mesh_file(&s.mesh).unwrap();
    assert_eq!(
        mesh.n_elements(),
        PhantomSpec::level(PhantomPart::Quarter, 1).n_elements()
    );
    // the report on disk is the summary returned
    let written: FitSummary =
        serde_json::from_str(&fs::read_to_string(&s.report).unwrap()).unwrap();
    assert_eq!(written, s);
    let png = fs::read(&s.picture).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    // compare: the mesh file's reference skin, independently of the fit's own distances
    assert!(is_mesh_file(&s.mesh));
    let c = compare(&s.mesh, &points).unwrap();
    assert_eq!(c.points, 1500);
    assert!(c.rms < FIT_RMS_BOUND_M, "rms {:e} m", c.rms);
    the_fitted_mesh_converts_to_cmiss_and_back_unchanged(&dir, &s.mesh);
}

/// `mamma convert` to the CMISS pair and back: the same mesh but for the face sets (exelem
/// carries none).
fn the_fitted_mesh_converts_to_cmiss_and_back_unchanged(dir: &Path, mesh_file: &Path) {
    let cmiss = convert_mesh(mesh_file, &dir.join("cmiss/fitted.exelem")).unwrap();
    assert_eq!(cmiss.format, MeshOutFormat::Cmiss);
    assert_eq!(
        cmiss.written,
        [
            dir.join("cmiss/fitted.exnode"),
            dir.join("cmiss/fitted.exelem")
        ]
    );
    let original = read_mesh_file(mesh_file).unwrap();
    assert_eq!(
        (cmiss.elements, cmiss.nodes),
        (original.n_elements(), original.n_nodes())
    );
    let back = convert_mesh(&cmiss.written[0], &dir.join("back.mesh.json")).unwrap();
    assert_eq!(back.format, MeshOutFormat::Mamma);
    let geometry = |m: &mamma_hermite::Mesh| {
        let mut text = mamma_hermite::mesh_to_json(m);
        text.truncate(text.find("\"face_sets\"").unwrap());
        text
    };
    let read_back = read_mesh_file(&back.written[0]).unwrap();
    assert_eq!(geometry(&read_back), geometry(&original));
    // the face sets travel as cmgui face groups
    assert_eq!(read_back.face_sets(), original.face_sets());
}

#[test]
fn compare_needs_a_skin_and_fit_needs_points() {
    let tmp = scratch("noskin");
    let dir = tmp.path().to_path_buf();
    let block = mamma_hermite::BoxSpec {
        size: [0.1, 0.1, 0.1],
        elements: [1, 1, 1],
        origin: [0.0; 3],
        grading: Default::default(),
    }
    .build(mamma_hermite::ElementKind::Hermite)
    .unwrap();
    let file = dir.join("block.mesh.json");
    mamma_hermite::write_mesh_file(&block, &file).unwrap();
    let points = cloud(&dir);
    let Err(e) = compare(&file, &points) else {
        panic!("a mesh without skin")
    };
    assert!(matches!(e, WorkflowError::NoSkin { .. }), "{e}");
    fs::write(dir.join("empty.csv"), "x,y,z\n").unwrap();
    let opts = FitOptions::new(
        dir.join("empty.csv"),
        Template::File(file.clone()),
        dir.join("out.mesh.json"),
    );
    assert!(fit_points(&opts).is_err());
    assert!(!dir.join("out.mesh.json").exists());
}
