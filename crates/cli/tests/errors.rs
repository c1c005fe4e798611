//! Bad input fails cleanly: a non-zero exit code, no panic, nothing written, and a message that
//! names the file, the line and the field (scene files) or the option (command line).

use crate::common::{Scratch, example, mamma, partials, s};
use mamma_workflow::{RunOptions, Silent, WorkflowError, run_scene};
use std::fs;

/// A scene file problem: how to break block.toml, and what the message must name.
struct Case {
    name: &'static str,
    /// Text replaced in block.toml ...
    from: &'static str,
    /// ... by this.
    to: &'static str,
    /// The field (or face set, ...) the message must name.
    field: &'static str,
    /// The 1-based line the message must give (in the broken file).
    line: usize,
}

const CASES: &[Case] = &[
    Case {
        name: "unknown-field-material",
        from: "c1 = 426.0                     # Pa",
        to: "c1 = 426.0\ncolour = 3",
        field: "colour",
        line: 17,
    },
    Case {
        name: "unknown-field-top-level",
        from: "description = \"Analytic",
        to: "colour = 3\ndescription = \"Analytic",
        field: "colour",
        line: 6,
    },
    Case {
        name: "unknown-table",
        from: "[solver]",
        to: "[solvr]",
        field: "solvr",
        line: 43,
    },
    Case {
        name: "wrong-type",
        from: "c1 = 426.0 ",
        to: "c1 = \"soft\" ",
        field: "c1",
        line: 16,
    },
    Case {
        name: "negative-c1",
        from: "c1 = 426.0 ",
        to: "c1 = -426.0 ",
        field: "c1",
        line: 16,
    },
    Case {
        name: "unknown-law",
        from: "law = \"neo-hookean\"",
        to: "law = \"neo-hookian\"",
        field: "neo-hookian",
        line: 15,
    },
    Case {
        name: "short-array",
        from: "elements = [1, 1, 1]",
        to: "elements = [1, 1]",
        field: "elements",
        line: 11,
    },
    Case {
        name: "solver-tolerance",
        // `tolerance` is also a [contact] field, two lines earlier: the line is the solver's
        from: "tolerance = 1e-10",
        to: "tolerance = 2.0",
        field: "tolerance",
        line: 44,
    },
    Case {
        name: "mixed-with-penalty-field",
        from: "mode = \"mixed\" ",
        to: "mode = \"mixed\"\nkappa_over_mu = 1000.0 ",
        field: "kappa_over_mu",
        line: 20,
    },
    Case {
        name: "unknown-face-set",
        from: "faces = \"y_min\"",
        to: "faces = \"y_mni\"",
        field: "y_mni",
        line: 27,
    },
    Case {
        name: "unknown-contact-surface",
        from: "surfaces = [\"x_max\"]",
        to: "surfaces = [\"x_mx\"]",
        field: "surfaces",
        line: 40,
    },
    Case {
        name: "plate-inside-the-body",
        from: "point = [0.080, 0.060, 0.080]",
        to: "point = [0.070, 0.060, 0.080]",
        field: "point",
        line: 36,
    },
    Case {
        name: "zero-plate-normal",
        from: "normal = [-1.0, 0.0, 0.0]",
        to: "normal = [0.0, 0.0, 0.0]",
        field: "normal",
        line: 35,
    },
];

#[test]
fn bad_scenes_name_the_file_the_line_and_the_field() {
    let tmp = Scratch::new("bad-scenes");
    let block = fs::read_to_string(example("block.toml")).unwrap();
    for c in CASES {
        assert!(
            block.contains(c.from),
            "{}: `{}` not in block.toml",
            c.name,
            c.from
        );
        let text = block.replacen(c.from, c.to, 1);
        let path = tmp.join(&format!("{}.toml", c.name));
        fs::write(&path, &text).unwrap();
        let out = tmp.join(&format!("{}-out", c.name));

        // the binary
        let r = mamma(&["run", s(&path), "--out", s(&out), "-q"]);
        r.failure();
        let msg = r.stderr.trim();
        println!("{:<26} {msg}", c.name);
        let located = format!("{}:{}:", path.display(), c.line);
        assert!(
            msg.contains(&located),
            "{}: expected `{located}` in: {msg}",
            c.name
        );
        assert!(
            msg.contains(c.field),
            "{}: expected `{}` in: {msg}",
            c.name,
            c.field
        );
        assert!(!out.exists(), "{}: nothing written", c.name);

        // the library: a scene error with the same line
        let e = run_scene(&path, &RunOptions::new(out.clone()), &Silent)
            .err()
            .unwrap_or_else(|| panic!("{}: the library accepted the scene", c.name));
        match e {
            WorkflowError::Scene(se) => {
                assert_eq!(se.file, path, "{}", c.name);
                assert_eq!(se.line, Some(c.line), "{}: {}", c.name, se.message);
            }
            other => panic!("{}: not a scene error: {other}", c.name),
        }
        assert!(!out.exists());
    }
    assert!(partials(&tmp.0).is_empty());
}

