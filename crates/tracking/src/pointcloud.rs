//! Point-cloud readers: CSV, XYZ and ASCII PLY. Coordinates are read as given (mamma uses
//! metres). Malformed input is a [`TrackingError::Parse`] naming the file and the 1-based line,
//! never a panic.
//!
//! - CSV: `x,y,z` per line, comma separated; the first non-empty line may be a header (it is one
//!   when one of its first three fields is not a number); blank lines and lines starting with `#`
//!   are skipped; columns after the third are ignored.
//! - XYZ: `x y z` separated by white space; blank lines and `#` comments are skipped; columns
//!   after the third (normals, colours) are ignored.
//! - PLY: `format ascii 1.0` only; the `vertex` element must have scalar properties `x`, `y`,
//!   `z`; other elements are skipped.

use crate::error::{Result, TrackingError};
use nalgebra::Vector3;
use std::path::Path;

fn perr(file: &Path, line: usize, message: impl Into<String>) -> TrackingError {
    TrackingError::Parse {
        file: file.to_path_buf(),
        line,
        message: message.into(),
    }
}

fn read_text(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).map_err(|source| TrackingError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    String::from_utf8(bytes).map_err(|e| {
        let upto = e.utf8_error().valid_up_to();
        let line = 1 + e.as_bytes()[..upto].iter().filter(|&&b| b == b'\n').count();
        perr(path, line, "not UTF-8 text (binary file?)")
    })
}

fn number(file: &Path, line: usize, column: usize, tok: &str) -> Result<f64> {
    let v: f64 = tok.trim().parse().map_err(|_| {
        perr(
            file,
            line,
            format!("column {column}: `{}` is not a number", tok.trim()),
        )
    })?;
    if !v.is_finite() {
        return Err(perr(
            file,
            line,
            format!("column {column}: non-finite value `{}`", tok.trim()),
        ));
    }
    Ok(v)
}

fn xyz_of(file: &Path, line: usize, toks: &[&str]) -> Result<Vector3<f64>> {
    if toks.len() < 3 {
        return Err(perr(
            file,
            line,
            format!("expected 3 columns (x, y, z), found {}", toks.len()),
        ));
    }
    Ok(Vector3::new(
        number(file, line, 1, toks[0])?,
        number(file, line, 2, toks[1])?,
        number(file, line, 3, toks[2])?,
    ))
}

/// Read a point cloud, choosing the format from the extension (`.csv`, `.xyz` / `.txt`,
/// `.ply`, case-insensitive).
pub fn read_point_cloud(path: impl AsRef<Path>) -> Result<Vec<Vector3<f64>>> {
    let path = path.as_ref();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "csv" => read_csv(path),
        "xyz" | "txt" => read_xyz(path),
        "ply" => read_ply(path),
        _ => Err(perr(
            path,
            0,
            format!("unknown point-cloud extension `{ext}` (expected csv, xyz, txt or ply)"),
        )),
    }
}

/// Read a CSV point cloud file.
pub fn read_csv(path: impl AsRef<Path>) -> Result<Vec<Vector3<f64>>> {
    let path = path.as_ref();
    parse_csv(&read_text(path)?, path)
}

/// Read an XYZ point cloud file.
pub fn read_xyz(path: impl AsRef<Path>) -> Result<Vec<Vector3<f64>>> {
    let path = path.as_ref();
    parse_xyz(&read_text(path)?, path)
}

/// Read an ASCII PLY point cloud file (the vertices).
pub fn read_ply(path: impl AsRef<Path>) -> Result<Vec<Vector3<f64>>> {
    let path = path.as_ref();
    parse_ply(&read_text(path)?, path)
}

/// Parse CSV text; `file` names it in errors.
pub fn parse_csv(text: &str, file: &Path) -> Result<Vec<Vector3<f64>>> {
    let mut out = Vec::new();
    let mut first = true;
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        let l = raw.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let toks: Vec<&str> = l.split(',').collect();
        if first {
            first = false;
            let numeric =
                toks.len() >= 3 && toks[..3].iter().all(|t| t.trim().parse::<f64>().is_ok());
            if !numeric && toks.iter().all(|t| t.trim().parse::<f64>().is_err()) {
                continue; // header
            }
        }
        out.push(xyz_of(file, line, &toks)?);
    }
    if out.is_empty() {
        return Err(perr(file, 0, "no points"));
    }
    Ok(out)
}

/// Parse XYZ text; `file` names it in errors.
pub fn parse_xyz(text: &str, file: &Path) -> Result<Vec<Vector3<f64>>> {
    let mut out = Vec::new();
    for (k, raw) in text.lines().enumerate() {
        let l = raw.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let toks: Vec<&str> = l.split_whitespace().collect();
        out.push(xyz_of(file, k + 1, &toks)?);
    }
    if out.is_empty() {
        return Err(perr(file, 0, "no points"));
    }
    Ok(out)
}

