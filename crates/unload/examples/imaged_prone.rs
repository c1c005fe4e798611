//! The chain from an imaged prone shape (issue 15, item 3), with the library APIs directly:
//!
//! 1. the "image": the quarter phantom solved prone (gravity +y), with a tumour at a material
//!    point; only the prone shape and the tumour's position in it are kept;
//! 2. unload the prone shape (inverse formulation) to its reference;
//! 3. simulate CC and ML compressions (37.5 %, frictionless plates, chest wall sliding) from the
//!    reference;
//! 4. the mammograms (rendered from the compressions of the true reference, the phantom: what
//!    the real compressions show), ROIs, back-projected through the compressions simulated from
//!    the unloaded reference and intersected: the located tumour in the reference;
//! 5. track it back into the prone image and report the error there (where a radiologist
//!    compares), next to the error of the same chain with the prone shape taken as the
//!    reference (no unloading).
//!
//! `cargo run --release -p mamma-unload --example imaged_prone -- [LEVEL]`
use mamma_contact::{ContactSet, ContactSettings, PlateSpec};
use mamma_hermite::{ElementKind, Mesh, PhantomPart, PhantomSpec};
use mamma_material::NeoHookean;
use mamma_mechanics::{
    BoundaryCondition, Contribution, Incompressibility, Problem, Solver, SolverSettings,
};
use mamma_tracking::{
    CandidateSet, Configuration, Inclusion, InverseMap, Mirror, RenderOptions, Shape, View,
    detect_roi, localise,
};
use mamma_unload::{InverseSolver, LoadedBody};
use nalgebra::Vector3;

const C1: f64 = 426.0;
/// The demo's tumour: centre (a material point of the phantom) and diameter \[m\].
const TUMOUR: [f64; 3] = [0.012, 0.060, 0.025];
const TUMOUR_SIZE: f64 = 0.005;
/// Compression of the plates (fraction of the semi-axis).
const COMPRESSION: f64 = 0.375;
/// Mammogram pixel \[m\] and candidate sampling \[m\].
const PIXEL: f64 = 0.5e-3;
const SAMPLING: f64 = 0.5e-3;

fn sym(faces: &str, component: Option<usize>) -> BoundaryCondition {
    BoundaryCondition::Symmetry {
        faces: faces.into(),
        component,
    }
}

#[path = "../tests/common/mod.rs"]
mod common;

/// The prone problem of the demo (chest wall fixed, density 1000 kg/m^3) on `mesh`.
fn prone(mesh: Mesh) -> Problem {
    common::gravity_problem(mesh, common::G, common::DENSITY)
}

/// A compression from `reference` along `axis` (0: ML, 2: CC) by [`COMPRESSION`] of the extent.
fn compress(reference: &Mesh, axis: usize) -> (Problem, Vec<Vector3<f64>>) {
    let p = Problem::new(
        reference.clone(),
        Box::new(NeoHookean::new(C1).unwrap()),
        Incompressibility::Mixed,
        vec![
            sym("chest_wall", Some(1)),
            sym("symmetry_x", None),
            sym("symmetry_z", None),
        ],
        None,
        vec![],
        SolverSettings::default(),
    )
    .unwrap();
    let pos = reference.node_positions();
    let ext: [f64; 3] = std::array::from_fn(|a| pos.iter().map(|q| q[a]).fold(0.0, f64::max));
    let mut normal = [0.0; 3];
    normal[axis] = -1.0;
    let mut point = [0.5 * ext[0], 0.5 * ext[1], 0.5 * ext[2]];
    point[axis] = ext[axis];
    let mut to = point;
    to[axis] = (1.0 - COMPRESSION) * ext[axis];
    let plate = PlateSpec {
        name: if axis == 0 { "ml" } else { "cc" }.into(),
        normal,
        point,
        travel: 0.0,
        to: Some(to),
        start_touching: true,
        size: None,
        t1: None,
        friction: 0.0,
    };
    let contact = ContactSet::new(&p, &[plate], &ContactSettings::default()).unwrap();
    let contributions: Vec<Box<dyn Contribution>> = vec![Box::new(contact)];
    let mut solver = Solver::new(&p, contributions).unwrap();
    let sol = solver
        .solve(&mut |_| {})
        .unwrap_or_else(|f| panic!("{}", f.error));
    let x = sol.state.geometry(&p);
    (p, x)
}

