//! Generic verification harness for constitutive laws, penalties and pressure terms.
//!
//! This module is public so that a law added elsewhere (implementing
//! [`crate::InvariantLaw`] or [`Hyperelastic`] directly) can be verified exactly as the
//! built-in ones:
//!
//! ```
//! use mamma_material::{NeoHookean, testing};
//! let report = testing::check_law(&NeoHookean::new(426.0)?); // panics on failure
//! println!("{report}");
//! # Ok::<(), mamma_material::MaterialError>(())
//! ```
//!
//! # What is checked
//!
//! On every deformation of [`standard_deformations`] (identity, uniaxial 50 % compression
//! with `J = 1` and with `J != 1`, 3x stretch, simple shear 0.5 and 1, seeded random
//! well-conditioned F, the extremes `lambda = 0.2` and `lambda = 5`, a pure dilatation and
//! a general compressible stretch):
//!
//! * **stress** `S` equals the finite-difference derivative of `W` with respect to the
//!   Green-Lagrange strain E (`= 2 dW/dC`), error scaled by `max|S| + mu`;
//! * **tangent** `D` equals the finite-difference derivative of `S` with respect to the
//!   six Voigt strain components (engineering shear), error scaled by `max|D| + mu`;
//! * **symmetry**: `S = S^T` (to roundoff), `D = D^T` (major symmetry, to roundoff), the
//!   finite-difference tangent is major-symmetric (to FD accuracy) and the full
//!   fourth-order FD tensor has the first minor symmetry (`dS_IJ = dS_JI` under every
//!   perturbation; the second one holds by construction, the energy seeing only sym(E));
//! * **consistency**: `stress()` equals the stress returned by `stress_and_tangent()`;
//! * **objectivity**: for seeded random rotations Q, `W(QF) = W(F)`, `S(QF) = S(F)`,
//!   `D(QF) = D(F)` and `sigma(QF) = Q sigma(F) Q^T`;
//! * **finiteness**: no NaN or infinity in W, S, D at any evaluated state;
//! * **isochoric laws** ([`HarnessConfig::isochoric`]): `W(I) = 0`, `S(I) = 0`,
//!   `S(alpha I) = 0` (pure dilatation), `S : C = 0` (deviatoric Cauchy stress) at every
//!   state, and the reference tangent equals `2 mu0 (II - I (x) I / 3)` with `mu0` the
//!   declared [`Hyperelastic::shear_modulus`].
//!
//! Finite differences use the fourth-order five-point stencil with a step relative to the
//! smallest eigenvalue of C ([`HarnessConfig::fd_relative_step`]).

use std::fmt;

use nalgebra::{Matrix3, Matrix6, Quaternion, UnitQuaternion, Vector3};

use crate::voigt::{VOIGT_PAIRS, sym_identity, to_voigt};
use crate::{
    Hyperelastic, StrainState, VolumetricPenalty, cauchy_from_pk2, dj_de, pressure_coupling,
    pressure_stress, pressure_tangent,
};

/// A named deformation gradient of the harness.
#[derive(Debug, Clone, PartialEq)]
pub struct Deformation {
    /// Human-readable name (used in reports and failure messages).
    pub name: String,
    /// Deformation gradient F (`det F > 0`).
    pub f: Matrix3<f64>,
}

impl Deformation {
    fn new(name: impl Into<String>, f: Matrix3<f64>) -> Self {
        Self {
            name: name.into(),
            f,
        }
    }
}

