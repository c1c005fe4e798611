//! Numbering of the unknowns and the Dirichlet conditions.
//!
//! The unknown vector is `z = [u; p]`: displacement component `c` of mesh dof `g` is unknown
//! `3 g + c`; the pressure unknowns (mixed formulation only) follow, one per node for Hermite
//! meshes (trilinear pressure) and one per element for trilinear meshes (constant pressure).
//! Constrained unknowns are eliminated: the Newton system is over the free unknowns only.

use crate::MechanicsError;
use crate::problem::{BoundaryCondition, Problem};
use mamma_hermite::{ElementKind, FaceQuadrature, Mesh};
use std::collections::{BTreeMap, BTreeSet};

/// Where the pressure field lives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PressureLayout {
    /// No pressure field (penalty formulation).
    None,
    /// Trilinear pressure on the mesh nodes (Hermite geometry).
    Nodal,
    /// Constant pressure per element (trilinear geometry).
    PerElement,
}

/// Marker for a constrained unknown in [`DofLayout::free_index`].
pub const CONSTRAINED: u32 = u32::MAX;

/// One unknown of the Newton system, named for a user (see the numbering in the module doc).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Unknown {
    /// Displacement component `component` (0 x, 1 y, 2 z) of a mesh dof of `node`; `order` 0 is
    /// the nodal value, 1-3 a first, cross or triple-cross derivative (Hermite).
    Displacement {
        /// Mesh node.
        node: usize,
        /// Component (0 x, 1 y, 2 z).
        component: usize,
        /// Derivative order of the mesh dof (0 = value).
        order: u8,
    },
    /// The pressure at a mesh node (trilinear pressure of Hermite elements).
    NodalPressure {
        /// Mesh node.
        node: usize,
    },
    /// The constant pressure of a trilinear element.
    ElementPressure {
        /// Element.
        element: usize,
    },
}

impl Unknown {
    /// The mesh node the unknown belongs to (an element pressure: the element's first node).
    pub fn node(&self, mesh: &Mesh) -> usize {
        match *self {
            Unknown::Displacement { node, .. } | Unknown::NodalPressure { node } => node,
            Unknown::ElementPressure { element } => mesh.elements()[element][0],
        }
    }
}

impl std::fmt::Display for Unknown {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        const AXES: [&str; 3] = ["x", "y", "z"];
        match *self {
            Unknown::Displacement {
                node,
                component,
                order: 0,
            } => write!(f, "the {} displacement of node {node}", AXES[component % 3]),
            Unknown::Displacement {
                node,
                component,
                order,
            } => write!(
                f,
                "an order-{order} derivative of the {} displacement at node {node}",
                AXES[component % 3]
            ),
            Unknown::NodalPressure { node } => write!(f, "the pressure at node {node}"),
            Unknown::ElementPressure { element } => write!(f, "the pressure of element {element}"),
        }
    }
}

/// The unknowns of a problem and its Dirichlet conditions.
#[derive(Clone, Debug)]
pub struct DofLayout {
    /// Number of displacement unknowns (3 per mesh dof).
    pub n_u: usize,
    /// Number of pressure unknowns.
    pub n_p: usize,
    /// Pressure layout.
    pub pressure: PressureLayout,
    /// Free index of every unknown, or [`CONSTRAINED`].
    pub free_index: Vec<u32>,
    /// Number of free unknowns.
    pub n_free: usize,
    /// Constrained unknowns and their prescribed value at load factor 1 \[m\] (ramped linearly).
    pub prescribed: BTreeMap<usize, f64>,
    /// For each boundary condition, the displacement unknowns of the node *values* of its faces
    /// (summing the residual over them gives the reaction force), per component.
    pub reaction_dofs: Vec<[Vec<usize>; 3]>,
    /// Local pressure functions per element (8 nodal or 1).
    pub p_per_element: usize,
    /// Local unknowns per element: `3 * functions + p_per_element`.
    pub local_len: usize,
}

