//! Numerical stability at the extremes: large compressions, strong gravity, material scaling,
//! element aspect ratios, stiff penalties and friction.
//!
//! Every case is solved inside `catch_unwind` and must end converged or with a typed
//! [`MechanicsError`], never with a panic or a non-finite state. The CI tests below assert on a
//! representative subset (seconds each in release mode). The whole sweep is the ignored test
//! `full_sweep`, which prints the Markdown table of `docs/stability.md`:
//!
//! ```text
//! cargo test --release -p mamma-workflow --test integration -- --ignored --nocapture stability::full_sweep
//! ```
//!
//! (`STABILITY_TABLE=path` also writes the table to a file.)

use mamma_contact::{ContactSet, ContactSettings, PlateSpec};
use mamma_hermite::{BoxSpec, ElementKind};
use mamma_material::{MaterialSpec, NeoHookean, VolumetricForm};
use mamma_mechanics::*;
use mamma_scene::{Preset, Scene};
use nalgebra::Vector3;
use std::fmt::Write as _;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;
use std::time::Instant;

// ---------------------------------------------------------------------------------------------
// running one case
// ---------------------------------------------------------------------------------------------

/// The outcome of one solve.
#[derive(Clone, Debug)]
struct Outcome {
    group: String,
    case: String,
    /// None: converged; Some((variant, message)) otherwise ("panic" for a caught panic).
    error: Option<(String, String)>,
    steps: usize,
    cutbacks: usize,
    newton: usize,
    stagnated: usize,
    wall: f64,
    /// Load factor of the returned state (1 when converged).
    lambda: f64,
    /// Every finite?
    finite: bool,
    /// Cut-back history (attempted load factor, reason).
    cuts: Vec<(f64, String)>,
    /// Displacement coefficients and pressures of the returned state.
    u: Vec<Vector3<f64>>,
    pressure: Vec<f64>,
    /// Reactions of the boundary conditions at the returned state.
    reactions: Vec<Vector3<f64>>,
    /// Plate reports (contact) at the returned state.
    plates: serde_json::Value,
    /// V/V0 of the returned state.
    volume_ratio: f64,
    /// Free unknowns.
    unknowns: usize,
    /// Case-specific observations for the table.
    notes: String,
    /// Residual history of the last step attempted: (load factor, |R_u| / force scale).
    last_history: Vec<(f64, f64)>,
    /// The fold check of the returned state (smallest det F on the summaries' lattice).
    smallest_det_f: Option<SmallestDetF>,
    /// Unstable directions of each accepted step's last factorised tangent
    /// (`StepReport::unstable_directions`).
    unstable: Vec<Option<usize>>,
}

impl Outcome {
    fn converged(&self) -> bool {
        self.error.is_none()
    }
    fn status(&self) -> String {
        match &self.error {
            None => "converged".into(),
            Some((k, _)) => format!("**{k}**"),
        }
    }
    fn normal_force(&self, plate: usize) -> f64 {
        self.plates[plate]["normal_force"]
            .as_f64()
            .unwrap_or(f64::NAN)
    }
    fn plate_field(&self, plate: usize, f: &str) -> f64 {
        self.plates[plate][f].as_f64().unwrap_or(f64::NAN)
    }
}

fn variant(e: &MechanicsError) -> &'static str {
    match e {
        MechanicsError::InvertedElement { .. } => "InvertedElement",
        MechanicsError::FoldedStep { .. } => "FoldedStep",
        MechanicsError::StabilityLost { .. } => "StabilityLost",
        MechanicsError::Material { .. } => "Material",
        MechanicsError::Diverged { .. } => "Diverged",
        MechanicsError::StepTooSmall { .. } => "StepTooSmall",
        MechanicsError::LinearSolver(_) => "LinearSolver",
        MechanicsError::SingularAt { .. } => "SingularAt",
        MechanicsError::UnderConstrained { .. } => "UnderConstrained",
        MechanicsError::OutOfMemory { .. } => "OutOfMemory",
        MechanicsError::InvalidParameter { .. } => "InvalidParameter",
        MechanicsError::InvalidField { .. } => "InvalidField",
        MechanicsError::Mesh(_) => "Mesh",
        MechanicsError::MaterialDefinition(_) => "MaterialDefinition",
        MechanicsError::Region(_) => "Region",
        MechanicsError::Contribution(_) => "Contribution",
        MechanicsError::Interrupted { .. } => "Interrupted",
    }
}

fn panic_message(p: &Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<String>()
        .cloned()
        .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "non-string panic payload".into())
}

