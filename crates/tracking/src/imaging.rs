//! The image a reader sees: a simulated mammogram turned into an observed line-integral image with
//! a lesion contrast, detector blur and quantum or electronic noise (seeded), or a 16-bit PNG with
//! its JSON sidecar read back from disk.
//!
//! The observed image holds `A_obs = -ln(I_obs / I0)` per pixel (row-major, `j * width + i`), the
//! quantity the detector measures after flat-field correction:
//!
//! 1. `A = mu_t L_t + contrast * L_lesion` (the rendered `A` when `contrast` is `None`);
//! 2. `I = exp(-A)` blurred by a Gaussian of standard deviation `blur` \[m\] (separable, kernel
//!    truncated at 3 sigma, edge pixels replicated): the detector's point-spread function acts on
//!    the intensity;
//! 3. noise on the blurred image: `Gaussian { sigma }` adds `sigma N(0, 1)` to `A` (a
//!    dimensionless log-intensity noise); `Poisson { photons }` draws the counts
//!    `n ~ Poisson(photons * I)` and returns `A_obs = -ln(max(n, 1/2) / photons)` (the standard
//!    deviation of `A_obs` is about `1 / sqrt(photons * I)`).
//!
//! The random numbers come from a ChaCha8 generator seeded with `seed`, consumed in pixel order:
//! the same seed gives the same image on any machine and thread count.

use crate::candidates::CandidateSet;
use crate::config::Configuration;
use crate::error::{Result, TrackingError, positive};
use crate::roi::Roi;
use crate::xray::{DetectorSpec, Mammogram, MammogramSidecar, View};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal, Poisson};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Format tag of the sidecar [`ObservedImage::read_png`] accepts.
pub const SIDECAR_FORMAT: &str = "mamma-mammogram-1";

/// Noise added to the observed image.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Noise {
    /// No noise.
    #[default]
    None,
    /// Additive Gaussian noise on the line integral `A` (dimensionless standard deviation).
    Gaussian {
        /// Standard deviation of `A_obs - A`.
        sigma: f64,
    },
    /// Quantum (Poisson) noise: `photons` expected counts per pixel without the body.
    Poisson {
        /// Expected unattenuated counts per pixel.
        photons: f64,
    },
}

/// How a simulated mammogram becomes the image a reader sees.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ImagingModel {
    /// Excess attenuation of the lesion over the tissue `mu_lesion - mu_tissue` \[1/m\];
    /// `None` keeps the rendered inclusions' own `mu`. Default `None`.
    pub contrast: Option<f64>,
    /// Standard deviation of the Gaussian detector blur \[m\]; 0 = none. Default 0.
    pub blur: f64,
    /// The noise. Default none.
    pub noise: Noise,
    /// Seed of the noise generator. Default 0.
    pub seed: u64,
}

impl Default for ImagingModel {
    fn default() -> Self {
        Self {
            contrast: None,
            blur: 0.0,
            noise: Noise::None,
            seed: 0,
        }
    }
}

/// An observed line-integral image `A_obs = -ln(I_obs / I0)` on a detector.
#[derive(Clone, Debug, PartialEq)]
pub struct ObservedImage {
    /// The detector (pixel-to-world transform).
    pub detector: DetectorSpec,
    /// `A_obs` per pixel, row-major `j * width + i` (dimensionless).
    pub attenuation: Vec<f64>,
}

impl ObservedImage {
    /// Image width (pixels along `u`).
    pub fn width(&self) -> usize {
        self.detector.extent[0]
    }

    /// Image height (pixels along `v`).
    pub fn height(&self) -> usize {
        self.detector.extent[1]
    }

