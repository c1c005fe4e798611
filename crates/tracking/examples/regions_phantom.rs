//! Phantom studies with tissue regions (docs/regions.md):
//!
//! ```sh
//! cargo run --release -p mamma-tracking --example regions_phantom -- skin   | tee /tmp/regions-skin.log
//! cargo run --release -p mamma-tracking --example regions_phantom -- tumour | tee /tmp/regions-tumour.log
//! ```
//!
//! * `skin`: a skin layer 1.5 mm thick, 18x stiffer, on the quarter phantom; ML and CC
//!   compressions (frictionless plates, 37.5 %) at levels 1 and 2 and several quadratures against
//!   the homogeneous phantom: plate force, nipple, skin points and volume, iterations.
//! * `tumour`: a 5 mm tumour 5x stiffer at the demo's site (12, 60, 25) mm; ML and CC compressed;
//!   mammograms with attenuation per region (fat, a gland ellipsoid, carcinoma: Johns and Yaffe
//!   1987 at 20 keV); ROIs by contrast against the same view without the tumour's contrast;
//!   back-projection and localisation; the tumour centre's displacement against the homogeneous
//!   model.
use mamma_contact::{ContactSet, ContactSettings, PlateSpec};
use mamma_hermite::region::Shape as RegionShape;
use mamma_hermite::{ElementKind, PhantomPart, PhantomSpec, RegionRule, Regions, Rule, Selector};
use mamma_material::{MaterialSpec, NeoHookean};
use mamma_mechanics::{
    BoundaryCondition, Incompressibility, MaterialRegions, Problem, Solver, SolverSettings, State,
};
use mamma_tracking::{
    AttenuationMap, CandidateSet, Configuration, CopyPolicy, InverseMap, MU_CARCINOMA_20KEV,
    MU_FAT_20KEV, MU_GLANDULAR_20KEV, Mirror, RenderOptions, TissueAttenuation, View,
    detect_roi_contrast, localise,
};
use nalgebra::Vector3;
use std::sync::Arc;
use std::time::Instant;

/// The phantom's matrix `c1` \[Pa\] (the benchmark scenes').
const C1: f64 = 426.0;
/// Skin thickness \[m\] and stiffness over the soft tissue (literature.md: 1.5-2 mm, ~18x).
const SKIN_DEPTH: f64 = 1.5e-3;
const SKIN_RATIO: f64 = 18.0;
/// The demo's tumour: centre \[m\], radius \[m\], stiffness ratio (Samani 2007: 3-6x).
const TUMOUR: [f64; 3] = [0.012, 0.060, 0.025];
const TUMOUR_RADIUS: f64 = 2.5e-3;
const TUMOUR_RATIO: f64 = 5.0;
/// A gland ellipsoid for the attenuation (centre, semi-axes \[m\]); it holds the tumour.
const GLAND_CENTRE: [f64; 3] = [0.0, 0.05, 0.0];
const GLAND_AXES: [f64; 3] = [0.025, 0.04, 0.05];

struct Solved {
    problem: Problem,
    state: State,
    force: f64,
    iterations: usize,
    seconds: f64,
}

fn phantom_problem(level: usize, quadrature: usize) -> Problem {
    let mesh = PhantomSpec::level(PhantomPart::Quarter, level)
        .build(ElementKind::Hermite)
        .unwrap();
    let sym = |f: &str, c: Option<usize>| BoundaryCondition::Symmetry {
        faces: f.into(),
        component: c,
    };
    Problem::new(
        mesh,
        Box::new(NeoHookean::new(C1).unwrap()),
        Incompressibility::Mixed,
        vec![
            sym("chest_wall", Some(1)),
            sym("symmetry_x", None),
            sym("symmetry_z", None),
        ],
        None,
        vec![],
        SolverSettings {
            quadrature: Some(quadrature),
            load_steps: 8,
            ..SolverSettings::default()
        },
    )
    .unwrap()
}

fn plate(view: &str) -> PlateSpec {
    let (normal, point, to) = match view {
        "ml" => ([-1.0, 0.0, 0.0], [0.040, 0.06, 0.04], [0.025, 0.06, 0.04]),
        _ => ([0.0, 0.0, -1.0], [0.02, 0.06, 0.080], [0.02, 0.06, 0.050]),
    };
    PlateSpec {
        name: view.into(),
        normal,
        point,
        travel: 0.0,
        to: Some(to),
        start_touching: true,
        size: None,
        t1: None,
        friction: 0.0,
    }
}

