//! The project's own mesh file: versioned JSON holding everything a [`Mesh`] is (the format is
//! documented in `docs/mesh.md`, "Mesh files").
//!
//! Written one item per line (an element, a dof, a face) so that every error the reader finds
//! names the line: JSON syntax errors (serde_json's line), and every semantic check (a node out
//! of range, a dof of the wrong node or order, a weight of zero, a face that is not on the
//! boundary, ...) at the line of the offending item. Floats are written in the shortest form that
//! reads back to the same `f64`, so a round trip is exact.

use crate::build::face_adjacency;
use crate::mesh::{BoundaryFace, DofInfo, ElementKind, InteriorFace, Mesh};
use crate::topology::LocalFace;
use crate::{FileAction, MeshError};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashSet};
use std::path::Path;

/// The `format` field of a mesh file.
pub const MESH_FORMAT: &str = "mamma-mesh";
/// The version this build writes and reads.
pub const MESH_FORMAT_VERSION: u32 = 1;

/// Length unit of a mesh file's coordinates and scale factors.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum LengthUnit {
    /// Metres (mamma's unit).
    #[default]
    #[serde(rename = "m")]
    Metre,
    /// Millimetres (converted to metres on reading).
    #[serde(rename = "mm")]
    Millimetre,
}

impl LengthUnit {
    /// Metres per unit.
    pub fn metres(&self) -> f64 {
        match self {
            LengthUnit::Metre => 1.0,
            LengthUnit::Millimetre => 1e-3,
        }
    }
}

/// The file's content, version 1.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct MeshFileV1 {
    format: String,
    version: u32,
    units: LengthUnit,
    element: ElementKind,
    nodes: usize,
    elements: Vec<[usize; 8]>,
    dofs: Vec<DofInfo>,
    element_dofs: Vec<Vec<u32>>,
    element_weights: Vec<Vec<f64>>,
    geometry: Vec<[f64; 3]>,
    face_sets: BTreeMap<String, Vec<[usize; 3]>>,
}

/// The mesh as the text of a mesh file (metres).
pub fn mesh_to_json(mesh: &Mesh) -> String {
    let list = |items: Vec<String>| {
        if items.is_empty() {
            "[]".to_string()
        } else {
            format!("[\n    {}\n  ]", items.join(",\n    "))
        }
    };
    let n = mesh.n_elements();
    let sets: Vec<String> = mesh
        .face_sets()
        .iter()
        .map(|(name, faces)| {
            let f: Vec<String> = faces
                .iter()
                .map(|bf| format!("[{}, {}, {}]", bf.element, bf.face.axis, bf.face.side))
                .collect();
            format!(
                "{}: {}",
                json(name),
                list(f)
                    .replace("\n    ", "\n      ")
                    .replace("\n  ]", "\n    ]")
            )
        })
        .collect();
    let fields = [
        format!("\"format\": {}", json(&MESH_FORMAT)),
        format!("\"version\": {MESH_FORMAT_VERSION}"),
        "\"units\": \"m\"".to_string(),
        format!("\"element\": {}", json(&mesh.kind())),
        format!("\"nodes\": {}", mesh.n_nodes()),
        format!(
            "\"elements\": {}",
            list(mesh.elements().iter().map(|e| json(e)).collect())
        ),
        format!(
            "\"dofs\": {}",
            list(mesh.dofs().iter().map(|d| json(d)).collect())
        ),
        format!(
            "\"element_dofs\": {}",
            list((0..n).map(|e| json(mesh.element_dofs(e))).collect())
        ),
        format!(
            "\"element_weights\": {}",
            list((0..n).map(|e| json(mesh.element_weights(e))).collect())
        ),
        format!(
            "\"geometry\": {}",
            list(
                mesh.geometry()
                    .iter()
                    .map(|x| json(&[x.x, x.y, x.z]))
                    .collect()
            )
        ),
        format!(
            "\"face_sets\": {{{}}}",
            if sets.is_empty() {
                String::new()
            } else {
                format!("\n    {}\n  ", sets.join(",\n    "))
            }
        ),
    ];
    format!("{{\n  {}\n}}\n", fields.join(",\n  "))
}

