//! Issue 17's Newton target on the CC scene, pinned: `examples/scenes/phantom-cc.toml` (full
//! Newton, the extrapolating predictor; three load steps since stop 29, four before) on the
//! level-2 mesh of the issue (`core = [2, 6, 4]`, radial 4: 224 elements, level 2 before stop
//! 29) takes at most 20 Newton iterations (18 measured on 2026-12-24 with three steps, 15 on
//! 2026-12-23 with four; with two steps the second step crawled in the line search and was cut
//! back: 37). docs/performance.md, "Newton iterations at level 2, re-measured". (The stop-29
//! level 2, `core = [8, 6, 6]`, 816 elements, takes 23: docs/performance.md, "The stop-29
//! levels".)
use mamma_hermite::MeshSpec;
use mamma_scene::Preset;
use mamma_workflow::Silent;
use mamma_workflow::demo::{PHANTOM_SEMI_AXES, solve_scene_state};

#[test]
fn phantom_cc_level2_converges_in_at_most_20_newton_iterations() {
    let mut scene = Preset::PhantomCc.phantom(PHANTOM_SEMI_AXES, 2);
    let Some(MeshSpec::Phantom { core, radial, .. }) = scene.mesh.generator_mut() else {
        panic!("the CC preset is a generated phantom");
    };
    (*core, *radial) = (Some([2, 6, 4]), Some(4));
    let path = std::path::PathBuf::from("<built-in phantom-cc, core [2, 6, 4]>");
    let s = solve_scene_state(Preset::PhantomCc, scene, &path, &Silent).unwrap();
    let summary = &s.summary;
    println!(
        "CC level 2: {} steps, {} Newton iterations, {:.6} N",
        summary.load_steps, summary.newton_iterations, summary.plates[0].normal_force
    );
    assert!(summary.newton_iterations <= 20, "{summary:?}");
    // a cut-back would show as more than the scene's three steps
    assert!(summary.load_steps <= 3, "{summary:?}");
    assert!(summary.plates[0].tolerance_met, "{summary:?}");
}
