//! Scene files: the TOML description of one simulation, its validation, and the error messages
//! that name the file, the line and the field.
//!
//! Units: SI throughout (m, Pa, kg/m^3, m/s^2, N). `docs/scenes.md` is the reference.
//!
//! A scene computes only what it declares: no `[[plates]]`, no contact; no `[gravity]`, no body
//! force; no `[[boundary]]` of a face set, no constraint on it.

use crate::locate::{key_line, locate_toml_error, value_line};
use crate::mesh::{MeshFileError, MeshSection, MeshSource, MeshState};
use mamma_contact::{ContactError, ContactSet, ContactSettings, PlateSpec};
use mamma_hermite::{Mesh, MeshError};
use mamma_material::MaterialSpec;
use mamma_mechanics::{
    BoundaryCondition, Contribution, Gravity, Incompressibility, MechanicsError, Problem,
    ProblemField, SolverSettings, Traction,
};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A material point to track \[m\].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackedPoint {
    /// Name (e.g. "nipple").
    pub name: String,
    /// Reference position \[m\].
    pub material: [f64; 3],
}

fn default_subdivisions() -> usize {
    4
}
fn default_true() -> bool {
    true
}

/// What `mamma run` writes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Write VTU files for ParaView. Default true.
    #[serde(default = "default_true")]
    pub vtu: bool,
    /// Sub-cells per element edge in the VTU files (Hermite elements are curved). Default 4.
    #[serde(default = "default_subdivisions")]
    pub vtu_subdivisions: usize,
    /// Write the mesh files `reference.mesh.json` (the reference the scene was solved from) and
    /// `deformed.mesh.json` (the solved shape on the same topology). Default false; a scene
    /// whose mesh is a file or was unloaded always writes `reference.mesh.json`.
    #[serde(default)]
    pub mesh: bool,
}

impl Default for OutputSpec {
    fn default() -> Self {
        Self {
            vtu: true,
            vtu_subdivisions: default_subdivisions(),
            mesh: false,
        }
    }
}

/// A scene file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Short name.
    #[serde(default)]
    pub name: Option<String>,
    /// Free text.
    #[serde(default)]
    pub description: Option<String>,
    /// The mesh: a generator and its parameters, or a mesh file; and its state (reference or
    /// loaded).
    pub mesh: MeshSection,
    /// The constitutive law.
    pub material: MaterialSpec,
    /// Incompressibility treatment. Default mixed (exactly incompressible).
    #[serde(default)]
    pub incompressibility: Incompressibility,
    /// Dirichlet conditions on face sets.
    #[serde(default)]
    pub boundary: Vec<BoundaryCondition>,
    /// Gravity (body force), if any.
    #[serde(default)]
    pub gravity: Option<Gravity>,
    /// Dead tractions or pressures on face sets.
    #[serde(default)]
    pub traction: Vec<Traction>,
    /// Rigid compression plates.
    #[serde(default)]
    pub plates: Vec<PlateSpec>,
    /// Contact settings (used only with plates).
    #[serde(default)]
    pub contact: Option<ContactSettings>,
    /// Newton and load-stepping settings.
    #[serde(default)]
    pub solver: SolverSettings,
    /// Material points to track.
    #[serde(default)]
    pub points: Vec<TrackedPoint>,
    /// Outputs.
    #[serde(default)]
    pub output: OutputSpec,
    /// Accuracy-targeted mode: `[accuracy] target = 1e-4` (or `accuracy = 1e-4`) \[m\] makes
    /// `mamma run` choose the mesh level (see [`crate::accuracy::AccuracySpec`] and `mamma_workflow::accuracy`).
    /// Absent: one solve as given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accuracy: Option<crate::accuracy::AccuracySpec>,
    /// Named materials besides `[material]` (tissue regions, `docs/regions.md`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub materials: Vec<crate::regions::MaterialEntry>,
    /// Which material fills which points, in precedence order (a later region overrides).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub regions: Vec<crate::regions::RegionEntry>,
    /// The tissue class of `[material]` (its X-ray attenuation). Default fat.
    #[serde(default)]
    pub default_tissue: crate::regions::TissueClass,
    /// How a loaded mesh (`[mesh] state = "loaded"`) is unloaded: method and fixed-point
    /// settings. Only with a loaded mesh; absent: the inverse formulation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unload: Option<mamma_unload::UnloadSettings>,
}

