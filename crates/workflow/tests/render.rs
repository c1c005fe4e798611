//! `mamma_workflow::render`: the request's parsing and defaults, a solved block drawn with its
//! exact field range, typed errors by class.
//!
//! The block (examples/scenes/block.toml) has the exact homogeneous solution
//! `lambda_x = 0.625`, `lambda_y = lambda_z = 1 / sqrt(0.625)` (../shared/benchmark-scenes.md):
//! `J = 1` everywhere and `|u|` largest at the far corner `(80, 120, 160)` mm.

use mamma_workflow::render::{
    ColourMap, RenderRequest, SkinField, ViewDirection, parse_size, render_state,
};
use mamma_workflow::{ErrorClass, RunOptions, Silent, WorkflowError, run_scene};
use std::path::{Path, PathBuf};

/// The block scene's `[contact] tolerance` \[m\]: the plate's penetration, and so the error of
/// the deformed positions, is at most this.
const CONTACT_TOLERANCE: f64 = 1e-8;

/// A scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mamma-wf-render-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The block solved into `dir/block`; its state file.
fn solved_block(dir: &Path) -> PathBuf {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes/block.toml");
    let out = dir.join("block");
    run_scene(&scene, &RunOptions::new(&out), &Silent).expect("the block converges");
    out.join("state.json")
}

#[test]
fn names_and_sizes_parse_and_bad_ones_are_rejected() {
    assert_eq!(parse_size("640x480"), Ok([640, 480]));
    assert_eq!(parse_size("20X10"), Ok([20, 10]));
    for bad in ["640", "640x", "x480", "-1x4", "axb", "640x480x3"] {
        assert!(parse_size(bad).is_err(), "{bad}");
    }
    assert_eq!("j".parse::<SkinField>().unwrap(), SkinField::VolumeRatio);
    assert_eq!("none".parse::<SkinField>().unwrap(), SkinField::None);
    assert!("volume".parse::<SkinField>().is_err());
    for f in SkinField::ALL {
        assert_eq!(f.name().parse::<SkinField>().unwrap(), f);
    }
    assert_eq!(
        "-x".parse::<ViewDirection>().unwrap(),
        ViewDirection::Along([-1.0, 0.0, 0.0])
    );
    assert_eq!(
        "1,2,3".parse::<ViewDirection>().unwrap(),
        ViewDirection::Along([1.0, 2.0, 3.0])
    );
    assert_eq!(
        "gravity".parse::<ViewDirection>().unwrap(),
        ViewDirection::GravityDown
    );
    assert!("sideways".parse::<ViewDirection>().is_err());
}

#[test]
fn the_defaults_are_the_documented_ones() {
    let r = RenderRequest::new();
    assert_eq!(r.size, [640, 480]);
    assert_eq!(r.field, SkinField::Displacement);
    assert_eq!((r.mesh_lines, r.plates), (true, true));
    assert_eq!((r.opacity, r.supersampling, r.subdivisions), (0.4, 3, 8));
    assert_eq!(r.view, ViewDirection::Auto);
    // looking along z, up defaults to y (z would be parallel)
    let c = r
        .clone()
        .view(ViewDirection::Along([0.0, 0.0, -2.0]))
        .camera(None);
    assert_eq!(c.up, nalgebra::Vector3::y());
    let c = r.view(ViewDirection::Along([1.0, 0.0, 0.0])).camera(None);
    assert_eq!(c.up, nalgebra::Vector3::z());
}

#[test]
fn the_block_is_drawn_with_its_exact_field_range_and_errors_have_their_class() {
    let dir = scratch("block");
    let state = solved_block(&dir);
    let l = 1.0 / 0.625f64.sqrt();
    // exact |u| at the far corner: (80 (0.625 - 1), 120 (l - 1), 160 (l - 1)) mm
    let corner = (0.08f64 * 0.375)
        .hypot(0.12 * (l - 1.0))
        .hypot(0.16 * (l - 1.0));
    let png = dir.join("u.png");
    let request = RenderRequest::new()
        .size(160, 120)
        .supersampling(1)
        .colour_map(ColourMap::Turbo)
        .point([0.08, 0.12, 0.16])
        .point([0.5, 0.5, 0.5]);
    let report = render_state(&state, &request, &png).unwrap();
    let f = report.field.as_ref().unwrap();
    assert!(f.min.abs() < 1e-9, "|u| = 0 at the fixed corner: {}", f.min);
    // the contact tolerance (1e-8 m of penetration) bounds the error of the solve
    assert!(
        (f.max - corner).abs() < CONTACT_TOLERANCE,
        "{} vs {corner}",
        f.max
    );
    assert_eq!(report.plates, 1);
    let d = report.markers[0].deformed.unwrap();
    assert!((d[0] - 0.05).abs() < CONTACT_TOLERANCE, "{d:?}");
    assert!((d[2] - 0.16 * l).abs() < CONTACT_TOLERANCE, "{d:?}");
    assert_eq!(report.markers[1].deformed, None, "outside the body");
    let img = image::open(&png).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (160, 120));

    let report = render_state(&state, &request.clone().field(SkinField::VolumeRatio), &png);
    let f = report.unwrap().field.unwrap();
    assert!(
        (f.min - 1.0).abs() < 1e-8 && (f.max - 1.0).abs() < 1e-8,
        "{f:?}"
    );

    let class = |r: Result<_, WorkflowError>| r.err().map(|e: WorkflowError| e.class());
    let bad = |r: RenderRequest| class(render_state(&state, &r, &png));
    assert_eq!(
        bad(request.clone().opacity(1.5)),
        Some(ErrorClass::BadInput)
    );
    assert_eq!(bad(request.clone().size(0, 10)), Some(ErrorClass::BadInput));
    assert_eq!(bad(request.clone().zoom(-1.0)), Some(ErrorClass::BadInput));
    assert_eq!(
        bad(request
            .clone()
            .up([1.0, 0.0, 0.0])
            .view(ViewDirection::Along([2.0, 0.0, 0.0]))),
        Some(ErrorClass::BadInput)
    );
    let missing = class(render_state(&dir.join("none.json"), &request, &png));
    assert_eq!(missing, Some(ErrorClass::BadInput));
    let unwritable = class(render_state(&state, &request, &dir.join("no-dir/u.png")));
    assert_eq!(unwritable, Some(ErrorClass::Io));
    let _ = std::fs::remove_dir_all(&dir);
}