    /// Read a 16-bit grey PNG written by [`Mammogram::write_png`] and its JSON sidecar (same
    /// name, extension `.json`): the detector from the sidecar and
    /// `A = grey / 65535 * attenuation_scale`. Errors name the file: a missing or unreadable file
    /// (`Io`, `Image`), a malformed sidecar (`Json`), an unknown format tag or an image whose size
    /// differs from the sidecar's (`Parse`), an unusable detector (`Detector`).
    pub fn read_png(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let json = path.with_extension("json");
        let text = std::fs::read_to_string(&json).map_err(|source| TrackingError::Io {
            file: json.clone(),
            source,
        })?;
        let sidecar: MammogramSidecar =
            serde_json::from_str(&text).map_err(|source| TrackingError::Json {
                file: json.clone(),
                source,
            })?;
        let parse = |file: PathBuf, message: String| TrackingError::Parse {
            file,
            line: 0,
            message,
        };
        if sidecar.format != SIDECAR_FORMAT {
            return Err(parse(
                json,
                format!(
                    "format `{}` is not `{SIDECAR_FORMAT}`",
                    sidecar.format.escape_debug()
                ),
            ));
        }
        positive("attenuation_scale", sidecar.attenuation_scale)?;
        let detector = sidecar.detector.to_spec()?;
        let img = image::open(path)
            .map_err(|source| TrackingError::Image {
                file: path.to_path_buf(),
                source,
            })?
            .into_luma16();
        if [img.width() as usize, img.height() as usize] != detector.extent {
            return Err(parse(
                path.to_path_buf(),
                format!(
                    "image is {} x {} pixels, the sidecar says {} x {}",
                    img.width(),
                    img.height(),
                    detector.extent[0],
                    detector.extent[1]
                ),
            ));
        }
        let scale = sidecar.attenuation_scale / 65535.0;
        let attenuation = img.pixels().map(|p| p.0[0] as f64 * scale).collect();
        Ok(Self {
            detector,
            attenuation,
        })
    }
}

/// Back-project a pixel rectangle marked on a PNG written by [`Mammogram::write_png`] (what a
/// person marking an image gives: columns `min[0]..max[0]`, rows `min[1]..max[1]`, half-open):
/// the detector comes from the JSON sidecar next to the PNG, then
/// [`CandidateSet::from_roi`] with the given `spacing` \[m\]. `view` must be the configuration the
/// image was taken of. Errors: those of [`ObservedImage::read_png`], a rectangle outside the
/// image or empty (`Roi`).
pub fn candidates_from_marked_png(
    view: &View<'_>,
    reference: &Configuration<'_>,
    png: impl AsRef<Path>,
    min: [usize; 2],
    max: [usize; 2],
    spacing: f64,
) -> Result<CandidateSet> {
    let image = ObservedImage::read_png(png)?;
    let roi = Roi::PixelRect { min, max };
    CandidateSet::from_roi(view, reference, &image.detector, &roi, spacing)
}

impl crate::xray::DetectorSidecar {
    /// The detector this sidecar describes (validated).
    pub fn to_spec(&self) -> Result<DetectorSpec> {
        let d = DetectorSpec {
            normal: self.normal.into(),
            origin: self.origin.into(),
            u: self.u.into(),
            v: self.v.into(),
            pixel_size: self.pixel_size,
            extent: [self.width, self.height],
            beam: self.beam,
        };
        d.validate()?;
        Ok(d)
    }
}

