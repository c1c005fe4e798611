//! The VTU/PVD writers, checked by reading the files back with an independent reader (`vtkio`),
//! and with meshio when `python3 -c "import meshio"` works (skipped otherwise).

use mamma_hermite::{BoxSpec, ElementKind, Mesh, PhantomPart, PhantomSpec, VolumeQuadrature};
use mamma_io::vtu::{
    PointSharing, SampledMesh, VTK_HEX_FROM_LOCAL, VtuEncoding, VtuError, sample_mesh,
    sample_mesh_with, write_pvd, write_vtu, write_vtu_with,
};
use nalgebra::{Matrix3, Vector3};
use std::collections::{HashMap, HashSet};
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;
use vtkio::model::{Attribute, CellType, DataSet, IOBuffer, Piece, UnstructuredGridPiece};

/// An empty scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("mamma-cli-vtu")
        .join(name);
    let _ = fs::remove_dir_all(&d);
    fs::create_dir_all(&d).unwrap();
    d
}

fn phantom() -> Mesh {
    PhantomSpec::level(PhantomPart::Quarter, 1)
        .build(ElementKind::Hermite)
        .unwrap()
}

/// An affine deformation with 20 % compression along `z`, shear and a translation. Exact on both
/// element types (`Mesh::affine_image`), so displacements are known in closed form.
fn deformation() -> (Matrix3<f64>, Vector3<f64>) {
    let a = Matrix3::new(1.10, 0.05, 0.00, 0.00, 1.05, 0.10, 0.02, 0.00, 0.80);
    (a, Vector3::new(0.001, -0.002, 0.003))
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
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

/// Name -> (components, values) of the point or cell attributes of a piece.
fn arrays(attrs: &[Attribute]) -> HashMap<String, (u32, Vec<f64>)> {
    attrs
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

fn f64s(b: &IOBuffer) -> Vec<f64> {
    match b {
        IOBuffer::F64(v) => v.clone(),
        other => panic!("expected Float64 points, got {:?}", other.scalar_type()),
    }
}

/// Volume of a linear hexahedron given its 8 vertices in VTK order (2x2x2 Gauss is exact for
/// the trilinear map's Jacobian determinant).
fn hex_volume(v: &[Vector3<f64>; 8]) -> f64 {
    // mamma local node k sits at VTK vertex VTK_HEX_FROM_LOCAL[k] (the map is an involution).
    let c: [Vector3<f64>; 8] = std::array::from_fn(|k| v[VTK_HEX_FROM_LOCAL[k]]);
    let g = [0.5 - 0.5 / 3f64.sqrt(), 0.5 + 0.5 / 3f64.sqrt()];
    let mut vol = 0.0;
    for &x in &g {
        for &y in &g {
            for &z in &g {
                let xi = [x, y, z];
                let mut j = Matrix3::zeros();
                for (k, ck) in c.iter().enumerate() {
                    let b = [k & 1, (k >> 1) & 1, (k >> 2) & 1];
                    let f = |a: usize, t: f64| if b[a] == 1 { t } else { 1.0 - t };
                    let df = |a: usize| if b[a] == 1 { 1.0 } else { -1.0 };
                    let grad = [
                        df(0) * f(1, xi[1]) * f(2, xi[2]),
                        f(0, xi[0]) * df(1) * f(2, xi[2]),
                        f(0, xi[0]) * f(1, xi[1]) * df(2),
                    ];
                    for a in 0..3 {
                        let mut col = j.column_mut(a);
                        col += ck * grad[a];
                    }
                }
                vol += j.determinant() / 8.0;
            }
        }
    }
    vol
}

/// Distinct positions, to 1 nm.
fn distinct(points: &[[f64; 3]]) -> usize {
    points
        .iter()
        .map(|p| p.map(|c| (c * 1e9).round() as i64))
        .collect::<HashSet<_>>()
        .len()
}

/// Sample the deformed quarter phantom and attach displacement, a scalar, a symmetric tensor and
/// per-element cell data. Returns the grid, the deformed field and the reference positions.
fn sampled_phantom(mesh: &Mesh, n: usize) -> (SampledMesh, Vec<Vector3<f64>>) {
    let (a, b) = deformation();
    let x = mesh.affine_image(&a, &b);
    let (mut grid, sources) = sample_mesh(mesh, &x, n).unwrap();
    let reference: Vec<Vector3<f64>> = sources.iter().map(|&(e, xi)| mesh.point(e, xi)).collect();
    let u: Vec<f64> = sources
        .iter()
        .zip(&reference)
        .flat_map(|(&(e, xi), xr)| {
            let d = mesh.eval(&x, e, xi) - xr;
            [d.x, d.y, d.z]
        })
        .collect();
    grid.add_point_data("displacement", 3, u).unwrap();
    let depth: Vec<f64> = reference.iter().map(|p| p.y).collect();
    grid.add_point_data("depth", 1, depth).unwrap();
    let sym: Vec<f64> = reference
        .iter()
        .flat_map(|p| [p.x, p.y, p.z, 1.0, 2.0, 3.0])
        .collect();
    grid.add_point_data("sym_tensor", 6, sym).unwrap();
    let ids: Vec<f64> = (0..mesh.n_elements()).map(|e| e as f64).collect();
    grid.add_element_data("element", 1, &ids).unwrap();
    let j = vec![a.determinant(); grid.n_cells()];
    grid.add_cell_data("J", 1, j).unwrap();
    (grid, reference)
}

#[test]
fn phantom_roundtrip_through_vtkio() {
    let dir = scratch("roundtrip");
    let mesh = phantom();
    let n = 2;
    let (grid, reference) = sampled_phantom(&mesh, n);
    let path = dir.join("phantom.vtu");
    write_vtu(&path, &grid).unwrap();
    assert_eq!(
        files_in(&dir),
        ["phantom.vtu"],
        "no temporary file left behind"
    );

    // Counts expected from the topology alone: nodes, edges, faces, element interiors.
    let mut edges = HashSet::new();
    let mut faces = HashSet::new();
    for el in mesh.elements() {
        for a in 0..3 {
            for k in (0..8).filter(|k| (k >> a) & 1 == 0) {
                let (p, q) = (el[k], el[k | 1 << a]);
                edges.insert((p.min(q), p.max(q)));
            }
            for side in 0..2 {
                let mut f: Vec<usize> = (0..8)
                    .filter(|k| (k >> a) & 1 == side)
                    .map(|k| el[k])
                    .collect();
                f.sort_unstable();
                faces.insert(f);
            }
        }
    }
    let expected_points = mesh.n_nodes()
        + (n - 1) * edges.len()
        + (n - 1) * (n - 1) * faces.len()
        + (n - 1).pow(3) * mesh.n_elements();
    let n_cells = mesh.n_elements() * n * n * n;
    println!(
        "quarter phantom L1: {} elements, {} nodes, {} edges, {} faces; n = {n}: {} points, {} cells, {} bytes",
        mesh.n_elements(),
        mesh.n_nodes(),
        edges.len(),
        faces.len(),
        grid.n_points(),
        grid.n_cells(),
        fs::metadata(&path).unwrap().len()
    );
    assert_eq!(grid.n_points(), expected_points);
    assert_eq!(grid.n_cells(), n_cells);
    // Merged points are all distinct, and they are exactly the distinct per-element points.
    assert_eq!(distinct(grid.points()), grid.n_points());
    let (a, b) = deformation();
    let x = mesh.affine_image(&a, &b);
    let (per_el, _) = sample_mesh_with(&mesh, &x, n, PointSharing::PerElement).unwrap();
    assert_eq!(per_el.n_points(), mesh.n_elements() * (n + 1).pow(3));
    assert_eq!(distinct(per_el.points()), grid.n_points());

    let piece = read_piece(&path);
    assert_eq!(piece.num_points(), expected_points);
    let pts = f64s(&piece.points);
    assert_eq!(pts, grid.points().as_flattened(), "points bit for bit");
    assert_eq!(piece.cells.types.len(), n_cells);
    assert!(piece.cells.types.iter().all(|t| *t == CellType::Hexahedron));
    let (conn, offsets) = piece.cells.cell_verts.clone().into_xml();
    assert_eq!(
        offsets,
        (1..=n_cells as u64).map(|c| 8 * c).collect::<Vec<_>>()
    );
    let conn: Vec<usize> = conn.iter().map(|&c| c as usize).collect();
    assert_eq!(conn, grid.cells().as_flattened());

    // VTK vertex order: every cell has positive volume; their sum approaches the deformed volume.
    let p = |i: usize| Vector3::new(pts[3 * i], pts[3 * i + 1], pts[3 * i + 2]);
    let vols: Vec<f64> = conn
        .chunks(8)
        .map(|c| hex_volume(&std::array::from_fn(|k| p(c[k]))))
        .collect();
    let min = vols.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(min > 0.0, "min cell volume {min:e}");
    let exact = a.determinant() * mesh.volume(&VolumeQuadrature::gauss(5).unwrap());
    let error = |g: &SampledMesh| {
        let q = |i: usize| Vector3::from(g.points()[i]);
        let v: f64 = g.cells().iter().map(|c| hex_volume(&c.map(q))).sum();
        v / exact - 1.0
    };
    let e2 = error(&grid);
    let e4 = error(&sample_mesh(&mesh, &x, 4).unwrap().0);
    println!(
        "linear sub-cells: min volume {min:.3e} m^3; volume / Hermite volume - 1: n = 2 {e2:+.3e}, n = 4 {e4:+.3e}"
    );
    // Second-order convergence of the linear sub-cells to the curved elements.
    assert!(e2.abs() < 0.06 && e2.abs() / e4.abs() > 3.5);

    let pd = arrays(&piece.data.point);
    let cd = arrays(&piece.data.cell);
    assert_eq!(pd.len(), 3);
    assert_eq!(cd.len(), 2);
    assert_eq!(pd["displacement"].0, 3);
    assert_eq!(pd["depth"].0, 1);
    assert_eq!(pd["sym_tensor"].0, 6);
    assert_eq!(cd["element"].0, 1);
    for (i, (arr, orig)) in [("displacement", 0), ("depth", 1), ("sym_tensor", 2)]
        .iter()
        .map(|(name, k)| (&pd[*name].1, &grid.point_data()[*k]))
        .enumerate()
    {
        assert_eq!(arr.as_slice(), orig.values(), "array {i} bit for bit");
    }
    let elem = &cd["element"].1;
    assert_eq!(elem.len(), n_cells);
    for (c, &e) in elem.iter().enumerate() {
        assert_eq!(e as usize, c / (n * n * n));
    }

    // A known point: the nipple node of the reference phantom (its skin is fitted to the
    // ellipsoid, so the node lies within the fit's 0.1 mm of the tip (0, b, 0)), found in the file
    // by its reference position; its deformed position is the affine image.
    let tip = Vector3::new(0.0, 0.120, 0.0);
    let (i, d0) = (0..piece.num_points())
        .map(|i| (i, (reference[i] - tip).norm()))
        .min_by(|x, y| x.1.total_cmp(&y.1))
        .unwrap();
    assert!(
        d0 < 1e-4,
        "nipple sample point {d0:e} m from the ellipsoid's tip"
    );
    let nipple = reference[i];
    let d = (p(i) - (a * nipple + b)).norm();
    assert!(
        d < 1e-12,
        "nipple sample point at {d:e} m from the affine image"
    );
    let u_exact = (a - Matrix3::identity()) * nipple + b;
    let u = &pd["displacement"].1[3 * i..3 * i + 3];
    for c in 0..3 {
        assert!((u[c] - u_exact[c]).abs() < 1e-14, "u[{c}] = {}", u[c]);
    }
    assert!((pd["depth"].1[i] - nipple.y).abs() < 1e-15);
    // Everywhere: the displacement is the affine one.
    for (k, xr) in reference.iter().enumerate() {
        let ue = (a - Matrix3::identity()) * xr + b;
        let u = &pd["displacement"].1[3 * k..3 * k + 3];
        assert!((Vector3::new(u[0], u[1], u[2]) - ue).norm() < 1e-14);
    }
}

#[test]
fn lagrange_box_with_one_cell_per_element_is_the_mesh() {
    let mesh = BoxSpec::seed_block([1, 2, 2])
        .build(ElementKind::Lagrange)
        .unwrap();
    let (grid, sources) = sample_mesh(&mesh, mesh.geometry(), 1).unwrap();
    assert_eq!(grid.n_points(), mesh.n_nodes());
    assert_eq!(grid.n_cells(), mesh.n_elements());
    let nodes = mesh.node_positions();
    for (p, &(e, xi)) in grid.points().iter().zip(&sources) {
        let x = mesh.point(e, xi);
        assert_eq!(*p, [x.x, x.y, x.z]);
        assert!(nodes.iter().any(|q| (q - x).norm() < 1e-15));
    }
    // Hermite: same topology, same point count with n = 1.
    let h = BoxSpec::seed_block([1, 2, 2])
        .build(ElementKind::Hermite)
        .unwrap();
    let (gh, _) = sample_mesh(&h, h.geometry(), 1).unwrap();
    assert_eq!(gh.n_points(), h.n_nodes());
}

#[test]
fn ascii_encoding_reads_back_the_same() {
    let dir = scratch("ascii");
    let mesh = phantom();
    let (grid, _) = sampled_phantom(&mesh, 1);
    let pb = dir.join("b.vtu");
    let pa = dir.join("a.vtu");
    write_vtu(&pb, &grid).unwrap();
    write_vtu_with(&pa, &grid, VtuEncoding::Ascii).unwrap();
    let (b, a) = (read_piece(&pb), read_piece(&pa));
    assert_eq!(
        f64s(&a.points),
        f64s(&b.points),
        "shortest round-trip decimals are exact"
    );
    assert_eq!(a.cells, b.cells);
    assert_eq!(arrays(&a.data.point), arrays(&b.data.point));
    assert_eq!(arrays(&a.data.cell), arrays(&b.data.cell));
    let (sa, sb) = (
        fs::metadata(&pa).unwrap().len(),
        fs::metadata(&pb).unwrap().len(),
    );
    println!("n = 1: ascii {sa} bytes, base64 {sb} bytes");
}

#[test]
fn names_are_escaped() {
    let dir = scratch("escape");
    let mut g = SampledMesh::new(
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0, 0.0, 1.0],
            [1.0, 1.0, 1.0],
            [0.0, 1.0, 1.0],
        ],
        vec![[0, 1, 2, 3, 4, 5, 6, 7]],
    )
    .unwrap();
    let name = r#"a&b <"c"> 'd' σ_xx"#;
    g.add_point_data(name, 1, (0..8).map(f64::from).collect())
        .unwrap();
    g.add_cell_data("cauchy_stress", 9, (1..=9).map(f64::from).collect())
        .unwrap();
    let path = dir.join("cube.vtu");
    write_vtu(&path, &g).unwrap();
    let piece = read_piece(&path);
    let pd = arrays(&piece.data.point);
    assert_eq!(pd[name].1, (0..8).map(f64::from).collect::<Vec<_>>());
    let cd = arrays(&piece.data.cell);
    assert_eq!(cd["cauchy_stress"].0, 9);
    let vol = hex_volume(&std::array::from_fn(|k| {
        let p = g.points()[k];
        Vector3::new(p[0], p[1], p[2])
    }));
    assert!(
        (vol - 1.0).abs() < 1e-14,
        "VTK order of the unit cube: {vol}"
    );
}