/// Small deterministic PRNG (SplitMix64) so that the harness needs no dependency and is
/// reproducible across platforms.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// Seeds the generator.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// Next raw 64-bit value.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform_in(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// A uniformly distributed random rotation matrix.
    pub fn rotation(&mut self) -> Matrix3<f64> {
        loop {
            let q = Quaternion::new(
                self.uniform_in(-1.0, 1.0),
                self.uniform_in(-1.0, 1.0),
                self.uniform_in(-1.0, 1.0),
                self.uniform_in(-1.0, 1.0),
            );
            let n = q.norm();
            if n > 0.1 && n <= 1.0 {
                return UnitQuaternion::from_quaternion(q)
                    .to_rotation_matrix()
                    .into_inner();
            }
        }
    }

    /// A random well-conditioned deformation gradient `F = I + amplitude R`, `R_ij` uniform
    /// in `[-1, 1)`, accepted only if `det F >= 0.3` and `cond(F) <= 5`.
    pub fn deformation_gradient(&mut self, amplitude: f64) -> Matrix3<f64> {
        loop {
            let mut f = Matrix3::identity();
            for x in f.iter_mut() {
                *x += amplitude * self.uniform_in(-1.0, 1.0);
            }
            let det = f.determinant();
            if det < 0.3 {
                continue;
            }
            let ctc: Matrix3<f64> = f.tr_mul(&f);
            let ev: Vector3<f64> = ctc.symmetric_eigenvalues();
            let cond: f64 = (ev.max() / ev.min()).sqrt();
            if cond <= 5.0 {
                return f;
            }
        }
    }
}

fn uniaxial(lambda: f64, lateral: f64) -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(lambda, lateral, lateral))
}

fn simple_shear(gamma: f64) -> Matrix3<f64> {
    let mut f = Matrix3::identity();
    f[(0, 1)] = gamma;
    f
}

/// The fixed deformation set of the harness (see the [module docs](self)); the random
/// members come from `SplitMix64::new(seed)` (`n_random` of them).
pub fn deformations(seed: u64, n_random: usize) -> Vec<Deformation> {
    let mut v = vec![
        Deformation::new("identity", Matrix3::identity()),
        Deformation::new("uniaxial 0.5, J = 1", uniaxial(0.5, 1.0 / 0.5f64.sqrt())),
        Deformation::new("uniaxial 0.5, lateral 0.9 (J = 0.405)", uniaxial(0.5, 0.9)),
        Deformation::new("uniaxial 3, J = 1", uniaxial(3.0, 1.0 / 3f64.sqrt())),
        Deformation::new("simple shear 0.5", simple_shear(0.5)),
        Deformation::new("simple shear 1", simple_shear(1.0)),
        Deformation::new("uniaxial 0.2, J = 1", uniaxial(0.2, 1.0 / 0.2f64.sqrt())),
        Deformation::new("uniaxial 5, J = 1", uniaxial(5.0, 1.0 / 5f64.sqrt())),
        Deformation::new("dilatation 1.3 (J = 2.197)", Matrix3::identity() * 1.3),
        Deformation::new(
            "stretch diag(1.4, 1.2, 0.95) + shear (J = 1.596)",
            Matrix3::new(1.4, 0.3, 0.0, 0.0, 1.2, 0.1, 0.0, 0.0, 0.95),
        ),
    ];
    let mut rng = SplitMix64::new(seed);
    for i in 0..n_random {
        v.push(Deformation::new(
            format!("random #{i} (seed {seed})"),
            rng.deformation_gradient(0.35),
        ));
    }
    v
}

/// [`deformations`] with the default seed and six random members.
pub fn standard_deformations() -> Vec<Deformation> {
    let cfg = HarnessConfig::default();
    deformations(cfg.seed, cfg.n_random)
}

