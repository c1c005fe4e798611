//! Candidate sets (the material points whose X-ray path crosses a region of interest) and their
//! intersection across views: tumour localisation in the reference configuration.

use crate::config::Configuration;
use crate::error::{Result, TrackingError, positive};
use crate::roi::Roi;
use crate::xray::{DetectorSpec, View};
use nalgebra::Vector3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// A sparse occupancy grid in the reference configuration: the set of voxels
/// `[k voxel, (k + 1) voxel)` per axis (integer `k`, origin at the world origin) holding at
/// least one point. Grids with the same voxel size are aligned, so they intersect cell by cell.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OccupancyGrid {
    voxel: f64,
    cells: Vec<[i64; 3]>,
}

impl OccupancyGrid {
    /// The voxels holding `points` (sorted, unique).
    pub fn from_points(points: &[Vector3<f64>], voxel: f64) -> Result<Self> {
        positive("voxel size", voxel)?;
        let mut cells: Vec<[i64; 3]> = points.iter().map(|p| cell_of(p, voxel)).collect();
        cells.par_sort_unstable();
        cells.dedup();
        Ok(Self { voxel, cells })
    }

    /// Voxel edge length \[m\].
    pub fn voxel_size(&self) -> f64 {
        self.voxel
    }

    /// The occupied cells (integer indices), sorted.
    pub fn cells(&self) -> &[[i64; 3]] {
        &self.cells
    }

    /// Number of occupied voxels.
    pub fn len(&self) -> usize {
        self.cells.len()
    }

    /// True when no voxel is occupied.
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }

    /// Whether the voxel of a point is occupied.
    pub fn contains(&self, p: &Vector3<f64>) -> bool {
        self.cells.binary_search(&cell_of(p, self.voxel)).is_ok()
    }

    /// Centre of a cell \[m\].
    pub fn cell_centre(&self, c: &[i64; 3]) -> Vector3<f64> {
        Vector3::new(c[0] as f64 + 0.5, c[1] as f64 + 0.5, c[2] as f64 + 0.5) * self.voxel
    }

    /// Occupied volume (voxels times voxel volume) \[m^3\].
    pub fn volume(&self) -> f64 {
        self.cells.len() as f64 * self.voxel.powi(3)
    }

    /// The voxels occupied in both grids. Errors if the voxel sizes differ.
    pub fn intersect(&self, other: &OccupancyGrid) -> Result<OccupancyGrid> {
        if self.voxel != other.voxel {
            return Err(TrackingError::VoxelMismatch {
                a: self.voxel,
                b: other.voxel,
            });
        }
        let (mut i, mut j) = (0, 0);
        let mut cells = Vec::new();
        while i < self.cells.len() && j < other.cells.len() {
            match self.cells[i].cmp(&other.cells[j]) {
                std::cmp::Ordering::Less => i += 1,
                std::cmp::Ordering::Greater => j += 1,
                std::cmp::Ordering::Equal => {
                    cells.push(self.cells[i]);
                    i += 1;
                    j += 1;
                }
            }
        }
        Ok(OccupancyGrid {
            voxel: self.voxel,
            cells,
        })
    }
}

fn cell_of(p: &Vector3<f64>, voxel: f64) -> [i64; 3] {
    [0, 1, 2].map(|a| (p[a] / voxel).floor() as i64)
}

fn adjacent(a: &[i64; 3], b: &[i64; 3]) -> bool {
    (0..3).all(|k| (a[k] - b[k]).abs() <= 1)
}

/// The material points (reference configuration, full body) whose X-ray paths in one view cross a
/// region of interest, as points and as an occupancy grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CandidateSet {
    /// Material points sampled along the rays \[m\].
    pub points: Vec<Vector3<f64>>,
    /// Their voxels (voxel size = the sampling spacing).
    pub grid: OccupancyGrid,
    /// Number of rays cast.
    pub rays: usize,
}

impl CandidateSet {
    /// Back-project a region of interest: for each ROI pixel, rays at a detector pitch of at
    /// most `spacing / 2` (`m x m` rays per pixel, `m = ceil(2 pixel / spacing)`); along each
    /// ray's segments inside the deformed body, samples every `spacing / 2`, refined by
    /// bisection until consecutive samples fall in 26-adjacent voxels of the reference grid (so
    /// each ray's voxels are connected whatever the stretch); every sample is mapped back to its
    /// material point in `reference`. Voxel size = `spacing`. Parallel over rays, deterministic.
    pub fn from_roi(
        view: &View<'_>,
        reference: &Configuration<'_>,
        detector: &DetectorSpec,
        roi: &Roi,
        spacing: f64,
    ) -> Result<Self> {
        positive("spacing", spacing)?;
        detector.validate()?;
        view.configuration().check_compatible(reference)?;
        let pixels = roi.pixels(detector)?;
        let m = (2.0 * detector.pixel_size / spacing).ceil().max(1.0) as usize;
        let rays: Vec<[f64; 2]> = pixels
            .iter()
            .flat_map(|&[i, j]| {
                (0..m * m).map(move |k| {
                    [
                        i as f64 + ((k % m) as f64 + 0.5) / m as f64,
                        j as f64 + ((k / m) as f64 + 0.5) / m as f64,
                    ]
                })
            })
            .collect();
        let per_ray: Vec<Result<Vec<Vector3<f64>>>> = rays
            .par_iter()
            .map(|&[s, t]| {
                let line = detector.ray(s, t)?;
                Ok(sample_line(view, reference, &line, spacing))
            })
            .collect();
        let mut points = Vec::new();
        for r in per_ray {
            points.extend(r?);
        }
        let grid = OccupancyGrid::from_points(&points, spacing)?;
        Ok(Self {
            points,
            grid,
            rays: rays.len(),
        })
    }
}

