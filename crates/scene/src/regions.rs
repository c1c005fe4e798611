//! Tissue regions of a scene: `[[materials]]` (named laws with their incompressibility and
//! X-ray attenuation) and `[[regions]]` (which material points each material fills), built into
//! the problem with [`mamma_mechanics::Problem::with_regions`].
//!
//! `[material]` and `[incompressibility]` stay the default material (tissue 0, `default`);
//! regions are applied in file order, a later region overriding an earlier one wherever both
//! select a Gauss point. Units: SI (m, Pa, 1/m).

use crate::locate::key_line;
use mamma_hermite::region::Shape;
use mamma_hermite::{LabelVolume, Mesh, RegionError, Selector};
use mamma_material::MaterialSpec;
use mamma_mechanics::{
    DEFAULT_MATERIAL, Incompressibility, MaterialRegions, MechanicsError, NamedMaterial, Problem,
    Region, RegionKind,
};
use mamma_tracking::{
    AttenuationMap, CopyPolicy, MU_CARCINOMA_20KEV, MU_FAT_20KEV, MU_GLANDULAR_20KEV,
    TissueAttenuation,
};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A tissue class with a published linear attenuation coefficient at 20 keV (Johns and Yaffe
/// 1987, Phys. Med. Biol. 32:675; `mamma_tracking::attenuation`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TissueClass {
    /// Adipose tissue, 0.456 /cm.
    #[default]
    Fat,
    /// Fibroglandular tissue, 0.802 /cm.
    Gland,
    /// Infiltrating ductal carcinoma, 0.844 /cm.
    Carcinoma,
}

impl TissueClass {
    /// The linear attenuation coefficient at 20 keV \[1/m\].
    pub fn mu(self) -> f64 {
        match self {
            TissueClass::Fat => MU_FAT_20KEV,
            TissueClass::Gland => MU_GLANDULAR_20KEV,
            TissueClass::Carcinoma => MU_CARCINOMA_20KEV,
        }
    }
}

/// In which mirror copies of a part model a material attenuates as itself.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MirrorCopies {
    /// Every copy: symmetric tissue (a skin layer, a gland).
    #[default]
    All,
    /// Only the modelled part (a single tumour off the symmetry planes).
    ModelledPart,
    /// Only the mirror copy of this mask (`copies = { copy = 3 }`: bit `i` set = reflected in
    /// the mesh's `i`-th symmetry plane, for the quarter phantom bit 0 = `x < 0`, bit 1 =
    /// `z < 0`; 0 is the modelled part): a single tumour in a mirror quadrant, its region given
    /// by its reflection into the modelled part.
    Copy(u32),
}

/// One `[[materials]]` entry: a name, a law with its parameters (the fields of `[material]`),
/// its incompressibility and its X-ray attenuation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MaterialEntry {
    /// Name the regions refer to (not `default`, which is `[material]`).
    pub name: String,
    /// The isochoric law and its parameters, as in `[material]`.
    #[serde(flatten)]
    pub law: MaterialSpec,
    /// Incompressibility of this material; default: the scene's `[incompressibility]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub incompressibility: Option<Incompressibility>,
    /// Tissue class (its attenuation at 20 keV); default: the default tissue's class.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tissue: Option<TissueClass>,
    /// Linear attenuation coefficient \[1/m\], overriding the class's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attenuation: Option<f64>,
    /// Mirror copies in which it attenuates as itself. Default all.
    #[serde(default)]
    pub copies: MirrorCopies,
}

/// One label of a `select = "nifti"` region and its material.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LabelMaterial {
    /// The voxel label.
    pub label: i64,
    /// Material name (or `default`).
    pub material: String,
}

/// What a `[[regions]]` entry selects, by `select = "..."`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "select", rename_all = "kebab-case", deny_unknown_fields)]
pub enum RegionSelector {
    /// Every Gauss point of the listed elements (indices into the mesh).
    Elements {
        /// Element indices.
        elements: Vec<usize>,
    },
    /// `|X - centre| <= radius`.
    Sphere {
        /// Centre \[m\].
        centre: [f64; 3],
        /// Radius \[m\].
        radius: f64,
    },
    /// An axis-aligned ellipsoid.
    Ellipsoid {
        /// Centre \[m\].
        centre: [f64; 3],
        /// Semi-axes along x, y, z \[m\].
        semi_axes: [f64; 3],
    },
    /// An axis-aligned box `min <= X <= max`.
    Box {
        /// Lower corner \[m\].
        min: [f64; 3],
        /// Upper corner \[m\].
        max: [f64; 3],
    },
    /// `(X - point) . normal >= 0`.
    HalfSpace {
        /// A point of the plane \[m\].
        point: [f64; 3],
        /// Normal, pointing into the selected side.
        normal: [f64; 3],
    },
    /// The points within `depth` of the face sets (distance to the closest face point).
    SkinLayer {
        /// Face set names.
        faces: Vec<String>,
        /// Thickness \[m\].
        depth: f64,
    },
    /// A NIfTI-1 label volume (a segmentation); each listed label gets its material.
    Nifti {
        /// The `.nii` file, relative to the scene file's directory.
        file: PathBuf,
        /// Label to material.
        labels: Vec<LabelMaterial>,
        /// Labels that select nothing (e.g. `[0]`). Default none.
        #[serde(default)]
        background: Vec<i64>,
    },
}

