//! The definition of a mechanics problem: mesh, material, incompressibility treatment, boundary
//! conditions, loads and solver settings. Everything here is plain data with serde, so that a
//! scene file can describe it; [`Problem::new`] validates it against the mesh.
//!
//! Units: SI throughout (m, Pa, N, kg/m^3, m/s^2).

use crate::MechanicsError;
use crate::error::ProblemField;
use mamma_hermite::{ElementKind, Mesh, VolumeQuadrature};
use mamma_material::{Hyperelastic, VolumetricForm, VolumetricPenalty};
use serde::{Deserialize, Serialize};

/// How incompressibility is imposed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "mode", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Incompressibility {
    /// Exactly incompressible, mixed displacement-pressure: the hydrostatic pressure `p` is a
    /// separate field (trilinear, continuous, on the nodes for Hermite meshes; constant per
    /// element for trilinear meshes) and `J = 1` holds weakly, `int q (J - 1) dV = 0` for every
    /// pressure test function `q`. Stress `S = S_iso - p J C^-1` (`p > 0` in compression).
    #[default]
    Mixed,
    /// The mixed formulation plus a stabilising quadratic penalty `kappa/2 (J - 1)^2`,
    /// `kappa = kappa_over_mu * mu0` (an augmented Lagrangian): the pressure still enforces
    /// `int q (J - 1) dV = 0` exactly, the penalty damps the point-wise deviations of `J` that a
    /// trilinear pressure leaves on coarse Hermite meshes. An exactly incompressible solution is
    /// unchanged by it.
    StabilisedMixed {
        /// Penalty modulus over the initial shear modulus (e.g. 10 to 100).
        kappa_over_mu: f64,
    },
    /// Nearly incompressible: `W = W_iso + U(J)` with bulk modulus `kappa = kappa_over_mu * mu0`.
    Penalty {
        /// Bulk modulus over the initial shear modulus of the law (e.g. 1000).
        kappa_over_mu: f64,
        /// The volumetric function (default Simo-Taylor, which stays convex as `J -> 0`).
        #[serde(default = "default_form")]
        form: VolumetricForm,
    },
}

fn default_form() -> VolumetricForm {
    VolumetricForm::SimoTaylor
}

/// A Dirichlet condition on the Hermite (or Lagrange) dofs of a named face set.
///
/// The dofs that determine a field's trace on a face are the node values and the in-face
/// derivatives; the derivatives across the face stay free (see
/// [`Mesh::face_trace_dofs`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum BoundaryCondition {
    /// `u = 0` on the faces (values and in-face derivatives of all components fixed).
    Fixed {
        /// Face set name.
        faces: String,
    },
    /// A symmetry plane: the normal component of `u` and its in-face derivatives are zero. The
    /// faces must be planar and normal to a coordinate axis, which is detected (or given).
    Symmetry {
        /// Face set name.
        faces: String,
        /// The constrained component (0 = x, 1 = y, 2 = z); detected from the face normal when
        /// omitted.
        #[serde(default)]
        component: Option<usize>,
    },
    /// A mirror-symmetry plane of a C1 body: [`BoundaryCondition::Symmetry`] and, in addition,
    /// `d u_t / d n = 0`, the derivatives across the plane of the two tangential components held
    /// at zero (at the nodes on the plane: every derivative dof with an across-plane direction,
    /// cross derivatives included). This is what a mirrored full Hermite mesh has by symmetry; a
    /// plain symmetry plane leaves it natural (met only weakly), and a coarse mesh can then fold
    /// its skin over the plane (docs/mesh.md, "A fold between the Gauss points"). Exact when the
    /// mesh meets the plane at right angles (the across derivatives normal to it: the phantom's
    /// within 2.6 % at level 1); otherwise it keeps the reference's small tangential part.
    Mirror {
        /// Face set name.
        faces: String,
        /// The normal component (0 = x, 1 = y, 2 = z); detected from the face normal when
        /// omitted.
        #[serde(default)]
        component: Option<usize>,
    },
    /// A uniform prescribed displacement \[m\] of the given components, ramped linearly with the
    /// load factor; components given as `None` stay free.
    Displacement {
        /// Face set name.
        faces: String,
        /// Final displacement per component \[m\]; in a scene file a free component is the
        /// string `"free"` (TOML has no null), e.g. `value = [-0.03, "free", "free"]`.
        #[serde(with = "free_components")]
        value: [Option<f64>; 3],
    },
}

/// Serde form of `[Option<f64>; 3]` for scene files: a number, or `"free"` (also `null` in JSON)
/// for a component that is not prescribed. Serialised with `"free"`, which TOML and JSON both hold.
mod free_components {
    use serde::de::{self, Deserializer, SeqAccess, Visitor};
    use serde::ser::{SerializeSeq, Serializer};

