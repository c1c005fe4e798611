//! CMISS exnode/exelem: a tricubic Hermite mesh (with derivative versions, a fitted and a
//! refined one) written and read back is identical, face sets included; bad files name the
//! file and the line; the readers never panic (proptest).
use mamma_hermite::{
    ElementKind, Mesh, MeshError, PhantomPart, PhantomSpec, cmiss_from_text, cmiss_text,
    read_cmiss, write_cmiss,
};
use proptest::prelude::*;
use std::path::Path;

fn without_face_sets(m: &Mesh) -> String {
    // everything but the face sets, through the project's own (exact) format
    let mut text = mamma_hermite::mesh_to_json(m);
    let at = text.find("\"face_sets\"").unwrap();
    text.truncate(at);
    text
}

/// The exelem text without its face groups and element face lists (a file from a tool that
/// writes none).
fn without_faces(e: &str) -> String {
    let mut out = Vec::new();
    let mut lines = e.lines().peekable();
    let mut in_faces = false;
    while let Some(l) = lines.next() {
        let t = l.trim();
        if t == "Faces:" {
            for _ in 0..6 {
                lines.next();
            }
            continue;
        }
        if t.starts_with("Group name:") && !t.ends_with("mamma") {
            break;
        }
        if t.starts_with("Shape.") {
            in_faces = t.contains("Dimension=2");
        }
        if !in_faces {
            out.push(l);
        }
    }
    out.join("\n") + "\n"
}

