//! `mamma run` end to end on the analytic block (examples/scenes/block.toml): the summary, the
//! VTU files read back with an independent reader (vtkio), atomic output directories, and the
//! single-step tools (`track`, `mammogram`, `compare`) on the saved state.
//!
//! The block (shared/benchmark-scenes.md): 80 x 120 x 160 mm, incompressible neo-Hookean
//! c1 = 426 Pa, symmetry on x = 0, y = 0, z = 0, a frictionless plate normal to x moving from
//! x = 80 mm to 50 mm. Exact solution: homogeneous, stretches 0.625 and 1/sqrt(0.625), nominal
//! stress 2 c1 (0.625 - 0.625^-2), plate force 31.6535 N.

use crate::common::{Scratch, example, json, mamma, partials, s, vec3};
use mamma_io::vtu::sample_mesh;
use mamma_scene::Scene;
use mamma_workflow::{RunOptions, Silent, run_scene};
use nalgebra::{Matrix3, Vector3};
use std::collections::BTreeMap;
use std::fs;
use std::path::Path;
use vtkio::model::{Attribute, CellType, DataSet, IOBuffer, Piece, UnstructuredGridPiece};

const C1: f64 = 426.0;
const LX: f64 = 0.625;

/// Lateral stretch of the block.
fn ly() -> f64 {
    1.0 / LX.sqrt()
}

/// The exact deformation gradient.
fn f_exact() -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(LX, ly(), ly()))
}

/// Exact plate force [N]: nominal stress times the reference face area.
fn force_exact() -> f64 {
    2.0 * C1 * (LX - LX.powi(-2)).abs() * 0.120 * 0.160
}

/// Exact hydrostatic pressure [Pa]: sigma = 2 c1 (b - I1/3 I) - p I with sigma_yy = 0.
fn pressure_exact() -> f64 {
    let i1 = LX * LX + 2.0 * ly() * ly();
    2.0 * C1 * (ly() * ly() - i1 / 3.0)
}

/// Exact Cauchy stress sigma_xx [Pa] (the only non-zero component).
fn sigma_xx_exact() -> f64 {
    let i1 = LX * LX + 2.0 * ly() * ly();
    2.0 * C1 * (LX * LX - i1 / 3.0) - pressure_exact()
}

fn quiet_run(out: &Path) -> mamma_workflow::Summary {
    run_scene(&example("block.toml"), &RunOptions::new(out), &Silent)
        .expect("the block solves")
        .summary
}