/// Solve `p` with `contributions`, catching panics, and collect everything the table needs.
fn solve(
    group: &str,
    case: &str,
    p: &Problem,
    contributions: Vec<Box<dyn Contribution>>,
) -> Outcome {
    let t0 = Instant::now();
    let mut out = Outcome {
        group: group.into(),
        case: case.into(),
        error: None,
        steps: 0,
        cutbacks: 0,
        newton: 0,
        stagnated: 0,
        wall: 0.0,
        lambda: 0.0,
        finite: true,
        cuts: Vec::new(),
        u: Vec::new(),
        pressure: Vec::new(),
        reactions: Vec::new(),
        plates: serde_json::Value::Null,
        volume_ratio: f64::NAN,
        unknowns: 0,
        notes: String::new(),
        last_history: Vec::new(),
        smallest_det_f: None,
        unstable: Vec::new(),
    };
    let result = catch_unwind(AssertUnwindSafe(|| {
        let mut solver = match Solver::new(p, contributions) {
            Ok(s) => s,
            Err(e) => {
                out.error = Some((variant(&e).into(), e.to_string()));
                return;
            }
        };
        let fscale = solver.force_scale();
        let mut cuts = Vec::new();
        let result = solver.solve(&mut |ev| {
            if let SolverEvent::CutBack { load_factor, cause } = ev {
                cuts.push((*load_factor, cause.to_string()));
            }
        });
        out.cuts = cuts;
        let (state, report, residual) = match result {
            Ok(sol) => (sol.state, sol.report, Some(sol.residual)),
            Err(f) => {
                out.error = Some((variant(&f.error).into(), f.error.to_string()));
                (f.last_converged, f.report, None)
            }
        };
        out.steps = report.steps.len();
        out.unstable = report.steps.iter().map(|s| s.unstable_directions).collect();
        out.cutbacks = report.cutbacks;
        out.newton = report.newton_iterations;
        out.stagnated = report.stagnated_steps;
        out.unknowns = report.free_unknowns;
        out.lambda = state.load_factor;
        // residual history of the last step attempted (the failing one for a failure)
        if let Some(last) = report.iterations.last() {
            let (s, l) = (last.step, last.load_factor);
            out.last_history = report
                .iterations
                .iter()
                .filter(|i| i.step == s && i.load_factor == l)
                .map(|i| (i.load_factor, i.residual_displacement / fscale))
                .collect();
        }
        out.finite = state
            .displacement
            .iter()
            .all(|v| v.iter().all(|c| c.is_finite()))
            && state.pressure.iter().all(|v| v.is_finite())
            && state.load_factor.is_finite();
        let residual = match residual {
            Some(r) => Some(r),
            None => solver.residual_at(&state).ok().map(|a| a.residual),
        };
        if let Some(r) = &residual {
            out.reactions = solver.reactions(r);
        }
        let layout = DofLayout::new(p).expect("layout");
        let x = state.geometry(p);
        let ctx = ContributionContext {
            problem: p,
            layout: &layout,
            displacement: &state.displacement,
            geometry: &x,
            load_factor: state.load_factor,
            tangent: false,
        };
        if let Some(c) = solver.contributions().first() {
            out.plates =
                serde_json::to_value(c.report(&ctx).obstacles).unwrap_or(serde_json::Value::Null);
        }
        out.volume_ratio = state.volume_ratio(p).unwrap_or(f64::NAN);
        out.smallest_det_f = state.smallest_det_f(p, FOLD_CHECK_POINTS);
        out.u = state.displacement;
        out.pressure = state.pressure;
    }));
    if let Err(payload) = result {
        out.error = Some(("panic".into(), panic_message(&payload)));
        out.finite = false;
    }
    out.wall = t0.elapsed().as_secs_f64();
    out
}

/// Never a panic, never a non-finite state.
fn assert_sane(o: &Outcome) {
    if let Some((k, m)) = &o.error {
        assert_ne!(k, "panic", "{} / {}: panicked: {m}", o.group, o.case);
    }
    assert!(o.finite, "{} / {}: non-finite state", o.group, o.case);
}

fn print(o: &Outcome) {
    println!(
        "{} / {}: {} ({} steps, {} cut-backs, {} its, {:.2} s, lambda {:.4}) {}{}",
        o.group,
        o.case,
        o.status(),
        o.steps,
        o.cutbacks,
        o.newton,
        o.wall,
        o.lambda,
        o.notes,
        o.error
            .as_ref()
            .map(|(_, m)| format!(" | {m}"))
            .unwrap_or_default()
    );
}

// ---------------------------------------------------------------------------------------------
// problems
// ---------------------------------------------------------------------------------------------

const C1: f64 = 426.0;
const A_BLOCK: f64 = 0.120 * 0.160;

fn symmetry(faces: &str) -> BoundaryCondition {
    BoundaryCondition::Symmetry {
        faces: faces.into(),
        component: None,
    }
}

fn sym3() -> Vec<BoundaryCondition> {
    vec![symmetry("x_min"), symmetry("y_min"), symmetry("z_min")]
}

fn box_problem(
    size: [f64; 3],
    n: [usize; 3],
    kind: ElementKind,
    c1: f64,
    inc: Incompressibility,
    bcs: Vec<BoundaryCondition>,
    settings: SolverSettings,
) -> Result<Problem, MechanicsError> {
    let mesh = BoxSpec {
        size,
        elements: n,
        origin: [0.0; 3],
        grading: Default::default(),
    }
    .build(kind)?;
    Problem::new(
        mesh,
        Box::new(NeoHookean::new(c1)?),
        inc,
        bcs,
        None,
        vec![],
        settings,
    )
}

const BLOCK: [f64; 3] = [0.080, 0.120, 0.160];

/// Exact nominal-stress force of the homogeneous incompressible block at stretch `l` \[N\]
/// (magnitude).
fn exact_block_force(c1: f64, l: f64) -> f64 {
    2.0 * c1 * (l.powi(-2) - l) * A_BLOCK
}

