//! `mamma demo`: the seed's demonstration on the built-in phantom, with no input files.
//!
//! 1. the quarter phantom (Hermite, level 1 by default), neo-Hookean c1 = 426 Pa, exactly
//!    incompressible;
//! 2. the CC (plate normal to z) and ML (normal to x) compressions, 37.5 %, frictionless plates,
//!    chest wall sliding; the prone and supine gravity states, chest wall fixed;
//! 3. simulated mammograms of both compressed states with a spherical tumour at a material point
//!    (mirrored to the whole breast);
//! 4. the tumour's region of interest detected in each mammogram, back-projected through the
//!    compressed body to the reference configuration, the two candidate sets intersected: the
//!    localised tumour and its error against the true material point;
//! 5. the localised point tracked forward into the prone and supine states.
//!
//! Writes `report.md` (with the images), `summary.json`, the mammograms (PNG + JSON sidecars),
//! a picture of the candidate sets, and a VTU file per state.

use crate::run::{
    CliError, SavedState, Staging, mirrors_of, solve_prepared, state_grid, track, write_atomic,
    write_json_atomic,
};
use crate::scene::{Prepared, Scene, TrackedPoint};
use crate::vtu::write_vtu;
use mamma_contact::{ContactSettings, PlateSpec};
use mamma_hermite::{ElementKind, MeshSpec, PhantomPart};
use mamma_material::MaterialSpec;
use mamma_mechanics::{BoundaryCondition, Gravity, Incompressibility, SolverSettings, State};
use mamma_tracking::{
    CandidateSet, Configuration, Inclusion, InverseMap, RenderOptions, Shape, View, detect_roi,
    localise,
};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of `mamma demo`.
#[derive(Clone, Debug)]
pub struct DemoOptions {
    /// Output directory.
    pub out: PathBuf,
    /// Replace an existing result.
    pub force: bool,
    /// No progress output.
    pub quiet: bool,
    /// Tumour centre, a material point of the undeformed breast \[m\].
    pub tumour: [f64; 3],
    /// Tumour diameter \[m\].
    pub tumour_size: f64,
    /// Phantom semi-axes `[a, b, c]` \[m\].
    pub phantom: [f64; 3],
    /// Mesh level.
    pub level: usize,
    /// Mammogram pixel size \[m\].
    pub pixel: f64,
}

impl Default for DemoOptions {
    fn default() -> Self {
        Self {
            out: PathBuf::from("demo-out"),
            force: false,
            quiet: false,
            tumour: [0.012, 0.060, 0.025],
            tumour_size: 0.005,
            phantom: [0.040, 0.120, 0.080],
            level: 1,
            pixel: 0.5e-3,
        }
    }
}

