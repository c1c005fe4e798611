//! Pictures of the demo's phantom states, drawn with `mamma-render` (the images of
//! `docs/render.md`).
//!
//! `cargo run --release -p mamma-render --example render_states -- [OUT_DIR]` (default
//! `docs/images`)
//!
//! Solves the demo's four states of the level-1 quarter phantom with the library APIs (the same
//! scenes as `mamma demo`: 80 x 120 x 160 mm half-ellipsoid, neo-Hookean c1 = 426 Pa, exactly
//! incompressible; CC and ML compressions of 37.5 % by frictionless plates with the chest wall
//! sliding; prone and supine gravity with the chest wall fixed), localises the demo's 5 mm
//! tumour from the CC and ML mammograms, and writes
//!
//! - `render-reference.png`, `render-cc.png`, `render-ml.png`, `render-prone.png`,
//!   `render-supine.png`: each state with the tumour marked (seen through the skin), plates,
//!   displacement colour map or gravity arrow;
//! - `render-cc-j.png`: the CC state coloured by `J = det F` (red-blue, centred on 1);
//! - `render-scan-ml.png`: the compressed ML phantom with a synthetic scanned point cloud (CSV,
//!   read back with `mamma_tracking::read_point_cloud`) as dots coloured by their distance to the
//!   skin (the paper's Figure 1);
//! - `render-candidates.png`, `render-intersection.png`: the two candidate sets in the reference
//!   breast and their intersection (the paper's Figures 4 and 5).
//!
//! Prints, for each picture, where a few known points fall in it (to check against the image).

use mamma_contact::{ContactSet, ContactSettings, Plate, PlateSpec};
use mamma_hermite::{ElementKind, Mesh, PhantomPart, PhantomSpec};
use mamma_material::NeoHookean;
use mamma_mechanics::{
    BoundaryCondition, Contribution, Gravity, Incompressibility, Problem, Solver, SolverSettings,
    State,
};
use mamma_render::{
    Body, BodyOptions, Camera, Colour, ColourScale, LineStyle, Marker, Picture, PlateQuad,
    PointCloud, Quantity, Rendered, Style, Visibility,
};
use mamma_tracking::{
    CandidateSet, Configuration, Inclusion, InverseMap, Localisation, Mirror, RenderOptions, Shape,
    SkinSurface, View, detect_roi, localise, map_point,
};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Phantom semi-axes `[a, b, c]` \[m\] (the demo's).
const SEMI_AXES: [f64; 3] = [0.040, 0.120, 0.080];
/// The demo's tumour: centre (material point) \[m\] and diameter \[m\].
const TUMOUR: [f64; 3] = [0.012, 0.060, 0.025];
const TUMOUR_SIZE: f64 = 0.005;
/// Plate travel: 37.5 % compression of the semi-axis.
const COMPRESSED: f64 = 0.625;
/// Standard gravity \[m/s^2\] and the phantom's density \[kg/m^3\].
const G: f64 = 9.81;
const DENSITY: f64 = 1000.0;
/// Picture size \[pixels\].
const SIZE: [u32; 2] = [480, 380];
/// Synthetic scan: points and the standard deviation of their normal noise \[m\].
const SCAN_POINTS: usize = 2000;
const SCAN_NOISE: f64 = 0.5e-3;

/// One solved state.
struct Solved {
    kind: &'static str,
    problem: Problem,
    state: State,
    plates: Vec<Plate>,
    gravity: Option<Vector3<f64>>,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("docs/images"));
    std::fs::create_dir_all(&out)?;
    let mesh = PhantomSpec::level(PhantomPart::Quarter, 1).build(ElementKind::Hermite)?;
    let t = Instant::now();
    let states: Vec<Solved> = ["cc", "ml", "prone", "supine"]
        .into_iter()
        .map(|k| solve(&mesh, k))
        .collect::<Result<_, _>>()?;
    println!("solved 4 states in {:.1} s", t.elapsed().as_secs_f64());
    let mirrors = Mirror::quarter_phantom();
    let tumour = Vector3::from(TUMOUR);
    let t = Instant::now();
    let reference = Body::new(
        &mesh,
        mesh.geometry(),
        &BodyOptions::mirrored(mirrors.clone()),
    )?;
    reference_picture(&reference, &tumour, &out)?;
    for s in &states {
        state_picture(s, Quantity::DisplacementMagnitude, &mirrors, &tumour, &out)?;
    }
    state_picture(&states[0], Quantity::VolumeRatio, &mirrors, &tumour, &out)?;
    scan_picture(&states[1], &mirrors, &out)?;
    let (sets, loc) = candidate_sets(&mesh, &states[..2], &mirrors, &tumour)?;
    candidate_pictures(&reference, &sets, &loc, &tumour, &out)?;
    println!("pictures in {:.1} s", t.elapsed().as_secs_f64());
    Ok(())
}

