//! VTK XML output for ParaView: sampling a mesh into linear hexahedra, `.vtu` unstructured grids
//! and `.pvd` time-series collections.
//!
//! # Sampling
//!
//! ParaView draws linear cells, so [`sample_mesh`] subdivides every (tricubic Hermite or
//! trilinear) element into `n x n x n` linear hexahedra (`VTK_HEXAHEDRON`, type 12) and
//! evaluates a geometry field (reference or deformed) at the `(n + 1)^3` sub-grid points
//! `xi = (i, j, l) / n`. It returns, with the [`SampledMesh`], the `(element, xi)` each point
//! came from, so the caller evaluates its own quantities there (displacement, `J`, stress) and
//! attaches them with [`SampledMesh::add_point_data`]. Cell data is per sub-cell
//! ([`SampledMesh::add_cell_data`]) or per element ([`SampledMesh::add_element_data`]).
//!
//! **Point sharing.** Inside an element neighbouring sub-cells share their points. Between
//! elements, [`sample_mesh`] merges the points by *topology*
//! ([`PointSharing::Merged`]): a sample point on an element's boundary is identified by its
//! integer trilinear weights on the element's corner nodes (global node numbers), which do not
//! depend on how the neighbouring elements are oriented, so every point on a shared face, edge
//! or node is written once and the output is a conforming, watertight grid (smooth shading,
//! clean `Extract Surface`, filters that need connectivity work). This is exact because every
//! field on a mamma mesh is C0. A merged point carries the `(element, xi)` of the first element
//! that reached it, so a quantity that jumps across element faces (stress, strain of a
//! C0-only field) is shown from one side there; use [`sample_mesh_with`] with
//! [`PointSharing::PerElement`] to write each element's points separately and see the jumps.
//!
//! Sub-cells are numbered element by element, `e n^3 + i + n j + n^2 l` for sub-cell `(i, j, l)`
//! of element `e`; [`SampledMesh::cell_elements`] gives the element of every cell.
//!
//! # Files
//!
//! [`write_vtu`] writes a VTK XML `UnstructuredGrid` (`version="1.0"`, little endian,
//! `header_type="UInt64"`) with **inline base64 binary** data arrays: each array is one base64
//! stream of the 8-byte byte count followed by the little-endian values. That is what vtkio 0.6
//! can read (it does not read raw appended data), and ParaView/VTK and meshio read it too
//! (`tests/vtu.rs` reads every file back with vtkio, and with meshio and VTK's own
//! `vtkXMLUnstructuredGridReader` when their Python modules are installed).
//! Points and data are `Float64`, connectivity and offsets `Int64`, cell types `UInt8`.
//! [`write_vtu_with`] can write ASCII instead (larger, slower; for eyeballing and diffs; ASCII
//! cannot carry `NaN`/`inf` to VTK).
//!
//! Arrays have 1 (scalar), 3 (vector), 6 (symmetric tensor) or 9 (tensor) components. A 6-component
//! array is read by VTK/ParaView as the symmetric tensor `XX, YY, ZZ, XY, YZ, XZ`, the same order as
//! mamma's Voigt vectors `[11, 22, 33, 12, 23, 13]`; a 9-component array is a full tensor in
//! row-major order.
//!
//! Every file is **written atomically**: to a hidden temporary file in the destination's
//! directory, flushed and `fsync`ed, then renamed over the destination (and the directory synced on
//! Unix). A reader (ParaView watching a series, a crash mid-write) sees either the old file or the
//! complete new one, never a partial one; on error the temporary file is removed. The new file gets
//! the default permissions, not those of a file it replaces.
//!
//! [`write_pvd`] writes the `.pvd` collection of a load-step series, one `DataSet` per
//! `(time, file)`; ParaView opens it as a time series with the step times on its time axis.
//!
//! ```no_run
//! use mamma_io::vtu::{sample_mesh, write_pvd, write_vtu};
//! use mamma_hermite::{ElementKind, PhantomPart, PhantomSpec};
//!
//! let mesh = PhantomSpec::level(PhantomPart::Quarter, 1).build(ElementKind::Hermite)?;
//! let x = mesh.geometry().to_vec(); // a deformed state in a real run
//! let (mut grid, sources) = sample_mesh(&mesh, &x, 3)?;
//! let depth: Vec<f64> = sources.iter().map(|&(e, xi)| mesh.point(e, xi).y).collect();
//! grid.add_point_data("depth", 1, depth)?;
//! write_vtu("out/step_0000.vtu", &grid)?;
//! write_pvd("out/compression.pvd", &[(0.0, "step_0000.vtu")])?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use mamma_hermite::Mesh;
use nalgebra::Vector3;
use std::collections::HashMap;
use std::fmt;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// The VTK cell type of a linear hexahedron.
pub const VTK_HEXAHEDRON: u8 = 12;

