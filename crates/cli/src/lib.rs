//! # mamma-cli
//!
//! The library half of the `mamma` command-line tool: the pieces of the CLI that are worth testing
//! on their own or reusing from other programs.
//!
//! * [`vtu`]: sampling of Hermite/Lagrange meshes into linear hexahedra and the VTK XML writers
//!   (`.vtu` unstructured grids, `.pvd` time series) for ParaView, meshio and vtkio.

pub mod vtu;
