//! Material regions in the solver: two materials in series against their analytic solution, a
//! region with the default's own law changing nothing, mixed and penalty materials side by side,
//! and the errors of `Problem::with_regions`.
use mamma_hermite::region::Shape;
use mamma_hermite::{BoxSpec, ElementKind, Mesh, RegionError, Selector};
use mamma_material::{MaterialSpec, NeoHookean, VolumetricForm};
use mamma_mechanics::*;

const C1: f64 = 426.0;
const BAR: [f64; 3] = [0.080, 0.120, 0.160];

fn sym(faces: &str) -> BoundaryCondition {
    BoundaryCondition::Symmetry {
        faces: faces.into(),
        component: None,
    }
}

/// The block with `x_max` pushed by `dx` \[m\]; `confined`: the lateral faces on symmetry planes
/// as well (uniaxial strain), else free (uniaxial stress).
fn bar(
    mesh: Mesh,
    inc: Incompressibility,
    dx: f64,
    confined: bool,
    settings: SolverSettings,
) -> Problem {
    let mut bcs = vec![sym("x_min"), sym("y_min"), sym("z_min")];
    if confined {
        bcs.extend([sym("y_max"), sym("z_max")]);
    }
    bcs.push(BoundaryCondition::Displacement {
        faces: "x_max".into(),
        value: [Some(dx), None, None],
    });
    Problem::new(
        mesh,
        Box::new(NeoHookean::new(C1).unwrap()),
        inc,
        bcs,
        None,
        vec![],
        settings,
    )
    .unwrap()
}

fn elements_below_x(mesh: &Mesh, x: f64) -> Vec<usize> {
    (0..mesh.n_elements())
        .filter(|&e| mesh.point(e, [0.5; 3]).x < x)
        .collect()
}

fn solve(p: &Problem) -> (Solution, f64) {
    let mut solver = Solver::new(p, vec![]).unwrap();
    let sol = solver
        .solve(&mut |_| {})
        .unwrap_or_else(|f| panic!("{}", f.error));
    let fx = solver.reactions(&sol.residual).last().unwrap()[0];
    (sol, fx)
}

/// Nominal stress `P_xx` of neo-Hookean + Simo-Taylor in uniaxial strain `F = diag(l, 1, 1)`:
/// `W = c1 (l^(4/3) + 2 l^(-2/3) - 3) + kappa/4 (l^2 - 1 - 2 ln l)`, `P = dW/dl`.
fn confined_stress(c1: f64, kappa: f64, l: f64) -> f64 {
    c1 * 4.0 / 3.0 * (l.powf(1.0 / 3.0) - l.powf(-5.0 / 3.0)) + kappa / 2.0 * (l - 1.0 / l)
}

/// Bisection for the root of a function increasing on `[lo, hi]`.
fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The two-material bar in uniaxial strain, the parts `x < L/2` (c1) and `x > L/2` (ratio * c1)
/// in series: equal nominal stress, total length `L + dx`. Returns `(l_a, l_b, force)`.
fn series_solution(ratio: f64, kappa_over_mu: f64, dx: f64) -> (f64, f64, f64) {
    let (ca, cb) = (C1, ratio * C1);
    let (ka, kb) = (kappa_over_mu * 2.0 * ca, kappa_over_mu * 2.0 * cb);
    let half = 0.5 * BAR[0];
    let lb_of = |la: f64| {
        let p = confined_stress(ca, ka, la);
        bisect(|lb| confined_stress(cb, kb, lb) - p, 0.05, 5.0)
    };
    let la = bisect(|la| half * la + half * lb_of(la) - (BAR[0] + dx), 0.05, 5.0);
    let force = confined_stress(ca, ka, la) * BAR[1] * BAR[2];
    (la, lb_of(la), force)
}

