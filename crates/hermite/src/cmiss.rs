//! CMISS exnode/exelem export and import of tricubic Hermite geometry (cmgui's text formats).
//!
//! **Export.** Each node stores its distinct geometry dofs as the `coordinates` field with
//! `#Derivatives=7` (CMISS order `d/ds1, d/ds2, d2/ds1ds2, d/ds3, d2/ds1ds3, d2/ds2ds3,
//! d3/ds1ds2ds3`) and as many `#Versions` as its derivative versions need: the value in version
//! 1's value slot, each derivative dof in a slot of its order (unused slots repeat the value or
//! hold 0). Each element picks its 8 parameters per node by `Value indices` and multiplies them
//! by its 64 `Scale factors` (mamma's element weights: scale-factor products with orientation
//! signs), so cmgui interpolates exactly mamma's geometry. Node and element numbers are 1-based.
//!
//! **Import.** Parameters referenced by the same (node, value index) are shared; the dofs are
//! numbered in order of first use (element, local node, derivative), as mamma numbers them, and
//! derivative labels are rebuilt from the first derivatives, so a mesh exported and read back
//! equals the original, face sets included. Errors name the file and the line.
//!
//! **Face sets** are cmgui face groups: the exelem file declares one 2D face element (`Shape.
//! Dimension=2`, `Element: 0 F 0`, no fields) per face that is in a face set, each 3D element
//! lists its six faces (`Faces:`, in the order `xi1 = 0, xi1 = 1, xi2 = 0, xi2 = 1, xi3 = 0,
//! xi3 = 1`, `0 0 0` for a face without a number), and each face set is a `Group name:` of
//! face elements. The import reads such groups (a group of 2D elements whose faces are boundary
//! faces of the 3D elements) as face sets; a file without face groups gets every boundary face
//! in the face set `boundary`. The layout follows the cmgui EX format guide; it was not
//! checked against cmgui itself (none in this project's CI).

use crate::MeshError;
use crate::build::face_adjacency;
use crate::mesh::{BoundaryFace, DofInfo, ElementKind, InteriorFace, Mesh};
use crate::meshfile::{read_text, shares_normal_derivatives, write_atomic};
use crate::topology::LocalFace;
use nalgebra::Vector3;
use std::collections::{BTreeMap, HashMap, HashSet};
use std::fmt::Write as _;
use std::path::Path;

const DERIVATIVE_NAMES: &str = "d/ds1,d/ds2,d2/ds1ds2,d/ds3,d2/ds1ds3,d2/ds2ds3,d3/ds1ds2ds3";
const BASIS: &str = "c.Hermite*c.Hermite*c.Hermite";

/// Per node: the number of versions and the slot (version * 8 + derivative) of each dof.
fn node_slots(mesh: &Mesh) -> (Vec<usize>, HashMap<usize, usize>) {
    let mut per_node: Vec<Vec<usize>> = vec![Vec::new(); mesh.n_nodes()];
    for (g, d) in mesh.dofs().iter().enumerate() {
        per_node[d.node].push(g);
    }
    let mut versions = vec![1; mesh.n_nodes()];
    let mut slot = HashMap::new();
    for (n, dofs) in per_node.iter().enumerate() {
        // next free slot per order: derivative types of each order in CMISS order
        let types: [&[usize]; 4] = [&[0], &[1, 2, 4], &[3, 5, 6], &[7]];
        let mut used = [0usize; 4];
        for &g in dofs {
            let o = mesh.dofs()[g].order as usize;
            let k = used[o];
            used[o] += 1;
            let (v, t) = (k / types[o].len(), types[o][k % types[o].len()]);
            slot.insert(g, v * 8 + t);
            versions[n] = versions[n].max(v + 1);
        }
    }
    (versions, slot)
}

/// Write the geometry of a tricubic Hermite mesh as cmgui exnode and exelem files (atomic).
pub fn write_cmiss(
    mesh: &Mesh,
    exnode: impl AsRef<Path>,
    exelem: impl AsRef<Path>,
) -> Result<(), MeshError> {
    let (node_text, elem_text) = cmiss_text(mesh)?;
    write_atomic(exnode.as_ref(), &node_text)?;
    write_atomic(exelem.as_ref(), &elem_text)
}

