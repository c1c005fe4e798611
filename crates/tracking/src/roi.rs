//! Regions of interest on a detector, and their automatic detection on a simulated mammogram.

use crate::error::{Result, TrackingError};
use crate::xray::{DetectorSpec, Mammogram};
use serde::{Deserialize, Serialize};

/// A region of interest on the detector.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Roi {
    /// Pixels `min[0] <= i < max[0]`, `min[1] <= j < max[1]`.
    PixelRect {
        /// First column and row.
        min: [usize; 2],
        /// One past the last column and row.
        max: [usize; 2],
    },
    /// A rectangle in detector-plane coordinates \[m\] measured from the detector origin along
    /// `u` and `v` (a hand-drawn ROI "in mm" converted to SI); selects the pixels whose centre
    /// lies inside.
    DetectorRect {
        /// Lower corner `(s, t)` \[m\].
        min: [f64; 2],
        /// Upper corner `(s, t)` \[m\].
        max: [f64; 2],
    },
    /// A pixel mask of the detector's size, row-major (`j * width + i`).
    Mask {
        /// Width (pixels along u).
        width: usize,
        /// Height (pixels along v).
        height: usize,
        /// Selected pixels.
        mask: Vec<bool>,
    },
}

impl Roi {
    /// The selected pixels `(i, j)`, row-major order. Errors when the ROI does not fit the
    /// detector or selects nothing.
    pub fn pixels(&self, detector: &DetectorSpec) -> Result<Vec<[usize; 2]>> {
        let [nx, ny] = detector.extent;
        let out: Vec<[usize; 2]> = match self {
            Roi::PixelRect { min, max } => {
                if max[0] > nx || max[1] > ny {
                    return Err(TrackingError::Roi(format!(
                        "pixel rectangle {min:?}..{max:?} exceeds the detector ({nx} x {ny})"
                    )));
                }
                (min[1]..max[1])
                    .flat_map(|j| (min[0]..max[0]).map(move |i| [i, j]))
                    .collect()
            }
            Roi::DetectorRect { min, max } => {
                if !min.iter().chain(max).all(|v| v.is_finite()) {
                    return Err(TrackingError::Roi("rectangle is not finite".into()));
                }
                let p = detector.pixel_size;
                let mut v = Vec::new();
                for j in 0..ny {
                    let t = (j as f64 + 0.5) * p;
                    if t < min[1] || t > max[1] {
                        continue;
                    }
                    for i in 0..nx {
                        let s = (i as f64 + 0.5) * p;
                        if s >= min[0] && s <= max[0] {
                            v.push([i, j]);
                        }
                    }
                }
                v
            }
            Roi::Mask {
                width,
                height,
                mask,
            } => {
                if *width != nx || *height != ny || mask.len() != nx * ny {
                    return Err(TrackingError::Roi(format!(
                        "mask of {width} x {height} ({} entries) does not match the detector ({nx} x {ny})",
                        mask.len()
                    )));
                }
                (0..ny)
                    .flat_map(|j| (0..nx).map(move |i| [i, j]))
                    .filter(|&[i, j]| mask[j * nx + i])
                    .collect()
            }
        };
        if out.is_empty() {
            return Err(TrackingError::Roi("selects no pixel".into()));
        }
        Ok(out)
    }
}

/// Which image channel [`detect_roi_with`] thresholds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RoiChannel {
    /// Total inclusion path length \[m\] (exact segmentation, the simulation knows it).
    InclusionPath,
    /// Intensity drop caused by the inclusions `1 - exp(-(A - mu_t L_t))` (what a reader sees
    /// against the tissue-only image).
    IntensityDrop,
}

/// Pixels whose total inclusion path length exceeds `threshold` \[m\]: the automatic ROI of a
/// simulated mammogram. Errors if none does.
pub fn detect_roi(image: &Mammogram, threshold: f64) -> Result<Roi> {
    detect_roi_with(image, RoiChannel::InclusionPath, threshold)
}

/// Threshold a channel of the image (values strictly above `threshold`).
pub fn detect_roi_with(image: &Mammogram, channel: RoiChannel, threshold: f64) -> Result<Roi> {
    if !threshold.is_finite() {
        return Err(TrackingError::InvalidParameter {
            name: "threshold",
            value: threshold,
            reason: "must be finite",
        });
    }
    let values = match channel {
        RoiChannel::InclusionPath => image.total_inclusion_path(),
        RoiChannel::IntensityDrop => image.intensity_drop(),
    };
    mask_above(
        image,
        &values,
        threshold,
        &format!("the {channel:?} channel"),
    )
}

/// Pixels whose attenuation exceeds that of `baseline` (the same view rendered without the
/// feature, e.g. with the tumour's tissue attenuating as its surroundings) by more than
/// `threshold` (dimensionless line integral): the ROI a feature makes by its contrast alone.
pub fn detect_roi_contrast(image: &Mammogram, baseline: &Mammogram, threshold: f64) -> Result<Roi> {
    if image.detector != baseline.detector {
        return Err(TrackingError::Roi(
            "image and baseline were rendered on different detectors".into(),
        ));
    }
    if !threshold.is_finite() {
        return Err(TrackingError::InvalidParameter {
            name: "threshold",
            value: threshold,
            reason: "must be finite",
        });
    }
    let values: Vec<f64> = image
        .attenuation
        .iter()
        .zip(&baseline.attenuation)
        .map(|(a, b)| a - b)
        .collect();
    mask_above(
        image,
        &values,
        threshold,
        "the contrast against the baseline",
    )
}

fn mask_above(image: &Mammogram, values: &[f64], threshold: f64, what: &str) -> Result<Roi> {
    let mask: Vec<bool> = values.iter().map(|&v| v > threshold).collect();
    if !mask.iter().any(|&m| m) {
        return Err(TrackingError::Roi(format!(
            "no pixel above the threshold {threshold:e} in {what}"
        )));
    }
    Ok(Roi::Mask {
        width: image.width(),
        height: image.height(),
        mask,
    })
}
