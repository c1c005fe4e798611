//! The localisation pipeline of one case: render the truth views, find the region of interest in
//! each, back-project it through the estimate model's view of the same kind, intersect.

use crate::StudyError;
use crate::model::{SolvedView, ViewKind};
use mamma_tracking::{
    BaselineView, CandidateSet, ConfidenceRegion, Configuration, DetectorSpec, ImagingModel,
    Inclusion, InverseMap, LesionDetector, Mammogram, RegionPosition, RenderOptions, Roi, Shape,
    TrackingError, View, clinical_estimate, detect_roi, inclusion_centre, localise, map_point,
};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Attenuation of the tumour \[1/m\] (the tracking tests' value; tissue 60 /m).
pub const TUMOUR_MU: f64 = 85.0;

/// A spherical tumour at a material point of the undeformed breast.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tumour {
    /// Centre \[m\].
    pub centre: Vector3<f64>,
    /// Radius \[m\].
    pub radius: f64,
}

/// Where the region of interest of each truth image comes from.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum RoiSource {
    /// The renderer's tumour channel: pixels whose tumour path exceeds `threshold` \[m\].
    TumourChannel {
        /// Path length threshold \[m\].
        threshold: f64,
    },
    /// Detected from contrast alone in the observed image.
    Detected {
        /// Contrast, blur, noise.
        imaging: ImagingModel,
        /// The detector.
        detector: LesionDetector,
    },
}

/// Parameters of the pipeline.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PipelineOptions {
    /// Detector pixel size \[m\]. Default 0.5 mm.
    pub pixel: f64,
    /// Candidate sampling spacing and voxel size \[m\]. Default 0.5 mm.
    pub spacing: f64,
    /// Surface subdivisions per face. Default 8.
    pub subdivisions: usize,
    /// Detector margin around the body \[m\]. Default 5 mm.
    pub margin: f64,
    /// The ROI source. Default: the tumour channel above 0.5 mm (the demo's rule).
    pub roi: RoiSource,
}

impl Default for PipelineOptions {
    fn default() -> Self {
        Self {
            pixel: 0.5e-3,
            spacing: 0.5e-3,
            subdivisions: 8,
            margin: 5e-3,
            roi: RoiSource::TumourChannel { threshold: 0.5e-3 },
        }
    }
}

/// One view of a case.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ViewResult {
    /// The view.
    pub kind: ViewKind,
    /// The detector of the truth image.
    pub detector: DetectorSpec,
    /// Pixels in the region of interest.
    pub roi_pixels: usize,
    /// The ROI's centre (continuous pixel coordinates): the detection's centre, or the
    /// tumour-path weighted centre of the channel ROI.
    pub roi_centre: [f64; 2],
    /// The true projected centre (tumour-path weighted) \[pixels\].
    pub true_centre: [f64; 2],
    /// Signal-to-noise ratio of the detection (`None` for the tumour channel).
    pub snr: Option<f64>,
    /// Candidate samples.
    pub candidates: usize,
    /// What the clinical baseline reads from this view.
    pub baseline: BaselineView,
}

/// The result of one case.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CaseResult {
    /// The true centre \[m\].
    pub truth: Vector3<f64>,
    /// The model-based estimate (centroid of the intersection) \[m\].
    pub estimate: Vector3<f64>,
    /// `|estimate - truth|` \[m\].
    pub error: f64,
    /// Volume of the intersection \[m^3\].
    pub volume: f64,
    /// Whether the truth's voxel is in the intersection.
    pub truth_inside: bool,
    /// The intersection as a confidence region.
    pub region: ConfidenceRegion,
    /// Where the truth lies in it.
    pub truth_position: RegionPosition,
    /// The clinical baseline's estimate \[m\].
    pub baseline: Vector3<f64>,
    /// `|baseline - truth|` \[m\].
    pub baseline_error: f64,
    /// Per view.
    pub views: Vec<ViewResult>,
}

