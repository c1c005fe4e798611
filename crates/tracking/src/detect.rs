//! Lesion detection from contrast alone: the region of interest of a lesion found in an observed
//! mammogram ([`ObservedImage`]) without the renderer's tumour channel.
//!
//! [`LesionDetector::detect`], on the line-integral image `A_obs`:
//!
//! 1. smooth: Gaussian filter of standard deviation `smoothing` \[m\] (`S`);
//! 2. body: pixels with `S > body_level * q99(S)` (`q99` = 99th percentile);
//! 3. background: at each interior pixel, the value at the centre of the least-squares quadratic
//!    fitted to `S` over the annulus `background_inner <= |q - p| <= background_outer` \[m\]
//!    around it (the lesion inside the inner radius does not enter the fit). By the annulus'
//!    symmetry this is one linear filter, `B(p) = sum_q K(q) S(p + q)` with
//!    `K(q) = alpha + beta |q|^2` fixed by `sum K = 1`, `sum K q_x^2 = 0`: exact for every
//!    quadratic (and cubic) background, so the curved thickness profile of a compressed breast
//!    leaves only its fourth-order remainder. The *excess* is `T = S - B`; the inner radius must
//!    exceed the lesion's projected radius. The *interior* (where the annulus lies in the body) is
//!    the body eroded by the outer radius;
//! 4. threshold: `median(T) + max(threshold * sigma, min_excess)` over the interior, `sigma` =
//!    1.4826 x the median absolute deviation of `T` (robust: the lesion covers a few pixels);
//! 5. connected components of the interior pixels above the threshold (8-connected), those wider
//!    than the inner radius discarded (the background model cannot see them: the fit leaves a
//!    ridge along the kink of the thickness profile where the plate contact ends); the lesion
//!    is the component with the largest integrated excess `sum (T - median)`
//!    ([`Selection::MostContrasted`]), or the one whose centre is nearest to an expected pixel
//!    position ([`Selection::NearestTo`], within `max_distance` pixels);
//! 6. region of interest: the pixels 8-connected to the component's peak, within the inner
//!    radius of it, whose excess exceeds `roi_level` times the peak excess (the silhouette at half
//!    maximum by default); its centre is the excess-weighted mean of the pixel centres.
//!
//! Failures are typed ([`DetectionError`]): no body in the image, no component above the
//! threshold (with the best signal-to-noise ratio found), none near the expected position.

use crate::error::TrackingError;
use crate::imaging::{ObservedImage, gaussian_filter};
use crate::roi::Roi;
use crate::xray::Mammogram;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Body level that restricts the detection to the plateau of a plate-compressed breast (the
/// contact area, where the thickness is within 10 % of its maximum): beyond it the thickness
/// profile has a kink that the quadratic background cannot follow.
pub const PLATEAU_LEVEL: f64 = 0.9;

/// Scale from the median absolute deviation to the standard deviation of a normal distribution.
const MAD_TO_SIGMA: f64 = 1.4826;

/// Which component is the lesion.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "rule", rename_all = "kebab-case")]
pub enum Selection {
    /// The component with the largest integrated excess.
    #[default]
    MostContrasted,
    /// The component whose centre is nearest to `pixel` (continuous pixel coordinates), if it
    /// lies within `max_distance` pixels.
    NearestTo {
        /// Expected position `(s, t)` (pixel `(i, j)` spans `[i, i + 1] x [j, j + 1]`).
        pixel: [f64; 2],
        /// Largest accepted distance \[pixels\].
        max_distance: f64,
    },
}

/// Parameters of [`LesionDetector::detect`] (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LesionDetector {
    /// Standard deviation of the smoothing filter \[m\]. Default 0.5 mm.
    pub smoothing: f64,
    /// Inner radius of the background annulus \[m\]; must exceed the lesion's projected radius
    /// (blur included). Default 5 mm (lesions up to about 8 mm across).
    pub background_inner: f64,
    /// Outer radius of the background annulus \[m\]. Default 8 mm.
    pub background_outer: f64,
    /// Detection threshold in robust noise standard deviations. Default 5.
    pub threshold: f64,
    /// Smallest excess detected whatever the noise (dimensionless line integral). Default 1e-3
    /// (a 0.1 % intensity drop; it keeps noise-free images from detecting round-off).
    pub min_excess: f64,
    /// The region of interest is the connected region above this fraction of the peak excess.
    /// Default 0.5.
    pub roi_level: f64,
    /// Body pixels: smoothed `A` above this fraction of its 99th percentile. Default 0.1; on
    /// plate-compressed states use [`PLATEAU_LEVEL`] (the kink where the contact ends leaves a
    /// ring of excess that wins over the lesion otherwise: measured in `docs/tracking.md`).
    pub body_level: f64,
    /// The selection rule. Default [`Selection::MostContrasted`].
    pub selection: Selection,
}