/// Tolerances and options of the harness.
#[derive(Debug, Clone, PartialEq)]
pub struct HarnessConfig {
    /// Max FD stress error, relative to `max|S| + mu` (default `1e-6`).
    pub stress_tol: f64,
    /// Max FD tangent error, relative to `max|D| + mu` (default `1e-6`).
    pub tangent_tol: f64,
    /// Tolerance for identities that hold to roundoff (symmetry, consistency,
    /// objectivity, zero reference stress), relative (default `1e-10`).
    pub roundoff_tol: f64,
    /// Initial FD step as a fraction of the smallest eigenvalue of C (default `1e-2`; the
    /// step is then halved adaptively ten times).
    pub fd_relative_step: f64,
    /// Whether the law is purely isochoric (enables the isochoric checks; default true).
    pub isochoric: bool,
    /// Random rotations per deformation for objectivity (default 3).
    pub n_rotations: usize,
    /// Random deformation gradients (default 6).
    pub n_random: usize,
    /// Seed of the random members (default `0x006d_616d_6d61`).
    pub seed: u64,
}

impl Default for HarnessConfig {
    fn default() -> Self {
        Self {
            stress_tol: 1e-6,
            tangent_tol: 1e-6,
            roundoff_tol: 1e-10,
            fd_relative_step: 1e-2,
            isochoric: true,
            n_rotations: 3,
            n_random: 6,
            seed: 0x006d_616d_6d61,
        }
    }
}

/// The largest value of one metric over the cases, and where it occurred.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Worst {
    /// The maximum.
    pub value: f64,
    /// The deformation (case) name where it occurred.
    pub case: String,
}

impl Worst {
    fn update(&mut self, value: f64, case: &str) {
        // NaN counts as worst and sticks.
        if !self.value.is_nan() && (value.is_nan() || value > self.value) {
            self.value = value;
            self.case = case.to_string();
        }
    }
}

impl fmt::Display for Worst {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:.3e} ({})", self.value, self.case)
    }
}

/// Result of a harness run: the worst value of every metric and the list of failures.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Report {
    /// What was checked (law or penalty name).
    pub subject: String,
    /// Number of deformations evaluated.
    pub cases: usize,
    /// Named metrics (max over cases) in the order they were recorded.
    pub metrics: Vec<(&'static str, Worst)>,
    /// Human-readable failure messages; empty if everything passed.
    pub failures: Vec<String>,
}

impl Report {
    fn new(subject: impl Into<String>) -> Self {
        Self {
            subject: subject.into(),
            ..Default::default()
        }
    }

    /// True if no check failed.
    pub fn passed(&self) -> bool {
        self.failures.is_empty()
    }

    /// The worst value of the named metric, if recorded.
    pub fn metric(&self, name: &str) -> Option<f64> {
        self.metrics
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, w)| w.value)
    }

    /// Records `value` under `metric` for `case`, failing if it exceeds `tol` or is NaN.
    fn record(&mut self, metric: &'static str, case: &str, value: f64, tol: f64) {
        match self.metrics.iter_mut().find(|(n, _)| *n == metric) {
            Some((_, w)) => w.update(value, case),
            None => self.metrics.push((
                metric,
                Worst {
                    value,
                    case: case.to_string(),
                },
            )),
        }
        if value.is_nan() || value > tol {
            self.failures
                .push(format!("{metric}: {value:.3e} > {tol:.1e} at '{case}'"));
        }
    }

    fn fail(&mut self, msg: String) {
        self.failures.push(msg);
    }

    /// Panics with all failures listed unless the report passed.
    ///
    /// # Panics
    /// If any check failed.
    pub fn assert_passed(&self) {
        assert!(
            self.passed(),
            "{} failed {} check(s):\n  {}\n{self}",
            self.subject,
            self.failures.len(),
            self.failures.join("\n  ")
        );
    }
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{}: {} cases, {}",
            self.subject,
            self.cases,
            if self.passed() { "PASSED" } else { "FAILED" }
        )?;
        for (name, w) in &self.metrics {
            writeln!(f, "  {name:<28} {w}")?;
        }
        Ok(())
    }
}

// ------------------------------------------------------------------ finite differences --