/// Two materials in series (c1 and 5 c1, each with a Simo-Taylor penalty kappa = 2 mu0 of its own),
/// the bar in uniaxial strain compressed by 30 %: the exact solution is homogeneous in each part.
/// Trilinear elements represent it (displacement piecewise linear): stretches and force to 1e-9.
/// Tricubic Hermite elements are C1, so the strain jump at the interface is out of their reach:
/// the error is measured and shrinks with the element size at the interface. With derivative
/// versions at the interface (`Mesh::with_interface_versions`: the derivatives across it are
/// per material, the field C0 there) Hermite elements represent it too: 1e-9.
#[test]
fn two_materials_in_series_match_the_analytic_solution() {
    let (ratio, kom, dx) = (5.0, 2.0, -0.024);
    let (la, lb, force) = series_solution(ratio, kom, dx);
    println!("analytic: stretch {la:.9} (c1), {lb:.9} ({ratio} c1), force {force:.9} N");
    let inc = Incompressibility::Penalty {
        kappa_over_mu: kom,
        form: VolumetricForm::SimoTaylor,
    };
    let mut hermite_errors = Vec::new();
    for (kind, n, versioned) in [
        (ElementKind::Lagrange, 2, false),
        (ElementKind::Lagrange, 4, false),
        (ElementKind::Hermite, 2, false),
        (ElementKind::Hermite, 4, false),
        (ElementKind::Hermite, 8, false),
        (ElementKind::Hermite, 2, true),
        (ElementKind::Hermite, 4, true),
    ] {
        let mesh = BoxSpec::seed_block([n, 1, 1]).build(kind).unwrap();
        let stiff: Vec<usize> = (0..mesh.n_elements())
            .filter(|e| !elements_below_x(&mesh, 0.5 * BAR[0]).contains(e))
            .collect();
        let mesh = if versioned {
            let class: Vec<usize> = (0..mesh.n_elements())
                .map(|e| usize::from(stiff.contains(&e)))
                .collect();
            let (m, report) = mesh.with_interface_versions(&class).unwrap();
            assert_eq!(report.versioned_nodes, 4, "{report:?}");
            m
        } else {
            mesh
        };
        let regions = MaterialRegions::new()
            .material("stiff", MaterialSpec::NeoHookean { c1: ratio * C1 }, inc)
            .region(
                "right half",
                Selector::Elements { elements: stiff },
                "stiff",
            );
        let p = bar(mesh, inc, dx, true, SolverSettings::default())
            .with_regions(regions)
            .unwrap();
        let (sol, fx) = solve(&p);
        let mut stretch_err: f64 = 0.0;
        for e in 0..p.mesh.n_elements() {
            for xi in [[0.1, 0.5, 0.5], [0.5, 0.2, 0.8], [0.9, 0.9, 0.1]] {
                let pv = sol.state.evaluate(&p, e, xi).unwrap();
                let expect = if pv.reference.x < 0.5 * BAR[0] {
                    la
                } else {
                    lb
                };
                stretch_err = stretch_err.max((pv.f[(0, 0)] - expect).abs());
            }
        }
        let force_err = (fx.abs() - force.abs()) / force.abs();
        println!(
            "{kind:?} {n}x1x1{}: max |F_xx - stretch| = {stretch_err:.2e}, force {:.9} N (rel. error {force_err:.2e})",
            if versioned { " versioned" } else { "" },
            fx.abs()
        );
        match kind {
            _ if versioned => {
                assert!(stretch_err < 1e-9, "stretch error {stretch_err}");
                assert!(force_err.abs() < 1e-9, "force error {force_err}");
            }
            ElementKind::Lagrange => {
                assert!(stretch_err < 1e-9, "stretch error {stretch_err}");
                assert!(force_err.abs() < 1e-9, "force error {force_err}");
            }
            ElementKind::Hermite => hermite_errors.push(force_err.abs()),
        }
    }
    assert!(
        hermite_errors.windows(2).all(|w| w[1] < w[0]),
        "Hermite force errors must shrink with refinement: {hermite_errors:?}"
    );
}

