//! Derivative versions at material interfaces: a tricubic Hermite field is C1, so it cannot
//! represent the strain jump at an interface between two materials (the two-material bar in
//! series converges at first order only, `docs/regions.md`). CMISS/OpenCMISS model such
//! interfaces with *versions* of the nodal derivatives: the elements on either side of the
//! interface use their own copies of the derivatives across it, while the value and the
//! derivatives along the interface stay shared. The field is then C0 across the interface (its
//! trace is continuous, its normal derivative may jump) and C1 everywhere else.
//!
//! [`Mesh::with_interface_versions`] does this for element classes (e.g. the materials of
//! element-set regions): at every node on a face between elements of different classes, the
//! dofs whose derivative labels include the direction across that face get one version per class
//! of the elements around the node. Only nodes with a single direction across (a locally planar
//! interface) are versioned: at an edge or a corner of an inclusion the interface crosses two or
//! three directions, and splitting the derivatives there would tear the trace of the faces that
//! meet at the node (C0 would be lost), so those nodes keep their C1 dofs and are reported.
//! The geometry is unchanged (the new dofs are copies).

use crate::meshfile::shares_normal_derivatives;
use crate::{ElementKind, InteriorFace, Mesh, MeshError};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};

/// Functions per tricubic Hermite element (8 nodes x 8 derivatives).
const HERMITE_FUNCTIONS: usize = 64;
/// Derivatives per Hermite node (value, 3 first, 3 cross, 1 triple: CMISS order, a bit mask of
/// the local directions).
const DERIVATIVES: usize = 8;

/// What [`Mesh::with_interface_versions`] did.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct InterfaceVersions {
    /// Interior faces between elements of different classes.
    pub interface_faces: usize,
    /// Nodes whose derivatives across the interface got versions.
    pub versioned_nodes: usize,
    /// Dofs added (per vector component of the geometry: one geometry dof each).
    pub new_dofs: usize,
    /// Interface nodes left C1 because the interface crosses more than one direction there (an
    /// edge or corner of an inclusion).
    pub kept_c1_nodes: Vec<usize>,
}

impl Mesh {
    /// This mesh with derivative versions at the interfaces between element classes
    /// (`class[e]`, one per element; e.g. the material of an element-set region), see the
    /// [module documentation](self). A trilinear mesh is C0 already and comes back unchanged.
    pub fn with_interface_versions(
        &self,
        class: &[usize],
    ) -> Result<(Mesh, InterfaceVersions), MeshError> {
        if class.len() != self.n_elements() {
            return Err(MeshError::InvalidParameter {
                name: "element classes",
                value: class.len() as f64,
                reason: "need one class per element",
            });
        }
        let mut report = InterfaceVersions::default();
        if self.kind() != ElementKind::Hermite {
            return Ok((self.clone(), report));
        }
        let across = self.across_labels(class, &mut report);
        let mut mesh = self.clone();
        let around = self.elements_around_nodes();
        for (&node, &labels) in &across {
            if labels.count_ones() != 1 {
                report.kept_c1_nodes.push(node);
                continue;
            }
            report.new_dofs += mesh.version_node(node, labels, &around[node], class);
            report.versioned_nodes += 1;
        }
        mesh.interior_faces = mesh
            .interior_faces
            .iter()
            .map(|f| InteriorFace {
                smooth: shares_normal_derivatives(&mesh, f.a, f.b),
                ..*f
            })
            .collect();
        Ok((mesh, report))
    }

    /// Per node on an interface face, the union of the derivative labels across it.
    fn across_labels(
        &self,
        class: &[usize],
        report: &mut InterfaceVersions,
    ) -> BTreeMap<usize, u16> {
        let mut across: BTreeMap<usize, u16> = BTreeMap::new();
        for f in &self.interior_faces {
            let ((ea, fa), (eb, _)) = (f.a, f.b);
            if class[ea] == class[eb] {
                continue;
            }
            report.interface_faces += 1;
            for k in fa.nodes() {
                let g = self.element_dofs(ea)[k * DERIVATIVES + (1 << fa.axis)] as usize;
                *across.entry(self.elements[ea][k]).or_default() |= self.dofs[g].labels;
            }
        }
        across
    }

