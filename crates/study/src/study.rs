//! The localisation study: truth models that differ from the estimate model by one or more
//! mismatches, tumour sites across the breast, and the detection of the lesion in noisy images.

use crate::StudyError;
use crate::model::{ModelSpec, STIFF_TUMOUR_RATIO, SolvedView, StiffTumour, ViewKind};
use crate::pipeline::{CaseResult, Pair, PipelineOptions, RoiSource, Tumour, find_roi};
use mamma_tracking::{ImagingModel, LesionDetector, Noise, PLATEAU_LEVEL, SkinSurface};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// The study's tumour sites \[m\] (material points; the first is the demo's), 9-30 mm deep.
pub const SITES: [[f64; 3]; 7] = [
    [0.012, 0.060, 0.025],
    [0.020, 0.040, 0.040],
    [-0.015, 0.070, 0.020],
    [0.010, 0.090, -0.030],
    [0.000, 0.100, 0.000],
    [-0.020, 0.025, -0.045],
    [0.004, 0.045, 0.012],
];

/// Tumour radius of the study \[m\] (5 mm diameter, the demo's).
pub const TUMOUR_RADIUS: f64 = 2.5e-3;

/// Gauss order per direction of the stiff-tumour truths (8^3 points per element). The region is
/// resolved at the Gauss points: at the default order 4 a 2.5 mm sphere holds no point of the
/// level-1 mesh at 3 of the 7 sites (no point at 2 sites at level 2); at order 8 it holds points
/// at every site (measured quadrature volumes in `docs/tracking.md`).
pub const STIFF_TUMOUR_QUADRATURE: usize = 8;

/// Gauss order of the all-combined truth at the finer level (6^3 points per element: every
/// site's sphere holds points at level 2, at a third of order 8's cost).
pub const COMBINED_QUADRATURE: usize = 6;

/// Name of the all-combined mismatch.
pub const ALL_COMBINED: &str = "all combined";

/// A truth model: the estimate model changed by one or more mismatches.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Mismatch {
    /// Short name for the tables.
    pub name: String,
    /// The truth model.
    pub truth: ModelSpec,
    /// A stiff tumour placed at each case's site ([`Mismatch::truth_at`]): the truth is solved
    /// once per site.
    #[serde(default)]
    pub tumour_at_site: Option<StiffTumour>,
}

impl Mismatch {
    /// A mismatch named `name` applied to `base` by `change`.
    pub fn new(name: &str, base: &ModelSpec, change: impl FnOnce(&mut ModelSpec)) -> Self {
        let mut truth = base.clone();
        change(&mut truth);
        Self {
            name: name.into(),
            truth,
            tumour_at_site: None,
        }
    }

    /// The same mismatch with `tumour` placed at each case's site.
    pub fn with_tumour_at_site(mut self, tumour: StiffTumour) -> Self {
        self.tumour_at_site = Some(tumour);
        self
    }

    /// The truth model of a case at `site`: the stiff tumour (if any) moved to the site.
    pub fn truth_at(&self, site: &Vector3<f64>) -> ModelSpec {
        let mut truth = self.truth.clone();
        if let Some(t) = self.tumour_at_site {
            truth.stiff_tumours.push(StiffTumour {
                centre: (*site).into(),
                ..t
            });
        }
        truth
    }

    /// Whether the truth depends on the site (a stiff tumour at the site): solved per site.
    pub fn per_site(&self) -> bool {
        self.tumour_at_site.is_some()
    }

    /// The study's stiff tumour at every one of `sites` at once.
    pub fn stiff_tumours(sites: &[Vector3<f64>]) -> Vec<StiffTumour> {
        sites
            .iter()
            .map(|s| StiffTumour {
                centre: (*s).into(),
                ..Self::stiff_tumour()
            })
            .collect()
    }

    /// The study's stiff tumour at the origin (moved to each site by [`Mismatch::truth_at`]).
    pub fn stiff_tumour() -> StiffTumour {
        StiffTumour {
            centre: [0.0; 3],
            radius: TUMOUR_RADIUS,
            c1_ratio: STIFF_TUMOUR_RATIO,
        }
    }

