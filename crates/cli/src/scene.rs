//! Scene files: the TOML description of one simulation, its validation, and the error messages
//! that name the file, the line and the field.
//!
//! Units: SI throughout (m, Pa, kg/m^3, m/s^2, N). `docs/scenes.md` is the reference.
//!
//! A scene computes only what it declares: no `[[plates]]`, no contact; no `[gravity]`, no body
//! force; no `[[boundary]]` of a face set, no constraint on it.

use mamma_contact::{ContactError, ContactSet, ContactSettings, PlateSpec};
use mamma_hermite::{Mesh, MeshError, MeshSpec};
use mamma_material::MaterialSpec;
use mamma_mechanics::{
    BoundaryCondition, Contribution, Gravity, Incompressibility, MechanicsError, Problem,
    SolverSettings, Traction,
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
    /// Accuracy-targeted mode: `[accuracy] target = 1e-4` (or `accuracy = 1e-4`) \[m\] makes
    /// `mamma run` choose the mesh level (see [`crate::accuracy`]). Absent: one solve as given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accuracy: Option<crate::accuracy::AccuracySpec>,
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
        Ok(scene)
    }

    /// Build the mesh and the problem, validating every value; errors name the field and, when
    /// it can be found, the line in `text`.
    pub fn prepare(self, text: &str, path: &Path) -> Result<Prepared, SceneError> {
        let at = |section: &str, index: Option<usize>, key: &str, message: String| SceneError {
            file: path.to_path_buf(),
            line: key_line(text, section, index, key),
            message,
        };
        let mesh: Mesh = self
            .mesh
            .build()
            .map_err(|e| at("mesh", None, mesh_key(&e), format!("[mesh] {e}")))?;
        let material = self.material.build().map_err(|e| {
            at(
                "material",
                None,
                material_key(&e),
                format!("[material] {e}"),
            )
        })?;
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
            let (section, index, key, message) = self.problem_error(&e);
            let mut err = at(section, index, key, message);
            if err.line.is_none()
                && let MechanicsError::Mesh(MeshError::UnknownFaceSet { name, .. }) = &e
            {
                err.line = value_line(text, "faces", name);
            }
            err
        })?;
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
            MechanicsError::InvalidParameter { name, .. } => match name.as_str() {
                "kappa_over_mu" => (
                    "incompressibility",
                    None,
                    "kappa_over_mu",
                    format!("[incompressibility] {e}"),
                ),
                "displacement value" => {
                    let i = self.boundary.iter().position(|b| {
                        matches!(b, BoundaryCondition::Displacement { value, .. }
                            if value.iter().flatten().any(|v| !v.is_finite()))
                    });
                    ("boundary", i, "value", format!("[[boundary]] {e}"))
                }
                "symmetry component" => {
                    let i = self.boundary.iter().position(|b| {
                        matches!(b, BoundaryCondition::Symmetry { component: Some(c), .. } if *c > 2)
                    });
                    ("boundary", i, "component", format!("[[boundary]] {e}"))
                }
                "traction" => {
                    let i = self.traction.iter().position(|t| {
                        t.traction
                            .iter()
                            .chain(t.pressure.iter())
                            .any(|v| !v.is_finite())
                    });
                    let key = match i.map(|i| &self.traction[i]) {
                        Some(t) if t.pressure.is_some_and(|p| !p.is_finite()) => "pressure",
                        _ => "traction",
                    };
                    ("traction", i, key, format!("[[traction]] {e}"))
                }
                "gravity" => {
                    let key = match &self.gravity {
                        Some(g) if !(g.density.is_finite() && g.density > 0.0) => "density",
                        _ => "acceleration",
                    };
                    ("gravity", None, key, format!("[gravity] {e}"))
                }
                n => ("solver", None, n, format!("[solver] {e}")),
            },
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
            let (section, index, key, message) = match &e {
                ContactError::InvalidPlate {
                    plate: p, field, ..
                } => ("plates", plate(p), *field, format!("[[plates]] {e}")),
                ContactError::StartsInside { plate: p, .. } => {
                    ("plates", plate(p), "point", format!("[[plates]] {e}"))
                }
                ContactError::PlatesCross { b, .. } => {
                    let i = plate(b);
                    let key = match i.map(|i| &self.scene.plates[i]) {
                        Some(p) if p.to.is_some() => "to",
                        _ => "travel",
                    };
                    ("plates", i, key, format!("[[plates]] {e}"))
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

/// A table of a TOML text, by lines: the top level (`name` empty), a `[name]` table or one
/// `[[name]]` element.
#[derive(Clone, Debug)]
struct Section<'a> {
    /// Table name, "" for the top level.
    name: &'a str,
    /// 0-based position among the sections of the same name (the element of an array of tables).
    index: usize,
    /// 0-based line of the header (the top level has none).
    header: Option<usize>,
    /// 0-based lines `[start, end)` of the body.
    start: usize,
    end: usize,
}

impl Section<'_> {
    /// "[material] ", "[[boundary]] #2 " or "" for the top level.
    fn label(&self, text: &str) -> String {
        match self.header.and_then(|h| text.lines().nth(h)) {
            Some(l) if l.trim_start().starts_with("[[") => {
                format!("[[{}]] #{} ", self.name, self.index + 1)
            }
            Some(_) => format!("[{}] ", self.name),
            None => String::new(),
        }
    }
}

