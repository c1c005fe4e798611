//! `state.json`: a solved state with the scene that produced it, so that the mesh and the problem
//! can be rebuilt and the state used again (`mamma mammogram|track|locate|compare`, a library
//! user's post-processing).
//!
//! The file is `{"scene": ..., "state": ...}`. This layer does not know the scene schema: the
//! scene type is a parameter (`mamma_scene::Scene` in mamma), so the file format lives here and
//! the schema one layer up.

use crate::atomic::{AtomicError, write_json_atomic};
use mamma_mechanics::State;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The contents of `state.json`: a scene and its solved unknowns.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SavedState<S> {
    /// The scene (its mesh description rebuilds the mesh).
    pub scene: S,
    /// The solved unknowns.
    pub state: State,
}

/// Errors of reading a state file.
#[derive(Debug, thiserror::Error)]
pub enum StateFileError {
    /// The file cannot be read.
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not a state file (JSON syntax or schema), at a 1-based line.
    #[error("{}:{line}: not a mamma state file: {source}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line of the error.
        line: usize,
        /// The parser's error.
        #[source]
        source: serde_json::Error,
    },
}

impl<S: Serialize> SavedState<S> {
    /// Write the file atomically.
    pub fn save(&self, path: &Path) -> Result<(), AtomicError> {
        write_json_atomic(path, self)
    }
}

impl<S: DeserializeOwned> SavedState<S> {
    /// Read a state file. Checking that the state fits its scene's mesh is the caller's (it needs
    /// the mesh built).
    pub fn read(path: &Path) -> Result<Self, StateFileError> {
        let text = std::fs::read_to_string(path).map_err(|source| StateFileError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        serde_json::from_str(&text).map_err(|source| StateFileError::Parse {
            path: path.to_path_buf(),
            line: source.line(),
            source,
        })
    }
}