/// One `[[regions]]` entry.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RegionEntry {
    /// Name used in errors, the VTU and `summary.json`.
    pub name: String,
    /// The material it assigns (required except for `select = "nifti"`, whose labels name theirs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<String>,
    /// The selector.
    #[serde(flatten)]
    pub select: RegionSelector,
    /// How the displacement crosses the region's boundary: C1 (default) or C0 with derivative
    /// versions (`select = "elements"` only; [`MaterialInterface`]).
    #[serde(default)]
    pub interface: MaterialInterface,
}

/// How a tricubic Hermite displacement crosses the boundary of a `select = "elements"` region
/// (`interface = "..."`; trilinear meshes are C0 everywhere and ignore it).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MaterialInterface {
    /// The mesh's own C1 continuity: the strain cannot jump at the interface (first-order
    /// convergence at a material interface, `docs/regions.md`).
    #[default]
    C1,
    /// Derivative versions at the region's boundary nodes (`Mesh::with_interface_versions`): the
    /// derivatives across the interface are per side, the displacement is C0 there and the
    /// strain may jump, as a material interface needs (the two-material bar is then exact).
    /// Nodes on an edge or corner of the region stay C1.
    C0,
}

/// The fields of a `[[materials]]` entry besides the law's own.
pub const MATERIAL_ENTRY_FIELDS: [&str; 5] = [
    "name",
    "incompressibility",
    "tissue",
    "attenuation",
    "copies",
];
/// The fields of a `[[regions]]` entry besides the selector's own.
pub const REGION_ENTRY_FIELDS: [&str; 4] = ["name", "material", "select", "interface"];

/// What is wrong with the scene's materials or regions.
#[derive(Debug, Clone, thiserror::Error)]
pub enum RegionIssue {
    /// A region (or a label) names a material no `[[materials]]` entry defines.
    #[error("unknown material `{material}` (have: {})", known.join(", "))]
    UnknownMaterial {
        /// The region.
        region: String,
        /// The unknown name.
        material: String,
        /// The names defined (with `default`).
        known: Vec<String>,
    },
    /// Two `[[materials]]` with the same name, or one named `default`.
    #[error("material `{name}` defined twice (or the reserved name `default`)")]
    DuplicateMaterial {
        /// The name.
        name: String,
    },
    /// A selector region without `material`, or a `nifti` region with one.
    #[error("region `{region}`: {reason}")]
    MaterialField {
        /// The region.
        region: String,
        /// What is expected.
        reason: &'static str,
    },
    /// An attenuation that is negative or not finite \[1/m\].
    #[error("material `{material}`: attenuation {value} must be finite and >= 0 [1/m]")]
    InvalidAttenuation {
        /// The material.
        material: String,
        /// The value.
        value: f64,
    },
    /// A law or incompressibility parameter out of range.
    #[error("material `{material}`: {source}")]
    InvalidMaterial {
        /// The material.
        material: String,
        /// The mechanics error.
        source: MechanicsError,
    },
    /// A region selecting nothing, an unknown label, a label volume not covering the mesh,
    /// overlapping label maps, an unreadable file, an invalid selector.
    #[error(transparent)]
    Region(#[from] RegionError),
    /// `interface = "c0"` on a region that does not select elements (its boundary does not
    /// follow element faces, so there is no interface node to version).
    #[error(
        "region `{region}`: interface = \"c0\" needs select = \"elements\" (a boundary on element faces)"
    )]
    InterfaceNeedsElements {
        /// The region.
        region: String,
    },
    /// An element index of a `select = "elements"` region out of range.
    #[error("region `{region}`: element {element} is not in the mesh ({elements} elements)")]
    ElementOutOfRange {
        /// The region.
        region: String,
        /// The index.
        element: usize,
        /// Elements of the mesh.
        elements: usize,
    },
}

