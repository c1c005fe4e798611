//! X-ray attenuation per tissue region: the line integral `A = int mu(X) ds` along each ray
//! through the deformed body, `X` the material point of the ray sample (pulled back to the
//! reference configuration with the view's inverse map) and `mu` the linear attenuation
//! coefficient of its tissue (`mamma_hermite::Regions`, the same rules that give the mechanics
//! layer its laws).
//!
//! Along each body segment the ray is sampled every `spacing`; where two consecutive samples lie
//! in different tissues the boundary is found by bisection to `bisection_tolerance`, so a region
//! thicker than the spacing along the ray is integrated to that tolerance and a thinner one can
//! be missed between samples.
//!
//! Bounded sampling ([`RegionClipping::Bounded`], the default): tissue 0 fills every point no
//! rule selects, so along a body segment only the part inside the deformed box of a bounded
//! rule ([`mamma_hermite::RuleExtent`]: a sphere, an ellipsoid, a box, an element set, the
//! labelled voxels of a label map) needs samples; the rest of the segment is default-tissue path
//! length, exactly (segment length minus the sampled part). A rule of unbounded extent (a
//! half-space, a skin layer) makes every segment of the copies it applies to sampled whole, as
//! with [`RegionClipping::Off`]. The deformed box of a reference box is that of its forward-mapped
//! grid samples (points just outside the body projected onto it) padded by twice a deformed
//! sample cell's diagonal, [`BOX_PAD_FRACTION`] of its extent and the ray spacing; that of an
//! element set the union of its elements' deformed Bernstein boxes (rigorous).
//!
//! Mirror copies: a symmetric part model implies symmetric tissue (the mechanics solves one part).
//! [`CopyPolicy::AllCopies`] renders a tissue in every copy (a skin layer, a segmentation of the
//! part); [`CopyPolicy::ModelledPartOnly`] only in copy 0, the modelled part itself, and
//! [`CopyPolicy::Only`] only in one given copy, the other copies seeing the default tissue there (a single tumour off the symmetry planes: its stiffness
//! is mirrored by the mechanics, its image is not).

use crate::error::{Result, TrackingError, positive};
use crate::inverse::InverseMap;
use crate::surface::Line as PartLine;
use crate::surface::{Line, Segment};
use mamma_hermite::{Regions, RuleExtent};
use nalgebra::Vector3;
use rayon::prelude::*;
use std::sync::Arc;

/// Linear attenuation coefficient of adipose (fat) breast tissue at 20 keV \[1/m\]: 0.456 /cm,
/// Johns P C and Yaffe M J 1987, "X-ray characterisation of normal and neoplastic breast
/// tissues", Phys. Med. Biol. 32(6) 675-695 (measured, monoenergetic).
pub const MU_FAT_20KEV: f64 = 45.6;
/// Linear attenuation coefficient of fibroglandular breast tissue at 20 keV \[1/m\]: 0.802 /cm,
/// Johns and Yaffe 1987 (see [`MU_FAT_20KEV`]).
pub const MU_GLANDULAR_20KEV: f64 = 80.2;
/// Linear attenuation coefficient of infiltrating ductal carcinoma at 20 keV \[1/m\]: 0.844 /cm,
/// Johns and Yaffe 1987 (see [`MU_FAT_20KEV`]).
pub const MU_CARCINOMA_20KEV: f64 = 84.4;

/// Default ray sampling of region attenuation \[m\] (as the inclusion channel's).
pub const DEFAULT_REGION_SPACING: f64 = 0.25e-3;
/// Default bisection tolerance of region boundaries along a ray \[m\].
pub const DEFAULT_REGION_BISECTION: f64 = 1e-9;

/// Target reference spacing of the grid samples that bound a region box in a view \[m\].
pub const BOX_SAMPLE_SPACING: f64 = 1e-3;
/// Grid samples per axis of a region box: at least (the corners and the centre) ...
const BOX_SAMPLES_MIN: usize = 3;
/// ... and at most (12^3 inverse-map queries per bounded region and view).
const BOX_SAMPLES_MAX: usize = 12;
/// Pad of a region's deformed box, relative to its extent (as the inclusion channel's, whose
/// sampled surface can miss extreme points between samples).
pub const BOX_PAD_FRACTION: f64 = 0.15;
/// Rounding pad of element boxes and clipped intervals \[m\].
const ROUND_OFF_PAD: f64 = 1e-9;

