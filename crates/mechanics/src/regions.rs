//! Heterogeneous tissue: named materials, each a law with its own incompressibility treatment,
//! assigned to the Gauss points by the ordered region rules of `mamma_hermite::region`.
//!
//! The problem's own law and incompressibility ([`Problem::new`]) are the **default** material,
//! tissue 0, named `"default"`; it fills every point no region selects. [`MaterialRegions`] adds
//! named materials and regions; [`Problem::with_regions`] resolves them once, at the Gauss points
//! of the problem's quadrature, into a table of tissue indices, and the element kernel looks the
//! law up per Gauss point ([`Problem::law_at`]).
//!
//! Incompressibility per material:
//!
//! * a mixed or stabilised-mixed material is constrained by the pressure field at its points; a
//!   penalty material adds `U(J)` and ignores the pressure there. The pressure field exists when
//!   any material is mixed; a pressure unknown none of whose elements holds a mixed point is
//!   fixed to 0 (its row would be empty).
//! * penalties are relative to each material's own initial shear modulus:
//!   `kappa = kappa_over_mu * mu0` of that material, so a stiff inclusion keeps the same
//!   compressibility ratio as its matrix.
//!
//! The problem's reference shear modulus ([`Problem::shear_modulus`]), which scales the Newton
//! tolerance (`tolerance * mu * V0^(2/3)` \[N\]), the finite-difference steps of pressures and the
//! contact penalty, is the volume average of the materials' `mu0` over the reference body
//! (Gauss-point volumes); homogeneous problems keep their law's `mu0`.

pub mod eshelby;

use crate::problem::{Incompressibility, Problem};
use crate::state::State;
use crate::{MechanicsError, ProblemField};
use mamma_hermite::{LabelVolume, PointTissues, RegionRule, Regions, Rule, Selector};
use mamma_material::{Hyperelastic, MaterialSpec, VolumetricForm, VolumetricPenalty};
use nalgebra::Vector3;
use std::collections::{BTreeMap, BTreeSet};
use std::sync::Arc;

/// The name of the problem's own material (tissue 0) in [`MaterialRegions`].
pub const DEFAULT_MATERIAL: &str = "default";

/// A named material: a law and its incompressibility treatment.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedMaterial {
    /// Name regions refer to.
    pub name: String,
    /// The isochoric law and its parameters.
    pub law: MaterialSpec,
    /// How incompressibility is imposed in this material.
    pub incompressibility: Incompressibility,
}

/// What one region assigns.
#[derive(Clone, Debug)]
pub enum RegionKind {
    /// The points a selector selects get one material.
    Select {
        /// The selector.
        selector: Selector,
        /// Material name (or [`DEFAULT_MATERIAL`]).
        material: String,
    },
    /// A voxel label volume: each mapped label gets its material; background labels select
    /// nothing; any other label in the volume is an error.
    Labels {
        /// The voxels.
        volume: Arc<LabelVolume>,
        /// Label to material name.
        labels: Vec<(i64, String)>,
        /// Labels that select nothing (e.g. `0`).
        background: Vec<i64>,
    },
}

/// A named region.
#[derive(Clone, Debug)]
pub struct Region {
    /// Name used in errors and reports.
    pub name: String,
    /// What it assigns.
    pub kind: RegionKind,
}

/// Materials and regions, in precedence order (a later region overrides an earlier one).
#[derive(Clone, Debug, Default)]
pub struct MaterialRegions {
    /// The named materials (besides the default).
    pub materials: Vec<NamedMaterial>,
    /// The regions, in order.
    pub regions: Vec<Region>,
}

impl MaterialRegions {
    /// No materials, no regions.
    pub fn new() -> Self {
        Self::default()
    }

    /// Add a named material.
    pub fn material(
        mut self,
        name: &str,
        law: MaterialSpec,
        incompressibility: Incompressibility,
    ) -> Self {
        self.materials.push(NamedMaterial {
            name: name.into(),
            law,
            incompressibility,
        });
        self
    }

