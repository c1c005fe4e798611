//! The demo's pictures: 8-bit display versions of the mammograms and the candidate sets in three
//! orthographic projections.

use crate::error::WorkflowError;
use nalgebra::Vector3;
use std::path::Path;

/// Pixel size of the candidate-set picture \[m\].
const CANDIDATES_PIXEL: f64 = 0.0005;

fn save(img: &image::RgbImage, path: &Path) -> Result<(), WorkflowError> {
    img.save(path).map_err(|source| WorkflowError::Image {
        path: path.to_path_buf(),
        source,
    })
}

/// An 8-bit display version of a mammogram: the attenuation windowed to the body in grey, the
/// inclusions' path length in red.
pub(crate) fn display_png(
    img: &mamma_tracking::Mammogram,
    path: &Path,
) -> Result<(), WorkflowError> {
    let [w, h] = img.detector.extent;
    let inside: Vec<f64> = img
        .attenuation
        .iter()
        .zip(&img.tissue_path)
        .filter(|(_, t)| **t > 0.0)
        .map(|(a, _)| *a)
        .collect();
    let lo = inside.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = inside.iter().cloned().fold(0.0, f64::max);
    let pmax = img
        .inclusion_path
        .iter()
        .flatten()
        .cloned()
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let mut out = image::RgbImage::new(w as u32, h as u32);
    for j in 0..h {
        for i in 0..w {
            let k = img.detector.index(i, j);
            let g = if img.tissue_path[k] > 0.0 && hi > lo {
                (40.0 + 200.0 * ((img.attenuation[k] - lo) / (hi - lo)).clamp(0.0, 1.0)) as u8
            } else {
                0
            };
            let t: f64 = img.inclusion_path.iter().map(|p| p[k]).sum::<f64>() / pmax;
            let px = if t > 0.0 {
                let t = t.clamp(0.0, 1.0);
                [
                    (g as f64 * (1.0 - t) + 255.0 * t) as u8,
                    (g as f64 * (1.0 - t)) as u8,
                    (g as f64 * (1.0 - t)) as u8,
                ]
            } else {
                [g, g, g]
            };
            out.put_pixel(i as u32, j as u32, image::Rgb(px));
        }
    }
    save(&out, path)
}

/// A picture of the two reference-state candidate sets: three orthographic projections.
pub(crate) fn draw_candidates(
    path: &Path,
    phantom: [f64; 3],
    a: &[Vector3<f64>],
    b: &[Vector3<f64>],
    estimate: &Vector3<f64>,
    truth: &Vector3<f64>,
) -> Result<(), WorkflowError> {
    let [sa, sb, sc] = phantom;
    let px = CANDIDATES_PIXEL;
    let w = |l: f64| (2.0 * l / px).ceil() as u32 + 1;
    // panels: (x horizontal, y vertical), (z, y), (x, z)
    let panels: [(usize, usize, f64, f64); 3] = [(0, 1, sa, sb), (2, 1, sc, sb), (0, 2, sa, sc)];
    let widths: Vec<u32> = panels.iter().map(|p| w(p.2)).collect();
    let height = panels.iter().map(|p| w(p.3)).max().unwrap_or(1);
    let total: u32 = widths.iter().sum::<u32>() + 20;
    let mut img = image::RgbImage::from_pixel(total, height, image::Rgb([40, 40, 40]));
    let mut x0 = 0u32;
    for (k, &(h, v, lh, lv)) in panels.iter().enumerate() {
        let to_px = |p: &Vector3<f64>| -> Option<(u32, u32)> {
            let i = ((p[h] + lh) / px).round();
            let j = ((lv - p[v]) / px).round();
            if i < 0.0 || j < 0.0 || i >= widths[k] as f64 || j >= height as f64 {
                None
            } else {
                Some((x0 + i as u32, j as u32))
            }
        };
        // outline of the ellipse section
        for t in 0..2000 {
            let th = t as f64 / 2000.0 * std::f64::consts::TAU;
            let mut p = Vector3::zeros();
            p[h] = lh * th.cos();
            p[v] = lv * th.sin();
            if let Some((i, j)) = to_px(&p) {
                img.put_pixel(i, j, image::Rgb([160, 160, 160]));
            }
        }
        let mut count = std::collections::HashMap::new();
        for p in a {
            if let Some(q) = to_px(p) {
                *count.entry(q).or_insert(0u8) |= 1;
            }
        }
        for p in b {
            if let Some(q) = to_px(p) {
                *count.entry(q).or_insert(0u8) |= 2;
            }
        }
        for (q, m) in count {
            let c = match m {
                1 => [220, 60, 60],
                2 => [60, 110, 230],
                _ => [60, 220, 90],
            };
            img.put_pixel(q.0, q.1, image::Rgb(c));
        }
        for (p, col) in [(truth, [255, 255, 255]), (estimate, [0, 0, 0])] {
            if let Some((i, j)) = to_px(p) {
                for d in -6i32..=6 {
                    for (di, dj) in [(d, 0), (0, d)] {
                        let (ii, jj) = (i as i32 + di, j as i32 + dj);
                        if ii >= 0 && jj >= 0 && (ii as u32) < total && (jj as u32) < height {
                            img.put_pixel(ii as u32, jj as u32, image::Rgb(col));
                        }
                    }
                }
            }
        }
        x0 += widths[k] + 10;
    }
    save(&img, path)
}