impl Default for LesionDetector {
    fn default() -> Self {
        Self {
            smoothing: 0.5e-3,
            background_inner: 5e-3,
            background_outer: 8e-3,
            threshold: 5.0,
            min_excess: 1e-3,
            roi_level: 0.5,
            body_level: 0.1,
            selection: Selection::MostContrasted,
        }
    }
}

/// A detected lesion.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LesionDetection {
    /// The region of interest (a mask of the detector's size).
    pub roi: Roi,
    /// Excess-weighted centre `(s, t)` of the region \[continuous pixel coordinates\].
    pub centre: [f64; 2],
    /// Number of pixels in the region.
    pub pixels: usize,
    /// Peak excess above the background median (dimensionless line integral).
    pub peak_excess: f64,
    /// Robust noise standard deviation of the excess image.
    pub noise: f64,
    /// `peak_excess / noise` (infinite on a noise-free image).
    pub snr: f64,
    /// Number of components above the threshold (1 = unambiguous).
    pub components: usize,
}

/// Why no lesion was detected.
#[derive(Debug, thiserror::Error)]
pub enum DetectionError {
    /// No pixel is inside the body's interior (the image is empty or smaller than the window).
    #[error("no body interior in the image (body pixels: {body_pixels})")]
    NoBody {
        /// Pixels above the body level.
        body_pixels: usize,
    },
    /// Nothing exceeds the threshold.
    #[error(
        "no lesion above the threshold: best excess {best_excess:.3e} = {best_snr:.2} noise sigmas, threshold {threshold:.3e}"
    )]
    NoCandidate {
        /// Largest interior excess above the median.
        best_excess: f64,
        /// Its signal-to-noise ratio.
        best_snr: f64,
        /// The threshold (excess above the median).
        threshold: f64,
    },
    /// No component lies within the accepted distance of the expected position.
    #[error(
        "no lesion near the expected position: nearest of {components} at {nearest:.1} pixels (at most {max_distance:.1})"
    )]
    NoneNearExpected {
        /// Components above the threshold.
        components: usize,
        /// Distance of the nearest \[pixels\].
        nearest: f64,
        /// The accepted distance \[pixels\].
        max_distance: f64,
    },
    /// A parameter out of range.
    #[error(transparent)]
    Parameter(#[from] TrackingError),
}

struct Component {
    /// Largest distance of a pixel centre from the component's centre \[pixels\].
    radius: f64,
    mass: f64,
    peak: usize,
    centre: [f64; 2],
}

