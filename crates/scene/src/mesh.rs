//! The `[mesh]` section: a generator (`generator = "box" | "phantom"`, [`MeshSpec`]) or a mesh
//! file (`file = "path"`, [`MeshFileSpec`]), and the state the mesh is in (`state =
//! "reference" | "loaded"`, [`MeshState`]).
//!
//! A mesh file's path is relative to the scene file. Its format is the `format` field or, without
//! it, the extension (`.json`: the mamma mesh file; `.exnode`/`.exelem`: the CMISS pair, the
//! other file beside it with the same stem; `.msh`: Gmsh 4.1 ASCII hexahedra) or else the
//! content. Errors inside the mesh file name that file and its line.

use mamma_hermite::{Mesh, MeshError, MeshSpec, mesh_from_json, read_cmiss, read_gmsh};
use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What configuration the scene's mesh is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MeshState {
    /// The stress-free reference: the scene's loads are solved from it (the default).
    #[default]
    Reference,
    /// The shape as imaged under the scene's own gravity, tractions and supports: it is first
    /// unloaded (`mamma-unload`, the scene's `[unload]` settings) and the scene is solved forward
    /// from the recovered reference.
    Loaded,
}

/// The format of a mesh file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MeshFileFormat {
    /// The mamma mesh file (versioned JSON, `docs/mesh.md` "Mesh files").
    Mamma,
    /// A CMISS `.exnode` + `.exelem` pair (tricubic Hermite; face sets as cmgui face groups,
    /// or, in a file without them, every boundary face in the face set `boundary`).
    Cmiss,
    /// Gmsh 4.1 ASCII, trilinear hexahedra, physical groups as face sets.
    Gmsh,
}

/// A mesh read from a file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshFileSpec {
    /// The file, relative to the scene file (either file of a CMISS pair).
    pub file: PathBuf,
    /// The format; default from the extension, else from the content.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub format: Option<MeshFileFormat>,
}

/// Where the mesh comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum MeshSource {
    /// A generator and its parameters.
    Generator(MeshSpec),
    /// A mesh file.
    File(MeshFileSpec),
}

/// The `[mesh]` section of a scene.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshSection {
    /// Generator or file.
    pub source: MeshSource,
    /// Reference (default) or loaded.
    pub state: MeshState,
}

/// Why a mesh file could not be used.
#[derive(Clone, Debug, PartialEq)]
pub enum MeshFileError {
    /// The file (resolved against the scene's directory) does not exist or cannot be read.
    Missing {
        /// The resolved path.
        path: PathBuf,
        /// The operating system's error kind (`NotFound` for the missing half of a CMISS
        /// `.exnode`/`.exelem` pair).
        kind: std::io::ErrorKind,
    },
    /// The format is not given and neither the extension nor the content tells it.
    UnknownFormat {
        /// The resolved path.
        path: PathBuf,
    },
    /// The reader rejected the file (with its path and, for parse errors, the line).
    Mesh(MeshError),
}

impl From<MeshSpec> for MeshSection {
    fn from(spec: MeshSpec) -> Self {
        Self {
            source: MeshSource::Generator(spec),
            state: MeshState::Reference,
        }
    }
}

impl MeshSection {
    /// A reference mesh read from `file`.
    pub fn file(file: impl Into<PathBuf>) -> Self {
        Self {
            source: MeshSource::File(MeshFileSpec {
                file: file.into(),
                format: None,
            }),
            state: MeshState::Reference,
        }
    }

    /// The generator, if the mesh is generated.
    pub fn generator(&self) -> Option<&MeshSpec> {
        match &self.source {
            MeshSource::Generator(s) => Some(s),
            MeshSource::File(_) => None,
        }
    }

    /// The generator, mutably.
    pub fn generator_mut(&mut self) -> Option<&mut MeshSpec> {
        match &mut self.source {
            MeshSource::Generator(s) => Some(s),
            MeshSource::File(_) => None,
        }
    }

    /// Build the mesh: generate it, or read the file resolved against `scene_dir`.
    pub fn build(&self, scene_dir: &Path) -> Result<Mesh, MeshFileError> {
        match &self.source {
            MeshSource::Generator(s) => s.build().map_err(MeshFileError::Mesh),
            MeshSource::File(f) => f.read(scene_dir),
        }
    }
}

impl MeshFileSpec {
    /// The file's path resolved against the scene's directory.
    pub fn resolved(&self, scene_dir: &Path) -> PathBuf {
        scene_dir.join(&self.file)
    }

    /// The format: the field, else the extension, else the first line of the content.
    pub fn detect_format(&self, path: &Path, text: &str) -> Option<MeshFileFormat> {
        self.format.or_else(|| {
            match path.extension().and_then(|e| e.to_str()) {
                Some("json") => return Some(MeshFileFormat::Mamma),
                Some("exnode" | "exelem") => return Some(MeshFileFormat::Cmiss),
                Some("msh") => return Some(MeshFileFormat::Gmsh),
                _ => {}
            }
            let t = text.trim_start();
            if t.starts_with('{') {
                Some(MeshFileFormat::Mamma)
            } else if t.starts_with("$MeshFormat") {
                Some(MeshFileFormat::Gmsh)
            } else if t.starts_with("Group name") {
                Some(MeshFileFormat::Cmiss)
            } else {
                None
            }
        })
    }