    /// The study's list for the estimate model `base`: none (the inverse crime), a finer mesh
    /// (`fine_level`), friction 0.1-0.3, plate offsets +-1-2 mm, c1 +-30 %, and two combinations:
    /// friction 0.2 with plates +1 mm at the base level (friction on the finer meshes waits for
    /// the frictional-contact work), the finer mesh with plates +1 mm; the quadrature control
    /// (order [`STIFF_TUMOUR_QUADRATURE`], homogeneous), the stiff tumour (same order), and all
    /// combined twice: friction 0.2, plates +1 mm and the stiff tumour at every one of `sites`
    /// at once (one truth for all cases, as a frictional solve per site is too slow), at the
    /// base level (order [`STIFF_TUMOUR_QUADRATURE`]) and at the finer level (order
    /// [`COMBINED_QUADRATURE`]).
    pub fn standard(base: &ModelSpec, fine_level: usize, sites: &[Vector3<f64>]) -> Vec<Self> {
        let mut out = vec![
            Self::new("none (same model)", base, |_| {}),
            Self::new(&format!("mesh level {fine_level}"), base, |m| {
                m.level = fine_level
            }),
        ];
        for mu in [0.1, 0.2, 0.3] {
            out.push(Self::new(&format!("friction {mu}"), base, |m| {
                m.friction = mu
            }));
        }
        for mm in [1.0, -1.0, 2.0, -2.0] {
            out.push(Self::new(&format!("plates {mm:+} mm"), base, |m| {
                m.plate_offset = mm * 1e-3
            }));
        }
        for f in [1.3, 0.7] {
            out.push(Self::new(
                &format!("c1 {:+.0} %", (f - 1.0) * 100.0),
                base,
                |m| m.c1 *= f,
            ));
        }
        out.push(Self::new("friction 0.2 + plates +1 mm", base, |m| {
            m.friction = 0.2;
            m.plate_offset = 1e-3;
        }));
        out.push(Self::new(
            &format!("level {fine_level} + plates +1 mm"),
            base,
            |m| {
                m.level = fine_level;
                m.plate_offset = 1e-3;
            },
        ));
        let q = STIFF_TUMOUR_QUADRATURE;
        out.push(Self::new(&format!("quadrature {q} (control)"), base, |m| {
            m.solver.quadrature = Some(q)
        }));
        out.push(
            Self::new(
                &format!("stiff tumour {STIFF_TUMOUR_RATIO}x (quadrature {q})"),
                base,
                |m| m.solver.quadrature = Some(q),
            )
            .with_tumour_at_site(Self::stiff_tumour()),
        );
        for (level, order) in [
            (base.level, STIFF_TUMOUR_QUADRATURE),
            (fine_level, COMBINED_QUADRATURE),
        ] {
            out.push(Self::new(
                &format!("{ALL_COMBINED} (level {level})"),
                base,
                |m| {
                    m.level = level;
                    m.solver.quadrature = Some(order);
                    m.friction = 0.2;
                    m.plate_offset = 1e-3;
                    m.stiff_tumours = Self::stiff_tumours(sites);
                },
            ));
        }
        out
    }
}

/// Solve the views of a model.
pub fn solve_views(spec: &ModelSpec, kinds: &[ViewKind]) -> Result<Vec<SolvedView>, StudyError> {
    kinds.iter().map(|&k| spec.solve(k)).collect()
}

/// One row of the study table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// The mismatch.
    pub mismatch: String,
    /// The site \[m\].
    pub site: Vector3<f64>,
    /// Depth below the skin (or the chest wall) \[m\].
    pub depth: f64,
    /// The case, or why it failed.
    pub result: Result<CaseResult, String>,
}

/// Depth of a material point below the skin or the chest wall of the reference phantom \[m\].
pub fn depths(estimate: &SolvedView, sites: &[Vector3<f64>]) -> Result<Vec<f64>, StudyError> {
    let skin = SkinSurface::skin(estimate.reference()?, 8)?;
    Ok(sites.iter().map(|p| skin.distance(p).min(p.y)).collect())
}

