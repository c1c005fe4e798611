//! The names of the face sets the generators of [`crate::generate`] create, as constants: the
//! scene files, the contact and tracking layers and the workflows refer to them by these names.

/// Phantom: the outer surface of the breast (the faces on no coordinate plane).
pub const SKIN: &str = "skin";
/// Phantom: the faces on the chest-wall plane `y = 0`.
pub const CHEST_WALL: &str = "chest_wall";
/// Phantom (quarter): the faces on the symmetry plane `x = 0`.
pub const SYMMETRY_X: &str = "symmetry_x";
/// Phantom (quarter and half): the faces on the symmetry plane `z = 0`.
pub const SYMMETRY_Z: &str = "symmetry_z";
/// Box and mapped block: the six faces `u = 0`, `u = 1`, `v = 0`, `v = 1`, `w = 0`, `w = 1`
/// (`x_min`, `x_max`, `y_min`, `y_max`, `z_min`, `z_max`).
pub const BOX_FACES: [&str; 6] = ["x_min", "x_max", "y_min", "y_max", "z_min", "z_max"];