/// Solve one demo state with the library APIs.
fn solve(mesh: &Mesh, kind: &'static str) -> Result<Solved, Box<dyn std::error::Error>> {
    let [a, b, c] = SEMI_AXES;
    let chest_wall = match kind {
        "cc" | "ml" => BoundaryCondition::Symmetry {
            faces: "chest_wall".into(),
            component: Some(1),
        },
        _ => BoundaryCondition::Fixed {
            faces: "chest_wall".into(),
        },
    };
    let mut bcs = vec![chest_wall];
    for faces in ["symmetry_x", "symmetry_z"] {
        bcs.push(BoundaryCondition::Symmetry {
            faces: faces.into(),
            component: None,
        });
    }
    let gravity = match kind {
        "prone" => Some(Vector3::new(0.0, G, 0.0)),
        "supine" => Some(Vector3::new(0.0, -G, 0.0)),
        _ => None,
    };
    let problem = Problem::new(
        mesh.clone(),
        Box::new(NeoHookean::new(426.0)?),
        Incompressibility::Mixed,
        bcs,
        gravity.map(|g| Gravity {
            density: DENSITY,
            acceleration: g.into(),
        }),
        vec![],
        SolverSettings::default(),
    )?;
    let plate = |name: &str, normal: [f64; 3], point: [f64; 3], to: [f64; 3]| PlateSpec {
        name: name.into(),
        normal,
        point,
        travel: 0.0,
        to: Some(to),
        start_touching: true,
        size: None,
        t1: None,
        friction: 0.0,
    };
    let specs = match kind {
        "ml" => vec![plate(
            "ml",
            [-1.0, 0.0, 0.0],
            [a, 0.5 * b, 0.5 * c],
            [COMPRESSED * a, 0.5 * b, 0.5 * c],
        )],
        "cc" => vec![plate(
            "cc",
            [0.0, 0.0, -1.0],
            [0.5 * a, 0.5 * b, c],
            [0.5 * a, 0.5 * b, COMPRESSED * c],
        )],
        _ => vec![],
    };
    let mut contributions: Vec<Box<dyn Contribution>> = Vec::new();
    let mut plates = Vec::new();
    if !specs.is_empty() {
        let set = ContactSet::new(&problem, &specs, &ContactSettings::default())?;
        plates = set.plates().to_vec();
        contributions.push(Box::new(set));
    }
    let state = {
        let mut solver = Solver::new(&problem, contributions)?;
        solver
            .solve(&mut |_| {})
            .map_err(|f| f.error.to_string())?
            .state
    };
    Ok(Solved {
        kind,
        problem,
        state,
        plates,
        gravity,
    })
}

/// The camera of a state: the oblique view, or for a gravity state a view from the side with
/// gravity pointing down the screen (the paper's Figure 6).
fn camera_of(s: &Solved) -> Camera {
    match s.gravity {
        Some(g) => Camera::gravity_down(g),
        None => Camera::oblique(),
    }
}

/// The nipple (material point `(0, b, 0)`), marked as a small black sphere.
const NIPPLE: [f64; 3] = [0.0, SEMI_AXES[1], 0.0];