    pub fn serialize<S: Serializer>(v: &[Option<f64>; 3], s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(3))?;
        for c in v {
            match c {
                Some(x) => seq.serialize_element(x)?,
                None => seq.serialize_element("free")?,
            }
        }
        seq.end()
    }

    /// One component: a number, a word (only `"free"` is valid), or null.
    enum Component {
        Number(f64),
        Word(String),
        Null,
    }

    impl<'de> serde::Deserialize<'de> for Component {
        fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            struct V;
            impl Visitor<'_> for V {
                type Value = Component;
                fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                    f.write_str("a number [m] or \"free\"")
                }
                fn visit_f64<E: de::Error>(self, v: f64) -> Result<Component, E> {
                    Ok(Component::Number(v))
                }
                fn visit_i64<E: de::Error>(self, v: i64) -> Result<Component, E> {
                    Ok(Component::Number(v as f64))
                }
                fn visit_u64<E: de::Error>(self, v: u64) -> Result<Component, E> {
                    Ok(Component::Number(v as f64))
                }
                fn visit_str<E: de::Error>(self, v: &str) -> Result<Component, E> {
                    Ok(Component::Word(v.to_string()))
                }
                fn visit_unit<E: de::Error>(self) -> Result<Component, E> {
                    Ok(Component::Null)
                }
                fn visit_none<E: de::Error>(self) -> Result<Component, E> {
                    Ok(Component::Null)
                }
            }
            d.deserialize_any(V)
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<[Option<f64>; 3], D::Error> {
        struct Three;
        impl<'de> Visitor<'de> for Three {
            type Value = [Option<f64>; 3];
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("an array of 3 components, each a number [m] or \"free\"")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                let mut out = [None; 3];
                for (i, slot) in out.iter_mut().enumerate() {
                    let c: Component = seq
                        .next_element()?
                        .ok_or_else(|| de::Error::invalid_length(i, &self))?;
                    *slot = match c {
                        Component::Number(x) => Some(x),
                        Component::Word(w) if w == "free" => None,
                        Component::Word(w) => {
                            return Err(de::Error::custom(format!(
                                "component {i} is \"{w}\": expected a number [m] or \"free\""
                            )));
                        }
                        Component::Null => None,
                    };
                }
                if seq.next_element::<de::IgnoredAny>()?.is_some() {
                    return Err(de::Error::invalid_length(4, &self));
                }
                Ok(out)
            }
        }
        d.deserialize_seq(Three)
    }
}

impl BoundaryCondition {
    /// The face set the condition applies to.
    pub fn faces(&self) -> &str {
        match self {
            BoundaryCondition::Fixed { faces }
            | BoundaryCondition::Symmetry { faces, .. }
            | BoundaryCondition::Mirror { faces, .. }
            | BoundaryCondition::Displacement { faces, .. } => faces,
        }
    }
}

/// Gravity: a dead body force `rho g` per reference volume, ramped with the load factor.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gravity {
    /// Density \[kg/m^3\].
    pub density: f64,
    /// Acceleration vector \[m/s^2\], e.g. `[0, 9.81, 0]` for the prone breast hanging along +y.
    pub acceleration: [f64; 3],
}

/// A dead surface traction \[Pa = N/m^2 of reference area\] on a face set, ramped with the load
/// factor. A pressure `pi` is the traction `-pi N0` with `N0` the reference outward normal; use
/// [`Traction::pressure`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Traction {
    /// Face set name.
    pub faces: String,
    /// Traction vector \[Pa\]; ignored when `pressure` is given.
    #[serde(default)]
    pub traction: [f64; 3],
    /// Dead pressure \[Pa\] on the reference normal (positive pushes inwards).
    #[serde(default)]
    pub pressure: Option<f64>,
}

impl Traction {
    /// A dead pressure load.
    pub fn pressure(faces: &str, pressure: f64) -> Self {
        Self {
            faces: faces.into(),
            traction: [0.0; 3],
            pressure: Some(pressure),
        }
    }
}

/// Newton variant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum NewtonKind {
    /// New tangent and factorisation every iteration (quadratic convergence).
    #[default]
    Full,
    /// Reuse the last factorisation while it contracts the residual fast enough (linear
    /// convergence, cheaper iterations). Not while the tangent is non-symmetric (frictional
    /// slip): there every iteration is a full one.
    Modified,
}