/// A scene error with its location.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{}{}: {message}", file.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct SceneError {
    /// The scene file.
    pub file: PathBuf,
    /// 1-based line, when known.
    pub line: Option<usize>,
    /// What is wrong (naming the field).
    pub message: String,
}

/// A scene ready to solve: problem and contributions.
pub struct Prepared {
    /// The scene.
    pub scene: Scene,
    /// The mechanics problem.
    pub problem: Problem,
}

impl Scene {
    /// Read and parse a scene file.
    pub fn from_file(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|e| SceneError {
            file: path.to_path_buf(),
            line: None,
            message: format!("cannot read the scene file: {e}"),
        })?;
        Self::from_str_at(&text, path)
    }

    /// Parse scene text (`path` is used in messages).
    ///
    /// Errors name the file, the 1-based line and the table and field: toml reports an error
    /// inside an internally tagged table (`[mesh]`, `[material]`, `[incompressibility]`,
    /// `[[boundary]]`) at the table's header, so the field is found again in the table's lines
    /// (by name, or by the offending value for a type error).
    pub fn from_str_at(text: &str, path: &Path) -> Result<Scene, SceneError> {
        let scene = toml::from_str::<Scene>(text).map_err(|e| {
            let (line, message) = locate_toml_error(text, &e);
            SceneError {
                file: path.to_path_buf(),
                line,
                message,
            }
        })?;
        check_mixed_fields(text, path)?;
        crate::regions::check_material_mixed_fields(text, path)?;
        Ok(scene)
    }

    /// Build the mesh and the problem, validating every value; errors name the field and, when
    /// it can be found, the line in `text`.
    pub fn prepare(self, text: &str, path: &Path) -> Result<Prepared, SceneError> {
        let mesh = self.build_mesh(text, path)?;
        self.prepare_on(mesh, text, path)
    }

    /// [`Scene::prepare`] on a mesh the caller already built with [`Scene::build_mesh`] of a
    /// scene with the same `[mesh]` table (the build is deterministic, so the result is that of
    /// `prepare`). For callers that prepare variants of one scene (other quadratures, regions or
    /// materials) without re-generating or re-fitting its mesh each time.
    pub fn prepare_on(self, mesh: Mesh, text: &str, path: &Path) -> Result<Prepared, SceneError> {
        let at = |section: &str, index: Option<usize>, key: &str, message: String| SceneError {
            file: path.to_path_buf(),
            line: key_line(text, section, index, key),
            message,
        };
        let mesh = self.version_interfaces(mesh, text, path)?;
        if self.unload.is_some() && self.mesh.state != MeshState::Loaded {
            return Err(at(
                "unload",
                None,
                "method",
                "[unload] applies only to a loaded mesh ([mesh] state = \"loaded\")".into(),
            ));
        }
        if self.mesh.state == MeshState::Loaded && !self.plates.is_empty() {
            return Err(at(
                "plates",
                Some(0),
                "name",
                "[[plates]] a loaded mesh ([mesh] state = \"loaded\") carries gravity, tractions \
                 and supports only: unload it without plates (`mamma unload`), then compress from \
                 the written reference ([mesh] file = \".../reference.mesh.json\")"
                    .into(),
            ));
        }
        let material = self.material.build().map_err(|e| {
            at(
                "material",
                None,
                material_key(&e),
                format!("[material] {e}"),
            )
        })?;
        let problem = Problem::builder(mesh, material)
            .incompressibility(self.incompressibility)
            .boundaries(self.boundary.iter().cloned())
            .gravity(self.gravity)
            .tractions(self.traction.iter().cloned())
            .settings(self.solver.clone())
            .build()
            .map_err(|e| {
                let (section, index, key, message) = self.problem_error(&e);
                let mut err = at(section, index, key, message);
                if err.line.is_none()
                    && let MechanicsError::Mesh(MeshError::UnknownFaceSet { name, .. }) = &e
                {
                    err.line = value_line(text, "faces", name);
                }
                err
            })?;
        let problem = self.apply_regions(problem, text, path)?;
        for (i, p) in self.points.iter().enumerate() {
            if !p.material.iter().all(|v| v.is_finite()) {
                return Err(at(
                    "points",
                    Some(i),
                    "material",
                    format!(
                        "[[points]] #{} `{}`: material must be finite",
                        i + 1,
                        p.name
                    ),
                ));
            }
        }
        if self.output.vtu_subdivisions == 0 || self.output.vtu_subdivisions > 16 {
            return Err(at(
                "output",
                None,
                "vtu_subdivisions",
                "[output] vtu_subdivisions must be between 1 and 16".into(),
            ));
        }
        Ok(Prepared {
            scene: self,
            problem,
        })
    }

    /// Where in the scene a [`Problem::new`] error belongs: section, index of an array of
    /// tables, key, and the message (naming the table and field).
    fn problem_error<'e>(
        &self,
        e: &'e MechanicsError,
    ) -> (&'static str, Option<usize>, &'e str, String) {
        match e {
            MechanicsError::Mesh(MeshError::UnknownFaceSet { name, .. }) => {
                if let Some(i) = self.boundary.iter().position(|b| b.faces() == name) {
                    (
                        "boundary",
                        Some(i),
                        "faces",
                        format!("[[boundary]] #{} faces: {e}", i + 1),
                    )
                } else if let Some(i) = self.traction.iter().position(|t| t.faces == *name) {
                    (
                        "traction",
                        Some(i),
                        "faces",
                        format!("[[traction]] #{} faces: {e}", i + 1),
                    )
                } else {
                    ("", None, "faces", format!("faces: {e}"))
                }
            }
            MechanicsError::InvalidField { field, .. } => self.field_error(*field, e),
            MechanicsError::MaterialDefinition(_) => (
                "incompressibility",
                None,
                "kappa_over_mu",
                format!("[incompressibility] {e}"),
            ),
            MechanicsError::Mesh(_) => ("mesh", None, "generator", format!("[mesh] {e}")),
            _ => ("", None, "", e.to_string()),
        }
    }
}