#[test]
fn a_hermite_mesh_round_trips_through_exnode_and_exelem() {
    let dir = std::env::temp_dir().join(format!("mamma-cmiss-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let quarter = PhantomSpec::level(PhantomPart::Quarter, 1)
        .build(ElementKind::Hermite)
        .unwrap();
    for mesh in [
        quarter.clone(),
        quarter.refine().unwrap(),
        PhantomSpec::level(PhantomPart::Full, 1)
            .build(ElementKind::Hermite)
            .unwrap(),
    ] {
        let (n, e) = (dir.join("m.exnode"), dir.join("m.exelem"));
        write_cmiss(&mesh, &n, &e).unwrap();
        let back = read_cmiss(&n, &e).unwrap();
        // identical: elements, dofs (numbering, orders, labels), weights, geometry, smoothness,
        // face sets (the whole mesh file)
        assert_eq!(without_face_sets(&back), without_face_sets(&mesh));
        assert_eq!(
            mamma_hermite::mesh_to_json(&back),
            mamma_hermite::mesh_to_json(&mesh)
        );
        assert_eq!(back.interior_faces(), mesh.interior_faces());
        assert!(back.face_set("skin").is_ok());
        // and the files of the read mesh are the files written
        let (tn, te) = cmiss_text(&back).unwrap();
        assert_eq!(tn, std::fs::read_to_string(&n).unwrap());
        assert_eq!(te, std::fs::read_to_string(&e).unwrap());
        // without face groups (another tool's file), every boundary face is in `boundary`
        let bare = dir.join("bare.exelem");
        std::fs::write(&bare, without_faces(&te)).unwrap();
        let plain = read_cmiss(&n, &bare).unwrap();
        assert_eq!(without_face_sets(&plain), without_face_sets(&mesh));
        let all: usize = mesh.face_sets().values().map(|v| v.len()).sum();
        assert_eq!(plain.face_sets().len(), 1);
        assert_eq!(plain.face_set("boundary").unwrap().len(), all);
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// `text` with its 1-based line `line` replaced by `f(line)`.
fn with_line(text: &str, line: usize, f: impl Fn(&str) -> String) -> String {
    text.lines()
        .enumerate()
        .map(|(i, l)| if i + 1 == line { f(l) } else { l.to_string() })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn bad_cmiss_files_name_the_file_and_the_line() {
    let mesh = PhantomSpec::level(PhantomPart::Quarter, 1)
        .build(ElementKind::Hermite)
        .unwrap();
    let (n, e) = cmiss_text(&mesh).unwrap();
    let (np, ep) = (Path::new("m.exnode"), Path::new("m.exelem"));
    let line_of = |t: &str, pat: &str| 1 + t[..t.find(pat).unwrap()].matches('\n').count();
    let expect = |r: Result<Mesh, MeshError>, file: &str, line: usize| match r {
        Err(MeshError::Parse {
            path,
            line: l,
            message,
        }) => {
            assert_eq!((path.as_str(), l), (file, line), "{message}");
        }
        other => panic!("expected a parse error, got {other:?}"),
    };
    // a value that is not a number, in node 3
    let node3 = line_of(&n, " Node: 3\n") + 1;
    let bad = with_line(&n, node3, |l| l.replacen('e', "q", 1));
    expect(cmiss_from_text(&bad, np, &e, ep), "m.exnode", node3);
    // an element naming a node that does not exist
    let el = line_of(&e, " Element: 2 0 0");
    // `Element:`, `Faces:` and its 6 lines, `Nodes:`, the node numbers
    let nodes_line = el + 9;
    let bad = with_line(&e, nodes_line, |l| {
        format!(
            "   9999{}",
            &l.trim_start()[l.trim_start().find(' ').unwrap()..]
        )
    });
    expect(cmiss_from_text(&n, np, &bad, ep), "m.exelem", el);
    // a zero scale factor
    let sf = line_of(&e, " Element: 1 0 0") + 11;
    let bad = with_line(&e, sf, |l| l.replacen("1e0", "0e0", 1));
    expect(cmiss_from_text(&n, np, &bad, ep), "m.exelem", sf);
    // a face group naming a face that no element lists
    let skin = line_of(&e, " Group name: skin");
    let member = skin + 5;
    let bad = with_line(&e, member, |_| " Element: 0 99999 0".to_string());
    expect(cmiss_from_text(&n, np, &bad, ep), "m.exelem", member);
    // a truncated exnode file
    let cut = &n[..n.len() / 2];
    assert!(matches!(
        cmiss_from_text(cut, np, &e, ep),
        Err(MeshError::Parse { .. })
    ));
}

/// The exnode and exelem texts of the level-1 quarter, made once.
fn texts() -> (String, String) {
    static TEXTS: std::sync::OnceLock<(String, String)> = std::sync::OnceLock::new();
    TEXTS
        .get_or_init(|| {
            let mesh = PhantomSpec::level(PhantomPart::Quarter, 1)
                .build(ElementKind::Hermite)
                .unwrap();
            cmiss_text(&mesh).unwrap()
        })
        .clone()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 100, ..ProptestConfig::default() })]
    /// Arbitrary text and the valid files with one byte changed or cut: errors, never panics.
    #[test]
    fn the_cmiss_readers_never_panic(
        junk in proptest::collection::vec(any::<u8>(), 0..300),
        at in 0usize..100_000,
        byte in any::<u8>(),
    ) {
        let (np, ep) = (Path::new("j.exnode"), Path::new("j.exelem"));
        let junk = String::from_utf8_lossy(&junk).to_string();
        let (n, e) = texts();
        let _ = cmiss_from_text(&junk, np, &e, ep);
        let _ = cmiss_from_text(&n, np, &junk, ep);
        let (n, e) = (&n, &e);
        for text in [n, e] {
            let mut b = text.clone().into_bytes();
            let i = at % b.len();
            b[i] = byte;
            let flipped = String::from_utf8_lossy(&b).to_string();
            let cut = &text[..text.floor_char_boundary(at % text.len())];
            if std::ptr::eq(text, n) {
                let _ = cmiss_from_text(&flipped, np, e, ep);
                let _ = cmiss_from_text(cut, np, e, ep);
            } else {
                let _ = cmiss_from_text(n, np, &flipped, ep);
                let _ = cmiss_from_text(n, np, cut, ep);
            }
        }
    }
}