/// The demonstration scenes of a phantom (also the example scenes' content).
pub fn demo_scene(kind: &str, phantom: [f64; 3], level: usize) -> Scene {
    let [a, b, c] = phantom;
    let mesh = MeshSpec::Phantom {
        semi_axes: phantom,
        part: PhantomPart::Quarter,
        level: Some(level),
        core: None,
        radial: None,
        core_fraction: [0.4, 0.5, 0.4],
        element: ElementKind::Hermite,
        refine: 0,
    };
    let sym = vec![
        BoundaryCondition::Symmetry {
            faces: "symmetry_x".into(),
            component: None,
        },
        BoundaryCondition::Symmetry {
            faces: "symmetry_z".into(),
            component: None,
        },
    ];
    let sliding = BoundaryCondition::Symmetry {
        faces: "chest_wall".into(),
        component: Some(1),
    };
    let fixed = BoundaryCondition::Fixed {
        faces: "chest_wall".into(),
    };
    let (boundary, gravity, plates) = match kind {
        "ml" => (
            [vec![sliding], sym].concat(),
            None,
            vec![PlateSpec {
                name: "ml".into(),
                normal: [-1.0, 0.0, 0.0],
                point: [a, 0.5 * b, 0.5 * c],
                travel: 0.0,
                to: Some([0.625 * a, 0.5 * b, 0.5 * c]),
                start_touching: true,
                size: None,
                t1: None,
                friction: 0.0,
            }],
        ),
        "cc" => (
            [vec![sliding], sym].concat(),
            None,
            vec![PlateSpec {
                name: "cc".into(),
                normal: [0.0, 0.0, -1.0],
                point: [0.5 * a, 0.5 * b, c],
                travel: 0.0,
                to: Some([0.5 * a, 0.5 * b, 0.625 * c]),
                start_touching: true,
                size: None,
                t1: None,
                friction: 0.0,
            }],
        ),
        "prone" | "supine" => (
            [vec![fixed], sym].concat(),
            Some(Gravity {
                density: 1000.0,
                acceleration: [0.0, if kind == "prone" { 9.81 } else { -9.81 }, 0.0],
            }),
            vec![],
        ),
        _ => (sym, None, vec![]),
    };
    Scene {
        name: Some(format!("phantom-{kind}")),
        description: Some(match kind {
            "ml" => {
                "Quarter phantom, ML compression: frictionless plate normal to x, 37.5 %".into()
            }
            "cc" => {
                "Quarter phantom, CC compression: frictionless plate normal to z, 37.5 %".into()
            }
            "prone" => "Quarter phantom prone: gravity along +y, chest wall fixed".into(),
            _ => "Quarter phantom supine: gravity along -y, chest wall fixed".into(),
        }),
        mesh,
        material: MaterialSpec::NeoHookean { c1: 426.0 },
        incompressibility: Incompressibility::Mixed,
        boundary,
        gravity,
        traction: vec![],
        contact: if plates.is_empty() {
            None
        } else {
            Some(ContactSettings::default())
        },
        plates,
        solver: SolverSettings::default(),
        points: vec![
            TrackedPoint {
                name: "nipple".into(),
                material: [0.0, b, 0.0],
            },
            TrackedPoint {
                name: "interior".into(),
                material: [0.25 * a, 0.5 * b, 0.25 * c],
            },
        ],
        output: Default::default(),
        accuracy: None,
    }
}

/// Localisation part of the demo summary.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LocalisationSummary {
    /// True tumour centre (material point) \[m\].
    pub truth: [f64; 3],
    /// Localised centre \[m\].
    pub estimate: [f64; 3],
    /// Distance between them \[m\].
    pub error: f64,
    /// Volume of the intersection of the candidate sets \[m^3\].
    pub volume: f64,
    /// Bounding box of the intersection \[m\].
    pub bbox: [[f64; 3]; 2],
}

/// One state of the demo.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct StateSummary {
    /// Scene name.
    pub name: String,
    /// Unknowns.
    pub dofs: usize,
    /// Load steps.
    pub load_steps: usize,
    /// Newton iterations.
    pub newton_iterations: usize,
    /// Wall time \[s\].
    pub wall_time_s: f64,
    /// V/V0.
    pub volume_ratio: f64,
    /// Plates.
    pub plates: Vec<crate::run::PlateSummary>,
    /// Tracked points (the scene's, then the tumour truth and estimate).
    pub points: Vec<crate::run::PointSummary>,
}

/// `summary.json` of the demo.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DemoSummary {
    /// Phantom semi-axes \[m\].
    pub phantom: [f64; 3],
    /// Tumour diameter \[m\].
    pub tumour_size: f64,
    /// The four states.
    pub states: Vec<StateSummary>,
    /// The localisation.
    pub localisation: LocalisationSummary,
    /// Whole demo wall time \[s\].
    pub wall_time_s: f64,
}

fn view_axes(kind: &str) -> (Vector3<f64>, Vector3<f64>) {
    match kind {
        "ml" => (Vector3::x(), Vector3::y()),
        _ => (Vector3::z(), Vector3::x()),
    }
}

