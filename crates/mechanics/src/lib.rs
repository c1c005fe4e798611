//! Placeholder: this layer is not built yet (see the crate README).
