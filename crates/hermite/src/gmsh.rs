//! Import of trilinear hexahedral meshes from Gmsh `.msh` files, format 4.1 ASCII.
//!
//! Read: `$MeshFormat` (4.x, ASCII), `$PhysicalNames`, `$Entities` (the physical tags of each
//! entity), `$Nodes`, `$Elements`; other sections are skipped. 8-node hexahedra (type 5) become
//! trilinear Lagrange elements (Gmsh's node order mapped to mamma's `i + 2j + 4l`); 4-node
//! quadrangles (type 3) on entities with a physical tag become boundary faces of the face set
//! named by the physical group (`physical_<tag>` when unnamed); points and lines are ignored.
//! Every error names the file and the line; an inverted (left-handed) hexahedron is an error
//! naming its Gmsh tag.

use crate::MeshError;
use crate::build::{RawMesh, build_mesh, face_adjacency};
use crate::mesh::{BoundaryFace, ElementKind, Mesh};
use crate::meshfile::read_text;
use crate::topology::{LocalFace, edges};
use nalgebra::{Matrix3, Vector3};
use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::Path;

/// Gmsh's hexahedron node for each mamma local node `k = i + 2j + 4l`.
const HEX_ORDER: [usize; 8] = [0, 1, 3, 2, 4, 5, 7, 6];
const HEX8: usize = 5;
const QUAD4: usize = 3;

/// Read a Gmsh 4.1 ASCII mesh of hexahedra.
pub fn read_gmsh(path: impl AsRef<Path>) -> Result<Mesh, MeshError> {
    let path = path.as_ref();
    gmsh_from_text(&read_text(path)?, path)
}

/// A cursor over the non-empty lines of the file, with their numbers.
struct Cursor<'a> {
    path: &'a Path,
    lines: Vec<(usize, &'a str)>,
    at: usize,
}

impl<'a> Cursor<'a> {
    fn err(&self, line: usize, message: impl Into<String>) -> MeshError {
        MeshError::Parse {
            path: self.path.display().to_string(),
            line,
            message: message.into(),
        }
    }
    fn next(&mut self, what: &str) -> Result<(usize, &'a str), MeshError> {
        let last = self.lines.last().map_or(0, |l| l.0);
        let l = self
            .lines
            .get(self.at)
            .copied()
            .ok_or_else(|| self.err(last, format!("file ends where {what} was expected")))?;
        self.at += 1;
        Ok(l)
    }
    /// The next line's whitespace-separated numbers.
    fn numbers<T: std::str::FromStr>(&mut self, what: &str) -> Result<(usize, Vec<T>), MeshError> {
        let (n, l) = self.next(what)?;
        let v = l
            .split_whitespace()
            .map(|t| {
                t.parse::<T>()
                    .map_err(|_| self.err(n, format!("{what}: `{t}` is not a number")))
            })
            .collect::<Result<Vec<T>, _>>()?;
        Ok((n, v))
    }
    fn expect_len<T>(
        &self,
        n: usize,
        v: &[T],
        at_least: usize,
        what: &str,
    ) -> Result<(), MeshError> {
        if v.len() < at_least {
            return Err(self.err(
                n,
                format!("{what}: {} numbers, expected at least {at_least}", v.len()),
            ));
        }
        Ok(())
    }
}

/// What the sections give.
#[derive(Default)]
struct GmshData {
    names: HashMap<(usize, i64), String>,
    /// physical tags of each (dim, entity tag)
    physical: HashMap<(usize, i64), Vec<i64>>,
    node_index: HashMap<u64, usize>,
    positions: Vec<Vector3<f64>>,
    /// (line, gmsh tag, nodes in Gmsh order)
    hexes: Vec<(usize, u64, [u64; 8])>,
    /// (line, entity tag, nodes)
    quads: Vec<(usize, i64, [u64; 4])>,
}

