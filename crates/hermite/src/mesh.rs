//! The mesh: hexahedral elements, shared nodal dofs with their element maps, the reference
//! geometry, and named boundary face sets.
//!
//! # Fields
//!
//! A field on the mesh (the geometry, a displacement, a pressure) is a vector with one entry per
//! *dof* (`Mesh::n_dofs`): for tricubic Hermite a dof is a node value or a nodal derivative with
//! respect to arc length; for trilinear Lagrange a node value. Element `e` sees its 64 (or 8) local
//! coefficients `c_f = w_{e,f} u[g_{e,f}]` (`element_dofs`, `element_weights`), which multiply the
//! element basis functions of [`crate::basis`] (derivatives with respect to `xi`). Weights carry the
//! scale factors and the orientation signs; see [`crate::build`] for how they are derived.
//!
//! Units: the generators work in metres; nothing in this crate depends on the unit.

use crate::MeshError;
use crate::basis::{
    CubicHermite, ElementBasis, LinearLagrange, MAX_FUNCTIONS, TensorBasis, TricubicHermite,
    TrilinearLagrange,
};
use crate::quadrature::VolumeQuadrature;
use crate::topology::LocalFace;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The element type.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ElementKind {
    /// Tricubic Hermite (C1, 8 parameters per node and component).
    #[default]
    Hermite,
    /// Trilinear Lagrange (C0, 1 parameter per node and component).
    Lagrange,
}

static HERMITE: TricubicHermite = TensorBasis(CubicHermite);
static LAGRANGE: TrilinearLagrange = TensorBasis(LinearLagrange);

impl ElementKind {
    /// Parameters per node and field component.
    pub fn derivs_per_node(&self) -> usize {
        match self {
            ElementKind::Hermite => 8,
            ElementKind::Lagrange => 1,
        }
    }

    /// The element basis.
    pub fn basis(&self) -> &'static dyn ElementBasis {
        match self {
            ElementKind::Hermite => &HERMITE,
            ElementKind::Lagrange => &LAGRANGE,
        }
    }

    /// The trilinear basis (used for the pressure field of the mixed formulation).
    pub fn trilinear() -> &'static dyn ElementBasis {
        &LAGRANGE
    }
}

/// What a dof is: which node it belongs to and which derivative it is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct DofInfo {
    /// The node.
    pub node: usize,
    /// Derivative order: 0 value, 1 first derivative, 2 cross derivative, 3 triple cross.
    pub order: u8,
    /// Bit mask of the node's derivative labels (grid-line directions) it differentiates along.
    pub labels: u16,
}

/// A face shared by two elements.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct InteriorFace {
    /// First element and its local face.
    pub a: (usize, LocalFace),
    /// Second element and its local face.
    pub b: (usize, LocalFace),
    /// True when all dofs that determine the normal derivative on the face are shared, so the
    /// fields are C1 across it (Hermite only). False next to extraordinary nodes (C0 only).
    pub smooth: bool,
}

/// A face on the boundary: element and local face.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct BoundaryFace {
    /// Element index.
    pub element: usize,
    /// Local face of the element.
    pub face: LocalFace,
}

/// A hexahedral mesh with tricubic Hermite or trilinear Lagrange interpolation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Mesh {
    pub(crate) kind: ElementKind,
    pub(crate) n_nodes: usize,
    pub(crate) elements: Vec<[usize; 8]>,
    pub(crate) dofs: Vec<DofInfo>,
    pub(crate) elem_dofs: Vec<u32>,
    pub(crate) elem_weights: Vec<f64>,
    pub(crate) node_value_dof: Vec<usize>,
    pub(crate) geometry: Vec<Vector3<f64>>,
    pub(crate) interior_faces: Vec<InteriorFace>,
    pub(crate) face_sets: BTreeMap<String, Vec<BoundaryFace>>,
}