/// C perturbed along Voigt strain component `b` by `t` (E_voigt[b] += t, engineering
/// shear: an off-diagonal `t` changes E_ij and E_ji by `t/2`, C_ij and C_ji by `t`).
fn perturb_c(c: &Matrix3<f64>, b: usize, t: f64) -> Matrix3<f64> {
    let (i, j) = VOIGT_PAIRS[b];
    let mut c = *c;
    if i == j {
        c[(i, i)] += 2.0 * t;
    } else {
        c[(i, j)] += t;
        c[(j, i)] += t;
    }
    c
}

/// Five-point (fourth-order) central difference of `g` at 0 with step `h`.
fn five_point<T>(g: impl Fn(f64) -> T, h: f64) -> T
where
    T: std::ops::Sub<Output = T> + std::ops::Mul<f64, Output = T> + std::ops::Add<Output = T>,
{
    (g(-2.0 * h) - g(2.0 * h) + (g(h) - g(-h)) * 8.0) * (1.0 / (12.0 * h))
}

/// Jacobian `J[(i, j)] = d f_i / d x_j` of a vector function at `x` by the five-point
/// (fourth-order) central difference with step `h` in every component: the harness's stencil
/// for derivatives outside the constitutive laws (contact laws, element residuals). `h` must
/// keep the stencil `x_j +- 2h` inside one smooth branch of `f`.
pub fn fd_jacobian(
    f: impl Fn(&[f64]) -> nalgebra::DVector<f64>,
    x: &[f64],
    h: f64,
) -> nalgebra::DMatrix<f64> {
    let cols: Vec<nalgebra::DVector<f64>> = (0..x.len())
        .map(|j| {
            five_point(
                |t| {
                    let mut y = x.to_vec();
                    y[j] += t;
                    f(&y)
                },
                h,
            )
        })
        .collect();
    nalgebra::DMatrix::from_columns(&cols)
}

/// Initial FD step for the state `c`: `rel * lambda_min(C)` (in units of E).
pub fn fd_step(c: &Matrix3<f64>, rel: f64) -> f64 {
    rel * c.symmetric_eigenvalues().min()
}

fn state(c: &Matrix3<f64>) -> StrainState {
    StrainState::from_right_cauchy_green(c).expect("FD perturbation left the admissible set")
}

/// Number of step halvings tried by the adaptive finite differences.
const FD_HALVINGS: usize = 10;

/// Adaptive five-point derivative of `g` at 0: evaluates the stencil with steps
/// `h0, h0/2, ..., h0/2^FD_HALVINGS` and returns the estimate whose difference to the
/// previous one (an estimate of the truncation plus roundoff error) is smallest. This
/// makes the check robust for laws whose scale of variation is unknown (stiff
/// exponentials) without hand-tuned steps.
fn adaptive_derivative<T: Copy>(
    g: impl Fn(f64) -> T,
    h0: f64,
    five: impl Fn(&dyn Fn(f64) -> T, f64) -> T,
    dist: impl Fn(&T, &T) -> f64,
) -> T {
    let mut prev = five(&g, h0);
    let mut best = (f64::INFINITY, prev);
    let mut h = h0;
    for _ in 0..FD_HALVINGS {
        h *= 0.5;
        let cur = five(&g, h);
        let e = dist(&prev, &cur);
        if e < best.0 {
            best = (e, cur);
        }
        prev = cur;
    }
    best.1
}

/// Finite-difference derivative of a scalar function of the state with respect to the
/// Green-Lagrange strain, as a symmetric tensor: for an energy this is `S = dW/dE`.
/// Adaptive five-point stencil on each Voigt component, starting from step `h` (in E
/// units) and halving (see [`fd_step`]).
pub fn fd_stress(energy: impl Fn(&StrainState) -> f64, c: &Matrix3<f64>, h: f64) -> Matrix3<f64> {
    let mut s = Matrix3::zeros();
    for (b, &(i, j)) in VOIGT_PAIRS.iter().enumerate() {
        let d = adaptive_derivative(
            |t| energy(&state(&perturb_c(c, b, t))),
            h,
            |g, h| five_point(g, h),
            |a, b| (a - b).abs(),
        );
        s[(i, j)] = d;
        s[(j, i)] = d;
    }
    s
}