/// The mirror condition's `d u_t / d n = 0`: at the nodes of the trace dofs `trace` of a plane
/// with normal axis `normal`, every dof that is not a trace dof (a derivative with an across-plane
/// direction) gets its tangential components held at 0. A dof some other condition already
/// prescribes keeps that value.
fn hold_across_tangential(
    mesh: &Mesh,
    trace: &[usize],
    normal: usize,
    prescribed: &mut BTreeMap<usize, f64>,
) {
    let on_plane: BTreeSet<_> = trace.iter().map(|&g| mesh.dofs()[g].node).collect();
    let trace: BTreeSet<usize> = trace.iter().copied().collect();
    for (g, dof) in mesh.dofs().iter().enumerate() {
        if on_plane.contains(&dof.node) && !trace.contains(&g) {
            for c in (0..3).filter(|&c| c != normal) {
                prescribed.entry(3 * g + c).or_insert(0.0);
            }
        }
    }
}

impl DofLayout {
    /// Number the unknowns of `problem` and resolve its boundary conditions.
    pub fn new(problem: &Problem) -> Result<Self, MechanicsError> {
        let mesh = &problem.mesh;
        let n_u = 3 * mesh.n_dofs();
        let (pressure, n_p, p_per_element) = if problem.is_mixed() {
            match mesh.kind() {
                ElementKind::Hermite => (PressureLayout::Nodal, mesh.n_nodes(), 8),
                ElementKind::Lagrange => (PressureLayout::PerElement, mesh.n_elements(), 1),
            }
        } else {
            (PressureLayout::None, 0, 0)
        };
        let mut prescribed: BTreeMap<usize, f64> = BTreeMap::new();
        let mut reaction_dofs = Vec::new();
        for bc in &problem.boundary_conditions {
            let faces = mesh.face_set(bc.faces())?;
            let trace = mesh.trace_dofs_of(faces);
            let comps: Vec<(usize, f64)> = match bc {
                BoundaryCondition::Fixed { .. } => vec![(0, 0.0), (1, 0.0), (2, 0.0)],
                BoundaryCondition::Symmetry {
                    component,
                    faces: name,
                }
                | BoundaryCondition::Mirror {
                    component,
                    faces: name,
                } => {
                    let c = match component {
                        Some(c) => *c,
                        None => detect_normal_axis(mesh, name)?,
                    };
                    vec![(c, 0.0)]
                }
                BoundaryCondition::Displacement { value, .. } => value
                    .iter()
                    .enumerate()
                    .filter_map(|(c, v)| v.map(|v| (c, v)))
                    .collect(),
            };
            let mut react: [Vec<usize>; 3] = Default::default();
            for &g in &trace {
                let is_value = mesh.dofs()[g].order == 0;
                for &(c, v) in &comps {
                    let target = if is_value { v } else { 0.0 };
                    let k = 3 * g + c;
                    if let Some(old) = prescribed.insert(k, target)
                        && (old - target).abs() > 1e-15 * (1.0 + old.abs().max(target.abs()))
                    {
                        return Err(MechanicsError::InvalidParameter {
                            name: format!("boundary condition on `{}`", bc.faces()),
                            value: format!("{target}"),
                            reason: format!(
                                "conflicts with another condition prescribing {old} to the same dof (node {}, component {c})",
                                mesh.dofs()[g].node
                            ),
                        });
                    }
                    if is_value {
                        react[c].push(k);
                    }
                }
            }
            reaction_dofs.push(react);
            if let BoundaryCondition::Mirror { component, faces } = bc {
                let c = match component {
                    Some(c) => *c,
                    None => detect_normal_axis(mesh, faces)?,
                };
                hold_across_tangential(mesh, &trace, c, &mut prescribed);
            }
        }
        fix_unconstrained_pressures(problem, pressure, n_u, &mut prescribed);
        let total = n_u + n_p;
        let mut free_index = vec![CONSTRAINED; total];
        let mut n_free = 0usize;
        for (k, f) in free_index.iter_mut().enumerate() {
            if !prescribed.contains_key(&k) {
                *f = n_free as u32;
                n_free += 1;
            }
        }
        let local_len = 3 * mesh.n_element_functions() + p_per_element;
        Ok(Self {
            n_u,
            n_p,
            pressure,
            free_index,
            n_free,
            prescribed,
            reaction_dofs,
            p_per_element,
            local_len,
        })
    }

