//! C1 continuity across interior faces: the value and the whole physical gradient of a random
//! field agree on both sides of every smooth face; on crease faces (next to the phantom's
//! extraordinary nodes) the value agrees.
use crate::common;
use mamma_hermite::{ElementKind, Mesh, PhantomPart, PhantomSpec};
use rand::Rng;

struct Jumps {
    value: f64,
    gradient: f64,
    smooth: usize,
    crease: usize,
}

fn face_jumps(mesh: &Mesh, seed: u64) -> Jumps {
    let field = common::random_field(mesh, seed);
    let geom_scale = mesh.geometry().iter().map(|x| x.norm()).fold(0.0, f64::max);
    let mut r = common::rng(seed + 1);
    let mut j = Jumps {
        value: 0.0,
        gradient: 0.0,
        smooth: 0,
        crease: 0,
    };
    for f in mesh.interior_faces() {
        // positions must agree too
        for _ in 0..4 {
            let st = [r.random::<f64>(), r.random::<f64>()];
            let sb = mesh.matching_face_point(f, st);
            let (ea, fa) = f.a;
            let (eb, fb) = f.b;
            let xa = mesh.point(ea, fa.xi(st));
            let xb = mesh.point(eb, fb.xi(sb));
            assert!(
                (xa - xb).norm() < 1e-12 * geom_scale,
                "geometry gap {}",
                (xa - xb).norm()
            );
            let (ua, ga) = common::value_and_gradient(mesh, &field, ea, fa.xi(st));
            let (ub, gb) = common::value_and_gradient(mesh, &field, eb, fb.xi(sb));
            j.value = j.value.max((ua - ub).norm() / ua.norm().max(1.0));
            if f.smooth {
                j.gradient = j.gradient.max((ga - gb).norm() / ga.norm().max(1.0));
            }
        }
        if f.smooth {
            j.smooth += 1;
        } else {
            j.crease += 1;
        }
    }
    j
}

#[test]
fn distorted_hermite_box_is_c1_across_every_interior_face() {
    let mesh = common::distorted_box(ElementKind::Hermite, [3, 3, 4]);
    let j = face_jumps(&mesh, 10);
    println!(
        "distorted box: {} interior faces, value jump {:.2e}, gradient jump {:.2e}",
        j.smooth + j.crease,
        j.value,
        j.gradient
    );
    assert_eq!(
        j.crease, 0,
        "a single-block mesh has no extraordinary nodes"
    );
    assert!(j.value < 1e-10);
    assert!(j.gradient < 1e-10);
}

#[test]
fn graded_hermite_box_is_c1_across_every_interior_face() {
    use mamma_hermite::{AxisGrading, BoxSpec, GradingEnd};
    let mesh = BoxSpec::seed_block([4, 3, 3])
        .with_grading([
            AxisGrading::new(GradingEnd::Both, 0.2),
            AxisGrading::new(GradingEnd::Max, 0.3),
            AxisGrading::new(GradingEnd::Min, 0.5),
        ])
        .build(ElementKind::Hermite)
        .unwrap();
    let j = face_jumps(&mesh, 12);
    assert_eq!(j.crease, 0);
    assert!(
        j.value < 1e-10 && j.gradient < 1e-10,
        "{:e} {:e}",
        j.value,
        j.gradient
    );
}

#[test]
fn lagrange_is_c0() {
    let mesh = common::distorted_box(ElementKind::Lagrange, [3, 3, 4]);
    let j = face_jumps(&mesh, 11);
    assert!(j.value < 1e-12);
}

#[test]
fn phantom_meshes_are_c1_except_at_extraordinary_nodes() {
    for part in [PhantomPart::Quarter, PhantomPart::Half, PhantomPart::Full] {
        let mut shares = Vec::new();
        for level in [1, 2] {
            let mesh = PhantomSpec::level(part, level)
                .build(ElementKind::Hermite)
                .unwrap();
            let j = face_jumps(&mesh, 20 + level as u64);
            println!(
                "{part:?} level {level}: {} smooth faces, {} crease faces (C0), value jump {:.2e}, gradient jump on smooth faces {:.2e}",
                j.smooth, j.crease, j.value, j.gradient
            );
            assert!(j.value < 1e-10);
            assert!(j.gradient < 1e-10);
            shares.push(j.crease as f64 / (j.crease + j.smooth) as f64);
            // refined once, still C1 on smooth faces (inherited creases)
            if level == 1 {
                let fine = mesh.refine().unwrap();
                let jf = face_jumps(&fine, 30);
                println!(
                    "  refined: {} smooth, {} crease, value {:.2e}, gradient {:.2e}",
                    jf.smooth, jf.crease, jf.value, jf.gradient
                );
                assert!(jf.value < 1e-10 && jf.gradient < 1e-10);
            }
        }
        // creases only next to the extraordinary edges: their share falls with refinement
        assert!(shares[1] < 0.5 * shares[0], "{part:?}: {shares:?}");
    }
}
