//! Helpers shared by the CLI integration tests: scratch directories, the built binary, the
//! example scenes.

#![allow(dead_code)]

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The workspace root (examples/, docs/).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// An example scene.
pub fn example(name: &str) -> PathBuf {
    root().join("examples/scenes").join(name)
}

/// A scratch directory `<tmp>/mamma-cli-<pid>-<name>`, empty at the start and removed when the
/// guard is dropped (kept, and its path printed, when the test fails, for inspection).
pub struct Scratch(pub PathBuf);

impl Scratch {
    /// A fresh scratch directory for the test `name`.
    pub fn new(name: &str) -> Self {
        let d = std::env::temp_dir().join(format!("mamma-cli-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        Self(d)
    }

    /// A path inside the directory.
    pub fn join(&self, p: &str) -> PathBuf {
        self.0.join(p)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!(
                "scratch directory kept for inspection: {}",
                self.0.display()
            );
        } else {
            let _ = fs::remove_dir_all(&self.0);
        }
    }
}

/// The result of running the binary.
pub struct Run {
    /// Exit code (None: killed by a signal).
    pub code: Option<i32>,
    /// Standard output.
    pub stdout: String,
    /// Standard error.
    pub stderr: String,
}

impl Run {
    /// Panics with both streams unless the exit code is 0.
    pub fn success(&self) -> &Self {
        assert_eq!(
            self.code,
            Some(0),
            "mamma failed\n--- stdout\n{}\n--- stderr\n{}",
            self.stdout,
            self.stderr
        );
        self
    }

    /// Panics unless the command failed with a non-zero exit code (not a crash).
    pub fn failure(&self) -> &Self {
        assert!(
            matches!(self.code, Some(c) if c != 0),
            "mamma should have failed (code {:?})\n--- stdout\n{}\n--- stderr\n{}",
            self.code,
            self.stdout,
            self.stderr
        );
        assert!(
            !self.stderr.contains("panicked"),
            "mamma panicked:\n{}",
            self.stderr
        );
        self
    }
}

/// Run `mamma ARGS` (quiet: no progress bars) in the workspace root.
pub fn mamma(args: &[&str]) -> Run {
    let out: Output = Command::new(env!("CARGO_BIN_EXE_mamma"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("the mamma binary runs");
    Run {
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// A path as a `&str` argument.
pub fn s(p: &Path) -> &str {
    p.to_str().expect("UTF-8 temp path")
}

/// Names in a directory starting with `.` and containing `.partial-` (staging directories).
pub fn partials(dir: &Path) -> Vec<String> {
    fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".partial-"))
        .collect()
}

/// Parse a JSON file.
pub fn json(path: &Path) -> serde_json::Value {
    let text =
        fs::read_to_string(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A JSON array of 3 numbers.
pub fn vec3(v: &serde_json::Value) -> [f64; 3] {
    let a = v.as_array().unwrap_or_else(|| panic!("not an array: {v}"));
    assert_eq!(a.len(), 3, "not a 3-vector: {v}");
    std::array::from_fn(|i| a[i].as_f64().unwrap())
}