/// For each VTK hexahedron vertex, the mamma local node (`k = i + 2 j + 4 l`): VTK walks the
/// bottom face `xi3 = 0` counter-clockwise, then the top face.
pub const VTK_HEX_FROM_LOCAL: [usize; 8] = [0, 1, 3, 2, 4, 5, 7, 6];

/// Errors of sampling and writing.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum VtuError {
    /// The subdivision count was 0.
    #[error("subdivision count must be at least 1")]
    InvalidSubdivision,
    /// The geometry field does not have one entry per mesh dof.
    #[error("geometry field has {got} entries, the mesh has {expected} dofs")]
    FieldLength {
        /// Number of dofs of the mesh.
        expected: usize,
        /// Length of the field given.
        got: usize,
    },
    /// A cell refers to a point that does not exist.
    #[error("cell {cell} refers to point {point}, but there are {n_points} points")]
    PointIndexOutOfRange {
        /// The cell.
        cell: usize,
        /// The point index it refers to.
        point: usize,
        /// Number of points.
        n_points: usize,
    },
    /// A data array name is empty, contains control characters or is already used.
    #[error("invalid {location} data array name {name:?}: {reason}")]
    InvalidName {
        /// Point or cell data.
        location: Location,
        /// The name given.
        name: String,
        /// Why it was rejected.
        reason: &'static str,
    },
    /// A data array has a component count other than 1, 3, 6 or 9.
    #[error("{location} data array {name:?}: {components} components, expected 1, 3, 6 or 9")]
    InvalidComponents {
        /// Point or cell data.
        location: Location,
        /// Array name.
        name: String,
        /// The component count given.
        components: usize,
    },
    /// A data array does not have `components` values per point (cell, element).
    #[error(
        "{location} data array {name:?}: {got} values, expected {expected} \
         ({count} {location}s x {components} components)"
    )]
    LengthMismatch {
        /// Point, cell or element data.
        location: Location,
        /// Array name.
        name: String,
        /// Components per tuple.
        components: usize,
        /// Number of points, cells or elements.
        count: usize,
        /// Expected number of values.
        expected: usize,
        /// Number of values given.
        got: usize,
    },
    /// Per-element data was given for a sampled mesh that does not know its cells' elements.
    #[error("the sampled mesh has no cell-to-element map (it was not built by sample_mesh)")]
    NoElementMap,
    /// A time of a `.pvd` series is not finite.
    #[error("time step {index} of the collection has time {time}, which is not finite")]
    NonFiniteTime {
        /// Index of the step.
        index: usize,
        /// The time given.
        time: f64,
    },
    /// A path cannot be written into an XML file (not valid UTF-8) or names no file.
    #[error("invalid path {path:?}: {reason}")]
    InvalidPath {
        /// The path.
        path: PathBuf,
        /// Why it was rejected.
        reason: &'static str,
    },
    /// An I/O error while writing `path` (the temporary file or the rename onto the destination).
    #[error("writing {path:?}: {source}")]
    Io {
        /// The file being written.
        path: PathBuf,
        /// The error.
        #[source]
        source: io::Error,
    },
}

/// Where a data array lives.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Location {
    /// One tuple per point.
    Point,
    /// One tuple per cell.
    Cell,
    /// One tuple per element of the sampled mesh (expanded to its cells).
    Element,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Location::Point => "point",
            Location::Cell => "cell",
            Location::Element => "element",
        })
    }
}

/// A named data array of `f64` tuples, one per point or cell.
#[derive(Clone, Debug, PartialEq)]
pub struct DataArray {
    name: String,
    components: usize,
    values: Vec<f64>,
}

