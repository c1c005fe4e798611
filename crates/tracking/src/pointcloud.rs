//! Point-cloud readers: CSV, XYZ, PLY (ASCII and binary) and STL vertices. Coordinates are read as given (mamma uses
//! metres). Malformed input is a [`TrackingError::Parse`] naming the file and the 1-based line,
//! never a panic.
//!
//! - CSV: `x,y,z` per line, comma separated; the first non-empty line may be a header (it is one
//!   when one of its first three fields is not a number); blank lines and lines starting with `#`
//!   are skipped; columns after the third are ignored.
//! - XYZ: `x y z` separated by white space; blank lines and `#` comments are skipped; columns
//!   after the third (normals, colours) are ignored.
//! - PLY: `ascii`, `binary_little_endian` or `binary_big_endian` 1.0; the `vertex` element must
//!   have scalar properties `x`, `y`, `z`; other elements are skipped (in binary files, the
//!   elements before `vertex` are decoded to be skipped, lists included). Errors in binary data
//!   name the line after `end_header` and the byte offset.
//! - STL: ASCII (`vertex x y z` lines) or binary (`84 + 50 n` bytes); the distinct vertices in
//!   order of first appearance.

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
/// `.ply`, `.stl`, case-insensitive).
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
        "stl" => read_stl(path),
        _ => Err(perr(
            path,
            0,
            format!("unknown point-cloud extension `{ext}` (expected csv, xyz, txt, ply or stl)"),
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
    /// per property: the scalar type, or the (count, item) types of a list
    types: Vec<(PlyType, Option<PlyType>)>,
}

/// A PLY scalar type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum PlyType {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl PlyType {
    fn parse(name: &str) -> Option<Self> {
        Some(match name {
            "char" | "int8" => PlyType::I8,
            "uchar" | "uint8" => PlyType::U8,
            "short" | "int16" => PlyType::I16,
            "ushort" | "uint16" => PlyType::U16,
            "int" | "int32" => PlyType::I32,
            "uint" | "uint32" => PlyType::U32,
            "float" | "float32" => PlyType::F32,
            "double" | "float64" => PlyType::F64,
            _ => return None,
        })
    }
    fn size(self) -> usize {
        match self {
            PlyType::I8 | PlyType::U8 => 1,
            PlyType::I16 | PlyType::U16 => 2,
            PlyType::I32 | PlyType::U32 | PlyType::F32 => 4,
            PlyType::F64 => 8,
        }
    }
    /// Decode one value (`b` holds exactly `size()` bytes).
    fn read(self, b: &[u8], little: bool) -> f64 {
        let mut a = [0u8; 8];
        a[..b.len()].copy_from_slice(b);
        if !little {
            a[..b.len()].reverse();
        }
        match self {
            PlyType::I8 => a[0] as i8 as f64,
            PlyType::U8 => a[0] as f64,
            PlyType::I16 => i16::from_le_bytes([a[0], a[1]]) as f64,
            PlyType::U16 => u16::from_le_bytes([a[0], a[1]]) as f64,
            PlyType::I32 => i32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            PlyType::U32 => u32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            PlyType::F32 => f32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            PlyType::F64 => f64::from_le_bytes(a),
        }
    }
}

/// PLY encodings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum PlyFormat {
    Ascii,
    BinaryLittle,
    BinaryBig,
}

/// A parsed PLY header: format, elements, the index of the vertex element and its x, y, z
/// columns, the last header line, and the byte offset where the data start.
struct PlyHeader {
    format: PlyFormat,
    elements: Vec<PlyElement>,
    vertex: usize,
    xyz: [usize; 3],
    last_line: usize,
    data_offset: usize,
}

/// Read a PLY point cloud (ASCII, binary little- or big-endian): the vertices.
pub fn read_ply(path: impl AsRef<Path>) -> Result<Vec<Vector3<f64>>> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|source| TrackingError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    parse_ply_bytes(&bytes, path)
}

/// Parse a PLY file's bytes (ASCII or binary); `file` names it in errors. Errors in binary
/// data name the line after the header and the byte offset.
pub fn parse_ply_bytes(bytes: &[u8], file: &Path) -> Result<Vec<Vector3<f64>>> {
    let header = ply_header(bytes, file)?;
    if header.format == PlyFormat::Ascii {
        let text = std::str::from_utf8(bytes).map_err(|e| {
            let line = 1 + bytes[..e.valid_up_to()]
                .iter()
                .filter(|&&b| b == b'\n')
                .count();
            perr(file, line, "not UTF-8 text (an ASCII PLY file)")
        })?;
        return parse_ply(text, file);
    }
    ply_binary_vertices(&header, &bytes[header.data_offset..], file)
}