#[test]
fn block_summary_matches_the_exact_solution() {
    let tmp = Scratch::new("block-summary");
    let out = tmp.join("block");
    let r = mamma(&[
        "run",
        "examples/scenes/block.toml",
        "--out",
        s(&out),
        "--quiet",
    ]);
    r.success();
    // the end-of-run table: status, the plate's force, the tracked point
    assert!(r.stdout.contains("converged"), "{}", r.stdout);
    let plate = r
        .stdout
        .lines()
        .find(|l| l.trim_start().starts_with("plate "));
    let force: f64 = plate
        .and_then(|l| l.split_whitespace().nth(2))
        .and_then(|f| f.parse().ok())
        .unwrap_or_else(|| panic!("no plate row in\n{}", r.stdout));
    assert!((force - force_exact()).abs() < 1e-3, "{}", r.stdout);
    assert!(r.stdout.contains("corner"), "{}", r.stdout);

    let sum = json(&out.join("summary.json"));
    for key in [
        "status",
        "dofs",
        "load_steps",
        "newton_iterations",
        "wall_time_s",
        "volume_ratio",
        "plates",
        "points",
        "reactions",
        "iterations",
    ] {
        assert!(sum.get(key).is_some(), "summary.json lacks `{key}`: {sum}");
    }
    assert_eq!(sum["status"], "converged");
    let dofs = sum["dofs"].as_u64().unwrap();
    let steps = sum["load_steps"].as_u64().unwrap();
    let its = sum["newton_iterations"].as_u64().unwrap();
    let wall = sum["wall_time_s"].as_f64().unwrap();
    assert!(dofs > 0 && steps >= 1 && its >= steps && wall > 0.0);

    let plates = sum["plates"].as_array().unwrap();
    assert_eq!(plates.len(), 1);
    assert_eq!(plates[0]["name"], "plate");
    let force = Vector3::from(vec3(&plates[0]["force"]));
    let normal = plates[0]["normal_force"].as_f64().unwrap();
    let exact = force_exact();
    println!(
        "block: {dofs} dofs, {steps} load steps, {its} Newton iterations, {wall:.3} s; plate force |F| = {:.6} N, normal {normal:.6} N, exact {exact:.6} N (rel. error {:.2e})",
        force.norm(),
        force.norm() / exact - 1.0
    );
    assert!((exact - 31.6535).abs() < 1e-4, "exact force {exact}");
    assert!((force.norm() / exact - 1.0).abs() < 1e-3);
    assert!((normal / exact - 1.0).abs() < 1e-3);
    // the body pushes the plate (normal -x, into the body) along +x
    assert!(force.x > 0.0 && force.y.abs() < 1e-6 && force.z.abs() < 1e-6);

    let v = sum["volume_ratio"].as_f64().unwrap();
    println!("block: V/V0 - 1 = {:.2e}", v - 1.0);
    assert!((v - 1.0).abs() < 1e-6);

    let points = sum["points"].as_array().unwrap();
    assert_eq!(points.len(), 1);
    assert_eq!(points[0]["name"], "corner");
    assert_eq!(vec3(&points[0]["material"]), [0.080, 0.120, 0.160]);
    let d = Vector3::from(vec3(&points[0]["deformed"]));
    let e = Vector3::new(0.050, 0.120 * ly(), 0.160 * ly());
    println!(
        "block: corner -> ({:.6}, {:.6}, {:.6}) m, error {:.2e} m",
        d.x,
        d.y,
        d.z,
        (d - e).norm()
    );
    assert!((d - e).norm() < 1e-6);

    // the reaction of the x = 0 symmetry plane balances the plate
    let rx = vec3(&sum["reactions"][0]["force"]);
    assert_eq!(sum["reactions"][0]["faces"], "x_min");
    assert!((rx[0] - force.x).abs() < 1e-6 * exact, "{rx:?}");

    // the other outputs
    for f in ["state.json", "result.vtu", "reference.vtu", "result.pvd"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let pvd = fs::read_to_string(out.join("result.pvd")).unwrap();
    assert!(pvd.contains("reference.vtu") && pvd.contains("result.vtu"));
    assert!(partials(&tmp.0).is_empty());
}

fn read_piece(path: &Path) -> UnstructuredGridPiece {
    let vtk = vtkio::Vtk::import(path).unwrap_or_else(|e| panic!("vtkio reads {path:?}: {e:?}"));
    match vtk.data {
        DataSet::UnstructuredGrid { mut pieces, .. } => {
            assert_eq!(pieces.len(), 1);
            match pieces.remove(0) {
                Piece::Inline(p) => *p,
                other => panic!("expected an inline piece, got {other:?}"),
            }
        }
        other => panic!("expected an unstructured grid, got {other:?}"),
    }
}

/// Name -> (components, values) of point data.
fn point_arrays(piece: &UnstructuredGridPiece) -> BTreeMap<String, (u32, Vec<f64>)> {
    piece
        .data
        .point
        .iter()
        .map(|a| match a {
            Attribute::DataArray(d) => (
                d.name.clone(),
                (
                    d.elem.num_comp(),
                    d.data.clone().cast_into::<f64>().unwrap(),
                ),
            ),
            Attribute::Field { name, .. } => panic!("unexpected field attribute {name}"),
        })
        .collect()
}

fn points(piece: &UnstructuredGridPiece) -> Vec<Vector3<f64>> {
    match &piece.points {
        IOBuffer::F64(v) => v
            .chunks(3)
            .map(|c| Vector3::new(c[0], c[1], c[2]))
            .collect(),
        other => panic!("expected Float64 points, got {:?}", other.scalar_type()),
    }
}

#[test]
fn vtu_files_read_back_with_vtkio() {
    let tmp = Scratch::new("block-vtu");
    let out = tmp.join("block");
    let summary = quiet_run(&out);
    assert_eq!(summary.status, mamma_workflow::RunStatus::Converged);

    // the mesh and sampling the scene asks for
    let path = example("block.toml");
    let text = fs::read_to_string(&path).unwrap();
    let scene = Scene::from_str_at(&text, &path).unwrap();
    let n = scene.output.vtu_subdivisions;
    let prepared = scene.prepare(&text, &path).unwrap();
    let mesh = &prepared.problem.mesh;
    let (grid, sources) = sample_mesh(mesh, mesh.geometry(), n).unwrap();
    assert_eq!(grid.n_cells(), mesh.n_elements() * n * n * n);

    let reference = read_piece(&out.join("reference.vtu"));
    let result = read_piece(&out.join("result.vtu"));
    for piece in [&reference, &result] {
        assert_eq!(piece.num_points(), grid.n_points());
        assert_eq!(piece.cells.types.len(), grid.n_cells());
        assert!(piece.cells.types.iter().all(|t| *t == CellType::Hexahedron));
        let (conn, _) = piece.cells.cell_verts.clone().into_xml();
        let conn: Vec<usize> = conn.iter().map(|&c| c as usize).collect();
        assert_eq!(conn, grid.cells().as_flattened(), "connectivity");
    }
    let x0 = points(&reference);
    for (p, g) in x0.iter().zip(grid.points()) {
        assert_eq!(p.as_slice(), g, "reference points bit for bit");
    }
    for (p, &(e, xi)) in x0.iter().zip(&sources) {
        assert!((p - mesh.point(e, xi)).norm() < 1e-15);
    }

    // the arrays and their component counts
    let arrays = point_arrays(&result);
    let expected = [
        ("displacement", 3),
        ("J", 1),
        ("cauchy_stress", 9),
        ("pressure", 1),
        ("contact_pressure", 1),
    ];
    for (name, comps) in expected {
        let (c, v) = arrays
            .get(name)
            .unwrap_or_else(|| panic!("result.vtu lacks `{name}`: {:?}", arrays.keys()));
        assert_eq!(*c, comps, "{name} components");
        assert_eq!(v.len(), comps as usize * grid.n_points(), "{name} length");
    }

    // the values: the homogeneous exact solution at every sample point
    let x = points(&result);
    let f = f_exact();
    let (p_exact, sxx) = (pressure_exact(), sigma_xx_exact());
    let mut worst = [0.0f64; 5];
    for (k, (xr, xd)) in x0.iter().zip(&x).enumerate() {
        worst[0] = worst[0].max((xd - f * xr).norm());
        let u = &arrays["displacement"].1[3 * k..3 * k + 3];
        worst[1] = worst[1].max((Vector3::new(u[0], u[1], u[2]) - (xd - xr)).norm());
        worst[2] = worst[2].max((arrays["J"].1[k] - 1.0).abs());
        let sig = &arrays["cauchy_stress"].1[9 * k..9 * k + 9];
        let mut s_exact = [0.0; 9];
        s_exact[0] = sxx;
        let ds = sig
            .iter()
            .zip(s_exact)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        worst[3] = worst[3].max(ds);
        worst[4] = worst[4].max((arrays["pressure"].1[k] - p_exact).abs());
    }
    println!(
        "result.vtu: {} points, {} cells; max |x - F X| {:.2e} m, |u - (x - X)| {:.2e} m, |J - 1| {:.2e}, |sigma - sigma_exact| {:.2e} Pa (sigma_xx = {sxx:.3} Pa), |p - p_exact| {:.2e} Pa (p = {p_exact:.3} Pa)",
        x.len(),
        grid.n_cells(),
        worst[0],
        worst[1],
        worst[2],
        worst[3],
        worst[4]
    );
    assert!(worst[0] < 1e-6, "positions");
    assert!(worst[1] < 1e-12, "displacement = x - X");
    assert!(worst[2] < 1e-6, "J = 1");
    assert!(worst[3] < 1e-3 * sxx.abs(), "Cauchy stress");
    assert!(worst[4] < 1e-3 * p_exact.abs(), "pressure");

    // contact pressure: |sigma_xx| on the plate face x = 50 mm, 0 elsewhere
    let cp = &arrays["contact_pressure"].1;
    let mut on_plate = 0;
    for (k, xd) in x.iter().enumerate() {
        if (x0[k].x - 0.080).abs() < 1e-12 {
            on_plate += 1;
            assert!(
                (cp[k] / sxx.abs() - 1.0).abs() < 1e-2,
                "contact pressure {} Pa at {xd:?}, expected {} Pa",
                cp[k],
                sxx.abs()
            );
        } else {
            assert_eq!(cp[k], 0.0, "contact pressure off the plate at {xd:?}");
        }
    }
    assert_eq!(on_plate, (n + 1) * (n + 1));
    // the reference file carries the same arrays, zero displacement
    let a0 = point_arrays(&reference);
    assert!(a0["displacement"].1.iter().all(|v| *v == 0.0));
    assert_eq!(a0.len(), expected.len());
}

fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                fs::read(e.path()).unwrap(),
            )
        })
        .collect()
}

