//! The chain from an imaged prone shape (issue 15, item 3): `mamma demo --from-prone` on the
//! imaged phantom (`examples/scenes/phantom-prone-imaged.toml`, the level-1 phantom's prone
//! solution) unloads it, simulates CC and ML from the recovered reference, localises the demo's
//! tumour from the mammograms of the true compressions and tracks it back into the prone image.

use mamma_workflow::WorkflowError;
use mamma_workflow::chain::{ProneDemoSummary, demo_from_prone};
use mamma_workflow::demo::DemoOptions;
use mamma_workflow::unload::REFERENCE_MESH_FILE;
use mamma_workflow::{ErrorClass, Silent};
use nalgebra::Vector3;
use std::fs;
use std::path::{Path, PathBuf};

/// The unloading's required geometric accuracy (issue 15: "at the solver tolerance, <= 1e-6 m").
const ROUND_TRIP_M: f64 = 1e-6;

fn imaged_scene() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes/phantom-prone-imaged.toml")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mamma-chain-{name}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

fn options(out: PathBuf) -> DemoOptions {
    DemoOptions {
        out,
        ..DemoOptions::default()
    }
}

/// The bound: the chain is the self-consistent demo's computation (the same mammograms, the
/// compressions and the back-projection) on a reference that differs from the true one by the
/// unloading's error `delta` (measured here against the phantom, required <= 1e-6 m). Every
/// position the chain computes (the compressed shapes, the candidate sets' samples, the
/// tracked points) is a continuous function of the reference, with O(1) sensitivity on this
/// body (compression and gravity move points by a few centimetres, not by orders of magnitude
/// more than they move the reference), so the errors differ by O(delta), unless a candidate
/// sample lies within O(delta) of an ROI boundary, which at delta ~ 1e-16 m the test would show.
/// The chain's error is therefore the demo's plus at most 1e-6 m, in both frames.
fn check_against_the_self_consistent_demo(s: &ProneDemoSummary) {
    let (c, t) = (&s.chain, &s.truth);
    let slack_mm = ROUND_TRIP_M * 1e3;
    assert!(
        t.reference_error_m <= ROUND_TRIP_M,
        "{}",
        t.reference_error_m
    );
    assert!(
        c.prone.error_prone_mm <= t.prone.error_prone_mm + slack_mm,
        "prone frame: chain {} mm, self-consistent demo {} mm",
        c.prone.error_prone_mm,
        t.prone.error_prone_mm
    );
    assert!(
        c.prone.error_reference_mm <= t.localisation.error * 1e3 + slack_mm,
        "reference frame: chain {} mm, self-consistent demo {} mm",
        c.prone.error_reference_mm,
        t.localisation.error * 1e3
    );
    // the self-consistent demo's own bound (crates/cli/tests/demo.rs): below 1 mm
    assert!(t.prone.error_prone_mm < 1.0 && t.localisation.error < 1e-3);
}

/// Without unloading the located tumour is in the coordinates of the unloaded body (the
/// mammograms are those of compressions of the true reference) but read as prone coordinates:
/// it is off by the tumour's sag, the displacement from its material point to its prone
/// position, up to the localisation's own error (< 1 mm) and the difference of the compressions
/// simulated from the prone shape.
fn check_without_unloading(s: &ProneDemoSummary) {
    let truth_prone = Vector3::from(s.chain.prone.truth_prone);
    let sag_mm = (truth_prone - Vector3::from(DemoOptions::default().tumour)).norm() * 1e3;
    let naive = s.without_unloading.error_prone_mm;
    assert!(sag_mm > 5.0, "the prone sag of the tumour: {sag_mm} mm");
    assert!(
        naive > 0.5 * sag_mm,
        "without unloading: {naive} mm, sag {sag_mm} mm"
    );
    assert!(naive > 10.0 * s.chain.prone.error_prone_mm);
}

/// The prone state solved from the recovered reference reproduces the image (the forward
/// check: every sample point within `geometry_error_points_m`), so the estimate tracked through
/// it is where [`track_back`](mamma_workflow::chain::track_back) put it by the imaged geometry,
/// to that distance (interpolation is linear in the geometry: the same element point, positions
/// differing by at most the largest coefficient difference at the sample points; 1e-6 m bounds
/// both).
fn check_the_prone_state(s: &ProneDemoSummary) {
    let names: Vec<&str> = s.chain.states.iter().map(|st| st.name.as_str()).collect();
    assert_eq!(names, ["cc", "ml", "prone"]);
    let tracked = s.chain.states[2]
        .points
        .iter()
        .find(|p| p.name == "tumour (estimate)")
        .and_then(|p| p.deformed)
        .expect("the estimate is tracked into the prone state");
    let d = (Vector3::from(tracked) - Vector3::from(s.chain.prone.estimate_prone)).norm();
    assert!(d <= ROUND_TRIP_M, "tracked {tracked:?} vs carried: {d} m");
}

#[test]
fn demo_from_prone_locates_the_tumour_in_the_prone_image_within_the_self_consistent_demos_error() {
    let out = scratch("demo").join("out");
    let s = demo_from_prone(&options(out.clone()), &imaged_scene(), &Silent).unwrap();
    let u = &s.chain.unload;
    println!(
        "chain: unloaded in {} iterations, forward check {:.3e} m, reference vs phantom {:.3e} m; error {:.4} mm prone, {:.4} mm reference; self-consistent demo {:.4} mm prone, {:.4} mm reference; without unloading {:.3} mm; {:.1} s",
        u.iterations,
        u.geometry_error_m.unwrap(),
        s.truth.reference_error_m,
        s.chain.prone.error_prone_mm,
        s.chain.prone.error_reference_mm,
        s.truth.prone.error_prone_mm,
        s.truth.localisation.error * 1e3,
        s.without_unloading.error_prone_mm,
        s.wall_time_s
    );
    assert!(u.geometry_error_m.unwrap() <= ROUND_TRIP_M);
    check_against_the_self_consistent_demo(&s);
    check_without_unloading(&s);
    check_the_prone_state(&s);
    let json: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let written = json["chain"]["prone"]["error_prone_mm"].as_f64().unwrap();
    assert!((written - s.chain.prone.error_prone_mm).abs() < 1e-12);
    for f in [
        REFERENCE_MESH_FILE,
        "cc-state.json",
        "ml-state.json",
        "mammogram-cc.png",
        "mammogram-ml.png",
        "candidates.png",
        "picture-reference.png",
        "picture-prone.png",
        "prone-state.json",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let _ = fs::remove_dir_all(out.parent().unwrap());
}

#[test]
fn demo_from_prone_rejects_a_reference_scene_and_a_level_the_image_was_not_made_at() {
    let dir = scratch("bad");
    let prone = imaged_scene().with_file_name("phantom-prone.toml");
    let e = demo_from_prone(&options(dir.join("a")), &prone, &Silent).unwrap_err();
    assert!(
        matches!(e, WorkflowError::Scene(ref s) if s.line == Some(7)),
        "{e:?}"
    );
    let opts = DemoOptions {
        level: 2,
        ..options(dir.join("b"))
    };
    let e = demo_from_prone(&opts, &imaged_scene(), &Silent).unwrap_err();
    assert!(
        matches!(
            e,
            WorkflowError::InvalidOption {
                option: "--level",
                ..
            }
        ),
        "{e:?}"
    );
    assert_eq!(e.class(), ErrorClass::BadInput);
    assert!(!dir.join("a").exists() && !dir.join("b").exists());
    let _ = fs::remove_dir_all(&dir);
}