/// Finite-difference tangent of a stress function: column `b` of the result is
/// `d to_voigt(S) / dE_voigt[b]` (engineering-shear convention), so it is directly
/// comparable with a Voigt tangent (adaptive five-point stencil from step `h`). Also
/// returns the largest asymmetry `|dS_IJ - dS_JI|` of the full (unsymmetrised) FD
/// derivative, i.e. the first minor symmetry of the FD fourth-order tensor.
pub fn fd_tangent(
    stress: impl Fn(&StrainState) -> Matrix3<f64>,
    c: &Matrix3<f64>,
    h: f64,
) -> (Matrix6<f64>, f64) {
    let mut d = Matrix6::zeros();
    let mut minor = 0.0f64;
    for b in 0..6 {
        let ds = adaptive_derivative(
            |t| stress(&state(&perturb_c(c, b, t))),
            h,
            |g, h| five_point(g, h),
            |a, b| (a - b).abs().max(),
        );
        minor = minor.max((ds - ds.transpose()).abs().max());
        d.set_column(b, &to_voigt(&ds));
    }
    (d, minor)
}

fn max_abs<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> f64 {
    m.abs().max()
}

fn all_finite<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> bool {
    m.iter().all(|x| x.is_finite())
}

// ------------------------------------------------------------------------- law checks --

/// Runs the full harness on `law` with the default configuration and panics (listing
/// every failed check) unless it passes. Returns the report (worst FD errors etc.).
///
/// # Panics
/// If any check fails.
pub fn check_law(law: &dyn Hyperelastic) -> Report {
    let r = evaluate_law(law, &HarnessConfig::default());
    r.assert_passed();
    r
}