/// The exnode and exelem texts of [`write_cmiss`].
pub fn cmiss_text(mesh: &Mesh) -> Result<(String, String), MeshError> {
    if mesh.kind() != ElementKind::Hermite {
        return Err(MeshError::Topology(
            "CMISS export is for tricubic Hermite meshes".into(),
        ));
    }
    let (versions, slot) = node_slots(mesh);
    Ok((
        exnode_text(mesh, &versions, &slot),
        exelem_text(mesh, &slot),
    ))
}

fn exnode_text(mesh: &Mesh, versions: &[usize], slot: &HashMap<usize, usize>) -> String {
    let mut values = vec![Vec::new(); mesh.n_nodes()];
    for (n, v) in values.iter_mut().enumerate() {
        let x = mesh.geometry()[mesh.node_value_dofs()[n]];
        *v = (0..8 * versions[n])
            .map(|s| if s % 8 == 0 { x } else { Vector3::zeros() })
            .collect();
    }
    for (g, &s) in slot {
        values[mesh.dofs()[*g].node][s] = mesh.geometry()[*g];
    }
    let mut out = String::from(" Group name: mamma\n");
    let mut current = 0;
    for n in 0..mesh.n_nodes() {
        if versions[n] != current {
            current = versions[n];
            out +=
                " #Fields=1\n 1) coordinates, coordinate, rectangular cartesian, #Components=3\n";
            for (c, name) in ["x", "y", "z"].iter().enumerate() {
                let _ = writeln!(
                    out,
                    "   {name}.  Value index={}, #Derivatives=7 ({DERIVATIVE_NAMES}), #Versions={current}",
                    1 + c * 8 * current
                );
            }
        }
        let _ = writeln!(out, " Node: {}", n + 1);
        for c in 0..3 {
            let line: Vec<String> = values[n].iter().map(|x| format!("{:e}", x[c])).collect();
            let _ = writeln!(out, "   {}", line.join(" "));
        }
    }
    out
}

/// The header of 2D face elements without fields.
const FACE_SHAPE: &str =
    " Shape.  Dimension=2, line*line\n #Scale factor sets=0\n #Nodes=0\n #Fields=0\n";

/// Face numbers (1-based) of the faces in face sets, in order of first appearance over the
/// face sets by name.
fn face_numbers(mesh: &Mesh) -> HashMap<(usize, LocalFace), usize> {
    let mut numbers = HashMap::new();
    for faces in mesh.face_sets().values() {
        for bf in faces {
            let next = numbers.len() + 1;
            numbers.entry((bf.element, bf.face)).or_insert(next);
        }
    }
    numbers
}

fn exelem_text(mesh: &Mesh, slot: &HashMap<usize, usize>) -> String {
    let numbers = face_numbers(mesh);
    let mut out = String::from(" Group name: mamma\n");
    if !numbers.is_empty() {
        out += FACE_SHAPE;
        for f in 1..=numbers.len() {
            let _ = writeln!(out, " Element: 0 {f} 0");
        }
    }
    out += " Shape.  Dimension=3, line*line*line\n";
    let mut current: Option<Vec<usize>> = None;
    for e in 0..mesh.n_elements() {
        let indices: Vec<usize> = mesh
            .element_dofs(e)
            .iter()
            .map(|&g| slot[&(g as usize)] + 1)
            .collect();
        if current.as_ref() != Some(&indices) {
            out += &element_template(&indices);
            current = Some(indices);
        }
        let nodes: Vec<String> = mesh.elements()[e]
            .iter()
            .map(|n| (n + 1).to_string())
            .collect();
        let scales: Vec<String> = mesh
            .element_weights(e)
            .iter()
            .map(|w| format!("{w:e}"))
            .collect();
        let _ = writeln!(out, " Element: {} 0 0", e + 1);
        if !numbers.is_empty() {
            out += "   Faces:\n";
            for face in LocalFace::ALL {
                let f = numbers.get(&(e, face)).copied().unwrap_or(0);
                let _ = writeln!(out, "   0 {f} 0");
            }
        }
        let _ = write!(
            out,
            "   Nodes:\n   {}\n   Scale factors:\n   {}\n",
            nodes.join(" "),
            scales.join(" ")
        );
    }
    for (name, faces) in mesh.face_sets() {
        let _ = writeln!(out, " Group name: {name}");
        out += FACE_SHAPE;
        for bf in faces {
            let _ = writeln!(out, " Element: 0 {} 0", numbers[&(bf.element, bf.face)]);
        }
    }
    out
}