    /// The unknown behind free index `free` (a row of the Newton system), or `None` past the
    /// end.
    pub fn unknown_of_free(&self, mesh: &Mesh, free: usize) -> Option<Unknown> {
        let k = self.free_index.iter().position(|&f| f as usize == free)?;
        Some(self.unknown(mesh, k))
    }

    /// The unknown with global index `k` (`3 g + c` for displacements, then the pressures).
    pub fn unknown(&self, mesh: &Mesh, k: usize) -> Unknown {
        if k < self.n_u {
            let dof = mesh.dofs()[k / 3];
            return Unknown::Displacement {
                node: dof.node,
                component: k % 3,
                order: dof.order,
            };
        }
        match self.pressure {
            PressureLayout::PerElement => Unknown::ElementPressure {
                element: k - self.n_u,
            },
            _ => Unknown::NodalPressure { node: k - self.n_u },
        }
    }

    /// Total number of unknowns.
    pub fn n_total(&self) -> usize {
        self.n_u + self.n_p
    }

    /// Global unknown and weight of each local unknown of element `e`, in the local order
    /// `[3 f + c for each function f] ++ [pressure locals]`.
    pub fn element_unknowns_into(&self, mesh: &Mesh, e: usize, out: &mut Vec<(usize, f64)>) {
        out.clear();
        for (&g, &w) in mesh.element_dofs(e).iter().zip(mesh.element_weights(e)) {
            for c in 0..3 {
                out.push((3 * g as usize + c, w));
            }
        }
        match self.pressure {
            PressureLayout::None => {}
            PressureLayout::Nodal => {
                for &n in &mesh.elements()[e] {
                    out.push((self.n_u + n, 1.0));
                }
            }
            PressureLayout::PerElement => out.push((self.n_u + e, 1.0)),
        }
    }
}

/// With material regions mixing mixed and penalty materials: fix to 0 each pressure unknown none
/// of whose elements holds a mixed Gauss point (its constraint row would be empty).
fn fix_unconstrained_pressures(
    problem: &Problem,
    layout: PressureLayout,
    n_u: usize,
    prescribed: &mut BTreeMap<usize, f64>,
) {
    let Some(mixed) = problem.mixed_elements() else {
        return;
    };
    let mesh = &problem.mesh;
    match layout {
        PressureLayout::None => {}
        PressureLayout::PerElement => {
            for (e, _) in mixed.iter().enumerate().filter(|(_, m)| !**m) {
                prescribed.insert(n_u + e, 0.0);
            }
        }
        PressureLayout::Nodal => {
            let mut supported = vec![false; mesh.n_nodes()];
            for (e, nodes) in mesh.elements().iter().enumerate() {
                for &n in nodes {
                    supported[n] |= mixed[e];
                }
            }
            for (n, _) in supported.iter().enumerate().filter(|(_, s)| !**s) {
                prescribed.insert(n_u + n, 0.0);
            }
        }
    }
}

/// The coordinate axis normal to a planar face set, or an error if the faces are not planar and
/// axis-aligned.
pub fn detect_normal_axis(mesh: &Mesh, set: &str) -> Result<usize, MechanicsError> {
    let faces = mesh.face_set(set)?;
    let mut axis: Option<usize> = None;
    for bf in faces {
        let fq = FaceQuadrature::gauss(bf.face, 2)?;
        for st in &fq.face_points {
            let (n, _) = mesh.face_normal(mesh.geometry(), bf.element, bf.face, *st);
            let k = (0..3)
                .max_by(|&a, &b| n[a].abs().total_cmp(&n[b].abs()))
                .unwrap_or(0);
            if n[k].abs() < 1.0 - 1e-9 || axis.is_some_and(|a| a != k) {
                return Err(MechanicsError::InvalidParameter {
                    name: format!("symmetry faces `{set}`"),
                    value: format!("normal {:?}", n.as_slice()),
                    reason: "a symmetry plane must be planar and normal to x, y or z (or give `component`)".into(),
                });
            }
            axis = Some(k);
        }
    }
    axis.ok_or_else(|| MechanicsError::InvalidParameter {
        name: format!("symmetry faces `{set}`"),
        value: "empty".into(),
        reason: "the face set has no faces".into(),
    })
}