impl Scene {
    /// The scene's mesh: generated, or read from its file (relative to the scene file). Errors
    /// inside a mesh file name that file and its line.
    pub fn build_mesh(&self, text: &str, path: &Path) -> Result<Mesh, SceneError> {
        let dir = path.parent().unwrap_or(Path::new(""));
        let at_key = |key: &str, message: String| SceneError {
            file: path.to_path_buf(),
            line: key_line(text, "mesh", None, key),
            message,
        };
        let from_file = matches!(self.mesh.source, MeshSource::File(_));
        self.mesh.build(dir).map_err(|e| match e {
            MeshFileError::Missing { path: p, kind } => at_key(
                "file",
                format!("[mesh] file: cannot read {}: {kind}", p.display()),
            ),
            MeshFileError::UnknownFormat { path: p } => at_key(
                "file",
                format!(
                    "[mesh] file: the format of {} is not known from its extension or content; \
                     set format = \"mamma\", \"cmiss\" or \"gmsh\"",
                    p.display()
                ),
            ),
            MeshFileError::Mesh(MeshError::Parse {
                path: p,
                line,
                message,
            }) => SceneError {
                file: PathBuf::from(p),
                line: Some(line),
                message: format!("the mesh file of {}: {message}", path.display()),
            },
            MeshFileError::Mesh(MeshError::File { path: p, message }) => SceneError {
                file: PathBuf::from(p),
                line: None,
                message: format!("the mesh file of {}: {message}", path.display()),
            },
            MeshFileError::Mesh(MeshError::Io { path: p, kind, .. }) => SceneError {
                file: PathBuf::from(p),
                line: None,
                message: format!(
                    "the mesh file of {}: cannot read it: {kind}",
                    path.display()
                ),
            },
            MeshFileError::Mesh(MeshError::InFile {
                path: p,
                line,
                source,
            }) => SceneError {
                file: PathBuf::from(p),
                line: (line > 0).then_some(line),
                message: format!("the mesh file of {}: {source}", path.display()),
            },
            MeshFileError::Mesh(e) if from_file => at_key("file", format!("[mesh] file: {e}")),
            MeshFileError::Mesh(e) => at_key(mesh_key(&e), format!("[mesh] {e}")),
        })
    }

