//! Mesh files: the project's JSON format round trips exactly (geometry, dofs, versions, weights,
//! face sets, smoothness), millimetres convert, and every bad file is an error naming the line;
//! the readers never panic on arbitrary text (proptest).
use mamma_hermite::{
    ElementKind, Mesh, MeshError, PhantomPart, PhantomSpec, mesh_from_json, mesh_to_json,
    read_mesh_file, write_mesh_file,
};
use proptest::prelude::*;
use std::path::Path;

fn phantom() -> Mesh {
    PhantomSpec::level(PhantomPart::Quarter, 1)
        .build(ElementKind::Hermite)
        .unwrap()
}

#[test]
fn a_mesh_file_round_trips_exactly() {
    let dir = std::env::temp_dir().join(format!("mamma-meshfile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for mesh in [
        phantom(),
        phantom().refine().unwrap(),
        PhantomSpec::level(PhantomPart::Full, 1)
            .build(ElementKind::Lagrange)
            .unwrap(),
    ] {
        let path = dir.join("mesh.json");
        write_mesh_file(&mesh, &path).unwrap();
        let back = read_mesh_file(&path).unwrap();
        assert_eq!(
            back, mesh,
            "the read mesh equals the written one, field by field"
        );
        assert_eq!(mesh_to_json(&back), std::fs::read_to_string(&path).unwrap());
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn millimetres_are_converted_to_metres() {
    let mesh = phantom();
    let text = mesh_to_json(&mesh).replace("\"units\": \"m\"", "\"units\": \"mm\"");
    let mm = mesh_from_json(&text, Path::new("mm.json")).unwrap();
    // the same numbers read as millimetres: the geometry shrinks by 1000 everywhere
    for e in [0, 7, 27] {
        let (a, b) = (mesh.point(e, [0.3, 0.4, 0.5]), mm.point(e, [0.3, 0.4, 0.5]));
        assert!((a * 1e-3 - b).norm() < 1e-15, "{a:?} {b:?}");
    }
}

/// Replace the first occurrence of `from` after the line starting with `key` by `to`.
fn corrupt(text: &str, key: &str, from: &str, to: &str) -> String {
    let start = text.find(key).unwrap();
    let at = start + text[start..].find(from).unwrap();
    format!("{}{}{}", &text[..at], to, &text[at + from.len()..])
}

fn line_of(text: &str, pattern: &str) -> usize {
    1 + text[..text.find(pattern).unwrap()].matches('\n').count()
}

#[test]
fn bad_mesh_files_name_the_line_and_the_problem() {
    let good = mesh_to_json(&phantom());
    let check = |text: String, line: usize, what: &str| match mesh_from_json(
        &text,
        Path::new("bad.json"),
    ) {
        Err(MeshError::Parse {
            path,
            line: l,
            message,
        }) => {
            assert_eq!(path, "bad.json");
            assert_eq!(l, line, "{what}: {message}");
            assert!(message.contains(what), "{message} should mention {what}");
        }
        other => panic!("{what}: expected a parse error, got {other:?}"),
    };
    // syntax: serde_json's own line
    let broken = good.replacen("\"nodes\":", "\"nodes\"", 1);
    check(broken, line_of(&good, "\"nodes\""), "expected");
    check(
        good.replacen("mamma-mesh", "other", 1),
        2,
        "not a mamma mesh file",
    );
    check(
        good.replacen("\"version\": 1", "\"version\": 7", 1),
        3,
        "unsupported version",
    );
    // the third element refers to a node that does not exist
    let el2 = good
        .lines()
        .skip_while(|l| !l.contains("\"elements\""))
        .nth(3)
        .unwrap();
    let open = el2.find('[').unwrap();
    let comma = el2.find(',').unwrap();
    let bad_el = format!("{}[99999{}", &el2[..open], &el2[comma..]);
    check(
        good.replacen(el2, &bad_el, 1),
        line_of(&good, el2),
        "element 2",
    );
    // a weight of zero in element 1
    let w1 = good
        .lines()
        .skip_while(|l| !l.contains("\"element_weights\""))
        .nth(2)
        .unwrap();
    let text = good.replacen(w1, &w1.replacen("1.0,", "0.0,", 1), 1);
    check(text, line_of(&good, w1), "weight");
    // a dof whose order does not match its labels
    let text = corrupt(&good, "\"dofs\"", "\"order\":1", "\"order\":2");
    let line = line_of(&text, "\"order\":2");
    check(text, line, "order");
    // an interior face in a face set
    let f = phantom().interior_faces()[0].a;
    let inner = format!("[{}, {}, {}], ", f.0, f.1.axis, f.1.side);
    let text = corrupt(&good, "\"skin\"", "[", &format!("[{inner}"));
    let line = line_of(&good, "\"skin\"");
    check(text, line, "not a boundary face");
    // non-finite geometry is a syntax error in JSON; a missing field names itself
    let text = good.replacen("\"nodes\":", "\"nodez\":", 1);
    check(text, line_of(&good, "\"nodes\"") + 0, "unknown field");
}

/// The file of the level-1 trilinear quarter, made once.
fn good_text() -> String {
    static TEXT: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    TEXT.get_or_init(|| {
        mesh_to_json(
            &PhantomSpec::level(PhantomPart::Quarter, 1)
                .build(ElementKind::Lagrange)
                .unwrap(),
        )
    })
    .clone()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]
    /// Arbitrary bytes, and the valid file cut or with one byte changed: an error or a mesh,
    /// never a panic.
    #[test]
    fn the_mesh_file_reader_never_panics(
        junk in proptest::collection::vec(any::<u8>(), 0..400),
        cut in 0usize..20000,
        flip in 0usize..20000,
        byte in any::<u8>(),
    ) {
        let _ = mesh_from_json(&String::from_utf8_lossy(&junk), Path::new("junk.json"));
        let good = good_text();
        let cut = cut.min(good.len());
        let _ = mesh_from_json(&good[..good.floor_char_boundary(cut)], Path::new("cut.json"));
        let mut bytes = good.into_bytes();
        let i = flip % bytes.len();
        bytes[i] = byte;
        let _ = mesh_from_json(&String::from_utf8_lossy(&bytes), Path::new("flip.json"));
    }
}