fn solve(problem: Problem, view: &str) -> Solved {
    let t = Instant::now();
    let contact = ContactSet::new(&problem, &[plate(view)], &ContactSettings::default()).unwrap();
    let mut solver = Solver::new(&problem, vec![Box::new(contact)]).unwrap();
    let sol = solver
        .solve(&mut |_| {})
        .unwrap_or_else(|f| panic!("{view}: {}", f.error));
    let force = solver.reports_at(&sol.state)[0].obstacles[0].normal_force;
    let iterations = sol.report.newton_iterations;
    Solved {
        problem,
        state: sol.state,
        force,
        iterations,
        seconds: t.elapsed().as_secs_f64(),
    }
}

/// The deformed position of the material point `x0` (reference, in the modelled part).
fn deformed(s: &Solved, x0: Vector3<f64>) -> Vector3<f64> {
    let conf = Configuration::reference(&s.problem.mesh);
    let map = InverseMap::new(conf).unwrap();
    let (e, xi) = map.locate_in_part(&x0).expect("material point in the body");
    s.state.deformed_point(&s.problem, e, xi)
}

fn skin_regions() -> MaterialRegions {
    MaterialRegions::new()
        .material(
            "skin",
            MaterialSpec::NeoHookean {
                c1: SKIN_RATIO * C1,
            },
            Incompressibility::Mixed,
        )
        .region(
            "skin",
            Selector::SkinLayer {
                faces: vec!["skin".into()],
                depth: SKIN_DEPTH,
            },
            "skin",
        )
}

fn skin_study() {
    let nipple = Vector3::new(0.0, 0.12, 0.0);
    println!(
        "| view | level | Gauss | model | skin points | skin volume [mm^3] | plate force [N] | nipple [mm] | iterations | time [s] |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for (level, quadrature) in [(1, 4), (1, 8), (2, 4)] {
        for view in ["ml", "cc"] {
            for skin in [false, true] {
                if !skin && quadrature != 4 {
                    continue;
                }
                let mut p = phantom_problem(level, quadrature);
                if skin {
                    p = p.with_regions(skin_regions()).unwrap();
                }
                let (points, volume) = p.tissues().map_or((0, 0.0), |t| {
                    let n = t.point_tissues().tissue.iter().filter(|&&k| k == 1).count();
                    (n, t.reference_volumes()[1])
                });
                let s = solve(p, view);
                let x = deformed(&s, nipple) * 1e3;
                println!(
                    "| {view} | {level} | {quadrature} | {} | {points} | {:.0} | {:.4} | ({:.3}, {:.3}, {:.3}) | {} | {:.0} |",
                    if skin { "skin 18x" } else { "homogeneous" },
                    volume * 1e9,
                    s.force,
                    x.x,
                    x.y,
                    x.z,
                    s.iterations,
                    s.seconds
                );
            }
        }
    }
}

fn tumour_regions() -> MaterialRegions {
    MaterialRegions::new()
        .material(
            "tumour",
            MaterialSpec::NeoHookean {
                c1: TUMOUR_RATIO * C1,
            },
            Incompressibility::Mixed,
        )
        .region(
            "tumour",
            Selector::Within(RegionShape::Sphere {
                centre: TUMOUR,
                radius: TUMOUR_RADIUS,
            }),
            "tumour",
        )
}

/// Attenuation tissues: 0 fat, 1 gland, 2 carcinoma (only in the modelled part: the mirror
/// copies of a quarter model would otherwise show four tumours).
fn attenuation(mesh: &mamma_hermite::Mesh, tumour_mu: f64) -> AttenuationMap {
    let rules = vec![
        RegionRule {
            name: "gland".into(),
            rule: Rule::Select {
                selector: Selector::Within(RegionShape::Ellipsoid {
                    centre: GLAND_CENTRE,
                    semi_axes: GLAND_AXES,
                }),
                tissue: 1,
            },
        },
        RegionRule {
            name: "tumour".into(),
            rule: Rule::Select {
                selector: Selector::Within(RegionShape::Sphere {
                    centre: TUMOUR,
                    radius: TUMOUR_RADIUS,
                }),
                tissue: 2,
            },
        },
    ];
    let regions = Arc::new(Regions::new(mesh, rules).unwrap());
    AttenuationMap::new(
        regions,
        vec![
            TissueAttenuation::new(MU_FAT_20KEV),
            TissueAttenuation::new(MU_GLANDULAR_20KEV),
            TissueAttenuation {
                mu: tumour_mu,
                copies: CopyPolicy::ModelledPartOnly,
            },
        ],
    )
    .unwrap()
}