fn json<T: Serialize + ?Sized>(v: &T) -> String {
    serde_json::to_string(v).expect("plain data serialises")
}

/// Write a mesh file atomically (a temporary file beside it, then renamed).
pub fn write_mesh_file(mesh: &Mesh, path: impl AsRef<Path>) -> Result<(), MeshError> {
    write_atomic(path.as_ref(), &mesh_to_json(mesh))
}

/// Write `text` to `path` through a temporary file in the same directory and a rename.
pub(crate) fn write_atomic(path: &Path, text: &str) -> Result<(), MeshError> {
    let io = |e: std::io::Error| MeshError::io(path, FileAction::Write, &e);
    let tmp = path.with_extension(format!(
        "{}.tmp",
        path.extension().and_then(|e| e.to_str()).unwrap_or("")
    ));
    std::fs::write(&tmp, text).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(io)
}

/// Read a file as UTF-8 text; an I/O failure is [`MeshError::Io`], other encodings
/// [`MeshError::File`].
pub(crate) fn read_text(path: &Path) -> Result<String, MeshError> {
    let bytes = std::fs::read(path).map_err(|e| MeshError::io(path, FileAction::Read, &e))?;
    String::from_utf8(bytes).map_err(|_| MeshError::File {
        path: path.display().to_string(),
        message: "not UTF-8 text".into(),
    })
}

/// Read a mesh file.
pub fn read_mesh_file(path: impl AsRef<Path>) -> Result<Mesh, MeshError> {
    let path = path.as_ref();
    mesh_from_json(&read_text(path)?, path)
}

/// Parse the text of a mesh file; `path` names it in the errors.
pub fn mesh_from_json(text: &str, path: &Path) -> Result<Mesh, MeshError> {
    let at = |line: usize, message: String| MeshError::Parse {
        path: path.display().to_string(),
        line,
        message,
    };
    let header: serde_json::Value =
        serde_json::from_str(text).map_err(|e| at(e.line(), e.to_string()))?;
    let format = header.get("format").and_then(|v| v.as_str());
    if format != Some(MESH_FORMAT) {
        let line = key_line(text, "format").unwrap_or(1);
        return Err(at(
            line,
            format!("not a mamma mesh file (format {format:?}, expected \"{MESH_FORMAT}\")"),
        ));
    }
    let version = header.get("version").and_then(|v| v.as_u64());
    if version != Some(u64::from(MESH_FORMAT_VERSION)) {
        let line = key_line(text, "version").unwrap_or(1);
        return Err(at(
            line,
            format!("unsupported version {version:?} (this build reads {MESH_FORMAT_VERSION})"),
        ));
    }
    let file: MeshFileV1 = serde_json::from_str(text).map_err(|e| at(e.line(), e.to_string()))?;
    let fail = |key: &str, index: usize, message: String| {
        at(item_line(text, key, index).unwrap_or(0), message)
    };
    // errors of the mesh itself (not of a line of the file) are located at the file
    validate(&file, &fail).map_err(|e| match e {
        MeshError::Parse { .. } => e,
        e => e.in_file(path, 0),
    })?;
    Ok(assemble(file))
}