/// The result of [`locate_tumour`].
pub struct Located {
    /// Truth, estimate, error, intersection.
    pub localisation: LocalisationSummary,
    /// One line per view (detector, ROI and candidate-set sizes).
    pub notes: Vec<String>,
}

/// Render each compressed view with a spherical tumour of diameter `size` at the material point
/// `tumour`, detect the ROI, back-project it through the compressed body and intersect the views'
/// candidate sets in the reference configuration. With `out`, writes the mammograms (16-bit PNG +
/// sidecar and a display PNG) and the picture of the candidate sets.
pub fn locate_tumour(
    views: &[(&str, &Prepared, &State)],
    tumour: Vector3<f64>,
    size: f64,
    pixel: f64,
    out: Option<&Path>,
) -> Result<Located, CliError> {
    let mesh = &views[0].1.problem.mesh;
    let mirrors = mirrors_of(mesh);
    let err = |e: mamma_tracking::TrackingError| CliError::Output(e.to_string());
    let reference = Configuration::reference(mesh)
        .with_mirrors(mirrors.clone())
        .map_err(err)?;
    let ref_map = InverseMap::new(reference.clone()).map_err(err)?;
    let inclusion = Inclusion {
        shape: Shape::Sphere {
            centre: tumour,
            radius: 0.5 * size,
        },
        mu: 85.0,
    };
    let mut sets = Vec::new();
    let mut notes = Vec::new();
    for (kind, prepared, state) in views {
        let x = state.geometry(&prepared.problem);
        let config = Configuration::new(&prepared.problem.mesh, &x)
            .and_then(|c| c.with_mirrors(mirrors.clone()))
            .map_err(err)?;
        let view = View::new(config, 8).map_err(err)?;
        let (normal, u) = view_axes(kind);
        let det = view.fit_detector(normal, u, pixel, 0.005).map_err(err)?;
        let img = view
            .render(
                &det,
                &ref_map,
                std::slice::from_ref(&inclusion),
                &RenderOptions::default(),
            )
            .map_err(err)?;
        if let Some(dir) = out {
            img.write_png(dir.join(format!("mammogram-{kind}.png")))
                .map_err(err)?;
            display_png(&img, &dir.join(format!("mammogram-{kind}-display.png")))?;
        }
        let roi = detect_roi(&img, 0.25 * size.min(0.002))
            .map_err(|e| CliError::Output(format!("{kind}: ROI detection: {e}")))?;
        let npix = roi.pixels(&det).map_err(err)?.len();
        let set = CandidateSet::from_roi(&view, &reference, &det, &roi, 0.5e-3).map_err(err)?;
        notes.push(format!(
            "{}: {} x {} pixels of {:.2} mm; ROI {} pixels; candidate set {} samples",
            kind.to_uppercase(),
            det.extent[0],
            det.extent[1],
            pixel * 1e3,
            npix,
            set.points.len()
        ));
        sets.push(set);
    }
    let refs: Vec<&CandidateSet> = sets.iter().collect();
    let loc = localise(&refs, Some(tumour)).map_err(err)?;
    if let Some(dir) = out
        && sets.len() >= 2
    {
        let [a, b, c] = [
            mesh.node_positions()
                .iter()
                .map(|p| p.x)
                .fold(0.0, f64::max),
            mesh.node_positions()
                .iter()
                .map(|p| p.y)
                .fold(0.0, f64::max),
            mesh.node_positions()
                .iter()
                .map(|p| p.z)
                .fold(0.0, f64::max),
        ];
        draw_candidates(
            &dir.join("candidates.png"),
            [a, b, c],
            &sets[0].points,
            &sets[1].points,
            &loc.centroid,
            &tumour,
        )?;
    }
    Ok(Located {
        localisation: LocalisationSummary {
            truth: [tumour.x, tumour.y, tumour.z],
            estimate: [loc.centroid.x, loc.centroid.y, loc.centroid.z],
            error: loc.truth_distance.unwrap_or(f64::NAN),
            volume: loc.volume,
            bbox: [
                [loc.bbox_min.x, loc.bbox_min.y, loc.bbox_min.z],
                [loc.bbox_max.x, loc.bbox_max.y, loc.bbox_max.z],
            ],
        },
        notes,
    })
}