fn nipple_marker(centre: Vector3<f64>) -> Marker {
    Marker::sphere(centre, 1.5e-3).colour(Colour::BLACK)
}

fn lines() -> Style {
    Style {
        mesh_lines: Some(LineStyle::default()),
        body_opacity: 0.4,
        ..Style::default()
    }
}

fn tumour_marker(centre: Vector3<f64>) -> Marker {
    Marker::sphere(centre, 0.5 * TUMOUR_SIZE)
}

fn save(
    r: &Rendered,
    out: &Path,
    name: &str,
    probes: &[(&str, Vector3<f64>)],
) -> Result<(), Box<dyn std::error::Error>> {
    let path = out.join(format!("render-{name}.png"));
    r.write_png(&path)?;
    let (w, h) = r.image.dimensions();
    let size = std::fs::metadata(&path)?.len();
    println!(
        "{}: {w} x {h}, {:.0} kB, pixel {:.3} mm",
        path.display(),
        size as f64 / 1e3,
        r.projection.pixel_size * 1e3
    );
    for (label, p) in probes {
        let [x, y, _] = r.projection.to_image(p);
        println!(
            "    {label} ({:.1}, {:.1}, {:.1}) mm -> image ({x:.1}, {y:.1})",
            p.x * 1e3,
            p.y * 1e3,
            p.z * 1e3
        );
    }
    Ok(())
}

fn reference_picture(
    body: &Body,
    tumour: &Vector3<f64>,
    out: &Path,
) -> Result<(), Box<dyn std::error::Error>> {
    let r = Picture::new(body)
        .camera(Camera::oblique())
        .size(SIZE[0], SIZE[1])
        .style(lines())
        .marker(tumour_marker(*tumour))
        .marker(nipple_marker(NIPPLE.into()))
        .caption("reference (undeformed): tumour red, nipple black")
        .render()?;
    save(
        &r,
        out,
        "reference",
        &[("nipple", NIPPLE.into()), ("tumour", *tumour)],
    )
}

/// The tumour's centre in a deformed state (forward-tracked material point).
fn deformed_point(
    s: &Solved,
    mirrors: &[Mirror],
    material: &Vector3<f64>,
) -> Result<Vector3<f64>, Box<dyn std::error::Error>> {
    let x = s.state.geometry(&s.problem);
    let mesh = &s.problem.mesh;
    let reference = Configuration::reference(mesh).with_mirrors(mirrors.to_vec())?;
    let deformed = Configuration::new(mesh, &x)?.with_mirrors(mirrors.to_vec())?;
    let map = InverseMap::new(reference)?;
    Ok(map_point(&map, &deformed, material)?.ok_or("the tumour is outside the body")?)
}

fn state_picture(
    s: &Solved,
    q: Quantity,
    mirrors: &[Mirror],
    tumour: &Vector3<f64>,
    out: &Path,
) -> Result<(), Box<dyn std::error::Error>> {
    let body = Body::of_state(
        &s.problem,
        &s.state,
        &BodyOptions::mirrored(mirrors.to_vec()),
    )?;
    let centre = deformed_point(s, mirrors, tumour)?;
    let nipple = deformed_point(s, mirrors, &NIPPLE.into())?;
    let values = q.sample(&s.problem, &s.state, &body);
    let finite = values.iter().filter(|v| v.is_finite());
    println!(
        "    {} on the skin: {:.4} .. {:.4}",
        q.name(),
        finite.clone().fold(f64::INFINITY, |a, b| a.min(*b)),
        finite.fold(f64::NEG_INFINITY, |a, b| a.max(*b))
    );
    let mut picture = Picture::new(&body)
        .camera(camera_of(s))
        .size(SIZE[0], SIZE[1])
        .style(lines())
        .field(values, q.scale())?
        .marker(tumour_marker(centre))
        .marker(nipple_marker(nipple))
        .caption(format!(
            "{}: {} on the skin, tumour red, nipple black",
            s.kind.to_uppercase(),
            q.scale().label
        ));
    for p in &s.plates {
        picture = picture.contact_plate(p, s.state.load_factor);
    }
    if let Some(g) = s.gravity {
        picture = picture.gravity(g);
    }
    let r = picture.render()?;
    let mut probes = vec![("tumour", centre), ("nipple", nipple)];
    // the corners of the drawn plate rectangles nearest to the eye
    let corners: Vec<Vector3<f64>> = s
        .plates
        .iter()
        .flat_map(|p| PlateQuad::from_plate(p, s.state.load_factor, &body))
        .flat_map(|q| q.corners())
        .collect();
    for c in &corners {
        probes.push(("plate corner", *c));
    }
    let name = match q {
        Quantity::DisplacementMagnitude => s.kind.to_string(),
        _ => format!("{}-{}", s.kind, q.name()),
    };
    save(&r, out, &name, &probes)
}