/// The CC and ML mammograms of the tumour (at the material point `tumour` of `truth`, the true
/// unloaded reference: the images are what the real compressions show), back-projected through
/// the compressions simulated from the `model` reference and intersected: the located centre in
/// `model`'s reference configuration.
fn locate(model: &Mesh, truth: &Mesh, tumour: Vector3<f64>) -> Vector3<f64> {
    let mirrors = Mirror::quarter_phantom;
    let truth_ref = Configuration::reference(truth)
        .with_mirrors(mirrors())
        .unwrap();
    let truth_map = InverseMap::new(truth_ref).unwrap();
    let model_ref = Configuration::reference(model)
        .with_mirrors(mirrors())
        .unwrap();
    let inclusion = Inclusion {
        shape: Shape::Sphere {
            centre: tumour,
            radius: 0.5 * TUMOUR_SIZE,
        },
        mu: 85.0,
    };
    let mut sets = Vec::new();
    for (axis, up) in [(2, Vector3::x()), (0, Vector3::y())] {
        let (pt, xt) = compress(truth, axis);
        let imaged = Configuration::new(&pt.mesh, &xt)
            .and_then(|c| c.with_mirrors(mirrors()))
            .unwrap();
        let image_view = View::new(imaged, 8).unwrap();
        let det = image_view
            .fit_detector(Vector3::ith(axis, 1.0), up, PIXEL, 0.005)
            .unwrap();
        let img = image_view
            .render(&det, &truth_map, &[inclusion], &RenderOptions::default())
            .unwrap();
        let roi = detect_roi(&img, 0.25 * TUMOUR_SIZE.min(0.002)).unwrap();
        let (pm, xm) = compress(model, axis);
        let simulated = Configuration::new(&pm.mesh, &xm)
            .and_then(|c| c.with_mirrors(mirrors()))
            .unwrap();
        let model_view = View::new(simulated, 8).unwrap();
        sets.push(CandidateSet::from_roi(&model_view, &model_ref, &det, &roi, SAMPLING).unwrap());
    }
    let refs: Vec<&CandidateSet> = sets.iter().collect();
    localise(&refs, None).unwrap().centroid
}

/// Where the material point at `p` of configuration `from` lies in configuration `to` (the same
/// mesh topology).
fn carry(from: &Mesh, to: &Mesh, p: Vector3<f64>) -> Vector3<f64> {
    let map = InverseMap::new(
        Configuration::reference(from)
            .with_mirrors(Mirror::quarter_phantom())
            .unwrap(),
    )
    .unwrap();
    let target = Configuration::reference(to)
        .with_mirrors(Mirror::quarter_phantom())
        .unwrap();
    target.point(&map.locate(&p).expect("inside the body"))
}

fn main() {
    let level: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(1);
    let phantom = PhantomSpec::level(PhantomPart::Quarter, level)
        .build(ElementKind::Hermite)
        .unwrap();
    // 1. the image
    let p0 = prone(phantom.clone());
    let sol = Solver::new(&p0, vec![])
        .unwrap()
        .solve(&mut |_| {})
        .unwrap();
    let imaged = phantom.with_geometry(sol.state.geometry(&p0)).unwrap();
    let tumour_prone = carry(&phantom, &imaged, Vector3::from(TUMOUR));
    // 2. unload
    let body = LoadedBody::new(prone(imaged.clone())).unwrap();
    let unloaded = InverseSolver::new(&body).unwrap().unload().unwrap();
    let reference = unloaded.reference;
    let tumour_ref = carry(&imaged, &reference, tumour_prone);
    println!(
        "level {level}: unloaded in {} Newton iterations ({:.2} s); tumour in the reference {:?} mm (phantom truth {:?} mm)",
        unloaded.report.iterations,
        unloaded.report.wall_time_s,
        (tumour_ref * 1e3).as_slice(),
        TUMOUR.map(|v| v * 1e3)
    );
    // 3-5. compress, locate, track back into the prone image; the mammograms are those of the
    // true reference (the phantom), the model is the unloaded reference or the prone shape taken
    // as the reference (no unloading)
    for (name, model) in [
        ("unloaded reference", &reference),
        ("prone shape as reference", &imaged),
    ] {
        let located = locate(model, &phantom, Vector3::from(TUMOUR));
        let back = carry(model, &imaged, located);
        println!(
            "{name}: located {:?} mm in the model; back in the prone image {:?} mm, error there {:.3} mm (tumour {:?} mm)",
            (located * 1e3).as_slice(),
            (back * 1e3).as_slice(),
            (back - tumour_prone).norm() * 1e3,
            (tumour_prone * 1e3).as_slice()
        );
    }
}