#[test]
fn writes_are_atomic_and_overwrite() {
    let dir = scratch("atomic");
    let mesh = phantom();
    let path = dir.join("out.vtu");
    let (g1, _) = sampled_phantom(&mesh, 1);
    let (g3, _) = sampled_phantom(&mesh, 3);
    write_vtu(&path, &g3).unwrap();
    let big = fs::read(&path).unwrap();
    write_vtu(&path, &g1).unwrap();
    let small = fs::read(&path).unwrap();
    assert!(small.len() < big.len());
    assert!(small.ends_with(b"</VTKFile>\n"), "complete file");
    assert_eq!(read_piece(&path).num_points(), g1.n_points(), "replaced");
    assert_eq!(files_in(&dir), ["out.vtu"]);

    // A failing write (destination is a non-empty directory: the rename fails) reports the path,
    // leaves no temporary file and does not touch what is there.
    let blocked = dir.join("blocked.vtu");
    fs::create_dir(&blocked).unwrap();
    fs::write(blocked.join("keep"), b"x").unwrap();
    let e = write_vtu(&blocked, &g1).unwrap_err();
    assert!(
        matches!(e, VtuError::Io { ref path, .. } if *path == blocked),
        "{e}"
    );
    assert_eq!(files_in(&dir), ["blocked.vtu", "out.vtu"]);
    assert_eq!(files_in(&blocked), ["keep"]);
    // A missing directory is an I/O error too, naming the temporary file it could not create.
    assert!(matches!(
        write_vtu(dir.join("missing").join("x.vtu"), &g1),
        Err(VtuError::Io { .. })
    ));
    assert!(matches!(
        write_vtu(dir.join(".."), &g1),
        Err(VtuError::InvalidPath { .. })
    ));
    assert_eq!(fs::read(&path).unwrap(), small, "earlier file intact");
}