#[test]
fn missing_scene_file() {
    let tmp = Scratch::new("missing-scene");
    let path = tmp.join("nope.toml");
    let r = mamma(&["run", s(&path), "--out", s(&tmp.join("out"))]);
    r.failure();
    println!("{}", r.stderr.trim());
    assert!(r.stderr.contains(s(&path)), "{}", r.stderr);
    assert!(r.stderr.contains("cannot read"), "{}", r.stderr);
    assert!(!tmp.join("out").exists());
}

#[test]
fn bad_demo_options_fail_before_any_work() {
    let tmp = Scratch::new("bad-demo");
    let out = tmp.join("demo");
    for (args, names) in [
        (
            vec!["--tumour", "-0.05,0.06,0.02"],
            ["--tumour", "not inside the phantom"],
        ),
        (vec!["--tumour", "0.01,-0.01,0.02"], ["--tumour", "y > 0"]),
        (
            vec!["--phantom", "0.04,0.12,-0.08"],
            ["--phantom", "semi-axes"],
        ),
        (vec!["--level", "0"], ["--level", "at least 1"]),
        (vec!["--pixel", "0"], ["--pixel", "> 0"]),
        (vec!["--tumour-size=-1"], ["--tumour-size", "> 0"]),
    ] {
        let mut a = vec!["demo", "--out", s(&out), "-q"];
        a.extend(&args);
        let t = std::time::Instant::now();
        let r = mamma(&a);
        r.failure();
        let msg = r.stderr.trim();
        println!("demo {}: {msg}", args.join(" "));
        for n in names {
            assert!(msg.contains(n), "expected `{n}` in: {msg}");
        }
        assert!(t.elapsed().as_secs_f64() < 5.0, "rejected before solving");
        assert!(!out.exists(), "nothing written");
        assert!(partials(&tmp.0).is_empty(), "{:?}", partials(&tmp.0));
    }
    // a malformed vector is a command-line error (clap: exit code 2) that says what is expected
    let r = mamma(&["demo", "--out", s(&out), "--tumour", "0.01,0.06"]);
    r.failure();
    assert_eq!(r.code, Some(2));
    assert!(r.stderr.contains("x,y,z"), "{}", r.stderr);
}

#[test]
fn bad_state_and_point_files() {
    let tmp = Scratch::new("bad-state");
    // a state file that does not exist
    let missing = tmp.join("missing.json");
    let r = mamma(&["track", s(&missing), "--point", "0,0,0"]);
    r.failure();
    assert!(r.stderr.contains(s(&missing)), "{}", r.stderr);
    // JSON that is not a state: file and line
    let other = tmp.join("other.json");
    fs::write(&other, "{\n  \"scene\": 3\n}\n").unwrap();
    let r = mamma(&[
        "mammogram",
        s(&other),
        "--view",
        "cc",
        "--out",
        s(&tmp.join("m.png")),
    ]);
    r.failure();
    println!("{}", r.stderr.trim());
    assert!(
        r.stderr.contains(&format!("{}:2:", other.display())),
        "{}",
        r.stderr
    );
    assert!(r.stderr.contains("not a mamma state file"), "{}", r.stderr);
    assert!(!tmp.join("m.png").exists());
}

#[test]
fn an_under_constrained_scene_names_the_file_and_leaves_nothing() {
    let tmp = Scratch::new("under-constrained");
    let path = tmp.join("under.toml");
    let text = fs::read_to_string(example("block.toml")).unwrap();
    let cut = "[[boundary]]\ntype = \"symmetry\"\nfaces = \"y_min\"\n";
    assert!(text.contains(cut));
    fs::write(&path, text.replacen(cut, "", 1)).unwrap();
    let out = tmp.join("out");
    let r = mamma(&["run", s(&path), "--out", s(&out), "-q"]);
    r.failure();
    println!("{}", r.stderr.trim());
    assert!(r.stderr.contains(s(&path)), "{}", r.stderr);
    assert!(r.stderr.contains("under-constrained"), "{}", r.stderr);
    assert!(!out.exists());
    assert!(partials(&tmp.0).is_empty(), "{:?}", partials(&tmp.0));
}
