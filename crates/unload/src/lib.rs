//! # mamma-unload
//!
//! The unloaded reference state of a body imaged under load (issue 15).