#[test]
fn sampling_errors() {
    let mesh = phantom();
    assert!(matches!(
        sample_mesh(&mesh, mesh.geometry(), 0),
        Err(VtuError::InvalidSubdivision)
    ));
    assert!(matches!(
        sample_mesh(&mesh, &mesh.geometry()[1..], 2),
        Err(VtuError::FieldLength { .. })
    ));
    let (mut g, _) = sample_mesh(&mesh, mesh.geometry(), 2).unwrap();
    assert!(matches!(
        g.add_element_data("e", 3, &vec![0.0; 3 * mesh.n_elements() - 1]),
        Err(VtuError::LengthMismatch { .. })
    ));
    assert!(matches!(
        g.add_cell_data("c", 1, vec![0.0; g.n_cells() + 1]),
        Err(VtuError::LengthMismatch { .. })
    ));
}

#[test]
fn pvd_collection() {
    let dir = scratch("pvd");
    let mesh = phantom();
    let mut steps = Vec::new();
    for (k, t) in [0.0, 0.25, 1.0].into_iter().enumerate() {
        let (g, _) = sampled_phantom(&mesh, 1);
        let name = format!("step_{k:04}.vtu");
        write_vtu(dir.join(&name), &g).unwrap();
        steps.push((t, name));
    }
    let pvd = dir.join("series.pvd");
    write_pvd(&pvd, &steps).unwrap();
    let text = fs::read_to_string(&pvd).unwrap();
    assert!(text.contains(r#"<VTKFile type="Collection""#));
    for (t, f) in &steps {
        let line = format!(r#"<DataSet timestep="{t}" group="" part="0" file="{f}"/>"#);
        assert!(text.contains(&line), "{line} in\n{text}");
        assert_eq!(read_piece(&dir.join(f)).num_points(), mesh.n_nodes());
    }
    write_pvd(&pvd, &steps[..1]).unwrap();
    assert_eq!(
        fs::read_to_string(&pvd)
            .unwrap()
            .matches("<DataSet")
            .count(),
        1
    );
    assert!(matches!(
        write_pvd(&pvd, &[(f64::NAN, "x.vtu")]),
        Err(VtuError::NonFiniteTime { index: 0, .. })
    ));
    let mut listing = files_in(&dir);
    listing.retain(|f| f.ends_with(".tmp"));
    assert!(listing.is_empty(), "{listing:?}");
}

/// The first Python interpreter (`python3` on the PATH, else the system one) that can import
/// `module`, if any.
fn python_with(module: &str) -> Option<&'static str> {
    ["python3", "/usr/bin/python3"].into_iter().find(|py| {
        Command::new(py)
            .args(["-c", &format!("import {module}")])
            .output()
            .map(|o| o.status.success())
            .unwrap_or(false)
    })
}

/// meshio (if installed) reads the base64 file: counts, cell type and values.
#[test]
fn meshio_reads_the_file_if_available() {
    let Some(python) = python_with("meshio") else {
        println!("meshio not available (python3 -c 'import meshio' failed): skipped");
        return;
    };
    let dir = scratch("meshio");
    let mesh = phantom();
    let (grid, _) = sampled_phantom(&mesh, 2);
    let path = dir.join("phantom.vtu");
    write_vtu(&path, &grid).unwrap();
    let script = r#"
import sys, json, meshio
m = meshio.read(sys.argv[1])
print(json.dumps({
    "points": len(m.points),
    "blocks": [[b.type, len(b.data)] for b in m.cells],
    "point_data": {k: list(v.shape) for k, v in m.point_data.items()},
    "cell_data": sorted(m.cell_data.keys()),
    "u_last": [float(c) for c in m.point_data["displacement"][-1]],
    "depth_sum": float(m.point_data["depth"].sum()),
    "x0": [float(c) for c in m.points[0]],
}))
"#;
    let out = Command::new(python)
        .args(["-c", script])
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "meshio failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    println!("meshio: {v}");
    assert_eq!(v["points"], grid.n_points());
    assert_eq!(
        v["blocks"],
        serde_json::json!([["hexahedron", grid.n_cells()]])
    );
    assert_eq!(
        v["point_data"]["displacement"],
        serde_json::json!([grid.n_points(), 3])
    );
    assert_eq!(
        v["point_data"]["sym_tensor"],
        serde_json::json!([grid.n_points(), 6])
    );
    assert_eq!(v["cell_data"], serde_json::json!(["J", "element"]));
    let u = grid.point_data()[0].tuple(grid.n_points() - 1);
    for c in 0..3 {
        assert_eq!(v["u_last"][c].as_f64().unwrap(), u[c]);
    }
    let depth: f64 = grid.point_data()[1].values().iter().sum();
    assert!((v["depth_sum"].as_f64().unwrap() - depth).abs() < 1e-12 * depth.abs());
    for c in 0..3 {
        assert_eq!(v["x0"][c].as_f64().unwrap(), grid.points()[0][c]);
    }
}

/// VTK's own XML reader (the one ParaView uses; Python `vtk` module, if installed) reads the
/// file: counts, cell type, arrays, positive cell volumes, and a watertight boundary surface
/// (merged points make the grid conforming).
#[test]
fn vtk_reads_the_file_if_available() {
    let Some(python) = python_with("vtk") else {
        println!("VTK Python module not available: skipped");
        return;
    };
    let dir = scratch("vtk");
    let mesh = phantom();
    let (grid, _) = sampled_phantom(&mesh, 2);
    let files = [dir.join("b.vtu"), dir.join("a.vtu")];
    write_vtu(&files[0], &grid).unwrap();
    write_vtu_with(&files[1], &grid, VtuEncoding::Ascii).unwrap();
    let script = r#"
import sys, json, vtk
r = vtk.vtkXMLUnstructuredGridReader()
r.SetFileName(sys.argv[1])
r.Update()
g = r.GetOutput()
pd, cd = g.GetPointData(), g.GetCellData()
cs = vtk.vtkCellSizeFilter()
cs.SetInputData(g)
cs.ComputeVolumeOn()
cs.Update()
vol = cs.GetOutput().GetCellData().GetArray("Volume")
vols = [vol.GetValue(i) for i in range(vol.GetNumberOfTuples())]
s = vtk.vtkDataSetSurfaceFilter()
s.SetInputData(g)
s.Update()
fe = vtk.vtkFeatureEdges()
fe.SetInputData(s.GetOutput())
fe.BoundaryEdgesOn(); fe.NonManifoldEdgesOn(); fe.FeatureEdgesOff(); fe.ManifoldEdgesOff()
fe.Update()
print(json.dumps({
    "version": vtk.vtkVersion.GetVTKVersion(),
    "points": g.GetNumberOfPoints(),
    "cells": g.GetNumberOfCells(),
    "types": sorted(set(g.GetCellType(i) for i in range(g.GetNumberOfCells()))),
    "point_data": [[pd.GetArrayName(i), pd.GetArray(i).GetNumberOfComponents()] for i in range(pd.GetNumberOfArrays())],
    "cell_data": [[cd.GetArrayName(i), cd.GetArray(i).GetNumberOfComponents()] for i in range(cd.GetNumberOfArrays())],
    "min_volume": min(vols),
    "surface_quads": s.GetOutput().GetNumberOfPolys(),
    "open_edges": fe.GetOutput().GetNumberOfLines(),
    "u_last": list(pd.GetArray("displacement").GetTuple3(g.GetNumberOfPoints() - 1)),
}))
"#;
    let skin_faces: usize = mesh.face_sets().values().map(Vec::len).sum();
    for f in &files {
        let out = Command::new(python)
            .args(["-c", script])
            .arg(f)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "VTK failed on {f:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        println!("VTK on {:?}: {v}", f.file_name().unwrap());
        assert_eq!(v["points"], grid.n_points());
        assert_eq!(v["cells"], grid.n_cells());
        assert_eq!(v["types"], serde_json::json!([12]));
        assert_eq!(
            v["point_data"],
            serde_json::json!([["displacement", 3], ["depth", 1], ["sym_tensor", 6]])
        );
        assert_eq!(
            v["cell_data"],
            serde_json::json!([["element", 1], ["J", 1]])
        );
        assert!(v["min_volume"].as_f64().unwrap() > 0.0);
        // Every boundary face of the mesh is in exactly one face set of the quarter phantom.
        assert_eq!(v["surface_quads"], 4 * skin_faces);
        assert_eq!(v["open_edges"], 0);
        let u = grid.point_data()[0].tuple(grid.n_points() - 1);
        for c in 0..3 {
            assert_eq!(v["u_last"][c].as_f64().unwrap(), u[c]);
        }
    }
}