/// The element field template for the given value indices (8 per local node).
fn element_template(indices: &[usize]) -> String {
    let mut t = format!(
        " #Scale factor sets=1\n   {BASIS}, #Scale factors=64\n #Nodes=8\n #Fields=1\n 1) coordinates, coordinate, rectangular cartesian, #Components=3\n"
    );
    for name in ["x", "y", "z"] {
        let _ = writeln!(
            t,
            "   {name}.  {BASIS}, no modify, standard node based.\n     #Nodes=8"
        );
        for k in 0..8 {
            let vi: Vec<String> = indices[8 * k..8 * k + 8]
                .iter()
                .map(|i| i.to_string())
                .collect();
            let si: Vec<String> = (8 * k + 1..=8 * k + 8).map(|i| i.to_string()).collect();
            let _ = writeln!(
                t,
                "      {}.  #Values=8\n       Value indices: {}\n       Scale factor indices: {}",
                k + 1,
                vi.join(" "),
                si.join(" ")
            );
        }
    }
    t
}

/// A line-numbered reader of whitespace-separated tokens.
struct Lines<'a> {
    path: &'a Path,
    lines: Vec<(usize, &'a str)>,
    at: usize,
}

impl<'a> Lines<'a> {
    fn new(path: &'a Path, text: &'a str) -> Self {
        let lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty())
            .collect();
        Self { path, lines, at: 0 }
    }
    fn err(&self, line: usize, message: impl Into<String>) -> MeshError {
        MeshError::Parse {
            path: self.path.display().to_string(),
            line,
            message: message.into(),
        }
    }
    fn peek(&self) -> Option<(usize, &'a str)> {
        self.lines.get(self.at).copied()
    }
    fn next(&mut self, what: &str) -> Result<(usize, &'a str), MeshError> {
        let l = self.peek().ok_or_else(|| {
            let last = self.lines.last().map(|l| l.0).unwrap_or(0);
            self.err(last, format!("file ends where {what} was expected"))
        })?;
        self.at += 1;
        Ok(l)
    }
    /// The numbers of the next line(s) until `count` are read.
    fn numbers<T: std::str::FromStr>(
        &mut self,
        count: usize,
        what: &str,
    ) -> Result<(usize, Vec<T>), MeshError> {
        let mut out = Vec::with_capacity(count);
        let mut first = 0;
        while out.len() < count {
            let (line, text) = self.next(what)?;
            if first == 0 {
                first = line;
            }
            for tok in text.split_whitespace() {
                let v = tok
                    .parse()
                    .map_err(|_| self.err(line, format!("{what}: `{tok}` is not a number")))?;
                out.push(v);
            }
        }
        if out.len() != count {
            return Err(self.err(
                first,
                format!("{what}: {} numbers, expected {count}", out.len()),
            ));
        }
        Ok((first, out))
    }
}

/// `key=N` in a header line.
fn header_count(l: &Lines, line: usize, text: &str, key: &str) -> Result<usize, MeshError> {
    let i = text
        .find(key)
        .ok_or_else(|| l.err(line, format!("expected `{key}`")))?;
    let rest = text[i + key.len()..].trim_start();
    let digits: String = rest.chars().take_while(|c| c.is_ascii_digit()).collect();
    digits
        .parse()
        .map_err(|_| l.err(line, format!("`{key}` is not followed by a count")))
}

/// Node values read from an exnode file: per node (0-based) the values of x, y, z.
fn parse_exnode(path: &Path, text: &str) -> Result<BTreeMap<usize, [Vec<f64>; 3]>, MeshError> {
    let mut l = Lines::new(path, text);
    let mut per_component = 0usize;
    let mut nodes = BTreeMap::new();
    while let Some((line, t)) = l.peek() {
        l.at += 1;
        if t.starts_with("Group name") || t.starts_with("#Fields") || t.starts_with("1)") {
            continue;
        }
        if t.starts_with("x.") || t.starts_with("y.") || t.starts_with("z.") {
            let d = header_count(&l, line, t, "#Derivatives=")?;
            let v = if t.contains("#Versions=") {
                header_count(&l, line, t, "#Versions=")?
            } else {
                1
            };
            if d != 7 {
                return Err(l.err(line, format!("{d} derivatives: tricubic Hermite needs 7")));
            }
            per_component = 8 * v;
            continue;
        }
        let Some(num) = t.strip_prefix("Node:") else {
            return Err(l.err(line, format!("unexpected line `{t}`")));
        };
        let id: usize = num
            .trim()
            .parse()
            .map_err(|_| l.err(line, format!("bad node number `{}`", num.trim())))?;
        if id == 0 || per_component == 0 {
            return Err(l.err(line, "node before a field header, or node number 0"));
        }
        let (_, x) = l.numbers(per_component, "x values")?;
        let (_, y) = l.numbers(per_component, "y values")?;
        let (_, z) = l.numbers(per_component, "z values")?;
        if [&x, &y, &z]
            .iter()
            .any(|v| v.iter().any(|c: &f64| !c.is_finite()))
        {
            return Err(l.err(line, format!("node {id}: non-finite value")));
        }
        if nodes.insert(id - 1, [x, y, z]).is_some() {
            return Err(l.err(line, format!("node {id} defined twice")));
        }
    }
    Ok(nodes)
}