/// Solve one of the demonstration scenes (`"cc"`, `"ml"`, `"prone"`, `"supine"`).
pub fn solve_demo_scene(
    kind: &str,
    phantom: [f64; 3],
    level: usize,
    quiet: bool,
) -> Result<(Prepared, State), CliError> {
    let scene = demo_scene(kind, phantom, level);
    let text = toml::to_string(&scene).map_err(|e| CliError::Output(e.to_string()))?;
    let path = PathBuf::from(format!("<built-in phantom-{kind}>"));
    let prepared = scene.prepare(&text, &path)?;
    let contributions = prepared.contributions(&text, &path)?;
    let (_, result) = solve_prepared(&prepared, contributions, quiet, kind, None)?;
    let sol = result.map_err(|f| CliError::Solve(format!("{kind}: {}", f.error)))?;
    Ok((prepared, sol.state))
}

/// Run the demonstration.
pub fn demo(opts: &DemoOptions) -> Result<DemoSummary, CliError> {
    let t0 = Instant::now();
    let [a, b, c] = opts.phantom;
    if !(opts.tumour_size.is_finite() && opts.tumour_size > 0.0) {
        return Err(CliError::Input("--tumour-size must be > 0".into()));
    }
    // checked here, before anything is solved or written, with the option's name
    if !opts.phantom.iter().all(|v| v.is_finite() && *v > 0.0) {
        return Err(CliError::Input(format!(
            "--phantom {:?} m: the semi-axes must be finite and > 0",
            opts.phantom
        )));
    }
    if opts.level == 0 {
        return Err(CliError::Input(
            "--level must be at least 1 (1: 28 elements in the quarter model)".into(),
        ));
    }
    if !(opts.pixel.is_finite() && opts.pixel > 0.0) {
        return Err(CliError::Input(format!(
            "--pixel {} m must be finite and > 0",
            opts.pixel
        )));
    }
    let tumour = Vector3::from(opts.tumour);
    let e2: f64 = (0..3).map(|i| (tumour[i] / opts.phantom[i]).powi(2)).sum();
    if !(tumour.iter().all(|v| v.is_finite())) || e2 >= 1.0 || tumour.y <= 0.0 {
        return Err(CliError::Input(format!(
            "--tumour {:?} m is not inside the phantom (x/a)^2 + (y/b)^2 + (z/c)^2 < 1, y > 0 with a, b, c = {a}, {b}, {c} m",
            opts.tumour
        )));
    }
    let staging = Staging::new(&opts.out, opts.force)?;
    let dir = staging.dir.clone();
    let mut states = Vec::new();
    let mut solved: Vec<(String, Prepared, State)> = Vec::new();
    for kind in ["cc", "ml", "prone", "supine"] {
        let scene = demo_scene(kind, opts.phantom, opts.level);
        let text = toml::to_string(&scene).map_err(|e| CliError::Output(e.to_string()))?;
        let path = PathBuf::from(format!("<built-in phantom-{kind}>"));
        let prepared = scene.clone().prepare(&text, &path)?;
        let contributions = prepared.contributions(&text, &path)?;
        let t = Instant::now();
        let (mut solver, result) =
            solve_prepared(&prepared, contributions, opts.quiet, kind, None)?;
        let sol = result.map_err(|f| CliError::Solve(format!("{kind}: {}", f.error)))?;
        let wall = t.elapsed().as_secs_f64();
        let mut summary = crate::run::summarise(&prepared, &mut solver, &sol.state, &path)?;
        summary.wall_time_s = wall;
        if prepared.scene.output.vtu {
            let grid = state_grid(&prepared, &sol.state, solver.contributions(), 4)?;
            write_vtu(dir.join(format!("{kind}.vtu")), &grid)
                .map_err(|e| CliError::Output(e.to_string()))?;
        }
        write_json_atomic(
            &dir.join(format!("{kind}-state.json")),
            &SavedState {
                scene: scene.clone(),
                state: sol.state.clone(),
            },
        )?;
        states.push(StateSummary {
            name: kind.into(),
            dofs: summary.dofs,
            load_steps: sol.report.steps.len(),
            newton_iterations: sol.report.newton_iterations,
            wall_time_s: wall,
            volume_ratio: summary.volume_ratio,
            plates: summary.plates,
            points: summary.points,
        });
        drop(solver);
        solved.push((kind.to_string(), prepared, sol.state));
    }

    let views: Vec<(&str, &Prepared, &State)> = solved
        .iter()
        .take(2)
        .map(|(k, p, s)| (k.as_str(), p, s))
        .collect();
    let located = locate_tumour(&views, tumour, opts.tumour_size, opts.pixel, Some(&dir))?;
    let (loc, view_notes) = (located.localisation, located.notes);
    let error = loc.error;
    let est = loc.estimate;

    // forward tracking of the estimate (and the truth) into every state
    for (i, (_, prepared, state)) in solved.iter().enumerate() {
        let x = state.geometry(&prepared.problem);
        let t = track(&prepared.problem.mesh, &x, &[opts.tumour, est])?;
        for (name, mat, d) in [
            ("tumour (truth)", opts.tumour, t[0]),
            ("tumour (estimate)", est, t[1]),
        ] {
            states[i].points.push(crate::run::PointSummary {
                name: name.into(),
                material: mat,
                deformed: d.map(|v| [v.x, v.y, v.z]),
            });
        }
    }
    let summary = DemoSummary {
        phantom: opts.phantom,
        tumour_size: opts.tumour_size,
        states,
        localisation: LocalisationSummary { error, ..loc },
        wall_time_s: t0.elapsed().as_secs_f64(),
    };
    write_json_atomic(&dir.join("summary.json"), &summary)?;
    write_atomic(
        &dir.join("report.md"),
        report(&summary, &view_notes).as_bytes(),
    )?;
    staging.commit()?;
    Ok(summary)
}