/// Flops of one numeric factorisation from which [`FactorParallelism::Auto`] factorises in
/// parallel: 10 GFLOP, between the level-1 phantom (1.9 GFLOP: a second thread saves about
/// 25 ms per factorisation, within the noise of a whole run, and staying sequential keeps the
/// example scenes bitwise the same on any thread count) and level 2 (105 GFLOP: 4.5 s -> 2.7 s
/// on 2 threads; docs/performance.md, "Ordering").
pub const PARALLEL_FACTOR_FLOPS: f64 = 1e10;

/// Whether the sparse factorisation runs on the thread pool ([`SolverSettings`]'s
/// `parallel_factorization`). Scene syntax: `true` ([`Self::On`]), `false` ([`Self::Off`]) or
/// `"auto"`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum FactorParallelism {
    /// Sequential: the same answer, bit for bit, on any thread count.
    Off,
    /// On the solver's threads at any size.
    On,
    /// On the solver's threads when one factorisation needs at least
    /// [`PARALLEL_FACTOR_FLOPS`] (known after the symbolic analysis, before any numeric work),
    /// else sequential. A deterministic choice: it depends on the mesh and the ordering only.
    #[default]
    Auto,
}

impl FactorParallelism {
    /// Whether a factorisation of `flops` runs in parallel.
    pub fn parallel_for(self, flops: f64) -> bool {
        match self {
            Self::Off => false,
            Self::On => true,
            Self::Auto => flops >= PARALLEL_FACTOR_FLOPS,
        }
    }
}

/// The scene spelling of [`FactorParallelism`]: a bool, or the word `"auto"`.
#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum FactorParallelismRepr {
    Flag(bool),
    Word(FactorParallelismWord),
}

#[derive(Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum FactorParallelismWord {
    Auto,
}

impl Serialize for FactorParallelism {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Self::Off => FactorParallelismRepr::Flag(false),
            Self::On => FactorParallelismRepr::Flag(true),
            Self::Auto => FactorParallelismRepr::Word(FactorParallelismWord::Auto),
        }
        .serialize(s)
    }
}

impl<'de> Deserialize<'de> for FactorParallelism {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Ok(match FactorParallelismRepr::deserialize(d)? {
            FactorParallelismRepr::Flag(false) => Self::Off,
            FactorParallelismRepr::Flag(true) => Self::On,
            FactorParallelismRepr::Word(FactorParallelismWord::Auto) => Self::Auto,
        })
    }
}

/// How a non-symmetric tangent (the consistent linearisation of frictional slip) is solved.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum NonSymmetricSolver {
    /// GMRES on the full tangent, right-preconditioned by the `LDL^T` factorisation of its
    /// symmetric part (`crate::krylov`): the exact Newton step at the frictionless solve's
    /// factorisation cost; falls back to [`NonSymmetricSolver::Lu`] for an iteration where GMRES
    /// does not meet its tolerance in 100 iterations.
    #[default]
    SymmetricPartGmres,
    /// Sparse LU of the full tangent (faer, COLAMD ordering, partial pivoting).
    Lu,
}

/// The starting point of a load step's Newton iteration.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Predictor {
    /// The linearised (consistent) predictor: one solve with the prescribed increments on the
    /// right-hand side, `K_fc du_c`, from the last converged state (the first iteration of a
    /// displacement-driven step); without prescribed increments Newton starts from the last
    /// converged state.
    #[default]
    Linearised,
    /// Linear extrapolation in the load factor from the last two converged states,
    /// `z = z_n + (dlam_new / dlam_n) (z_n - z_(n-1))`, prescribed dofs at their new values; no
    /// solve. The first step (one converged state) and a prediction that inverts an element
    /// fall back to the linearised predictor, and so does every step of a problem with a
    /// path-dependent contribution ([`crate::Contribution::path_dependent`], frictional
    /// contact): there the extrapolated state starts Newton farther from the step's
    /// equilibrium than the last converged one (the phantom CC at level 1 with friction 0.1,
    /// 0.2, 0.3: 104, 73, 44 Newton iterations instead of 139, 95, 124; docs/contact.md,
    /// "No extrapolating predictor under friction"). There, a step that fails from the last
    /// converged state is retried once at the same size from the extrapolation before it is
    /// halved (slip-dominated steps, such as the phantom ML compression at level 2, converge
    /// from there: docs/contact.md, "A failed frictional step retries from the extrapolation").
    Extrapolate,
}