/// Figure 1: a synthetic scan of the compressed skin (seeded random skin points moved along the
/// outward normal by Gaussian noise), written as CSV and read back like `mamma compare` does,
/// as dots coloured by their distance to the model's skin.
fn scan_picture(
    s: &Solved,
    mirrors: &[Mirror],
    out: &Path,
) -> Result<(), Box<dyn std::error::Error>> {
    let x = s.state.geometry(&s.problem);
    let mesh = &s.problem.mesh;
    let config = Configuration::new(mesh, &x)?.with_mirrors(mirrors.to_vec())?;
    let skin = mesh.face_set("skin")?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(19);
    let mut csv = String::from("x,y,z\n");
    for _ in 0..SCAN_POINTS {
        let f = skin[rng.random_range(0..skin.len())];
        let st = [rng.random::<f64>(), rng.random::<f64>()];
        let (n, _) = mesh.face_normal(&x, f.element, f.face, st);
        let p = mesh.eval(&x, f.element, f.face.xi(st)) + n * (SCAN_NOISE * gaussian(&mut rng));
        let copy = rng.random_range(0..config.n_copies());
        let p = config.from_part(&p, copy);
        csv.push_str(&format!("{},{},{}\n", p.x, p.y, p.z));
    }
    let file = std::env::temp_dir().join("mamma-render-scan-ml.csv");
    std::fs::write(&file, csv)?;
    let points = mamma_tracking::read_point_cloud(&file)?;
    let distances = SkinSurface::skin(config, 8)?.compare(&points)?;
    let body = Body::new(mesh, &x, &BodyOptions::mirrored(mirrors.to_vec()))?;
    let scale = ColourScale::new("distance [mm]")
        .display_scale(1e3)
        .range(0.0, distances.max);
    let mut picture = Picture::new(&body)
        .camera(Camera::new(Vector3::new(-1.0, -0.35, -0.25), Vector3::z()))
        .size(SIZE[0], SIZE[1])
        .points(PointCloud::coloured(
            points.clone(),
            distances.distances.clone(),
            scale,
        )?)
        .caption(format!(
            "ML: {} synthetic scan points (0.5 mm noise)",
            points.len()
        ));
    for p in &s.plates {
        picture = picture.contact_plate(p, s.state.load_factor);
    }
    let r = picture.render()?;
    println!(
        "    scan: {} points, RMS distance {:.3} mm, max {:.3} mm",
        distances.n,
        distances.rms * 1e3,
        distances.max * 1e3
    );
    save(&r, out, "scan-ml", &[("first scan point", points[0])])
}

