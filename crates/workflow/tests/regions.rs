//! Region volumes in `summary.json` (`summary::region_volumes`, `Problem::material_volumes`):
//! a sphere region's Gauss-point volume against `4/3 pi r^3` within the bound of the Gauss cells
//! its surface crosses, and a scene with regions run end to end.

use mamma_hermite::region::Shape;
use mamma_hermite::{BoxSpec, ElementKind, GaussLegendre, Selector};
use mamma_material::MaterialSpec;
use mamma_mechanics::{Incompressibility, MaterialRegions, Problem, SolverSettings, State};
use mamma_scene::Preset;
use mamma_workflow::progress::Silent;
use mamma_workflow::run::{RunOptions, run_scene};
use mamma_workflow::summary::{Summary, region_volumes};
use nalgebra::Vector3;
use std::f64::consts::PI;
use std::path::PathBuf;

use crate::common;

const CENTRE: [f64; 3] = [0.040, 0.060, 0.080];
const RADIUS: f64 = 0.025;

/// The seed block (80 x 120 x 160 mm) in `n^3` trilinear elements, `q^3` Gauss points, with a
/// sphere region at its centre.
fn sphere_problem(n: usize, q: usize) -> Problem {
    let mesh = BoxSpec::seed_block([n; 3])
        .build(ElementKind::Lagrange)
        .unwrap();
    let law = |c1| MaterialSpec::NeoHookean { c1 };
    let settings = SolverSettings {
        quadrature: Some(q),
        ..SolverSettings::default()
    };
    let shape = Shape::Sphere {
        centre: CENTRE,
        radius: RADIUS,
    };
    Problem::builder(mesh, law(426.0).build().unwrap())
        .settings(settings)
        .build()
        .unwrap()
        .with_regions(
            MaterialRegions::new()
                .material("tumour", law(2130.0), Incompressibility::Mixed)
                .region("tumour", Selector::Within(shape), "tumour"),
        )
        .unwrap()
}

/// The volume of the Gauss cells the sphere's surface crosses. The 1D Gauss points interlace the
/// cumulative weights (Stieltjes), so on an affine (box) element each Gauss point's weight is
/// the volume of the box cell `[W_(i-1), W_i]^3` (cumulative weights) that contains it; a point
/// is misclassified only when the sphere's surface crosses its cell, so the error of the region's
/// volume is at most the volume of the crossed cells.
fn crossed_cell_volume(problem: &Problem, q: usize) -> f64 {
    let rule = GaussLegendre::new(q).unwrap();
    let mut cumulative = vec![0.0];
    for w in &rule.weights {
        cumulative.push(cumulative.last().unwrap() + w);
    }
    let c = Vector3::from(CENTRE);
    let quadrature = problem.quadrature();
    let mut v = 0.0;
    for e in 0..problem.mesh.n_elements() {
        let (lo, hi) = (
            problem.mesh.point(e, [0.0; 3]),
            problem.mesh.point(e, [1.0; 3]),
        );
        for (xi, w) in quadrature.points.iter().zip(&quadrature.weights) {
            let (mut near, mut far) = (0.0, 0.0);
            for a in 0..3 {
                let i = rule.points.iter().position(|p| p == &xi[a]).unwrap();
                let h = hi[a] - lo[a];
                let (s, t) = (lo[a] + h * cumulative[i], lo[a] + h * cumulative[i + 1]);
                let gap = (s - c[a]).max(c[a] - t).max(0.0);
                near += gap * gap;
                far += (s - c[a]).abs().max((t - c[a]).abs()).powi(2);
            }
            if near.sqrt() <= RADIUS && RADIUS <= far.sqrt() {
                v += w * (hi - lo).product();
            }
        }
    }
    v
}

#[test]
fn a_sphere_region_has_the_volume_of_the_sphere_within_the_gauss_cells_its_surface_crosses() {
    let exact = 4.0 / 3.0 * PI * RADIUS.powi(3);
    println!("| elements | Gauss | V [cm^3] | rel. error | bound (crossed cells) |");
    for (n, q) in [(2, 4), (4, 4), (8, 4), (4, 8), (8, 8)] {
        let problem = sphere_problem(n, q);
        // trilinear mixed: one pressure per element
        let state = State::zero(&problem, problem.mesh.n_elements());
        let volumes = region_volumes(&problem, &state).unwrap();
        assert_eq!(volumes[1].material, "tumour");
        let v = volumes[1].reference_volume;
        let bound = crossed_cell_volume(&problem, q);
        println!(
            "| {n}^3 | {q}^3 | {:.4} | {:+.2e} | {:.2e} |",
            v * 1e6,
            v / exact - 1.0,
            bound / exact
        );
        assert!((v - exact).abs() <= bound, "{v} vs {exact}: bound {bound}");
        // at rest the deformed volumes equal the reference ones
        for r in &volumes {
            assert_eq!(r.deformed_volume, r.reference_volume);
        }
        let total: f64 = volumes.iter().map(|r| r.reference_volume).sum();
        assert!((total / (0.080 * 0.120 * 0.160) - 1.0).abs() < 1e-12);
    }
}

#[test]
fn a_scene_with_regions_writes_its_volumes_and_tissue_arrays() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("mamma-workflow-regions");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let text = format!("{}{}", Preset::Block.text(), common::STIFF_INCLUSION);
    let scene = dir.join("block-inclusion.toml");
    std::fs::write(&scene, text).unwrap();
    let opts = RunOptions {
        out: dir.join("out"),
        force: true,
        threads: 1,
        interrupt: None,
        accuracy: None,
    };
    let report = run_scene(&scene, &opts, &Silent).unwrap_or_else(|e| panic!("{e}"));
    let json = std::fs::read_to_string(dir.join("out/summary.json")).unwrap();
    let summary: Summary = serde_json::from_str(&json).unwrap();
    let names: Vec<&str> = summary
        .regions
        .iter()
        .map(|r| r.material.as_str())
        .collect();
    assert_eq!(names, ["default", "inclusion"]);
    let v0: f64 = summary.regions.iter().map(|r| r.reference_volume).sum();
    let v: f64 = summary.regions.iter().map(|r| r.deformed_volume).sum();
    assert!((v0 - 0.080 * 0.120 * 0.160).abs() < 1e-12 * v0);
    assert!((v / v0 - summary.volume_ratio).abs() < 1e-12, "{v} {v0}");
    assert!(summary.regions[1].reference_volume > 0.0);
    assert_eq!(report.summary.regions, summary.regions);
    let vtu = std::fs::read_to_string(dir.join("out/result.vtu")).unwrap();
    assert!(vtu.contains("Name=\"tissue\"") && vtu.contains("Name=\"element_tissue\""));
}