/// A region that assigns the default's own law reproduces the homogeneous solve exactly (the
/// lookup changes which object is evaluated, not what it computes), and the reference shear
/// modulus stays the law's.
#[test]
fn a_region_with_the_default_law_changes_nothing() {
    let mesh = BoxSpec::seed_block([2, 2, 2])
        .build(ElementKind::Hermite)
        .unwrap();
    let plain = bar(
        mesh.clone(),
        Incompressibility::Mixed,
        -0.03,
        false,
        SolverSettings::default(),
    );
    let regions = MaterialRegions::new()
        .material(
            "same",
            MaterialSpec::NeoHookean { c1: C1 },
            Incompressibility::Mixed,
        )
        .region(
            "ball",
            Selector::Within(Shape::Sphere {
                centre: [0.0; 3],
                radius: 0.07,
            }),
            "same",
        )
        .region(
            "back to default",
            Selector::Within(Shape::Box {
                min: [0.0; 3],
                max: [0.02, 0.02, 0.02],
            }),
            DEFAULT_MATERIAL,
        );
    let split = bar(
        mesh,
        Incompressibility::Mixed,
        -0.03,
        false,
        SolverSettings::default(),
    )
    .with_regions(regions)
    .unwrap();
    let v = split.tissues().unwrap().reference_volumes();
    assert!(v[0] > 0.0 && v[1] > 0.0, "{v:?}");
    assert!((v.iter().sum::<f64>() - BAR.iter().product::<f64>()).abs() < 1e-15);
    assert_eq!(split.shear_modulus(), 2.0 * C1);
    let (a, fa) = solve(&plain);
    let (b, fb) = solve(&split);
    assert_eq!(a.report.newton_iterations, b.report.newton_iterations);
    assert!(((fa - fb) / fa).abs() < 1e-13, "{fa} vs {fb}");
    let exact = 2.0 * C1 * (0.625 - 0.625f64.powi(-2)) * BAR[1] * BAR[2];
    assert!(((fb - exact) / exact).abs() < 1e-6);
    // J = 1 everywhere in the homogeneous solution: every material keeps its volume
    let vols = split.material_volumes(&b.state).unwrap();
    assert_eq!(vols.len(), 2);
    for (k, [v0, v]) in vols.iter().enumerate() {
        assert!((v0 - v).abs() < 1e-12 * v0, "material {k}: {v0} -> {v}");
        assert!((v0 - split.tissues().unwrap().reference_volumes()[k]).abs() < 1e-15);
    }
}

/// Mixed and penalty materials in one problem: the stiff right half is a penalty material, so
/// the pressure unknowns of the nodes touching only its elements are fixed to 0; the solve
/// converges quadratically and the free left half stays (nearly) isochoric.
#[test]
fn mixed_and_penalty_materials_side_by_side() {
    let mesh = BoxSpec::seed_block([4, 1, 1])
        .build(ElementKind::Hermite)
        .unwrap();
    let right: Vec<usize> = (0..mesh.n_elements())
        .filter(|e| !elements_below_x(&mesh, 0.04).contains(e))
        .collect();
    let regions = MaterialRegions::new()
        .material(
            "penalty",
            MaterialSpec::NeoHookean { c1: 3.0 * C1 },
            Incompressibility::Penalty {
                kappa_over_mu: 100.0,
                form: VolumetricForm::SimoTaylor,
            },
        )
        .region("right", Selector::Elements { elements: right }, "penalty");
    let p = bar(
        mesh,
        Incompressibility::Mixed,
        -0.01,
        false,
        SolverSettings::default(),
    )
    .with_regions(regions)
    .unwrap();
    let layout = DofLayout::new(&p).unwrap();
    // 4 x 1 x 1 elements: 5 node layers of 4 nodes; layers 3 and 4 (x = 0.06, 0.08) touch only
    // penalty elements, and layer 4's x-face carries no other condition on pressures
    let fixed_p = (layout.n_u..layout.n_total())
        .filter(|k| layout.prescribed.contains_key(k))
        .count();
    assert_eq!(fixed_p, 8);
    assert!(p.is_mixed());
    let (sol, fx) = solve(&p);
    let last: Vec<f64> = sol
        .report
        .iterations
        .iter()
        .rev()
        .take(3)
        .map(|it| it.residual_displacement)
        .collect();
    println!("force {fx:.6} N, last residuals {last:?}");
    assert!(fx < 0.0);
    // quadratic convergence: observed order log(r3/r2) / log(r2/r1) over the last three
    let order = (last[0] / last[1]).ln() / (last[1] / last[2]).ln();
    assert!(order > 1.5, "observed order {order}");
    // the weak constraint holds the volume of the mixed half exactly (the pressure functions of
    // its nodes sum to 1 on its elements); point-wise J is free to stray on this coarse mesh
    let q = p.quadrature();
    let (mut v0, mut v) = (0.0, 0.0);
    for e in (0..p.mesh.n_elements()).filter(|&e| p.mesh.point(e, [0.5; 3]).x < 0.04) {
        for (xi, w) in q.points.iter().zip(&q.weights) {
            let dv = p.mesh.point_and_jacobian(e, *xi).1.determinant() * w;
            v0 += dv;
            v += sol.state.evaluate(&p, e, *xi).unwrap().j * dv;
        }
    }
    println!("mixed half: V/V0 - 1 = {:.2e}", v / v0 - 1.0);
    assert!((v / v0 - 1.0).abs() < 1e-10);
}