/// Which accepted load steps are checked for a fold between the Gauss points
/// ([`crate::State::smallest_det_f`] on the [`crate::FOLD_CHECK_POINTS`] lattice) before the
/// solver moves on. A step whose state has det F <= 0 somewhere on that lattice is rejected with
/// [`crate::MechanicsError::FoldedStep`] and cut back, like a step that inverts an element at a
/// Gauss point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum FoldCheck {
    /// No check at acceptance (the summary still reports the final state's smallest det F).
    Off,
    /// The steps accepted at a loosened tolerance (`step_tolerance`): the residual they leave
    /// in the next step's start state can lead it onto a folded branch that the fully converged
    /// path avoids. A scene without `step_tolerance` is not affected.
    #[default]
    LooseSteps,
    /// Every accepted step, the final load included: a solve that can only reach the load
    /// folded then ends with the step too small, the fold as its cause, instead of a folded
    /// answer with a warning.
    EveryStep,
}

/// Fill-reducing ordering of the factorisation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Ordering {
    /// Approximate minimum degree on the node graph.
    Amd,
    /// Geometric nested dissection of the node graph (coordinate bisection, AMD on the leaves).
    NestedDissection,
    /// Nested dissection of the node graph by METIS's multilevel bisection with minimum vertex
    /// separators, AMD on leaves of [`crate::ordering::MULTILEVEL_LEAF_NODES`] nodes. The
    /// default: 0.81x (level 2), 0.53x (level 3) and 0.44x (level 4) the flops of AMD on the
    /// phantom (docs/performance.md).
    #[default]
    MultilevelNestedDissection,
}

/// How the Newton tangent is computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum TangentKind {
    /// The consistent analytic tangent (material + geometric + pressure coupling).
    #[default]
    Analytic,
    /// Central finite differences of the element residual, element by element (the seed's
    /// eq. 9, done locally: `2 n` element residuals per element, not global residuals).
    FiniteDifference,
}

fn default_tolerance() -> f64 {
    1e-10
}
fn default_stall() -> f64 {
    1e-6
}
fn default_max_iterations() -> usize {
    25
}
fn default_true() -> bool {
    true
}
fn default_steps() -> usize {
    4
}
/// The default of [`SolverSettings::stability_cutbacks`]: off. The guard changes the load path
/// and its cost: every mixed Hermite block of the stability sweep gains unstable directions that
/// no step size avoids (the discrete saddle of docs/mechanics.md, "Stability of the
/// equilibrium") and would spend the whole budget, 3 -> 6-9 load steps; the clamped slender
/// columns would move to their buckled branch. So it is opt-in; the example phantom
/// compressions set 4, the fewest that take the fitted ptotic breast between CC plates
/// (`examples/scenes/ptotic-cc.toml`) to its stable equilibrium.
pub const DEFAULT_STABILITY_CUTBACKS: usize = 0;

fn default_stability_cutbacks() -> usize {
    DEFAULT_STABILITY_CUTBACKS
}
fn default_min_step() -> f64 {
    1e-4
}
fn default_max_step() -> f64 {
    1.0
}

