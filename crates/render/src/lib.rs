//! # mamma-render
//!
//! CPU rendering of body states (in progress: see the following commits).
