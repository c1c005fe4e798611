//! Scene files: the TOML description of one simulation, its validation, and the error messages
//! that name the file, the line and the field.
//!
//! Units: SI throughout (m, Pa, kg/m^3, m/s^2, N). `docs/scenes.md` is the reference.
//!
//! A scene computes only what it declares: no `[[plates]]`, no contact; no `[gravity]`, no body
//! force; no `[[boundary]]` of a face set, no constraint on it.

use mamma_contact::{ContactSet, ContactSettings, PlateSpec};
use mamma_hermite::{Mesh, MeshSpec};
use mamma_material::MaterialSpec;
use mamma_mechanics::{
    BoundaryCondition, Contribution, Gravity, Incompressibility, Problem, SolverSettings, Traction,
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
}

impl Default for OutputSpec {
    fn default() -> Self {
        Self {
            vtu: true,
            vtu_subdivisions: default_subdivisions(),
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
    /// The mesh: a generator and its parameters.
    pub mesh: MeshSpec,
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
    pub fn from_str_at(text: &str, path: &Path) -> Result<Scene, SceneError> {
        toml::from_str::<Scene>(text).map_err(|e| {
            let line = e
                .span()
                .map(|s| text[..s.start.min(text.len())].lines().count().max(1));
            // keep toml's message but drop its own rendering of the source line
            let msg = e.message().to_string();
            SceneError {
                file: path.to_path_buf(),
                line,
                message: msg,
            }
        })
    }

    /// Build the mesh and the problem, validating every value; errors name the field and, when
    /// it can be found, the line in `text`.
    pub fn prepare(self, text: &str, path: &Path) -> Result<Prepared, SceneError> {
        let err = |key: &str, message: String| SceneError {
            file: path.to_path_buf(),
            line: find_line(text, key),
            message,
        };
        let mesh: Mesh = self
            .mesh
            .build()
            .map_err(|e| err(mesh_key(&e), format!("[mesh] {e}")))?;
        let material = self
            .material
            .build()
            .map_err(|e| err(material_key(&e), format!("[material] {e}")))?;
        let problem = Problem::new(
            mesh,
            material,
            self.incompressibility,
            self.boundary.clone(),
            self.gravity,
            self.traction.clone(),
            self.solver.clone(),
        )
        .map_err(|e| {
            let msg = e.to_string();
            let key = [
                "faces",
                "kappa_over_mu",
                "density",
                "tolerance",
                "load_steps",
                "component",
                "quadrature",
            ]
            .into_iter()
            .find(|k| msg.contains(k))
            .unwrap_or("");
            err(key, msg)
        })?;
        for (i, p) in self.points.iter().enumerate() {
            if !p.material.iter().all(|v| v.is_finite()) {
                return Err(err(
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
            return Err(err(
                "vtu_subdivisions",
                "[output] vtu_subdivisions must be between 1 and 16".into(),
            ));
        }
        Ok(Prepared {
            scene: self,
            problem,
        })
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
            let msg = e.to_string();
            let key = [
                "normal",
                "point",
                "travel",
                "friction",
                "size",
                "surfaces",
                "penalty",
                "tolerance",
            ]
            .into_iter()
            .find(|k| msg.contains(k))
            .unwrap_or("plates");
            SceneError {
                file: path.to_path_buf(),
                line: find_line(text, key),
                message: format!("[[plates]] {msg}"),
            }
        })?;
        Ok(vec![Box::new(c)])
    }
}

fn mesh_key(e: &mamma_hermite::MeshError) -> &'static str {
    match e {
        mamma_hermite::MeshError::InvalidParameter { name, .. } => name,
        _ => "generator",
    }
}

fn material_key(e: &mamma_material::MaterialError) -> &'static str {
    match e {
        mamma_material::MaterialError::InvalidParameter { name, .. } => name,
        _ => "law",
    }
}

/// The 1-based line where `key = ...` is first written in `text`.
pub fn find_line(text: &str, key: &str) -> Option<usize> {
    if key.is_empty() {
        return None;
    }
    text.lines()
        .position(|l| {
            let t = l.trim_start();
            t.strip_prefix(key)
                .is_some_and(|rest| rest.trim_start().starts_with('='))
        })
        .map(|i| i + 1)
}