/// The table of one mismatch: every site localised with the truth views against the estimate
/// views.
pub fn mismatch_rows(
    name: &str,
    truth: &[SolvedView],
    estimate: &[SolvedView],
    sites: &[Vector3<f64>],
    depth: &[f64],
    options: PipelineOptions,
) -> Result<Vec<Row>, StudyError> {
    let pair = Pair::new(truth, estimate, options)?;
    Ok(sites
        .iter()
        .zip(depth)
        .map(|(site, d)| Row {
            mismatch: name.into(),
            site: *site,
            depth: *d,
            result: pair
                .localise(&Tumour {
                    centre: *site,
                    radius: TUMOUR_RADIUS,
                })
                .map_err(|e| e.to_string()),
        })
        .collect())
}

/// The detection study at one noise level.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NoisePoint {
    /// Standard deviation of the Gaussian noise on `A`.
    pub sigma: f64,
    /// Images tried (sites x seeds x views).
    pub images: usize,
    /// Detected within the tumour's radius of the true projected centre.
    pub detected: usize,
    /// Detected elsewhere (a false positive chosen over the lesion).
    pub wrong: usize,
    /// Not detected (a typed failure).
    pub missed: usize,
    /// Mean and largest distance of the detected centres from the true ones \[m\].
    pub centre_error: [f64; 2],
    /// Cases (site x seed) whose views were all detected and localised.
    pub localised: usize,
    /// Mean and largest localisation error of those \[m\].
    pub localisation_error: [f64; 2],
}

/// Detection from the image against the noise level: for each `sigma`, each site and seed,
/// every view's truth image observed with Gaussian noise `sigma` (blur `blur` \[m\]), the lesion
/// detected on the plateau ([`PLATEAU_LEVEL`]), and the case localised from the detected ROIs.
pub fn noise_study(
    pair: &Pair<'_>,
    sites: &[Vector3<f64>],
    sigmas: &[f64],
    seeds: u64,
    blur: f64,
) -> Result<Vec<NoisePoint>, StudyError> {
    let tumours: Vec<Tumour> = sites
        .iter()
        .map(|c| Tumour {
            centre: *c,
            radius: TUMOUR_RADIUS,
        })
        .collect();
    let images: Vec<_> = tumours
        .iter()
        .map(|t| pair.render_all(t))
        .collect::<Result<_, _>>()?;
    let kinds = pair.kinds();
    let mut out = Vec::new();
    for &sigma in sigmas {
        let mut p = NoisePoint {
            sigma,
            images: 0,
            detected: 0,
            wrong: 0,
            missed: 0,
            centre_error: [0.0; 2],
            localised: 0,
            localisation_error: [0.0; 2],
        };
        for (t, imgs) in tumours.iter().zip(&images) {
            for seed in 0..seeds {
                let source = |v: usize| RoiSource::Detected {
                    imaging: ImagingModel {
                        contrast: None,
                        blur,
                        noise: Noise::Gaussian { sigma },
                        seed: seed * 16 + v as u64,
                    },
                    detector: LesionDetector {
                        body_level: PLATEAU_LEVEL,
                        ..LesionDetector::default()
                    },
                };
                let mut all = true;
                for (v, img) in imgs.iter().enumerate() {
                    p.images += 1;
                    let truth = mamma_tracking::inclusion_centre(img).unwrap_or([f64::NAN; 2]);
                    match find_roi(&source(v), kinds[v], img) {
                        Ok((_, c, _)) => {
                            let d =
                                (c[0] - truth[0]).hypot(c[1] - truth[1]) * img.detector.pixel_size;
                            if d <= TUMOUR_RADIUS {
                                p.detected += 1;
                                p.centre_error[0] += d;
                                p.centre_error[1] = p.centre_error[1].max(d);
                            } else {
                                p.wrong += 1;
                                all = false;
                            }
                        }
                        Err(_) => {
                            p.missed += 1;
                            all = false;
                        }
                    }
                }
                if all {
                    // the same sources (seeds) per view as above: the same detections
                    let sources: Vec<RoiSource> = (0..imgs.len()).map(source).collect();
                    if let Ok(r) = pair.localise_images(t, imgs, &sources) {
                        p.localised += 1;
                        p.localisation_error[0] += r.error;
                        p.localisation_error[1] = p.localisation_error[1].max(r.error);
                    }
                }
            }
        }
        p.centre_error[0] /= p.detected.max(1) as f64;
        p.localisation_error[0] /= p.localised.max(1) as f64;
        out.push(p);
    }
    Ok(out)
}