/// Render a view with and without the tumour's contrast, detect the ROI by contrast and
/// back-project it. Returns the candidate set and a note.
fn candidates(s: &Solved, view: &str, pixel: f64) -> (CandidateSet, String) {
    let mesh = &s.problem.mesh;
    let mirrors = Mirror::quarter_phantom();
    let reference = Configuration::reference(mesh)
        .with_mirrors(mirrors.clone())
        .unwrap();
    let ref_map = InverseMap::new(reference.clone()).unwrap();
    let x = s.state.geometry(&s.problem);
    let conf = Configuration::new(mesh, &x)
        .unwrap()
        .with_mirrors(mirrors)
        .unwrap();
    let v = View::new(conf, 8).unwrap();
    let (normal, u) = match view {
        "ml" => (Vector3::x(), Vector3::y()),
        _ => (Vector3::z(), Vector3::x()),
    };
    let det = v.fit_detector(normal, u, pixel, 0.005).unwrap();
    let t = Instant::now();
    let opts = RenderOptions::default();
    let img = v
        .render_regions(
            &det,
            &ref_map,
            &attenuation(mesh, MU_CARCINOMA_20KEV),
            &[],
            &opts,
        )
        .unwrap();
    // the baseline: the tumour attenuating as gland, from the same rays' per-tissue paths
    // (bit for bit a second render, `Mammogram::reweighted`)
    let base = img
        .reweighted(&[MU_FAT_20KEV, MU_GLANDULAR_20KEV, MU_GLANDULAR_20KEV])
        .unwrap();
    let render_s = t.elapsed().as_secs_f64();
    let peak = img
        .attenuation
        .iter()
        .zip(&base.attenuation)
        .map(|(a, b)| a - b)
        .fold(0.0, f64::max);
    // half a millimetre of carcinoma path against gland
    let threshold = 0.5e-3 * (MU_CARCINOMA_20KEV - MU_GLANDULAR_20KEV);
    let roi = detect_roi_contrast(&img, &base, threshold).unwrap();
    let npix = roi.pixels(&det).unwrap().len();
    let set = CandidateSet::from_roi(&v, &reference, &det, &roi, 0.5e-3).unwrap();
    let note = format!(
        "{view}: {} x {} pixels, peak contrast {peak:.4} (A {:.3}), ROI {npix} pixels, render {render_s:.1} s",
        det.extent[0],
        det.extent[1],
        img.attenuation.iter().cloned().fold(0.0, f64::max)
    );
    (set, note)
}

fn tumour_study() {
    let x0 = Vector3::from(TUMOUR);
    for (level, quadrature) in [(1, 8), (2, 8)] {
        let mut sets = Vec::new();
        for view in ["ml", "cc"] {
            let homogeneous = solve(phantom_problem(level, quadrature), view);
            let p = phantom_problem(level, quadrature)
                .with_regions(tumour_regions())
                .unwrap();
            let points = p
                .tissues()
                .unwrap()
                .point_tissues()
                .tissue
                .iter()
                .filter(|&&k| k == 1)
                .count();
            let stiff = solve(p, view);
            let (xh, xs) = (deformed(&homogeneous, x0), deformed(&stiff, x0));
            println!(
                "level {level}, {quadrature}^3 Gauss, {view}: tumour Gauss points {points}; force {:.4} N (homogeneous {:.4} N); tumour centre {:?} mm, moved {:.3} mm against the homogeneous model ({:.3} mm displacement there); {} + {} iterations",
                stiff.force,
                homogeneous.force,
                (xs * 1e3)
                    .iter()
                    .map(|v| (v * 1e3).round() / 1e3)
                    .collect::<Vec<_>>(),
                (xs - xh).norm() * 1e3,
                (xh - x0).norm() * 1e3,
                homogeneous.iterations,
                stiff.iterations
            );
            let (set, note) = candidates(&stiff, view, 0.5e-3);
            println!("  {note}");
            sets.push(set);
        }
        let refs: Vec<&CandidateSet> = sets.iter().collect();
        let loc = localise(&refs, Some(x0)).unwrap();
        println!(
            "level {level}: localisation error {:.3} mm, common region {:.1} mm^3 ({} voxels)",
            loc.truth_distance.unwrap() * 1e3,
            loc.volume * 1e9,
            loc.n_voxels
        );
    }
}

fn main() {
    match std::env::args().nth(1).as_deref() {
        Some("skin") => skin_study(),
        Some("tumour") => tumour_study(),
        _ => {
            skin_study();
            tumour_study();
        }
    }
}
