//! The stability guard (`[solver] stability_cutbacks`) on the fitted ptotic breast between CC
//! plates: the x-symmetric path that large steps take ends on an unstable equilibrium (the
//! summary warns), while the guard's cut-backs let the path cross the bifurcation in small steps
//! and end on the stable, asymmetric one (docs/mechanics.md, "Stability of the equilibrium").
//! And the block with a stiff inclusion, where the guard's small steps meet a critical point
//! that the large steps jump over: the guard is released there and the solve still converges.
use mamma_workflow::summary::{Summary, WarningKind};

use crate::common;

/// ptotic-cc with its `stability_cutbacks` set to `budget`; the mesh file by absolute path.
fn ptotic_cc(tag: &str, budget: usize) -> Summary {
    let mesh = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/scenes/ptotic-breast.mesh.json");
    common::solve_edited_example("ptotic-cc.toml", tag, |text| {
        let file = "file = \"ptotic-breast.mesh.json\"";
        assert!(text.contains(file), "the ptotic mesh file");
        let guard = "\nstability_cutbacks = 4 ";
        assert!(text.contains(guard), "the scene's guard");
        text.replace(file, &format!("file = {:?}", mesh.display().to_string()))
            .replace(guard, &format!("\nstability_cutbacks = {budget} "))
    })
}

fn warned(s: &Summary, kind: WarningKind) -> bool {
    s.warnings.iter().any(|w| w.kind == kind)
}

fn unstable(s: &Summary) -> bool {
    warned(s, WarningKind::UnstableEquilibrium)
}

fn released(s: &Summary) -> bool {
    warned(s, WarningKind::StabilityGuardReleased)
}

#[test]
fn the_stability_guard_takes_ptotic_cc_to_the_stable_asymmetric_equilibrium() {
    let unguarded = ptotic_cc("ptotic-unguarded", 0);
    let guarded = ptotic_cc("ptotic-guarded", 4);
    let nipple_x = |s: &Summary| s.points[0].deformed.expect("nipple tracked")[0];
    for (name, s) in [("unguarded", &unguarded), ("guarded", &guarded)] {
        println!(
            "{name}: {} its, {} cut-backs, force {:.6} N, nipple x {:.3} mm, unstable {}",
            s.newton_iterations,
            s.cutbacks,
            s.plates[0].normal_force,
            nipple_x(s) * 1e3,
            unstable(s)
        );
    }
    assert!(unstable(&unguarded), "{:?}", unguarded.warnings);
    assert!(nipple_x(&unguarded).abs() < 1e-4, "the symmetric path");
    assert!(!unstable(&guarded), "{:?}", guarded.warnings);
    assert!(guarded.cutbacks >= 1);
    // the stable branch buckles sideways (3.3 mm) at a lower plate force (-19 %)
    assert!(nipple_x(&guarded).abs() > 1e-3);
    assert!(guarded.plates[0].normal_force < 0.9 * unguarded.plates[0].normal_force);
}

/// The analytic block (one mixed Hermite element) with a sphere of 5x stiffer tissue at its
/// centre (the scene of `regions.rs`) and the guard's budget `budget`.
fn block_with_inclusion(tag: &str, budget: usize) -> Summary {
    common::solve_edited_example("block.toml", tag, |text| {
        let solver = "[solver]\ntolerance = 1e-10";
        assert!(text.contains(solver), "the block's solver section");
        text.replace(solver, &format!("{solver}\nstability_cutbacks = {budget}"))
            + common::STIFF_INCLUSION
    })
}

#[test]
fn a_stability_guard_whose_small_steps_fail_is_released_and_the_solve_converges() {
    let unguarded = block_with_inclusion("inclusion-unguarded", 0);
    let guarded = block_with_inclusion("inclusion-guarded", 4);
    for (name, s) in [("unguarded", &unguarded), ("guarded", &guarded)] {
        println!(
            "{name}: {} its, {} steps, {} cut-backs, force {:.6} N, unstable {}, released {}",
            s.newton_iterations,
            s.load_steps,
            s.cutbacks,
            s.plates[0].normal_force,
            unstable(s),
            released(s)
        );
    }
    // large steps: converged on an equilibrium with negative directions
    assert!(unstable(&unguarded) && !released(&unguarded));
    // the guard's halved steps fail near load factor 0.48 (once `StepTooSmall`); released
    // there, the solve crosses it and ends on a stable equilibrium at a lower force
    assert!(released(&guarded), "{:?}", guarded.warnings);
    assert!(!unstable(&guarded), "{:?}", guarded.warnings);
    assert!(guarded.plates[0].normal_force < 0.97 * unguarded.plates[0].normal_force);
}
