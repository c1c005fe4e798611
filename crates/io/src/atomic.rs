//! Atomic outputs: single files written through a temporary file and a rename, and output
//! directories staged next to their destination and renamed into place at the end.
//!
//! A reader (ParaView watching a series, a script polling `summary.json`, a crash mid-write)
//! sees either the old file or the complete new one, never a partial one.

use serde::Serialize;
use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Errors of an atomic single-file write.
#[derive(Debug, thiserror::Error)]
pub enum AtomicError {
    /// The destination path names no file (`/`, `..`).
    #[error("invalid path {path:?}: names no file")]
    NoFileName {
        /// The path.
        path: PathBuf,
    },
    /// Creating, writing, syncing or renaming the temporary file failed.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file being written (the temporary file when it could not be created).
        path: PathBuf,
        /// The error.
        #[source]
        source: io::Error,
    },
}

/// Errors of the output directory staging ([`Staging`]).
#[derive(Debug, thiserror::Error)]
pub enum StagingError {
    /// The destination exists and `force` was not given.
    #[error(
        "{} exists; use --force to replace it (the existing result is kept until the new one is complete)",
        path.display()
    )]
    Exists {
        /// The existing output directory.
        path: PathBuf,
    },
    /// A directory could not be created.
    #[error("cannot create {}: {source}", path.display())]
    Create {
        /// The directory.
        path: PathBuf,
        /// The error.
        #[source]
        source: io::Error,
    },
    /// The old result could not be moved aside.
    #[error("cannot replace {}: {source}", path.display())]
    Replace {
        /// The existing output directory.
        path: PathBuf,
        /// The error.
        #[source]
        source: io::Error,
    },
    /// The staged result could not be renamed into place (the old one, if any, is put back).
    #[error("cannot move the result into place at {}: {source}", path.display())]
    Commit {
        /// The destination.
        path: PathBuf,
        /// The error.
        #[source]
        source: io::Error,
    },
}

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Write a file atomically: a hidden temporary file in the destination's directory, filled by
/// `body`, `fsync`ed, renamed over the destination, then (Unix) the directory `fsync`ed. The
/// temporary file is removed on error. The new file gets the default permissions, not those of
/// a file it replaces.
pub fn write_with(
    path: &Path,
    body: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>,
) -> Result<(), AtomicError> {
    let file_name = path.file_name().ok_or_else(|| AtomicError::NoFileName {
        path: path.to_path_buf(),
    })?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let tmp = dir.join(format!(
        ".{}.{}-{}.tmp",
        file_name.to_string_lossy(),
        std::process::id(),
        TEMP_COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let file = OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp)
        .map_err(|source| AtomicError::Write {
            path: tmp.clone(),
            source,
        })?;
    let result = (|| {
        let mut w = BufWriter::new(file);
        body(&mut w)?;
        let file = w.into_inner().map_err(io::IntoInnerError::into_error)?;
        file.sync_all()?;
        drop(file);
        fs::rename(&tmp, path)
    })();
    if let Err(source) = result {
        let _ = fs::remove_file(&tmp);
        return Err(AtomicError::Write {
            path: path.to_path_buf(),
            source,
        });
    }
    #[cfg(unix)]
    if let Ok(d) = File::open(dir) {
        // Makes the rename durable; failure here does not undo a completed write.
        let _ = d.sync_all();
    }
    Ok(())
}

/// Write bytes atomically ([`write_with`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), AtomicError> {
    write_with(path, |w| w.write_all(bytes))
}

/// Write a value as pretty-printed JSON atomically ([`write_with`]).
pub fn write_json_atomic<T: Serialize + ?Sized>(path: &Path, value: &T) -> Result<(), AtomicError> {
    write_with(path, |w| {
        serde_json::to_writer_pretty(&mut *w, value).map_err(io::Error::other)
    })
}

/// A staging directory next to `out`, renamed onto `out` by [`Staging::commit`]. Dropped
/// without a commit (an error on the way), it removes the staging directory, so that a failed
/// command leaves neither a partial result nor a hidden `.NAME.partial-PID` directory behind.
///
/// ```
/// use mamma_io::atomic::{Staging, write_atomic};
/// let out = std::env::temp_dir().join(format!("mamma-io-doc-{}", std::process::id()));
/// let staging = Staging::new(&out, true)?;
/// write_atomic(&staging.dir.join("result.txt"), b"42")?;
/// assert!(!out.join("result.txt").exists()); // not yet in place
/// staging.commit()?;
/// assert_eq!(std::fs::read_to_string(out.join("result.txt"))?, "42");
/// # std::fs::remove_dir_all(&out)?;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct Staging {
    /// The final directory.
    pub out: PathBuf,
    /// The directory being written.
    pub dir: PathBuf,
    committed: bool,
}

impl Staging {
    /// Prepare; fails if `out` exists and `force` is false.
    pub fn new(out: &Path, force: bool) -> Result<Self, StagingError> {
        if out.exists() && !force {
            return Err(StagingError::Exists {
                path: out.to_path_buf(),
            });
        }
        let parent = out
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let create = |path: &Path| {
            fs::create_dir_all(path).map_err(|source| StagingError::Create {
                path: path.to_path_buf(),
                source,
            })
        };
        create(parent)?;
        let name = out
            .file_name()
            .and_then(|s| s.to_str())
            .unwrap_or("out")
            .to_string();
        let dir = parent.join(format!(".{name}.partial-{}", std::process::id()));
        if dir.exists() {
            let _ = fs::remove_dir_all(&dir);
        }
        create(&dir)?;
        Ok(Self {
            out: out.to_path_buf(),
            dir,
            committed: false,
        })
    }

    /// Move the staged directory into place (replacing the old result only now; if the move
    /// fails, the old result is put back).
    pub fn commit(mut self) -> Result<PathBuf, StagingError> {
        let moved = |source: io::Error| StagingError::Commit {
            path: self.out.clone(),
            source,
        };
        if self.out.exists() {
            let mut old = self.dir.clone().into_os_string();
            old.push("-old");
            let old = PathBuf::from(old);
            fs::rename(&self.out, &old).map_err(|source| StagingError::Replace {
                path: self.out.clone(),
                source,
            })?;
            if let Err(e) = fs::rename(&self.dir, &self.out) {
                let _ = fs::rename(&old, &self.out);
                return Err(moved(e));
            }
            let _ = fs::remove_dir_all(old);
        } else {
            fs::rename(&self.dir, &self.out).map_err(moved)?;
        }
        self.committed = true;
        Ok(self.out.clone())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.dir);
        }
    }
}
