//! The single-step commands on saved states (`state.json` written by `mamma run` or
//! `mamma demo`): `mammogram`, `track`, `locate`, `compare`.

use crate::run::{CliError, SavedState, mirrors_of, track};
use crate::scene::Prepared;
use mamma_tracking::{
    CandidateSet, Configuration, Inclusion, InverseMap, RenderOptions, Roi, Shape, SkinSurface,
    View, localise, read_point_cloud,
};
use nalgebra::Vector3;
use serde::Serialize;
use std::path::Path;

/// A saved state with its rebuilt problem.
pub struct Loaded {
    /// The scene and mesh.
    pub prepared: Prepared,
    /// The state.
    pub state: mamma_mechanics::State,
}

/// Load `state.json`.
pub fn load_state(path: &Path) -> Result<Loaded, CliError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::Input(format!("{}: cannot read: {e}", path.display())))?;
    let saved: SavedState = serde_json::from_str(&text).map_err(|e| {
        CliError::Input(format!(
            "{}:{}: not a mamma state file: {e}",
            path.display(),
            e.line()
        ))
    })?;
    let scene_text = toml::to_string(&saved.scene).map_err(|e| CliError::Input(e.to_string()))?;
    let prepared = saved.scene.prepare(&scene_text, path)?;
    if saved.state.displacement.len() != prepared.problem.mesh.n_dofs() {
        return Err(CliError::Input(format!(
            "{}: the state has {} dofs but its mesh has {}",
            path.display(),
            saved.state.displacement.len(),
            prepared.problem.mesh.n_dofs()
        )));
    }
    Ok(Loaded {
        prepared,
        state: saved.state,
    })
}

/// Parse `x,y,z`.
pub fn parse_vec3(s: &str) -> Result<[f64; 3], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| format!("`{s}`: {e} (expected x,y,z)"))?;
    if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
        return Err(format!("`{s}`: expected three finite numbers x,y,z"));
    }
    Ok([v[0], v[1], v[2]])
}

/// Beam direction and detector column axis of a named view.
pub fn view_axes(view: &str) -> Result<(Vector3<f64>, Vector3<f64>), CliError> {
    Ok(match view {
        "ml" | "x" => (Vector3::x(), Vector3::y()),
        "cc" | "z" => (Vector3::z(), Vector3::x()),
        "y" => (Vector3::y(), Vector3::x()),
        _ => {
            return Err(CliError::Input(format!(
                "unknown view `{view}` (use ml, cc, x, y or z)"
            )));
        }
    })
}

/// `mamma mammogram`: render a state to a PNG (+ JSON sidecar).
pub fn mammogram(
    state: &Path,
    view: &str,
    tumour: Option<[f64; 3]>,
    tumour_size: f64,
    pixel: f64,
    out: &Path,
) -> Result<(), CliError> {
    let l = load_state(state)?;
    let problem = &l.prepared.problem;
    let mesh = &problem.mesh;
    let mirrors = mirrors_of(mesh);
    let x = l.state.geometry(problem);
    let err = |e: mamma_tracking::TrackingError| CliError::Output(e.to_string());
    let reference = Configuration::reference(mesh)
        .with_mirrors(mirrors.clone())
        .map_err(err)?;
    let ref_map = InverseMap::new(reference).map_err(err)?;
    let config = Configuration::new(mesh, &x)
        .and_then(|c| c.with_mirrors(mirrors))
        .map_err(err)?;
    let v = View::new(config, 8).map_err(err)?;
    let (normal, u) = view_axes(view)?;
    let det = v.fit_detector(normal, u, pixel, 0.005).map_err(err)?;
    let inclusions: Vec<Inclusion> = tumour
        .map(|c| Inclusion {
            shape: Shape::Sphere {
                centre: Vector3::from(c),
                radius: 0.5 * tumour_size,
            },
            mu: 85.0,
        })
        .into_iter()
        .collect();
    let img = v
        .render(&det, &ref_map, &inclusions, &RenderOptions::default())
        .map_err(err)?;
    img.write_png(out).map_err(err)?;
    Ok(())
}

/// A tracked point.
#[derive(Serialize)]
pub struct Tracked {
    /// Reference position \[m\].
    pub material: [f64; 3],
    /// Position in the state \[m\] (null: outside the body).
    pub deformed: Option<[f64; 3]>,
}

/// `mamma track`: material points into a state.
pub fn track_points(state: &Path, points: &[[f64; 3]]) -> Result<Vec<Tracked>, CliError> {
    let l = load_state(state)?;
    let x = l.state.geometry(&l.prepared.problem);
    let t = track(&l.prepared.problem.mesh, &x, points)?;
    Ok(points
        .iter()
        .zip(t)
        .map(|(p, d)| Tracked {
            material: *p,
            deformed: d.map(|v| [v.x, v.y, v.z]),
        })
        .collect())
}

