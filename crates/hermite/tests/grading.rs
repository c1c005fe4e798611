//! Graded boxes (`BoxSpec::grading`): the same box, its nodes moved by an analytic map per axis.
use mamma_hermite::{
    AxisGrading, BoxSpec, ElementKind, GradingEnd, MeshError, MeshSpec, VolumeQuadrature,
};

const SIZE: [f64; 3] = [0.08, 0.12, 0.16];
const ORIGIN: [f64; 3] = [0.01, -0.02, 0.03];

/// Both ends in x, the upper end in y, the lower one in z.
fn spec(elements: [usize; 3]) -> BoxSpec {
    BoxSpec::new(SIZE, elements)
        .with_origin(ORIGIN)
        .with_grading([
            AxisGrading::new(GradingEnd::Both, 0.25),
            AxisGrading::new(GradingEnd::Max, 0.5),
            AxisGrading::new(GradingEnd::Min, 0.4),
        ])
}

/// The map's own derivatives against central differences, and its ends fixed.
#[test]
fn the_grading_map_is_monotone_and_its_derivatives_are_its_own() {
    for g in spec([1, 1, 1]).grading {
        assert_eq!(g.map(0.0)[0], 0.0);
        assert!((g.map(1.0)[0] - 1.0).abs() < 1e-15);
        let h = 1e-5;
        for k in 0..=20 {
            let p = k as f64 / 20.0;
            let m = g.map(p);
            assert!(m[1] > 0.0, "{g:?} not monotone at {p}");
            for d in 0..3 {
                let fd = (g.map(p + h)[d] - g.map(p - h)[d]) / (2.0 * h);
                assert!(
                    (fd - m[d + 1]).abs() < 1e-7,
                    "{g:?} d{} at {p}: {fd} against {}",
                    d + 1,
                    m[d + 1]
                );
            }
        }
        // the local size ratio is the ratio asked for
        let sizes: Vec<f64> = (0..=100).map(|k| g.map(k as f64 / 100.0)[1]).collect();
        let (lo, hi) = sizes
            .iter()
            .fold((f64::MAX, 0.0f64), |(a, b), &s| (a.min(s), b.max(s)));
        assert!((lo / hi - g.ratio).abs() < 1e-12, "{g:?}: {}", lo / hi);
    }
}

/// The graded box fills the same box: exact volume, positive Jacobians, element corners where
/// the map puts them and the small elements at the ends asked for.
#[test]
fn a_graded_box_is_the_same_box_with_its_elements_moved() {
    let n = [4, 3, 5];
    let s = spec(n);
    for kind in [ElementKind::Hermite, ElementKind::Lagrange] {
        let mesh = s.build(kind).unwrap();
        let volume = mesh.volume(&VolumeQuadrature::gauss(5).unwrap());
        let exact = SIZE.iter().product::<f64>();
        assert!(
            (volume - exact).abs() < 1e-12 * exact,
            "{kind:?}: {volume} against {exact}"
        );
        let jac = mesh
            .check_orientation(&VolumeQuadrature::gauss(4).unwrap())
            .unwrap();
        assert!(jac.min_det > 0.0, "{kind:?}: {jac:?}");
        // every element's lower corner lies on the map's nodes, per axis
        let mut extent = vec![Vec::new(); 3];
        for e in 0..mesh.n_elements() {
            let lo = mesh.point(e, [0.0; 3]);
            let hi = mesh.point(e, [1.0; 3]);
            for a in 0..3 {
                let node = |x: f64| ((x - ORIGIN[a]) / SIZE[a]).clamp(0.0, 1.0);
                let k = (0..=n[a])
                    .find(|&k| {
                        (s.grading[a].map(k as f64 / n[a] as f64)[0] - node(lo[a])).abs() < 1e-12
                    })
                    .unwrap_or_else(|| {
                        panic!("{kind:?} element {e}: corner {lo} off the nodes of axis {a}")
                    });
                extent[a].push((k, hi[a] - lo[a]));
            }
        }
        for a in 0..3 {
            extent[a].sort_by(|x, y| x.partial_cmp(y).unwrap());
            let (first, last) = (extent[a][0].1, extent[a].last().unwrap().1);
            let middle = extent[a][extent[a].len() / 2].1;
            match s.grading[a].towards {
                GradingEnd::Both => assert!(first < middle && last < middle, "axis {a}"),
                GradingEnd::Min => assert!(first < last, "axis {a}"),
                GradingEnd::Max => assert!(last < first, "axis {a}"),
            }
        }
    }
}

#[test]
fn grading_ratios_outside_zero_to_one_are_errors() {
    for ratio in [0.0, -0.5, 1.5, f64::NAN, f64::INFINITY] {
        let mut s = spec([2, 2, 2]);
        s.grading[1].ratio = ratio;
        match s.build(ElementKind::Hermite) {
            Err(MeshError::InvalidParameter {
                name: "grading", ..
            }) => {}
            other => panic!("ratio {ratio}: {other:?}"),
        }
    }
}

#[test]
fn grading_reads_from_toml_per_axis_and_defaults_to_uniform() {
    let spec: MeshSpec = toml::from_str(
        r#"
        generator = "box"
        size = [0.08, 0.12, 0.16]
        elements = [4, 3, 5]
        grading = [{ towards = "both", ratio = 0.25 }, {}, { towards = "min", ratio = 0.4 }]
        "#,
    )
    .unwrap();
    let MeshSpec::Box { grading, .. } = &spec else {
        panic!("{spec:?}")
    };
    assert_eq!(grading[0], AxisGrading::new(GradingEnd::Both, 0.25));
    assert!(grading[1].is_uniform());
    assert_eq!(grading[2], AxisGrading::new(GradingEnd::Min, 0.4));
    let uniform: MeshSpec =
        toml::from_str("generator = \"box\"\nsize = [1.0, 1.0, 1.0]\nelements = [1, 1, 1]\n")
            .unwrap();
    let MeshSpec::Box { grading, .. } = &uniform else {
        panic!()
    };
    assert!(grading.iter().all(AxisGrading::is_uniform));
    // a uniform box writes no grading; unknown fields are refused
    assert!(!toml::to_string(&uniform).unwrap().contains("grading"));
    assert!(
        toml::from_str::<MeshSpec>(
            "generator = \"box\"\nsize = [1.0, 1.0, 1.0]\nelements = [1, 1, 1]\ngrading = [{ ratio = 0.5, bump = 2 }, {}, {}]\n"
        )
        .is_err()
    );
}