/// One truth view prepared for imaging.
struct TruthView<'a> {
    kind: ViewKind,
    view: View<'a>,
    reference: InverseMap<'a>,
    detector: DetectorSpec,
    /// The nipple on the detector \[m\].
    nipple: Vector3<f64>,
    /// Plate separation and uncompressed thickness along the axis \[m\].
    thickness: [f64; 2],
}

impl<'a> TruthView<'a> {
    /// Prepare a truth view: its detector fitted to the body, the nipple tracked into it and
    /// projected on the detector, the plate separation and the uncompressed thickness.
    fn new(
        t: &'a SolvedView,
        nipple: &Vector3<f64>,
        options: &PipelineOptions,
    ) -> Result<Self, StudyError> {
        let view = View::new(t.configuration()?, options.subdivisions)?;
        let detector = view.fit_detector(
            t.spec.axis(t.kind),
            t.kind.detector_u(),
            options.pixel,
            options.margin,
        )?;
        let reference = InverseMap::new(t.reference()?)?;
        let seen = map_point(&reference, view.configuration(), nipple)?.ok_or_else(|| {
            TrackingError::Localisation("the nipple is not in the deformed body".into())
        })?;
        let [s, q] = detector.project(&seen);
        Ok(Self {
            kind: t.kind,
            view,
            reference,
            detector,
            nipple: detector.point(s, q),
            thickness: [
                t.spec.plate_separation(t.kind),
                2.0 * t.spec.half_thickness(t.kind),
            ],
        })
    }
}

/// One estimate view prepared for back-projection.
struct EstimateView<'a> {
    view: View<'a>,
    reference: Configuration<'a>,
}

/// Truth and estimate views of the same kinds, prepared once for many tumour sites.
pub struct Pair<'a> {
    truth: Vec<TruthView<'a>>,
    estimate: Vec<EstimateView<'a>>,
    options: PipelineOptions,
    /// The nipple of the uncompressed breast \[m\].
    nipple: Vector3<f64>,
}

impl<'a> Pair<'a> {
    /// Prepare the views (inverse maps, surface triangulations, detectors fitted to the truth
    /// views). `truth[k]` and `estimate[k]` must be the same kind of view.
    pub fn new(
        truth: &'a [SolvedView],
        estimate: &'a [SolvedView],
        options: PipelineOptions,
    ) -> Result<Self, StudyError> {
        if truth.len() != estimate.len()
            || truth.iter().zip(estimate).any(|(t, e)| t.kind != e.kind)
        {
            return Err(StudyError::Unsupported(
                "truth and estimate must hold the same views in the same order".into(),
            ));
        }
        let nipple = Vector3::new(0.0, truth[0].spec.semi_axes[1], 0.0);
        let truth = truth
            .iter()
            .map(|t| TruthView::new(t, &nipple, &options))
            .collect::<Result<_, StudyError>>()?;
        let estimate = estimate
            .iter()
            .map(|e| {
                Ok(EstimateView {
                    view: View::new(e.configuration()?, options.subdivisions)?,
                    reference: e.reference()?,
                })
            })
            .collect::<Result<_, StudyError>>()?;
        Ok(Self {
            truth,
            estimate,
            options,
            nipple,
        })
    }

    /// The truth mammogram of view `k` with the tumour.
    pub fn render(&self, k: usize, tumour: &Tumour) -> Result<Mammogram, StudyError> {
        let t = &self.truth[k];
        let inclusion = Inclusion {
            shape: Shape::Sphere {
                centre: tumour.centre,
                radius: tumour.radius,
            },
            mu: TUMOUR_MU,
        };
        Ok(t.view.render(
            &t.detector,
            &t.reference,
            &[inclusion],
            &RenderOptions::default(),
        )?)
    }

    /// Render every truth view with the tumour.
    pub fn render_all(&self, tumour: &Tumour) -> Result<Vec<Mammogram>, StudyError> {
        (0..self.truth.len())
            .map(|k| self.render(k, tumour))
            .collect()
    }