fn mm(v: &[f64; 3]) -> String {
    format!("({:.2}, {:.2}, {:.2})", v[0] * 1e3, v[1] * 1e3, v[2] * 1e3)
}

fn report(s: &DemoSummary, notes: &[String]) -> String {
    let mut r = String::new();
    let _ = writeln!(r, "# mamma demo: locating a tumour from two mammograms\n");
    let _ = writeln!(
        r,
        "Phantom: half-ellipsoid with semi-axes {} mm (quarter model with symmetry planes), neo-Hookean c1 = 426 Pa, exactly incompressible. Tumour: sphere of {:.1} mm diameter at the material point {} mm.\n",
        mm(&s.phantom),
        s.tumour_size * 1e3,
        mm(&s.localisation.truth)
    );
    let _ = writeln!(r, "## Simulated states\n");
    let _ = writeln!(
        r,
        "| state | dofs | load steps | Newton iterations | wall time [s] | V/V0 - 1 | plate force [N] | nipple [mm] |"
    );
    let _ = writeln!(r, "|---|---|---|---|---|---|---|---|");
    for st in &s.states {
        let force = st
            .plates
            .first()
            .map(|p| format!("{:.4}", p.normal_force))
            .unwrap_or_else(|| "-".into());
        let nipple = st
            .points
            .iter()
            .find(|p| p.name == "nipple")
            .and_then(|p| p.deformed)
            .map(|d| mm(&d))
            .unwrap_or_else(|| "-".into());
        let _ = writeln!(
            r,
            "| {} | {} | {} | {} | {:.2} | {:.1e} | {} | {} |",
            st.name,
            st.dofs,
            st.load_steps,
            st.newton_iterations,
            st.wall_time_s,
            st.volume_ratio - 1.0,
            force,
            nipple
        );
    }
    let _ = writeln!(r, "\nPlate forces are those of the quarter model.\n");
    let _ = writeln!(r, "## Mammograms\n");
    let _ = writeln!(r, "| CC (beam along z) | ML (beam along x) |\n|---|---|");
    let _ = writeln!(
        r,
        "| ![CC](mammogram-cc-display.png) | ![ML](mammogram-ml-display.png) |\n"
    );
    let _ = writeln!(
        r,
        "Display versions: grey = line integral of the attenuation windowed to the body (white = more attenuating), the tumour's own path length in red. The 16-bit data images are `mammogram-cc.png` and `mammogram-ml.png`, with the pixel-to-world transform in their JSON sidecars.\n"
    );
    for n in notes {
        let _ = writeln!(r, "- {n}");
    }
    let l = &s.localisation;
    let _ = writeln!(r, "\n## Localisation\n");
    let _ = writeln!(r, "![candidate sets](candidates.png)\n");
    let _ = writeln!(
        r,
        "Candidate sets of the two views in the reference configuration (CC red, ML blue, common region green, truth white cross, estimate black cross), projected on the x-y, z-y and x-z planes.\n"
    );
    let _ = writeln!(r, "- truth: {} mm", mm(&l.truth));
    let _ = writeln!(
        r,
        "- estimate (centroid of the intersection): {} mm",
        mm(&l.estimate)
    );
    let _ = writeln!(r, "- **error: {:.3} mm**", l.error * 1e3);
    let _ = writeln!(
        r,
        "- intersection: {:.1} mm^3 (tumour {:.1} mm^3), box {} .. {} mm\n",
        l.volume * 1e9,
        std::f64::consts::PI / 6.0 * (s.tumour_size * 1e3).powi(3),
        mm(&l.bbox[0]),
        mm(&l.bbox[1])
    );
    let _ = writeln!(r, "## Forward tracking\n");
    let _ = writeln!(
        r,
        "| state | tumour (truth) [mm] | tumour (estimate) [mm] |\n|---|---|---|"
    );
    for st in &s.states {
        let get = |n: &str| {
            st.points
                .iter()
                .find(|p| p.name == n)
                .and_then(|p| p.deformed)
                .map(|d| mm(&d))
                .unwrap_or_else(|| "outside".into())
        };
        let _ = writeln!(
            r,
            "| {} | {} | {} |",
            st.name,
            get("tumour (truth)"),
            get("tumour (estimate)")
        );
    }
    let _ = writeln!(r, "\nTotal wall time: {:.1} s.", s.wall_time_s);
    r
}