#[test]
fn outputs_are_replaced_only_with_force() {
    let tmp = Scratch::new("block-atomic");
    let out = tmp.join("block");
    let args = |force: bool| {
        let mut a = vec!["run", "examples/scenes/block.toml", "--out", s(&out), "-q"];
        if force {
            a.push("--force");
        }
        a
    };
    mamma(&args(false)).success();
    let before = snapshot(&out);
    assert!(before.contains_key("summary.json"));

    // a rerun without --force fails and keeps the old result
    let r = mamma(&args(false));
    r.failure();
    assert!(
        r.stderr.contains("--force") && r.stderr.contains(s(&out)),
        "{}",
        r.stderr
    );
    assert_eq!(snapshot(&out), before, "the old result is untouched");
    assert!(partials(&tmp.0).is_empty(), "{:?}", partials(&tmp.0));

    // a bad scene with --force fails before anything is written
    let bad = tmp.join("bad.toml");
    fs::write(
        &bad,
        fs::read_to_string(example("block.toml"))
            .unwrap()
            .replace("c1 = 426.0", "c1 = -426.0"),
    )
    .unwrap();
    mamma(&["run", s(&bad), "--out", s(&out), "--force", "-q"]).failure();
    assert_eq!(snapshot(&out), before, "the old result is untouched");

    // --force replaces the directory as a whole (a stray file does not survive)
    fs::write(out.join("stray.txt"), "old").unwrap();
    mamma(&args(true)).success();
    let after = snapshot(&out);
    assert!(
        !after.contains_key("stray.txt"),
        "directory replaced, not merged"
    );
    let mut names: Vec<&String> = after.keys().collect();
    names.sort();
    assert_eq!(
        names,
        [
            "reference.vtu",
            "result.pvd",
            "result.vtu",
            "state.json",
            "summary.json"
        ]
    );
    assert_ne!(
        after["summary.json"], before["summary.json"],
        "a new summary (its wall time differs)"
    );
    assert_eq!(
        after["result.vtu"], before["result.vtu"],
        "the solve is deterministic"
    );
    assert!(partials(&tmp.0).is_empty(), "{:?}", partials(&tmp.0));
    let names: Vec<String> = fs::read_dir(&tmp.0)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        names.iter().all(|n| !n.starts_with('.')),
        "no hidden staging left: {names:?}"
    );
}