/// One element read from an exelem file: 0-based nodes, value indices (0-based) per function,
/// scale factors, and the line it starts on.
struct ElementRecord {
    line: usize,
    nodes: [usize; 8],
    indices: Vec<usize>,
    scales: Vec<f64>,
    /// The face numbers of its six faces (`LocalFace::ALL` order; 0: none), when listed.
    faces: [usize; 6],
}

/// A face element in a group: the group's name, the face number and its line.
struct FaceRecord {
    group: String,
    face: usize,
    line: usize,
}

/// The element identifier `e f l` of an `Element:` line.
fn element_id(l: &Lines, line: usize, rest: &str) -> Result<[usize; 3], MeshError> {
    let ids: Vec<usize> = rest
        .split_whitespace()
        .map(|t| t.parse())
        .collect::<Result<_, _>>()
        .map_err(|_| l.err(line, format!("bad element identifier `{}`", rest.trim())))?;
    <[usize; 3]>::try_from(ids).map_err(|_| {
        l.err(
            line,
            "an element identifier has three numbers (element face line)",
        )
    })
}

/// The `Faces:` list of an element, if it follows: the middle number of each `0 F 0` (the
/// face numbers), `count` of them.
fn element_faces(l: &mut Lines, count: usize) -> Result<Vec<usize>, MeshError> {
    if !l.peek().is_some_and(|(_, t)| t.starts_with("Faces:")) {
        return Ok(vec![0; count]);
    }
    l.at += 1;
    let (_, ids) = l.numbers::<usize>(3 * count, "element faces")?;
    Ok(ids.chunks(3).map(|c| c[1]).collect())
}

fn parse_exelem(
    path: &Path,
    text: &str,
) -> Result<(Vec<ElementRecord>, Vec<FaceRecord>), MeshError> {
    let mut l = Lines::new(path, text);
    let mut group = String::new();
    let mut dimension = 3;
    let mut face_records: Vec<FaceRecord> = Vec::new();
    // groups with 3D elements declare faces but are no face sets
    let mut element_groups: HashSet<String> = HashSet::new();
    let mut indices: Vec<usize> = Vec::new();
    let mut component_indices: Vec<usize> = Vec::new();
    let mut components: Vec<Vec<usize>> = Vec::new();
    let mut out = Vec::new();
    while let Some((line, t)) = l.peek() {
        l.at += 1;
        if let Some(rest) = t.strip_prefix("Value indices:") {
            for tok in rest.split_whitespace() {
                let v: usize = tok
                    .parse()
                    .map_err(|_| l.err(line, format!("value index `{tok}`")))?;
                if v == 0 {
                    return Err(l.err(line, "value index 0 (indices are 1-based)"));
                }
                component_indices.push(v - 1);
            }
            if component_indices.len() == 64 {
                let c = std::mem::take(&mut component_indices);
                if components.iter().any(|p| *p != c) {
                    return Err(l.err(line, "x, y and z must use the same value indices"));
                }
                components.push(c);
                if components.len() == 3 {
                    indices = components[0].clone();
                }
            }
            continue;
        }
        if t.starts_with("#Fields=") {
            // a new element field template
            (components, component_indices, indices) = (Vec::new(), Vec::new(), Vec::new());
        }
        if let Some(name) = t.strip_prefix("Group name:") {
            group = name.trim().to_string();
            continue;
        }
        if t.starts_with("Shape.") {
            dimension = header_count(&l, line, t, "Dimension=")?;
            if !(1..=3).contains(&dimension) {
                return Err(l.err(line, format!("{dimension}D elements")));
            }
            continue;
        }
        if t.contains("#Scale factors=") && header_count(&l, line, t, "#Scale factors=")? != 64 {
            return Err(l.err(line, "tricubic Hermite elements need 64 scale factors"));
        }
        let Some(id) = t.strip_prefix("Element:") else {
            continue;
        };
        let id = element_id(&l, line, id)?;
        if dimension == 2 {
            // a face: a face set member when its group is a face group
            element_faces(&mut l, 4)?;
            if id[1] == 0 {
                return Err(l.err(line, "a 2D element needs a face number (`0 F 0`)"));
            }
            face_records.push(FaceRecord {
                group: group.clone(),
                face: id[1],
                line,
            });
            continue;
        }
        if dimension == 1 {
            continue;
        }
        if indices.len() != 64 {
            return Err(l.err(
                line,
                "element before a complete field template (64 value indices)",
            ));
        }
        element_groups.insert(group.clone());
        let faces = element_faces(&mut l, 6)?;
        let (hl, header) = l.next("`Nodes:`")?;
        if !header.starts_with("Nodes") {
            return Err(l.err(hl, "expected `Nodes:`"));
        }
        let (nl, nodes) = l.numbers::<usize>(8, "element nodes")?;
        if nodes.contains(&0) {
            return Err(l.err(nl, "node number 0 (numbers are 1-based)"));
        }
        let (_, t2) = l.next("`Scale factors:`")?;
        if !t2.starts_with("Scale factors") {
            return Err(l.err(line, "expected `Scale factors:`"));
        }
        let (sl, scales) = l.numbers::<f64>(64, "scale factors")?;
        if scales.iter().any(|s| !s.is_finite() || *s == 0.0) {
            return Err(l.err(sl, "scale factors must be finite and non-zero"));
        }
        out.push(ElementRecord {
            line,
            nodes: std::array::from_fn(|k| nodes[k] - 1),
            indices: indices.clone(),
            scales,
            faces: std::array::from_fn(|k| faces[k]),
        });
    }
    if out.is_empty() {
        return Err(l.err(0, "no elements"));
    }
    face_records.retain(|r| !element_groups.contains(&r.group));
    Ok((out, face_records))
}