    /// The number of views.
    pub fn len(&self) -> usize {
        self.truth.len()
    }

    /// Whether there is no view.
    pub fn is_empty(&self) -> bool {
        self.truth.is_empty()
    }

    /// The view kinds.
    pub fn kinds(&self) -> Vec<ViewKind> {
        self.truth.iter().map(|t| t.kind).collect()
    }

    /// Localise one tumour: render every truth view, find its ROI (the options' source),
    /// back-project it through the estimate view, intersect the candidate sets.
    pub fn localise(&self, tumour: &Tumour) -> Result<CaseResult, StudyError> {
        let images = self.render_all(tumour)?;
        let sources = vec![self.options.roi; images.len()];
        self.localise_images(tumour, &images, &sources)
    }

    /// [`Pair::localise`] from rendered truth images and a ROI source per view.
    pub fn localise_images(
        &self,
        tumour: &Tumour,
        images: &[Mammogram],
        sources: &[RoiSource],
    ) -> Result<CaseResult, StudyError> {
        if images.len() != self.truth.len() || sources.len() != self.truth.len() {
            return Err(StudyError::Unsupported(format!(
                "{} images and {} ROI sources for {} views",
                images.len(),
                sources.len(),
                self.truth.len()
            )));
        }
        let mut sets = Vec::new();
        let mut views = Vec::new();
        for (k, (t, e)) in self.truth.iter().zip(&self.estimate).enumerate() {
            let (roi, roi_centre, snr) = find_roi(&sources[k], t.kind, &images[k])?;
            let image = &images[k];
            let set = CandidateSet::from_roi(
                &e.view,
                &e.reference,
                &t.detector,
                &roi,
                self.options.spacing,
            )?;
            views.push(ViewResult {
                kind: t.kind,
                detector: t.detector,
                roi_pixels: roi.pixels(&t.detector)?.len(),
                roi_centre,
                true_centre: inclusion_centre(&image).unwrap_or([f64::NAN; 2]),
                snr,
                candidates: set.points.len(),
                baseline: BaselineView {
                    axis: t.detector.normal,
                    lesion: t.detector.point(roi_centre[0], roi_centre[1]),
                    nipple: t.nipple,
                    compressed_thickness: t.thickness[0],
                    uncompressed_thickness: t.thickness[1],
                },
            });
            sets.push(set);
        }
        let refs: Vec<&CandidateSet> = sets.iter().collect();
        let loc = localise(&refs, Some(tumour.centre))?;
        let region = ConfidenceRegion::from_grid(&loc.grid)?;
        let truth_position = region.position(&loc.grid, &tumour.centre);
        let read: Vec<BaselineView> = views.iter().map(|v| v.baseline).collect();
        let baseline = clinical_estimate(&self.nipple, &read)?;
        Ok(CaseResult {
            truth: tumour.centre,
            estimate: loc.centroid,
            error: (loc.centroid - tumour.centre).norm(),
            volume: loc.volume,
            truth_inside: truth_position.inside,
            region,
            truth_position,
            baseline,
            baseline_error: (baseline - tumour.centre).norm(),
            views,
        })
    }
}

/// The region of interest of a truth image, its centre and the detection's SNR.
pub fn find_roi(
    source: &RoiSource,
    kind: ViewKind,
    image: &Mammogram,
) -> Result<(Roi, [f64; 2], Option<f64>), StudyError> {
    match *source {
        RoiSource::TumourChannel { threshold } => {
            let roi = detect_roi(image, threshold)?;
            let centre = inclusion_centre(image).unwrap_or([f64::NAN; 2]);
            Ok((roi, centre, None))
        }
        RoiSource::Detected { imaging, detector } => {
            let observed = imaging.observe(image)?;
            let d = detector
                .detect(&observed)
                .map_err(|source| StudyError::Detection { view: kind, source })?;
            Ok((d.roi, d.centre, Some(d.snr)))
        }
    }
}
