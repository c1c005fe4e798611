//! The clinical baseline: where a reader puts the lesion without a model, from its position
//! relative to the nipple in each view and the plate separation alone (no warping).
//!
//! Construction (`docs/tracking.md`, "The clinical baseline"). View `k` has the compression axis
//! (= beam direction) `d_k`, the in-plane projector `P_k = I - d_k d_k^T`, the lesion's centre
//! `l_k` and the nipple `q_k` as seen on the detector (world points of the detector plane), the
//! plate separation `t_k` and the uncompressed breast's thickness `T_k` along `d_k`.
//!
//! 1. compression ratio `lambda_k = t_k / T_k`;
//! 2. the view is read as the homogeneous, isochoric, laterally isotropic stretch
//!    `F_k = lambda_k d_k d_k^T + lambda_k^(-1/2) P_k` of the uncompressed breast, fixed at the
//!    nipple: the lesion's in-plane offset from the nipple in the uncompressed breast is
//!    `R_k = lambda_k^(1/2) P_k (l_k - q_k)` (its offset along `d_k` is not seen);
//! 3. the offsets of all views are combined by least squares: `Y` minimises
//!    `sum_k |P_k Y - R_k|^2`, i.e. `(sum_k P_k) Y = sum_k R_k` (for CC and ML: `x` from CC, `z`
//!    from ML, `y` the mean of both); the estimate is `Q + Y` with `Q` the nipple of the
//!    uncompressed breast.
//!
//! The estimate is exact when every view is such a stretch (tested), whatever the axes, as long
//! as they are not all parallel (`sum_k P_k` singular: `Localisation` error).

use crate::error::{Result, TrackingError, finite_vec, positive};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// Smallest eigenvalue of `sum_k P_k` accepted (two views at 6 deg or more).
const MIN_VIEW_SPREAD: f64 = 0.01;

/// One view as a reader measures it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BaselineView {
    /// Compression axis = beam direction (normalised on use).
    pub axis: Vector3<f64>,
    /// The lesion's centre on the detector \[m\] (world point).
    pub lesion: Vector3<f64>,
    /// The nipple on the detector \[m\] (world point).
    pub nipple: Vector3<f64>,
    /// Plate separation \[m\].
    pub compressed_thickness: f64,
    /// Thickness of the uncompressed breast along the axis \[m\].
    pub uncompressed_thickness: f64,
}

impl BaselineView {
    /// The in-plane offset `R_k` of the lesion from the nipple in the uncompressed breast (step 2).
    pub fn offset(&self) -> Result<Vector3<f64>> {
        finite_vec("baseline axis", &self.axis)?;
        finite_vec("baseline lesion", &self.lesion)?;
        finite_vec("baseline nipple", &self.nipple)?;
        let t = positive("compressed thickness", self.compressed_thickness)?;
        let big_t = positive("uncompressed thickness", self.uncompressed_thickness)?;
        let d = self
            .axis
            .try_normalize(0.0)
            .ok_or(TrackingError::InvalidParameter {
                name: "baseline axis",
                value: 0.0,
                reason: "must be non-zero",
            })?;
        let r = self.lesion - self.nipple;
        Ok((r - d * d.dot(&r)) * (t / big_t).sqrt())
    }

    fn projector(&self) -> Matrix3<f64> {
        let d = self.axis.normalize();
        Matrix3::identity() - d * d.transpose()
    }
}

/// The clinical estimate of the lesion's position in the uncompressed breast (steps 1-3), with
/// `nipple` the nipple of the uncompressed breast \[m\].
pub fn clinical_estimate(nipple: &Vector3<f64>, views: &[BaselineView]) -> Result<Vector3<f64>> {
    finite_vec("baseline nipple", nipple)?;
    let mut a = Matrix3::zeros();
    let mut b = Vector3::zeros();
    for v in views {
        b += v.offset()?;
        a += v.projector();
    }
    let spread = a.symmetric_eigenvalues().min();
    if spread < MIN_VIEW_SPREAD {
        return Err(TrackingError::Localisation(format!(
            "the {} views are (nearly) parallel: the baseline sees no depth (smallest eigenvalue of sum P_k {spread:.2e})",
            views.len()
        )));
    }
    let y = a
        .cholesky()
        .ok_or_else(|| TrackingError::Localisation("sum P_k is not positive definite".into()))?
        .solve(&b);
    Ok(nipple + y)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The view of a homogeneous isochoric stretch along `d` fixed at `fixed`: where the lesion
    /// and the nipple project (parallel beam onto the plane `d . x = 0.3`).
    fn stretched_view(
        d: Vector3<f64>,
        lambda: f64,
        fixed: Vector3<f64>,
        nipple: Vector3<f64>,
        lesion: Vector3<f64>,
    ) -> BaselineView {
        let p = Matrix3::identity() - d * d.transpose();
        let f = d * d.transpose() * lambda + p / lambda.sqrt();
        let project = |x: Vector3<f64>| {
            let y = fixed + f * (x - fixed);
            y + d * (0.3 - d.dot(&y))
        };
        BaselineView {
            axis: d,
            lesion: project(lesion),
            nipple: project(nipple),
            compressed_thickness: 0.08 * lambda,
            uncompressed_thickness: 0.08,
        }
    }

    #[test]
    fn exact_for_homogeneous_stretches_of_any_non_parallel_views() {
        let nipple = Vector3::new(0.0, 0.12, 0.0);
        let lesion = Vector3::new(0.012, 0.06, 0.025);
        let fixed = Vector3::new(0.003, 0.0, -0.01);
        let mlo = Vector3::new(1.0, 0.0, 1.0).normalize();
        for (axes, lambdas) in [
            (vec![Vector3::z(), Vector3::x()], vec![0.625, 0.7]),
            (vec![Vector3::z(), mlo], vec![0.625, 0.55]),
            (vec![Vector3::z(), Vector3::x(), mlo], vec![0.6, 0.7, 0.8]),
        ] {
            let views: Vec<BaselineView> = axes
                .iter()
                .zip(&lambdas)
                .map(|(d, l)| stretched_view(*d, *l, fixed, nipple, lesion))
                .collect();
            let est = clinical_estimate(&nipple, &views).unwrap();
            assert!((est - lesion).norm() < 1e-14, "{est:?}");
        }
    }

    #[test]
    fn parallel_views_and_bad_input_are_errors() {
        let n = Vector3::new(0.0, 0.12, 0.0);
        let l = Vector3::new(0.01, 0.05, 0.02);
        let v = stretched_view(Vector3::z(), 0.6, Vector3::zeros(), n, l);
        let w = stretched_view(-Vector3::z(), 0.7, Vector3::zeros(), n, l);
        assert!(matches!(
            clinical_estimate(&n, &[v, w]),
            Err(TrackingError::Localisation(_))
        ));
        let bad = BaselineView {
            compressed_thickness: 0.0,
            ..v
        };
        assert!(matches!(
            clinical_estimate(&n, &[bad, v]),
            Err(TrackingError::InvalidParameter { .. })
        ));
    }
}