/// Newton and load-stepping settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSettings {
    /// Relative residual tolerance: the displacement residual must fall below
    /// `tolerance * mu0 * V0^(2/3)` \[N\] and the constraint residual below `tolerance * V0`
    /// \[m^3\]. Default 1e-10.
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
    /// Stagnation tolerance: when the iterates stop making progress (the displacement residual
    /// has not halved over the last three iterations, typically a contact point sitting on the
    /// kink between touching and separating), the step is accepted if the residuals are below
    /// `stall_tolerance` times the scales. Default 1e-6 (0 disables).
    #[serde(default = "default_stall")]
    pub stall_tolerance: f64,
    /// Relative residual tolerance of the load steps before the final load, in place of
    /// `tolerance` (same scales), when no contribution carries history between steps
    /// ([`crate::Contribution::path_dependent`]: frictional contact does). Such steps only lead
    /// the way to the final load (frictionless contact augments there only), so their
    /// equilibrium need only be close enough to predict the next step; the final load and the
    /// must-points (their states are outputs) still converge to `tolerance`. The step growth
    /// counts the iterations a loose step would still have needed to reach `tolerance`
    /// ([`crate::solver::quadratic_iterations_to`]), so the step sizes are those of
    /// `tolerance`. Where the equilibrium is not unique (a compression that can fold) the
    /// residual left in a step's start state can still change the path, and with it the answer:
    /// the default [`FoldCheck::LooseSteps`] cuts back a loose step that folds between the Gauss
    /// points, and [`SolverSettings::stability_cutbacks`], where set, one that gains unstable
    /// directions (without it the loose CC 50 % path fails where the tight one converges:
    /// docs/performance.md, "A fold check on loose steps"). Default none: `tolerance` at every
    /// step; the example compressions set 1e-4 with the guard.
    #[serde(default)]
    pub step_tolerance: Option<f64>,
    /// Which accepted steps are checked for a fold between the Gauss points and cut back if
    /// folded. Default the loosely converged steps only ([`FoldCheck::LooseSteps`]).
    #[serde(default)]
    pub fold_check: FoldCheck,
    /// Cut-backs a solve may spend on gains of unstable directions. A converged step whose
    /// tangent has more unstable directions ([`crate::solver::StepReport::unstable_directions`])
    /// than the last accepted step's is rejected with [`crate::MechanicsError::StabilityLost`]
    /// and retried at half the increment while this budget lasts: the path then crosses the
    /// bifurcation in small steps, which lets Newton follow the stable branch where the large
    /// step jumped past it onto an unstable one. Once the budget is spent, or where the halved
    /// step would fall below `min_step`, a gain is accepted (a path that is unstable by itself,
    /// a genuine limit point), so the guard costs at most this many converged steps per solve.
    /// It never rejects a step for good. The smaller steps it asks for can meet a critical point
    /// that the large step jumped over, where Newton fails: when a step then fails at
    /// `min_step`, the guard is released and the solve goes on from the last converged state
    /// with the increment the guard first rejected, unchecked
    /// ([`crate::solver::SolveReport::stability_guard_released`]; the block with a stiff
    /// inclusion of `crates/workflow/tests/stability_guard.rs` ends so on a stable equilibrium
    /// at 38.46 N, where the unguarded solve ends on an unstable one at 40.64 N). Steps with no
    /// known count (frictional contact) are not checked. 0 disables. Default
    /// [`DEFAULT_STABILITY_CUTBACKS`] (off).
    #[serde(default = "default_stability_cutbacks")]
    pub stability_cutbacks: usize,
    /// Newton iterations per load step before a cut-back. Default 25.
    #[serde(default = "default_max_iterations")]
    pub max_iterations: usize,
    /// Backtracking line search on the residual norm. Default on.
    #[serde(default = "default_true")]
    pub line_search: bool,
    /// Tangent computation. Default analytic.
    #[serde(default)]
    pub tangent: TangentKind,
    /// Initial number of load steps (the first step is `1 / load_steps`). Default 4.
    #[serde(default = "default_steps")]
    pub load_steps: usize,
    /// The first load increment, overriding `1 / load_steps` (e.g. the `largest_step` of a
    /// previous similar solve). Default none.
    #[serde(default)]
    pub initial_step: Option<f64>,
    /// Load factors in (0, 1) that steps must land on exactly (outputs at intermediate loads;
    /// their states are returned in `Solution::checkpoints`). Default none.
    #[serde(default)]
    pub must_points: Vec<f64>,
    /// How each load step's Newton iteration starts. Default linearised.
    #[serde(default)]
    pub predictor: Predictor,
    /// Smallest load step before giving up. Default 1e-4.
    #[serde(default = "default_min_step")]
    pub min_step: f64,
    /// Largest load step. Default 1.
    #[serde(default = "default_max_step")]
    pub max_step: f64,
    /// Gauss points per direction; default 4 for Hermite, 2 for trilinear elements.
    #[serde(default)]
    pub quadrature: Option<usize>,
    /// Worker threads for assembly (and factorisation when `parallel_factorization`); 0 = the
    /// ambient rayon pool.
    #[serde(default)]
    pub threads: usize,
    /// Full Newton (a new tangent and factorisation every iteration) or modified Newton (reuse the
    /// factorisation while it contracts the residual by 4x per iteration). Default full.
    #[serde(default)]
    pub newton: NewtonKind,
    /// Fill-reducing ordering of the mesh nodes for the factorisation (each node then expanded to
    /// its unknowns). Default the multilevel nested dissection (METIS bisection): on the phantom
    /// it needs 0.81x, 0.53x and 0.44x the flops of AMD at levels 2, 3 and 4
    /// (docs/performance.md).
    #[serde(default)]
    pub ordering: Ordering,
    /// Whether the sparse factorisation (and its triangular solves) run on the thread pool too.
    /// faer's parallel supernodal updates do not sum in a fixed order, so a parallel
    /// factorisation makes the last bits depend on the thread count (about 1e-14 relative in the
    /// plate force at level 2), while a given thread count still repeats bit for bit. Default
    /// [`FactorParallelism::Auto`]: parallel from [`PARALLEL_FACTOR_FLOPS`] up (the level-2
    /// phantom, 105 GFLOP: 1.6x faster factorisation, 1.5-1.6x faster runs on 2 threads),
    /// sequential below (level 1: bitwise the same on any thread count). In a scene: `true`,
    /// `false` or `"auto"`.
    #[serde(default)]
    pub parallel_factorization: FactorParallelism,
    /// How a non-symmetric tangent (frictional slip) is solved. Default GMRES preconditioned by
    /// the symmetric part's `LDL^T` (docs/contact.md, "The non-symmetric tangent").
    #[serde(default)]
    pub nonsymmetric: NonSymmetricSolver,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            tolerance: default_tolerance(),
            stall_tolerance: default_stall(),
            step_tolerance: None,
            fold_check: FoldCheck::default(),
            stability_cutbacks: default_stability_cutbacks(),
            max_iterations: default_max_iterations(),
            line_search: true,
            tangent: TangentKind::Analytic,
            load_steps: default_steps(),
            initial_step: None,
            must_points: Vec::new(),
            predictor: Predictor::default(),
            min_step: default_min_step(),
            max_step: default_max_step(),
            quadrature: None,
            threads: 0,
            ordering: Ordering::default(),
            newton: NewtonKind::default(),
            parallel_factorization: FactorParallelism::default(),
            nonsymmetric: NonSymmetricSolver::default(),
        }
    }
}