#[test]
fn track_mammogram_and_compare_on_the_block_state() {
    let tmp = Scratch::new("block-tools");
    let out = tmp.join("block");
    quiet_run(&out);
    let state = out.join("state.json");

    // track: the corner and the centre
    let r = mamma(&[
        "track",
        s(&state),
        "--point",
        "0.08,0.12,0.16",
        "--point",
        "0.04,0.06,0.08",
    ]);
    r.success();
    let t: serde_json::Value = serde_json::from_str(&r.stdout).expect("track prints JSON");
    let t = t.as_array().unwrap();
    assert_eq!(t.len(), 2);
    let f = f_exact();
    for p in t {
        let m = Vector3::from(vec3(&p["material"]));
        let d = Vector3::from(vec3(&p["deformed"]));
        println!(
            "track: ({:.3}, {:.3}, {:.3}) -> ({:.6}, {:.6}, {:.6}) m",
            m.x, m.y, m.z, d.x, d.y, d.z
        );
        assert!((d - f * m).norm() < 1e-6);
    }
    // a point outside the body maps to null
    let r = mamma(&["track", s(&state), "--point", "0.2,0.2,0.2"]);
    r.success();
    assert!(r.stdout.contains("null"), "{}", r.stdout);

    // mammogram: CC (beam along z) of the compressed block, uniform thickness 160/sqrt(0.625) mm
    let png = tmp.join("cc.png");
    mamma(&["mammogram", s(&state), "--view", "cc", "--out", s(&png)]).success();
    let side = json(&tmp.join("cc.json"));
    let det = &side["detector"];
    let (w, h) = (
        det["width"].as_u64().unwrap() as u32,
        det["height"].as_u64().unwrap() as u32,
    );
    let px = det["pixel_size"].as_f64().unwrap();
    let origin = Vector3::from(vec3(&det["origin"]));
    let (u, v) = (
        Vector3::from(vec3(&det["u"])),
        Vector3::from(vec3(&det["v"])),
    );
    let mu = side["tissue_mu"].as_f64().unwrap();
    let thickness = 0.160 * ly();
    let scale = side["attenuation_scale"].as_f64().unwrap();
    assert!(
        (scale / (mu * thickness) - 1.0).abs() < 1e-6,
        "attenuation scale {scale} = mu L = {}",
        mu * thickness
    );
    let img = image::open(&png).expect("a PNG").into_luma16();
    assert_eq!(img.dimensions(), (w, h));
    let (x_max, y_max) = (0.050, 0.120 * ly());
    let mut inside = 0;
    for j in 0..h {
        for i in 0..w {
            let c = origin + u * ((i as f64 + 0.5) * px) + v * ((j as f64 + 0.5) * px);
            let g = img.get_pixel(i, j).0[0];
            let d = c.x.min(x_max - c.x).min(c.y).min(y_max - c.y);
            if d > 1e-6 {
                inside += 1;
                assert!(g >= 65534, "pixel ({i}, {j}) inside the block: grey {g}");
            } else if d < -1e-6 {
                assert_eq!(g, 0, "pixel ({i}, {j}) outside the block");
            }
        }
    }
    println!(
        "mammogram: {w} x {h} pixels of {:.2} mm, {inside} pixels through the block (area {:.1} cm^2), path {:.3} mm",
        px * 1e3,
        inside as f64 * px * px * 1e4,
        thickness * 1e3
    );
    assert!((inside as f64 * px * px / (x_max * y_max) - 1.0).abs() < 0.02);

    // compare needs a `skin` face set; the block has none, and the message says so
    let csv = tmp.join("points.csv");
    fs::write(&csv, "x,y,z\n0.05,0.1,0.1\n").unwrap();
    let r = mamma(&["compare", s(&state), "--points", s(&csv)]);
    r.failure();
    assert!(
        r.stderr.contains("skin") && r.stderr.contains("x_max"),
        "{}",
        r.stderr
    );
}