    /// Where in the scene an invalid [`ProblemField`] belongs: section, index of an array of
    /// tables, key, and the message.
    fn field_error(
        &self,
        field: ProblemField,
        e: &MechanicsError,
    ) -> (&'static str, Option<usize>, &'static str, String) {
        match field {
            ProblemField::KappaOverMu => (
                "incompressibility",
                None,
                "kappa_over_mu",
                format!("[incompressibility] {e}"),
            ),
            ProblemField::DisplacementValue { index } => (
                "boundary",
                Some(index),
                "value",
                format!("[[boundary]] {e}"),
            ),
            ProblemField::SymmetryComponent { index } => (
                "boundary",
                Some(index),
                "component",
                format!("[[boundary]] {e}"),
            ),
            ProblemField::Traction { index, pressure } => {
                let key = if pressure { "pressure" } else { "traction" };
                ("traction", Some(index), key, format!("[[traction]] {e}"))
            }
            ProblemField::Gravity { density } => {
                let key = if density { "density" } else { "acceleration" };
                ("gravity", None, key, format!("[gravity] {e}"))
            }
            ProblemField::Solver(name) => ("solver", None, name, format!("[solver] {e}")),
        }
    }
}

impl Prepared {
    /// The contributions the scene declares: contact only with plates.
    pub fn contributions(
        &self,
        text: &str,
        path: &Path,
    ) -> Result<Vec<Box<dyn Contribution>>, SceneError> {
        if self.scene.plates.is_empty() {
            return Ok(Vec::new());
        }
        let settings = self.scene.contact.clone().unwrap_or_default();
        let c = ContactSet::new(&self.problem, &self.scene.plates, &settings).map_err(|e| {
            let plate = |name: &str| self.scene.plates.iter().position(|p| p.name == name);
            // the key of a plate's motion: `to` when given, else `travel`
            let motion = |i: Option<usize>| match i.map(|i| &self.scene.plates[i]) {
                Some(p) if p.to.is_some() => "to",
                _ => "travel",
            };
            let (section, index, key, message) = match &e {
                ContactError::InvalidPlate {
                    plate: p, field, ..
                } => ("plates", plate(p), *field, format!("[[plates]] {e}")),
                ContactError::StartsInside { plate: p, .. } => {
                    ("plates", plate(p), "point", format!("[[plates]] {e}"))
                }
                ContactError::HeldBehindPlate { plate: p, .. } => {
                    let i = plate(p);
                    ("plates", i, motion(i), format!("[[plates]] {e}"))
                }
                ContactError::PlatesCross { b, .. } => {
                    let i = plate(b);
                    ("plates", i, motion(i), format!("[[plates]] {e}"))
                }
                ContactError::InvalidSetting { field, .. } => {
                    ("contact", None, *field, format!("[contact] {e}"))
                }
                ContactError::Mesh(_) => (
                    "contact",
                    None,
                    "surfaces",
                    format!("[contact] surfaces: {e}"),
                ),
                _ => ("plates", None, "name", format!("[[plates]] {e}")),
            };
            SceneError {
                file: path.to_path_buf(),
                line: key_line(text, section, index, key),
                message,
            }
        })?;
        Ok(vec![Box::new(c)])
    }
}

fn mesh_key(e: &MeshError) -> &'static str {
    match e {
        MeshError::InvalidParameter { name, .. } => name,
        _ => "generator",
    }
}

fn material_key(e: &mamma_material::MaterialError) -> &'static str {
    match e {
        mamma_material::MaterialError::InvalidParameter { name, .. } => name,
        _ => "law",
    }
}

/// serde accepts any other field next to `mode = "mixed"` (a unit variant of the internally
/// tagged [`Incompressibility`] ignores the rest of its table); reject them here, so that
/// unknown fields are errors everywhere.
fn check_mixed_fields(text: &str, path: &Path) -> Result<(), SceneError> {
    let Ok(table) = toml::from_str::<toml::Table>(text) else {
        return Ok(());
    };
    let Some(t) = table.get("incompressibility").and_then(|v| v.as_table()) else {
        return Ok(());
    };
    if t.get("mode").and_then(|m| m.as_str()) != Some("mixed") {
        return Ok(());
    }
    match t.keys().find(|k| k.as_str() != "mode") {
        Some(k) => Err(SceneError {
            file: path.to_path_buf(),
            line: key_line(text, "incompressibility", None, k),
            message: format!(
                "[incompressibility] unknown field `{k}`: mode = \"mixed\" takes no other field \
                 (kappa_over_mu and form belong to mode = \"penalty\")"
            ),
        }),
        None => Ok(()),
    }
}