/// The block compressed by a frictionless plate to `strain` (symmetry planes).
fn block_plate(strain: f64, n: [usize; 3]) -> Outcome {
    let p = box_problem(
        BLOCK,
        n,
        ElementKind::Hermite,
        C1,
        Incompressibility::Mixed,
        sym3(),
        SolverSettings::default(),
    )
    .expect("problem");
    let plate = PlateSpec {
        name: "plate".into(),
        normal: [-1.0, 0.0, 0.0],
        point: [0.080, 0.06, 0.08],
        travel: 0.0,
        to: Some([0.080 * (1.0 - strain), 0.06, 0.08]),
        start_touching: false,
        size: None,
        t1: None,
        friction: 0.0,
    };
    let settings = ContactSettings {
        surfaces: vec!["x_max".into()],
        tolerance: 1e-8,
        ..Default::default()
    };
    let c = ContactSet::new(&p, &[plate], &settings).expect("contact");
    let name = format!(
        "plate {:.0} %, Hermite {}x{}x{}",
        strain * 100.0,
        n[0],
        n[1],
        n[2]
    );
    let mut o = solve("block, plate", &name, &p, vec![Box::new(c)]);
    if o.converged() {
        let exact = exact_block_force(C1, 1.0 - strain);
        o.notes = format!(
            "force {:.4} N (exact {:.4}, rel {:.1e}); pen {:.1e} m; V/V0-1 {:.1e}",
            o.normal_force(0),
            exact,
            (o.normal_force(0) - exact) / exact,
            o.plate_field(0, "max_penetration"),
            o.volume_ratio - 1.0
        );
    }
    o
}

/// The block with a prescribed x-face displacement to `strain` (symmetry planes).
fn block_displacement(strain: f64, n: [usize; 3], kind: ElementKind) -> Outcome {
    let mut bcs = sym3();
    bcs.push(BoundaryCondition::Displacement {
        faces: "x_max".into(),
        value: [Some(-0.080 * strain), None, None],
    });
    let p = box_problem(
        BLOCK,
        n,
        kind,
        C1,
        Incompressibility::Mixed,
        bcs,
        SolverSettings::default(),
    )
    .expect("problem");
    let name = format!(
        "displacement {:.0} %, {} {}x{}x{}",
        strain * 100.0,
        kind_name(kind),
        n[0],
        n[1],
        n[2]
    );
    let mut o = solve("block, displacement", &name, &p, vec![]);
    if o.converged() {
        let exact = exact_block_force(C1, 1.0 - strain);
        let f = o.reactions[3].x.abs();
        o.notes = format!(
            "force {f:.4} N (exact {exact:.4}, rel {:.1e}); V/V0-1 {:.1e}",
            (f - exact) / exact,
            o.volume_ratio - 1.0
        );
    }
    o
}

fn kind_name(k: ElementKind) -> &'static str {
    match k {
        ElementKind::Hermite => "Hermite",
        ElementKind::Lagrange => "trilinear",
    }
}

/// A scene through the CLI's own path (`Scene::prepare`, `Prepared::contributions`).
fn solve_scene(group: &str, case: &str, scene: &Scene) -> Outcome {
    let text = toml::to_string(scene).expect("scene to TOML");
    let path = PathBuf::from(format!("<stability {case}>"));
    let prepared = scene
        .clone()
        .prepare(&text, &path)
        .unwrap_or_else(|e| panic!("{case}: {e}"));
    let contributions = prepared
        .contributions(&text, &path)
        .unwrap_or_else(|e| panic!("{case}: {e}"));
    solve(group, case, &prepared.problem, contributions)
}

/// The demo's scene of a phantom state (`cc`, `ml`, `prone`, `supine`) at semi-axes `phantom`
/// and mesh `level`.
fn demo_scene(kind: &str, phantom: [f64; 3], level: usize) -> Scene {
    let preset = match kind {
        "cc" => Preset::PhantomCc,
        "ml" => Preset::PhantomMl,
        "prone" => Preset::PhantomProne,
        _ => Preset::PhantomSupine,
    };
    preset.phantom(phantom, level)
}

/// The quarter phantom (level 1) compressed by the demo's ML or CC plate to `strain` of the
/// semi-axis.
fn phantom_compression(view: &str, strain: f64, level: usize) -> Outcome {
    let (a, b, c) = (0.040, 0.120, 0.080);
    let mut scene = demo_scene(view, [a, b, c], level);
    let to = match view {
        "ml" => [(1.0 - strain) * a, 0.5 * b, 0.5 * c],
        _ => [0.5 * a, 0.5 * b, (1.0 - strain) * c],
    };
    scene.plates[0].to = Some(to);
    let name = format!(
        "{} {:.1} %, level {level}",
        view.to_uppercase(),
        strain * 100.0
    );
    let mut o = solve_scene("phantom, plate", &name, &scene);
    if o.converged() {
        o.notes = format!(
            "force {:.4} N; pen {:.1e} m (tolerance met: {}); V/V0-1 {:.1e}",
            o.normal_force(0),
            o.plate_field(0, "max_penetration"),
            o.plates[0]["tolerance_met"],
            o.volume_ratio - 1.0
        );
    }
    o
}

const RHO: f64 = 1000.0;
const L_GRAV: f64 = 0.12;