#[test]
fn a_closed_stdout_ends_quietly() {
    // `mamma track STATE --point ... | head -0`: the reader is gone before mamma prints
    let tmp = Scratch::new("block-pipe");
    let out = tmp.join("block");
    quiet_run(&out);
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_mamma"))
        .args([
            "track",
            s(&out.join("state.json")),
            "--point",
            "0.08,0.12,0.16",
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(o.status.code(), Some(0), "{stderr}");
}

/// A prescribed displacement with free components (`"free"` in TOML): the x_max face of the seed
/// block pushed 30 mm in x and free to slide in y and z gives the homogeneous solution.
#[test]
fn a_displacement_with_free_components_gives_the_homogeneous_block() {
    let tmp = Scratch::new("free-components");
    let scene = tmp.join("block-free.toml");
    fs::write(
        &scene,
        r#"[mesh]
generator = "box"
size = [0.080, 0.120, 0.160]
elements = [1, 1, 1]
element = "hermite"

[material]
law = "neo-hookean"
c1 = 426.0

[[boundary]]
type = "symmetry"
faces = "x_min"

[[boundary]]
type = "symmetry"
faces = "y_min"

[[boundary]]
type = "symmetry"
faces = "z_min"

[[boundary]]
type = "displacement"
faces = "x_max"
value = [-0.030, "free", "free"]
"#,
    )
    .unwrap();
    let out = tmp.join("out");
    mamma(&["--quiet", "run", s(&scene), "--out", s(&out)]).success();
    let summary = json(&out.join("summary.json"));
    let reactions = summary["reactions"].as_array().unwrap();
    let x_max = reactions
        .iter()
        .find(|r| r["faces"] == "x_max")
        .expect("x_max reaction");
    let f = vec3(&x_max["force"]);
    println!("x_max reaction {f:?} N (exact -{})", force_exact());
    assert!((f[0] + force_exact()).abs() < 1e-6 * force_exact(), "{f:?}");
    assert!(f[1].abs() < 1e-9 && f[2].abs() < 1e-9, "{f:?}");
    // the state file keeps the free components
    let st = json(&out.join("state.json"));
    let bc = &st["scene"]["boundary"][3]["value"];
    assert_eq!(bc[1], "free", "{bc}");
}