impl DataArray {
    /// The array's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Components per tuple (1, 3, 6 or 9).
    pub fn components(&self) -> usize {
        self.components
    }

    /// All values, tuple after tuple.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Number of tuples.
    pub fn len(&self) -> usize {
        self.values.len() / self.components
    }

    /// True when the array has no tuples.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Tuple `i`.
    pub fn tuple(&self, i: usize) -> &[f64] {
        &self.values[i * self.components..(i + 1) * self.components]
    }
}

/// A linear hexahedral grid with point and cell data, ready for [`write_vtu`].
///
/// Cells list their 8 point indices in VTK hexahedron order (see [`VTK_HEX_FROM_LOCAL`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SampledMesh {
    points: Vec<[f64; 3]>,
    cells: Vec<[usize; 8]>,
    cell_elements: Option<Vec<usize>>,
    point_data: Vec<DataArray>,
    cell_data: Vec<DataArray>,
}

impl SampledMesh {
    /// A grid from explicit points and hexahedra (VTK vertex order), without data.
    ///
    /// # Errors
    /// [`VtuError::PointIndexOutOfRange`] if a cell refers to a point that does not exist.
    pub fn new(points: Vec<[f64; 3]>, cells: Vec<[usize; 8]>) -> Result<Self, VtuError> {
        let n_points = points.len();
        for (cell, c) in cells.iter().enumerate() {
            if let Some(&point) = c.iter().find(|&&p| p >= n_points) {
                return Err(VtuError::PointIndexOutOfRange {
                    cell,
                    point,
                    n_points,
                });
            }
        }
        Ok(SampledMesh {
            points,
            cells,
            ..Default::default()
        })
    }

    /// Point coordinates.
    pub fn points(&self) -> &[[f64; 3]] {
        &self.points
    }

    /// Hexahedra, 8 point indices each in VTK order.
    pub fn cells(&self) -> &[[usize; 8]] {
        &self.cells
    }

    /// Number of points.
    pub fn n_points(&self) -> usize {
        self.points.len()
    }

    /// Number of cells.
    pub fn n_cells(&self) -> usize {
        self.cells.len()
    }

    /// The mesh element each cell was sampled from (`None` for a grid built with
    /// [`SampledMesh::new`]).
    pub fn cell_elements(&self) -> Option<&[usize]> {
        self.cell_elements.as_deref()
    }

    /// Point data arrays, in the order added.
    pub fn point_data(&self) -> &[DataArray] {
        &self.point_data
    }

    /// Cell data arrays, in the order added.
    pub fn cell_data(&self) -> &[DataArray] {
        &self.cell_data
    }

    /// Attach a point data array: `components` (1, 3, 6 or 9) values per point, point after
    /// point.
    ///
    /// # Errors
    /// [`VtuError::InvalidName`] (empty, control characters, or already used for point data),
    /// [`VtuError::InvalidComponents`], [`VtuError::LengthMismatch`].
    pub fn add_point_data(
        &mut self,
        name: impl Into<String>,
        components: usize,
        values: Vec<f64>,
    ) -> Result<(), VtuError> {
        let a = make_array(
            Location::Point,
            &self.point_data,
            name.into(),
            components,
            values,
            self.points.len(),
        )?;
        self.point_data.push(a);
        Ok(())
    }

    /// Attach a cell data array: `components` (1, 3, 6 or 9) values per cell, cell after cell.
    ///
    /// # Errors
    /// As [`SampledMesh::add_point_data`].
    pub fn add_cell_data(
        &mut self,
        name: impl Into<String>,
        components: usize,
        values: Vec<f64>,
    ) -> Result<(), VtuError> {
        let a = make_array(
            Location::Cell,
            &self.cell_data,
            name.into(),
            components,
            values,
            self.cells.len(),
        )?;
        self.cell_data.push(a);
        Ok(())
    }