/// Runs the harness on `law` and returns the report without panicking.
pub fn evaluate_law(law: &dyn Hyperelastic, cfg: &HarnessConfig) -> Report {
    let mu = law.shear_modulus();
    let mut r = Report::new(format!("{} (mu0 = {mu} Pa)", law.name()));
    if !(mu.is_finite() && mu > 0.0) {
        r.fail(format!("shear_modulus() = {mu} is not finite and positive"));
        return r;
    }
    let defs = deformations(cfg.seed, cfg.n_random);
    let mut rng = SplitMix64::new(cfg.seed ^ 0xA5A5_A5A5);
    r.cases = defs.len();
    let rt = cfg.roundoff_tol;

    for def in &defs {
        let name = def.name.as_str();
        let k = match StrainState::from_deformation_gradient(&def.f) {
            Ok(k) => k,
            Err(e) => {
                r.fail(format!("'{name}': StrainState rejected F: {e}"));
                continue;
            }
        };
        let w = law.energy(&k);
        let s1 = law.stress(&k);
        let (s, d) = law.stress_and_tangent(&k);
        if !(w.is_finite() && all_finite(&s1) && all_finite(&s) && all_finite(&d)) {
            r.fail(format!("'{name}': non-finite W, S or D"));
            continue;
        }
        let s_scale = max_abs(&s) + mu;
        let d_scale = max_abs(&d) + mu;

        // Consistency and exact symmetries.
        r.record("stress consistency", name, max_abs(&(s1 - s)) / s_scale, rt);
        r.record(
            "S asymmetry",
            name,
            max_abs(&(s - s.transpose())) / s_scale,
            rt,
        );
        r.record(
            "D major asymmetry",
            name,
            max_abs(&(d - d.transpose())) / d_scale,
            rt,
        );

        // Finite differences.
        let h = fd_step(&k.c, cfg.fd_relative_step);
        let finite_energy = std::cell::Cell::new(true);
        let s_fd = fd_stress(
            |kk| {
                let v = law.energy(kk);
                if !v.is_finite() {
                    finite_energy.set(false);
                }
                v
            },
            &k.c,
            h,
        );
        let (d_fd, minor) = fd_tangent(|kk| law.stress(kk), &k.c, h);
        if !finite_energy.get() || !all_finite(&s_fd) || !all_finite(&d_fd) {
            r.fail(format!("'{name}': non-finite value at a perturbed state"));
            continue;
        }
        r.record(
            "FD stress error",
            name,
            max_abs(&(s - s_fd)) / s_scale,
            cfg.stress_tol,
        );
        r.record(
            "FD tangent error",
            name,
            max_abs(&(d - d_fd)) / d_scale,
            cfg.tangent_tol,
        );
        r.record(
            "FD tangent major asymmetry",
            name,
            max_abs(&(d_fd - d_fd.transpose())) / d_scale,
            cfg.tangent_tol,
        );
        r.record("FD minor asymmetry", name, minor / d_scale, rt);

        // Objectivity.
        let sigma = cauchy_from_pk2(&def.f, &s);
        for _ in 0..cfg.n_rotations {
            let q = rng.rotation();
            let qf = q * def.f;
            let Ok(kq) = StrainState::from_deformation_gradient(&qf) else {
                r.fail(format!("'{name}': rotated F rejected"));
                continue;
            };
            let wq = law.energy(&kq);
            let (sq, dq) = law.stress_and_tangent(&kq);
            let sigq = cauchy_from_pk2(&qf, &sq);
            let e = ((wq - w).abs() / (w.abs() + mu))
                .max(max_abs(&(sq - s)) / s_scale)
                .max(max_abs(&(dq - d)) / d_scale)
                .max(max_abs(&(sigq - q * sigma * q.transpose())) / (max_abs(&sigma) + mu));
            r.record("objectivity error", name, e, rt);
        }

        if cfg.isochoric {
            // S : C = 0 (the Cauchy stress of W(C_bar) is deviatoric).
            let sc = s.component_mul(&k.c).sum().abs() / (s_scale * k.c.norm());
            r.record("|S:C| (deviatoric)", name, sc, rt);
        }
    }

    if cfg.isochoric {
        let k = StrainState::from_deformation_gradient(&Matrix3::identity()).expect("identity");
        let (s, d) = law.stress_and_tangent(&k);
        r.record("|W(I)|", "identity", law.energy(&k).abs() / mu, rt);
        r.record("|S(I)|", "identity", max_abs(&s) / mu, rt);
        // Reference tangent 2 mu (II - I (x) I / 3).
        let mut d_ref = sym_identity() * (2.0 * mu);
        for a in 0..3 {
            for b in 0..3 {
                d_ref[(a, b)] -= 2.0 * mu / 3.0;
            }
        }
        r.record(
            "D(I) vs 2mu(II - IxI/3)",
            "identity",
            max_abs(&(d - d_ref)) / mu,
            rt,
        );
        for alpha in [0.6, 1.3, 2.0] {
            let case = format!("dilatation {alpha}");
            let kd = StrainState::from_deformation_gradient(&(Matrix3::identity() * alpha))
                .expect("dilatation");
            let sd = law.stress(&kd);
            r.record("|S(alpha I)|", &case, max_abs(&sd) * alpha * alpha / mu, rt);
            r.record("|W(alpha I)|", &case, law.energy(&kd).abs() / mu, rt);
        }
    }
    r
}

// ------------------------------------------------------------------- penalty checks --

/// Runs the volumetric checks on `pen` with the default configuration and panics unless
/// they pass.
///
/// # Panics
/// If any check fails.
pub fn check_penalty(pen: &VolumetricPenalty) -> Report {
    let r = evaluate_penalty(pen, &HarnessConfig::default());
    r.assert_passed();
    r
}

