//! `mamma fit --points CLOUD --template phantom|MESHFILE --out mesh.json`: a Hermite template
//! fitted to a point cloud ([`mamma_hermite::SurfaceFit`]), written as a mamma mesh file with a
//! report beside it, and `mamma compare --points CLOUD MESHFILE` (a cloud against a mesh file's
//! skin in its reference configuration).
//!
//! Files written next to `--out` (`NAME.json` or `NAME.mesh.json`): the mesh, `NAME.fit.json`
//! ([`FitSummary`]: RMS and max distance per iteration, points used, min det J and scaled
//! Jacobian) and `NAME.residual.png` (the cloud on the fitted skin, each point coloured by its
//! distance from it).
//!
//! Mesh files are written in the format their name says ([`MeshOutFormat`]): `NAME.exnode` or
//! `NAME.exelem` writes the CMISS pair (tricubic Hermite meshes, for cmgui and OpenCMISS),
//! anything else the mamma JSON mesh file. [`convert_mesh`] (`mamma convert IN OUT`) reads any
//! mesh file a scene reads and writes it so.

use crate::error::WorkflowError;
use crate::tools::{Compared, skin_distances};
use mamma_hermite::faces::SKIN;
use mamma_hermite::{
    FitIteration, FitSettings, FitStop, Mesh, PhantomPart, PhantomSpec, Smoothing, SurfaceFit,
    write_cmiss, write_mesh_file,
};
use mamma_io::write_json_atomic;
use mamma_render::{Body, BodyOptions, Camera, ColourScale, Picture, PointCloud};
use mamma_scene::MeshFileSpec;
use mamma_tracking::read_point_cloud;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Size of the residual picture \[pixels\].
const PICTURE_SIZE: [u32; 2] = [900, 700];

/// The template of a fit.
#[derive(Clone, Debug, PartialEq)]
pub enum Template {
    /// The ellipsoid phantom (Hermite) with these semi-axes \[m\], part and level.
    Phantom {
        /// Semi-axes `[a, b, c]` \[m\].
        semi_axes: [f64; 3],
        /// Part model.
        part: PhantomPart,
        /// Mesh level.
        level: usize,
    },
    /// A mesh file (mamma JSON, CMISS pair or Gmsh; the format from the extension or content).
    File(PathBuf),
}

impl Template {
    /// Build the template mesh.
    pub fn build(&self) -> Result<Mesh, WorkflowError> {
        match self {
            Template::Phantom {
                semi_axes,
                part,
                level,
            } => Ok(PhantomSpec {
                semi_axes: *semi_axes,
                ..PhantomSpec::level(*part, *level)
            }
            .build(mamma_hermite::ElementKind::Hermite)?),
            Template::File(path) => read_mesh(path),
        }
    }
}

/// Read a mesh file in any of the formats a scene reads.
pub fn read_mesh(path: &Path) -> Result<Mesh, WorkflowError> {
    let spec = MeshFileSpec {
        file: path.to_path_buf(),
        format: None,
    };
    spec.read(Path::new("")).map_err(|e| match e {
        mamma_scene::mesh::MeshFileError::Mesh(e) => WorkflowError::Mesh(e),
        mamma_scene::mesh::MeshFileError::Missing { path, kind } => {
            WorkflowError::Mesh(mamma_hermite::MeshError::Io {
                path: path.display().to_string(),
                action: mamma_hermite::FileAction::Read,
                kind,
            })
        }
        mamma_scene::mesh::MeshFileError::UnknownFormat { path } => {
            WorkflowError::Mesh(mamma_hermite::MeshError::File {
                path: path.display().to_string(),
                message: "unknown mesh format (expected .json, .exnode/.exelem or .msh)".into(),
            })
        }
    })
}

/// Options of `mamma fit`.
#[derive(Clone, Debug)]
pub struct FitOptions {
    /// The point cloud (CSV, XYZ, PLY, STL) \[m\].
    pub points: PathBuf,
    /// The template.
    pub template: Template,
    /// The mesh file written (format by extension, [`MeshOutFormat::of`]).
    pub out: PathBuf,
    /// The fitted face sets (default `skin`).
    pub face_sets: Vec<String>,
    /// The fit's settings (smoothing weights, iterations, outliers).
    pub settings: FitSettings,
}

impl FitOptions {
    /// Fit `points` with `template` into `out`, the skin, default settings.
    pub fn new(points: impl Into<PathBuf>, template: Template, out: impl Into<PathBuf>) -> Self {
        Self {
            points: points.into(),
            template,
            out: out.into(),
            face_sets: vec![SKIN.into()],
            settings: FitSettings::default(),
        }
    }
}