/// Parse the header of a PLY file (up to and including `end_header`).
fn ply_header(bytes: &[u8], file: &Path) -> Result<PlyHeader> {
    let mut elements: Vec<PlyElement> = Vec::new();
    let mut format = None;
    let (mut offset, mut n) = (0usize, 0usize);
    loop {
        if offset >= bytes.len() {
            return Err(perr(file, n.max(1), "truncated header: no `end_header`"));
        }
        let len = bytes[offset..]
            .iter()
            .position(|&b| b == b'\n')
            .unwrap_or(bytes.len() - offset);
        n += 1;
        let raw = &bytes[offset..offset + len];
        offset = (offset + len + 1).min(bytes.len());
        let l = std::str::from_utf8(raw)
            .map_err(|_| perr(file, n, "header line is not text"))?
            .trim();
        if n == 1 {
            if l != "ply" {
                return Err(perr(file, 1, "not a PLY file (first line must be `ply`)"));
            }
            continue;
        }
        let toks: Vec<&str> = l.split_whitespace().collect();
        match toks.as_slice() {
            [] | ["comment", ..] | ["obj_info", ..] => {}
            ["format", f, ..] => {
                format = Some(match *f {
                    "ascii" => PlyFormat::Ascii,
                    "binary_little_endian" => PlyFormat::BinaryLittle,
                    "binary_big_endian" => PlyFormat::BinaryBig,
                    other => {
                        return Err(perr(file, n, format!("unsupported PLY format `{other}`")));
                    }
                })
            }
            ["element", name, count] => {
                let count = count.parse::<usize>().map_err(|_| {
                    perr(file, n, format!("element count `{count}` is not a count"))
                })?;
                elements.push(PlyElement {
                    name: name.to_string(),
                    count,
                    header_line: n,
                    properties: Vec::new(),
                    types: Vec::new(),
                });
            }
            ["element", ..] => {
                return Err(perr(file, n, "element line must be `element NAME COUNT`"));
            }
            ["property", rest @ ..] => {
                let Some(el) = elements.last_mut() else {
                    return Err(perr(file, n, "property before any element"));
                };
                match rest {
                    ["list", c, i, _name] => match (PlyType::parse(c), PlyType::parse(i)) {
                        (Some(c), Some(i)) => {
                            el.properties.push(None);
                            el.types.push((c, Some(i)));
                        }
                        _ => return Err(perr(file, n, format!("malformed property line `{l}`"))),
                    },
                    [ty, name] if PlyType::parse(ty).is_some() => {
                        el.properties.push(Some(name.to_string()));
                        el.types.push((PlyType::parse(ty).expect("checked"), None));
                    }
                    _ => return Err(perr(file, n, format!("malformed property line `{l}`"))),
                }
            }
            ["end_header"] => break,
            [other, ..] => return Err(perr(file, n, format!("unknown header keyword `{other}`"))),
        }
    }
    let Some(format) = format else {
        return Err(perr(file, n, "header has no `format` line"));
    };
    let Some(vertex) = elements.iter().position(|e| e.name == "vertex") else {
        return Err(perr(file, n, "no `vertex` element"));
    };
    let v = &elements[vertex];
    let col = |name: &str| {
        v.properties
            .iter()
            .position(|p| p.as_deref() == Some(name))
            .ok_or_else(|| {
                perr(
                    file,
                    v.header_line,
                    format!("vertex element has no scalar property `{name}`"),
                )
            })
    };
    let xyz = [col("x")?, col("y")?, col("z")?];
    if v.properties.iter().any(|p| p.is_none()) {
        return Err(perr(
            file,
            v.header_line,
            "list properties in the vertex element are not supported",
        ));
    }
    Ok(PlyHeader {
        format,
        elements,
        vertex,
        xyz,
        last_line: n,
        data_offset: offset,
    })
}

/// The vertices of binary PLY data (the elements before `vertex` are skipped, list
/// properties included).
fn ply_binary_vertices(h: &PlyHeader, data: &[u8], file: &Path) -> Result<Vec<Vector3<f64>>> {
    let little = h.format == PlyFormat::BinaryLittle;
    let line = h.last_line + 1;
    let mut at = 0usize;
    let mut take = |size: usize, what: &str| -> Result<std::ops::Range<usize>> {
        if data.len() - at < size {
            return Err(perr(
                file,
                line,
                format!("truncated binary data: {what} at byte {}", at),
            ));
        }
        at += size;
        Ok(at - size..at)
    };
    let v = &h.elements[h.vertex];
    let row: usize = v.types.iter().map(|(t, _)| t.size()).sum();
    // a vertex row takes `row` bytes: the declared count cannot exceed what the data hold
    let mut out = Vec::with_capacity(v.count.min(data.len() / row.max(1)));
    for e in &h.elements[..=h.vertex] {
        for r in 0..e.count {
            let mut values = Vec::with_capacity(e.types.len());
            for &(t, item) in &e.types {
                let x = t.read(
                    &data[take(t.size(), &format!("element `{}` row {r}", e.name))?],
                    little,
                );
                if let Some(item) = item {
                    if !(x >= 0.0 && x.fract() == 0.0) {
                        return Err(perr(
                            file,
                            line,
                            format!("bad list length {x} in element `{}`", e.name),
                        ));
                    }
                    take(
                        item.size() * x as usize,
                        &format!("list of element `{}`", e.name),
                    )?;
                }
                values.push(x);
            }
            if std::ptr::eq(e, v) {
                let p = Vector3::new(values[h.xyz[0]], values[h.xyz[1]], values[h.xyz[2]]);
                if !p.iter().all(|c| c.is_finite()) {
                    return Err(perr(
                        file,
                        line,
                        format!("vertex {r}: non-finite coordinate"),
                    ));
                }
                out.push(p);
            }
        }
    }
    Ok(out)
}