    /// Attach per-element data as cell data: `components` values per mesh element, copied to each
    /// of the element's sub-cells (e.g. the element index, an element quality measure).
    ///
    /// # Errors
    /// [`VtuError::NoElementMap`] for a grid not made by [`sample_mesh`];
    /// [`VtuError::LengthMismatch`] unless there are `components` values for every element
    /// `0..=max(cell_elements)`; otherwise as [`SampledMesh::add_cell_data`].
    pub fn add_element_data(
        &mut self,
        name: impl Into<String>,
        components: usize,
        values: &[f64],
    ) -> Result<(), VtuError> {
        let name = name.into();
        let elems = self
            .cell_elements
            .as_deref()
            .ok_or(VtuError::NoElementMap)?;
        check_components(Location::Cell, &name, components)?;
        let n_elements = elems.iter().max().map_or(0, |&e| e + 1);
        check_length(
            Location::Element,
            &name,
            components,
            n_elements,
            values.len(),
        )?;
        let expanded: Vec<f64> = elems
            .iter()
            .flat_map(|&e| &values[e * components..(e + 1) * components])
            .copied()
            .collect();
        self.add_cell_data(name, components, expanded)
    }
}

fn check_components(location: Location, name: &str, components: usize) -> Result<(), VtuError> {
    if matches!(components, 1 | 3 | 6 | 9) {
        Ok(())
    } else {
        Err(VtuError::InvalidComponents {
            location,
            name: name.to_string(),
            components,
        })
    }
}

fn check_length(
    location: Location,
    name: &str,
    components: usize,
    count: usize,
    got: usize,
) -> Result<(), VtuError> {
    let expected = count.saturating_mul(components);
    if got == expected {
        Ok(())
    } else {
        Err(VtuError::LengthMismatch {
            location,
            name: name.to_string(),
            components,
            count,
            expected,
            got,
        })
    }
}

fn make_array(
    location: Location,
    existing: &[DataArray],
    name: String,
    components: usize,
    values: Vec<f64>,
    count: usize,
) -> Result<DataArray, VtuError> {
    let reason = if name.is_empty() {
        Some("must not be empty")
    } else if name.chars().any(char::is_control) {
        Some("must not contain control characters")
    } else if existing.iter().any(|a| a.name == name) {
        Some("already used")
    } else {
        None
    };
    if let Some(reason) = reason {
        return Err(VtuError::InvalidName {
            location,
            name,
            reason,
        });
    }
    check_components(location, &name, components)?;
    check_length(location, &name, components, count, values.len())?;
    Ok(DataArray {
        name,
        components,
        values,
    })
}

/// How [`sample_mesh_with`] treats points on faces, edges and nodes shared by elements.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PointSharing {
    /// Write every shared point once (merged by topology): a conforming grid.
    #[default]
    Merged,
    /// Every element has its own `(n + 1)^3` points: jumps between elements stay visible.
    PerElement,
}

/// Identity of a sample point on an element boundary: its integer trilinear weights
/// (`n^3` times the real ones) on the global corner nodes, sorted by node; unused slots are
/// `(usize::MAX, 0)`. Independent of the element it is computed from.
type BoundaryKey = [(usize, usize); 4];

fn boundary_key(corners: &[usize; 8], ijk: [usize; 3], n: usize) -> Option<BoundaryKey> {
    if ijk.iter().all(|&c| c > 0 && c < n) {
        return None; // interior: never shared
    }
    let mut key = [(usize::MAX, 0usize); 4];
    let mut len = 0;
    for (k, &node) in corners.iter().enumerate() {
        let w: usize = (0..3)
            .map(|a| {
                if (k >> a) & 1 == 1 {
                    ijk[a]
                } else {
                    n - ijk[a]
                }
            })
            .product();
        if w == 0 {
            continue;
        }
        // A collapsed element may repeat a node: add up its weights.
        if let Some(slot) = key[..len].iter_mut().find(|s| s.0 == node) {
            slot.1 += w;
        } else {
            // At least one coordinate is 0 or n, so at most 4 corners have a weight.
            key[len] = (node, w);
            len += 1;
        }
    }
    key[..len].sort_unstable();
    Some(key)
}

/// Where a sample point was evaluated: `(element, xi)`.
pub type PointSource = (usize, [f64; 3]);