/// The quarter phantom under gravity with `rho g L / mu = ratio`, by varying g (c1 = 426 Pa)
/// or, with `vary_c1`, c1 (g = 9.81).
fn phantom_gravity(kind: &str, ratio: f64, vary_c1: bool) -> Outcome {
    let mut scene = demo_scene(kind, [0.040, 0.120, 0.080], 1);
    let sign = if kind == "prone" { 1.0 } else { -1.0 };
    let (g, c1) = if vary_c1 {
        let g = 9.81;
        (g, RHO * g * L_GRAV / ratio / 2.0)
    } else {
        (ratio * 2.0 * C1 / (RHO * L_GRAV), C1)
    };
    scene.gravity = Some(Gravity {
        density: RHO,
        acceleration: [0.0, sign * g, 0.0],
    });
    scene.material = MaterialSpec::NeoHookean { c1 };
    let name = format!(
        "{kind}, rho g L/mu = {ratio} ({})",
        if vary_c1 {
            format!("c1 = {c1:.1} Pa")
        } else {
            format!("g = {g:.3} m/s^2")
        }
    );
    let mut o = solve_scene("phantom, gravity", &name, &scene);
    // the nipple is the node at (0, b, 0): find its value dof
    let text = toml::to_string(&scene).unwrap();
    let prepared = scene.prepare(&text, &PathBuf::from("x")).unwrap();
    let mesh = &prepared.problem.mesh;
    let nipple = (0..mesh.n_dofs()).find(|&d| {
        mesh.dofs()[d].order == 0
            && (mesh.geometry()[d] - Vector3::new(0.0, 0.12, 0.0)).norm() < 1e-12
    });
    if let (Some(d), false) = (nipple, o.u.is_empty()) {
        o.notes = format!(
            "nipple u_y {:.2} mm; V/V0-1 {:.1e}",
            o.u[d].y * 1e3,
            o.volume_ratio - 1.0
        );
    }
    o
}

/// A displacement-driven scene at `c1`: "homogeneous" (the block, symmetry planes, x face
/// displaced -30 mm) or "clamped" (the block fixed on x_min, the x_max face displaced
/// (-24, 0, 0) mm: barrelling, non-homogeneous), Hermite 2x2x2.
fn c1_scene(which: &str, c1: f64) -> Outcome {
    let bcs = match which {
        "homogeneous" => {
            let mut b = sym3();
            b.push(BoundaryCondition::Displacement {
                faces: "x_max".into(),
                value: [Some(-0.030), None, None],
            });
            b
        }
        _ => vec![
            BoundaryCondition::Fixed {
                faces: "x_min".into(),
            },
            BoundaryCondition::Displacement {
                faces: "x_max".into(),
                value: [Some(-0.024), Some(0.0), Some(0.0)],
            },
        ],
    };
    let p = box_problem(
        BLOCK,
        [2, 2, 2],
        ElementKind::Hermite,
        c1,
        Incompressibility::Mixed,
        bcs,
        SolverSettings::default(),
    )
    .expect("problem");
    let name = format!("{which}, c1 = {c1:e} Pa");
    solve("c1 scaling", &name, &p, vec![])
}

/// A column `10 x 10 x 10 r` mm compressed 30 % along its long axis: "homogeneous" (symmetry
/// planes, exact solution) or "clamped" (z_min fixed, z_max displaced axially, barrelling).
fn aspect(r: f64, n: [usize; 3], kind: ElementKind, which: &str) -> Outcome {
    let h = 0.010;
    let size = [h, h, h * r];
    let dz = -0.3 * h * r;
    let bcs = match which {
        "homogeneous" => {
            let mut b = sym3();
            b.push(BoundaryCondition::Displacement {
                faces: "z_max".into(),
                value: [None, None, Some(dz)],
            });
            b
        }
        _ => vec![
            BoundaryCondition::Fixed {
                faces: "z_min".into(),
            },
            BoundaryCondition::Displacement {
                faces: "z_max".into(),
                value: [Some(0.0), Some(0.0), Some(dz)],
            },
        ],
    };
    let p = box_problem(
        size,
        n,
        kind,
        C1,
        Incompressibility::Mixed,
        bcs,
        SolverSettings::default(),
    )
    .expect("problem");
    let aspect_el = (h * r / n[2] as f64) / (h / n[0] as f64);
    let name = format!(
        "{which} 1:{r}, {} {}x{}x{} (element 1:{aspect_el})",
        kind_name(kind),
        n[0],
        n[1],
        n[2]
    );
    let mut o = solve("aspect ratio", &name, &p, vec![]);
    if o.converged() {
        let l = 0.7f64;
        let exact = 2.0 * C1 * (l.powi(-2) - l) * h * h;
        let f = o.reactions.last().map(|r| r.z.abs()).unwrap_or(f64::NAN);
        o.notes = if which == "homogeneous" {
            format!(
                "force {f:.5e} N (rel {:.1e}); V/V0-1 {:.1e}",
                (f - exact) / exact,
                o.volume_ratio - 1.0
            )
        } else {
            format!("force {f:.5e} N; V/V0-1 {:.1e}", o.volume_ratio - 1.0)
        };
    }
    o
}

/// The block (Hermite 1x1x1, symmetry) with the x face displaced to `strain`, penalty
/// formulation with `kappa/mu`.
fn penalty(kappa_over_mu: f64, form: VolumetricForm, strain: f64) -> Outcome {
    let mut bcs = sym3();
    bcs.push(BoundaryCondition::Displacement {
        faces: "x_max".into(),
        value: [Some(-0.080 * strain), None, None],
    });
    let p = box_problem(
        BLOCK,
        [1, 1, 1],
        ElementKind::Hermite,
        C1,
        Incompressibility::Penalty {
            kappa_over_mu,
            form,
        },
        bcs,
        SolverSettings::default(),
    )
    .expect("problem");
    let name = format!(
        "{}, kappa/mu = {kappa_over_mu:e}, {:.1} %",
        form.name(),
        strain * 100.0
    );
    let mut o = solve("penalty", &name, &p, vec![]);
    if o.converged() {
        let exact = exact_block_force(C1, 1.0 - strain);
        let f = o.reactions[3].x.abs();
        o.notes = format!(
            "V/V0-1 {:.2e}; force {f:.4} N (mixed exact {exact:.4}, rel {:.1e})",
            o.volume_ratio - 1.0,
            (f - exact) / exact
        );
    }
    o
}