/// Parse ASCII PLY text (the `vertex` element's `x y z`); `file` names it in errors. (A binary
/// header is decoded as binary data: [`parse_ply_bytes`].)
pub fn parse_ply(text: &str, file: &Path) -> Result<Vec<Vector3<f64>>> {
    if text.is_empty() {
        return Err(perr(file, 0, "empty file"));
    }
    let h = ply_header(text.as_bytes(), file)?;
    if h.format != PlyFormat::Ascii {
        return ply_binary_vertices(&h, &text.as_bytes()[h.data_offset..], file);
    }
    let (elements, vi, [ix, iy, iz]) = (&h.elements, h.vertex, h.xyz);
    let v = &elements[vi];
    let mut last = h.last_line;
    let lines = text[h.data_offset..]
        .lines()
        .enumerate()
        .map(|(k, l)| (h.last_line + 1 + k, l.trim()));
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

/// Bytes of a binary STL header and triangle count, and of one triangle record.
const STL_HEADER: usize = 84;
const STL_TRIANGLE: usize = 50;

/// Read the vertices of an STL file (ASCII or binary): every distinct vertex once, in order of
/// first appearance.
pub fn read_stl(path: impl AsRef<Path>) -> Result<Vec<Vector3<f64>>> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|source| TrackingError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    parse_stl_bytes(&bytes, path)
}

/// Parse an STL file's bytes. Binary when the size is `84 + 50 n` for the triangle count `n`
/// the header declares (binary headers may begin with `solid` too), ASCII otherwise.
pub fn parse_stl_bytes(bytes: &[u8], file: &Path) -> Result<Vec<Vector3<f64>>> {
    let mut seen = std::collections::HashSet::new();
    let mut out = Vec::new();
    let mut push = |p: Vector3<f64>| {
        if seen.insert([p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]) {
            out.push(p);
        }
    };
    let declared = bytes
        .get(80..STL_HEADER)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize);
    if let Some(n) = declared
        .filter(|&n| Some(bytes.len()) == n.checked_mul(STL_TRIANGLE).map(|b| b + STL_HEADER))
    {
        for t in 0..n {
            let rec = &bytes[STL_HEADER + t * STL_TRIANGLE..STL_HEADER + (t + 1) * STL_TRIANGLE];
            for v in 0..3 {
                let c = |k: usize| {
                    let o = 12 + 12 * v + 4 * k;
                    f32::from_le_bytes([rec[o], rec[o + 1], rec[o + 2], rec[o + 3]]) as f64
                };
                let p = Vector3::new(c(0), c(1), c(2));
                if !p.iter().all(|x| x.is_finite()) {
                    return Err(perr(
                        file,
                        0,
                        format!(
                            "triangle {t}: non-finite vertex (byte {})",
                            STL_HEADER + t * STL_TRIANGLE
                        ),
                    ));
                }
                push(p);
            }
        }
    } else {
        let text = std::str::from_utf8(bytes).map_err(|e| {
            let line = 1 + bytes[..e.valid_up_to()]
                .iter()
                .filter(|&&b| b == b'\n')
                .count();
            perr(
                file,
                line,
                "neither a binary STL (size is not 84 + 50 x the triangle count) nor ASCII text",
            )
        })?;
        if !text.trim_start().starts_with("solid") {
            return Err(perr(
                file,
                1,
                "not an STL file (ASCII STL starts with `solid`)",
            ));
        }
        for (k, l) in text.lines().enumerate() {
            let toks: Vec<&str> = l.split_whitespace().collect();
            if toks.first() == Some(&"vertex") {
                push(xyz_of(file, k + 1, &toks[1..])?);
            }
        }
    }
    if out.is_empty() {
        return Err(perr(file, 0, "no vertices"));
    }
    Ok(out)
}
