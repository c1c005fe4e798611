//! Nothing lost, from the command line (`mamma run`, the real binary):
//!
//! * a run into an existing directory without `--force` fails and keeps the old result (also
//!   when the new scene is invalid, with or without `--force`);
//! * a failing solve still writes `summary.json` with `status = "failed"`, the error and the
//!   last converged load factor, and a loadable `state.json` of that state;
//! * `--threads 1` and `--threads 2` give the same displacement (to 1e-12 m);
//! * Ctrl-C (SIGINT) mid-run stops at the next iteration and writes the summary (status
//!   "failed", "interrupted at load factor ...") and the last converged state.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn mamma(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mamma"))
        .args(args)
        .output()
        .expect("run mamma")
}

fn scenes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes")
}

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mamma-stability-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn text(o: &Output) -> String {
    format!(
        "status {:?}\nstdout:\n{}\nstderr:\n{}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// The block of `examples/scenes/block.toml` compressed to 95 % with at most 3 Newton
/// iterations per step: it cannot finish.
fn failing_block(dir: &Path) -> PathBuf {
    let src = std::fs::read_to_string(scenes().join("block.toml")).unwrap();
    assert!(src.contains("to = [0.050, 0.060, 0.080]"));
    let s = src
        .replace("to = [0.050, 0.060, 0.080]", "to = [0.004, 0.060, 0.080]")
        .replace("[solver]\n", "[solver]\nmax_iterations = 3\n");
    let p = dir.join("block-95.toml");
    std::fs::write(&p, s).unwrap();
    p
}

#[test]
fn an_existing_result_is_kept_without_force_and_after_an_invalid_scene() {
    let d = scratch("keep");
    let out = d.join("out");
    let out_s = out.to_str().unwrap();
    let block = scenes().join("block.toml");
    let o = mamma(&["--quiet", "run", block.to_str().unwrap(), "--out", out_s]);
    assert!(o.status.success(), "{}", text(&o));
    let summary = std::fs::read(out.join("summary.json")).unwrap();
    let state = std::fs::read(out.join("state.json")).unwrap();
    std::fs::write(out.join("marker"), "mine").unwrap();
    // again without --force: refused, old result untouched
    let o = mamma(&["--quiet", "run", block.to_str().unwrap(), "--out", out_s]);
    assert!(!o.status.success(), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--force"), "{err}");
    assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), summary);
    assert_eq!(std::fs::read(out.join("state.json")).unwrap(), state);
    assert_eq!(std::fs::read_to_string(out.join("marker")).unwrap(), "mine");
    assert_eq!(
        o.status.code(),
        Some(2),
        "an existing result is a bad input"
    );
    // an invalid scene, even with --force: the old result stays
    let bad = d.join("bad.toml");
    std::fs::write(
        &bad,
        std::fs::read_to_string(&block)
            .unwrap()
            .replace("c1 = 426.0", "c1 = -1.0"),
    )
    .unwrap();
    for force in [false, true] {
        let mut args = vec!["--quiet", "run", bad.to_str().unwrap(), "--out", out_s];
        if force {
            args.push("--force");
        }
        let o = mamma(&args);
        assert_eq!(o.status.code(), Some(2), "a bad scene: {}", text(&o));
        assert!(
            String::from_utf8_lossy(&o.stderr).contains("c1"),
            "{}",
            text(&o)
        );
        assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), summary);
        assert_eq!(std::fs::read_to_string(out.join("marker")).unwrap(), "mine");
    }
    // no staging directories left behind
    let leftovers: Vec<String> = std::fs::read_dir(&d)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("partial"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    // with --force a valid scene replaces it
    let o = mamma(&[
        "--quiet",
        "run",
        block.to_str().unwrap(),
        "--out",
        out_s,
        "--force",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(!out.join("marker").exists());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_failing_solve_writes_the_failed_summary_and_the_last_converged_state() {
    let d = scratch("failed");
    let scene = failing_block(&d);
    let out = d.join("out");
    let o = mamma(&[
        "--quiet",
        "run",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    println!("{}", text(&o));
    assert_eq!(
        o.status.code(),
        Some(3),
        "the 95 % block must fail with the exit code of a failed solve: {}",
        text(&o)
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("last converged"), "{err}");
    let s = json(&out.join("summary.json"));
    assert_eq!(s["status"], "failed", "{s:#}");
    let error = s["error"].as_str().expect("error string");
    assert!(!error.is_empty());
    let lambda = s["load_factor"].as_f64().expect("load factor");
    assert!((0.0..1.0).contains(&lambda), "{lambda}");
    println!(
        "summary: error `{error}`, last converged load factor {lambda}, {} steps, {} cut-backs",
        s["load_steps"], s["cutbacks"]
    );
    assert!(s["cutbacks"].as_u64().unwrap() > 0);
    assert!(!s["iterations"].as_array().unwrap().is_empty());
    // state.json holds that state and loads
    let st = json(&out.join("state.json"));
    assert_eq!(st["state"]["load_factor"].as_f64(), Some(lambda));
    let loaded = mamma_workflow::tools::load_state(&out.join("state.json")).expect("state loads");
    assert_eq!(loaded.state.load_factor, lambda);
    assert!(
        loaded
            .state
            .displacement
            .iter()
            .all(|u| u.iter().all(|c| c.is_finite()))
    );
    // the state is usable by the tools
    let t = mamma(&[
        "track",
        out.join("state.json").to_str().unwrap(),
        "--point",
        "0.04,0.06,0.08",
    ]);
    assert!(t.status.success(), "{}", text(&t));
    let _ = std::fs::remove_dir_all(&d);
}

fn displacement(state: &Path) -> Vec<f64> {
    json(state)["state"]["displacement"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|v| v.as_array().unwrap().iter().map(|c| c.as_f64().unwrap()))
        .collect()
}

#[test]
fn one_and_two_threads_give_identical_results() {
    let d = scratch("threads");
    for scene in ["phantom-prone.toml", "block.toml"] {
        let path = scenes().join(scene);
        let mut u = Vec::new();
        for threads in ["1", "2"] {
            let out = d.join(format!("{scene}-{threads}"));
            let o = mamma(&[
                "--quiet",
                "--threads",
                threads,
                "run",
                path.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ]);
            assert!(o.status.success(), "{}", text(&o));
            u.push(displacement(&out.join("state.json")));
        }
        assert_eq!(u[0].len(), u[1].len());
        let diff = u[0]
            .iter()
            .zip(&u[1])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        println!("{scene}: max |u(1 thread) - u(2 threads)| = {diff:.2e} m");
        assert!(diff <= 1e-12, "{scene}: {diff:e}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// The block in 4000 load steps of 0.025 % each (several seconds), interrupted with SIGINT after
/// one second: the run stops, says where, and keeps the last converged state.
#[test]
#[cfg(unix)]
fn ctrl_c_keeps_the_last_converged_state_and_says_where() {
    let d = scratch("sigint");
    let src = std::fs::read_to_string(scenes().join("block.toml")).unwrap();
    let scene = d.join("block-slow.toml");
    std::fs::write(
        &scene,
        src.replace(
            "[solver]\n",
            "[solver]\nload_steps = 4000\nmax_step = 0.00025\n",
        ),
    )
    .unwrap();
    let out = d.join("out");
    let child = Command::new(env!("CARGO_BIN_EXE_mamma"))
        .args([
            "--quiet",
            "--threads",
            "1",
            "run",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn mamma");
    std::thread::sleep(std::time::Duration::from_millis(1000));
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill -INT");
    assert!(kill.success());
    let o = child.wait_with_output().expect("wait");
    println!("{}", text(&o));
    assert_eq!(
        o.status.code(),
        Some(130),
        "an interrupted run: {}",
        text(&o)
    );
    let s = json(&out.join("summary.json"));
    assert_eq!(s["status"], "failed", "{s:#}");
    let error = s["error"].as_str().expect("error string");
    assert!(error.contains("interrupted at load factor"), "{error}");
    let lambda = s["load_factor"].as_f64().unwrap();
    println!(
        "summary: `{error}`, load factor {lambda}, {} steps",
        s["load_steps"]
    );
    assert!(lambda > 0.0 && lambda < 1.0, "{lambda}");
    let loaded = mamma_workflow::tools::load_state(&out.join("state.json")).expect("state loads");
    assert_eq!(loaded.state.load_factor, lambda);
    // no staging directory left behind
    let leftovers: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains("partial"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    let _ = std::fs::remove_dir_all(&d);
}
