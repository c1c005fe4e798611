//! The models of a study: the phantom, its material and the compressions that image it (CC, ML,
//! MLO), solved by the mechanics and contact layers.
//!
//! Geometry (`docs/tracking.md`, "The study"): the half-ellipsoid `(x/a)^2 + (y/b)^2 + (z/c)^2 <= 1`,
//! `y >= 0` (chest wall at `y = 0`, nipple at `(0, b, 0)`, `x` medio-lateral, `z` cranio-caudal).
//! A view compresses the breast between two rigid plates normal to its *compression axis* `d`:
//! CC `d = z`, ML `d = x`, MLO `d = (cos theta, 0, sin theta)` (`theta` = 45 deg by default). The
//! plates start touching the skin and end at `n . x = +-(h (1 - compression) - plate_offset)`, with
//! `h = sqrt((a d_x)^2 + (c d_z)^2)` the ellipsoid's half-thickness along `d`; the plate
//! separation at load 1 is `2 (h (1 - compression) - plate_offset)`. A symmetry plane of the part
//! replaces the plate on its side (the quarter model: CC and ML one plate each; MLO needs the full
//! model, as no symmetry plane holds for an oblique compression). The chest wall slides
//! (`u_y = 0`); in the full model it slides along `z` only (`u_x = 0` too; along `x` for the
//! ML view, `u_z = 0`), which removes the rigid translation along the plates that no symmetry
//! plane holds there.

use crate::StudyError;
use mamma_contact::{ContactSet, ContactSettings, PlateSpec};
use mamma_hermite::region::Shape;
use mamma_hermite::{ElementKind, Mesh, PhantomPart, PhantomSpec, Selector};
use mamma_material::{MaterialSpec, NeoHookean};
use mamma_mechanics::{
    BoundaryCondition, Incompressibility, MaterialRegions, Problem, SolveReport, Solver,
    SolverSettings, State, solver::Observer,
};
use mamma_tracking::{Configuration, Mirror};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Default neo-Hookean `c1` of the phantom \[Pa\] (`benchmark-scenes.md`).
pub const PHANTOM_C1: f64 = 426.0;
/// Default compression: 37.5 % of the thickness along the compression axis.
pub const DEFAULT_COMPRESSION: f64 = 0.375;
/// Default MLO angle between the compression axis and `x` \[rad\] (45 deg).
pub const DEFAULT_MLO_ANGLE: f64 = std::f64::consts::FRAC_PI_4;

/// Stiffness ratio of the study's stiff tumour to the tissue (`c1` ratio): malignant tumours are
/// 3-6x the fat's small-strain modulus, high-grade ductal carcinoma up to 13x (Samani et al.
/// 2007); 5x is the common demonstration (GIBBON's breast demo), inside the malignant range.
pub const STIFF_TUMOUR_RATIO: f64 = 5.0;

/// The material region of a stiff tumour: a sphere of neo-Hookean `c1_ratio * c1` (mixed u-p,
/// as the tissue) in the truth model, the rest of the body the default material. Several
/// tumours of a model share one material: the first one's `c1_ratio`. The sphere is
/// given in the whole breast's coordinates; a part with symmetry planes holds its mirror image
/// `(|x|, y, |z|)` (and so, through the mirrors, one sphere per quadrant the site is not on).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StiffTumour {
    /// Centre in the whole breast \[m\].
    pub centre: [f64; 3],
    /// Radius \[m\].
    pub radius: f64,
    /// `c1` of the tumour over the tissue's.
    pub c1_ratio: f64,
}

/// A mammographic view.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ViewKind {
    /// Cranio-caudal: compression and beam along `z`.
    Cc,
    /// Medio-lateral: compression and beam along `x`.
    Ml,
    /// Medio-lateral oblique: compression and beam along `(cos theta, 0, sin theta)`.
    Mlo,
}