fn sample_line(
    view: &View<'_>,
    reference: &Configuration<'_>,
    line: &crate::surface::Line,
    spacing: f64,
) -> Vec<Vector3<f64>> {
    let conf = view.configuration();
    let map = view.inverse_map();
    let cr = view.crossings(line);
    let mut out = Vec::new();
    for seg in &cr.segments {
        let mut hint: Option<(usize, [f64; 3])> = None;
        let mut material = |t: f64, hint: &mut Option<(usize, [f64; 3])>| {
            let q = conf.from_part(&line.at(t), seg.copy);
            map.locate_in_part_hinted(&q, *hint).map(|(e, xi)| {
                *hint = Some((e, xi));
                reference.from_part(&reference.mesh.eval(reference.x, e, xi), seg.copy)
            })
        };
        let step = 0.5 * spacing;
        let n = (seg.length() / step).ceil().max(1.0) as usize;
        let h = seg.length() / n as f64;
        let mut prev: Option<(f64, Vector3<f64>)> = None;
        for k in 0..=n {
            let t = if k == n {
                seg.t1
            } else {
                seg.t0 + h * k as f64
            };
            let Some(x) = material(t, &mut hint) else {
                continue;
            };
            if let Some((tp, xp)) = prev {
                refine(
                    &mut material,
                    &mut hint,
                    (tp, xp),
                    (t, x),
                    spacing,
                    8,
                    &mut out,
                );
            }
            out.push(x);
            prev = Some((t, x));
        }
    }
    out
}

/// Insert midpoints between two samples until their voxels are adjacent.
fn refine(
    material: &mut impl FnMut(f64, &mut Option<(usize, [f64; 3])>) -> Option<Vector3<f64>>,
    hint: &mut Option<(usize, [f64; 3])>,
    a: (f64, Vector3<f64>),
    b: (f64, Vector3<f64>),
    voxel: f64,
    depth: usize,
    out: &mut Vec<Vector3<f64>>,
) {
    if depth == 0 || adjacent(&cell_of(&a.1, voxel), &cell_of(&b.1, voxel)) {
        return;
    }
    let tm = 0.5 * (a.0 + b.0);
    let Some(xm) = material(tm, hint) else {
        return;
    };
    refine(material, hint, a, (tm, xm), voxel, depth - 1, out);
    out.push(xm);
    refine(material, hint, (tm, xm), b, voxel, depth - 1, out);
}

/// The result of intersecting candidate sets: the estimated region in the reference
/// configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Localisation {
    /// Mean of the centres of the common voxels \[m\].
    pub centroid: Vector3<f64>,
    /// Lower corner of the common voxels' bounding box \[m\].
    pub bbox_min: Vector3<f64>,
    /// Upper corner \[m\].
    pub bbox_max: Vector3<f64>,
    /// Number of common voxels.
    pub n_voxels: usize,
    /// Voxel edge length \[m\].
    pub voxel_size: f64,
    /// `n_voxels * voxel_size^3` \[m^3\].
    pub volume: f64,
    /// The intersection grid.
    pub grid: OccupancyGrid,
    /// Distance of the centroid from the known truth, when one was given \[m\].
    pub truth_distance: Option<f64>,
}

/// Intersect the candidate sets of two or more views (occupancy-grid AND) and describe the
/// common region; `truth` (a known material point) adds the centroid's distance from it.
pub fn localise(sets: &[&CandidateSet], truth: Option<Vector3<f64>>) -> Result<Localisation> {
    let Some((first, rest)) = sets.split_first() else {
        return Err(TrackingError::Localisation("no candidate set given".into()));
    };
    let mut grid = first.grid.clone();
    for s in rest {
        grid = grid.intersect(&s.grid)?;
    }
    if grid.is_empty() {
        return Err(TrackingError::Localisation(format!(
            "the {} candidate sets have no common voxel",
            sets.len()
        )));
    }
    let v = grid.voxel_size();
    let mut sum = Vector3::zeros();
    let mut lo = [i64::MAX; 3];
    let mut hi = [i64::MIN; 3];
    for c in grid.cells() {
        sum += grid.cell_centre(c);
        for a in 0..3 {
            lo[a] = lo[a].min(c[a]);
            hi[a] = hi[a].max(c[a]);
        }
    }
    let n = grid.len();
    let centroid = sum / n as f64;
    Ok(Localisation {
        centroid,
        bbox_min: Vector3::new(lo[0] as f64, lo[1] as f64, lo[2] as f64) * v,
        bbox_max: Vector3::new(hi[0] as f64 + 1.0, hi[1] as f64 + 1.0, hi[2] as f64 + 1.0) * v,
        n_voxels: n,
        voxel_size: v,
        volume: grid.volume(),
        truth_distance: truth.map(|t| (centroid - t).norm()),
        grid,
    })
}
