//! The mesh-size limit: a mesh description asking for more than [`MAX_ELEMENTS`] elements (a
//! box with `elements = [1000, 1000, 1000]`, a phantom of a huge `level`, `core` or `radial`,
//! too many refinements) is an [`MeshError::InvalidParameter`] naming the field, returned before
//! anything is generated: no allocation of the mesh (1e9 elements asked for 192 GB and aborted
//! the process, `docs/stability.md`), no overflow of the element and node counts.

use mamma_hermite::{
    BoxSpec, ElementKind, MAX_ELEMENTS, MeshError, MeshSpec, PhantomPart, PhantomSpec,
};
use std::time::{Duration, Instant};

fn boxed(elements: [usize; 3], refine: usize) -> MeshSpec {
    MeshSpec::Box {
        size: [0.08, 0.12, 0.16],
        elements,
        origin: [0.0; 3],
        grading: Default::default(),
        element: ElementKind::Hermite,
        refine,
    }
}

fn phantom(
    part: PhantomPart,
    level: Option<usize>,
    core: Option<[usize; 3]>,
    radial: Option<usize>,
    refine: usize,
) -> MeshSpec {
    MeshSpec::Phantom {
        semi_axes: [0.04, 0.12, 0.08],
        part,
        level,
        core,
        radial,
        core_fraction: [0.4, 0.5, 0.4],
        element: ElementKind::Lagrange,
        refine,
    }
}

/// Peak resident set size of this process \[bytes\] (Linux; `None` elsewhere).
fn peak_rss() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// `spec.build()` must fail at once with the size error naming `field`.
fn rejected(what: &str, spec: &MeshSpec, field: &str, value: f64) {
    let t = Instant::now();
    let r = spec.build();
    let dt = t.elapsed();
    match r {
        Err(
            ref e @ MeshError::InvalidParameter {
                name,
                value: v,
                reason,
            },
        ) => {
            println!("{what}: {e} ({dt:?})");
            assert_eq!(name, field, "{what}: {e}");
            assert_eq!(v, value, "{what}: {e}");
            assert!(
                reason.contains(&format!("MAX_ELEMENTS = {MAX_ELEMENTS} elements")),
                "{what}: {e}"
            );
        }
        Err(e) => panic!("{what}: expected the size error naming `{field}`, got {e}"),
        Ok(m) => panic!("{what}: built a mesh of {} elements", m.n_elements()),
    }
    // building a tenth of these meshes takes minutes; the check takes microseconds
    assert!(dt < Duration::from_secs(2), "{what}: {dt:?}");
}

/// Boxes: the finding's 1e9 elements, overflowing products, just above the limit, refinements.
fn box_limits() {
    // the box of the finding: 1e9 elements
    rejected(
        "box [1000, 1000, 1000]",
        &boxed([1000, 1000, 1000], 0),
        "elements",
        1e9,
    );
    // counts whose product overflows usize: saturated, not wrapped around
    rejected(
        "box [usize::MAX; 3]",
        &boxed([usize::MAX; 3], 0),
        "elements",
        usize::MAX as f64,
    );
    rejected(
        "box [2^32, 2^32, 1]",
        &boxed([1 << 32, 1 << 32, 1], 0),
        "elements",
        usize::MAX as f64,
    );
    // just above the limit (a mesh that could be allocated, in minutes and GBs)
    rejected(
        "box [2001, 1000, 1]",
        &boxed([2001, 1000, 1], 0),
        "elements",
        2_001_000.0,
    );
    // refinements multiply by 8: the refinement is named when the base mesh is within the limit
    rejected(
        "box 1e6, refine 1",
        &boxed([100, 100, 100], 1),
        "refine",
        1.0,
    );
    rejected(
        "box 2e6, refine 4",
        &boxed([2000, 1000, 1], 4),
        "refine",
        4.0,
    );
    // refine > 4 keeps its own message
    assert!(
        boxed([1, 1, 1], 5)
            .build()
            .unwrap_err()
            .to_string()
            .contains("at most 4 uniform refinements")
    );
}

/// Phantom levels: the first rejected level of each part, huge levels, saturation.
fn phantom_level_limits() {
    // the phantom's level: 102 level^3 elements in the quarter, 204 in the half, 408 in the full
    for (part, first_rejected) in [
        (PhantomPart::Quarter, 27usize),
        (PhantomPart::Half, 22),
        (PhantomPart::Full, 17),
    ] {
        let ok = phantom(part, Some(first_rejected - 1), None, None, 0);
        assert!(ok.n_elements() <= MAX_ELEMENTS, "{part:?}");
        let big = phantom(part, Some(first_rejected), None, None, 0);
        assert!(big.n_elements() > MAX_ELEMENTS, "{part:?}");
        rejected(
            &format!("{part:?} level {first_rejected}"),
            &big,
            "level",
            first_rejected as f64,
        );
        for level in [1000, 1 << 40, usize::MAX] {
            rejected(
                &format!("{part:?} level {level}"),
                &phantom(part, Some(level), None, None, 0),
                "level",
                level as f64,
            );
        }
        // PhantomSpec::level saturates instead of overflowing; build rejects it
        let p = PhantomSpec::level(part, usize::MAX);
        assert_eq!(p.n_elements(), usize::MAX);
        assert!(matches!(
            p.build(ElementKind::Hermite),
            Err(MeshError::InvalidParameter { name: "core", .. })
        ));
    }
}