/// Fewest Gauss points per direction for a tricubic Hermite element: its material stiffness has
/// rank at most `6 q^3` against 186 non-rigid displacement modes, so with 2 points (rank 48) every
/// element has more than 130 zero-energy (hourglass) modes and a solve "converges" to an
/// element inverted between its Gauss points (docs/trade.md, the block at quadrature 2); with 3
/// (rank 162) neighbours and supports hold the remaining modes (docs/performance.md,
/// "Quadrature").
pub const MIN_HERMITE_QUADRATURE: usize = 3;

/// Fewest Gauss points per direction for a trilinear element: with 1 point its stiffness has rank
/// 6 against 18 non-rigid modes (the hourglass modes of reduced integration, held by nothing here).
pub const MIN_LAGRANGE_QUADRATURE: usize = 2;

/// Refuse a volume quadrature that leaves an element of `kind` with zero-energy modes.
fn check_quadrature_rank(kind: ElementKind, q: usize) -> Result<(), MechanicsError> {
    let (min, element) = match kind {
        ElementKind::Hermite => (MIN_HERMITE_QUADRATURE, "tricubic Hermite"),
        ElementKind::Lagrange => (MIN_LAGRANGE_QUADRATURE, "trilinear"),
    };
    if q >= min {
        return Ok(());
    }
    Err(MechanicsError::InvalidField {
        field: ProblemField::Solver("quadrature"),
        value: q.to_string(),
        reason: format!(
            "{element} elements need at least {min} Gauss points per direction: with fewer each element has zero-energy (hourglass) modes and the solve can converge to a state inverted between its Gauss points"
        ),
    })
}

impl SolverSettings {
    /// The first load increment: `initial_step`, else `1 / load_steps`, capped by `max_step`.
    pub fn first_step(&self) -> f64 {
        self.initial_step
            .unwrap_or(1.0 / self.load_steps as f64)
            .min(self.max_step)
    }

    fn validate(&self) -> Result<(), MechanicsError> {
        let bad = |name: &'static str, value: String, reason: &str| MechanicsError::InvalidField {
            field: ProblemField::Solver(name),
            value,
            reason: reason.into(),
        };
        if !(self.tolerance.is_finite() && self.tolerance > 0.0 && self.tolerance < 1.0) {
            return Err(bad(
                "tolerance",
                self.tolerance.to_string(),
                "must be in (0, 1)",
            ));
        }
        if !(self.stall_tolerance.is_finite()
            && self.stall_tolerance >= 0.0
            && self.stall_tolerance < 1.0)
        {
            return Err(bad(
                "stall_tolerance",
                self.stall_tolerance.to_string(),
                "must be in [0, 1)",
            ));
        }
        if let Some(t) = self.step_tolerance
            && !(t.is_finite() && t > 0.0 && t < 1.0)
        {
            return Err(bad("step_tolerance", t.to_string(), "must be in (0, 1)"));
        }
        if self.max_iterations == 0 {
            return Err(bad("max_iterations", "0".into(), "must be at least 1"));
        }
        if self.load_steps == 0 {
            return Err(bad("load_steps", "0".into(), "must be at least 1"));
        }
        if !(self.min_step.is_finite() && self.min_step > 0.0 && self.min_step <= self.max_step) {
            return Err(bad(
                "min_step",
                self.min_step.to_string(),
                "must be > 0 and <= max_step",
            ));
        }
        if !(self.max_step.is_finite() && self.max_step > 0.0 && self.max_step <= 1.0) {
            return Err(bad(
                "max_step",
                self.max_step.to_string(),
                "must be in (0, 1]",
            ));
        }
        if let Some(h) = self.initial_step
            && !(h.is_finite() && h >= self.min_step && h <= 1.0)
        {
            return Err(bad(
                "initial_step",
                h.to_string(),
                "must be in [min_step, 1]",
            ));
        }
        if let Some(m) = self
            .must_points
            .iter()
            .find(|m| !(m.is_finite() && **m > 0.0 && **m < 1.0))
        {
            return Err(bad("must_points", m.to_string(), "must be in (0, 1)"));
        }
        if let Some(q) = self.quadrature
            && (q == 0 || q > 16)
        {
            return Err(bad("quadrature", q.to_string(), "must be between 1 and 16"));
        }
        Ok(())
    }
}