/// A [`RegionIssue`] located in the scene file.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{}{}: {field}: {issue}", file.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct RegionSceneError {
    /// The scene file.
    pub file: PathBuf,
    /// 1-based line, when known.
    pub line: Option<usize>,
    /// Table and field, e.g. ``[[regions]] #2 `tumour` radius``.
    pub field: String,
    /// What is wrong.
    #[source]
    pub issue: RegionIssue,
}

impl From<RegionSceneError> for crate::SceneError {
    fn from(e: RegionSceneError) -> Self {
        crate::SceneError {
            message: format!("{}: {}", e.field, e.issue),
            file: e.file,
            line: e.line,
        }
    }
}

impl RegionSelector {
    /// The key of the table that a selector error is about.
    fn key(&self) -> &'static str {
        match self {
            RegionSelector::Elements { .. } => "elements",
            RegionSelector::Sphere { .. } => "radius",
            RegionSelector::Ellipsoid { .. } => "semi_axes",
            RegionSelector::Box { .. } => "max",
            RegionSelector::HalfSpace { .. } => "normal",
            RegionSelector::SkinLayer { .. } => "depth",
            RegionSelector::Nifti { .. } => "file",
        }
    }

    /// The mechanics region kind (reading a NIfTI file relative to `dir`).
    fn kind(&self, material: Option<&str>, dir: &Path) -> Result<RegionKind, RegionError> {
        let select = |selector: Selector| RegionKind::Select {
            selector,
            material: material.unwrap_or(DEFAULT_MATERIAL).to_string(),
        };
        let within = |shape: Shape| select(Selector::Within(shape));
        Ok(match self {
            RegionSelector::Elements { elements } => select(Selector::Elements {
                elements: elements.clone(),
            }),
            RegionSelector::Sphere { centre, radius } => within(Shape::Sphere {
                centre: *centre,
                radius: *radius,
            }),
            RegionSelector::Ellipsoid { centre, semi_axes } => within(Shape::Ellipsoid {
                centre: *centre,
                semi_axes: *semi_axes,
            }),
            RegionSelector::Box { min, max } => within(Shape::Box {
                min: *min,
                max: *max,
            }),
            RegionSelector::HalfSpace { point, normal } => within(Shape::HalfSpace {
                point: *point,
                normal: *normal,
            }),
            RegionSelector::SkinLayer { faces, depth } => select(Selector::SkinLayer {
                faces: faces.clone(),
                depth: *depth,
            }),
            RegionSelector::Nifti {
                file,
                labels,
                background,
            } => RegionKind::Labels {
                volume: Arc::new(LabelVolume::read_nifti(dir.join(file))?),
                labels: labels
                    .iter()
                    .map(|l| (l.label, l.material.clone()))
                    .collect(),
                background: background.clone(),
            },
        })
    }

    /// The material names the selector's labels refer to.
    fn label_materials(&self) -> Vec<&str> {
        match self {
            RegionSelector::Nifti { labels, .. } => {
                labels.iter().map(|l| l.material.as_str()).collect()
            }
            _ => Vec::new(),
        }
    }
}

/// Where an issue belongs in the scene: `[[materials]]` or `[[regions]]` element and key.
struct Locator<'a> {
    text: &'a str,
    path: &'a Path,
}

impl Locator<'_> {
    fn at(
        &self,
        section: &str,
        index: usize,
        name: &str,
        key: &str,
        issue: RegionIssue,
    ) -> RegionSceneError {
        RegionSceneError {
            file: self.path.to_path_buf(),
            line: key_line(self.text, section, Some(index), key)
                .or_else(|| key_line(self.text, section, Some(index), "name")),
            field: format!("[[{section}]] #{} `{name}` {key}", index + 1),
            issue,
        }
    }
}