/// Volumetric checks of a penalty: `U(1) = U'(1) = 0`, `U''(1) = kappa`; `U'` and `U''`
/// against FD of `U` and `U'` over `J` in `[0.05, 5]`; on every harness deformation (plus
/// strong dilatations/compressions) `S_vol` against FD of `U(J(C))`, `CC_vol` against FD
/// of `S_vol`, symmetry, consistency, objectivity and finiteness.
pub fn evaluate_penalty(pen: &VolumetricPenalty, cfg: &HarnessConfig) -> Report {
    let kappa = pen.kappa();
    let mut r = Report::new(format!(
        "{} penalty (kappa = {kappa} Pa)",
        pen.form().name()
    ));
    let rt = cfg.roundoff_tol;
    r.record("|U(1)|", "J = 1", pen.energy(1.0).abs() / kappa, rt);
    r.record("|U'(1)|", "J = 1", pen.dudj(1.0).abs() / kappa, rt);
    r.record(
        "|U''(1) - kappa|",
        "J = 1",
        (pen.d2udj2(1.0) - kappa).abs() / kappa,
        rt,
    );
    for j in [0.05, 0.2, 0.5, 0.9, 0.999, 1.0, 1.001, 1.1, 2.0, 5.0] {
        let case = format!("J = {j}");
        let h = 1e-3 * j;
        let u1 = pen.dudj(j);
        let u2 = pen.d2udj2(j);
        let fd1 = five_point(|t| pen.energy(j + t), h);
        let fd2 = five_point(|t| pen.dudj(j + t), h);
        r.record(
            "FD U' error",
            &case,
            (u1 - fd1).abs() / (u1.abs() + kappa),
            cfg.stress_tol,
        );
        r.record(
            "FD U'' error",
            &case,
            (u2 - fd2).abs() / (u2.abs() + kappa),
            cfg.tangent_tol,
        );
    }

    let mut defs = deformations(cfg.seed, cfg.n_random);
    for (name, a) in [
        ("dilatation J = 0.05", 0.05f64.cbrt()),
        ("dilatation J = 0.5", 0.5f64.cbrt()),
        ("dilatation J = 3", 3f64.cbrt()),
    ] {
        defs.push(Deformation::new(name, Matrix3::identity() * a));
    }
    r.cases = defs.len();
    let mut rng = SplitMix64::new(cfg.seed ^ 0x5A5A_5A5A);
    for def in &defs {
        let name = def.name.as_str();
        let Ok(k) = StrainState::from_deformation_gradient(&def.f) else {
            r.fail(format!("'{name}': StrainState rejected F"));
            continue;
        };
        let u = pen.energy(k.j);
        let s1 = pen.stress(&k);
        let (s, d) = pen.stress_and_tangent(&k);
        if !(u.is_finite() && all_finite(&s) && all_finite(&d) && all_finite(&s1)) {
            r.fail(format!("'{name}': non-finite U, S_vol or CC_vol"));
            continue;
        }
        let s_scale = max_abs(&s) + kappa;
        let d_scale = max_abs(&d) + kappa;
        r.record("stress consistency", name, max_abs(&(s1 - s)) / s_scale, rt);
        r.record(
            "D major asymmetry",
            name,
            max_abs(&(d - d.transpose())) / d_scale,
            rt,
        );
        let h = fd_step(&k.c, cfg.fd_relative_step);
        let s_fd = fd_stress(|kk| pen.energy(kk.j), &k.c, h);
        let (d_fd, minor) = fd_tangent(|kk| pen.stress(kk), &k.c, h);
        if !(all_finite(&s_fd) && all_finite(&d_fd)) {
            r.fail(format!("'{name}': non-finite value at a perturbed state"));
            continue;
        }
        r.record(
            "FD stress error",
            name,
            max_abs(&(s - s_fd)) / s_scale,
            cfg.stress_tol,
        );
        r.record(
            "FD tangent error",
            name,
            max_abs(&(d - d_fd)) / d_scale,
            cfg.tangent_tol,
        );
        r.record("FD minor asymmetry", name, minor / d_scale, rt);
        for _ in 0..cfg.n_rotations {
            let Ok(kq) = StrainState::from_deformation_gradient(&(rng.rotation() * def.f)) else {
                r.fail(format!("'{name}': rotated F rejected"));
                continue;
            };
            let (sq, dq) = pen.stress_and_tangent(&kq);
            let e = (max_abs(&(sq - s)) / s_scale).max(max_abs(&(dq - d)) / d_scale);
            r.record("objectivity error", name, e, rt);
        }
    }
    r
}