#[test]
fn region_errors_are_typed() {
    let mesh = BoxSpec::seed_block([1, 1, 1])
        .build(ElementKind::Hermite)
        .unwrap();
    let base = || {
        bar(
            mesh.clone(),
            Incompressibility::Mixed,
            -0.01,
            false,
            SolverSettings::default(),
        )
    };
    let nh = MaterialSpec::NeoHookean { c1: 1000.0 };
    let unknown =
        MaterialRegions::new().region("r", Selector::Elements { elements: vec![0] }, "tumour");
    assert!(matches!(
        base().with_regions(unknown),
        Err(MechanicsError::InvalidParameter { value, .. }) if value == "tumour"
    ));
    let twice = MaterialRegions::new()
        .material("a", nh.clone(), Incompressibility::Mixed)
        .material("a", nh.clone(), Incompressibility::Mixed);
    assert!(matches!(
        base().with_regions(twice),
        Err(MechanicsError::InvalidParameter { .. })
    ));
    let reserved =
        MaterialRegions::new().material(DEFAULT_MATERIAL, nh.clone(), Incompressibility::Mixed);
    assert!(base().with_regions(reserved).is_err());
    let empty = MaterialRegions::new()
        .material("a", nh.clone(), Incompressibility::Mixed)
        .region(
            "outside",
            Selector::Within(Shape::Sphere {
                centre: [1.0; 3],
                radius: 0.01,
            }),
            "a",
        );
    assert!(matches!(
        base().with_regions(empty),
        Err(MechanicsError::Region(RegionError::EmptyRegion { region })) if region == "outside"
    ));
    let bad_law = MaterialRegions::new().material(
        "a",
        MaterialSpec::NeoHookean { c1: -1.0 },
        Incompressibility::Mixed,
    );
    assert!(matches!(
        base().with_regions(bad_law),
        Err(MechanicsError::MaterialDefinition(_))
    ));
    let bad_kappa = MaterialRegions::new().material(
        "a",
        nh,
        Incompressibility::Penalty {
            kappa_over_mu: 0.0,
            form: VolumetricForm::Quadratic,
        },
    );
    assert!(matches!(
        base().with_regions(bad_kappa),
        Err(MechanicsError::InvalidField {
            field: ProblemField::KappaOverMu,
            ..
        })
    ));
}

/// The stiff sphere (5x) at 1 % compression on the coarsest graded mesh: the inclusion strain is
/// close to Eshelby's uniform small-strain value (the study, `examples/eshelby.rs`, refines it).
#[test]
fn stiff_sphere_strain_is_near_eshelby_on_a_coarse_mesh() {
    use mamma_mechanics::regions::eshelby::EshelbySpec;
    let spec = EshelbySpec::default();
    let p = spec.problem().unwrap();
    let (sol, _) = solve(&p);
    let s = spec.inclusion_strain(&p, &sol.state).unwrap();
    println!(
        "{} inclusion points: strain {:.6e} (std/mean {:.2e}), Eshelby {:.6e}, rel. error {:+.2e}",
        s.points,
        s.mean,
        s.std_dev / s.mean.abs(),
        s.eshelby,
        s.relative_error()
    );
    assert!(s.points > 0);
    // the softer matrix takes most of the strain: well below the remote 1 %
    assert!(s.mean.abs() < 0.6 * spec.strain);
    assert!(s.relative_error().abs() < 0.25, "{s:?}");
}