/// Where region rendering samples the rays.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum RegionClipping {
    /// Only inside the deformed boxes of bounded rules; the rest of each body segment is
    /// default tissue (see the module docs). The default.
    #[default]
    Bounded,
    /// Every body segment whole (the reference of the bounded sampling, for checks).
    Off,
}

/// An axis-aligned box in the part coordinates of a view \[m\].
type PartBox = (Vector3<f64>, Vector3<f64>);

/// The boxes (part coordinates of a view) outside which every point is tissue 0, per mirror
/// copy (`copies[c]` for the copy of mask `c`; a copy sees only the rules whose tissues apply
/// there, [`CopyPolicy::applies_in`]). `None`: sample that copy's segments whole.
#[derive(Clone, Debug, PartialEq)]
pub struct SamplingBounds {
    /// Per copy mask.
    pub copies: Vec<Option<Vec<PartBox>>>,
}

impl SamplingBounds {
    /// The bounds of copy `copy` (`None`: unbounded, also for a copy beyond the table).
    pub fn of_copy(&self, copy: u32) -> Option<&[PartBox]> {
        self.copies.get(copy as usize)?.as_deref()
    }
}

/// Append `boxes` to `acc`; either unbounded makes it unbounded.
fn extend_bounds(acc: &mut Option<Vec<PartBox>>, boxes: &Option<Vec<PartBox>>) {
    *acc = match (acc.take(), boxes) {
        (Some(mut a), Some(b)) => {
            a.extend_from_slice(b);
            Some(a)
        }
        _ => None,
    };
}

/// The deformed box (part coordinates of `view_map`) of the body points inside the reference
/// box `[lo, hi]`: a grid of samples of the box clipped to the reference part's bounds, each
/// located in the reference (or projected onto the body from within a cell diagonal) and
/// forward-mapped; padded by twice the largest deformed cell diagonal, `BOX_PAD_FRACTION` of the
/// extent and `spacing`. `None` when no sample lies within a cell of the body.
fn deformed_box(
    view_map: &InverseMap<'_>,
    reference: &InverseMap<'_>,
    lo: &Vector3<f64>,
    hi: &Vector3<f64>,
    spacing: f64,
) -> Option<PartBox> {
    let (plo, phi) = reference.part_bounds();
    let (lo, hi) = (lo.sup(&plo), hi.inf(&phi));
    if (0..3).any(|a| lo[a] > hi[a]) {
        return None;
    }
    let n: [usize; 3] = std::array::from_fn(|a| {
        let k = ((hi[a] - lo[a]) / BOX_SAMPLE_SPACING).ceil() as usize + 1;
        k.clamp(BOX_SAMPLES_MIN, BOX_SAMPLES_MAX)
    });
    let cell = Vector3::from_fn(|a, _| (hi[a] - lo[a]) / (n[a] - 1) as f64);
    let at = |i: usize| {
        let ijk = [i % n[0], (i / n[0]) % n[1], i / (n[0] * n[1])];
        lo + Vector3::from_fn(|a, _| cell[a] * ijk[a] as f64)
    };
    let mapped: Vec<Option<Vector3<f64>>> = (0..n[0] * n[1] * n[2])
        .into_par_iter()
        .map(|i| {
            let l = reference.locate_near(&at(i), cell.norm().max(ROUND_OFF_PAD))?;
            Some(view_map.eval_part(l.element, l.xi))
        })
        .collect();
    let pts: Vec<Vector3<f64>> = mapped.iter().flatten().copied().collect();
    let first = *pts.first()?;
    let (mut blo, mut bhi) = (first, first);
    for p in &pts {
        blo = blo.inf(p);
        bhi = bhi.sup(p);
    }
    let diag = deformed_cell_diagonal(&mapped, n).max(cell.norm());
    let pad = Vector3::repeat(
        2.0 * diag + BOX_PAD_FRACTION * (bhi - blo).amax() + spacing + ROUND_OFF_PAD,
    );
    Some((blo - pad, bhi + pad))
}