impl ViewKind {
    /// Parse `cc`, `ml` or `mlo`.
    pub fn parse(s: &str) -> Option<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "cc" => Some(Self::Cc),
            "ml" => Some(Self::Ml),
            "mlo" => Some(Self::Mlo),
            _ => None,
        }
    }

    /// Short name.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Cc => "cc",
            Self::Ml => "ml",
            Self::Mlo => "mlo",
        }
    }

    /// The compression axis (unit) for an MLO angle `theta` \[rad\].
    pub fn axis(&self, theta: f64) -> Vector3<f64> {
        match self {
            Self::Cc => Vector3::z(),
            Self::Ml => Vector3::x(),
            Self::Mlo => Vector3::new(theta.cos(), 0.0, theta.sin()),
        }
    }

    /// The detector's column direction `u` (image x): `x` for CC, `y` (towards the nipple)
    /// otherwise; `v = axis x u`.
    pub fn detector_u(&self) -> Vector3<f64> {
        match self {
            Self::Cc => Vector3::x(),
            Self::Ml | Self::Mlo => Vector3::y(),
        }
    }
}

/// How the chest wall is held. It must be free to move along the compression axis: the plates
/// are unbounded and cross the plane `y = 0`, so a fixed wall is incompatible with them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ChestWall {
    /// [`ChestWall::Sliding`] for the quarter and half models, [`ChestWall::SlidingInZ`] for the
    /// full model (where a wall sliding in its plane leaves the translation along the plates
    /// free).
    #[default]
    Auto,
    /// `u_y = 0`, free in its plane.
    Sliding,
    /// The wall slides along one axis only: `z` (`u_x = u_y = 0`) for CC and MLO, `x`
    /// (`u_y = u_z = 0`) for ML, whose plates (normal `x`) would leave `z` free.
    SlidingInZ,
}

/// One model of the phantom under compression. Units SI.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelSpec {
    /// Semi-axes `[a, b, c]` \[m\]. Default `[0.040, 0.120, 0.080]`.
    pub semi_axes: [f64; 3],
    /// Modelled part. Default quarter.
    pub part: PhantomPart,
    /// Mesh level (1: 102 elements in the quarter). Default 1.
    pub level: usize,
    /// Neo-Hookean `c1` \[Pa\]. Default 426.
    pub c1: f64,
    /// Coulomb friction of the plates. Default 0.
    pub friction: f64,
    /// Each plate's final position moved along its normal into the body \[m\] (positive: more
    /// compression). Default 0.
    pub plate_offset: f64,
    /// Compressed fraction of the thickness. Default 0.375.
    pub compression: f64,
    /// MLO angle \[rad\]. Default 45 deg.
    pub mlo_angle: f64,
    /// Chest wall condition. Default automatic.
    pub chest_wall: ChestWall,
    /// Newton settings.
    pub solver: SolverSettings,
    /// Contact settings.
    pub contact: ContactSettings,
    /// Stiff tumour regions (truth models only). Default none: homogeneous.
    #[serde(default)]
    pub stiff_tumours: Vec<StiffTumour>,
}

impl Default for ModelSpec {
    fn default() -> Self {
        Self {
            semi_axes: [0.040, 0.120, 0.080],
            part: PhantomPart::Quarter,
            level: 1,
            c1: PHANTOM_C1,
            friction: 0.0,
            plate_offset: 0.0,
            compression: DEFAULT_COMPRESSION,
            mlo_angle: DEFAULT_MLO_ANGLE,
            chest_wall: ChestWall::Auto,
            solver: SolverSettings::default(),
            contact: ContactSettings::default(),
            stiff_tumours: Vec::new(),
        }
    }
}

/// A solved view: the problem (mesh), the converged state and its deformed geometry.
pub struct SolvedView {
    /// Which view.
    pub kind: ViewKind,
    /// The model.
    pub spec: ModelSpec,
    /// The mechanics problem (owns the mesh).
    pub problem: Problem,
    /// The converged state.
    pub state: State,
    /// The deformed geometry field `X + u`.
    pub x: Vec<Vector3<f64>>,
    /// The solver's report.
    pub report: SolveReport,
}