/// Summary of the Jacobian determinant of the reference geometry at quadrature points.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct JacobianReport {
    /// Smallest det(dX/dxi) found \[m^3 per unit reference volume\].
    pub min_det: f64,
    /// Largest det(dX/dxi).
    pub max_det: f64,
    /// Smallest scaled Jacobian det J / (|J1| |J2| |J3|) (1 for a rectangular element).
    pub min_scaled: f64,
    /// Element and point where the minimum det J occurs.
    pub min_at: (usize, [f64; 3]),
}

impl Mesh {
    /// Element type.
    pub fn kind(&self) -> ElementKind {
        self.kind
    }

    /// The element basis of the geometry and of every field on this mesh.
    pub fn basis(&self) -> &'static dyn ElementBasis {
        self.kind.basis()
    }

    /// Number of nodes.
    pub fn n_nodes(&self) -> usize {
        self.n_nodes
    }

    /// Number of elements.
    pub fn n_elements(&self) -> usize {
        self.elements.len()
    }

    /// Number of scalar dofs per field component.
    pub fn n_dofs(&self) -> usize {
        self.dofs.len()
    }

    /// Local functions per element (64 Hermite, 8 Lagrange).
    pub fn n_element_functions(&self) -> usize {
        8 * self.kind.derivs_per_node()
    }

    /// Connectivity: all elements, local node order `i + 2j + 4l`.
    pub fn elements(&self) -> &[[usize; 8]] {
        &self.elements
    }

    /// The dofs' descriptions.
    pub fn dofs(&self) -> &[DofInfo] {
        &self.dofs
    }

    /// Global dof of each local function of element `e`.
    pub fn element_dofs(&self, e: usize) -> &[u32] {
        let nf = self.n_element_functions();
        &self.elem_dofs[e * nf..(e + 1) * nf]
    }

    /// Weight (scale-factor product times orientation sign) of each local function of element `e`.
    pub fn element_weights(&self, e: usize) -> &[f64] {
        let nf = self.n_element_functions();
        &self.elem_weights[e * nf..(e + 1) * nf]
    }

    /// The value dof of each node.
    pub fn node_value_dofs(&self) -> &[usize] {
        &self.node_value_dof
    }

    /// Reference geometry coefficients, one per dof \[m, or m per m of arc length\].
    pub fn geometry(&self) -> &[Vector3<f64>] {
        &self.geometry
    }

    /// The same mesh (topology, dofs, scale factors, face sets) with other geometry
    /// coefficients, one per dof \[m, or m per m of arc length\]: e.g. a deformed or an unloaded
    /// configuration taken as a new reference. Errors when the length does not match
    /// [`Mesh::n_dofs`] or a coefficient is not finite; the orientation is not checked here (see
    /// [`Mesh::check_orientation`]).
    pub fn with_geometry(&self, geometry: Vec<Vector3<f64>>) -> Result<Mesh, MeshError> {
        if geometry.len() != self.n_dofs() {
            return Err(MeshError::Topology(format!(
                "{} geometry coefficients given for a mesh with {} dofs",
                geometry.len(),
                self.n_dofs()
            )));
        }
        if let Some(bad) = geometry.iter().find(|x| !x.iter().all(|v| v.is_finite())) {
            return Err(MeshError::InvalidParameter {
                name: "geometry coefficient",
                value: bad
                    .iter()
                    .copied()
                    .find(|v| !v.is_finite())
                    .unwrap_or(f64::NAN),
                reason: "must be finite",
            });
        }
        let mut mesh = self.clone();
        mesh.geometry = geometry;
        Ok(mesh)
    }

    /// Reference node positions \[m\].
    pub fn node_positions(&self) -> Vec<Vector3<f64>> {
        self.node_value_dof
            .iter()
            .map(|&g| self.geometry[g])
            .collect()
    }

    /// Faces shared by two elements.
    pub fn interior_faces(&self) -> &[InteriorFace] {
        &self.interior_faces
    }

    /// All named boundary face sets.
    pub fn face_sets(&self) -> &BTreeMap<String, Vec<BoundaryFace>> {
        &self.face_sets
    }

    /// One named face set, or an error listing the names that exist.
    pub fn face_set(&self, name: &str) -> Result<&[BoundaryFace], MeshError> {
        self.face_sets
            .get(name)
            .map(|v| v.as_slice())
            .ok_or_else(|| MeshError::UnknownFaceSet {
                name: name.to_string(),
                available: self
                    .face_sets
                    .keys()
                    .cloned()
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    /// Gather the local coefficients of element `e` of a vector field (one entry per dof).
    pub fn gather_into(&self, e: usize, field: &[Vector3<f64>], out: &mut [Vector3<f64>]) {
        for ((o, &g), &w) in out
            .iter_mut()
            .zip(self.element_dofs(e))
            .zip(self.element_weights(e))
        {
            *o = field[g as usize] * w;
        }
    }

    /// Gather the local coefficients of element `e` of a scalar field.
    pub fn gather_scalar_into(&self, e: usize, field: &[f64], out: &mut [f64]) {
        for ((o, &g), &w) in out
            .iter_mut()
            .zip(self.element_dofs(e))
            .zip(self.element_weights(e))
        {
            *o = field[g as usize] * w;
        }
    }

    /// Value of a vector field at `xi` in element `e`.
    pub fn eval(&self, field: &[Vector3<f64>], e: usize, xi: [f64; 3]) -> Vector3<f64> {
        let nf = self.n_element_functions();
        let mut c = [Vector3::zeros(); MAX_FUNCTIONS];
        let mut v = [0.0; MAX_FUNCTIONS];
        self.gather_into(e, field, &mut c[..nf]);
        self.basis().values_into(xi, &mut v[..nf]);
        (0..nf).map(|f| c[f] * v[f]).sum()
    }

    /// Value and `xi`-derivatives (columns `d/dxi_a`) of a vector field at `xi` in element `e`.
    pub fn eval_with_jacobian(
        &self,
        field: &[Vector3<f64>],
        e: usize,
        xi: [f64; 3],
    ) -> (Vector3<f64>, Matrix3<f64>) {
        let nf = self.n_element_functions();
        let mut c = [Vector3::zeros(); MAX_FUNCTIONS];
        let mut v = [0.0; MAX_FUNCTIONS];
        let mut g = [[0.0; 3]; MAX_FUNCTIONS];
        self.gather_into(e, field, &mut c[..nf]);
        self.basis().gradients_into(xi, &mut v[..nf], &mut g[..nf]);
        let mut x = Vector3::zeros();
        for f in 0..nf {
            x += c[f] * v[f];
        }
        (x, jacobian_from(&c[..nf], &g[..nf]))
    }

    /// The 8 mixed `xi`-derivatives of a vector field at `xi` in element `e`, indexed by the
    /// mask of differentiated axes (CMISS order: value, d1, d2, d12, d3, d13, d23, d123).
    pub fn mixed_derivatives(
        &self,
        field: &[Vector3<f64>],
        e: usize,
        xi: [f64; 3],
    ) -> [Vector3<f64>; 8] {
        let nf = self.n_element_functions();
        let mut c = [Vector3::zeros(); MAX_FUNCTIONS];
        self.gather_into(e, field, &mut c[..nf]);
        let b1: &dyn crate::basis::Basis1d = match self.kind {
            ElementKind::Hermite => &CubicHermite,
            ElementKind::Lagrange => &LinearLagrange,
        };
        let pe = b1.per_end();
        let mut t = [[[0.0; 4]; 3]; 3];
        for a in 0..3 {
            let [v, d1, d2] = &mut t[a];
            b1.eval_into(xi[a], v, d1, d2);
        }
        let nd = self.kind.derivs_per_node();
        let mut out = [Vector3::zeros(); 8];
        for (m, o) in out.iter_mut().enumerate() {
            for k in 0..8 {
                for d in 0..nd {
                    let mut w = 1.0;
                    for a in 0..3 {
                        let j = crate::basis::one_d_index(pe, k, d, a);
                        w *= t[a][(m >> a) & 1][j];
                    }
                    *o += c[k * nd + d] * w;
                }
            }
        }
        out
    }

    /// Build a field from element-local data: `data(e, k)` gives the 8 mixed `xi`-derivatives
    /// (CMISS order) at local node `k` of element `e`; each dof takes the average of what the
    /// elements sharing it imply (they agree when the data come from one C1 function). Lagrange
    /// meshes use the values only.
    pub fn field_from_element_data(
        &self,
        mut data: impl FnMut(usize, usize) -> [Vector3<f64>; 8],
    ) -> Vec<Vector3<f64>> {
        let nd = self.kind.derivs_per_node();
        let mut out = vec![Vector3::zeros(); self.n_dofs()];
        let mut count = vec![0usize; self.n_dofs()];
        for e in 0..self.n_elements() {
            let dofs = self.element_dofs(e);
            let w = self.element_weights(e);
            for k in 0..8 {
                let d8 = data(e, k);
                for d in 0..nd {
                    let f = k * nd + d;
                    out[dofs[f] as usize] += d8[d] / w[f];
                    count[dofs[f] as usize] += 1;
                }
            }
        }
        for (o, c) in out.iter_mut().zip(count) {
            *o /= c as f64;
        }
        out
    }

    /// For an interior face, the face coordinates in element `b` of the point with face
    /// coordinates `st` in element `a` (the two parameterisations differ by a symmetry of the
    /// unit square).
    pub fn matching_face_point(&self, f: &InteriorFace, st: [f64; 2]) -> [f64; 2] {
        let (ea, fa) = f.a;
        let (eb, fb) = f.b;
        let corners_a = fa.nodes().map(|k| self.elements[ea][k]);
        let corners_b = fb.nodes().map(|k| self.elements[eb][k]);
        let coord_b = |n: usize| -> [f64; 2] {
            let i = corners_b.iter().position(|&m| m == n).expect("shared face");
            [(i & 1) as f64, (i >> 1) as f64]
        };
        let c00 = coord_b(corners_a[0]);
        let c10 = coord_b(corners_a[1]);
        let c01 = coord_b(corners_a[2]);
        std::array::from_fn(|i| c00[i] + st[0] * (c10[i] - c00[i]) + st[1] * (c01[i] - c00[i]))
    }

    /// Reference position `X(xi)` in element `e` \[m\].
    pub fn point(&self, e: usize, xi: [f64; 3]) -> Vector3<f64> {
        self.eval(&self.geometry, e, xi)
    }

    /// Reference position and Jacobian `dX/dxi` (columns `dX/dxi_a`) in element `e`.
    pub fn point_and_jacobian(&self, e: usize, xi: [f64; 3]) -> (Vector3<f64>, Matrix3<f64>) {
        self.eval_with_jacobian(&self.geometry, e, xi)
    }

    /// Outward unit normal and area density `|dX/dxi_b x dX/dxi_c|` of a boundary face at face
    /// coordinates `st`, for a vector field `field` describing the geometry (reference or current).
    pub fn face_normal(
        &self,
        field: &[Vector3<f64>],
        e: usize,
        face: LocalFace,
        st: [f64; 2],
    ) -> (Vector3<f64>, f64) {
        let (_, j) = self.eval_with_jacobian(field, e, face.xi(st));
        let [b, c] = face.tangent_axes();
        let n = j.column(b).cross(&j.column(c)) * face.outward_sign();
        let a = n.norm();
        (n / a, a)
    }

    /// Axis-aligned bounding box of element `e` of a geometry field: exact for both element
    /// types (the convex hull of the Bernstein control net of the tricubic, resp. the nodes).
    pub fn element_aabb(&self, field: &[Vector3<f64>], e: usize) -> (Vector3<f64>, Vector3<f64>) {
        let nf = self.n_element_functions();
        let mut c = [Vector3::zeros(); MAX_FUNCTIONS];
        self.gather_into(e, field, &mut c[..nf]);
        let pts: Vec<Vector3<f64>> = match self.kind {
            ElementKind::Lagrange => c[..8].to_vec(),
            ElementKind::Hermite => bernstein_net(&c),
        };
        let mut lo = pts[0];
        let mut hi = pts[0];
        for p in &pts[1..] {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        (lo, hi)
    }

    /// Reference volume by quadrature \[m^3\].
    pub fn volume(&self, q: &VolumeQuadrature) -> f64 {
        (0..self.n_elements())
            .map(|e| {
                q.points
                    .iter()
                    .zip(&q.weights)
                    .map(|(xi, w)| self.point_and_jacobian(e, *xi).1.determinant() * w)
                    .sum::<f64>()
            })
            .sum()
    }

    /// det(dX/dxi) statistics over the quadrature points of every element.
    pub fn jacobian_report(&self, q: &VolumeQuadrature) -> JacobianReport {
        let mut r = JacobianReport {
            min_det: f64::INFINITY,
            max_det: f64::NEG_INFINITY,
            min_scaled: f64::INFINITY,
            min_at: (0, [0.0; 3]),
        };
        for e in 0..self.n_elements() {
            for xi in &q.points {
                let j = self.point_and_jacobian(e, *xi).1;
                let d = j.determinant();
                let s = d / (j.column(0).norm() * j.column(1).norm() * j.column(2).norm());
                if d < r.min_det {
                    r.min_det = d;
                    r.min_at = (e, *xi);
                }
                r.max_det = r.max_det.max(d);
                r.min_scaled = r.min_scaled.min(s);
            }
        }
        r
    }

    /// Error if any element has det J <= 0 at a point of `q`.
    pub fn check_orientation(&self, q: &VolumeQuadrature) -> Result<JacobianReport, MeshError> {
        let r = self.jacobian_report(q);
        if r.min_det.is_finite() && r.min_det > 0.0 {
            Ok(r)
        } else {
            Err(MeshError::InvertedElement {
                element: r.min_at.0,
                xi: r.min_at.1,
                det_j: r.min_det,
            })
        }
    }

    /// The dofs that determine a field's trace on the faces of `set`: the node values and the
    /// in-face derivatives of the face nodes (not the derivatives across the face). Constraining
    /// these (per component) fixes the field on the faces; sorted, without repetition.
    pub fn face_trace_dofs(&self, set: &str) -> Result<Vec<usize>, MeshError> {
        let faces = self.face_set(set)?;
        Ok(self.trace_dofs_of(faces))
    }

    /// [`Mesh::face_trace_dofs`] for an explicit list of faces.
    pub fn trace_dofs_of(&self, faces: &[BoundaryFace]) -> Vec<usize> {
        let nd = self.kind.derivs_per_node();
        let mut out = Vec::new();
        for bf in faces {
            let dofs = self.element_dofs(bf.element);
            for k in bf.face.nodes() {
                for d in 0..nd {
                    if (d >> bf.face.axis) & 1 == 0 {
                        out.push(dofs[k * nd + d] as usize);
                    }
                }
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    }

    /// The nodes on the faces of a set, sorted.
    pub fn face_set_nodes(&self, set: &str) -> Result<Vec<usize>, MeshError> {
        let mut v: Vec<usize> = self
            .face_set(set)?
            .iter()
            .flat_map(|bf| bf.face.nodes().map(|k| self.elements[bf.element][k]))
            .collect();
        v.sort_unstable();
        v.dedup();
        Ok(v)
    }

    /// Global node of local node `k` of element `e`.
    pub fn node_of_local(&self, e: usize, k: usize) -> usize {
        self.elements[e][k]
    }

    /// Map a vector field with a function of position applied to the geometry's values and
    /// derivatives: `x -> A x + b` for an affine map, exact for both element types.
    pub fn affine_image(&self, a: &Matrix3<f64>, b: &Vector3<f64>) -> Vec<Vector3<f64>> {
        self.geometry
            .iter()
            .zip(&self.dofs)
            .map(|(x, d)| if d.order == 0 { a * x + b } else { a * x })
            .collect()
    }
}

/// Convert the 64 Hermite coefficients (in `xi`-derivative form) of a tricubic into its 4x4x4
/// Bernstein control net. Per direction: `b0 = f0, b1 = f0 + f0'/3, b2 = f1 - f1'/3, b3 = f1`.
pub(crate) fn bernstein_net(c: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    // t[j0 + 4 j1 + 16 j2] with j_a = 2 * end_a + deriv_a
    let mut t = [Vector3::zeros(); 64];
    for k in 0..8 {
        for d in 0..8 {
            let j: Vec<usize> = (0..3)
                .map(|a| 2 * ((k >> a) & 1) + ((d >> a) & 1))
                .collect();
            t[j[0] + 4 * j[1] + 16 * j[2]] = c[k * 8 + d];
        }
    }
    let m = [
        [1.0, 0.0, 0.0, 0.0],
        [1.0, 1.0 / 3.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, -1.0 / 3.0],
        [0.0, 0.0, 1.0, 0.0],
    ];
    for axis in 0..3 {
        let stride = [1, 4, 16][axis];
        let mut out = [Vector3::zeros(); 64];
        for idx in 0..64 {
            let ja = (idx / stride) % 4;
            let base = idx - ja * stride;
            let mut s = Vector3::zeros();
            for (jj, &mm) in m[ja].iter().enumerate() {
                s += t[base + jj * stride] * mm;
            }
            out[idx] = s;
        }
        t = out;
    }
    t.to_vec()
}

/// `dx/dxi` (columns `d/dxi_a`) of a field from its element coefficients `c` (as
/// [`Mesh::gather_into`] gives them) and the basis gradients `g` at one point (`g[f] =
/// dN_f/dxi`, as `ElementBasis::gradients_into` gives them), summed in function order. This
/// is what [`Mesh::eval_with_jacobian`] computes, for callers that tabulate the gradients.
pub fn jacobian_from(c: &[Vector3<f64>], g: &[[f64; 3]]) -> Matrix3<f64> {
    let mut j = Matrix3::zeros();
    for (cf, gf) in c.iter().zip(g) {
        for a in 0..3 {
            let mut col = j.column_mut(a);
            col += cf * gf[a];
        }
    }
    j
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{BoxSpec, VolumeQuadrature};

    #[test]
    fn with_geometry_of_an_affine_image_scales_the_volume_by_det_a() {
        let q = VolumeQuadrature::gauss(3).unwrap();
        for kind in [ElementKind::Hermite, ElementKind::Lagrange] {
            let mesh = BoxSpec::seed_block([2, 1, 1]).build(kind).unwrap();
            let a = Matrix3::new(1.2, 0.1, 0.0, 0.0, 0.9, 0.05, 0.0, 0.0, 1.1);
            let moved = mesh
                .with_geometry(mesh.affine_image(&a, &Vector3::new(0.01, 0.0, -0.02)))
                .unwrap();
            let ratio = moved.volume(&q) / mesh.volume(&q);
            assert!((ratio - a.determinant()).abs() < 1e-12, "{kind:?}: {ratio}");
            assert_eq!(moved.face_sets(), mesh.face_sets());
        }
    }

    #[test]
    fn with_geometry_rejects_a_wrong_length_and_non_finite_coefficients() {
        let mesh = BoxSpec::seed_block([1, 1, 1])
            .build(ElementKind::Lagrange)
            .unwrap();
        assert!(matches!(
            mesh.with_geometry(vec![Vector3::zeros(); 3]),
            Err(MeshError::Topology(_))
        ));
        let mut g = mesh.geometry().to_vec();
        g[2].y = f64::NAN;
        assert!(matches!(
            mesh.with_geometry(g),
            Err(MeshError::InvalidParameter { .. })
        ));
    }
}