impl LesionDetector {
    /// Check the parameters.
    pub fn validate(&self) -> Result<(), TrackingError> {
        let check = |name: &'static str, v: f64, ok: bool| {
            if v.is_finite() && ok {
                Ok(())
            } else {
                Err(TrackingError::InvalidParameter {
                    name,
                    value: v,
                    reason: "out of range (see LesionDetector)",
                })
            }
        };
        check("smoothing", self.smoothing, self.smoothing >= 0.0)?;
        check(
            "background_inner",
            self.background_inner,
            self.background_inner > 0.0,
        )?;
        check(
            "background_outer",
            self.background_outer,
            self.background_outer > self.background_inner,
        )?;
        check("threshold", self.threshold, self.threshold > 0.0)?;
        check("min_excess", self.min_excess, self.min_excess >= 0.0)?;
        check(
            "roi_level",
            self.roi_level,
            self.roi_level > 0.0 && self.roi_level < 1.0,
        )?;
        check(
            "body_level",
            self.body_level,
            self.body_level > 0.0 && self.body_level < 1.0,
        )?;
        if let Selection::NearestTo {
            pixel,
            max_distance,
        } = self.selection
        {
            check("expected pixel", pixel[0], pixel[1].is_finite())?;
            check("max_distance", max_distance, max_distance >= 0.0)?;
        }
        Ok(())
    }

    /// Detect the lesion (steps 1-6 of the module documentation).
    pub fn detect(&self, image: &ObservedImage) -> Result<LesionDetection, DetectionError> {
        self.validate()?;
        let [w, h] = image.detector.extent;
        let p = image.detector.pixel_size;
        let mut s = image.attenuation.clone();
        gaussian_filter(&mut s, w, h, self.smoothing / p);
        let kernel = annulus_kernel(self.background_inner / p, self.background_outer / p);
        let r = (self.background_outer / p).ceil() as usize;
        let q99 = quantile(s.iter().copied().filter(|v| v.is_finite()).collect(), 0.99);
        let body: Vec<bool> = s.iter().map(|v| *v > self.body_level * q99).collect();
        let interior = erode_mask(&body, w, h, r);
        let body_pixels = body.iter().filter(|b| **b).count();
        let excess: Vec<f64> = (0..w * h)
            .into_par_iter()
            .map(|k| {
                if !interior[k] {
                    return 0.0;
                }
                let (i, j) = ((k % w) as isize, (k / w) as isize);
                let b: f64 = kernel
                    .iter()
                    .map(|&(di, dj, c)| c * s[((j + dj) as usize) * w + (i + di) as usize])
                    .sum();
                s[k] - b
            })
            .collect();
        let inner: Vec<f64> = (0..w * h)
            .filter(|&k| interior[k])
            .map(|k| excess[k])
            .collect();
        if inner.is_empty() {
            return Err(DetectionError::NoBody { body_pixels });
        }
        let median = quantile(inner.clone(), 0.5);
        let mad = quantile(inner.iter().map(|v| (v - median).abs()).collect(), 0.5);
        let noise = MAD_TO_SIGMA * mad;
        let threshold = (self.threshold * noise).max(self.min_excess);
        let above: Vec<bool> = (0..w * h)
            .map(|k| interior[k] && excess[k] - median > threshold)
            .collect();
        // a component wider than the inner radius is no lesion this background model can see
        // (e.g. the ridge the fit leaves along the kink where the plate contact ends)
        let r_in = self.background_inner / p;
        let comps: Vec<Component> = components(&above, w, h, |k| excess[k] - median)
            .into_iter()
            .filter(|c| c.radius <= r_in)
            .collect();
        if comps.is_empty() {
            let best = inner.iter().fold(f64::NEG_INFINITY, |m, v| m.max(*v)) - median;
            return Err(DetectionError::NoCandidate {
                best_excess: best,
                best_snr: best / noise,
                threshold,
            });
        }
        let chosen = self.select(&comps)?;
        let peak = excess[chosen.peak] - median;
        let level = self.roi_level * peak;
        let (pi, pj) = ((chosen.peak % w) as f64, (chosen.peak / w) as f64);
        let near = |k: usize| ((k % w) as f64 - pi).hypot((k / w) as f64 - pj) <= r_in;
        let region = flood(chosen.peak, w, h, |k| {
            interior[k] && near(k) && excess[k] - median > level
        });
        let (centre, _) = weighted_centre(&region, w, |k| excess[k] - median);
        let mut mask = vec![false; w * h];
        region.iter().for_each(|&k| mask[k] = true);
        Ok(LesionDetection {
            roi: Roi::Mask {
                width: w,
                height: h,
                mask,
            },
            centre,
            pixels: region.len(),
            peak_excess: peak,
            noise,
            snr: peak / noise,
            components: comps.len(),
        })
    }

    fn select<'c>(&self, comps: &'c [Component]) -> Result<&'c Component, DetectionError> {
        match self.selection {
            Selection::MostContrasted => Ok(comps
                .iter()
                .max_by(|a, b| a.mass.total_cmp(&b.mass))
                .expect("comps is not empty")),
            Selection::NearestTo {
                pixel,
                max_distance,
            } => {
                let d = |c: &Component| (c.centre[0] - pixel[0]).hypot(c.centre[1] - pixel[1]);
                let best = comps
                    .iter()
                    .min_by(|a, b| d(a).total_cmp(&d(b)))
                    .expect("comps is not empty");
                if d(best) <= max_distance {
                    Ok(best)
                } else {
                    Err(DetectionError::NoneNearExpected {
                        components: comps.len(),
                        nearest: d(best),
                        max_distance,
                    })
                }
            }
        }
    }
}

/// The true projected centre of the inclusions of a simulated mammogram: the mean of the pixel
/// centres weighted by the total inclusion path \[continuous pixel coordinates\]; `None` when no
/// pixel sees an inclusion.
pub fn inclusion_centre(image: &Mammogram) -> Option<[f64; 2]> {
    let path = image.total_inclusion_path();
    let w = image.width();
    let pixels: Vec<usize> = (0..path.len()).filter(|&k| path[k] > 0.0).collect();
    if pixels.is_empty() {
        return None;
    }
    Some(weighted_centre(&pixels, w, |k| path[k]).0)
}