/// The largest deformed diagonal of the grid cells whose corners are all mapped \[m\].
fn deformed_cell_diagonal(mapped: &[Option<Vector3<f64>>], n: [usize; 3]) -> f64 {
    let idx = |i: usize, j: usize, k: usize| i + n[0] * (j + n[1] * k);
    let mut diag: f64 = 0.0;
    for k in 0..n[2] - 1 {
        for j in 0..n[1] - 1 {
            for i in 0..n[0] - 1 {
                for c in 0..4 {
                    let (a, b) = (c & 1, c >> 1 & 1);
                    let p = mapped[idx(i + a, j + b, k)];
                    let q = mapped[idx(i + 1 - a, j + 1 - b, k + 1)];
                    if let (Some(p), Some(q)) = (p, q) {
                        diag = diag.max((p - q).norm());
                    }
                }
            }
        }
    }
    diag
}

/// The parameter intervals of `[t0, t1]` along `line` (in the part coordinates of its copy)
/// inside any of `boxes`, sorted and merged.
fn clipped_intervals(line: &PartLine, t0: f64, t1: f64, boxes: &[PartBox]) -> Vec<(f64, f64)> {
    let mut iv: Vec<(f64, f64)> = boxes
        .iter()
        .filter_map(|(lo, hi)| line.clip_to_box(lo, hi))
        .map(|(a, b)| (a.max(t0), b.min(t1)))
        .filter(|(a, b)| b > a)
        .collect();
    iv.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut merged: Vec<(f64, f64)> = Vec::with_capacity(iv.len());
    for (a, b) in iv {
        match merged.last_mut() {
            Some(last) if a <= last.1 => last.1 = last.1.max(b),
            _ => merged.push((a, b)),
        }
    }
    merged
}

/// In which mirror copies a tissue attenuates as itself.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum CopyPolicy {
    /// Every copy (symmetric tissue).
    #[default]
    AllCopies,
    /// Only the modelled part (copy 0); the default tissue elsewhere.
    ModelledPartOnly,
    /// Only mirror copy `copy` (its mask, as [`crate::Configuration::to_part`] returns it;
    /// 0 is the modelled part); the default tissue elsewhere. A single tumour in a mirror
    /// copy: the rules name its reflection into the part.
    Only(u32),
}

impl CopyPolicy {
    /// Whether a tissue of this policy attenuates as itself in mirror copy `copy`.
    pub fn applies_in(self, copy: u32) -> bool {
        match self {
            CopyPolicy::AllCopies => true,
            CopyPolicy::ModelledPartOnly => copy == 0,
            CopyPolicy::Only(c) => copy == c,
        }
    }
}

/// The attenuation of one tissue.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TissueAttenuation {
    /// Linear attenuation coefficient \[1/m\], >= 0.
    pub mu: f64,
    /// Mirror copies where it applies.
    pub copies: CopyPolicy,
}

impl TissueAttenuation {
    /// A tissue attenuating in every copy.
    pub fn new(mu: f64) -> Self {
        Self {
            mu,
            copies: CopyPolicy::AllCopies,
        }
    }
}

/// `mu(X)` over the reference body: tissue rules and one attenuation per tissue (index 0, the
/// default tissue, fills the rest).
#[derive(Clone, Debug)]
pub struct AttenuationMap {
    regions: Option<Arc<Regions>>,
    tissues: Vec<TissueAttenuation>,
    spacing: f64,
    bisection_tolerance: f64,
    clipping: RegionClipping,
}

/// `mu` if it is a valid attenuation coefficient (finite, >= 0) \[1/m\].
pub(crate) fn check_mu(mu: f64) -> Result<f64> {
    if mu.is_finite() && mu >= 0.0 {
        Ok(mu)
    } else {
        Err(TrackingError::InvalidParameter {
            name: "tissue mu",
            value: mu,
            reason: "must be finite and >= 0",
        })
    }
}