/// An 8-bit display version of a mammogram: the attenuation windowed to the body in grey, the
/// inclusions' path length in red.
fn display_png(img: &mamma_tracking::Mammogram, path: &Path) -> Result<(), CliError> {
    let [w, h] = img.detector.extent;
    let inside: Vec<f64> = img
        .attenuation
        .iter()
        .zip(&img.tissue_path)
        .filter(|(_, t)| **t > 0.0)
        .map(|(a, _)| *a)
        .collect();
    let lo = inside.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = inside.iter().cloned().fold(0.0, f64::max);
    let pmax = img
        .inclusion_path
        .iter()
        .flatten()
        .cloned()
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let mut out = image::RgbImage::new(w as u32, h as u32);
    for j in 0..h {
        for i in 0..w {
            let k = img.detector.index(i, j);
            let g = if img.tissue_path[k] > 0.0 && hi > lo {
                (40.0 + 200.0 * ((img.attenuation[k] - lo) / (hi - lo)).clamp(0.0, 1.0)) as u8
            } else {
                0
            };
            let t: f64 = img.inclusion_path.iter().map(|p| p[k]).sum::<f64>() / pmax;
            let px = if t > 0.0 {
                let t = t.clamp(0.0, 1.0);
                [
                    (g as f64 * (1.0 - t) + 255.0 * t) as u8,
                    (g as f64 * (1.0 - t)) as u8,
                    (g as f64 * (1.0 - t)) as u8,
                ]
            } else {
                [g, g, g]
            };
            out.put_pixel(i as u32, j as u32, image::Rgb(px));
        }
    }
    out.save(path)
        .map_err(|e| CliError::Output(format!("cannot write {}: {e}", path.display())))
}

