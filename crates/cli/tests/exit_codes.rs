//! Every documented exit code of `mamma` (`mamma --help`, docs/scenes.md): 0 success, 2 bad
//! input, 3 failed solve (tests/stability_cli.rs: the 95 % block), 4 I/O error, 130 interrupted
//! (tests/stability_cli.rs: SIGINT); and `mamma run --json`.

use crate::common::{Scratch, example, mamma, s};

#[test]
fn success_is_0_and_json_prints_the_summary() {
    let tmp = Scratch::new("exit-0");
    let out = tmp.join("block");
    let r = mamma(&[
        "-q",
        "run",
        s(&example("block.toml")),
        "--out",
        s(&out),
        "--json",
    ]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let printed: serde_json::Value = serde_json::from_str(&r.stdout).expect("stdout is JSON");
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(printed, written, "--json prints summary.json");
    assert_eq!(printed["status"], "converged");
}

#[test]
fn bad_input_is_2() {
    let tmp = Scratch::new("exit-2");
    let bad = tmp.join("bad.toml");
    let text = std::fs::read_to_string(example("block.toml")).unwrap();
    std::fs::write(&bad, text.replace("c1 = 426.0", "c1 = \"soft\"")).unwrap();
    let out = tmp.join("out");
    for args in [
        vec!["-q", "run", s(&bad), "--out", s(&out)],
        vec!["-q", "run", "no-such-scene.toml", "--out", s(&out)],
        vec!["-q", "run", s(&bad)], // clap: --out missing
        vec!["-q", "demo", "--out", s(&out), "--level", "0"],
        vec!["track", "no-such-state.json", "--point", "0,0,0"],
    ] {
        let r = mamma(&args);
        assert_eq!(r.code, Some(2), "{args:?}: {}", r.stderr);
        assert!(!out.exists(), "{args:?}: nothing written");
    }
}

#[test]
fn an_output_that_cannot_be_created_is_4() {
    let tmp = Scratch::new("exit-4");
    let file = tmp.join("a-file");
    std::fs::write(&file, "not a directory").unwrap();
    let out = file.join("out");
    let r = mamma(&["-q", "run", s(&example("block.toml")), "--out", s(&out)]);
    assert_eq!(r.code, Some(4), "{}", r.stderr);
    assert!(r.stderr.contains("cannot create"), "{}", r.stderr);
}