/// Excess-weighted mean of the pixel centres (continuous coordinates) and the total weight.
fn weighted_centre(pixels: &[usize], w: usize, weight: impl Fn(usize) -> f64) -> ([f64; 2], f64) {
    let (mut sx, mut sy, mut sw) = (0.0, 0.0, 0.0);
    for &k in pixels {
        let m = weight(k).max(0.0);
        sx += m * ((k % w) as f64 + 0.5);
        sy += m * ((k / w) as f64 + 0.5);
        sw += m;
    }
    ([sx / sw, sy / sw], sw)
}

/// The `q`-quantile (nearest rank) of the values; 0 for none.
fn quantile(mut v: Vec<f64>, q: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let k = ((v.len() - 1) as f64 * q).round() as usize;
    *v.select_nth_unstable_by(k, f64::total_cmp).1
}

/// The 8-neighbours of pixel `k` inside a `w x h` image.
fn neighbours(k: usize, w: usize, h: usize) -> impl Iterator<Item = usize> {
    let (i, j) = ((k % w) as isize, (k / w) as isize);
    (-1..=1).flat_map(move |dj| {
        (-1..=1).filter_map(move |di| {
            let (a, b) = (i + di, j + dj);
            ((di, dj) != (0, 0) && a >= 0 && b >= 0 && (a as usize) < w && (b as usize) < h)
                .then(|| b as usize * w + a as usize)
        })
    })
}

/// The pixels 8-connected to `seed` for which `inside` holds (the seed included).
fn flood(seed: usize, w: usize, h: usize, inside: impl Fn(usize) -> bool) -> Vec<usize> {
    let mut seen = vec![false; w * h];
    let mut stack = vec![seed];
    let mut out = Vec::new();
    seen[seed] = true;
    while let Some(k) = stack.pop() {
        out.push(k);
        for n in neighbours(k, w, h) {
            if !seen[n] && inside(n) {
                seen[n] = true;
                stack.push(n);
            }
        }
    }
    out.sort_unstable();
    out
}

/// The 8-connected components of a mask, with their integrated weight, peak and centre.
fn components(mask: &[bool], w: usize, h: usize, weight: impl Fn(usize) -> f64) -> Vec<Component> {
    let mut taken = vec![false; w * h];
    let mut out = Vec::new();
    for k in 0..w * h {
        if !mask[k] || taken[k] {
            continue;
        }
        let pixels = flood(k, w, h, |n| mask[n]);
        pixels.iter().for_each(|&n| taken[n] = true);
        let (centre, mass) = weighted_centre(&pixels, w, &weight);
        let radius = pixels
            .iter()
            .map(|&n| {
                let (x, y) = ((n % w) as f64 + 0.5, (n / w) as f64 + 0.5);
                (x - centre[0]).hypot(y - centre[1])
            })
            .fold(0.0, f64::max);
        let peak = *pixels
            .iter()
            .max_by(|a, b| weight(**a).total_cmp(&weight(**b)))
            .expect("a component has a pixel");
        out.push(Component {
            radius,
            mass,
            peak,
            centre,
        });
    }
    out
}

/// Running min or max over `[k - r, k + r]` along rows and then columns (a square window),
/// clipped at the image edge.
fn square_filter(v: &[f64], w: usize, h: usize, r: usize, pick: fn(f64, f64) -> f64) -> Vec<f64> {
    let mut tmp = vec![0.0; v.len()];
    for j in 0..h {
        for i in 0..w {
            let (a, b) = (i.saturating_sub(r), (i + r).min(w - 1));
            tmp[j * w + i] = (a..=b).map(|x| v[j * w + x]).reduce(pick).unwrap_or(0.0);
        }
    }
    let mut out = vec![0.0; v.len()];
    for j in 0..h {
        let (a, b) = (j.saturating_sub(r), (j + r).min(h - 1));
        for i in 0..w {
            out[j * w + i] = (a..=b).map(|y| tmp[y * w + i]).reduce(pick).unwrap_or(0.0);
        }
    }
    out
}