/// The checks of the module documentation; `fail(key, index, message)` locates the error.
fn validate(
    f: &MeshFileV1,
    fail: &dyn Fn(&str, usize, String) -> MeshError,
) -> Result<(), MeshError> {
    let nd = f.element.derivs_per_node();
    let nf = 8 * nd;
    let count = |key: &str, got: usize, want: usize, what: &str| {
        if got == want {
            Ok(())
        } else {
            Err(fail(
                key,
                0,
                format!("{got} {key} entries, expected {want} ({what})"),
            ))
        }
    };
    if f.elements.is_empty() {
        return Err(fail("elements", 0, "no elements".into()));
    }
    for (e, el) in f.elements.iter().enumerate() {
        let distinct: HashSet<_> = el.iter().collect();
        if distinct.len() != 8 || el.iter().any(|&n| n >= f.nodes) {
            return Err(fail(
                "elements",
                e,
                format!(
                    "element {e}: nodes {el:?} repeat or exceed nodes = {}",
                    f.nodes
                ),
            ));
        }
    }
    for (g, d) in f.dofs.iter().enumerate() {
        let max_order = if nd == 8 { 3 } else { 0 };
        if d.node >= f.nodes || d.order > max_order || u32::from(d.order) != d.labels.count_ones() {
            return Err(fail(
                "dofs",
                g,
                format!(
                    "dof {g}: node {} (of {}), order {} with labels {:#b}",
                    d.node, f.nodes, d.order, d.labels
                ),
            ));
        }
    }
    count(
        "element_dofs",
        f.element_dofs.len(),
        f.elements.len(),
        "one list per element",
    )?;
    count(
        "element_weights",
        f.element_weights.len(),
        f.elements.len(),
        "one list per element",
    )?;
    count(
        "geometry",
        f.geometry.len(),
        f.dofs.len(),
        "one point per dof",
    )?;
    for e in 0..f.elements.len() {
        check_element_map(f, e, nf, fail)?;
    }
    if let Some(g) = f
        .geometry
        .iter()
        .position(|x| !x.iter().all(|c| c.is_finite()))
    {
        return Err(fail(
            "geometry",
            g,
            format!("dof {g}: non-finite coordinates"),
        ));
    }
    let mut has_value = vec![false; f.nodes];
    f.dofs
        .iter()
        .filter(|d| d.order == 0)
        .for_each(|d| has_value[d.node] = true);
    if let Some(n) = has_value.iter().position(|&v| !v) {
        return Err(fail("dofs", 0, format!("node {n} has no value dof")));
    }
    check_faces(f, fail)
}

/// Element `e`'s dofs and weights: right count, in range, of the element's node and order.
fn check_element_map(
    f: &MeshFileV1,
    e: usize,
    nf: usize,
    fail: &dyn Fn(&str, usize, String) -> MeshError,
) -> Result<(), MeshError> {
    let nd = nf / 8;
    let (dofs, w) = (&f.element_dofs[e], &f.element_weights[e]);
    if dofs.len() != nf || w.len() != nf {
        return Err(fail(
            "element_dofs",
            e,
            format!(
                "element {e}: {} dofs and {} weights, expected {nf}",
                dofs.len(),
                w.len()
            ),
        ));
    }
    for (i, (&g, &wi)) in dofs.iter().zip(w).enumerate() {
        let (k, d) = (i / nd, i % nd);
        let ok = (g as usize) < f.dofs.len() && {
            let info = &f.dofs[g as usize];
            info.node == f.elements[e][k] && u32::from(info.order) == (d as u32).count_ones()
        };
        if !ok {
            return Err(fail(
                "element_dofs",
                e,
                format!(
                    "element {e}, function {i}: dof {g} is not a derivative {d} of node {}",
                    f.elements[e][k]
                ),
            ));
        }
        if !(wi.is_finite() && wi != 0.0) {
            return Err(fail(
                "element_weights",
                e,
                format!("element {e}, function {i}: weight {wi} (must be finite and non-zero)"),
            ));
        }
    }
    Ok(())
}

