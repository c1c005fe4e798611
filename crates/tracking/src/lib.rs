//! # mamma-tracking
//!
//! The tracking layer of mamma: everything that works on a *configuration* of the body (a mesh and
//! a geometry field on it, reference or deformed) to follow material points between states and to
//! simulate and read X-ray images.
//!
//! - [`InverseMap`]: which element and element coordinates a point has (BVH over the exact element
//!   boxes, Newton on the element map), hence its material point; [`map_point`] /
//!   [`track_points`] carry material points into any configuration of the same mesh. Mirror planes
//!   ([`Mirror`]) extend a quarter or half model to the whole body.
//! - [`View::render`]: simulated mammograms (Beer-Lambert line integrals through the closed
//!   boundary triangulation, with inclusions defined in the reference configuration), saved as a
//!   16-bit PNG with a JSON sidecar ([`Mammogram::write_png`]).
//! - [`detect_roi`], [`CandidateSet::from_roi`], [`localise`]: back-project a region of interest
//!   of each view to the reference configuration and intersect the views' occupancy grids.
//! - [`ImagingModel::observe`], [`LesionDetector::detect`]: the image a reader sees (lesion
//!   contrast, blur, seeded noise; or a PNG and its sidecar, [`ObservedImage::read_png`]) and the
//!   lesion's region found in it from contrast alone.
//! - [`ConfidenceRegion`]: the intersection's volume, principal axes and extents (PCA), and where
//!   a known truth lies in those units; [`clinical_estimate`]: the clinical baseline
//!   (nipple-relative offsets scaled by the plate separation, no warping).
//! - [`SkinSurface`]: distances from a point cloud ([`read_point_cloud`]) to the deformed skin.
//! - [`synthetic`]: analytic deformations to test with until the mechanics layer has solved states.
//!
//! Units are SI (metres, 1/m). `docs/tracking.md` states the algorithms and conventions.
//!
//! ```
//! use mamma_hermite::{ElementKind, PhantomPart, PhantomSpec};
//! use mamma_tracking::{Configuration, InverseMap, Mirror, map_point, synthetic};
//! use nalgebra::Vector3;
//! let mesh = PhantomSpec::level(PhantomPart::Quarter, 1).build(ElementKind::Hermite).unwrap();
//! let a = synthetic::affine_compression(0, 0.625);
//! let x = mesh.affine_image(&a, &Vector3::zeros());
//! let reference = Configuration::reference(&mesh).with_mirrors(Mirror::quarter_phantom()).unwrap();
//! let deformed = Configuration::new(&mesh, &x).unwrap().with_mirrors(Mirror::quarter_phantom()).unwrap();
//! let map = InverseMap::new(reference).unwrap();
//! let p = Vector3::new(-0.01, 0.05, 0.02); // a material point in a mirrored copy
//! let q = map_point(&map, &deformed, &p).unwrap().unwrap();
//! assert!((q - a * p).norm() < 1e-12);
//! ```

pub mod attenuation;
pub mod baseline;
pub mod candidates;
pub mod compare;
pub mod confidence;
pub mod config;
pub mod detect;
pub mod error;
pub mod imaging;
pub mod inverse;
pub mod pointcloud;
mod poly;
pub mod roi;
pub mod surface;
pub mod synthetic;
pub mod xray;

pub use attenuation::{
    AttenuationMap, CopyPolicy, MU_CARCINOMA_20KEV, MU_FAT_20KEV, MU_GLANDULAR_20KEV,
    RegionClipping, SamplingBounds, TissueAttenuation,
};
pub use baseline::{BaselineView, clinical_estimate};
pub use candidates::{CandidateSet, Localisation, OccupancyGrid, localise};
pub use compare::{SkinSurface, SurfaceComparison, SurfaceProjection};
pub use confidence::{ConfidenceRegion, RegionPosition};
pub use config::{Configuration, Location, Mirror, mirrors_of};
pub use detect::{
    DetectionError, LesionDetection, LesionDetector, PLATEAU_LEVEL, Selection, inclusion_centre,
};
pub use error::{Result, TrackingError};
pub use imaging::{ImagingModel, Noise, ObservedImage, candidates_from_marked_png};
pub use inverse::{
    InverseMap, InverseMapOptions, SURFACE_SNAP_DISTANCE, TrackedPoint, map_point, map_points,
    track_points,
};
pub use pointcloud::{
    parse_csv, parse_ply, parse_ply_bytes, parse_stl_bytes, parse_xyz, read_csv, read_ply,
    read_point_cloud, read_stl, read_xyz,
};
pub use roi::{Roi, RoiChannel, detect_roi, detect_roi_contrast, detect_roi_with};
pub use surface::{BodySurface, Crossings, Line, Segment};
pub use xray::{
    Beam, DetectorSidecar, DetectorSpec, Inclusion, Mammogram, MammogramSidecar, RenderOptions,
    Shape, View,
};
