//! Fields of a solved state sampled at the body's surface vertices, for colour maps.

use crate::body::Body;
use crate::colour::{ColourMap, ColourScale};
use mamma_mechanics::{Problem, State};
use serde::{Deserialize, Serialize};

/// A scalar of a solved state to colour the skin with. Names (serde, [`std::str::FromStr`]):
/// `displacement`, `j`, `pressure`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum Quantity {
    /// `|u| = |x - X|` \[m\] (shown in mm).
    #[serde(rename = "displacement")]
    DisplacementMagnitude,
    /// `J = det F` (1 = volume kept).
    #[serde(rename = "j")]
    VolumeRatio,
    /// Hydrostatic pressure \[Pa\], positive in compression (`PointValues::pressure`).
    Pressure,
}

impl Quantity {
    /// Every quantity.
    pub const ALL: [Quantity; 3] = [
        Quantity::DisplacementMagnitude,
        Quantity::VolumeRatio,
        Quantity::Pressure,
    ];

    /// The quantity's name.
    pub fn name(self) -> &'static str {
        match self {
            Quantity::DisplacementMagnitude => "displacement",
            Quantity::VolumeRatio => "j",
            Quantity::Pressure => "pressure",
        }
    }

    /// The default colour scale: label with unit, display factor and map (diverging and centred
    /// on 1 for `J`).
    pub fn scale(self) -> ColourScale {
        match self {
            Quantity::DisplacementMagnitude => ColourScale::new("|u| [mm]").display_scale(1e3),
            Quantity::VolumeRatio => ColourScale::new("J")
                .map(ColourMap::RedBlue)
                .centred_on(1.0),
            Quantity::Pressure => ColourScale::new("p [Pa]").map(ColourMap::Plasma),
        }
    }

    /// The quantity at every surface vertex of `body` (built from the same `problem`'s mesh and
    /// `state`). Where the state cannot be evaluated (a degenerate or inverted point) the value
    /// is NaN, drawn in [`crate::Colour::NO_DATA`].
    pub fn sample(self, problem: &Problem, state: &State, body: &Body) -> Vec<f64> {
        body.sample(|sp| match self {
            Quantity::DisplacementMagnitude => (state.deformed_point(problem, sp.element, sp.xi)
                - problem.mesh.point(sp.element, sp.xi))
            .norm(),
            Quantity::VolumeRatio => state
                .evaluate(problem, sp.element, sp.xi)
                .map_or(f64::NAN, |v| v.j),
            Quantity::Pressure => state
                .evaluate(problem, sp.element, sp.xi)
                .map_or(f64::NAN, |v| v.pressure),
        })
    }
}

impl std::str::FromStr for Quantity {
    type Err = crate::RenderError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        crate::error::by_name("quantity", &Self::ALL, Quantity::name, s)
    }
}