/// A dead body force density \[N/m^3 of reference volume\] as a function of the reference
/// position, for manufactured solutions and non-uniform loads (not part of scene files).
#[derive(Clone)]
pub struct BodyForce(pub std::sync::Arc<dyn Fn([f64; 3]) -> [f64; 3] + Send + Sync>);

impl std::fmt::Debug for BodyForce {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("BodyForce(..)")
    }
}

/// A complete mechanics problem.
#[derive(Debug)]
pub struct Problem {
    /// The mesh (reference configuration).
    pub mesh: Mesh,
    /// The isochoric constitutive law (the default material when there are regions).
    pub material: Box<dyn Hyperelastic>,
    /// Incompressibility treatment (of the default material when there are regions).
    pub incompressibility: Incompressibility,
    /// Dirichlet conditions.
    pub boundary_conditions: Vec<BoundaryCondition>,
    /// Gravity, if any (no gravity term is computed otherwise).
    pub gravity: Option<Gravity>,
    /// Dead surface tractions.
    pub tractions: Vec<Traction>,
    /// Solver settings.
    pub settings: SolverSettings,
    /// A body force field in addition to gravity, ramped with the load factor.
    pub body_force: Option<BodyForce>,
    pub(crate) quadrature: VolumeQuadrature,
    pub(crate) penalty: Option<VolumetricPenalty>,
    /// Material regions ([`Problem::with_regions`]); `None`: the law holds everywhere.
    pub(crate) tissues: Option<crate::regions::TissueMap>,
}

/// A builder of a [`Problem`]: the mesh and the law are required; the rest defaults to mixed u-p
/// (exactly incompressible), no Dirichlet conditions, no gravity, no tractions and the default
/// [`SolverSettings`]. [`ProblemBuilder::build`] validates as [`Problem::new`] does.
///
/// ```
/// use mamma_hermite::{ElementKind, PhantomPart, PhantomSpec};
/// use mamma_material::MaterialSpec;
/// use mamma_mechanics::{BoundaryCondition, Gravity, Problem};
///
/// let mesh = PhantomSpec::level(PhantomPart::Quarter, 1).build(ElementKind::Hermite)?;
/// let law = MaterialSpec::NeoHookean { c1: 426.0 }.build()?;
/// let problem = Problem::builder(mesh, law)
///     .boundary(BoundaryCondition::Fixed { faces: "chest_wall".into() })
///     .gravity(Gravity { density: 1000.0, acceleration: [0.0, 9.81, 0.0] })
///     .build()?;
/// assert_eq!(problem.boundary_conditions.len(), 1);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct ProblemBuilder {
    mesh: Mesh,
    material: Box<dyn Hyperelastic>,
    incompressibility: Incompressibility,
    boundary_conditions: Vec<BoundaryCondition>,
    gravity: Option<Gravity>,
    tractions: Vec<Traction>,
    settings: SolverSettings,
}

impl ProblemBuilder {
    /// The incompressibility treatment.
    pub fn incompressibility(mut self, incompressibility: Incompressibility) -> Self {
        self.incompressibility = incompressibility;
        self
    }

    /// Add a Dirichlet condition.
    pub fn boundary(mut self, condition: BoundaryCondition) -> Self {
        self.boundary_conditions.push(condition);
        self
    }

    /// Add Dirichlet conditions.
    pub fn boundaries(mut self, conditions: impl IntoIterator<Item = BoundaryCondition>) -> Self {
        self.boundary_conditions.extend(conditions);
        self
    }

    /// Gravity (replacing any set before); `None` for none.
    pub fn gravity(mut self, gravity: impl Into<Option<Gravity>>) -> Self {
        self.gravity = gravity.into();
        self
    }

    /// Add dead tractions or pressures.
    pub fn tractions(mut self, tractions: impl IntoIterator<Item = Traction>) -> Self {
        self.tractions.extend(tractions);
        self
    }

    /// The solver settings.
    pub fn settings(mut self, settings: SolverSettings) -> Self {
        self.settings = settings;
        self
    }