/// Parse the text of a Gmsh 4.1 ASCII file; `path` names it in errors.
pub fn gmsh_from_text(text: &str, path: &Path) -> Result<Mesh, MeshError> {
    let lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty())
        .collect();
    let mut c = Cursor { path, lines, at: 0 };
    let mut d = GmshData::default();
    let mut format_seen = false;
    while c.at < c.lines.len() {
        let (n, header) = c.next("a section")?;
        match header {
            "$MeshFormat" => {
                let (n2, l) = c.next("the format line")?;
                let v: Vec<&str> = l.split_whitespace().collect();
                if v.len() < 2 || !v[0].starts_with('4') || v[1] != "0" {
                    return Err(c.err(
                        n2,
                        format!("unsupported format `{l}` (need 4.x ASCII: `4.1 0 8`)"),
                    ));
                }
                format_seen = true;
            }
            "$PhysicalNames" => physical_names(&mut c, &mut d)?,
            "$Entities" => entities(&mut c, &mut d)?,
            "$Nodes" => nodes(&mut c, &mut d)?,
            "$Elements" => elements(&mut c, &mut d)?,
            s if s.starts_with("$End") => continue,
            s if s.starts_with('$') => {
                let end = format!("$End{}", &s[1..]);
                while c.next(&end)?.1 != end {}
                continue;
            }
            other => return Err(c.err(n, format!("expected a section, found `{other}`"))),
        }
        if !format_seen {
            return Err(c.err(n, "the file must start with $MeshFormat"));
        }
        let end = format!("$End{}", &header[1..]);
        let (n3, l) = c.next(&end)?;
        if l != end {
            return Err(c.err(n3, format!("expected `{end}`, found `{l}`")));
        }
    }
    assemble(&c, d)
}

fn physical_names(c: &mut Cursor, d: &mut GmshData) -> Result<(), MeshError> {
    let (n, v) = c.numbers::<usize>("the number of physical names")?;
    c.expect_len(n, &v, 1, "physical names")?;
    for _ in 0..v[0] {
        let (n, l) = c.next("a physical name")?;
        let mut it = l.splitn(3, char::is_whitespace);
        let dim = it.next().and_then(|t| t.parse::<usize>().ok());
        let tag = it.next().and_then(|t| t.parse::<i64>().ok());
        let name = it.next().map(|t| t.trim().trim_matches('"').to_string());
        match (dim, tag, name) {
            (Some(dim), Some(tag), Some(name)) if !name.is_empty() => {
                d.names.insert((dim, tag), name);
            }
            _ => {
                return Err(c.err(
                    n,
                    format!("physical name line must be `dim tag \"name\"`: `{l}`"),
                ));
            }
        }
    }
    Ok(())
}

fn entities(c: &mut Cursor, d: &mut GmshData) -> Result<(), MeshError> {
    let (n, counts) = c.numbers::<usize>("the entity counts")?;
    c.expect_len(n, &counts, 4, "entity counts")?;
    for (dim, &count) in counts.iter().take(4).enumerate() {
        for _ in 0..count {
            let (n, v) = c.numbers::<f64>("an entity")?;
            // points: tag x y z nphys ...; others: tag 6 box values nphys ...
            let at = if dim == 0 { 4 } else { 7 };
            c.expect_len(n, &v, at + 1, "entity")?;
            let np = v[at] as usize;
            c.expect_len(n, &v, at + 1 + np, "entity physical tags")?;
            let tags = v[at + 1..at + 1 + np].iter().map(|t| *t as i64).collect();
            d.physical.insert((dim, v[0] as i64), tags);
        }
    }
    Ok(())
}

fn nodes(c: &mut Cursor, d: &mut GmshData) -> Result<(), MeshError> {
    let (n, head) = c.numbers::<u64>("the node block counts")?;
    c.expect_len(n, &head, 2, "node block counts")?;
    for _ in 0..head[0] {
        let (n, b) = c.numbers::<u64>("a node block header")?;
        c.expect_len(n, &b, 4, "node block header")?;
        if b[2] != 0 {
            return Err(c.err(n, "parametric nodes are not supported"));
        }
        let count = b[3] as usize;
        let mut tags = Vec::with_capacity(count.min(c.lines.len()));
        for _ in 0..count {
            let (n, t) = c.numbers::<u64>("a node tag")?;
            c.expect_len(n, &t, 1, "node tag")?;
            tags.push((n, t[0]));
        }
        for (tn, tag) in tags {
            let (n, x) = c.numbers::<f64>("node coordinates")?;
            c.expect_len(n, &x, 3, "node coordinates")?;
            if !x[..3].iter().all(|v| v.is_finite()) {
                return Err(c.err(n, "non-finite node coordinates"));
            }
            if d.node_index.insert(tag, d.positions.len()).is_some() {
                return Err(c.err(tn, format!("node {tag} defined twice")));
            }
            d.positions.push(Vector3::new(x[0], x[1], x[2]));
        }
    }
    Ok(())
}