/// Explicit phantom counts, and which field is named.
fn phantom_count_limits() {
    // explicit counts are named as such; a level that only sets the other count is not blamed
    rejected(
        "phantom core [1000, 1000, 1000]",
        &phantom(
            PhantomPart::Quarter,
            None,
            Some([1000, 1000, 1000]),
            None,
            0,
        ),
        "core",
        1000.0,
    );
    rejected(
        "phantom level 2, core [usize::MAX; 3]",
        &phantom(PhantomPart::Full, Some(2), Some([usize::MAX; 3]), None, 0),
        "core",
        usize::MAX as f64,
    );
    rejected(
        "phantom radial 1e7",
        &phantom(PhantomPart::Quarter, None, None, Some(10_000_000), 0),
        "radial",
        1e7,
    );
    // level 1e6 with core [1, 1, 1]: the radial count 2e6 from the level makes the shells large
    rejected(
        "phantom level 1e6, core [1, 1, 1]",
        &phantom(
            PhantomPart::Quarter,
            Some(1_000_000),
            Some([1, 1, 1]),
            None,
            0,
        ),
        "level",
        1e6,
    );
    // ... and with the radial count given too, the level plays no part
    assert_eq!(
        phantom(
            PhantomPart::Quarter,
            Some(1_000_000),
            Some([1, 1, 1]),
            Some(1),
            0
        )
        .n_elements(),
        4
    );
    rejected(
        "phantom level 10, refine 2",
        &phantom(PhantomPart::Full, Some(10), None, None, 2),
        "refine",
        2.0,
    );
}

/// The generators' own specs, and the checks that come first.
fn generator_spec_limits() {
    // the generators' own specs
    assert!(matches!(
        BoxSpec::seed_block([1000, 1000, 1000]).build(ElementKind::Lagrange),
        Err(MeshError::InvalidParameter {
            name: "elements",
            ..
        })
    ));
    let p = PhantomSpec {
        radial: usize::MAX,
        ..PhantomSpec::default()
    };
    assert!(matches!(
        p.build(ElementKind::Lagrange),
        Err(MeshError::InvalidParameter { name: "radial", .. })
    ));
    // the other checks still come first: a zero count, a level of 0
    assert!(matches!(
        boxed([0, usize::MAX, usize::MAX], 0).build(),
        Err(MeshError::InvalidParameter {
            name: "elements",
            reason: "must be at least 1",
            ..
        })
    ));
    assert!(matches!(
        phantom(PhantomPart::Quarter, Some(0), None, None, 0).build(),
        Err(MeshError::InvalidParameter { name: "level", .. })
    ));
}

#[test]
fn meshes_above_the_limit_are_rejected_before_anything_is_built() {
    let rss0 = peak_rss();
    box_limits();
    phantom_level_limits();
    phantom_count_limits();
    generator_spec_limits();
    // none of this allocated a mesh (256 MB of slack for the allocator and the test harness)
    if let (Some(a), Some(b)) = (rss0, peak_rss()) {
        println!("peak RSS {} MB -> {} MB", a >> 20, b >> 20);
        assert!(b < a + (256 << 20), "peak RSS grew from {a} to {b} bytes");
    }
}

/// `MeshSpec::n_elements` is the element count of the mesh `build` makes.
#[test]
fn the_element_count_is_computed_without_building() {
    let cases = [
        boxed([2, 3, 4], 0),
        boxed([1, 2, 1], 1),
        phantom(PhantomPart::Quarter, None, None, None, 0),
        phantom(PhantomPart::Half, None, None, None, 0),
        phantom(PhantomPart::Full, None, None, None, 0),
        phantom(PhantomPart::Quarter, Some(2), None, None, 0),
        phantom(PhantomPart::Full, None, Some([2, 1, 1]), Some(3), 0),
        phantom(PhantomPart::Half, Some(2), None, Some(1), 1),
    ];
    for spec in cases {
        let m = spec.build().unwrap();
        assert_eq!(spec.n_elements(), m.n_elements(), "{spec:?}");
    }
    assert_eq!(boxed([2000, 1000, 1], 0).n_elements(), MAX_ELEMENTS);
    assert_eq!(
        phantom(PhantomPart::Quarter, Some(26), None, None, 0).n_elements(),
        102 * 26 * 26 * 26
    );
}