    /// Read the mesh file resolved against `scene_dir`.
    pub fn read(&self, scene_dir: &Path) -> Result<Mesh, MeshFileError> {
        let path = self.resolved(scene_dir);
        let text = std::fs::read_to_string(&path).map_err(|e| MeshFileError::Missing {
            path: path.clone(),
            kind: e.kind(),
        })?;
        let format = self
            .detect_format(&path, &text)
            .ok_or_else(|| MeshFileError::UnknownFormat { path: path.clone() })?;
        match format {
            MeshFileFormat::Mamma => mesh_from_json(&text, &path),
            MeshFileFormat::Gmsh => read_gmsh(&path),
            MeshFileFormat::Cmiss => {
                let (node, elem) = (path.with_extension("exnode"), path.with_extension("exelem"));
                if let Some(missing) = [&node, &elem].into_iter().find(|p| !p.is_file()) {
                    return Err(MeshFileError::Missing {
                        path: missing.clone(),
                        kind: std::io::ErrorKind::NotFound,
                    });
                }
                read_cmiss(&node, &elem)
            }
        }
        .map_err(MeshFileError::Mesh)
    }
}

impl<'de> Deserialize<'de> for MeshSection {
    /// One table: `state` is taken out, then a table with `file` is a [`MeshFileSpec`] and any
    /// other a [`MeshSpec`] (tagged by `generator`). JSON `null`s (optional fields of state
    /// files) are dropped.
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let raw = BTreeMap::<String, Option<toml::Value>>::deserialize(d)?;
        let mut table: toml::Table = raw
            .into_iter()
            .filter_map(|(k, v)| v.map(|v| (k, v)))
            .collect();
        let state = match table.remove("state") {
            None => MeshState::Reference,
            Some(v) => MeshState::deserialize(v)
                .map_err(|e| D::Error::custom(format!("state: {}", e.message().trim_end())))?,
        };
        let value = toml::Value::Table(table.clone());
        let source = if table.contains_key("file") {
            MeshFileSpec::deserialize(value).map(MeshSource::File)
        } else {
            MeshSpec::deserialize(value).map(MeshSource::Generator)
        }
        .map_err(|e| D::Error::custom(e.message().trim_end()))?;
        Ok(Self { source, state })
    }
}

impl Serialize for MeshSection {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::Error as _;
        let value = match &self.source {
            MeshSource::Generator(g) => toml::Value::try_from(g),
            MeshSource::File(f) => toml::Value::try_from(f),
        }
        .map_err(S::Error::custom)?;
        let mut table = match value {
            toml::Value::Table(t) => t,
            _ => return Err(S::Error::custom("[mesh] is a table")),
        };
        if self.state != MeshState::Reference {
            let state = toml::Value::try_from(self.state).map_err(S::Error::custom)?;
            table.insert("state".into(), state);
        }
        table.serialize(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<MeshSection, toml::de::Error> {
        toml::from_str(text)
    }

    #[test]
    fn a_table_with_file_is_a_mesh_file_and_state_defaults_to_reference() {
        let m = parse("file = \"a.mesh.json\"").unwrap();
        assert_eq!(m, MeshSection::file("a.mesh.json"));
        let m = parse("file = \"a.msh\"\nstate = \"loaded\"\nformat = \"gmsh\"").unwrap();
        assert_eq!(m.state, MeshState::Loaded);
        assert!(matches!(
            m.source,
            MeshSource::File(MeshFileSpec {
                format: Some(MeshFileFormat::Gmsh),
                ..
            })
        ));
    }

    #[test]
    fn unknown_fields_and_states_are_rejected_with_their_names() {
        let e = parse("file = \"a.json\"\nlevel = 2").unwrap_err();
        assert!(e.message().contains("unknown field `level`"), "{e}");
        let e = parse(
            "generator = \"box\"\nsize = [1.0, 1.0, 1.0]\nelements = [1, 1, 1]\nstate = \"imaged\"",
        )
        .unwrap_err();
        assert!(e.message().contains("unknown variant `imaged`"), "{e}");
    }

    #[test]
    fn a_section_serialises_back_to_itself() {
        for text in [
            "file = \"m.exnode\"\nstate = \"loaded\"",
            "generator = \"phantom\"\nlevel = 2\nstate = \"loaded\"",
            "generator = \"box\"\nsize = [1.0, 2.0, 3.0]\nelements = [1, 1, 1]",
        ] {
            let m = parse(text).unwrap();
            let back: MeshSection = parse(&toml::to_string(&m).unwrap()).unwrap();
            assert_eq!(back, m, "{text}");
        }
    }

    #[test]
    fn the_format_comes_from_the_extension_then_the_content() {
        let spec = MeshFileSpec {
            file: "x".into(),
            format: None,
        };
        let f = |p: &str, t: &str| spec.detect_format(Path::new(p), t);
        assert_eq!(f("a.exelem", ""), Some(MeshFileFormat::Cmiss));
        assert_eq!(f("a.msh", ""), Some(MeshFileFormat::Gmsh));
        assert_eq!(f("a.mesh", " {\n"), Some(MeshFileFormat::Mamma));
        assert_eq!(f("a.txt", "$MeshFormat\n"), Some(MeshFileFormat::Gmsh));
        assert_eq!(f("a.txt", "hello"), None);
    }
}
