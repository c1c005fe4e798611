//! The stability guard (`[solver] stability_cutbacks`) on the fitted ptotic breast between CC
//! plates: the x-symmetric path that large steps take ends on an unstable equilibrium (the
//! summary warns), while the guard's cut-backs let the path cross the bifurcation in small steps
//! and end on the stable, asymmetric one (docs/mechanics.md, "Stability of the equilibrium").
use mamma_workflow::summary::{Summary, WarningKind};

mod common;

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

fn unstable(s: &Summary) -> bool {
    s.warnings
        .iter()
        .any(|w| w.kind == WarningKind::UnstableEquilibrium)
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