/// The report of `mamma fit` (`NAME.fit.json`; SI units).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FitSummary {
    /// The point cloud.
    pub points: PathBuf,
    /// Points read.
    pub n_points: usize,
    /// The fitted face sets.
    pub face_sets: Vec<String>,
    /// The smoothing weights used.
    pub smoothing: Smoothing,
    /// Every projection: RMS and max distance \[m\] of the points in use, points used and rejected.
    pub iterations: Vec<FitIteration>,
    /// Why the iteration stopped.
    pub stop: FitStop,
    /// Smallest det(dX/dxi) of the fitted mesh \[m^3 per unit parameter volume\].
    pub min_det_j: f64,
    /// Smallest scaled Jacobian of the fitted mesh.
    pub min_scaled_jacobian: f64,
    /// Elements of the fitted mesh.
    pub elements: usize,
    /// Wall time of the fit \[s\].
    pub time_s: f64,
    /// The mesh file written (`--out`).
    pub mesh: PathBuf,
    /// Every mesh file written (two for a CMISS pair).
    #[serde(default)]
    pub mesh_files: Vec<PathBuf>,
    /// The report written (this, as JSON).
    pub report: PathBuf,
    /// The residual picture written.
    pub picture: PathBuf,
}

/// The file formats a mesh is written in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MeshOutFormat {
    /// The mamma JSON mesh file (`docs/mesh.md`, format `mamma-mesh`): geometry, scale factors,
    /// face sets.
    Mamma,
    /// The cmgui exnode/exelem pair (tricubic Hermite only; the geometry and scale factors, the
    /// face sets are not carried: read back, every boundary face is in `boundary`).
    Cmiss,
}

/// CMISS file extensions.
const EXNODE: &str = "exnode";
const EXELEM: &str = "exelem";

impl MeshOutFormat {
    /// The format `path` names: `.exnode`/`.exelem` CMISS, anything else mamma JSON.
    pub fn of(path: &Path) -> Self {
        match path.extension().and_then(|e| e.to_str()) {
            Some(EXNODE | EXELEM) => MeshOutFormat::Cmiss,
            _ => MeshOutFormat::Mamma,
        }
    }
}

/// Write `mesh` to `path` in the format its name says ([`MeshOutFormat::of`]), creating the
/// directory; every file is written atomically. Returns the files written (two for CMISS:
/// `NAME.exnode` and `NAME.exelem`).
pub fn write_mesh(mesh: &Mesh, path: &Path) -> Result<Vec<PathBuf>, WorkflowError> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| {
            mamma_hermite::MeshError::io(dir, mamma_hermite::FileAction::CreateDirectory, &e)
        })?;
    }
    match MeshOutFormat::of(path) {
        MeshOutFormat::Mamma => {
            write_mesh_file(mesh, path)?;
            Ok(vec![path.to_path_buf()])
        }
        MeshOutFormat::Cmiss => {
            let (node, elem) = (path.with_extension(EXNODE), path.with_extension(EXELEM));
            write_cmiss(mesh, &node, &elem)?;
            Ok(vec![node, elem])
        }
    }
}

/// What [`convert_mesh`] read and wrote.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Converted {
    /// The mesh file read.
    pub input: PathBuf,
    /// The format written.
    pub format: MeshOutFormat,
    /// The files written.
    pub written: Vec<PathBuf>,
    /// Elements of the mesh.
    pub elements: usize,
    /// Nodes of the mesh.
    pub nodes: usize,
}

/// `mamma convert IN OUT`: read any mesh file a scene reads (mamma JSON, CMISS pair, Gmsh) and
/// write it in the format `output` names ([`write_mesh`]).
pub fn convert_mesh(input: &Path, output: &Path) -> Result<Converted, WorkflowError> {
    let mesh = read_mesh(input)?;
    let written = write_mesh(&mesh, output)?;
    Ok(Converted {
        input: input.to_path_buf(),
        format: MeshOutFormat::of(output),
        written,
        elements: mesh.n_elements(),
        nodes: mesh.n_nodes(),
    })
}

/// `NAME.fit.json` and `NAME.residual.png` beside the mesh file `out` (`NAME.mesh.json`,
/// `NAME.json`, `NAME.exnode` or `NAME.exelem`).
fn companions(out: &Path) -> (PathBuf, PathBuf) {
    let name = out.file_name().and_then(|n| n.to_str()).unwrap_or("mesh");
    let stem = [".mesh.json", ".json", ".exnode", ".exelem"]
        .iter()
        .find_map(|suffix| name.strip_suffix(suffix))
        .unwrap_or(name);
    (
        out.with_file_name(format!("{stem}.fit.json")),
        out.with_file_name(format!("{stem}.residual.png")),
    )
}

