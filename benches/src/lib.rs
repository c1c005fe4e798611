//! Shared fixtures of mamma's criterion benchmarks (the benchmarks themselves live in
//! `benches/benches/*.rs`; run them with `cargo bench -p mamma-benches`).
//!
//! Everything here is plain data so that it does not depend on criterion (a dev-dependency):
//! the common measurement settings, and representative inputs for the per-point kernels. See
//! `docs/performance.md` for the measured figures.

use nalgebra::Matrix3;
use std::time::Duration;

/// Measurement time per benchmark: short, so that `cargo bench` on the whole set stays within a
/// few minutes on the 2-core development machines. Criterion reports medians over the samples.
pub const MEASUREMENT_TIME: Duration = Duration::from_secs(2);

/// Warm-up time per benchmark.
pub const WARM_UP_TIME: Duration = Duration::from_millis(500);

/// Samples per benchmark.
pub const SAMPLE_SIZE: usize = 30;

/// A reference point inside the element, away from nodes and faces (no special values).
pub const XI: [f64; 3] = [0.31, 0.57, 0.83];

/// A deformation gradient typical of a Gauss point of a mammographic compression: 37.5 %
/// compression along `z` (stretch 0.625), the incompressible lateral expansion
/// `1 / sqrt(0.625)` in `x` and `y`, some shear (0.08 `xz`, 0.05 `yz`, 0.03 `xy`) and a volume
/// change of 0.2 % (a nearly incompressible penalty state).
pub fn compression_gradient() -> Matrix3<f64> {
    let lat = 1.0 / 0.625f64.sqrt();
    let f = Matrix3::new(lat, 0.03, 0.08, 0.0, lat, 0.05, 0.0, 0.0, 0.625);
    let s = (1.002 / f.determinant()).cbrt();
    f * s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compression_gradient_is_as_documented() {
        let f = compression_gradient();
        assert!((f.determinant() - 1.002).abs() < 1e-12);
        assert!((f[(2, 2)] - 0.625).abs() < 1e-3);
    }
}
