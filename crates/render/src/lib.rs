//! # mamma-render
//!
//! Pictures of body states on the CPU: the deformed skin of a Hermite or trilinear mesh
//! (boundary faces tessellated, curved), an orthographic camera, a z-buffer, Lambert + ambient
//! shading, element edges, mirror copies of a part model, translucent plates, point clouds as
//! dots (coloured by a value such as their distance to the skin), marked material points
//! (tumours) as spheres, colour maps of a field with a labelled colour bar, and arrows (gravity).
//! It takes data in memory (a mesh and a geometry field, points, plates) and returns an
//! [`image::RgbImage`]; reading scene or state files is the caller's business.
//!
//! The pixel convention (pixel `(i, j)` covers `[i, i + 1) x [j, j + 1)`, rows top to bottom,
//! centres at `+1/2`, the top-left rule on edges) and the projection formulas are in
//! [`camera`]; the pipeline in [`picture`].

pub mod body;
pub mod camera;
pub mod colour;
pub mod error;
pub mod field;
pub mod overlay;
pub mod picture;
mod raster;
pub mod text;

pub use body::{Body, BodyOptions};
pub use camera::{Camera, Projection};
pub use colour::{Colour, ColourMap, ColourScale};
pub use error::{RenderError, Result};
pub use field::Quantity;
pub use overlay::{Arrow, DotColour, Marker, PlateQuad, PointCloud, Visibility};
pub use picture::{ColourBarLayout, LineStyle, Picture, Rendered, Style};