/// `mamma fit`: fit the template to the cloud, write the mesh, the report and the picture.
pub fn fit_points(opts: &FitOptions) -> Result<FitSummary, WorkflowError> {
    let cloud = read_point_cloud(&opts.points)?;
    let template = opts.template.build()?;
    let faces: Vec<&str> = opts.face_sets.iter().map(String::as_str).collect();
    let t0 = Instant::now();
    let fitted = SurfaceFit::new(&template, &faces)
        .settings(opts.settings.clone())
        .fit(&cloud)?;
    let time_s = t0.elapsed().as_secs_f64();
    let (report_path, picture) = companions(&opts.out);
    let files = write_mesh(&fitted.mesh, &opts.out)?;
    let r = &fitted.report;
    residual_picture(&fitted.mesh, &cloud, &r.distances, &faces, &picture)?;
    let summary = FitSummary {
        points: opts.points.clone(),
        n_points: cloud.len(),
        face_sets: opts.face_sets.clone(),
        smoothing: opts.settings.smoothing,
        iterations: r.iterations.clone(),
        stop: r.stop,
        min_det_j: r.jacobian.min_det,
        min_scaled_jacobian: r.jacobian.min_scaled,
        elements: fitted.mesh.n_elements(),
        time_s,
        mesh: opts.out.clone(),
        mesh_files: files,
        report: report_path.clone(),
        picture,
    };
    write_json_atomic(&report_path, &summary)?;
    Ok(summary)
}

/// The cloud drawn on the fitted face sets, each point coloured by its distance \[mm\].
fn residual_picture(
    mesh: &Mesh,
    cloud: &[Vector3<f64>],
    distances: &[f64],
    faces: &[&str],
    path: &Path,
) -> Result<(), WorkflowError> {
    let render = |source| WorkflowError::FitPicture {
        path: path.to_path_buf(),
        source: Box::new(source),
    };
    let body = Body::new(mesh, mesh.geometry(), &BodyOptions::default()).map_err(render)?;
    let max = distances.iter().cloned().fold(0.0, f64::max);
    let scale = ColourScale::new("distance [mm]")
        .display_scale(1e3)
        .range(0.0, max.max(f64::MIN_POSITIVE));
    let rendered = Picture::new(&body)
        .camera(Camera::new(Vector3::new(-1.0, -0.35, -0.25), Vector3::z()))
        .size(PICTURE_SIZE[0], PICTURE_SIZE[1])
        .points(
            PointCloud::coloured(cloud.to_vec(), distances.to_vec(), scale)
                .map_err(render)?
                .radius(1.5),
        )
        .caption(format!(
            "fit of {} points to {}: distance from the fitted surface",
            cloud.len(),
            faces.join(", ")
        ))
        .render()
        .map_err(render)?;
    rendered.write_png(path).map_err(render)
}

/// `mamma compare --points CLOUD MESHFILE`: distances from a cloud \[m\] to the `skin` of a mesh
/// file in its reference configuration.
pub fn compare_mesh_file(mesh_file: &Path, points: &Path) -> Result<Compared, WorkflowError> {
    let mesh = read_mesh(mesh_file)?;
    let pts = read_point_cloud(points)?;
    skin_distances(&mesh, mesh.geometry(), &pts, mesh_file)
}

/// Parse a phantom part name (`quarter`, `half`, `full`).
pub fn parse_part(s: &str) -> Result<PhantomPart, String> {
    match s {
        "quarter" => Ok(PhantomPart::Quarter),
        "half" => Ok(PhantomPart::Half),
        "full" => Ok(PhantomPart::Full),
        _ => Err(format!("`{s}`: expected quarter, half or full")),
    }
}

/// Whether `path` names a mesh file (CMISS, Gmsh, or a JSON file of format `mamma-mesh`) rather
/// than a `state.json`.
pub fn is_mesh_file(path: &Path) -> bool {
    match path.extension().and_then(|e| e.to_str()) {
        Some("exnode" | "exelem" | "msh") => true,
        Some("json") => std::fs::read_to_string(path).is_ok_and(|t| {
            t.get(..256)
                .unwrap_or(&t)
                .contains(&format!("\"{}\"", mamma_hermite::MESH_FORMAT))
        }),
        _ => false,
    }
}

/// `mamma compare --points CLOUD TARGET`: against a mesh file's reference skin or a solved
/// state's deformed skin.
pub fn compare(target: &Path, points: &Path) -> Result<Compared, WorkflowError> {
    if is_mesh_file(target) {
        compare_mesh_file(target, points)
    } else {
        crate::tools::compare(target, points)
    }
}