    /// Add a region assigning `material` to the points `selector` selects.
    pub fn region(mut self, name: &str, selector: Selector, material: &str) -> Self {
        self.regions.push(Region {
            name: name.into(),
            kind: RegionKind::Select {
                selector,
                material: material.into(),
            },
        });
        self
    }

    /// Add a label-volume region.
    pub fn labels(
        mut self,
        name: &str,
        volume: Arc<LabelVolume>,
        labels: &[(i64, &str)],
        background: &[i64],
    ) -> Self {
        self.regions.push(Region {
            name: name.into(),
            kind: RegionKind::Labels {
                volume,
                labels: labels.iter().map(|(l, m)| (*l, m.to_string())).collect(),
                background: background.to_vec(),
            },
        });
        self
    }
}

/// The law at a material point: the isochoric law, its volumetric penalty, and whether the
/// pressure field constrains the point.
#[derive(Clone, Copy, Debug)]
pub struct PointLaw<'a> {
    /// Isochoric law.
    pub material: &'a dyn Hyperelastic,
    /// Volumetric penalty (penalty and stabilised-mixed materials).
    pub penalty: Option<&'a VolumetricPenalty>,
    /// True when the pressure field acts here (mixed and stabilised-mixed materials).
    pub mixed: bool,
}

/// A built material.
#[derive(Debug)]
struct TissueLaw {
    material: Box<dyn Hyperelastic>,
    penalty: Option<VolumetricPenalty>,
    mixed: bool,
}

/// The resolved materials of a problem: names, laws, the rules and the tissue of every Gauss
/// point.
#[derive(Debug)]
pub struct TissueMap {
    names: Vec<String>,
    laws: Vec<TissueLaw>,
    regions: Regions,
    points: PointTissues,
    shear_modulus: f64,
}

impl TissueMap {
    /// Material names by tissue index (`0` is [`DEFAULT_MATERIAL`]).
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The tissue of every Gauss point.
    pub fn point_tissues(&self) -> &PointTissues {
        &self.points
    }

    /// Reference volume of each material \[m^3\] (by quadrature).
    pub fn reference_volumes(&self) -> &[f64] {
        &self.points.volumes
    }

    /// The prepared rules (classify any material point with [`Regions::classify`]).
    pub fn regions(&self) -> &Regions {
        &self.regions
    }
}

impl Incompressibility {
    /// True when the pressure field constrains the material (mixed and stabilised mixed).
    pub fn is_mixed(&self) -> bool {
        matches!(
            self,
            Incompressibility::Mixed | Incompressibility::StabilisedMixed { .. }
        )
    }

    /// The volumetric penalty of this treatment for a law of initial shear modulus `mu0` \[Pa\]:
    /// `kappa = kappa_over_mu * mu0`; quadratic for the stabilised mixed form.
    pub fn penalty_for(&self, mu0: f64) -> Result<Option<VolumetricPenalty>, MechanicsError> {
        let (kappa_over_mu, form) = match *self {
            Incompressibility::Mixed => return Ok(None),
            Incompressibility::StabilisedMixed { kappa_over_mu } => {
                (kappa_over_mu, VolumetricForm::Quadratic)
            }
            Incompressibility::Penalty {
                kappa_over_mu,
                form,
            } => (kappa_over_mu, form),
        };
        if !(kappa_over_mu.is_finite() && kappa_over_mu > 0.0) {
            return Err(MechanicsError::InvalidField {
                field: ProblemField::KappaOverMu,
                value: kappa_over_mu.to_string(),
                reason: "must be finite and > 0".into(),
            });
        }
        Ok(Some(VolumetricPenalty::new(form, kappa_over_mu * mu0)?))
    }
}

fn build_law(m: &NamedMaterial) -> Result<TissueLaw, MechanicsError> {
    let material = m.law.build()?;
    let penalty = m.incompressibility.penalty_for(material.shear_modulus())?;
    Ok(TissueLaw {
        material,
        penalty,
        mixed: m.incompressibility.is_mixed(),
    })
}