impl AttenuationMap {
    /// One attenuation everywhere \[1/m\].
    pub fn homogeneous(mu: f64) -> Result<Self> {
        Ok(Self {
            regions: None,
            tissues: vec![TissueAttenuation::new(check_mu(mu)?)],
            spacing: DEFAULT_REGION_SPACING,
            bisection_tolerance: DEFAULT_REGION_BISECTION,
            clipping: RegionClipping::Bounded,
        })
    }

    /// Attenuation by tissue: `tissues[t]` for tissue `t` of `regions` (`tissues[0]` the
    /// default). There must be one entry per tissue the rules can assign.
    pub fn new(regions: Arc<Regions>, tissues: Vec<TissueAttenuation>) -> Result<Self> {
        if tissues.len() < regions.n_tissues() {
            return Err(TrackingError::InvalidParameter {
                name: "tissue attenuations",
                value: tissues.len() as f64,
                reason: "need one per tissue of the region rules",
            });
        }
        for t in &tissues {
            check_mu(t.mu)?;
        }
        if tissues[0].copies != CopyPolicy::AllCopies {
            return Err(TrackingError::InvalidParameter {
                name: "default tissue copies",
                value: 0.0,
                reason: "the default tissue fills every copy",
            });
        }
        Ok(Self {
            regions: Some(regions),
            tissues,
            spacing: DEFAULT_REGION_SPACING,
            bisection_tolerance: DEFAULT_REGION_BISECTION,
            clipping: RegionClipping::Bounded,
        })
    }

    /// Ray sampling \[m\] and boundary bisection tolerance \[m\].
    pub fn with_sampling(mut self, spacing: f64, bisection_tolerance: f64) -> Result<Self> {
        self.spacing = positive("region spacing", spacing)?;
        self.bisection_tolerance = positive("region bisection tolerance", bisection_tolerance)?;
        Ok(self)
    }

    /// Where the rays are sampled (default [`RegionClipping::Bounded`]).
    pub fn with_clipping(mut self, clipping: RegionClipping) -> Self {
        self.clipping = clipping;
        self
    }

    /// The boxes outside which a view's points are tissue 0 (part coordinates of `view_map`;
    /// `reference` the reference configuration's inverse map), per copy class.
    pub fn sampling_bounds(
        &self,
        view_map: &InverseMap<'_>,
        reference: &InverseMap<'_>,
    ) -> SamplingBounds {
        let view = view_map.configuration();
        let n_copies = view.n_copies() as usize;
        let Some(regions) = self
            .regions
            .as_ref()
            .filter(|_| self.clipping == RegionClipping::Bounded)
        else {
            return SamplingBounds {
                copies: vec![None; n_copies],
            };
        };
        let mut out = SamplingBounds {
            copies: vec![Some(Vec::new()); n_copies],
        };
        for bound in regions.rule_bounds() {
            let boxes = match &bound.extent {
                RuleExtent::Unbounded => None,
                RuleExtent::Box { lo, hi } => Some(
                    deformed_box(view_map, reference, lo, hi, self.spacing)
                        .into_iter()
                        .collect(),
                ),
                RuleExtent::Elements(list) => Some(
                    list.iter()
                        .map(|&e| {
                            let (lo, hi) = view.mesh.element_aabb(view.x, e);
                            let pad = Vector3::repeat(ROUND_OFF_PAD);
                            (lo - pad, hi + pad)
                        })
                        .collect(),
                ),
            };
            for (c, acc) in out.copies.iter_mut().enumerate() {
                let applies = |&t: &usize| self.tissues[t].copies.applies_in(c as u32);
                if bound.tissues.iter().any(applies) {
                    extend_bounds(acc, &boxes);
                }
            }
        }
        out
    }

    /// Number of tissues.
    pub fn n_tissues(&self) -> usize {
        self.tissues.len()
    }

    /// The attenuation of tissue `t` \[1/m\].
    pub fn mu(&self, t: usize) -> f64 {
        self.tissues[t].mu
    }

