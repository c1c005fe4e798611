//! Point-cloud readers: good CSV, XYZ and ASCII PLY files parse; bad files return errors that
//! name the file and the line, and never panic.

use mamma_tracking::{TrackingError, read_point_cloud};
use std::path::{Path, PathBuf};

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "mamma-tracking-pc-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(name: &str, content: &[u8]) -> PathBuf {
    let p = dir().join(name);
    std::fs::write(&p, content).unwrap();
    p
}

/// The (file, line) of a parse error, panicking on anything else.
fn parse_error(path: &Path) -> (PathBuf, usize, String) {
    match read_point_cloud(path) {
        Err(TrackingError::Parse {
            file,
            line,
            message,
        }) => {
            let text = format!(
                "{}",
                TrackingError::Parse {
                    file: file.clone(),
                    line,
                    message: message.clone(),
                }
            );
            println!("{text}");
            (file, line, message)
        }
        other => panic!("{}: expected a parse error, got {other:?}", path.display()),
    }
}

#[test]
fn good_files_parse() {
    let csv = write(
        "good.csv",
        b"x,y,z\n0.01,0.02,0.03\n\n# comment\n-1e-3, 2.5e-2 ,0\r\n1,2,3,extra\n",
    );
    let pts = read_point_cloud(&csv).unwrap();
    assert_eq!(pts.len(), 3);
    assert_eq!(pts[1].as_slice(), &[-1e-3, 2.5e-2, 0.0]);
    let csv2 = write("noheader.csv", b"1,2,3\n4,5,6\n");
    assert_eq!(read_point_cloud(&csv2).unwrap().len(), 2);
    let xyz = write(
        "good.xyz",
        b"# scan\n0.1 0.2 0.3\n  0.4\t0.5 0.6  0 0 1\n\n0.7 0.8 0.9\n",
    );
    let pts = read_point_cloud(&xyz).unwrap();
    assert_eq!(pts.len(), 3);
    assert_eq!(pts[1].as_slice(), &[0.4, 0.5, 0.6]);
    let ply = write(
        "good.ply",
        b"ply\nformat ascii 1.0\ncomment made by hand\nelement vertex 3\nproperty float nx\nproperty float x\nproperty float y\nproperty double z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n9 0 0 0\n9 1 0 0\n9 0 1 0.5\n3 0 1 2\n",
    );
    let pts = read_point_cloud(&ply).unwrap();
    assert_eq!(pts.len(), 3);
    assert_eq!(pts[2].as_slice(), &[0.0, 1.0, 0.5]);
}

#[test]
fn bad_files_are_errors_with_file_and_line() {
    let cases: Vec<(&str, &[u8], usize)> = vec![
        ("missing.csv", b"x,y,z\n1,2,3\n4,5\n", 3),
        ("nan.csv", b"1,2,3\n4,NaN,6\n", 2),
        ("inf.xyz", b"1 2 3\n\n4 5 inf\n", 3),
        ("garbage.csv", b"1,2,3\n1,2,3\nhello,world,!\n", 3),
        ("garbage.xyz", b"0 0 0\n0 0 zero\n", 2),
        ("short.xyz", b"1 2\n", 1),
        ("empty.csv", b"x,y,z\n", 0),
        (
            "truncated.ply",
            b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 1 1\n",
            10,
        ),
        (
            "truncated_header.ply",
            b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n",
            4,
        ),
        (
            "binary.ply",
            b"ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nend_header\n",
            3, // binary PLY reads now: the vertex element without y and z is the error
        ),
        (
            "noz.ply",
            b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n0 0\n",
            3,
        ),
        (
            "columns.ply",
            b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n0 0\n",
            9,
        ),
        (
            "nan.ply",
            b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 nan 0\n",
            8,
        ),
        ("notply.ply", b"PLY?\n", 1),
        ("binary.xyz", b"1 2 3\n\xff\xfe\x00\x01\n", 2),
        ("points.obj", b"v 1 2 3\n", 0),
    ];
    for (name, content, line) in cases {
        let path = write(name, content);
        let (file, l, _) = parse_error(&path);
        assert_eq!(file, path, "{name}");
        assert_eq!(l, line, "{name}");
    }
    // a missing file is an I/O error naming the file
    let missing = dir().join("does-not-exist.csv");
    match read_point_cloud(&missing) {
        Err(TrackingError::Io { file, .. }) => assert_eq!(file, missing),
        other => panic!("expected an I/O error, got {other:?}"),
    }
    std::fs::remove_dir_all(dir()).ok();
}

/// A header declaring far more rows than the file holds (`usize::MAX`, 1e9 vertices, a huge
/// face element) is the "truncated" parse error at the line after the last one, without
/// preallocating the declared count (that was a capacity-overflow panic, or a 24 GB allocation
/// that aborted the process; `docs/stability.md`).
#[test]
fn huge_declared_counts_are_truncation_errors() {
    let file = Path::new("huge.ply");
    for (vertices, faces, element) in [
        ("18446744073709551615", "0", "vertex"),
        ("1000000000", "0", "vertex"),
        ("1", "18446744073709551615", "face"),
    ] {
        let text = format!(
            "ply\nformat ascii 1.0\nelement vertex {vertices}\nproperty float x\nproperty float y\nproperty float z\nelement face {faces}\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n"
        );
        match mamma_tracking::parse_ply(&text, file) {
            Err(TrackingError::Parse {
                file: f,
                line,
                message,
            }) => {
                assert_eq!(f, file);
                assert_eq!(line, 11, "{message}");
                assert!(
                    message.starts_with(&format!("truncated: element `{element}` declares")),
                    "{message}"
                );
            }
            other => panic!("expected a truncation error, got {other:?}"),
        }
    }
}