fn unknown_material(region: &str, name: &str, known: &BTreeMap<String, usize>) -> MechanicsError {
    let have: Vec<&str> = known.keys().map(String::as_str).collect();
    MechanicsError::InvalidParameter {
        name: format!("material of region `{region}`"),
        value: name.into(),
        reason: format!("no material of that name (have: {})", have.join(", ")),
    }
}

/// Material names to tissue indices (`default` = 0), rejecting duplicates.
fn tissue_indices(materials: &[NamedMaterial]) -> Result<BTreeMap<String, usize>, MechanicsError> {
    let mut index = BTreeMap::from([(DEFAULT_MATERIAL.to_string(), 0)]);
    for (k, m) in materials.iter().enumerate() {
        if index.insert(m.name.clone(), k + 1).is_some() {
            return Err(MechanicsError::InvalidParameter {
                name: "material name".into(),
                value: m.name.clone(),
                reason: "defined twice (or the reserved name `default`)".into(),
            });
        }
    }
    Ok(index)
}

/// The hermite rules of the regions, with material names resolved to tissue indices. A region
/// assigning the default material is a rule with tissue 0 handled by [`resolve_default`].
fn rules_of(
    regions: &[Region],
    index: &BTreeMap<String, usize>,
) -> Result<Vec<RegionRule>, MechanicsError> {
    let lookup = |region: &str, m: &str| {
        index
            .get(m)
            .copied()
            .ok_or_else(|| unknown_material(region, m, index))
    };
    let mut out = Vec::new();
    for r in regions {
        let rule = match &r.kind {
            RegionKind::Select { selector, material } => Rule::Select {
                selector: selector.clone(),
                tissue: resolve_default(lookup(&r.name, material)?, index.len()),
            },
            RegionKind::Labels {
                volume,
                labels,
                background,
            } => {
                let mut tissues = BTreeMap::new();
                for (label, m) in labels {
                    let t = resolve_default(lookup(&r.name, m)?, index.len());
                    if tissues.insert(*label, t).is_some() {
                        return Err(mamma_hermite::RegionError::DuplicateLabel {
                            region: r.name.clone(),
                            label: *label,
                        }
                        .into());
                    }
                }
                Rule::Labels {
                    volume: volume.clone(),
                    tissues,
                    background: background.iter().copied().collect::<BTreeSet<_>>(),
                }
            }
        };
        out.push(RegionRule {
            name: r.name.clone(),
            rule,
        });
    }
    Ok(out)
}

/// Rules assign tissues `>= 1`; the default material (0) is given the alias `n` (one past the
/// named materials), mapped back to 0 after classification.
fn resolve_default(t: usize, n: usize) -> usize {
    if t == 0 { n } else { t }
}

impl Problem {
    /// Assign materials to regions of the body. The problem's own law and incompressibility are
    /// the default material; each region's selector is evaluated at every Gauss point of the
    /// problem's quadrature (see `mamma_hermite::region` for the selectors and the precedence).
    ///
    /// Errors: an unknown or duplicate material name ([`MechanicsError::InvalidParameter`]); an
    /// invalid material; a region that selects no Gauss point, overlapping label maps, an unknown
    /// label, a label volume not covering the mesh ([`MechanicsError::Region`]).
    pub fn with_regions(mut self, spec: MaterialRegions) -> Result<Self, MechanicsError> {
        let index = tissue_indices(&spec.materials)?;
        let mut laws = spec
            .materials
            .iter()
            .map(build_law)
            .collect::<Result<Vec<_>, _>>()?;
        let alias = index.len();
        let regions = Regions::new(&self.mesh, rules_of(&spec.regions, &index)?)?;
        let mut points = regions.classify_gauss_points(&self.mesh, &self.quadrature)?;
        for t in &mut points.tissue {
            if *t as usize == alias {
                *t = 0;
            }
        }
        if points.volumes.len() > alias {
            points.volumes[0] += points.volumes[alias];
        }
        points.volumes.resize(alias, 0.0);
        let mut names = vec![DEFAULT_MATERIAL.to_string()];
        names.extend(spec.materials.iter().map(|m| m.name.clone()));
        let mu: Vec<f64> = std::iter::once(self.material.shear_modulus())
            .chain(laws.iter().map(|l| l.material.shear_modulus()))
            .collect();
        let total: f64 = points.volumes.iter().sum();
        let shear_modulus = mu
            .iter()
            .zip(&points.volumes)
            .map(|(m, v)| m * v)
            .sum::<f64>()
            / total;
        laws.shrink_to_fit();
        self.tissues = Some(TissueMap {
            names,
            laws,
            regions,
            points,
            shear_modulus,
        });
        Ok(self)
    }