    /// The elements around each node.
    fn elements_around_nodes(&self) -> Vec<Vec<usize>> {
        let mut around = vec![Vec::new(); self.n_nodes()];
        for (e, nodes) in self.elements.iter().enumerate() {
            for &n in nodes {
                around[n].push(e);
            }
        }
        around
    }

    /// Give every class but the lowest around `node` its own copies of the node's dofs that
    /// differentiate along `labels`; returns the dofs added.
    fn version_node(
        &mut self,
        node: usize,
        labels: u16,
        around: &[usize],
        class: &[usize],
    ) -> usize {
        let classes: BTreeSet<usize> = around.iter().map(|&e| class[e]).collect();
        let keeper = *classes.first().expect("an interface node has elements");
        let mut added = 0;
        for &c in classes.iter().filter(|&&c| c != keeper) {
            let mut copy_of: BTreeMap<u32, u32> = BTreeMap::new();
            for &e in around.iter().filter(|&&e| class[e] == c) {
                for slot in e * HERMITE_FUNCTIONS..(e + 1) * HERMITE_FUNCTIONS {
                    let g = self.elem_dofs[slot];
                    let info = self.dofs[g as usize];
                    if info.node != node || info.labels & labels == 0 {
                        continue;
                    }
                    let new = *copy_of.entry(g).or_insert_with(|| {
                        self.dofs.push(info);
                        self.geometry.push(self.geometry[g as usize]);
                        (self.dofs.len() - 1) as u32
                    });
                    self.elem_dofs[slot] = new;
                }
            }
            added += copy_of.len();
        }
        added
    }
}

#[cfg(test)]
mod tests {
    use crate::{BoxSpec, ElementKind};

    /// A 4 x 1 x 1 block split at x = 1/2: the 4 nodes of the interface plane get copies of their
    /// 4 derivatives along x (d1, d12, d13, d123); the geometry is the same everywhere.
    #[test]
    fn a_planar_interface_versions_the_derivatives_across_it_only() {
        let mesh = BoxSpec::seed_block([4, 1, 1])
            .build(ElementKind::Hermite)
            .unwrap();
        let class: Vec<usize> = (0..4)
            .map(|e| usize::from(mesh.point(e, [0.5; 3]).x > 0.04))
            .collect();
        let (v, report) = mesh.with_interface_versions(&class).unwrap();
        assert_eq!(report.interface_faces, 1);
        assert_eq!(report.versioned_nodes, 4);
        assert_eq!(report.new_dofs, 16);
        assert!(report.kept_c1_nodes.is_empty());
        assert_eq!(v.n_dofs(), mesh.n_dofs() + 16);
        for e in 0..4 {
            for xi in [[0.0, 0.3, 0.7], [0.5, 0.5, 0.5], [1.0, 0.9, 0.1]] {
                assert_eq!(v.point(e, xi), mesh.point(e, xi));
            }
        }
        let smooth: Vec<bool> = v.interior_faces().iter().map(|f| f.smooth).collect();
        assert_eq!(smooth.iter().filter(|s| !**s).count(), 1, "{smooth:?}");
        // one class everywhere: nothing to do
        let (same, none) = mesh.with_interface_versions(&[0; 4]).unwrap();
        assert_eq!((same, none.new_dofs), (mesh.clone(), 0));
        assert!(mesh.with_interface_versions(&[0; 3]).is_err());
    }

    /// A single element inside a 3 x 3 x 3 block: every interface node is on an edge or a corner
    /// of the inclusion (two or three directions across), so nothing is versioned and the nodes
    /// are reported.
    #[test]
    fn an_inclusion_keeps_its_edges_and_corners_c1() {
        let mesh = BoxSpec::seed_block([3, 3, 3])
            .build(ElementKind::Hermite)
            .unwrap();
        let class: Vec<usize> = (0..27).map(|e| usize::from(e == 13)).collect();
        let (v, report) = mesh.with_interface_versions(&class).unwrap();
        assert_eq!(report.interface_faces, 6);
        assert_eq!(report.versioned_nodes, 0);
        assert_eq!(report.kept_c1_nodes.len(), 8);
        assert_eq!(v, mesh);
    }
}
