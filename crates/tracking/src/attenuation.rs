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
//! Mirror copies: a symmetric part model implies symmetric tissue (the mechanics solves one part).
//! [`CopyPolicy::AllCopies`] renders a tissue in every copy (a skin layer, a segmentation of the
//! part); [`CopyPolicy::ModelledPartOnly`] only in copy 0, the modelled part itself, the other
//! copies seeing the default tissue there (a single tumour off the symmetry planes: its stiffness
//! is mirrored by the mechanics, its image is not).

use crate::error::{Result, TrackingError, positive};
use crate::inverse::InverseMap;
use crate::surface::{Line, Segment};
use mamma_hermite::Regions;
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

/// In which mirror copies a tissue attenuates as itself.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum CopyPolicy {
    /// Every copy (symmetric tissue).
    #[default]
    AllCopies,
    /// Only the modelled part (copy 0); the default tissue elsewhere.
    ModelledPartOnly,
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
}

fn check_mu(mu: f64) -> Result<f64> {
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
        })
    }

    /// Ray sampling \[m\] and boundary bisection tolerance \[m\].
    pub fn with_sampling(mut self, spacing: f64, bisection_tolerance: f64) -> Result<Self> {
        self.spacing = positive("region spacing", spacing)?;
        self.bisection_tolerance = positive("region bisection tolerance", bisection_tolerance)?;
        Ok(self)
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
        match self.tissues[t].copies {
            CopyPolicy::ModelledPartOnly if copy != 0 => 0,
            _ => t,
        }
    }

    /// Add the path length of each tissue along one body segment of `line` to `paths` \[m\]
    /// (`view_map` locates the samples in the deformed configuration).
    pub(crate) fn add_segment_paths(
        &self,
        view_map: &InverseMap<'_>,
        reference: &InverseMap<'_>,
        line: &Line,
        seg: &Segment,
        paths: &mut [f64],
    ) {
        if self.regions.is_none() {
            paths[0] += seg.length();
            return;
        }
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
        let n = (seg.length() / self.spacing).ceil().max(1.0) as usize;
        let h = seg.length() / n as f64;
        let mut t_prev = seg.t0;
        let mut k_prev = tissue(t_prev, &mut hint);
        let mut start = seg.t0;
        for i in 1..=n {
            let t = if i == n {
                seg.t1
            } else {
                seg.t0 + h * i as f64
            };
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
        paths[k_prev] += seg.t1 - start;
    }
}
