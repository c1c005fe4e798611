//! `mamma render` on the analytic block (examples/scenes/block.toml): the deformed box seen along
//! x covers exactly the pixels of its projected rectangle, computed here from the exact solution
//! and the documented fit (docs/render.md); a marked material point on the near face is drawn,
//! one on the far face is hidden (and seen through a translucent body); bad input and an
//! unwritable output give their documented exit codes.

use crate::common::{Scratch, example, mamma, s};
use image::RgbImage;
use std::path::Path;

/// The block's exact stretch of y and z (`lambda_x = 0.625`, incompressible).
fn lateral_stretch() -> f64 {
    1.0 / 0.625f64.sqrt()
}

/// Solve the block into the scratch directory; its state file.
fn block_state(tmp: &Scratch) -> std::path::PathBuf {
    let out = tmp.join("block");
    mamma(&["-q", "run", s(&example("block.toml")), "--out", s(&out)]).success();
    out.join("state.json")
}

/// The flat picture of the coverage test: along +x with z up, no field, lines, plates,
/// antialiasing or caption, so the drawing area is the whole image.
fn render(state: &Path, png: &Path, extra: &[&str]) -> serde_json::Value {
    let mut args = vec![
        "render",
        s(state),
        "--out",
        s(png),
        "--view",
        "x",
        "--up",
        "0,0,1",
        "--size",
        "201x200",
        "--field",
        "none",
        "--no-mesh-lines",
        "--no-plates",
        "--supersampling",
        "1",
    ];
    args.extend_from_slice(extra);
    let r = mamma(&args);
    r.success();
    serde_json::from_str(&r.stdout).expect("the report is JSON")
}

const WHITE: [u8; 3] = [255, 255, 255];

/// The covered (non-background) pixels: their count and bounding box `[i0, i1, j0, j1]`.
fn covered(img: &RgbImage) -> (usize, [u32; 4]) {
    let mut n = 0;
    let mut b = [u32::MAX, 0, u32::MAX, 0];
    for (i, j, p) in img.enumerate_pixels() {
        if p.0 != WHITE {
            n += 1;
            b = [b[0].min(i), b[1].max(i), b[2].min(j), b[3].max(j)];
        }
    }
    (n, b)
}

/// The pixels whose centre `k + 1/2` lies in the half-open `[a, b)`: first and last index.
fn centres_in(a: f64, b: f64) -> (u32, u32) {
    ((a - 0.5).ceil() as u32, ((b - 0.5).ceil() - 1.0) as u32)
}

#[test]
fn the_box_seen_along_x_covers_exactly_its_projected_rectangle() {
    let tmp = Scratch::new("render-box");
    let state = block_state(&tmp);
    let l = lateral_stretch();
    // deformed extents: y in [0, 120 l] mm across the screen (right = x cross z = -y), z in
    // [0, 160 l] mm up it
    let (span_h, span_v) = (0.120 * l, 0.160 * l);
    let (w, h) = (201.0, 200.0);
    for zoom in [1.0, 0.5] {
        let png = tmp.join("box.png");
        let report = render(&state, &png, &["--zoom", &zoom.to_string()]);
        // fit: the larger of the spans over 90 % of the area (5 % margins), divided by the zoom
        let pixel = (span_h / (0.9 * w)).max(span_v / (0.9 * h)) / zoom;
        let got = report["pixel_size"].as_f64().unwrap();
        // the contact tolerance (1e-8 m of penetration) bounds the error of the stretches
        assert!(
            (got - pixel).abs() < 1e-6 * pixel,
            "pixel {got} vs {pixel} m"
        );
        let (half_h, half_v) = (0.5 * span_h / pixel, 0.5 * span_v / pixel);
        let (i0, i1) = centres_in(0.5 * w - half_h, 0.5 * w + half_h);
        let (j0, j1) = centres_in(0.5 * h - half_v, 0.5 * h + half_v);
        let expected = ((i1 - i0 + 1) * (j1 - j0 + 1)) as usize;
        let img = image::open(&png).unwrap().to_rgb8();
        let (n, bbox) = covered(&img);
        println!("zoom {zoom}: {n} pixels covered, {expected} expected, box {bbox:?}");
        assert_eq!(bbox, [i0, i1, j0, j1], "zoom {zoom}");
        assert_eq!(
            n, expected,
            "zoom {zoom}: the rectangle is filled, nothing else drawn"
        );
    }
    assert_eq!(centres_in(33.0, 168.0), (33, 167), "zoom 1: 135 columns");
}

#[test]
fn a_point_on_the_near_face_is_drawn_and_one_on_the_far_face_is_not() {
    let tmp = Scratch::new("render-markers");
    let state = block_state(&tmp);
    let plain = tmp.join("plain.png");
    render(&state, &plain, &[]);
    let plain = image::open(&plain).unwrap().to_rgb8();
    // looking along +x the near face is x = 0 and the far face x = 80 mm (50 mm deformed)
    let (near, far) = ("0,0.03,0.04", "0.08,0.09,0.12");
    let pixel_at = |report: &serde_json::Value, k: usize, img: &RgbImage| {
        let p = &report["markers"][k]["image"];
        let (x, y) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
        (x as u32, y as u32, img.get_pixel(x as u32, y as u32).0)
    };
    for opacity in ["1", "0.4"] {
        let png = tmp.join("markers.png");
        let extra = ["--point", near, "--point", far, "--opacity", opacity];
        let report = render(&state, &png, &extra);
        let img = image::open(&png).unwrap().to_rgb8();
        let (i, j, front) = pixel_at(&report, 0, &img);
        assert!(
            front.iter().all(|c| *c < 60),
            "near marker black: {front:?}"
        );
        assert_ne!(
            plain.get_pixel(i, j).0,
            WHITE,
            "the near marker is on the body"
        );
        let (i, j, back) = pixel_at(&report, 1, &img);
        let body = plain.get_pixel(i, j).0;
        assert_ne!(body, WHITE, "the far marker is behind the body");
        match opacity {
            "1" => assert_eq!(back, body, "hidden behind the opaque body"),
            _ => assert!(
                back.iter().zip(body).all(|(b, s)| *b < s),
                "seen through the translucent body: {back:?} vs {body:?}"
            ),
        }
    }
}

#[test]
fn bad_input_is_2_and_an_unwritable_picture_is_4() {
    let tmp = Scratch::new("render-exit");
    let png = tmp.join("x.png");
    let missing = ["render", "no-such-state.json", "--out", s(&png)];
    let r = mamma(&missing);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    let state = block_state(&tmp);
    for extra in [
        ["--size", "0x0"],
        ["--size", "big"],
        ["--field", "temperature"],
        ["--opacity", "2"],
        ["--zoom", "0"],
        ["--view", "1,2"],
    ] {
        let mut args = vec!["render", s(&state), "--out", s(&png)];
        args.extend_from_slice(&extra);
        let r = mamma(&args);
        assert_eq!(r.code, Some(2), "{extra:?}: {}", r.stderr);
        assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
        assert!(!png.exists(), "{extra:?}: nothing written");
    }
    let unwritable = tmp.join("no-such-dir/x.png");
    let r = mamma(&["render", s(&state), "--out", s(&unwritable)]);
    assert_eq!(r.code, Some(4), "{}", r.stderr);
}