/// The face sets of the face groups in `records`: each face number resolved to the boundary
/// face of a 3D element that lists it; `None` when the file has no face groups.
fn face_groups(
    path: &Path,
    elements: &[ElementRecord],
    records: &[FaceRecord],
    boundary: &HashSet<(usize, LocalFace)>,
) -> Result<Option<BTreeMap<String, Vec<BoundaryFace>>>, MeshError> {
    let mut owners: HashMap<usize, Vec<(usize, LocalFace)>> = HashMap::new();
    for (e, rec) in elements.iter().enumerate() {
        for (k, &f) in rec.faces.iter().enumerate() {
            if f != 0 {
                owners.entry(f).or_default().push((e, LocalFace::ALL[k]));
            }
        }
    }
    let mut sets: BTreeMap<String, Vec<BoundaryFace>> = BTreeMap::new();
    for r in records {
        let err = |message: String| MeshError::Parse {
            path: path.display().to_string(),
            line: r.line,
            message,
        };
        let on = owners.get(&r.face).ok_or_else(|| {
            err(format!(
                "face {} of group `{}` is on no element's `Faces:` list",
                r.face, r.group
            ))
        })?;
        let &(element, face) = on.iter().find(|o| boundary.contains(o)).ok_or_else(|| {
            err(format!(
                "face {} of group `{}` is an interior face",
                r.face, r.group
            ))
        })?;
        sets.entry(r.group.clone())
            .or_default()
            .push(BoundaryFace { element, face });
    }
    Ok((!sets.is_empty()).then_some(sets))
}

/// Read a tricubic Hermite mesh from cmgui exnode and exelem files.
pub fn read_cmiss(exnode: impl AsRef<Path>, exelem: impl AsRef<Path>) -> Result<Mesh, MeshError> {
    let (np, ep) = (exnode.as_ref(), exelem.as_ref());
    cmiss_from_text(&read_text(np)?, np, &read_text(ep)?, ep)
}

