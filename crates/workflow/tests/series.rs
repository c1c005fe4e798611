//! `mamma run` writes the states at the scene's `[solver] must_points` into the VTU series:
//! one `step_NNN.vtu` per must point, in load order in `result.pvd` between the reference and
//! the result.
use mamma_scene::Preset;
use mamma_workflow::output::checkpoint_vtu_name;
use mamma_workflow::progress::Silent;
use mamma_workflow::run::{RunOptions, run_scene};
use std::path::PathBuf;

/// The `(timestep, file)` entries of a `.pvd` collection, in file order.
fn pvd_entries(text: &str) -> Vec<(f64, String)> {
    let attribute = |line: &str, name: &str| {
        let start = line.find(&format!("{name}=\""))? + name.len() + 2;
        let end = start + line[start..].find('"')?;
        Some(line[start..end].to_string())
    };
    text.lines()
        .filter(|l| l.contains("<DataSet"))
        .map(|l| {
            let time = attribute(l, "timestep").expect("a timestep");
            let file = attribute(l, "file").expect("a file");
            (time.parse().expect("a number"), file)
        })
        .collect()
}

#[test]
fn the_must_points_are_written_as_steps_of_the_vtu_series() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("mamma-workflow-series");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let text = Preset::Block.text().replace(
        "[solver]\ntolerance = 1e-10",
        "[solver]\ntolerance = 1e-10\nmust_points = [0.25, 0.5]",
    );
    assert!(
        text.contains("must_points"),
        "the block scene's [solver] table moved"
    );
    let scene = dir.join("block-steps.toml");
    std::fs::write(&scene, text).unwrap();
    let mut opts = RunOptions::new(dir.join("out"));
    opts.threads = 1;
    run_scene(&scene, &opts, &Silent).unwrap_or_else(|e| panic!("{e}"));
    let out = dir.join("out");
    let pvd = std::fs::read_to_string(out.join("result.pvd")).unwrap();
    let (step_1, step_2) = (checkpoint_vtu_name(1), checkpoint_vtu_name(2));
    let expected = [
        (0.0, "reference.vtu"),
        (0.25, step_1.as_str()),
        (0.5, step_2.as_str()),
        (1.0, "result.vtu"),
    ];
    let entries = pvd_entries(&pvd);
    assert_eq!(entries.len(), expected.len(), "{pvd}");
    for ((time, file), (t, f)) in entries.iter().zip(expected) {
        assert!((time - t).abs() < 1e-12 && file == f, "{pvd}");
    }
    let vtu = |name: &str| std::fs::read_to_string(out.join(name)).unwrap();
    let (first, second, result) = (vtu(&step_1), vtu(&step_2), vtu("result.vtu"));
    for grid in [&first, &second, &result] {
        assert!(grid.contains("Name=\"displacement\""));
    }
    // the checkpoints' plate multipliers are not kept: no contact pressure there
    assert!(!first.contains("Name=\"contact_pressure\""));
    assert!(result.contains("Name=\"contact_pressure\""));
    assert!(first != second && second != result);
}
