//! Projection of points onto face sets: exact feet on analytic faces (planes and bicubic graphs
//! that the Hermite element represents exactly), the optimality conditions, points outside every
//! face landing on an edge, and points near element boundaries finding the right face.
use crate::common::rng;
use mamma_hermite::{
    Block, BoxSpec, Dual8, ElementKind, FaceProjector, ProjectionSettings, face_jet,
    mapped_block_mesh,
};
use nalgebra::Vector3;
use rand::Rng;

/// The bicubic height `h(u, v)` of the top face of [`graph_block`] \[m\].
fn height(u: f64, v: f64) -> f64 {
    0.01 + 0.004 * u * u * v - 0.003 * v * v * v + 0.002 * u * v
}

/// A block whose top face `w = 1` is the graph of `height` over `[0, 0.05] x [0, 0.04]`, in
/// 3 x 2 x 1 elements: the map is polynomial of degree <= 3 per direction, so the Hermite mesh
/// reproduces it exactly.
fn graph_block() -> mamma_hermite::Mesh {
    let map = |p: [Dual8; 3]| -> [Dual8; 3] {
        let [u, v, w] = p;
        let (x, y) = (u * 0.05, v * 0.04);
        // height(u, v) with u, v the block parameters
        let hv = Dual8::constant(0.01) + u * u * v * 0.004 - v * v * v * 0.003 + u * v * 0.002;
        [x, y, w * hv]
    };
    mapped_block_mesh(
        ElementKind::Hermite,
        Block::uniform(Box::new(map), [3, 2, 1]),
    )
    .unwrap()
}

#[test]
fn points_above_a_plane_face_set_project_to_their_exact_feet() {
    let mesh = BoxSpec {
        size: [0.08, 0.06, 0.02],
        elements: [4, 3, 1],
        origin: [0.0; 3],
        grading: Default::default(),
    }
    .build(ElementKind::Hermite)
    .unwrap();
    let faces = mesh.face_set("z_max").unwrap();
    let p =
        FaceProjector::new(&mesh, mesh.geometry(), faces, ProjectionSettings::default()).unwrap();
    let mut r = rng(1);
    let mut worst = 0.0f64;
    for _ in 0..400 {
        // inside the rectangle's shadow, then outside it (beyond the edges of the face set)
        let q = Vector3::new(
            r.random_range(-0.02f64..0.10),
            r.random_range(-0.02f64..0.08),
            r.random_range(0.0..0.05),
        );
        let foot = Vector3::new(q.x.clamp(0.0, 0.08), q.y.clamp(0.0, 0.06), 0.02);
        let hit = p.project(&q);
        worst = worst.max((hit.point - foot).norm());
        assert!(((hit.distance - (q - foot).norm()).abs()) < 1e-12);
        let outside = q.x < 0.0 || q.x > 0.08 || q.y < 0.0 || q.y > 0.06;
        if outside {
            assert!(hit.on_edge, "a point outside every face lands on an edge");
        }
    }
    assert!(worst < 1e-12, "foot error {worst:e}");
}

#[test]
fn points_near_a_bicubic_face_project_to_the_true_closest_point() {
    let mesh = graph_block();
    let faces = mesh.face_set("z_max").unwrap();
    let p =
        FaceProjector::new(&mesh, mesh.geometry(), faces, ProjectionSettings::default()).unwrap();
    let mut r = rng(2);
    for _ in 0..200 {
        let (u, v) = (r.random_range(0.05..0.95), r.random_range(0.05..0.95));
        let off = r.random_range(-0.004..0.004);
        let base = Vector3::new(u * 0.05, v * 0.04, height(u, v));
        // offset along a random direction near the normal
        let q = base + Vector3::new(r.random_range(-1e-3..1e-3), 1e-3 * r.random::<f64>(), off);
        let hit = p.project(&q);
        // the foot lies on the analytic surface
        let (fu, fv) = (hit.point.x / 0.05, hit.point.y / 0.04);
        assert!((hit.point.z - height(fu, fv)).abs() < 1e-13);
        // first-order optimality: the residual is normal to the face (interior feet)
        let jet = face_jet(&mesh, mesh.geometry(), &p.faces()[hit.face], hit.st);
        let res = jet.x - q;
        if !hit.on_edge && res.norm() > 1e-9 {
            for t in jet.d1 {
                let cos = res.dot(&t).abs() / (res.norm() * t.norm());
                assert!(cos < 1e-9, "cos {cos:e} at {:?} d {:e}", hit.st, res.norm());
            }
        }
        // no sample of the surface is closer
        let mut brute = f64::INFINITY;
        for i in 0..=200 {
            for j in 0..=200 {
                let (a, b) = (i as f64 / 200.0, j as f64 / 200.0);
                brute = brute.min((Vector3::new(a * 0.05, b * 0.04, height(a, b)) - q).norm());
            }
        }
        assert!(hit.distance <= brute + 1e-12, "{} > {brute}", hit.distance);
    }
}

#[test]
fn a_point_beyond_the_open_edge_of_a_curved_face_set_lands_on_the_edge() {
    let mesh = graph_block();
    let faces = mesh.face_set("z_max").unwrap();
    let p =
        FaceProjector::new(&mesh, mesh.geometry(), faces, ProjectionSettings::default()).unwrap();
    // beyond x = 0.05 (u = 1): the closest point is on the edge curve u = 1
    let q = Vector3::new(0.06, 0.02, 0.03);
    let hit = p.project(&q);
    assert!(hit.on_edge);
    assert!((hit.point.x - 0.05).abs() < 1e-14);
    let mut brute = f64::INFINITY;
    for j in 0..=20000 {
        let b = j as f64 / 20000.0;
        brute = brute.min((Vector3::new(0.05, b * 0.04, height(1.0, b)) - q).norm());
    }
    assert!(
        (hit.distance - brute).abs() < 1e-9,
        "{} vs {brute}",
        hit.distance
    );
}

#[test]
fn bad_projector_inputs_are_errors() {
    let mesh = graph_block();
    let faces = mesh.face_set("z_max").unwrap();
    let s = ProjectionSettings {
        subdivisions: 0,
        ..Default::default()
    };
    assert!(FaceProjector::new(&mesh, mesh.geometry(), faces, s).is_err());
    let d = ProjectionSettings::default();
    assert!(FaceProjector::new(&mesh, mesh.geometry(), &[], d).is_err());
    assert!(FaceProjector::new(&mesh, &mesh.geometry()[1..], faces, d).is_err());
}