/// The named materials of the scene, validated (names, attenuation, law parameters).
fn named_materials(
    materials: &[MaterialEntry],
    default: Incompressibility,
    loc: &Locator<'_>,
) -> Result<Vec<NamedMaterial>, RegionSceneError> {
    let mut out: Vec<NamedMaterial> = Vec::new();
    for (i, m) in materials.iter().enumerate() {
        let here = |key: &str, issue| loc.at("materials", i, &m.name, key, issue);
        if m.name == DEFAULT_MATERIAL || out.iter().any(|o| o.name == m.name) {
            let issue = RegionIssue::DuplicateMaterial {
                name: m.name.clone(),
            };
            return Err(here("name", issue));
        }
        if let Some(a) = m.attenuation
            && !(a.is_finite() && a >= 0.0)
        {
            let issue = RegionIssue::InvalidAttenuation {
                material: m.name.clone(),
                value: a,
            };
            return Err(here("attenuation", issue));
        }
        let incompressibility = m.incompressibility.unwrap_or(default);
        let invalid = |source: MechanicsError| RegionIssue::InvalidMaterial {
            material: m.name.clone(),
            source,
        };
        let law = m.law.build().map_err(|e| here("law", invalid(e.into())))?;
        incompressibility
            .penalty_for(law.shear_modulus())
            .map_err(|e| here("incompressibility", invalid(e)))?;
        out.push(NamedMaterial {
            name: m.name.clone(),
            law: m.law,
            incompressibility,
        });
    }
    Ok(out)
}

/// The mechanics regions of the scene, checking every material name.
fn regions_of(
    regions: &[RegionEntry],
    known: &[String],
    dir: &Path,
    loc: &Locator<'_>,
) -> Result<Vec<Region>, RegionSceneError> {
    let mut out = Vec::new();
    for (i, r) in regions.iter().enumerate() {
        let here = |key: &str, issue| loc.at("regions", i, &r.name, key, issue);
        let is_labels = matches!(r.select, RegionSelector::Nifti { .. });
        let reason = match (&r.material, is_labels) {
            (None, false) => Some("needs `material` (the material it assigns)"),
            (Some(_), true) => {
                Some("select = \"nifti\" takes the materials from `labels`, not `material`")
            }
            _ => None,
        };
        if let Some(reason) = reason {
            let issue = RegionIssue::MaterialField {
                region: r.name.clone(),
                reason,
            };
            return Err(here("material", issue));
        }
        let names = r
            .material
            .iter()
            .map(String::as_str)
            .chain(r.select.label_materials());
        for m in names {
            if !known.iter().any(|k| k == m) {
                let issue = RegionIssue::UnknownMaterial {
                    region: r.name.clone(),
                    material: m.to_string(),
                    known: known.to_vec(),
                };
                let key = if is_labels { "labels" } else { "material" };
                return Err(here(key, issue));
            }
        }
        let kind = r
            .select
            .kind(r.material.as_deref(), dir)
            .map_err(|e| here(r.select.key(), e.into()))?;
        out.push(Region {
            name: r.name.clone(),
            kind,
        });
    }
    Ok(out)
}

/// The region an error of [`Problem::with_regions`] names, if any.
fn region_named(e: &RegionError) -> Option<&str> {
    match e {
        RegionError::EmptyRegion { region }
        | RegionError::UnknownLabel { region, .. }
        | RegionError::DuplicateLabel { region, .. }
        | RegionError::NotCovered { region, .. }
        | RegionError::InvalidSelector { region, .. }
        | RegionError::Mesh { region, .. } => Some(region.split(':').next().unwrap_or(region)),
        RegionError::OverlappingLabelMaps { second, .. } => Some(second),
        RegionError::LabelFile { .. }
        | RegionError::LabelIo { .. }
        | RegionError::InLabelFile { .. } => None,
    }
}

impl crate::Scene {
    /// `mesh` with derivative versions at the boundaries of the `interface = "c0"` regions
    /// ([`MaterialInterface::C0`]); unchanged without such regions. The element classes are the
    /// last such region selecting each element (0: none).
    pub fn version_interfaces(
        &self,
        mesh: Mesh,
        text: &str,
        path: &Path,
    ) -> Result<Mesh, RegionSceneError> {
        let loc = Locator { text, path };
        let mut class = vec![0; mesh.n_elements()];
        let mut any = false;
        for (i, r) in self.regions.iter().enumerate() {
            if r.interface == MaterialInterface::C1 {
                continue;
            }
            let here = |key: &str, issue| loc.at("regions", i, &r.name, key, issue);
            let RegionSelector::Elements { elements } = &r.select else {
                let region = r.name.clone();
                return Err(here(
                    "interface",
                    RegionIssue::InterfaceNeedsElements { region },
                ));
            };
            for &e in elements {
                let Some(c) = class.get_mut(e) else {
                    let issue = RegionIssue::ElementOutOfRange {
                        region: r.name.clone(),
                        element: e,
                        elements: mesh.n_elements(),
                    };
                    return Err(here("elements", issue));
                };
                *c = i + 1;
            }
            any = true;
        }
        if !any {
            return Ok(mesh);
        }
        let (versioned, _) = mesh
            .with_interface_versions(&class)
            .expect("one class per element");
        Ok(versioned)
    }

