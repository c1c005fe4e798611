//! Fields of a solved state sampled at the body's surface vertices, for colour maps.

use crate::body::Body;
use crate::colour::{ColourMap, ColourScale};
use mamma_mechanics::{Problem, State};

/// A scalar of a solved state to colour the skin with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Quantity {
    /// `|u| = |x - X|` \[m\] (shown in mm).
    DisplacementMagnitude,
    /// `J = det F` (1 = volume kept).
    VolumeRatio,
    /// Hydrostatic pressure \[Pa\], positive in compression (`PointValues::pressure`).
    Pressure,
}

impl Quantity {
    /// The default colour scale: label with unit, display factor and map (diverging for `J`).
    pub fn scale(self) -> ColourScale {
        match self {
            Quantity::DisplacementMagnitude => ColourScale::new("|u| [mm]").display_scale(1e3),
            Quantity::VolumeRatio => ColourScale::new("J").map(ColourMap::RedBlue),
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