/// The block of `crates/contact/tests/friction.rs`: Hermite 2x2x2, symmetry y and z only,
/// compressed 20 % between two plates with friction `mu` (8 load steps, 60 iterations).
/// `sides`: the free sides `y_max`, `z_max` can touch the plates too (as that test does since
/// the consistent slip tangent); `symmetric`: the symmetrised slip tangent with `LDL^T`
/// (`symmetric_friction = true`) instead of the consistent one with sparse LU.
fn friction(mu: f64, sides: bool, symmetric: bool) -> Outcome {
    let p = box_problem(
        BLOCK,
        [2, 2, 2],
        ElementKind::Hermite,
        C1,
        Incompressibility::Mixed,
        vec![symmetry("y_min"), symmetry("z_min")],
        SolverSettings {
            load_steps: 8,
            max_iterations: 60,
            ..Default::default()
        },
    )
    .expect("problem");
    let plate = |name: &str, nx: f64, x: f64| PlateSpec {
        name: name.into(),
        normal: [nx, 0.0, 0.0],
        point: [x, 0.06, 0.08],
        travel: 0.008,
        to: None,
        start_touching: false,
        size: None,
        t1: None,
        friction: mu,
    };
    let mut surfaces = vec!["x_min".to_string(), "x_max".to_string()];
    if sides {
        surfaces.extend(["y_max".to_string(), "z_max".to_string()]);
    }
    let settings = ContactSettings {
        surfaces,
        symmetric_friction: symmetric,
        ..Default::default()
    };
    let c = ContactSet::new(
        &p,
        &[plate("left", 1.0, 0.0), plate("right", -1.0, 0.080)],
        &settings,
    )
    .expect("contact");
    let name = format!(
        "mu = {mu}, {} tangent{}",
        if symmetric {
            "symmetrised (LDL^T)"
        } else {
            "consistent (LU)"
        },
        if sides { ", sides may touch" } else { "" }
    );
    let mut o = solve("friction", &name, &p, vec![Box::new(c)]);
    if !o.plates.is_null() {
        o.notes = format!(
            "force {:.4} N, tangential {:.4} N (at lambda {:.3})",
            o.normal_force(1),
            o.plate_field(1, "tangential_force"),
            o.lambda
        );
    }
    o
}

// ---------------------------------------------------------------------------------------------
// CI tests (a representative subset)
// ---------------------------------------------------------------------------------------------

#[test]
fn block_compressed_to_50_60_70_percent_converges() {
    for s in [0.5, 0.6, 0.7] {
        for o in [
            block_plate(s, [1, 1, 1]),
            block_displacement(s, [1, 1, 1], ElementKind::Hermite),
        ] {
            print(&o);
            assert_sane(&o);
            assert!(o.converged(), "{}: {:?}", o.case, o.error);
            let exact = exact_block_force(C1, 1.0 - s);
            let f = if o.plates.is_null() {
                o.reactions[3].x.abs()
            } else {
                o.normal_force(0)
            };
            assert!(
                (f - exact).abs() < 1e-3 * exact,
                "{}: force {f} vs {exact}",
                o.case
            );
        }
    }
}

#[test]
fn phantom_compressions_never_panic() {
    // 50 % of the semi-axis (the benchmark is 37.5 %): must converge; 70 % may fail, but with a
    // typed error and the last converged state
    for (view, s) in [("ml", 0.5), ("cc", 0.5), ("ml", 0.7)] {
        let o = phantom_compression(view, s, 1);
        print(&o);
        assert_sane(&o);
        if s <= 0.5 {
            assert!(o.converged(), "{}: {:?}", o.case, o.error);
        } else if !o.converged() {
            assert!(o.lambda < 1.0);
        }
    }
}

#[test]
fn gravity_extremes_never_panic_and_moderate_loads_converge() {
    for (kind, ratio) in [("prone", 0.1), ("prone", 3.0), ("supine", 3.0)] {
        let o = phantom_gravity(kind, ratio, false);
        print(&o);
        assert_sane(&o);
        if ratio <= 1.0 {
            assert!(o.converged(), "{}: {:?}", o.case, o.error);
            assert!((o.volume_ratio - 1.0).abs() < 1e-6);
        }
    }
}

/// Max |u - u_ref| / max |u_ref| over all dofs.
fn relative_difference(u: &[Vector3<f64>], r: &[Vector3<f64>]) -> f64 {
    let scale = r.iter().map(|v| v.amax()).fold(0.0, f64::max);
    u.iter()
        .zip(r)
        .map(|(a, b)| (a - b).amax())
        .fold(0.0, f64::max)
        / scale
}

