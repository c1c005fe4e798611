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
//! [`camera`]; the pipeline in [`picture`]; measured speed, tests and example pictures in
//! `docs/render.md`.
//!
//! ```
//! use mamma_hermite::{BoxSpec, ElementKind};
//! use mamma_render::{Body, BodyOptions, Camera, Colour, Marker, Picture, Visibility};
//! use nalgebra::Vector3;
//!
//! let mesh = BoxSpec::seed_block([2, 2, 2]) // 80 x 120 x 160 mm
//!     .build(ElementKind::Hermite)?;
//! let body = Body::new(&mesh, mesh.geometry(), &BodyOptions::default())?;
//! let centre = Vector3::new(0.04, 0.06, 0.08);
//! let picture = Picture::new(&body)
//!     .camera(Camera::new(Vector3::new(-1.0, -1.0, -1.0), Vector3::z()))
//!     .size(201, 151)
//!     .marker(Marker::sphere(centre, 0.005).visibility(Visibility::OnTop))
//!     .render()?;
//! // the fitted view puts the box's centre, and the marker, at the centre of the picture
//! assert_eq!(picture.projection.pixel_of(&centre, 201, 151), Some((100, 75)));
//! let [r, g, b] = picture.image.get_pixel(100, 75).0;
//! assert!(r > 150 && g < 60 && b < 60); // the red marker, shaded
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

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