    /// The resolved materials, if [`Problem::with_regions`] was used.
    pub fn tissues(&self) -> Option<&TissueMap> {
        self.tissues.as_ref()
    }

    /// The law of tissue `t` (`0` = the default material).
    pub fn law_of(&self, t: usize) -> PointLaw<'_> {
        match (t, &self.tissues) {
            (0, _) | (_, None) => PointLaw {
                material: self.material.as_ref(),
                penalty: self.penalty.as_ref(),
                mixed: self.incompressibility.is_mixed(),
            },
            (t, Some(m)) => {
                let l = &m.laws[t - 1];
                PointLaw {
                    material: l.material.as_ref(),
                    penalty: l.penalty.as_ref(),
                    mixed: l.mixed,
                }
            }
        }
    }

    /// The law at Gauss point `g` of element `e` (a table lookup).
    #[inline]
    pub fn law_at(&self, e: usize, g: usize) -> PointLaw<'_> {
        match &self.tissues {
            None => self.law_of(0),
            Some(m) => self.law_of(m.points.at(e, g)),
        }
    }

    /// The tissue of any material point `(e, xi)` (classified from its reference position; at
    /// Gauss points it equals the table).
    pub fn tissue_at(&self, e: usize, xi: [f64; 3]) -> usize {
        match &self.tissues {
            None => 0,
            Some(m) => {
                let x: Vector3<f64> = self.mesh.point(e, xi);
                let t = m.regions.classify(&self.mesh, e, &x);
                if t == m.names.len() { 0 } else { t }
            }
        }
    }

    /// The reference shear modulus \[Pa\]: the law's `mu0` for a homogeneous problem, else the
    /// volume average of the materials' `mu0` over the reference body.
    pub fn shear_modulus(&self) -> f64 {
        match &self.tissues {
            None => self.material.shear_modulus(),
            Some(m) => m.shear_modulus,
        }
    }

    /// Reference and deformed volume of each material `[V0, V]` \[m^3\] in a state: the Gauss-point
    /// sums of `dV0` and `J dV0` (one entry, the whole body, without regions).
    pub fn material_volumes(&self, state: &State) -> Result<Vec<[f64; 2]>, MechanicsError> {
        let n = self.tissues.as_ref().map_or(1, |m| m.names.len());
        let mut out = vec![[0.0; 2]; n];
        let q = &self.quadrature;
        for e in 0..self.mesh.n_elements() {
            for (g, (xi, w)) in q.points.iter().zip(&q.weights).enumerate() {
                let t = self.tissues.as_ref().map_or(0, |m| m.points.at(e, g));
                let dv = self.mesh.point_and_jacobian(e, *xi).1.determinant() * w;
                let j = state.evaluate(self, e, *xi)?.j;
                out[t][0] += dv;
                out[t][1] += j * dv;
            }
        }
        Ok(out)
    }

    /// For each element, whether any of its Gauss points is constrained by the pressure field;
    /// `None` when every point is (the homogeneous mixed case).
    pub fn mixed_elements(&self) -> Option<Vec<bool>> {
        let m = self.tissues.as_ref()?;
        if (0..m.names.len()).all(|t| self.law_of(t).mixed) {
            return None;
        }
        let ngp = m.points.points_per_element;
        Some(
            (0..self.mesh.n_elements())
                .map(|e| (0..ngp).any(|g| self.law_at(e, g).mixed))
                .collect(),
        )
    }
}