/// The c1 sweep of one scene: rows, the worst displacement difference and the worst relative
/// deviation of reaction / c1 and pressure / c1 from the c1 = 426 Pa reference.
fn c1_sweep(which: &str, c1s: &[f64]) -> (Vec<Outcome>, f64, f64) {
    let reference = c1_scene(which, C1);
    assert_sane(&reference);
    assert!(reference.converged(), "{which}: {:?}", reference.error);
    let react_ref: Vec<Vector3<f64>> = reference.reactions.iter().map(|r| r / C1).collect();
    let fscale = react_ref.iter().map(|r| r.amax()).fold(0.0, f64::max);
    let pscale = reference
        .pressure
        .iter()
        .map(|p| p.abs())
        .fold(0.0, f64::max)
        / C1;
    let (mut du_max, mut df_max) = (0.0f64, 0.0f64);
    let mut rows = Vec::new();
    for &c1 in c1s {
        let mut o = c1_scene(which, c1);
        assert_sane(&o);
        if o.converged() {
            let du = relative_difference(&o.u, &reference.u);
            let df = o
                .reactions
                .iter()
                .zip(&react_ref)
                .map(|(r, q)| (r / c1 - q).amax())
                .fold(0.0, f64::max)
                / fscale;
            let dp = o
                .pressure
                .iter()
                .zip(&reference.pressure)
                .map(|(p, q)| (p / c1 - q / C1).abs())
                .fold(0.0, f64::max)
                / pscale;
            du_max = du_max.max(du);
            df_max = df_max.max(df).max(dp);
            o.notes = format!(
                "max|u - u(426)|/max|u| {du:.1e}; reactions/c1 rel {df:.1e}; p/c1 rel {dp:.1e}"
            );
        }
        rows.push(o);
    }
    (rows, du_max, df_max)
}

#[test]
fn displacement_solution_does_not_depend_on_c1_and_forces_scale_linearly() {
    for which in ["homogeneous", "clamped"] {
        let (rows, du, df) = c1_sweep(which, &[1.0, 1e6]);
        for o in &rows {
            print(o);
            assert!(o.converged(), "{}: {:?}", o.case, o.error);
        }
        println!("{which}: worst displacement difference {du:.2e}, force/c1 {df:.2e}");
        assert!(du < 1e-8, "{which}: displacement depends on c1: {du:e}");
        assert!(df < 1e-8, "{which}: forces not linear in c1: {df:e}");
    }
}

#[test]
fn aspect_ratio_1_to_20_converges() {
    for (n, kind) in [
        ([1, 1, 1], ElementKind::Hermite),
        ([2, 2, 2], ElementKind::Lagrange),
    ] {
        for which in ["homogeneous", "clamped"] {
            let o = aspect(20.0, n, kind, which);
            print(&o);
            assert_sane(&o);
            assert!(o.converged(), "{}: {:?}", o.case, o.error);
            if which == "homogeneous" {
                let l = 0.7f64;
                let exact = 2.0 * C1 * (l.powi(-2) - l) * 1e-4;
                let f = o.reactions.last().unwrap().z.abs();
                assert!(
                    (f - exact).abs() < 1e-6 * exact,
                    "{}: {f} vs {exact}",
                    o.case
                );
            }
        }
    }
}

#[test]
fn stiff_penalty_converges_or_fails_with_a_typed_error() {
    for k in [10.0, 1e6] {
        let o = penalty(k, VolumetricForm::SimoTaylor, 0.375);
        print(&o);
        assert_sane(&o);
        if k <= 1e3 {
            assert!(o.converged(), "{}: {:?}", o.case, o.error);
        }
        if o.converged() {
            // the volume error falls like mu / kappa
            assert!(
                (o.volume_ratio - 1.0).abs() < 10.0 / k,
                "{}",
                o.volume_ratio
            );
        }
    }
}

#[test]
fn friction_mu_1_converges_when_the_sides_may_touch_and_fails_cleanly_otherwise() {
    // the consistent slip tangent (GMRES or sparse LU) converges at mu = 1 when the sides may touch
    // the plates (crates/contact/tests/friction.rs); with only the end faces as contact surfaces
    // it is not expected to (docs/stability.md, failure 1), but must end with a typed error and a
    // finite last converged state
    let o = friction(1.0, true, false);
    print(&o);
    assert_sane(&o);
    assert!(o.converged(), "{}: {:?}", o.case, o.error);
    let o = friction(1.0, false, false);
    print(&o);
    assert_sane(&o);
    if !o.converged() {
        assert!(o.lambda < 1.0);
    }
}

// ---------------------------------------------------------------------------------------------
// the full sweep
// ---------------------------------------------------------------------------------------------

fn table(rows: &[Outcome]) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "| group | case | result | unknowns | steps | cut-backs | Newton its | wall [s] | last converged lambda | smallest det F | unstable directions per step | observations |"
    );
    let _ = writeln!(t, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    for o in rows {
        let _ = writeln!(
            t,
            "| {} | {} | {} | {} | {} | {} | {} | {:.2} | {} | {} | {} | {} |",
            o.group,
            o.case,
            o.status(),
            o.unknowns,
            o.steps,
            o.cutbacks,
            o.newton,
            o.wall,
            if o.converged() {
                "1".to_string()
            } else {
                format!("{:.4}", o.lambda)
            },
            match o.smallest_det_f {
                Some(d) if d.det_f <= 0.0 =>
                    format!("**{:.3}** (fold, element {})", d.det_f, d.element),
                Some(d) => format!("{:.3}", d.det_f),
                None => "-".into(),
            },
            unstable_column(&o.unstable),
            o.notes.replace('|', "/")
        );
    }
    t
}