impl ModelSpec {
    /// The default model with another mesh level.
    pub fn level(level: usize) -> Self {
        Self {
            level,
            ..Self::default()
        }
    }

    /// The compression axis of a view.
    pub fn axis(&self, kind: ViewKind) -> Vector3<f64> {
        kind.axis(self.mlo_angle)
    }

    /// Half-thickness `h` of the ellipsoid along the compression axis of a view \[m\].
    pub fn half_thickness(&self, kind: ViewKind) -> f64 {
        let d = self.axis(kind);
        let [a, b, c] = self.semi_axes;
        ((a * d.x).powi(2) + (b * d.y).powi(2) + (c * d.z).powi(2)).sqrt()
    }

    /// Plate separation at load 1, `2 (h (1 - compression) - plate_offset)` \[m\].
    pub fn plate_separation(&self, kind: ViewKind) -> f64 {
        2.0 * (self.half_thickness(kind) * (1.0 - self.compression) - self.plate_offset)
    }

    /// The mesh (tricubic Hermite phantom).
    pub fn mesh(&self) -> Result<Mesh, StudyError> {
        let spec = PhantomSpec {
            semi_axes: self.semi_axes,
            ..PhantomSpec::level(self.part, self.level)
        };
        Ok(spec.build(ElementKind::Hermite)?)
    }

    /// Whether the part has a symmetry plane normal to a coordinate axis (0 = x, 2 = z).
    fn mirrored(&self, axis: usize) -> bool {
        match self.part {
            PhantomPart::Quarter => axis == 0 || axis == 2,
            PhantomPart::Half => axis == 2,
            PhantomPart::Full => false,
        }
    }

    /// The plates of a view (see the module documentation).
    pub fn plates(&self, kind: ViewKind) -> Result<Vec<PlateSpec>, StudyError> {
        let d = self.axis(kind);
        let mirror_axis = match kind {
            ViewKind::Cc => Some(2),
            ViewKind::Ml => Some(0),
            ViewKind::Mlo => None,
        };
        let mirrored = mirror_axis.is_some_and(|a| self.mirrored(a));
        if kind == ViewKind::Mlo && self.part != PhantomPart::Full {
            return Err(StudyError::Unsupported(format!(
                "the MLO view needs the full phantom ({:?} given): its symmetry planes do not hold for an oblique compression",
                self.part
            )));
        }
        let h = self.half_thickness(kind);
        let end = h * (1.0 - self.compression) - self.plate_offset;
        let plate = |sign: f64, name: &str| PlateSpec {
            name: format!("{}-{name}", kind.name()),
            normal: (-sign * d).into(),
            point: (sign * h * d).into(),
            travel: 0.0,
            to: Some((sign * end * d).into()),
            start_touching: true,
            size: None,
            t1: None,
            friction: self.friction,
        };
        let mut out = vec![plate(1.0, "upper")];
        if !mirrored {
            out.push(plate(-1.0, "lower"));
        }
        Ok(out)
    }

    /// Dirichlet conditions of a view: the chest wall and the part's symmetry planes.
    pub fn boundary(&self, kind: ViewKind) -> Vec<BoundaryCondition> {
        let along_plates = match self.chest_wall {
            ChestWall::SlidingInZ => true,
            ChestWall::Sliding => false,
            ChestWall::Auto => self.part == PhantomPart::Full,
        };
        let faces = String::from("chest_wall");
        // the full ML view's plates (normal x) leave z free: the wall slides along x there
        let value = match kind {
            ViewKind::Ml => [None, Some(0.0), Some(0.0)],
            ViewKind::Cc | ViewKind::Mlo => [Some(0.0), Some(0.0), None],
        };
        let mut out = vec![if along_plates {
            BoundaryCondition::Displacement { faces, value }
        } else {
            BoundaryCondition::Symmetry {
                faces,
                component: Some(1),
            }
        }];
        for (axis, faces) in [(0, "symmetry_x"), (2, "symmetry_z")] {
            if self.mirrored(axis) {
                out.push(BoundaryCondition::Symmetry {
                    faces: faces.into(),
                    component: None,
                });
            }
        }
        out
    }