/// The table name of a header line `[name]` or `[[name]]` (comments allowed after it).
fn header_name(line: &str) -> Option<&str> {
    let t = line.trim();
    let (inner, rest) = if let Some(r) = t.strip_prefix("[[") {
        let i = r.find("]]")?;
        (&r[..i], &r[i + 2..])
    } else {
        let r = t.strip_prefix('[')?;
        let i = r.find(']')?;
        (&r[..i], &r[i + 1..])
    };
    let inner = inner.trim();
    let rest = rest.trim();
    let valid = !inner.is_empty()
        && inner
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
    (valid && (rest.is_empty() || rest.starts_with('#'))).then_some(inner)
}

/// The key of a `key = value` line.
fn key_of(line: &str) -> Option<&str> {
    let t = line.trim_start();
    let n = t
        .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '-'))
        .unwrap_or(t.len());
    (n > 0 && t[n..].trim_start().starts_with('=')).then(|| &t[..n])
}

/// The value of a one-line `key = value` (None for multi-line values).
fn value_of(line: &str) -> Option<toml::Value> {
    let (_, rest) = line.split_once('=')?;
    toml::from_str::<toml::Table>(&format!("v = {rest}"))
        .ok()?
        .remove("v")
}

fn sections(text: &str) -> Vec<Section<'_>> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = vec![Section {
        name: "",
        index: 0,
        header: None,
        start: 0,
        end: lines.len(),
    }];
    for (i, l) in lines.iter().enumerate() {
        if let Some(name) = header_name(l) {
            if let Some(last) = out.last_mut() {
                last.end = i;
            }
            let index = out.iter().filter(|s| s.name == name).count();
            out.push(Section {
                name,
                index,
                header: Some(i),
                start: i + 1,
                end: lines.len(),
            });
        }
    }
    out
}

/// The 1-based line of `key = ...` in the table `section` ("" for the top level; `index`
/// selects the element of an array of tables, `None` the first table that has the key).
fn key_line(text: &str, section: &str, index: Option<usize>, key: &str) -> Option<usize> {
    if key.is_empty() {
        return None;
    }
    let lines: Vec<&str> = text.lines().collect();
    sections(text)
        .iter()
        .filter(|s| s.name == section && index.is_none_or(|i| s.index == i))
        .find_map(|s| (s.start..s.end).find(|&i| key_of(lines[i]) == Some(key)))
        .map(|i| i + 1)
}

/// The 1-based line of `key = "value"` anywhere in the text.
fn value_line(text: &str, key: &str, value: &str) -> Option<usize> {
    text.lines()
        .position(|l| {
            key_of(l) == Some(key) && value_of(l).is_some_and(|v| v.as_str() == Some(value))
        })
        .map(|i| i + 1)
}

