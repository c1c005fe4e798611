//! The simulated X-ray set-up shared by the demo and the tools: named views, the detector fitted
//! to a state, the simulated tumour.

use crate::error::WorkflowError;
use crate::track::mirrored;
use mamma_hermite::Mesh;
use mamma_tracking::{Configuration, DetectorSpec, Inclusion, Shape, View};
use nalgebra::Vector3;

/// Margin of a fitted detector around the body's shadow on every side \[m\].
pub const DETECTOR_MARGIN: f64 = 0.005;

/// Linear attenuation coefficient of the simulated tumour \[1/m\]: 1.42 times the tissue's
/// default 60 /m (a 50 % glandular breast near 20 keV, `mamma_tracking::RenderOptions`), the value
/// of the tracking tests and docs/tracking.md.
pub const TUMOUR_ATTENUATION: f64 = 85.0;

/// Sub-quads per face edge of the deformed-surface triangulation a view casts its rays against.
pub const VIEW_SUBDIVISIONS: usize = 8;

/// A named beam direction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ViewKind {
    /// Mediolateral: the beam along x, detector columns along y.
    Ml,
    /// Cranio-caudal: the beam along z, detector columns along x.
    Cc,
    /// The beam along x (as `Ml`).
    X,
    /// The beam along y, detector columns along x.
    Y,
    /// The beam along z (as `Cc`).
    Z,
}

impl ViewKind {
    /// Beam direction and detector column axis.
    pub fn axes(self) -> (Vector3<f64>, Vector3<f64>) {
        match self {
            ViewKind::Ml | ViewKind::X => (Vector3::x(), Vector3::y()),
            ViewKind::Cc | ViewKind::Z => (Vector3::z(), Vector3::x()),
            ViewKind::Y => (Vector3::y(), Vector3::x()),
        }
    }

    /// The name on the command line (`ml`, `cc`, `x`, `y`, `z`).
    pub fn name(self) -> &'static str {
        match self {
            ViewKind::Ml => "ml",
            ViewKind::Cc => "cc",
            ViewKind::X => "x",
            ViewKind::Y => "y",
            ViewKind::Z => "z",
        }
    }
}

/// An unknown view name.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown view `{0}` (use ml, cc, x, y or z)")]
pub struct UnknownView(pub String);

impl std::str::FromStr for ViewKind {
    type Err = UnknownView;
    fn from_str(s: &str) -> Result<Self, UnknownView> {
        [
            ViewKind::Ml,
            ViewKind::Cc,
            ViewKind::X,
            ViewKind::Y,
            ViewKind::Z,
        ]
        .into_iter()
        .find(|v| v.name() == s)
        .ok_or_else(|| UnknownView(s.to_string()))
    }
}

/// A spherical tumour of `diameter` \[m\] at the material point `centre` \[m\].
pub fn tumour(centre: Vector3<f64>, diameter: f64) -> Inclusion {
    Inclusion {
        shape: Shape::Sphere {
            centre,
            radius: 0.5 * diameter,
        },
        mu: TUMOUR_ATTENUATION,
    }
}

/// A view of the deformed body `(mesh, x)` (mirror copies included) and its detector fitted with
/// `pixel` \[m\] and [`DETECTOR_MARGIN`].
pub struct StateView<'a> {
    /// The view (rays against the deformed surface).
    pub view: View<'a>,
    /// The detector.
    pub detector: DetectorSpec,
}

impl<'a> StateView<'a> {
    /// Set up the view `kind` of `(mesh, x)`.
    pub fn new(
        mesh: &'a Mesh,
        x: &'a [Vector3<f64>],
        kind: ViewKind,
        pixel: f64,
    ) -> Result<Self, WorkflowError> {
        let view = View::new(mirrored(Configuration::new(mesh, x)?)?, VIEW_SUBDIVISIONS)?;
        let (normal, u) = kind.axes();
        let detector = view.fit_detector(normal, u, pixel, DETECTOR_MARGIN)?;
        Ok(Self { view, detector })
    }
}