/// Sample the geometry field `x` (one entry per dof: the reference geometry or a deformed state)
/// on `n x n x n` linear hexahedra per element, merging the points shared between elements
/// ([`PointSharing::Merged`]; see the module documentation).
///
/// Returns the grid and, for every point, the `(element, xi)` it was evaluated at.
///
/// # Errors
/// [`VtuError::InvalidSubdivision`] for `n = 0`; [`VtuError::FieldLength`] unless
/// `x.len() == mesh.n_dofs()`.
pub fn sample_mesh(
    mesh: &Mesh,
    x: &[Vector3<f64>],
    n: usize,
) -> Result<(SampledMesh, Vec<PointSource>), VtuError> {
    sample_mesh_with(mesh, x, n, PointSharing::Merged)
}

/// [`sample_mesh`] with a choice of [`PointSharing`].
///
/// # Errors
/// As [`sample_mesh`].
pub fn sample_mesh_with(
    mesh: &Mesh,
    x: &[Vector3<f64>],
    n: usize,
    sharing: PointSharing,
) -> Result<(SampledMesh, Vec<PointSource>), VtuError> {
    if n == 0 {
        return Err(VtuError::InvalidSubdivision);
    }
    if x.len() != mesh.n_dofs() {
        return Err(VtuError::FieldLength {
            expected: mesh.n_dofs(),
            got: x.len(),
        });
    }
    let ne = mesh.n_elements();
    let m = n + 1;
    let mut points: Vec<[f64; 3]> = Vec::new();
    let mut sources: Vec<PointSource> = Vec::new();
    let mut cells = Vec::with_capacity(ne * n * n * n);
    let mut cell_elements = Vec::with_capacity(ne * n * n * n);
    let mut shared: HashMap<BoundaryKey, usize> = HashMap::new();
    let mut ids = vec![0usize; m * m * m];
    for (e, corners) in mesh.elements().iter().enumerate() {
        for l in 0..m {
            for j in 0..m {
                for i in 0..m {
                    let ijk = [i, j, l];
                    let mut new_point = || {
                        let xi = ijk.map(|c| c as f64 / n as f64);
                        let p = mesh.eval(x, e, xi);
                        points.push([p.x, p.y, p.z]);
                        sources.push((e, xi));
                        points.len() - 1
                    };
                    let key = match sharing {
                        PointSharing::Merged => boundary_key(corners, ijk, n),
                        PointSharing::PerElement => None,
                    };
                    ids[i + m * (j + m * l)] = match key {
                        Some(key) => *shared.entry(key).or_insert_with(new_point),
                        None => new_point(),
                    };
                }
            }
        }
        for l in 0..n {
            for j in 0..n {
                for i in 0..n {
                    cells.push(VTK_HEX_FROM_LOCAL.map(|k| {
                        let (a, b, c) = (i + (k & 1), j + ((k >> 1) & 1), l + ((k >> 2) & 1));
                        ids[a + m * (b + m * c)]
                    }));
                    cell_elements.push(e);
                }
            }
        }
    }
    let grid = SampledMesh {
        points,
        cells,
        cell_elements: Some(cell_elements),
        point_data: Vec::new(),
        cell_data: Vec::new(),
    };
    Ok((grid, sources))
}

/// The encoding of the data arrays of a `.vtu` file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum VtuEncoding {
    /// Inline base64 binary (compact, exact, the default).
    #[default]
    Base64,
    /// ASCII text (shortest round-trip decimal representation).
    Ascii,
}

/// Write `grid` as a VTK XML unstructured grid with inline base64 binary arrays, atomically.
///
/// # Errors
/// [`VtuError::InvalidPath`] if `path` names no file; [`VtuError::Io`] if the temporary file
/// cannot be created, written or renamed (the destination is then unchanged).
pub fn write_vtu(path: impl AsRef<Path>, grid: &SampledMesh) -> Result<(), VtuError> {
    write_vtu_with(path, grid, VtuEncoding::Base64)
}

/// [`write_vtu`] with a choice of encoding.
///
/// # Errors
/// As [`write_vtu`].
pub fn write_vtu_with(
    path: impl AsRef<Path>,
    grid: &SampledMesh,
    encoding: VtuEncoding,
) -> Result<(), VtuError> {
    write_atomically(path.as_ref(), |w| write_vtu_to(w, grid, encoding))
}

