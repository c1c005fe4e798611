//! A trilinear hexahedral block read from a Gmsh 4.1 ASCII file (written here, physical
//! surfaces as face sets) runs through the mechanics and gives the analytic block's exact
//! solution (see `block.rs`): homogeneous stretch, plate force 31.6535 N.
use mamma_hermite::gmsh_from_text;
use mamma_material::NeoHookean;
use mamma_mechanics::*;
use std::fmt::Write as _;
use std::path::Path;

use crate::common;

/// 80 x 120 x 160 mm in `n^3` hexahedra; physical surfaces 1..6 = x_min, x_max, y_min, y_max,
/// z_min, z_max on surface entities 1..6; the hexahedra on volume entity 1. Nodes are tagged
/// from 10 in steps of 3 (tags need not be contiguous).
fn gmsh_block(n: usize) -> String {
    let size = [0.080, 0.120, 0.160];
    let id = |i: usize, j: usize, k: usize| 10 + 3 * (i + (n + 1) * (j + (n + 1) * k));
    let mut s = String::from("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$PhysicalNames\n6\n");
    let names = ["x_min", "x_max", "y_min", "y_max", "z_min", "z_max"];
    for (t, name) in names.iter().enumerate() {
        let _ = writeln!(s, "2 {} \"{name}\"", t + 1);
    }
    s += "$EndPhysicalNames\n$Entities\n0 0 6 1\n";
    for t in 1..=6 {
        let _ = writeln!(s, "{t} 0 0 0 1 1 1 1 {t} 0");
    }
    s += "1 0 0 0 1 1 1 0 0\n$EndEntities\n";
    let nn = (n + 1).pow(3);
    let _ = writeln!(s, "$Nodes\n1 {nn} 10 {}\n3 1 0 {nn}", id(n, n, n));
    let mut coords = String::new();
    for k in 0..=n {
        for j in 0..=n {
            for i in 0..=n {
                let _ = writeln!(s, "{}", id(i, j, k));
                let p = [i, j, k].map(|v| v as f64 / n as f64);
                let _ = writeln!(
                    coords,
                    "{} {} {}",
                    p[0] * size[0],
                    p[1] * size[1],
                    p[2] * size[2]
                );
            }
        }
    }
    s += &coords;
    s += "$EndNodes\n";
    // hexahedra in Gmsh order, then the boundary quadrangles of each side
    let mut blocks = Vec::new();
    let mut hexes = String::new();
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let c = [
                    id(i, j, k),
                    id(i + 1, j, k),
                    id(i + 1, j + 1, k),
                    id(i, j + 1, k),
                    id(i, j, k + 1),
                    id(i + 1, j, k + 1),
                    id(i + 1, j + 1, k + 1),
                    id(i, j + 1, k + 1),
                ];
                let _ = writeln!(
                    hexes,
                    "{} {}",
                    1 + i + n * (j + n * k),
                    c.map(|v| v.to_string()).join(" ")
                );
            }
        }
    }
    blocks.push(format!("3 1 5 {}\n{hexes}", n * n * n));
    let mut tag = n * n * n + 1;
    for (side, (axis, at)) in [(0, 0), (0, n), (1, 0), (1, n), (2, 0), (2, n)]
        .into_iter()
        .enumerate()
    {
        let mut quads = String::new();
        for a in 0..n {
            for b in 0..n {
                let p = |da: usize, db: usize| {
                    let mut q = [0; 3];
                    q[axis] = at;
                    q[(axis + 1) % 3] = a + da;
                    q[(axis + 2) % 3] = b + db;
                    id(q[0], q[1], q[2])
                };
                let _ = writeln!(
                    quads,
                    "{tag} {} {} {} {}",
                    p(0, 0),
                    p(1, 0),
                    p(1, 1),
                    p(0, 1)
                );
                tag += 1;
            }
        }
        blocks.push(format!("2 {} 3 {}\n{quads}", side + 1, n * n));
    }
    let _ = write!(
        s,
        "$Elements\n{} {} 1 {}\n{}$EndElements\n",
        blocks.len(),
        tag - 1,
        tag - 1,
        blocks.concat()
    );
    s
}

#[test]
fn a_gmsh_hexahedral_block_gives_the_exact_block_solution() {
    let mesh = gmsh_from_text(&gmsh_block(2), Path::new("block.msh")).unwrap();
    assert_eq!(mesh.n_elements(), 8);
    for name in ["x_min", "x_max", "y_min", "y_max", "z_min", "z_max"] {
        assert_eq!(mesh.face_set(name).unwrap().len(), 4, "{name}");
    }
    let bcs = common::block_conditions();
    let problem = Problem::new(
        mesh,
        Box::new(NeoHookean::new(426.0).unwrap()),
        Incompressibility::Mixed,
        bcs,
        None,
        vec![],
        SolverSettings::default(),
    )
    .unwrap();
    let mut solver = Solver::new(&problem, vec![]).unwrap();
    let sol = solver
        .solve(&mut |_| {})
        .unwrap_or_else(|f| panic!("{}", f.error));
    let lx = 0.625f64;
    let ly = 1.0 / lx.sqrt();
    let expect = nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(lx, ly, ly));
    let mut worst = 0.0f64;
    for e in 0..problem.mesh.n_elements() {
        for xi in [[0.1, 0.2, 0.3], [0.5, 0.5, 0.5], [0.9, 0.7, 0.05]] {
            let f = sol.state.evaluate(&problem, e, xi).unwrap().f;
            worst = worst.max((f - expect).abs().max());
        }
    }
    let fx = solver.reactions(&sol.residual)[3][0];
    let exact = 2.0 * 426.0 * (lx - lx.powi(-2)) * 0.120 * 0.160;
    let rel = (fx.abs() - exact.abs()) / exact.abs();
    println!(
        "Gmsh block: max |F - F_exact| = {worst:.2e}, plate force {:.6} N (exact {:.6} N, rel {rel:.2e})",
        fx.abs(),
        exact.abs()
    );
    assert!(worst < 1e-9 && rel.abs() < 1e-6);
}

#[test]
fn bad_gmsh_files_name_the_line() {
    let good = gmsh_block(1);
    let bad = good.replacen("4.1 0 8", "2.2 0 8", 1);
    match gmsh_from_text(&bad, Path::new("b.msh")) {
        Err(mamma_hermite::MeshError::Parse { line, .. }) => assert_eq!(line, 2),
        other => panic!("{other:?}"),
    }
    // a hexahedron naming an undefined node
    let hex_line = good.lines().position(|l| l.starts_with("3 1 5")).unwrap() + 2;
    let row = good.lines().nth(hex_line - 1).unwrap();
    let mut toks: Vec<&str> = row.split_whitespace().collect();
    toks[1] = "99999";
    let bad = good.replacen(row, &toks.join(" "), 1);
    match gmsh_from_text(&bad, Path::new("b.msh")) {
        Err(mamma_hermite::MeshError::Parse { line, message, .. }) => {
            assert_eq!(line, hex_line, "{message}")
        }
        other => panic!("{other:?}"),
    }
    // truncated files and arbitrary cuts are errors, not panics
    for cut in (0..good.len()).step_by(7) {
        let _ = gmsh_from_text(&good[..cut], Path::new("c.msh"));
    }
}
