//! Binary PLY (both byte orders, with a face list after the vertices and an element before them)
//! and STL (ASCII and binary) point clouds: the points read are the points written, bad files
//! are located errors, and the readers never panic on arbitrary bytes (proptest).
use mamma_tracking::{TrackingError, parse_ply_bytes, parse_stl_bytes};
use nalgebra::Vector3;
use proptest::prelude::*;
use std::path::Path;

fn points() -> Vec<Vector3<f64>> {
    vec![
        Vector3::new(0.01, 0.02, 0.03),
        Vector3::new(-0.5, 1.25, 3.0),
        Vector3::new(1e-3, -2e-3, 0.0),
    ]
}

/// A binary PLY with an element before the vertices (`info` with a uchar list), doubles for the
/// coordinates plus an extra float, and a face list after them.
fn binary_ply(little: bool) -> Vec<u8> {
    let order = if little {
        "binary_little_endian"
    } else {
        "binary_big_endian"
    };
    let mut b = format!(
        "ply\nformat {order} 1.0\ncomment made by the test\nelement info 1\nproperty list uchar int codes\nelement vertex 3\nproperty double x\nproperty float quality\nproperty double y\nproperty double z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
    )
    .into_bytes();
    let f64b = |v: f64| {
        if little {
            v.to_le_bytes().to_vec()
        } else {
            v.to_be_bytes().to_vec()
        }
    };
    let f32b = |v: f32| {
        if little {
            v.to_le_bytes().to_vec()
        } else {
            v.to_be_bytes().to_vec()
        }
    };
    let i32b = |v: i32| {
        if little {
            v.to_le_bytes().to_vec()
        } else {
            v.to_be_bytes().to_vec()
        }
    };
    b.push(2);
    b.extend(i32b(7));
    b.extend(i32b(8));
    for p in points() {
        b.extend(f64b(p.x));
        b.extend(f32b(0.5));
        b.extend(f64b(p.y));
        b.extend(f64b(p.z));
    }
    b.push(3);
    for i in 0..3 {
        b.extend(i32b(i));
    }
    b
}

#[test]
fn binary_ply_vertices_read_back_in_both_byte_orders() {
    for little in [true, false] {
        let got = parse_ply_bytes(&binary_ply(little), Path::new("b.ply")).unwrap();
        assert_eq!(got, points(), "little endian: {little}");
    }
    // truncated data: an error naming the line after the header, not a panic
    let b = binary_ply(true);
    match parse_ply_bytes(&b[..b.len() - 30], Path::new("t.ply")) {
        Err(TrackingError::Parse { line, message, .. }) => {
            assert_eq!(line, 14, "{message}");
            assert!(message.contains("truncated"), "{message}");
        }
        other => panic!("{other:?}"),
    }
}

fn binary_stl(tris: &[[Vector3<f64>; 3]]) -> Vec<u8> {
    let mut b = b"solid but binary".to_vec();
    b.resize(80, b' ');
    b.extend((tris.len() as u32).to_le_bytes());
    for t in tris {
        b.extend([0u8; 12]);
        for v in t {
            for c in v.iter() {
                b.extend((*c as f32).to_le_bytes());
            }
        }
        b.extend([0u8; 2]);
    }
    b
}

#[test]
fn stl_vertices_are_read_once_each_from_ascii_and_binary() {
    let p: Vec<Vector3<f64>> = points()
        .iter()
        .map(|v| v.map(|c| c as f32 as f64))
        .collect();
    let q = Vector3::new(0.25, 0.5, 0.75);
    let tris = [[p[0], p[1], p[2]], [p[2], p[1], q]];
    let got = parse_stl_bytes(&binary_stl(&tris), Path::new("b.stl")).unwrap();
    assert_eq!(got, vec![p[0], p[1], p[2], q]);
    let mut text = String::from("solid t\n");
    for t in &tris {
        text += "facet normal 0 0 1\nouter loop\n";
        for v in t {
            text += &format!("vertex {:e} {:e} {:e}\n", v.x, v.y, v.z);
        }
        text += "endloop\nendfacet\n";
    }
    text += "endsolid t\n";
    assert_eq!(
        parse_stl_bytes(text.as_bytes(), Path::new("a.stl")).unwrap(),
        got
    );
    // a bad coordinate names its line
    let bad = text.replacen("vertex ", "vertex x", 1);
    match parse_stl_bytes(bad.as_bytes(), Path::new("a.stl")) {
        Err(TrackingError::Parse { line, .. }) => assert_eq!(line, 4),
        other => panic!("{other:?}"),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]
    /// Arbitrary bytes, and the valid files cut or with one byte changed: errors or points,
    /// never a panic.
    #[test]
    fn the_binary_readers_never_panic(
        junk in proptest::collection::vec(any::<u8>(), 0..300),
        at in 0usize..1000,
        byte in any::<u8>(),
    ) {
        let f = Path::new("junk");
        let _ = parse_ply_bytes(&junk, f);
        let _ = parse_stl_bytes(&junk, f);
        let p = points();
        for good in [binary_ply(true), binary_ply(false), binary_stl(&[[p[0], p[1], p[2]]])] {
            let i = at % good.len();
            let _ = parse_ply_bytes(&good[..i], f);
            let _ = parse_stl_bytes(&good[..i], f);
            let mut b = good.clone();
            b[i] = byte;
            let _ = parse_ply_bytes(&b, f);
            let _ = parse_stl_bytes(&b, f);
        }
    }
}