    /// The mirror planes that extend the part to the whole breast.
    pub fn mirrors(&self) -> Vec<Mirror> {
        [0usize, 2]
            .into_iter()
            .filter(|&a| self.mirrored(a))
            .filter_map(|a| Mirror::coordinate(a, 0.0).ok())
            .collect()
    }

    /// The reference configuration with the mirrors.
    pub fn reference<'m>(&self, mesh: &'m Mesh) -> Result<Configuration<'m>, StudyError> {
        Ok(Configuration::reference(mesh).with_mirrors(self.mirrors())?)
    }

    /// Solve a view: mixed (exactly incompressible) neo-Hookean, the plates in contact.
    pub fn solve(&self, kind: ViewKind) -> Result<SolvedView, StudyError> {
        self.solve_observed(kind, &mut |_| {})
    }

    /// [`ModelSpec::solve`] with an observer of the solver's events.
    pub fn solve_observed(
        &self,
        kind: ViewKind,
        observer: &mut Observer<'_>,
    ) -> Result<SolvedView, StudyError> {
        let plates = self.plates(kind)?;
        let problem = self.problem(kind)?;
        let contact = ContactSet::new(&problem, &plates, &self.contact)?;
        let (state, report) = {
            let mut solver = Solver::new(&problem, vec![Box::new(contact)])?;
            let sol = solver.solve(observer).map_err(|f| StudyError::Solve {
                view: kind,
                message: f.error.to_string(),
            })?;
            (sol.state, sol.report)
        };
        let x = state.geometry(&problem);
        Ok(SolvedView {
            kind,
            spec: self.clone(),
            problem,
            state,
            x,
            report,
        })
    }
}

impl ModelSpec {
    /// The mechanics problem: mixed (exactly incompressible) neo-Hookean, the chest wall and
    /// symmetry conditions, the stiff tumour as a material region if there is one.
    pub fn problem(&self, kind: ViewKind) -> Result<Problem, StudyError> {
        let problem = Problem::new(
            self.mesh()?,
            Box::new(NeoHookean::new(self.c1)?),
            Incompressibility::Mixed,
            self.boundary(kind),
            None,
            vec![],
            self.solver.clone(),
        )?;
        if self.stiff_tumours.is_empty() {
            return Ok(problem);
        }
        let c1 = self.stiff_tumours[0].c1_ratio * self.c1;
        let mut regions = MaterialRegions::new().material(
            "tumour",
            MaterialSpec::NeoHookean { c1 },
            Incompressibility::Mixed,
        );
        for (k, t) in self.stiff_tumours.iter().enumerate() {
            let mut centre = t.centre;
            for axis in [0, 2] {
                if self.mirrored(axis) {
                    centre[axis] = centre[axis].abs();
                }
            }
            let sphere = Shape::Sphere {
                centre,
                radius: t.radius,
            };
            regions = regions.region(&format!("tumour {k}"), Selector::Within(sphere), "tumour");
        }
        Ok(problem.with_regions(regions)?)
    }
}

impl SolvedView {
    /// The reference volume of the stiff tumour material by quadrature (the Gauss points inside
    /// the spheres times their weights) \[m^3\]; `None` for a homogeneous model.
    pub fn tumour_volume(&self) -> Option<f64> {
        self.problem
            .tissues()
            .and_then(|t| t.reference_volumes().get(1).copied())
    }

    /// The deformed configuration with the mirrors.
    pub fn configuration(&self) -> Result<Configuration<'_>, StudyError> {
        Ok(Configuration::new(&self.problem.mesh, &self.x)?.with_mirrors(self.spec.mirrors())?)
    }

    /// The reference configuration with the mirrors.
    pub fn reference(&self) -> Result<Configuration<'_>, StudyError> {
        self.spec.reference(&self.problem.mesh)
    }
}
