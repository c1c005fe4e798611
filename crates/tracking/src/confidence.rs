//! The intersection of the candidate sets as a confidence region: its volume, principal axes and
//! extents (a PCA of the voxels), and where a known truth lies in those units.
//!
//! For the voxels `c_k` (centres) of an occupancy grid with voxel size `s`:
//!
//! - centroid `m = mean(c_k)`;
//! - covariance `C = mean((c_k - m)(c_k - m)^T) + s^2 / 12 I` (the second term is the variance of a
//!   point uniform in one voxel, so a box of `n` voxels along an axis has the variance
//!   `(n s)^2 / 12` of the continuous box exactly);
//! - principal axes `e_i` = eigenvectors of `C`, sorted by decreasing eigenvalue, standard
//!   deviations `sigma_i = sqrt(lambda_i)`;
//! - principal extents `L_i = max_k e_i . c_k - min_k e_i . c_k + s` (the region's length along
//!   each axis, voxels counted whole);
//! - a point `p` relative to the region: `z_i = e_i . (p - m) / (L_i / 2)` (the distance in units of
//!   the half-extents: `max |z_i| <= 1` inside the principal box) and the Mahalanobis distance
//!   `sqrt(sum (e_i . (p - m) / sigma_i)^2)` (a uniform ellipsoid has its boundary at `sqrt(5)`).

use crate::candidates::OccupancyGrid;
use crate::error::{Result, TrackingError};
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use serde::{Deserialize, Serialize};

/// A confidence region: the PCA of an occupancy grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConfidenceRegion {
    /// Volume `n s^3` \[m^3\].
    pub volume: f64,
    /// Mean of the voxel centres \[m\].
    pub centroid: Vector3<f64>,
    /// Principal axes (unit), by decreasing standard deviation.
    pub axes: [Vector3<f64>; 3],
    /// Standard deviations along the axes \[m\].
    pub sigma: [f64; 3],
    /// Lengths along the axes \[m\].
    pub extent: [f64; 3],
}

/// Where a point lies relative to a confidence region.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RegionPosition {
    /// `|p - centroid|` \[m\].
    pub distance: f64,
    /// `e_i . (p - m) / (L_i / 2)`: the offset in units of the half-extents.
    pub in_extents: [f64; 3],
    /// `max |in_extents|` (at most 1 inside the principal box).
    pub box_norm: f64,
    /// Mahalanobis distance.
    pub mahalanobis: f64,
    /// Whether the point's voxel belongs to the region.
    pub inside: bool,
}

impl ConfidenceRegion {
    /// The PCA of a non-empty grid. Errors (`Localisation`) for an empty one.
    pub fn from_grid(grid: &OccupancyGrid) -> Result<Self> {
        if grid.is_empty() {
            return Err(TrackingError::Localisation(
                "an empty region has no confidence region".into(),
            ));
        }
        let s = grid.voxel_size();
        let n = grid.len() as f64;
        let centres: Vec<Vector3<f64>> = grid.cells().iter().map(|c| grid.cell_centre(c)).collect();
        let centroid = centres.iter().sum::<Vector3<f64>>() / n;
        let mut cov = Matrix3::identity() * (s * s / 12.0);
        for c in &centres {
            let d = c - centroid;
            cov += d * d.transpose() / n;
        }
        let eig = SymmetricEigen::new(cov);
        let mut order = [0usize, 1, 2];
        order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
        let axes = order.map(|i| eig.eigenvectors.column(i).into_owned());
        let sigma = order.map(|i| eig.eigenvalues[i].max(0.0).sqrt());
        let extent = axes.map(|e| {
            let (lo, hi) =
                centres
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), c| {
                        let w = e.dot(c);
                        (lo.min(w), hi.max(w))
                    });
            hi - lo + s
        });
        Ok(Self {
            volume: grid.volume(),
            centroid,
            axes,
            sigma,
            extent,
        })
    }

    /// Where `p` lies relative to the region (`grid` = the region's grid, for `inside`).
    pub fn position(&self, grid: &OccupancyGrid, p: &Vector3<f64>) -> RegionPosition {
        let d = p - self.centroid;
        let in_extents = [0, 1, 2].map(|i| self.axes[i].dot(&d) / (0.5 * self.extent[i]));
        let mahalanobis = (0..3)
            .map(|i| (self.axes[i].dot(&d) / self.sigma[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        RegionPosition {
            distance: d.norm(),
            in_extents,
            box_norm: in_extents.iter().fold(0.0, |m, z| m.max(z.abs())),
            mahalanobis,
            inside: grid.contains(p),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid_of(points: impl Iterator<Item = Vector3<f64>>, s: f64) -> OccupancyGrid {
        OccupancyGrid::from_points(&points.collect::<Vec<_>>(), s).unwrap()
    }

    #[test]
    fn a_box_of_voxels_has_the_continuous_box_moments() {
        let s = 0.5e-3;
        let (nx, ny, nz) = (12usize, 6usize, 3usize);
        let pts = (0..nx * ny * nz).map(|k| {
            let (i, j, l) = (k % nx, (k / nx) % ny, k / (nx * ny));
            Vector3::new(i as f64 + 0.5, j as f64 + 0.5, l as f64 + 0.5) * s
        });
        let g = grid_of(pts, s);
        let r = ConfidenceRegion::from_grid(&g).unwrap();
        let lengths = [nx, ny, nz].map(|n| n as f64 * s);
        for i in 0..3 {
            assert!((r.axes[i][i].abs() - 1.0).abs() < 1e-12, "{:?}", r.axes);
            assert!((r.extent[i] - lengths[i]).abs() < 1e-15);
            assert!((r.sigma[i] - lengths[i] / 12f64.sqrt()).abs() < 1e-15);
        }
        assert!((r.volume - lengths.iter().product::<f64>()).abs() < 1e-20);
        // the corner of the box: one half-extent along every axis
        let corner = Vector3::new(lengths[0], lengths[1], lengths[2]);
        let p = r.position(&g, &(corner * (1.0 - 1e-9)));
        assert!((p.box_norm - 1.0).abs() < 1e-6, "{p:?}");
        assert!(p.inside);
        assert!(!r.position(&g, &(corner * 1.01)).inside);
    }

    #[test]
    fn a_rotated_bar_has_its_long_axis_first() {
        let s = 1e-3;
        let e = Vector3::new(1.0, 1.0, 0.0).normalize();
        let pts = (0..400).map(|k| e * (k as f64 * 0.1 * s) + Vector3::repeat(0.5 * s));
        let r = ConfidenceRegion::from_grid(&grid_of(pts, s)).unwrap();
        assert!(r.axes[0].dot(&e).abs() > 0.999, "{:?}", r.axes[0]);
        assert!(r.extent[0] > 10.0 * r.extent[2]);
    }

    #[test]
    fn an_empty_grid_is_an_error() {
        let g = grid_of(std::iter::empty(), 1e-3);
        assert!(matches!(
            ConfidenceRegion::from_grid(&g),
            Err(TrackingError::Localisation(_))
        ));
    }
}