fn elements(c: &mut Cursor, d: &mut GmshData) -> Result<(), MeshError> {
    let (n, head) = c.numbers::<u64>("the element block counts")?;
    c.expect_len(n, &head, 2, "element block counts")?;
    for _ in 0..head[0] {
        let (n, b) = c.numbers::<i64>("an element block header")?;
        c.expect_len(n, &b, 4, "element block header")?;
        let (entity, ty, count) = (b[1], b[2] as usize, b[3].max(0) as usize);
        for _ in 0..count {
            let (n, v) = c.numbers::<u64>("an element")?;
            match ty {
                HEX8 => {
                    c.expect_len(n, &v, 9, "hexahedron (tag and 8 nodes)")?;
                    d.hexes.push((n, v[0], std::array::from_fn(|k| v[1 + k])));
                }
                QUAD4 => {
                    c.expect_len(n, &v, 5, "quadrangle (tag and 4 nodes)")?;
                    d.quads.push((n, entity, std::array::from_fn(|k| v[1 + k])));
                }
                _ => {}
            }
        }
    }
    Ok(())
}

/// The trilinear mesh: elements (checked right-handed), face sets from the physical quads.
fn assemble(c: &Cursor, d: GmshData) -> Result<Mesh, MeshError> {
    if d.hexes.is_empty() {
        return Err(c.err(0, "no 8-node hexahedra (element type 5)"));
    }
    let node = |line: usize, tag: u64| {
        d.node_index
            .get(&tag)
            .copied()
            .ok_or_else(|| c.err(line, format!("node {tag} is not defined in $Nodes")))
    };
    let mut elements = Vec::with_capacity(d.hexes.len());
    let mut xi_coefficients = Vec::with_capacity(d.hexes.len());
    let mut edge_lengths = Vec::with_capacity(d.hexes.len());
    for &(line, tag, g) in &d.hexes {
        let mut el = [0usize; 8];
        for k in 0..8 {
            el[k] = node(line, g[HEX_ORDER[k]])?;
        }
        let x = el.map(|n| d.positions[n]);
        let j = Matrix3::from_columns(&[x[1] - x[0], x[2] - x[0], x[4] - x[0]]);
        if !(j.determinant() > 0.0) || el.iter().collect::<HashSet<_>>().len() != 8 {
            return Err(c.err(
                line,
                format!("hexahedron {tag} is inverted, degenerate or repeats a node"),
            ));
        }
        let mut coef = [Vector3::zeros(); 64];
        for k in 0..8 {
            coef[k * 8] = x[k];
        }
        let mut lens = [0.0; 12];
        for (i, (a, k)) in edges().enumerate() {
            lens[i] = (x[k | 1 << a] - x[k]).norm();
        }
        elements.push(el);
        xi_coefficients.push(coef);
        edge_lengths.push(lens);
    }
    let face_sets = face_sets(c, &d, &elements, &node)?;
    build_mesh(
        ElementKind::Lagrange,
        RawMesh {
            n_nodes: d.positions.len(),
            elements,
            xi_coefficients,
            edge_lengths,
            creases: HashSet::new(),
            face_sets,
        },
    )
    .map_err(|e| e.in_file(c.path, 0))
}

/// Quadrangles of physical entities matched to the boundary faces of the hexahedra.
fn face_sets(
    c: &Cursor,
    d: &GmshData,
    elements: &[[usize; 8]],
    node: &dyn Fn(usize, u64) -> Result<usize, MeshError>,
) -> Result<BTreeMap<String, Vec<BoundaryFace>>, MeshError> {
    let interior: HashSet<(usize, LocalFace)> = face_adjacency(elements)
        .map_err(|e| e.in_file(c.path, 0))?
        .into_iter()
        .flat_map(|(a, b)| [a, b])
        .collect();
    let mut by_nodes: HashMap<[usize; 4], BoundaryFace> = HashMap::new();
    for (e, el) in elements.iter().enumerate() {
        for face in LocalFace::ALL {
            if !interior.contains(&(e, face)) {
                let mut key = face.nodes().map(|k| el[k]);
                key.sort_unstable();
                by_nodes.insert(key, BoundaryFace { element: e, face });
            }
        }
    }
    let mut sets: BTreeMap<String, Vec<BoundaryFace>> = BTreeMap::new();
    for &(line, entity, q) in &d.quads {
        let Some(tags) = d.physical.get(&(2, entity)).filter(|t| !t.is_empty()) else {
            continue;
        };
        let mut key = [0usize; 4];
        for (k, t) in q.iter().enumerate() {
            key[k] = node(line, *t)?;
        }
        key.sort_unstable();
        let bf = *by_nodes
            .get(&key)
            .ok_or_else(|| c.err(line, "quadrangle is not a boundary face of the hexahedra"))?;
        for t in tags {
            let name = d
                .names
                .get(&(2, *t))
                .cloned()
                .unwrap_or_else(|| format!("physical_{t}"));
            sets.entry(name).or_default().push(bf);
        }
    }
    for v in sets.values_mut() {
        v.sort_unstable();
        v.dedup();
    }
    Ok(sets)
}