/// A standard normal sample (Box-Muller).
fn gaussian(rng: &mut impl Rng) -> f64 {
    let (u, v): (f64, f64) = (rng.random::<f64>().max(1e-300), rng.random());
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

/// The demo's localisation: mammograms of the CC and ML states with the tumour, ROIs, candidate
/// sets back-projected to the reference breast, their intersection.
fn candidate_sets(
    mesh: &Mesh,
    views: &[Solved],
    mirrors: &[Mirror],
    tumour: &Vector3<f64>,
) -> Result<(Vec<CandidateSet>, Localisation), Box<dyn std::error::Error>> {
    let reference = Configuration::reference(mesh).with_mirrors(mirrors.to_vec())?;
    let ref_map = InverseMap::new(reference.clone())?;
    let inclusion = Inclusion {
        shape: Shape::Sphere {
            centre: *tumour,
            radius: 0.5 * TUMOUR_SIZE,
        },
        mu: 85.0,
    };
    let mut sets = Vec::new();
    for s in views {
        let x = s.state.geometry(&s.problem);
        let view = View::new(
            Configuration::new(mesh, &x)?.with_mirrors(mirrors.to_vec())?,
            8,
        )?;
        let (normal, u) = if s.kind == "ml" {
            (Vector3::x(), Vector3::y())
        } else {
            (Vector3::z(), Vector3::x())
        };
        let det = view.fit_detector(normal, u, 0.5e-3, 0.005)?;
        let img = view.render(
            &det,
            &ref_map,
            std::slice::from_ref(&inclusion),
            &RenderOptions::default(),
        )?;
        let roi = detect_roi(&img, 0.25 * TUMOUR_SIZE.min(0.002))?;
        sets.push(CandidateSet::from_roi(
            &view, &reference, &det, &roi, 0.5e-3,
        )?);
    }
    let refs: Vec<&CandidateSet> = sets.iter().collect();
    let loc = localise(&refs, Some(*tumour))?;
    println!(
        "    localisation error {:.3} mm, {} common voxels",
        loc.truth_distance.unwrap_or(f64::NAN) * 1e3,
        loc.n_voxels
    );
    Ok((sets, loc))
}

fn candidate_pictures(
    body: &Body,
    sets: &[CandidateSet],
    loc: &Localisation,
    tumour: &Vector3<f64>,
    out: &Path,
) -> Result<(), Box<dyn std::error::Error>> {
    let style = Style {
        body_opacity: 0.3,
        mesh_lines: Some(LineStyle::default()),
        ..Style::default()
    };
    // from the front (nipple towards the viewer), a little from the side and above: the CC set
    // runs down the screen, the ML set across it
    let camera = Camera::new(Vector3::new(-0.3, -1.0, -0.25), Vector3::z());
    let common: Vec<Vector3<f64>> = loc
        .grid
        .cells()
        .iter()
        .map(|c| loc.grid.cell_centre(c))
        .collect();
    let r = Picture::new(body)
        .camera(camera.clone())
        .size(SIZE[0], SIZE[1])
        .style(style.clone())
        .points(PointCloud::uniform(sets[0].points.clone(), Colour::RED).radius(1.0))
        .points(PointCloud::uniform(sets[1].points.clone(), Colour::BLUE).radius(1.0))
        .points(
            PointCloud::uniform(common.clone(), Colour::GREEN)
                .radius(1.5)
                .visibility(Visibility::OnTop),
        )
        .caption("candidates in the reference breast: CC red, ML blue, both green")
        .render()?;
    save(
        &r,
        out,
        "candidates",
        &[("tumour", *tumour), ("estimate", loc.centroid)],
    )?;
    let r = Picture::new(body)
        .camera(camera.centred_on(*tumour).zoom(8.0))
        .size(SIZE[0], SIZE[1])
        .style(style)
        .points(PointCloud::uniform(common, Colour::GREEN).radius(2.5))
        .marker(
            Marker::sphere(loc.centroid, 0.3e-3)
                .colour(Colour::BLACK)
                .visibility(Visibility::OnTop),
        )
        .marker(
            Marker::sphere(*tumour, 0.3e-3)
                .colour(Colour::RED)
                .visibility(Visibility::OnTop),
        )
        .caption(format!(
            "intersection {:.0} mm^3: estimate black, truth red, error {:.2} mm",
            loc.volume * 1e9,
            loc.truth_distance.unwrap_or(f64::NAN) * 1e3
        ))
        .render()?;
    save(
        &r,
        out,
        "intersection",
        &[("tumour", *tumour), ("estimate", loc.centroid)],
    )
}
