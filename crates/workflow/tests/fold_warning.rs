//! The fold check of the summaries, pinned on the case that found it: the quarter phantom's CC
//! compression (`examples/scenes/phantom-cc.toml` with the four load steps it had then) on
//! `core = [3, 3, 2]` converges with an element inverted at a corner next to the symmetry plane
//! x = 0 (det F = -4.6e-3 there, measured 2026-12-23), which no Gauss point of the solve sees;
//! the default level-1 mesh does not fold, and neither does `core = [3, 3, 2]` with mirror
//! planes (`type = "mirror"`). The fold depends on the load path: the scene's three steps of
//! stop 29 do not fold on `[3, 3, 2]` (det F 0.58). docs/mesh.md, "A fold between the Gauss
//! points".
use mamma_workflow::summary::{Summary, WarningKind, fold_warning};

use crate::common;

fn solved(name: &str, core: Option<&str>, mirror: bool) -> Summary {
    common::solve_edited_example("phantom-cc.toml", &format!("fold-{name}"), |mut text| {
        if let Some(core) = core {
            text = text.replace("[mesh]\n", &format!("[mesh]\ncore = {core}\n"));
            // the load path on which the fold was found
            assert!(
                text.contains("\nload_steps = 3\n"),
                "the scene's load steps"
            );
            text = text.replace("\nload_steps = 3\n", "\nload_steps = 4\n");
            // and its tight steps (the scene has set `step_tolerance` and the stability guard
            // since stop 39; loose steps with the fold check avoid this fold)
            text = without_loose_steps(text);
        }
        if mirror {
            for plane in ["symmetry_x", "symmetry_z"] {
                let plain = format!("type = \"symmetry\"\nfaces = \"{plane}\"");
                assert!(text.contains(&plain), "{plane}");
                text = text.replace(&plain, &format!("type = \"mirror\"\nfaces = \"{plane}\""));
            }
        }
        text
    })
}

/// The scene without its `step_tolerance` and `stability_cutbacks` lines.
fn without_loose_steps(text: String) -> String {
    let keys = ["step_tolerance = ", "stability_cutbacks = "];
    for key in keys {
        assert!(text.contains(&format!("\n{key}")), "the scene's {key}");
    }
    let kept: Vec<&str> = text
        .lines()
        .filter(|l| !keys.iter().any(|k| l.starts_with(k)))
        .collect();
    kept.join("\n") + "\n"
}

#[test]
fn the_cc_fold_on_core_332_is_reported_and_the_default_mesh_does_not_fold() {
    let folded = solved("c332", Some("[3, 3, 2]"), false);
    let s = folded.smallest_det_f.expect("checked");
    println!("core [3, 3, 2]: {s:?}; warnings {:?}", folded.warnings);
    assert!(s.det_f <= 0.0, "{s:?}");
    let warning = fold_warning(&s).expect("a fold warns");
    assert_eq!(warning.kind, WarningKind::Fold);
    assert_eq!(warning.subject, Some(s.element.to_string()));
    assert!(folded.warnings.contains(&warning), "{:?}", folded.warnings);

    let default = solved("level1", None, false);
    let s = default.smallest_det_f.expect("checked");
    println!("level 1: {s:?}");
    assert!(s.det_f > 0.0, "{s:?}");
    assert!(fold_warning(&s).is_none());
}

#[test]
fn mirror_planes_remove_the_cc_fold_on_core_332() {
    let mirrored = solved("c332-mirror", Some("[3, 3, 2]"), true);
    let s = mirrored.smallest_det_f.expect("checked");
    println!(
        "core [3, 3, 2], mirror planes: {s:?}; force {:.6} N",
        mirrored.plates[0].normal_force
    );
    assert!(s.det_f > 0.0, "{s:?}");
    assert!(fold_warning(&s).is_none());
}

/// The CC compression taken to 60 % (the plate to z = 32 mm) with loose intermediate steps
/// (`step_tolerance = 1e-4`): without the fold check the step to 2/3, which the fully converged
/// path cuts back, converges from the loose state at 1/3 onto a branch that folds at the
/// chest-wall edge (det F = -0.86 at the end, measured 2026-12-24). The default fold check
/// (`fold_check = "loose-steps"`) rejects that step, cuts it back, and the solve ends on the
/// unfolded answer of the fully converged path (`tolerance` at every step, as the scene was
/// until stop 39). The scene's own `step_tolerance` and stability guard are taken out, so that
/// the fold check alone is pinned.
fn cc_at_60_percent(name: &str, solver_edit: &str) -> Summary {
    common::solve_edited_example("phantom-cc.toml", &format!("fold-check-{name}"), |text| {
        let plate = "to = [0.020, 0.060, 0.050]";
        assert!(text.contains(plate), "the plate's end");
        let solver = "\npredictor = \"extrapolate\"\n";
        assert!(text.contains(solver), "the scene's solver section");
        without_loose_steps(text)
            .replace(plate, "to = [0.020, 0.060, 0.032]")
            .replace(solver, &format!("{solver}{solver_edit}"))
    })
}

#[test]
fn a_loose_step_that_folds_is_cut_back_onto_the_unfolded_path() {
    let checked = cc_at_60_percent("loose", "step_tolerance = 1e-4\n");
    let unchecked = cc_at_60_percent("off", "step_tolerance = 1e-4\nfold_check = \"off\"\n");
    let tight = cc_at_60_percent("tight", "");
    let det = |s: &Summary| s.smallest_det_f.expect("checked").det_f;
    let force = |s: &Summary| s.plates[0].normal_force;
    for (name, s) in [
        ("checked", &checked),
        ("unchecked", &unchecked),
        ("tight", &tight),
    ] {
        println!(
            "{name}: {} its, {} cut-backs, det F {:.3}, {:.9} N",
            s.newton_iterations,
            s.cutbacks,
            det(s),
            force(s)
        );
    }
    assert!(det(&unchecked) <= 0.0, "the unchecked loose path folds");
    assert!(det(&checked) > 0.0 && det(&tight) > 0.0);
    assert!(
        checked.cutbacks > unchecked.cutbacks,
        "the folded step is cut back"
    );
    assert!(
        (force(&checked) / force(&tight) - 1.0).abs() < 1e-6,
        "the fully converged path's answer"
    );
}