/// Write the `.vtu` document of `grid` to any writer (not atomic: that is [`write_vtu`]'s job).
///
/// # Errors
/// The writer's I/O errors.
pub fn write_vtu_to<W: Write>(
    w: &mut W,
    grid: &SampledMesh,
    encoding: VtuEncoding,
) -> io::Result<()> {
    writeln!(w, r#"<?xml version="1.0"?>"#)?;
    writeln!(
        w,
        r#"<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">"#
    )?;
    writeln!(w, "  <UnstructuredGrid>")?;
    writeln!(
        w,
        r#"    <Piece NumberOfPoints="{}" NumberOfCells="{}">"#,
        grid.n_points(),
        grid.n_cells()
    )?;
    for (tag, arrays) in [
        ("PointData", &grid.point_data),
        ("CellData", &grid.cell_data),
    ] {
        if arrays.is_empty() {
            continue;
        }
        writeln!(w, "      <{tag}>")?;
        for a in arrays {
            let values = Values::F64(&a.values);
            write_array(w, &a.name, a.components, values, encoding)?;
        }
        writeln!(w, "      </{tag}>")?;
    }
    writeln!(w, "      <Points>")?;
    let flat: &[f64] = grid.points.as_flattened();
    write_array(w, "Points", 3, Values::F64(flat), encoding)?;
    writeln!(w, "      </Points>")?;
    writeln!(w, "      <Cells>")?;
    let conn: &[usize] = grid.cells.as_flattened();
    write_array(w, "connectivity", 1, Values::I64(conn), encoding)?;
    let offsets: Vec<usize> = (1..=grid.n_cells()).map(|c| 8 * c).collect();
    write_array(w, "offsets", 1, Values::I64(&offsets), encoding)?;
    let types = vec![VTK_HEXAHEDRON; grid.n_cells()];
    write_array(w, "types", 1, Values::U8(&types), encoding)?;
    writeln!(w, "      </Cells>")?;
    writeln!(w, "    </Piece>")?;
    writeln!(w, "  </UnstructuredGrid>")?;
    writeln!(w, "</VTKFile>")?;
    Ok(())
}

/// The values of one data array, with their VTK type.
#[derive(Clone, Copy)]
enum Values<'a> {
    F64(&'a [f64]),
    I64(&'a [usize]),
    U8(&'a [u8]),
}

impl Values<'_> {
    fn vtk_type(&self) -> &'static str {
        match self {
            Values::F64(_) => "Float64",
            Values::I64(_) => "Int64",
            Values::U8(_) => "UInt8",
        }
    }

    fn byte_len(&self) -> usize {
        match self {
            Values::F64(v) => 8 * v.len(),
            Values::I64(v) => 8 * v.len(),
            Values::U8(v) => v.len(),
        }
    }
}

fn write_array<W: Write>(
    w: &mut W,
    name: &str,
    components: usize,
    values: Values<'_>,
    encoding: VtuEncoding,
) -> io::Result<()> {
    let format = match encoding {
        VtuEncoding::Base64 => "binary",
        VtuEncoding::Ascii => "ascii",
    };
    write!(
        w,
        r#"        <DataArray type="{}" Name="{}" NumberOfComponents="{components}" format="{format}">"#,
        values.vtk_type(),
        xml_escape(name),
    )?;
    match encoding {
        VtuEncoding::Base64 => {
            // One base64 stream: the UInt64 byte count, then the data, all little endian.
            let mut b = Base64Writer::new(&mut *w);
            b.write_bytes(&(values.byte_len() as u64).to_le_bytes())?;
            match values {
                Values::F64(v) => v.iter().try_for_each(|x| b.write_bytes(&x.to_le_bytes()))?,
                Values::I64(v) => v
                    .iter()
                    .try_for_each(|&x| b.write_bytes(&(x as i64).to_le_bytes()))?,
                Values::U8(v) => b.write_bytes(v)?,
            }
            b.finish()?;
        }
        VtuEncoding::Ascii => {
            let per_line = match values {
                Values::F64(_) => 3 * components,
                _ => 8,
            };
            let len = match values {
                Values::F64(v) => v.len(),
                Values::I64(v) => v.len(),
                Values::U8(v) => v.len(),
            };
            for i in 0..len {
                w.write_all(if i % per_line == 0 {
                    b"\n          "
                } else {
                    b" "
                })?;
                match values {
                    Values::F64(v) => write_f64(w, v[i])?,
                    Values::I64(v) => write!(w, "{}", v[i])?,
                    Values::U8(v) => write!(w, "{}", v[i])?,
                }
            }
            write!(w, "\n        ")?;
        }
    }
    writeln!(w, "</DataArray>")
}

/// Shortest round-trip decimal form; exponent form outside `[1e-3, 1e7)`.
fn write_f64<W: Write>(w: &mut W, x: f64) -> io::Result<()> {
    let a = x.abs();
    if x == 0.0 || (1e-3..1e7).contains(&a) {
        write!(w, "{x}")
    } else {
        write!(w, "{x:e}")
    }
}

fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// Streaming base64 encoder (RFC 4648 standard alphabet, `=` padding, no line breaks).
struct Base64Writer<W: Write> {
    out: W,
    pending: [u8; 3],
    n_pending: usize,
    buf: Vec<u8>,
}

const BASE64_ALPHABET: &[u8; 64] =
    b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

impl<W: Write> Base64Writer<W> {
    const FLUSH_AT: usize = 1 << 14;

    fn new(out: W) -> Self {
        Base64Writer {
            out,
            pending: [0; 3],
            n_pending: 0,
            buf: Vec::with_capacity(Self::FLUSH_AT + 4),
        }
    }

    fn encode_group(&mut self, g: [u8; 3], n: usize) {
        let v = (u32::from(g[0]) << 16) | (u32::from(g[1]) << 8) | u32::from(g[2]);
        for k in 0..4 {
            let c = if k <= n {
                BASE64_ALPHABET[((v >> (18 - 6 * k)) & 63) as usize]
            } else {
                b'='
            };
            self.buf.push(c);
        }
    }

    fn write_bytes(&mut self, bytes: &[u8]) -> io::Result<()> {
        for &byte in bytes {
            self.pending[self.n_pending] = byte;
            self.n_pending += 1;
            if self.n_pending == 3 {
                self.encode_group(self.pending, 3);
                self.n_pending = 0;
                if self.buf.len() >= Self::FLUSH_AT {
                    self.out.write_all(&self.buf)?;
                    self.buf.clear();
                }
            }
        }
        Ok(())
    }

    fn finish(mut self) -> io::Result<()> {
        if self.n_pending > 0 {
            let mut g = [0u8; 3];
            g[..self.n_pending].copy_from_slice(&self.pending[..self.n_pending]);
            self.encode_group(g, self.n_pending);
        }
        self.out.write_all(&self.buf)
    }
}

/// Write a ParaView `.pvd` collection: one `DataSet` per `(time, file)`, `file` relative to the
/// directory of the `.pvd` (or absolute), written as given. Atomic like [`write_vtu`].
///
/// # Errors
/// [`VtuError::NonFiniteTime`] for a `NaN` or infinite time, [`VtuError::InvalidPath`] for a
/// file path that is not valid UTF-8, [`VtuError::Io`] as for [`write_vtu`].
pub fn write_pvd<P: AsRef<Path>>(
    path: impl AsRef<Path>,
    steps: &[(f64, P)],
) -> Result<(), VtuError> {
    let mut entries = Vec::with_capacity(steps.len());
    for (index, (time, file)) in steps.iter().enumerate() {
        if !time.is_finite() {
            return Err(VtuError::NonFiniteTime { index, time: *time });
        }
        let file = file.as_ref();
        let s = file.to_str().ok_or_else(|| VtuError::InvalidPath {
            path: file.to_path_buf(),
            reason: "not valid UTF-8",
        })?;
        entries.push((*time, xml_escape(s)));
    }
    write_atomically(path.as_ref(), |w| {
        writeln!(w, r#"<?xml version="1.0"?>"#)?;
        writeln!(
            w,
            r#"<VTKFile type="Collection" version="1.0" byte_order="LittleEndian" header_type="UInt64">"#
        )?;
        writeln!(w, "  <Collection>")?;
        for (time, file) in &entries {
            write!(w, r#"    <DataSet timestep=""#)?;
            write_f64(w, *time)?;
            writeln!(w, r#"" group="" part="0" file="{file}"/>"#)?;
        }
        writeln!(w, "  </Collection>")?;
        writeln!(w, "</VTKFile>")
    })
}

/// Write a file atomically through [`crate::atomic::write_with`], as a [`VtuError`].
fn write_atomically(
    path: &Path,
    body: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>,
) -> Result<(), VtuError> {
    crate::atomic::write_with(path, body).map_err(|e| match e {
        crate::atomic::AtomicError::NoFileName { path } => VtuError::InvalidPath {
            path,
            reason: "names no file",
        },
        crate::atomic::AtomicError::Write { path, source } => VtuError::Io { path, source },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn b64(bytes: &[u8]) -> String {
        let mut out = Vec::new();
        let mut w = Base64Writer::new(&mut out);
        // Split the input to exercise the pending-byte carry between calls.
        for chunk in bytes.chunks(2) {
            w.write_bytes(chunk).unwrap();
        }
        w.finish().unwrap();
        String::from_utf8(out).unwrap()
    }

    #[test]
    fn base64_matches_rfc4648_vectors() {
        for (plain, enc) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(b64(plain.as_bytes()), enc, "{plain:?}");
        }
        let all: Vec<u8> = (0..=255).collect();
        let e = b64(&all);
        assert!(e.starts_with("AAECAwQFBgcICQoLDA0ODxAREhMUFRYXGBkaGxwdHh8gISIjJCUmJygpKiss"));
        assert!(e.ends_with("+/w=="));
        // Long input crosses the internal flush threshold.
        assert_eq!(b64(&vec![0u8; 30_000]).len(), 40_000);
    }

    #[test]
    fn boundary_keys_are_orientation_independent() {
        // Two unit cubes sharing the face x = 1. Element b's local frame is (x - 1, z, y):
        // local node k = i + 2j + 4l of b sits at x = 1 + i, z = j, y = l.
        let a = [0, 1, 2, 3, 4, 5, 6, 7];
        let b = [1, 8, 5, 10, 3, 9, 7, 11];
        let n = 4;
        // The point x = 1, y = 1/n, z = 3/n is a's (n, 1, 3) and b's (0, 3, 1).
        let ka = boundary_key(&a, [n, 1, 3], n).unwrap();
        let kb = boundary_key(&b, [0, 3, 1], n).unwrap();
        assert_eq!(ka, kb);
        assert!(boundary_key(&a, [1, 2, 3], n).is_none());
        assert_ne!(ka, boundary_key(&a, [n, 3, 1], n).unwrap());
    }

    #[test]
    fn array_checks() {
        let mut g = SampledMesh::new(vec![[0.0; 3]; 8], vec![[0, 1, 2, 3, 4, 5, 6, 7]]).unwrap();
        assert!(matches!(
            SampledMesh::new(vec![[0.0; 3]; 7], vec![[0, 1, 2, 3, 4, 5, 6, 7]]),
            Err(VtuError::PointIndexOutOfRange { point: 7, .. })
        ));
        g.add_point_data("u", 3, vec![0.0; 24]).unwrap();
        assert!(matches!(
            g.add_point_data("u", 3, vec![0.0; 24]),
            Err(VtuError::InvalidName { .. })
        ));
        assert!(matches!(
            g.add_point_data("", 1, vec![0.0; 8]),
            Err(VtuError::InvalidName { .. })
        ));
        assert!(matches!(
            g.add_point_data("a\nb", 1, vec![0.0; 8]),
            Err(VtuError::InvalidName { .. })
        ));
        assert!(matches!(
            g.add_point_data("s", 2, vec![0.0; 16]),
            Err(VtuError::InvalidComponents { components: 2, .. })
        ));
        let e = g.add_point_data("J", 1, vec![0.0; 7]).unwrap_err();
        assert!(matches!(
            e,
            VtuError::LengthMismatch {
                expected: 8,
                got: 7,
                ..
            }
        ));
        assert!(e.to_string().contains("8 points x 1 components"), "{e}");
        g.add_cell_data("u", 9, vec![0.0; 9]).unwrap(); // names are per location
        assert!(matches!(
            g.add_element_data("e", 1, &[0.0]),
            Err(VtuError::NoElementMap)
        ));
    }
}