impl ImagingModel {
    /// Check the parameters: finite, non-negative contrast, blur and noise level.
    pub fn validate(&self) -> Result<()> {
        let non_negative = |name: &'static str, value: f64| {
            if value.is_finite() && value >= 0.0 {
                Ok(())
            } else {
                Err(TrackingError::InvalidParameter {
                    name,
                    value,
                    reason: "must be finite and >= 0",
                })
            }
        };
        if let Some(c) = self.contrast {
            non_negative("contrast", c)?;
        }
        non_negative("blur", self.blur)?;
        match self.noise {
            Noise::None => Ok(()),
            Noise::Gaussian { sigma } => non_negative("noise sigma", sigma),
            Noise::Poisson { photons } => positive("photons", photons).map(|_| ()),
        }
    }

    /// The observed image of a simulated mammogram (steps 1-3 of the module documentation).
    pub fn observe(&self, image: &Mammogram) -> Result<ObservedImage> {
        self.validate()?;
        let a: Vec<f64> = match self.contrast {
            None => image.attenuation.clone(),
            Some(c) => {
                let lesion = image.total_inclusion_path();
                image
                    .tissue_path
                    .iter()
                    .zip(&lesion)
                    .map(|(lt, li)| image.tissue_mu * lt + c * li)
                    .collect()
            }
        };
        let [w, h] = image.detector.extent;
        let mut intensity: Vec<f64> = a.iter().map(|a| (-a).exp()).collect();
        let sigma_px = self.blur / image.detector.pixel_size;
        gaussian_filter(&mut intensity, w, h, sigma_px);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(self.seed);
        let attenuation = match self.noise {
            Noise::None => intensity.iter().map(|i| -i.ln()).collect(),
            Noise::Gaussian { sigma } => {
                // sigma is validated finite and >= 0
                let normal = Normal::new(0.0, sigma).map_err(|_| invalid_noise(sigma))?;
                intensity
                    .iter()
                    .map(|i| -i.ln() + normal.sample(&mut rng))
                    .collect()
            }
            Noise::Poisson { photons } => intensity
                .iter()
                .map(|i| {
                    let mean = photons * i;
                    let n = if mean > 0.0 {
                        Poisson::new(mean)
                            .map_err(|_| invalid_noise(mean))?
                            .sample(&mut rng)
                    } else {
                        0.0
                    };
                    Ok(-(n.max(0.5) / photons).ln())
                })
                .collect::<Result<_>>()?,
        };
        Ok(ObservedImage {
            detector: image.detector,
            attenuation,
        })
    }
}

fn invalid_noise(value: f64) -> TrackingError {
    TrackingError::InvalidParameter {
        name: "noise",
        value,
        reason: "rejected by the noise distribution",
    }
}

/// Separable Gaussian filter of standard deviation `sigma` pixels, in place; kernel truncated at
/// `3 sigma` (at least one pixel), normalised to sum 1, edge pixels replicated. `sigma < 1e-3`
/// leaves the image unchanged.
pub fn gaussian_filter(image: &mut [f64], width: usize, height: usize, sigma: f64) {
    if !(sigma >= 1e-3) || image.len() != width * height {
        return;
    }
    let r = (3.0 * sigma).ceil() as isize;
    let mut kernel: Vec<f64> = (-r..=r)
        .map(|k| (-0.5 * (k as f64 / sigma).powi(2)).exp())
        .collect();
    let sum: f64 = kernel.iter().sum();
    kernel.iter_mut().for_each(|k| *k /= sum);
    let mut tmp = vec![0.0; image.len()];
    let clamp = |v: isize, n: usize| v.clamp(0, n as isize - 1) as usize;
    for j in 0..height {
        for i in 0..width {
            tmp[j * width + i] = (-r..=r)
                .map(|k| kernel[(k + r) as usize] * image[j * width + clamp(i as isize + k, width)])
                .sum();
        }
    }
    for j in 0..height {
        for i in 0..width {
            image[j * width + i] = (-r..=r)
                .map(|k| kernel[(k + r) as usize] * tmp[clamp(j as isize + k, height) * width + i])
                .sum();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaussian_filter_keeps_constants_and_the_mass_of_an_interior_spike() {
        let (w, h) = (41, 33);
        let mut c = vec![2.5; w * h];
        gaussian_filter(&mut c, w, h, 2.0);
        assert!(c.iter().all(|v| (v - 2.5).abs() < 1e-14));
        let mut s = vec![0.0; w * h];
        s[16 * w + 20] = 1.0;
        gaussian_filter(&mut s, w, h, 2.0);
        let total: f64 = s.iter().sum();
        assert!((total - 1.0).abs() < 1e-14, "{total}");
        // the variance along a row is sigma^2 less what the truncation at 3 sigma removes (the
        // continuous truncated kernel keeps 0.973 sigma^2)
        let var: f64 = (0..w)
            .map(|i| {
                let col: f64 = (0..h).map(|j| s[j * w + i]).sum();
                col * (i as f64 - 20.0).powi(2)
            })
            .sum();
        assert!(var > 0.97 * 4.0 && var < 4.0, "{var}");
    }
}