    /// Validate and build the problem.
    pub fn build(self) -> Result<Problem, MechanicsError> {
        Problem::new(
            self.mesh,
            self.material,
            self.incompressibility,
            self.boundary_conditions,
            self.gravity,
            self.tractions,
            self.settings,
        )
    }
}

impl Problem {
    /// A [`ProblemBuilder`] for the mesh and the isochoric law.
    pub fn builder(mesh: Mesh, material: Box<dyn Hyperelastic>) -> ProblemBuilder {
        ProblemBuilder {
            mesh,
            material,
            incompressibility: Incompressibility::default(),
            boundary_conditions: Vec::new(),
            gravity: None,
            tractions: Vec::new(),
            settings: SolverSettings::default(),
        }
    }

    /// Assemble and validate a problem definition (all seven parts given; [`Problem::builder`]
    /// names them).
    pub fn new(
        mesh: Mesh,
        material: Box<dyn Hyperelastic>,
        incompressibility: Incompressibility,
        boundary_conditions: Vec<BoundaryCondition>,
        gravity: Option<Gravity>,
        tractions: Vec<Traction>,
        settings: SolverSettings,
    ) -> Result<Self, MechanicsError> {
        settings.validate()?;
        for (index, bc) in boundary_conditions.iter().enumerate() {
            mesh.face_set(bc.faces())?;
            if let BoundaryCondition::Displacement { value, .. } = bc {
                for v in value.iter().flatten() {
                    if !v.is_finite() {
                        return Err(MechanicsError::InvalidField {
                            field: ProblemField::DisplacementValue { index },
                            value: v.to_string(),
                            reason: "must be finite".into(),
                        });
                    }
                }
            }
            if let BoundaryCondition::Symmetry {
                component: Some(c), ..
            }
            | BoundaryCondition::Mirror {
                component: Some(c), ..
            } = bc
                && *c > 2
            {
                return Err(MechanicsError::InvalidField {
                    field: ProblemField::SymmetryComponent { index },
                    value: c.to_string(),
                    reason: "must be 0, 1 or 2".into(),
                });
            }
        }
        for (index, t) in tractions.iter().enumerate() {
            mesh.face_set(&t.faces)?;
            let vals: Vec<f64> = t.traction.iter().copied().chain(t.pressure).collect();
            if vals.iter().any(|v| !v.is_finite()) {
                let pressure = t.pressure.is_some_and(|p| !p.is_finite());
                return Err(MechanicsError::InvalidField {
                    field: ProblemField::Traction { index, pressure },
                    value: format!("{vals:?}"),
                    reason: "must be finite".into(),
                });
            }
        }
        if let Some(g) = &gravity
            && (!(g.density.is_finite() && g.density > 0.0)
                || g.acceleration.iter().any(|a| !a.is_finite()))
        {
            return Err(MechanicsError::InvalidField {
                field: ProblemField::Gravity {
                    density: !(g.density.is_finite() && g.density > 0.0),
                },
                value: format!("{g:?}"),
                reason: "density must be > 0 and the acceleration finite".into(),
            });
        }
        let penalty = incompressibility.penalty_for(material.shear_modulus())?;
        let q = settings.quadrature.unwrap_or(match mesh.kind() {
            ElementKind::Hermite => 4,
            ElementKind::Lagrange => 2,
        });
        check_quadrature_rank(mesh.kind(), q)?;
        let quadrature = VolumeQuadrature::gauss(q)?;
        mesh.check_orientation(&quadrature)?;
        Ok(Self {
            mesh,
            material,
            incompressibility,
            boundary_conditions,
            gravity,
            tractions,
            settings,
            body_force: None,
            quadrature,
            penalty,
            tissues: None,
        })
    }

    /// Add a body-force field (dead load per reference volume, ramped with the load factor).
    pub fn with_body_force(mut self, f: BodyForce) -> Self {
        self.body_force = Some(f);
        self
    }

    /// The volume quadrature used for element integrals.
    pub fn quadrature(&self) -> &VolumeQuadrature {
        &self.quadrature
    }

    /// The volumetric penalty of the default material's incompressibility treatment, if any
    /// (per point: [`Problem::law_at`]).
    pub fn penalty(&self) -> Option<&VolumetricPenalty> {
        self.penalty.as_ref()
    }

    /// True when the problem has a pressure field: the default material or any region's material
    /// is mixed (or stabilised mixed).
    pub fn is_mixed(&self) -> bool {
        let n = self.tissues.as_ref().map_or(1, |m| m.names().len());
        (0..n).any(|t| self.law_of(t).mixed)
    }
}