    /// Build the scene's `[[materials]]` and `[[regions]]` into `problem`
    /// ([`Problem::with_regions`]); no regions: `problem` unchanged. NIfTI files are read
    /// relative to the directory of `path`; errors are typed ([`RegionIssue`]) and located in
    /// `text`.
    pub fn apply_regions(
        &self,
        problem: Problem,
        text: &str,
        path: &Path,
    ) -> Result<Problem, RegionSceneError> {
        if self.regions.is_empty() && self.materials.is_empty() {
            return Ok(problem);
        }
        let loc = Locator { text, path };
        let materials = named_materials(&self.materials, self.incompressibility, &loc)?;
        let mut known = vec![DEFAULT_MATERIAL.to_string()];
        known.extend(materials.iter().map(|m| m.name.clone()));
        let dir = path.parent().unwrap_or(Path::new(""));
        let regions = regions_of(&self.regions, &known, dir, &loc)?;
        let spec = MaterialRegions { materials, regions };
        problem.with_regions(spec).map_err(|e| {
            let issue = match e {
                MechanicsError::Region(r) => RegionIssue::Region(r),
                other => RegionIssue::InvalidMaterial {
                    material: String::new(),
                    source: other,
                },
            };
            let index = match &issue {
                RegionIssue::Region(r) => {
                    region_named(r).and_then(|n| self.regions.iter().position(|x| x.name == n))
                }
                _ => None,
            };
            match index {
                Some(i) => loc.at(
                    "regions",
                    i,
                    &self.regions[i].name,
                    self.regions[i].select.key(),
                    issue,
                ),
                None => RegionSceneError {
                    file: path.to_path_buf(),
                    line: None,
                    field: "[[regions]]".into(),
                    issue,
                },
            }
        })
    }

    /// The X-ray attenuation of the scene's tissues over `problem` (built by
    /// [`Scene::apply_regions`]): the default tissue `default_tissue`, each material its
    /// `attenuation` or its class's coefficient. Homogeneous without regions.
    ///
    /// [`Scene::apply_regions`]: crate::Scene::apply_regions
    pub fn attenuation_map(
        &self,
        problem: &Problem,
    ) -> Result<AttenuationMap, mamma_tracking::TrackingError> {
        let default_mu = self.default_tissue.mu();
        let Some(tissues) = problem.tissues() else {
            return AttenuationMap::homogeneous(default_mu);
        };
        let regions = Arc::new(tissues.regions().clone());
        let mut table = vec![TissueAttenuation::new(default_mu)];
        for name in &tissues.names()[1..] {
            let m = self.materials.iter().find(|m| &m.name == name);
            let mu = m
                .and_then(|m| m.attenuation.or(m.tissue.map(TissueClass::mu)))
                .unwrap_or(default_mu);
            let copies = match m.map(|m| m.copies).unwrap_or_default() {
                MirrorCopies::All => CopyPolicy::AllCopies,
                MirrorCopies::ModelledPart => CopyPolicy::ModelledPartOnly,
                MirrorCopies::Copy(c) => CopyPolicy::Only(c),
            };
            table.push(TissueAttenuation { mu, copies });
        }
        // the rules' alias of the default material (one past the named ones)
        while table.len() < regions.n_tissues() {
            table.push(TissueAttenuation::new(default_mu));
        }
        AttenuationMap::new(regions, table)
    }
}

/// serde accepts any other field next to `mode = "mixed"` in a material's `incompressibility`
/// (as in `[incompressibility]`, see `scene::check_mixed_fields`); reject them here.
pub(crate) fn check_material_mixed_fields(
    text: &str,
    path: &Path,
) -> Result<(), crate::SceneError> {
    let Ok(table) = toml::from_str::<toml::Table>(text) else {
        return Ok(());
    };
    let Some(list) = table.get("materials").and_then(|v| v.as_array()) else {
        return Ok(());
    };
    for (i, m) in list.iter().enumerate() {
        let Some(t) = m.get("incompressibility").and_then(|v| v.as_table()) else {
            continue;
        };
        if t.get("mode").and_then(|m| m.as_str()) != Some("mixed") {
            continue;
        }
        if let Some(k) = t.keys().find(|k| k.as_str() != "mode") {
            return Err(crate::SceneError {
                file: path.to_path_buf(),
                line: key_line(text, "materials", Some(i), "incompressibility"),
                message: format!(
                    "[[materials]] #{} incompressibility: unknown field `{k}`: mode = \"mixed\" \
                     takes no other field",
                    i + 1
                ),
            });
        }
    }
    Ok(())
}