// ------------------------------------------------------------------ pressure checks --

/// Runs the pressure-term checks for pressure `p` \[Pa\] and panics unless they pass.
///
/// # Panics
/// If any check fails.
pub fn check_pressure(p: f64) -> Report {
    let r = evaluate_pressure(p, &HarnessConfig::default());
    r.assert_passed();
    r
}

/// Checks of the mixed-formulation pressure terms on every harness deformation:
/// [`pressure_stress`] against FD of `-p (J(C) - 1)` with respect to E,
/// [`pressure_tangent`] against FD of `pressure_stress`, [`pressure_coupling`] against the
/// FD derivative of `pressure_stress` in `p` and against `-dj_de`, [`dj_de`] against FD of
/// `J(E)`, and the symmetry of the tangent.
pub fn evaluate_pressure(p: f64, cfg: &HarnessConfig) -> Report {
    let mut r = Report::new(format!("pressure terms (p = {p} Pa)"));
    let defs = deformations(cfg.seed, cfg.n_random);
    r.cases = defs.len();
    let rt = cfg.roundoff_tol;
    let pa = p.abs().max(f64::MIN_POSITIVE);
    for def in &defs {
        let name = def.name.as_str();
        let Ok(k) = StrainState::from_deformation_gradient(&def.f) else {
            r.fail(format!("'{name}': StrainState rejected F"));
            continue;
        };
        let s = pressure_stress(&k, p);
        let d = pressure_tangent(&k, p);
        let g = pressure_coupling(&k);
        let dj = dj_de(&k);
        let s_scale = max_abs(&s) + pa;
        let d_scale = max_abs(&d) + pa;
        let h = fd_step(&k.c, cfg.fd_relative_step);

        let s_fd = fd_stress(|kk| -p * (kk.j - 1.0), &k.c, h);
        r.record(
            "FD stress error",
            name,
            max_abs(&(s - s_fd)) / s_scale,
            cfg.stress_tol,
        );
        let (d_fd, minor) = fd_tangent(|kk| pressure_stress(kk, p), &k.c, h);
        r.record(
            "FD tangent error",
            name,
            max_abs(&(d - d_fd)) / d_scale,
            cfg.tangent_tol,
        );
        r.record("FD minor asymmetry", name, minor / d_scale, rt);
        r.record(
            "D major asymmetry",
            name,
            max_abs(&(d - d.transpose())) / d_scale,
            rt,
        );
        let dp = 1e-3 * pa.max(1.0);
        let g_fd = five_point(|t| pressure_stress(&k, p + t), dp);
        let g_scale = max_abs(&g) + 1.0;
        r.record(
            "FD coupling error",
            name,
            max_abs(&(g - g_fd)) / g_scale,
            cfg.stress_tol,
        );
        r.record("coupling + dJ/dE", name, max_abs(&(g + dj)) / g_scale, rt);
        let dj_fd = fd_stress(|kk| kk.j, &k.c, h);
        r.record(
            "FD dJ/dE error",
            name,
            max_abs(&(dj - dj_fd)) / (max_abs(&dj) + 1.0),
            cfg.stress_tol,
        );
        if !(all_finite(&s) && all_finite(&d) && all_finite(&g)) {
            r.fail(format!("'{name}': non-finite pressure term"));
        }
    }
    r
}