/// Parse exnode and exelem texts (the paths name them in errors).
pub fn cmiss_from_text(
    node_text: &str,
    node_path: &Path,
    elem_text: &str,
    elem_path: &Path,
) -> Result<Mesh, MeshError> {
    let nodes = parse_exnode(node_path, node_text)?;
    let (elements, face_records) = parse_exelem(elem_path, elem_text)?;
    let at = |line: usize, message: String| MeshError::Parse {
        path: elem_path.display().to_string(),
        line,
        message,
    };
    let n_nodes = nodes.keys().next_back().map_or(0, |n| n + 1);
    if nodes.len() != n_nodes {
        let missing = (0..n_nodes).find(|n| !nodes.contains_key(n)).unwrap_or(0);
        return Err(MeshError::Parse {
            path: node_path.display().to_string(),
            line: 0,
            message: format!(
                "node {} is missing (nodes must be numbered 1..N)",
                missing + 1
            ),
        });
    }
    let mut dof_of: HashMap<(usize, usize), usize> = HashMap::new();
    let mut dofs: Vec<DofInfo> = Vec::new();
    let mut geometry = Vec::new();
    let mut label_of: HashMap<(usize, usize), u16> = HashMap::new();
    let mut next_label = vec![0u16; n_nodes];
    let (mut elem_dofs, mut elem_weights) = (Vec::new(), Vec::new());
    for rec in &elements {
        let distinct: HashSet<_> = rec.nodes.iter().collect();
        if distinct.len() != 8 {
            return Err(at(
                rec.line,
                format!("element nodes {:?} repeat", rec.nodes.map(|n| n + 1)),
            ));
        }
        for k in 0..8 {
            let n = rec.nodes[k];
            let values = nodes.get(&n).ok_or_else(|| {
                at(
                    rec.line,
                    format!("node {} is not in the exnode file", n + 1),
                )
            })?;
            // first derivatives define the labels of the node
            let mut axis_label = [0u16; 3];
            for a in 0..3 {
                let idx = rec.indices[k * 8 + (1 << a)];
                axis_label[a] = *label_of.entry((n, idx)).or_insert_with(|| {
                    next_label[n] += 1;
                    1 << (next_label[n] - 1)
                });
            }
            if next_label[n] > 16 {
                return Err(at(
                    rec.line,
                    format!("node {}: more than 16 derivative directions", n + 1),
                ));
            }
            for d in 0..8 {
                let idx = rec.indices[k * 8 + d];
                if idx >= values[0].len() {
                    return Err(at(
                        rec.line,
                        format!(
                            "value index {} beyond the {} values of node {}",
                            idx + 1,
                            values[0].len(),
                            n + 1
                        ),
                    ));
                }
                let labels: u16 = (0..3)
                    .filter(|a| (d >> a) & 1 == 1)
                    .map(|a| axis_label[a])
                    .fold(0, |m, l| m | l);
                let g = *dof_of.entry((n, idx)).or_insert_with(|| {
                    dofs.push(DofInfo {
                        node: n,
                        order: labels.count_ones() as u8,
                        labels,
                    });
                    geometry.push(Vector3::new(values[0][idx], values[1][idx], values[2][idx]));
                    dofs.len() - 1
                });
                if dofs[g].order as u32 != (d as u32).count_ones() {
                    return Err(at(
                        rec.line,
                        format!(
                            "node {} value {} is used as derivatives of different orders",
                            n + 1,
                            idx + 1
                        ),
                    ));
                }
                elem_dofs.push(g as u32);
                elem_weights.push(rec.scales[k * 8 + d]);
            }
        }
    }
    let connectivity: Vec<[usize; 8]> = elements.iter().map(|r| r.nodes).collect();
    let mut node_value_dof = vec![usize::MAX; n_nodes];
    for (g, d) in dofs.iter().enumerate() {
        if d.order == 0 && node_value_dof[d.node] == usize::MAX {
            node_value_dof[d.node] = g;
        }
    }
    if let Some(n) = node_value_dof.iter().position(|&g| g == usize::MAX) {
        return Err(at(0, format!("node {} belongs to no element", n + 1)));
    }
    let interior = face_adjacency(&connectivity).map_err(|e| e.in_file(elem_path, 0))?;
    let inner: HashSet<(usize, LocalFace)> = interior.iter().flat_map(|&(a, b)| [a, b]).collect();
    let boundary: Vec<BoundaryFace> = (0..connectivity.len())
        .flat_map(|e| LocalFace::ALL.map(|face| BoundaryFace { element: e, face }))
        .filter(|bf| !inner.contains(&(bf.element, bf.face)))
        .collect();
    let on_boundary: HashSet<(usize, LocalFace)> =
        boundary.iter().map(|bf| (bf.element, bf.face)).collect();
    let face_sets = face_groups(elem_path, &elements, &face_records, &on_boundary)?
        .unwrap_or_else(|| BTreeMap::from([("boundary".to_string(), boundary)]));
    let mut mesh = Mesh {
        kind: ElementKind::Hermite,
        n_nodes,
        elements: connectivity,
        dofs,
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
    Ok(mesh)
}