/// The unstable directions of each accepted step, `-` where not known (a non-symmetric or
/// singular tangent), bold when any is positive.
fn unstable_column(steps: &[Option<usize>]) -> String {
    let list = steps
        .iter()
        .map(|u| u.map_or("-".to_string(), |n| n.to_string()))
        .collect::<Vec<_>>()
        .join(", ");
    if steps.iter().any(|u| u.is_some_and(|n| n > 0)) {
        format!("**{list}**")
    } else {
        list
    }
}

fn failures(rows: &[Outcome]) -> String {
    let mut t = String::new();
    for o in rows.iter().filter(|o| !o.converged()) {
        let (k, m) = o.error.as_ref().unwrap();
        let _ = writeln!(t, "### {} / {}\n", o.group, o.case);
        let _ = writeln!(t, "- error ({k}): `{m}`");
        let _ = writeln!(
            t,
            "- returned state: load factor {:.4}, finite: {}",
            o.lambda, o.finite
        );
        let _ = writeln!(t, "- cut-backs ({}):", o.cuts.len());
        let n = o.cuts.len();
        for (i, (l, r)) in o.cuts.iter().enumerate() {
            if i < 4 || i + 4 >= n {
                let _ = writeln!(t, "  - at {l:.5}: {r}");
            } else if i == 4 {
                let _ = writeln!(t, "  - ...");
            }
        }
        let h: Vec<String> = o
            .last_history
            .iter()
            .map(|(_, r)| format!("{r:.1e}"))
            .collect();
        if let Some((l, _)) = o.last_history.first() {
            let _ = writeln!(
                t,
                "- |R_u| / force scale in the last attempt (lambda {l:.5}): {}",
                h.join(", ")
            );
        }
        let _ = writeln!(t);
    }
    t
}

#[test]
#[ignore = "the full sweep (minutes): cargo test --release -p mamma-workflow --test integration -- --ignored --nocapture stability::full_sweep"]
fn full_sweep() {
    let mut rows: Vec<Outcome> = Vec::new();
    let table_path = std::env::var("STABILITY_TABLE").ok();
    // the table so far is rewritten after every case (a long sweep can be watched or stopped)
    let push = |o: Outcome, rows: &mut Vec<Outcome>| {
        print(&o);
        assert_sane(&o);
        rows.push(o);
        if let Some(path) = &table_path {
            let _ = std::fs::write(path, table(rows));
        }
    };
    // STABILITY_ONLY=friction,penalty (a comma list of groups: block, phantom, gravity, c1,
    // aspect, penalty, friction, symmetrised) runs part of the sweep
    let only = std::env::var("STABILITY_ONLY").ok();
    let want = |g: &str| {
        only.as_ref()
            .is_none_or(|o| o.split(',').any(|x| x.trim() == g))
    };
    // the brief's range (50-70 %) and beyond it (80, 90 %) to find the envelope
    for s in [0.375, 0.5, 0.6, 0.7, 0.8, 0.9]
        .into_iter()
        .filter(|_| want("block"))
    {
        push(block_plate(s, [1, 1, 1]), &mut rows);
        push(block_plate(s, [2, 2, 2]), &mut rows);
        push(
            block_displacement(s, [1, 1, 1], ElementKind::Hermite),
            &mut rows,
        );
        push(
            block_displacement(s, [2, 2, 2], ElementKind::Hermite),
            &mut rows,
        );
        push(
            block_displacement(s, [2, 2, 2], ElementKind::Lagrange),
            &mut rows,
        );
    }
    for view in ["ml", "cc"].into_iter().filter(|_| want("phantom")) {
        for s in [0.375, 0.5, 0.6, 0.7, 0.8] {
            push(phantom_compression(view, s, 1), &mut rows);
        }
    }
    for kind in ["prone", "supine"].into_iter().filter(|_| want("gravity")) {
        for ratio in [0.1, 0.3, 1.0, 1.382, 2.0, 3.0, 5.0, 10.0] {
            push(phantom_gravity(kind, ratio, false), &mut rows);
        }
        for ratio in [1.0, 3.0] {
            push(phantom_gravity(kind, ratio, true), &mut rows);
        }
    }
    let c1s = [1.0, 10.0, 100.0, 1e3, 1e4, 1e5, 1e6];
    let mut c1_summary = String::new();
    for which in ["homogeneous", "clamped"]
        .into_iter()
        .filter(|_| want("c1"))
    {
        let (r, du, df) = c1_sweep(which, &c1s);
        let _ = writeln!(
            c1_summary,
            "- {which}: worst max|u - u(426)|/max|u| = {du:.2e}, worst reaction/c1 and pressure/c1 deviation = {df:.2e}"
        );
        for o in r {
            push(o, &mut rows);
        }
    }
    for r in [1.0, 5.0, 10.0, 20.0, 50.0, 200.0]
        .into_iter()
        .filter(|_| want("aspect"))
    {
        for (n, kind) in [
            ([1, 1, 1], ElementKind::Hermite),
            ([1, 1, 4], ElementKind::Hermite),
            ([2, 2, 2], ElementKind::Lagrange),
        ] {
            for which in ["homogeneous", "clamped"] {
                push(aspect(r, n, kind, which), &mut rows);
            }
        }
    }
    for k in [10.0, 100.0, 1e3, 1e4, 1e5, 1e6, 1e8, 1e10]
        .into_iter()
        .filter(|_| want("penalty"))
    {
        push(penalty(k, VolumetricForm::SimoTaylor, 0.375), &mut rows);
    }
    for k in [1e3, 1e6].into_iter().filter(|_| want("penalty")) {
        push(penalty(k, VolumetricForm::Quadratic, 0.375), &mut rows);
        push(penalty(k, VolumetricForm::LogQuadratic, 0.375), &mut rows);
        push(penalty(k, VolumetricForm::SimoTaylor, 0.6), &mut rows);
    }
    for sides in [true, false].into_iter().filter(|_| want("friction")) {
        for mu in [0.0, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0] {
            push(friction(mu, sides, false), &mut rows);
        }
    }
    // the symmetrised slip tangent (the state before the consistent one): slow, linear
    // convergence; mu = 0.7 with sides crawls through ~800 load steps
    for (mu, sides) in [
        (0.1, true),
        (0.3, true),
        (0.5, true),
        (0.7, true),
        (1.0, true),
        (0.3, false),
        (1.0, false),
    ]
    .into_iter()
    .filter(|_| want("symmetrised"))
    {
        push(friction(mu, sides, true), &mut rows);
    }
    let mut doc = table(&rows);
    let _ = writeln!(doc, "\nc1 scaling:\n\n{c1_summary}");
    let _ = writeln!(doc, "## Failures in detail\n\n{}", failures(&rows));
    println!("\n{doc}");
    if let Some(path) = &table_path {
        std::fs::write(path, &doc).expect("write the table");
    }
}