/// Face sets: existing elements, valid local faces, on the boundary.
fn check_faces(
    f: &MeshFileV1,
    fail: &dyn Fn(&str, usize, String) -> MeshError,
) -> Result<(), MeshError> {
    let interior: HashSet<(usize, LocalFace)> = face_adjacency(&f.elements)?
        .into_iter()
        .flat_map(|(a, b)| [a, b])
        .collect();
    for (name, faces) in &f.face_sets {
        for (i, &[e, axis, side]) in faces.iter().enumerate() {
            let face = LocalFace { axis, side };
            if e >= f.elements.len() || axis > 2 || side > 1 || interior.contains(&(e, face)) {
                return Err(fail(
                    &format!("face_sets/{name}"),
                    i,
                    format!(
                        "face set `{name}`: [{e}, {axis}, {side}] is not a boundary face of the {} elements",
                        f.elements.len()
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// The mesh of a validated file (metres; interior faces and their smoothness recomputed).
fn assemble(f: MeshFileV1) -> Mesh {
    let unit = f.units.metres();
    let nd = f.element.derivs_per_node();
    let geometry: Vec<Vector3<f64>> = f
        .geometry
        .iter()
        .zip(&f.dofs)
        // a derivative of order k along arc length has the unit length^(1 - k)
        .map(|(x, d)| Vector3::from(*x) * unit.powi(1 - i32::from(d.order)))
        .collect();
    let mut node_value_dof = vec![0; f.nodes];
    for (g, d) in f.dofs.iter().enumerate() {
        if d.order == 0 {
            node_value_dof[d.node] = g;
        }
    }
    let elem_dofs: Vec<u32> = f.element_dofs.concat();
    let elem_weights: Vec<f64> = f
        .element_weights
        .iter()
        .flat_map(|w| {
            w.iter()
                .enumerate()
                .map(move |(i, v)| v * unit.powi(((i % nd) as u32).count_ones() as i32))
        })
        .collect();
    let face_sets = f
        .face_sets
        .iter()
        .map(|(name, faces)| {
            let v = faces
                .iter()
                .map(|&[element, axis, side]| BoundaryFace {
                    element,
                    face: LocalFace { axis, side },
                })
                .collect();
            (name.clone(), v)
        })
        .collect();
    let interior = face_adjacency(&f.elements).expect("validated");
    let mut mesh = Mesh {
        kind: f.element,
        n_nodes: f.nodes,
        elements: f.elements,
        dofs: f.dofs,
        elem_dofs,
        elem_weights,
        node_value_dof,
        geometry,
        interior_faces: Vec::new(),
        face_sets,
    };
    mesh.interior_faces = interior
        .iter()
        .map(|&(a, b)| InteriorFace {
            a,
            b,
            smooth: shares_normal_derivatives(&mesh, a, b),
        })
        .collect();
    mesh
}

/// Whether two elements share the face-normal derivative dofs at all four nodes of their common
/// face (the fields are then C1 across it; Hermite only).
pub(crate) fn shares_normal_derivatives(
    mesh: &Mesh,
    a: (usize, LocalFace),
    b: (usize, LocalFace),
) -> bool {
    if mesh.kind() != ElementKind::Hermite {
        return false;
    }
    let ((ea, fa), (eb, fb)) = (a, b);
    fa.nodes().iter().all(|&ka| {
        let n = mesh.elements()[ea][ka];
        let Some(kb) = mesh.elements()[eb].iter().position(|&m| m == n) else {
            return false;
        };
        mesh.element_dofs(ea)[ka * 8 + (1 << fa.axis)]
            == mesh.element_dofs(eb)[kb * 8 + (1 << fb.axis)]
    })
}

/// The 1-based line of top-level `"key"`.
fn key_line(text: &str, key: &str) -> Option<usize> {
    let pat = format!("\"{key}\"");
    text.find(&pat).map(|i| 1 + text[..i].matches('\n').count())
}

/// The 1-based line of item `index` of the array under top-level `"key"`; for `face_sets`,
/// `key` is `face_sets/NAME`.
fn item_line(text: &str, key: &str, index: usize) -> Option<usize> {
    let mut from = 0;
    for part in key.split('/') {
        from += text[from..].find(&format!("\"{part}\""))?;
    }
    array_item_line(text, from, index)
}

/// The 1-based line of item `index` of the first JSON array at or after byte `from`.
fn array_item_line(text: &str, from: usize, index: usize) -> Option<usize> {
    let b = text.as_bytes();
    let mut i = from + text[from..].find('[')?;
    let (mut depth, mut in_str, mut escaped, mut expecting, mut seen) =
        (0usize, false, false, false, 0);
    while i < b.len() {
        let c = b[i];
        if in_str {
            match (escaped, c) {
                (true, _) => escaped = false,
                (false, b'\\') => escaped = true,
                (false, b'"') => in_str = false,
                _ => {}
            }
            i += 1;
            continue;
        }
        if depth == 1 && expecting && !c.is_ascii_whitespace() && c != b']' {
            if seen == index {
                return Some(1 + text[..i].matches('\n').count());
            }
            seen += 1;
            expecting = false;
        }
        match c {
            b'"' => in_str = true,
            b'[' | b'{' => {
                depth += 1;
                expecting |= depth == 1;
            }
            b']' | b'}' => {
                depth = depth.checked_sub(1)?;
                if depth == 0 {
                    return None;
                }
            }
            b',' if depth == 1 => expecting = true,
            _ => {}
        }
        i += 1;
    }
    None
}