    /// Whether `mu` is the same everywhere (no rules).
    pub fn is_homogeneous(&self) -> bool {
        self.regions.is_none()
    }

    /// The tissue seen at the material point `(e, xi)` of mirror copy `copy`, the rules read at
    /// its reference position `x_part` (in the modelled part).
    pub fn tissue_at(
        &self,
        reference: &InverseMap<'_>,
        e: usize,
        xi: [f64; 3],
        copy: u32,
    ) -> usize {
        let Some(regions) = &self.regions else {
            return 0;
        };
        let mesh = reference.configuration().mesh;
        let t = regions.classify(mesh, e, &reference.eval_part(e, xi));
        if self.tissues[t].copies.applies_in(copy) {
            t
        } else {
            0
        }
    }

    /// Add the path length of each tissue along one body segment of `line` to `paths` \[m\]
    /// (`view_map` locates the samples in the deformed configuration), sampling only inside
    /// `bounds` (see [`AttenuationMap::sampling_bounds`]).
    pub(crate) fn add_segment_paths(
        &self,
        view_map: &InverseMap<'_>,
        reference: &InverseMap<'_>,
        line: &Line,
        seg: &Segment,
        bounds: &SamplingBounds,
        paths: &mut [f64],
    ) {
        if self.regions.is_none() {
            paths[0] += seg.length();
            return;
        }
        let boxes = bounds.of_copy(seg.copy);
        let conf = view_map.configuration();
        let part_line = PartLine::new(
            conf.from_part(&line.origin, seg.copy),
            conf.vector_from_part(&line.direction, seg.copy),
        );
        let (Some(boxes), Ok(part_line)) = (boxes, part_line) else {
            self.add_interval_paths(view_map, reference, line, seg, (seg.t0, seg.t1), paths);
            return;
        };
        let mut sampled = 0.0;
        for iv in clipped_intervals(&part_line, seg.t0, seg.t1, boxes) {
            self.add_interval_paths(view_map, reference, line, seg, iv, paths);
            sampled += iv.1 - iv.0;
        }
        paths[0] += seg.length() - sampled;
    }

    /// Add the path length of each tissue along the parameter interval `(s0, s1)` of the body
    /// segment `seg` of `line` to `paths` \[m\]: samples every `spacing` at most, each change of
    /// tissue between two samples bisected.
    fn add_interval_paths(
        &self,
        view_map: &InverseMap<'_>,
        reference: &InverseMap<'_>,
        line: &Line,
        seg: &Segment,
        (s0, s1): (f64, f64),
        paths: &mut [f64],
    ) {
        let conf = view_map.configuration();
        let mut hint: Option<(usize, [f64; 3])> = None;
        let tissue = |t: f64, hint: &mut Option<(usize, [f64; 3])>| -> usize {
            let q = conf.from_part(&line.at(t), seg.copy);
            match view_map.locate_in_part_hinted(&q, *hint) {
                Some((e, xi)) => {
                    *hint = Some((e, xi));
                    self.tissue_at(reference, e, xi, seg.copy)
                }
                None => 0,
            }
        };
        let n = ((s1 - s0) / self.spacing).ceil().max(1.0) as usize;
        let h = (s1 - s0) / n as f64;
        let mut t_prev = s0;
        let mut k_prev = tissue(t_prev, &mut hint);
        let mut start = s0;
        for i in 1..=n {
            let t = if i == n { s1 } else { s0 + h * i as f64 };
            let k = tissue(t, &mut hint);
            if k != k_prev {
                let (mut lo, mut hi) = (t_prev, t);
                let mut hh = hint;
                for _ in 0..64 {
                    if hi - lo <= self.bisection_tolerance {
                        break;
                    }
                    let mid = 0.5 * (lo + hi);
                    if tissue(mid, &mut hh) == k_prev {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                let tc = 0.5 * (lo + hi);
                paths[k_prev] += tc - start;
                start = tc;
            }
            t_prev = t;
            k_prev = k;
        }
        paths[k_prev] += s1 - start;
    }
}