/// Diagnosis of the frictional failures: how far the free sides (`y_max`, `z_max`, not contact
/// surfaces) pass through the plates at the returned state, and whether more iterations or
/// smaller steps help.
/// `cargo test --release -p mamma-workflow --test integration -- --ignored --nocapture stability::friction_diagnosis`
#[test]
#[ignore = "diagnosis (a minute)"]
fn friction_diagnosis() {
    for (mu, sides) in [(0.5, false), (1.0, false), (1.0, true), (0.3, false)] {
        let o = friction(mu, sides, false);
        print(&o);
        // rebuild the problem to evaluate the returned state
        let p = box_problem(
            BLOCK,
            [2, 2, 2],
            ElementKind::Hermite,
            C1,
            Incompressibility::Mixed,
            vec![symmetry("y_min"), symmetry("z_min")],
            SolverSettings::default(),
        )
        .unwrap();
        let state = State {
            displacement: o.u.clone(),
            pressure: o.pressure.clone(),
            load_factor: o.lambda,
        };
        let (left, right) = (0.008 * o.lambda, 0.080 - 0.008 * o.lambda);
        let mut worst: f64 = 0.0;
        let m = 8;
        for e in 0..p.mesh.n_elements() {
            for i in 0..=m {
                for j in 0..=m {
                    for k in 0..=m {
                        let xi = [
                            i as f64 / m as f64,
                            j as f64 / m as f64,
                            k as f64 / m as f64,
                        ];
                        let r = p.mesh.point(e, xi);
                        let x = state.deformed_point(&p, e, xi);
                        if (r.y - 0.12).abs() < 1e-12 || (r.z - 0.16).abs() < 1e-12 {
                            worst = worst.max(x.x - right).max(left - x.x);
                        }
                    }
                }
            }
        }
        // every lattice point, the inverted ones included (`State::evaluate` refuses det F <= 0,
        // so a minimum over its successes misses a fold)
        let min_j = state
            .smallest_det_f(&p, m + 1)
            .map_or(f64::NAN, |s| s.det_f);
        println!(
            "  mu {mu}, sides {sides}: at lambda {:.4} the free sides pass {:.3} mm through the plates; min det F on a 9^3 grid {min_j:.3}",
            o.lambda,
            worst * 1e3
        );
    }
}

/// Diagnosis of the supine failure at rho g L / mu = 10: every cut-back reason.
/// `cargo test --release -p mamma-workflow --test integration -- --ignored --nocapture stability::gravity_diagnosis`
#[test]
#[ignore = "diagnosis"]
fn gravity_diagnosis() {
    let o = phantom_gravity("supine", 10.0, false);
    print(&o);
    for (l, r) in &o.cuts {
        println!("  cut back at {l:.5}: {r}");
    }
    println!(
        "  last attempt |R_u|/F: {:?}",
        o.last_history
            .iter()
            .map(|h| format!("{:.1e}", h.1))
            .collect::<Vec<_>>()
    );
}

/// Where the elements that invert in the supine failure are (reference centroids).
#[test]
#[ignore = "diagnosis"]
fn gravity_diagnosis_elements() {
    let mesh = mamma_hermite::PhantomSpec::level(mamma_hermite::PhantomPart::Quarter, 1)
        .build(ElementKind::Hermite)
        .unwrap();
    let skin: std::collections::BTreeSet<usize> = mesh
        .face_set("skin")
        .unwrap()
        .iter()
        .map(|f| f.element)
        .collect();
    let chest: std::collections::BTreeSet<usize> = mesh
        .face_set("chest_wall")
        .unwrap()
        .iter()
        .map(|f| f.element)
        .collect();
    for e in [12, 13, 22, 25] {
        let c = mesh.point(e, [0.5, 0.5, 0.5]);
        println!(
            "element {e}: centroid ({:.1}, {:.1}, {:.1}) mm, on the skin: {}, on the chest wall: {}",
            c.x * 1e3,
            c.y * 1e3,
            c.z * 1e3,
            skin.contains(&e),
            chest.contains(&e)
        );
    }
}
