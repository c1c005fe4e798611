//! The tissue arrays of the VTU (`mamma_io::regions`), read back with vtkio: per sub-cell the
//! tissue at the sub-cell's centre, per element the majority of its Gauss points.

use mamma_hermite::region::Shape;
use mamma_hermite::{BoxSpec, ElementKind, Selector};
use mamma_io::regions::{ELEMENT_TISSUE_ARRAY, TISSUE_ARRAY, add_tissue_data, element_tissues};
use mamma_io::vtu::{sample_mesh, write_vtu};
use mamma_material::MaterialSpec;
use mamma_mechanics::{Incompressibility, MaterialRegions, Problem};
use nalgebra::Vector3;
use std::collections::HashMap;
use std::path::PathBuf;
use vtkio::model::{Attribute, DataSet, Piece};

const CENTRE: [f64; 3] = [0.0, 0.0, 0.0];
const RADIUS: f64 = 0.050;

/// A 2 x 2 x 2 trilinear block of 80 x 120 x 160 mm: the half x >= 40 mm is `b`, a sphere of
/// radius 50 mm at the origin is `a` (later, so it wins where both select).
fn problem() -> Problem {
    let mesh = BoxSpec::seed_block([2, 2, 2])
        .build(ElementKind::Lagrange)
        .unwrap();
    let law = |c1| MaterialSpec::NeoHookean { c1 };
    let problem = Problem::builder(mesh, law(426.0).build().unwrap())
        .build()
        .unwrap();
    let spec = MaterialRegions::new()
        .material("a", law(2130.0), Incompressibility::Mixed)
        .material("b", law(852.0), Incompressibility::Mixed)
        .region(
            "half",
            Selector::Within(Shape::HalfSpace {
                point: [0.040, 0.0, 0.0],
                normal: [1.0, 0.0, 0.0],
            }),
            "b",
        )
        .region(
            "sphere",
            Selector::Within(Shape::Sphere {
                centre: CENTRE,
                radius: RADIUS,
            }),
            "a",
        );
    problem.with_regions(spec).unwrap()
}

/// The tissue of a reference point by the two rules, written out.
fn expected(x: &Vector3<f64>) -> usize {
    if (x - Vector3::from(CENTRE)).norm() <= RADIUS {
        1
    } else if x.x >= 0.040 {
        2
    } else {
        0
    }
}

fn cell_arrays(path: &PathBuf) -> HashMap<String, Vec<f64>> {
    let vtk = vtkio::Vtk::import(path).unwrap();
    let DataSet::UnstructuredGrid { mut pieces, .. } = vtk.data else {
        panic!("not an unstructured grid")
    };
    let Piece::Inline(p) = pieces.remove(0) else {
        panic!("not inline")
    };
    p.data
        .cell
        .iter()
        .map(|a| match a {
            Attribute::DataArray(d) => (d.name.clone(), d.data.clone().cast_into::<f64>().unwrap()),
            Attribute::Field { name, .. } => panic!("field {name}"),
        })
        .collect()
}

#[test]
fn the_vtu_carries_the_tissue_of_every_sub_cell_centre_and_the_element_majority() {
    let problem = problem();
    let n = 4;
    let mesh = &problem.mesh;
    let (mut grid, _) = sample_mesh(mesh, mesh.geometry(), n).unwrap();
    add_tissue_data(&mut grid, &problem, n).unwrap();
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("mamma-io-regions");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("tissue.vtu");
    write_vtu(&path, &grid).unwrap();
    let arrays = cell_arrays(&path);
    let tissue = &arrays[TISSUE_ARRAY];
    let element = &arrays[ELEMENT_TISSUE_ARRAY];
    assert_eq!(tissue.len(), mesh.n_elements() * n * n * n);
    // the reference grid's cells are the trilinear elements' exact sub-boxes: the centre of a
    // cell is the mean of its 8 vertices
    let mut seen = [0usize; 3];
    for (c, cell) in grid.cells().iter().enumerate() {
        let centre = cell
            .iter()
            .map(|&p| Vector3::from(grid.points()[p]))
            .sum::<Vector3<f64>>()
            / 8.0;
        let t = expected(&centre);
        seen[t] += 1;
        assert_eq!(tissue[c], t as f64, "cell {c} at {centre:?}");
    }
    assert!(seen.iter().all(|&s| s > 0), "every tissue shows: {seen:?}");
    // the majority of each element's Gauss points, counted here from the rules
    let q = problem.quadrature();
    for (c, &e) in grid.cell_elements().unwrap().iter().enumerate() {
        let mut count = [0usize; 3];
        for xi in &q.points {
            count[expected(&mesh.point(e, *xi))] += 1;
        }
        let best = *count.iter().max().unwrap();
        let majority = count.iter().position(|&k| k == best).unwrap();
        assert_eq!(element[c], majority as f64, "element {e}");
        assert_eq!(element_tissues(&problem)[e], majority);
    }
}

#[test]
fn a_homogeneous_problem_gets_no_tissue_arrays() {
    let mesh = BoxSpec::seed_block([1, 1, 1])
        .build(ElementKind::Lagrange)
        .unwrap();
    let law = MaterialSpec::NeoHookean { c1: 426.0 }.build().unwrap();
    let problem = Problem::builder(mesh, law).build().unwrap();
    let (mut grid, _) = sample_mesh(&problem.mesh, problem.mesh.geometry(), 2).unwrap();
    add_tissue_data(&mut grid, &problem, 2).unwrap();
    assert!(grid.cell_data().is_empty());
}