/// A picture of the two reference-state candidate sets: three orthographic projections.
fn draw_candidates(
    path: &Path,
    phantom: [f64; 3],
    a: &[Vector3<f64>],
    b: &[Vector3<f64>],
    estimate: &Vector3<f64>,
    truth: &Vector3<f64>,
) -> Result<(), CliError> {
    let [sa, sb, sc] = phantom;
    let px = 0.0005; // 0.5 mm per pixel
    let w = |l: f64| (2.0 * l / px).ceil() as u32 + 1;
    // panels: (x horizontal, y vertical), (z, y), (x, z)
    let panels: [(usize, usize, f64, f64); 3] = [(0, 1, sa, sb), (2, 1, sc, sb), (0, 2, sa, sc)];
    let widths: Vec<u32> = panels.iter().map(|p| w(p.2)).collect();
    let height = panels.iter().map(|p| w(p.3)).max().unwrap_or(1);
    let total: u32 = widths.iter().sum::<u32>() + 20;
    let mut img = image::RgbImage::from_pixel(total, height, image::Rgb([40, 40, 40]));
    let mut x0 = 0u32;
    for (k, &(h, v, lh, lv)) in panels.iter().enumerate() {
        let to_px = |p: &Vector3<f64>| -> Option<(u32, u32)> {
            let i = ((p[h] + lh) / px).round();
            let j = ((lv - p[v]) / px).round();
            if i < 0.0 || j < 0.0 || i >= widths[k] as f64 || j >= height as f64 {
                None
            } else {
                Some((x0 + i as u32, j as u32))
            }
        };
        // outline of the ellipse section
        for t in 0..2000 {
            let th = t as f64 / 2000.0 * std::f64::consts::TAU;
            let mut p = Vector3::zeros();
            p[h] = lh * th.cos();
            p[v] = lv * th.sin();
            if let Some((i, j)) = to_px(&p) {
                img.put_pixel(i, j, image::Rgb([160, 160, 160]));
            }
        }
        let mut count = std::collections::HashMap::new();
        for p in a {
            if let Some(q) = to_px(p) {
                *count.entry(q).or_insert(0u8) |= 1;
            }
        }
        for p in b {
            if let Some(q) = to_px(p) {
                *count.entry(q).or_insert(0u8) |= 2;
            }
        }
        for (q, m) in count {
            let c = match m {
                1 => [220, 60, 60],
                2 => [60, 110, 230],
                _ => [60, 220, 90],
            };
            img.put_pixel(q.0, q.1, image::Rgb(c));
        }
        for (p, col) in [(truth, [255, 255, 255]), (estimate, [0, 0, 0])] {
            if let Some((i, j)) = to_px(p) {
                for d in -6i32..=6 {
                    for (di, dj) in [(d, 0), (0, d)] {
                        let (ii, jj) = (i as i32 + di, j as i32 + dj);
                        if ii >= 0 && jj >= 0 && (ii as u32) < total && (jj as u32) < height {
                            img.put_pixel(ii as u32, jj as u32, image::Rgb(col));
                        }
                    }
                }
            }
        }
        x0 += widths[k] + 10;
    }
    img.save(path)
        .map_err(|e| CliError::Output(format!("cannot write {}: {e}", path.display())))
}