/// One view of `mamma locate`: a state, a view name and an ROI rectangle on the fitted
/// detector in mm `[u0, v0, u1, v1]` (as in the mammogram's sidecar).
pub struct LocateView<'a> {
    /// State file.
    pub state: &'a Path,
    /// View name.
    pub view: &'a str,
    /// ROI in detector mm.
    pub roi_mm: [f64; 4],
}

/// Result of `mamma locate`.
#[derive(Serialize)]
pub struct Located {
    /// Centroid of the intersection (reference configuration) \[m\].
    pub centroid: [f64; 3],
    /// Intersection volume \[m^3\].
    pub volume: f64,
    /// Bounding box \[m\].
    pub bbox: [[f64; 3]; 2],
}

/// `mamma locate`: intersect the back-projected ROIs of two or more views.
pub fn locate(views: &[LocateView<'_>], pixel: f64, spacing: f64) -> Result<Located, CliError> {
    if views.len() < 2 {
        return Err(CliError::Input("locate needs at least two views".into()));
    }
    let loaded: Vec<Loaded> = views
        .iter()
        .map(|v| load_state(v.state))
        .collect::<Result<_, _>>()?;
    let err = |e: mamma_tracking::TrackingError| CliError::Output(e.to_string());
    let mut sets = Vec::new();
    for (v, l) in views.iter().zip(&loaded) {
        let mesh = &l.prepared.problem.mesh;
        let mirrors = mirrors_of(mesh);
        let reference = Configuration::reference(mesh)
            .with_mirrors(mirrors.clone())
            .map_err(err)?;
        let x = l.state.geometry(&l.prepared.problem);
        let config = Configuration::new(mesh, &x)
            .and_then(|c| c.with_mirrors(mirrors))
            .map_err(err)?;
        let view = View::new(config, 8).map_err(err)?;
        let (normal, u) = view_axes(v.view)?;
        let det = view.fit_detector(normal, u, pixel, 0.005).map_err(err)?;
        let r = v.roi_mm;
        let roi = Roi::DetectorRect {
            min: [r[0].min(r[2]) * 1e-3, r[1].min(r[3]) * 1e-3],
            max: [r[0].max(r[2]) * 1e-3, r[1].max(r[3]) * 1e-3],
        };
        sets.push(CandidateSet::from_roi(&view, &reference, &det, &roi, spacing).map_err(err)?);
    }
    let refs: Vec<&CandidateSet> = sets.iter().collect();
    let loc = localise(&refs, None).map_err(err)?;
    Ok(Located {
        centroid: [loc.centroid.x, loc.centroid.y, loc.centroid.z],
        volume: loc.volume,
        bbox: [
            [loc.bbox_min.x, loc.bbox_min.y, loc.bbox_min.z],
            [loc.bbox_max.x, loc.bbox_max.y, loc.bbox_max.z],
        ],
    })
}

/// `mamma compare`: distances from a point cloud to the skin of a state.
#[derive(Serialize)]
pub struct Compared {
    /// Points compared.
    pub points: usize,
    /// RMS distance \[m\].
    pub rms: f64,
    /// Largest distance \[m\].
    pub max: f64,
    /// Mean distance \[m\].
    pub mean: f64,
}

/// `mamma compare STATE --points FILE`.
pub fn compare(state: &Path, points: &Path) -> Result<Compared, CliError> {
    let l = load_state(state)?;
    let pts = read_point_cloud(points).map_err(|e| CliError::Input(e.to_string()))?;
    let mesh = &l.prepared.problem.mesh;
    if !mesh.face_sets().contains_key("skin") {
        let mut names: Vec<&str> = mesh.face_sets().keys().map(|k| k.as_str()).collect();
        names.sort_unstable();
        return Err(CliError::Input(format!(
            "{}: `mamma compare` measures distances to the `skin` face set, which this mesh does not have (it has: {})",
            state.display(),
            names.join(", ")
        )));
    }
    let x = l.state.geometry(&l.prepared.problem);
    let err = |e: mamma_tracking::TrackingError| CliError::Output(e.to_string());
    let config = Configuration::new(mesh, &x)
        .and_then(|c| c.with_mirrors(mirrors_of(mesh)))
        .map_err(err)?;
    let skin = SkinSurface::skin(config, 8).map_err(err)?;
    let c = skin.compare(&pts).map_err(err)?;
    Ok(Compared {
        points: c.n,
        rms: c.rms,
        max: c.max,
        mean: c.mean,
    })
}