/// Whether a TOML value is (or, in an array, contains) what serde describes as `unexpected`
/// (`string "soft"`, `integer `3``, `floating point `0.5``, `boolean `true``, `sequence`,
/// `map`).
fn is_unexpected(v: &toml::Value, unexpected: &str) -> bool {
    let quoted = |prefix: &str| {
        unexpected
            .strip_prefix(prefix)
            .and_then(|r| r.strip_prefix('`'))
            .and_then(|r| r.strip_suffix('`'))
    };
    match v {
        toml::Value::Array(a) => {
            unexpected == "sequence" || a.iter().any(|x| is_unexpected(x, unexpected))
        }
        toml::Value::Table(_) => unexpected == "map",
        toml::Value::String(s) => unexpected == format!("string {s:?}"),
        toml::Value::Integer(i) => quoted("integer ") == Some(&i.to_string()),
        toml::Value::Float(f) => {
            quoted("floating point ").and_then(|r| r.parse::<f64>().ok()) == Some(*f)
        }
        toml::Value::Boolean(b) => quoted("boolean ") == Some(&b.to_string()),
        toml::Value::Datetime(_) => false,
    }
}

/// Whether a TOML value is (or contains) an array of length `n`.
fn has_array_of_len(v: &toml::Value, n: usize) -> bool {
    match v {
        toml::Value::Array(a) => a.len() == n || a.iter().any(|x| has_array_of_len(x, n)),
        _ => false,
    }
}

/// The text between `prefix` and the next backtick.
fn backticked<'m>(message: &'m str, prefix: &str) -> Option<&'m str> {
    let r = &message[message.find(prefix)? + prefix.len()..];
    Some(&r[..r.find('`')?])
}

/// Line and message (naming the table and the field) of a toml deserialisation error.
fn locate_toml_error(text: &str, e: &toml::de::Error) -> (Option<usize>, String) {
    let message = e.message().trim().to_string();
    let Some(span) = e.span() else {
        return (None, message);
    };
    let lines: Vec<&str> = text.lines().collect();
    let start = span.start.min(text.len());
    let mut line = text.get(..start).map_or(0, |t| t.matches('\n').count());
    let secs = sections(text);
    let Some(sec) = secs
        .iter()
        .rev()
        .find(|s| s.header.is_none_or(|h| h <= line))
    else {
        return (Some(line + 1), message);
    };
    let body = sec.start..sec.end.min(lines.len());
    let mut key = None;
    if sec.header == Some(line) {
        // An error inside an internally tagged table is reported at its header: find the field.
        let field = backticked(&message, "unknown field `");
        let unexpected = ["invalid type: ", "invalid value: "].iter().find_map(|p| {
            let r = &message[message.find(p)? + p.len()..];
            Some(r.split(", expected").next().unwrap_or(r))
        });
        let length = backticked(&format!("{message}`"), "invalid length ")
            .and_then(|r| r.split(',').next())
            .and_then(|n| n.trim().parse::<usize>().ok());
        let found = body.clone().find(|&i| {
            let Some(k) = key_of(lines[i]) else {
                return false;
            };
            if let Some(f) = field {
                return k == f;
            }
            let Some(v) = value_of(lines[i]) else {
                return false;
            };
            match (unexpected, length) {
                (Some(u), _) => is_unexpected(&v, u),
                (None, Some(n)) => has_array_of_len(&v, n),
                _ => false,
            }
        });
        if let Some(i) = found {
            line = i;
            key = key_of(lines[i]);
        }
    } else {
        // The span is on a key or a value: its key is on this line or, inside a multi-line
        // value, on the closest line above.
        key = (sec.start.min(line)..=line)
            .rev()
            .find_map(|i| lines.get(i).and_then(|l| key_of(l)));
    }
    let field = match key {
        Some(k) if !message.contains(&format!("`{k}`")) => format!("{k}: "),
        _ => String::new(),
    };
    // an unknown table (`[solvr]`) is an unknown field of the top level, not of itself
    let label = if backticked(&message, "unknown field `") == Some(sec.name) {
        String::new()
    } else {
        sec.label(text)
    };
    (Some(line + 1), format!("{label}{field}{message}"))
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