/// A NIfTI label volume written by the test (1 = fat, 2 = a gland ellipsoid inside the phantom,
/// 0 = air outside), read back and mapped to two materials on the quarter phantom: the gland's
/// Gauss-point volume against a quarter of the ellipsoid's, the fat against the rest.
#[test]
fn nifti_label_volume_assigns_fat_and_gland_on_the_phantom() {
    use mamma_hermite::{LabelVolume, PhantomPart, PhantomSpec};
    use nalgebra::Vector3;
    use std::sync::Arc;
    let spec = PhantomSpec::level(PhantomPart::Quarter, 1);
    let mesh = spec.build(ElementKind::Hermite).unwrap();
    let [a, b, c] = spec.semi_axes;
    let (centre, axes) = ([0.0, 0.05, 0.0], [0.02, 0.035, 0.05]);
    let voxel = 0.5e-3;
    let dims = [a, b, c].map(|s| (s / voxel).ceil() as usize + 3);
    let origin = Vector3::repeat(-voxel);
    let vol = LabelVolume::from_fn(origin, [voxel; 3], dims, |x| {
        let r = |k: usize, s: f64| ((x[k] - centre[k]) / s).powi(2);
        let outside = (x.x / a).powi(2) + (x.y / b).powi(2) + (x.z / c).powi(2) > 1.0 || x.y < 0.0;
        if r(0, axes[0]) + r(1, axes[1]) + r(2, axes[2]) <= 1.0 {
            2
        } else if outside {
            0
        } else {
            1
        }
    })
    .unwrap();
    let dir = std::env::temp_dir().join(format!("mamma-nifti-phantom-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("segmentation.nii");
    vol.write_nifti(&path).unwrap();
    let read = Arc::new(LabelVolume::read_nifti(&path).unwrap());
    std::fs::remove_dir_all(&dir).unwrap();
    let stiff = |c1| MaterialSpec::NeoHookean { c1 };
    let exact_gland = 4.0 / 3.0 * std::f64::consts::PI * axes[0] * axes[1] * axes[2] / 4.0;
    let exact_body = spec.exact_volume();
    println!("voxels {dims:?} of {} mm", voxel * 1e3);
    for q in [4, 8] {
        let settings = SolverSettings {
            quadrature: Some(q),
            ..SolverSettings::default()
        };
        let regions = MaterialRegions::new()
            .material("fat", stiff(C1), Incompressibility::Mixed)
            .material("gland", stiff(3.4 * C1), Incompressibility::Mixed)
            .labels(
                "segmentation",
                read.clone(),
                &[(1, "fat"), (2, "gland")],
                &[0],
            );
        let p = bar_phantom(mesh.clone(), settings)
            .with_regions(regions)
            .unwrap();
        let v = p.tissues().unwrap().reference_volumes().to_vec();
        let gland_err = (v[2] - exact_gland) / exact_gland;
        let fat_err = (v[1] + v[0] - (exact_body - exact_gland)) / (exact_body - exact_gland);
        println!(
            "q = {q}: gland {:.3} cm^3 (exact {:.3}, rel. error {gland_err:+.2e}), fat {:.3} cm^3 + unlabelled {:.4} cm^3 (rel. error {fat_err:+.2e}), mu = {:.1} Pa",
            v[2] * 1e6,
            exact_gland * 1e6,
            v[1] * 1e6,
            v[0] * 1e6,
            p.shear_modulus()
        );
        assert!(gland_err.abs() < 0.05, "gland volume error {gland_err}");
        // the mesh is within a few 1e-4 of the ellipsoid (docs/mesh.md): the fat error is the
        // mesh's volume error plus the gland's
        assert!(fat_err.abs() < 0.02, "fat volume error {fat_err}");
    }
}

/// The phantom with no conditions (only region volumes are looked at).
fn bar_phantom(mesh: Mesh, settings: SolverSettings) -> Problem {
    Problem::new(
        mesh,
        Box::new(NeoHookean::new(C1).unwrap()),
        Incompressibility::Mixed,
        vec![],
        None,
        vec![],
        settings,
    )
    .unwrap()
}