struct PlyElement {
    name: String,
    count: usize,
    header_line: usize,
    /// scalar property names, or None for a list property
    properties: Vec<Option<String>>,
}

const PLY_SCALARS: [&str; 16] = [
    "char", "uchar", "short", "ushort", "int", "uint", "float", "double", "int8", "uint8", "int16",
    "uint16", "int32", "uint32", "float32", "float64",
];

/// Parse ASCII PLY text (the `vertex` element's `x y z`); `file` names it in errors.
pub fn parse_ply(text: &str, file: &Path) -> Result<Vec<Vector3<f64>>> {
    let mut lines = text.lines().enumerate().map(|(k, l)| (k + 1, l.trim()));
    match lines.next() {
        Some((_, "ply")) => {}
        Some((n, _)) => return Err(perr(file, n, "not a PLY file (first line must be `ply`)")),
        None => return Err(perr(file, 0, "empty file")),
    }
    let mut elements: Vec<PlyElement> = Vec::new();
    let mut format_ok = false;
    let mut ended = false;
    let mut last = 1;
    for (n, l) in lines.by_ref() {
        last = n;
        let toks: Vec<&str> = l.split_whitespace().collect();
        match toks.first().copied() {
            None | Some("comment") | Some("obj_info") => {}
            Some("format") => {
                if toks.get(1) != Some(&"ascii") {
                    return Err(perr(
                        file,
                        n,
                        format!(
                            "unsupported PLY format `{}` (only ascii)",
                            toks.get(1).unwrap_or(&"")
                        ),
                    ));
                }
                format_ok = true;
            }
            Some("element") => {
                if toks.len() != 3 {
                    return Err(perr(file, n, "element line must be `element NAME COUNT`"));
                }
                let count = toks[2].parse::<usize>().map_err(|_| {
                    perr(
                        file,
                        n,
                        format!("element count `{}` is not a count", toks[2]),
                    )
                })?;
                elements.push(PlyElement {
                    name: toks[1].to_string(),
                    count,
                    header_line: n,
                    properties: Vec::new(),
                });
            }
            Some("property") => {
                let Some(el) = elements.last_mut() else {
                    return Err(perr(file, n, "property before any element"));
                };
                match toks.as_slice() {
                    ["property", "list", _, _, _name] => el.properties.push(None),
                    ["property", ty, name] if PLY_SCALARS.contains(ty) => {
                        el.properties.push(Some(name.to_string()))
                    }
                    _ => {
                        return Err(perr(file, n, format!("malformed property line `{l}`")));
                    }
                }
            }
            Some("end_header") => {
                ended = true;
                break;
            }
            Some(other) => {
                return Err(perr(file, n, format!("unknown header keyword `{other}`")));
            }
        }
    }
    if !ended {
        return Err(perr(file, last, "truncated header: no `end_header`"));
    }
    if !format_ok {
        return Err(perr(file, last, "header has no `format` line"));
    }
    let Some(vi) = elements.iter().position(|e| e.name == "vertex") else {
        return Err(perr(file, last, "no `vertex` element"));
    };
    let col = |e: &PlyElement, name: &str| {
        e.properties
            .iter()
            .position(|p| p.as_deref() == Some(name))
            .ok_or_else(|| {
                perr(
                    file,
                    e.header_line,
                    format!("vertex element has no scalar property `{name}`"),
                )
            })
    };
    let v = &elements[vi];
    let (ix, iy, iz) = (col(v, "x")?, col(v, "y")?, col(v, "z")?);
    if v.properties.iter().any(|p| p.is_none()) {
        return Err(perr(
            file,
            v.header_line,
            "list properties in the vertex element are not supported",
        ));
    }
    // the declared count is not trusted: a vertex row takes at least 6 bytes (`0 0 0` and a line
    // break), so the text cannot hold more; a file with fewer rows is the "truncated" error below
    let mut out = Vec::with_capacity(v.count.min(text.len() / 6));
    let mut data = lines.filter(|(_, l)| !l.is_empty());
    for (k, e) in elements.iter().enumerate() {
        for r in 0..e.count {
            let Some((n, l)) = data.next() else {
                return Err(perr(
                    file,
                    last + 1,
                    format!(
                        "truncated: element `{}` declares {} rows, the file ends after {}",
                        e.name, e.count, r
                    ),
                ));
            };
            last = n;
            if k != vi {
                continue;
            }
            let toks: Vec<&str> = l.split_whitespace().collect();
            if toks.len() != v.properties.len() {
                return Err(perr(
                    file,
                    n,
                    format!(
                        "vertex row has {} values, the header declares {} properties",
                        toks.len(),
                        v.properties.len()
                    ),
                ));
            }
            out.push(Vector3::new(
                number(file, n, ix + 1, toks[ix])?,
                number(file, n, iy + 1, toks[iy])?,
                number(file, n, iz + 1, toks[iz])?,
            ));
        }
    }
    if let Some((n, _)) = data.next() {
        return Err(perr(file, n, "data after the last declared element"));
    }
    Ok(out)
}