/// The background filter of the annulus `r_in <= |q| <= r_out` \[pixels\]: the offsets and
/// weights `K(q) = alpha + beta |q|^2` of the centre value of the least-squares quadratic fit
/// (`sum K = 1`, `sum K q_x^2 = 0`; by symmetry the fit reproduces every polynomial of degree 3).
fn annulus_kernel(r_in: f64, r_out: f64) -> Vec<(isize, isize, f64)> {
    let r = r_out.ceil() as isize;
    let offsets: Vec<(isize, isize)> = (-r..=r)
        .flat_map(|j| (-r..=r).map(move |i| (i, j)))
        .filter(|&(i, j)| {
            let d = ((i * i + j * j) as f64).sqrt();
            d >= r_in && d <= r_out
        })
        .collect();
    let (mut n, mut m2, mut m4, mut m22) = (0.0, 0.0, 0.0, 0.0);
    for &(i, j) in &offsets {
        let (x2, y2) = ((i * i) as f64, (j * j) as f64);
        n += 1.0;
        m2 += x2;
        m4 += x2 * x2;
        m22 += x2 * y2;
    }
    // alpha n + 2 beta m2 = 1, alpha m2 + beta (m4 + m22) = 0
    let det = n * (m4 + m22) - 2.0 * m2 * m2;
    let alpha = (m4 + m22) / det;
    let beta = -m2 / det;
    offsets
        .into_iter()
        .map(|(i, j)| (i, j, alpha + beta * (i * i + j * j) as f64))
        .collect()
}

/// Pixels whose whole `(2r + 1)^2` window lies in the mask (and in the image).
fn erode_mask(mask: &[bool], w: usize, h: usize, r: usize) -> Vec<bool> {
    let v: Vec<f64> = mask.iter().map(|&m| f64::from(u8::from(m))).collect();
    let e = square_filter(&v, w, h, r, f64::min);
    (0..w * h)
        .map(|k| {
            let (i, j) = (k % w, k / w);
            e[k] > 0.5 && i >= r && j >= r && i + r < w && j + r < h
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn annulus_kernel_reproduces_cubics_at_the_centre() {
        let k = annulus_kernel(5.3, 9.0);
        let poly = |x: f64, y: f64| {
            2.0 - 0.3 * x + 0.7 * y + 0.05 * x * x - 0.02 * x * y + 0.04 * y * y + 0.003 * x * x * x
                - 0.001 * x * y * y
        };
        let centre: f64 = k
            .iter()
            .map(|&(i, j, c)| c * poly(i as f64, j as f64))
            .sum();
        assert!((centre - poly(0.0, 0.0)).abs() < 1e-12, "{centre}");
        // a quartic is not reproduced: the filter is not trivially exact
        let quartic: f64 = k
            .iter()
            .map(|&(i, j, c)| c * (i as f64).powi(4) + 0.0 * j as f64)
            .sum();
        assert!(quartic.abs() > 1.0, "{quartic}");
    }

    /// A compressed breast's profile: a plateau (the contact area) falling linearly beyond a
    /// kink, with a small blob.
    #[test]
    fn the_ridge_at_a_plateau_kink_is_not_a_lesion() {
        use crate::xray::{Beam, DetectorSpec};
        let (w, h) = (160usize, 160usize);
        let p = 0.5e-3;
        let detector = DetectorSpec {
            normal: nalgebra::Vector3::z(),
            origin: nalgebra::Vector3::zeros(),
            u: nalgebra::Vector3::x(),
            v: nalgebra::Vector3::y(),
            pixel_size: p,
            extent: [w, h],
            beam: Beam::Parallel,
        };
        let blob = [90.0, 80.0];
        let attenuation = (0..w * h)
            .map(|k| {
                let (x, y) = ((k % w) as f64 + 0.5, (k / w) as f64 + 0.5);
                let r = (x - 80.0).hypot(y - 80.0);
                let base = if r < 40.0 {
                    3.0
                } else {
                    (3.0 - 0.15 * (r - 40.0)).max(0.0)
                };
                let d2 = (x - blob[0]).powi(2) + (y - blob[1]).powi(2);
                base + 0.06 * (1.0 - d2 / 36.0).max(0.0).sqrt()
            })
            .collect();
        let image = ObservedImage {
            detector,
            attenuation,
        };
        // the kink leaves a ring of excess that the quadratic background cannot follow; restricted
        // to the plateau (body level 0.9) the blob is found
        let plateau = LesionDetector {
            body_level: PLATEAU_LEVEL,
            ..LesionDetector::default()
        };
        let d = plateau.detect(&image).unwrap();
        let err = (d.centre[0] - blob[0]).hypot(d.centre[1] - blob[1]);
        assert!(err < 0.5, "{:?}", d.centre);
    }

    #[test]
    fn components_are_8_connected() {
        let (w, h) = (5, 4);
        let mut m = vec![false; w * h];
        for k in [0, 6, 12, 4, 19] {
            m[k] = true; // a diagonal chain 0-6-12 and two isolated pixels
        }
        let c = components(&m, w, h, |_| 1.0);
        assert_eq!(c.len(), 3);
        // the chain of three: mass 3, centre at pixel 6 = (1, 1)
        assert_eq!(c[0].mass, 3.0);
        assert_eq!(c[0].centre, [1.5, 1.5]);
    }
}
