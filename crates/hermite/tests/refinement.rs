//! Exact h-refinement: the refined mesh evaluates the parent's geometry (and fields) to rounding.
use crate::common;
use mamma_hermite::{ElementKind, Mesh, PhantomPart, PhantomSpec, VolumeQuadrature};
use rand::Rng;

fn max_geometry_difference(parent: &Mesh, child: &Mesh, seed: u64) -> f64 {
    let mut r = common::rng(seed);
    let mut worst: f64 = 0.0;
    for _ in 0..400 {
        let e = r.random_range(0..parent.n_elements());
        let o = r.random_range(0..8usize);
        let xc = [r.random::<f64>(), r.random::<f64>(), r.random::<f64>()];
        let xp: [f64; 3] = std::array::from_fn(|a| (((o >> a) & 1) as f64 + xc[a]) / 2.0);
        let d = (parent.point(e, xp) - child.point(8 * e + o, xc)).norm();
        worst = worst.max(d);
    }
    worst
}

#[test]
fn refined_meshes_reproduce_the_geometry() {
    let cases: Vec<(&str, Mesh)> = vec![
        (
            "distorted box Hermite",
            common::distorted_box(ElementKind::Hermite, [2, 3, 2]),
        ),
        (
            "distorted box Lagrange",
            common::distorted_box(ElementKind::Lagrange, [2, 3, 2]),
        ),
        (
            "quarter phantom Hermite",
            PhantomSpec::level(PhantomPart::Quarter, 1)
                .build(ElementKind::Hermite)
                .unwrap(),
        ),
        (
            "full phantom Hermite",
            PhantomSpec::level(PhantomPart::Full, 1)
                .build(ElementKind::Hermite)
                .unwrap(),
        ),
        (
            "quarter phantom Lagrange",
            PhantomSpec::level(PhantomPart::Quarter, 1)
                .build(ElementKind::Lagrange)
                .unwrap(),
        ),
    ];
    // det J of a tricubic map has degree 8 per direction: 5 Gauss points integrate it exactly
    let q = VolumeQuadrature::gauss(5).unwrap();
    for (name, m) in cases {
        let once = m.refine().unwrap();
        let twice = once.refine().unwrap();
        let d1 = max_geometry_difference(&m, &once, 1);
        let d2 = max_geometry_difference(&once, &twice, 2);
        let (v0, v1) = (m.volume(&q), twice.volume(&q));
        println!(
            "{name}: {} -> {} -> {} elements, max |X_parent - X_child| = {d1:.2e} m, {d2:.2e} m, volume change {:.2e}",
            m.n_elements(),
            once.n_elements(),
            twice.n_elements(),
            (v1 - v0) / v0
        );
        assert!(d1 <= 1e-12 && d2 <= 1e-12, "{name}");
        assert!(((v1 - v0) / v0).abs() < 1e-12, "{name}");
        assert_eq!(once.n_elements(), 8 * m.n_elements());
        for (set, faces) in m.face_sets() {
            assert_eq!(once.face_set(set).unwrap().len(), 4 * faces.len());
        }
    }
}

#[test]
fn refine_field_transfers_a_field_exactly() {
    let m = PhantomSpec::level(PhantomPart::Quarter, 1)
        .build(ElementKind::Hermite)
        .unwrap();
    let fine = m.refine().unwrap();
    let u = common::random_field(&m, 5);
    let uf = m.refine_field(&fine, &u).unwrap();
    let mut r = common::rng(6);
    let mut worst: f64 = 0.0;
    for _ in 0..300 {
        let e = r.random_range(0..m.n_elements());
        let o = r.random_range(0..8usize);
        let xc = [r.random::<f64>(), r.random::<f64>(), r.random::<f64>()];
        let xp: [f64; 3] = std::array::from_fn(|a| (((o >> a) & 1) as f64 + xc[a]) / 2.0);
        worst = worst.max((m.eval(&u, e, xp) - fine.eval(&uf, 8 * e + o, xc)).norm());
    }
    println!("max field transfer error {worst:.2e}");
    assert!(worst < 1e-12);
}
