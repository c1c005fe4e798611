//! # mamma-hermite
//!
//! The lowest layer of mamma: interpolation bases, quadrature, hexahedral meshes with tricubic
//! Hermite (C1) or trilinear Lagrange (C0) elements, exact refinement, and the generators of the
//! benchmark geometries (boxes and the half-ellipsoid breast phantom).
//!
//! What it does not do: mechanics (no stresses, no assembly), contact, or file formats beyond
//! serde of its own types. Units are whatever the caller uses; mamma uses SI (metres).
//!
//! ```
//! use mamma_hermite::{ElementKind, PhantomPart, PhantomSpec, VolumeQuadrature};
//! let mesh = PhantomSpec::level(PhantomPart::Quarter, 1).build(ElementKind::Hermite).unwrap();
//! let q = VolumeQuadrature::gauss(4).unwrap();
//! let v = mesh.volume(&q);
//! let exact = PhantomSpec::default().exact_volume();
//! assert!((v - exact).abs() / exact < 1e-2);
//! ```

pub mod basis;
pub mod blocks;
pub mod build;
pub mod cmiss;
pub mod dual;
pub mod error;
pub mod faces;
pub mod fit;
mod follow;
pub mod generate;
pub mod gmsh;
pub mod labels;
pub mod mesh;
pub mod meshfile;
pub mod project;
pub mod quadrature;
pub mod refine;
pub mod region;
mod scale;
pub mod shapes;
mod sparse;
pub mod tessellate;
pub mod topology;
pub mod versions;

pub use basis::{
    Basis1d, CubicHermite, ElementBasis, LinearLagrange, MAX_FUNCTIONS, TensorBasis,
    TricubicHermite, TrilinearLagrange,
};
pub use blocks::{Block, BlockMap, mesh_blocks};
pub use cmiss::{cmiss_from_text, cmiss_text, read_cmiss, write_cmiss};
pub use dual::Dual8;
pub use error::{FileAction, FitError, MeshError};
pub use fit::{
    FitIteration, FitReport, FitSettings, FitStop, FittedMesh, Outliers, PlaneConstraint, Planes,
    Smoothing, SmoothingReference, SurfaceFit,
};
pub use generate::{
    AxisGrading, BoxSpec, DEFAULT_CORE, GradingEnd, MAX_ELEMENTS, MeshSpec, PhantomGeometry,
    PhantomPart, PhantomSpec, mapped_block_mesh,
};
pub use gmsh::{gmsh_from_text, read_gmsh};
pub use labels::LabelVolume;
pub use mesh::{
    BoundaryFace, DofInfo, ElementKind, InteriorFace, JacobianReport, Mesh, jacobian_from,
};
pub use meshfile::{
    LengthUnit, MESH_FORMAT, MESH_FORMAT_VERSION, mesh_from_json, mesh_to_json, read_mesh_file,
    write_mesh_file,
};
pub use project::{FaceJet, FaceProjection, FaceProjector, ProjectionSettings, face_jet};
pub use quadrature::{FaceQuadrature, GaussLegendre, VolumeQuadrature};
pub use region::{
    MAX_TISSUES, PointTissues, RegionError, RegionRule, Regions, Rule, RuleBound, RuleExtent,
    Selector, SkinLayer,
};
pub use shapes::{
    AnalyticSurface, Ellipsoid, PtoticBreast, SampleSettings, SampledCloud, sample_surface,
};
pub use tessellate::{SurfacePoint, Triangulation};
pub use topology::LocalFace;
pub use versions::InterfaceVersions;
