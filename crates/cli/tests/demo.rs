//! `mamma demo` with a tumour away from the default site, then the single-step tools on the
//! states it saved: `track` agrees with the demo's forward tracking, `mammogram` reproduces the
//! demo's image, `locate` finds the tumour from hand-made ROIs, `compare` measures points
//! sampled on the deformed skin.
//!
//! One demo run (level 1, about 10 s on 2 cores) serves every check.

use crate::common::{Scratch, json, mamma, partials, s, vec3};
use mamma_workflow::tools::load_state;
use nalgebra::Vector3;
use std::fs;
use std::path::Path;

/// A material point of the undeformed breast in the mirrored quarter (x < 0, z < 0), away from
/// the default (12, 60, 25) mm.
const TUMOUR: [f64; 3] = [-0.010, 0.080, -0.020];

fn deformed_of(state: &serde_json::Value, name: &str) -> Vector3<f64> {
    let p = state["points"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == name)
        .unwrap_or_else(|| panic!("no point `{name}` in state {}", state["name"]));
    Vector3::from(vec3(&p["deformed"]))
}

/// The detector frame of a mammogram sidecar: origin, u, v.
fn frame(sidecar: &Path) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let d = &json(sidecar)["detector"];
    (
        Vector3::from(vec3(&d["origin"])),
        Vector3::from(vec3(&d["u"])),
        Vector3::from(vec3(&d["v"])),
    )
}

/// The localisation error printed by `mamma demo` [mm].
fn printed_error(stdout: &str) -> f64 {
    // the printed figure
    let line = stdout
        .lines()
        .find(|l| l.contains("localisation error"))
        .expect("the localisation error is printed");
    line.split("localisation error ")
        .nth(1)
        .and_then(|t| t.split_whitespace().next())
        .and_then(|t| t.parse().ok())
        .expect("a number in mm")
}

/// summary.json: the localisation (printed as in the file, below 1 mm) and the four states.
fn check_summary(out: &Path, printed: f64, wall: f64) -> serde_json::Value {
    let sum = json(&out.join("summary.json"));
    let loc = &sum["localisation"];
    let truth = Vector3::from(vec3(&loc["truth"]));
    let estimate = Vector3::from(vec3(&loc["estimate"]));
    let error = loc["error"].as_f64().unwrap();
    assert_eq!(truth, Vector3::from(TUMOUR));
    assert!(((estimate - truth).norm() - error).abs() < 1e-12);
    assert!((printed - error * 1e3).abs() < 1e-3, "printed {printed} mm");
    println!(
        "demo: tumour ({:.1}, {:.1}, {:.1}) mm, estimate ({:.2}, {:.2}, {:.2}) mm, error {:.3} mm, wall {wall:.1} s",
        truth.x * 1e3,
        truth.y * 1e3,
        truth.z * 1e3,
        estimate.x * 1e3,
        estimate.y * 1e3,
        estimate.z * 1e3,
        error * 1e3
    );
    assert!(error < 1e-3, "localisation error {error} m");

    let states = sum["states"].as_array().unwrap();
    let names: Vec<&str> = states.iter().map(|s| s["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["cc", "ml", "prone", "supine"]);
    for st in states {
        let v = st["volume_ratio"].as_f64().unwrap();
        assert!((v - 1.0).abs() < 1e-6, "{}: V/V0 = {v}", st["name"]);
        for p in st["plates"].as_array().unwrap() {
            assert!(p["normal_force"].as_f64().unwrap() > 0.0);
        }
        // the tumour is inside the body in every state
        let _ = deformed_of(st, "tumour (truth)");
    }

    sum
}

/// report.md and the files it shows; every output file is there, no staging directory.
fn check_files(tmp: &Scratch, out: &Path, error: f64) {
    let report = fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains(&format!("**error: {:.3} mm**", error * 1e3)),
        "{report}"
    );
    for f in [
        "mammogram-cc.png",
        "mammogram-ml.png",
        "mammogram-cc-display.png",
        "mammogram-ml-display.png",
        "candidates.png",
    ] {
        let img = image::open(out.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert!(img.width() > 10 && img.height() > 10);
        if f.ends_with("display.png") || f == "candidates.png" {
            assert!(report.contains(f), "report.md shows {f}");
        }
    }
    for f in [
        "mammogram-cc.json",
        "mammogram-ml.json",
        "cc.vtu",
        "ml.vtu",
        "prone.vtu",
        "supine.vtu",
        "cc-state.json",
        "ml-state.json",
        "prone-state.json",
        "supine-state.json",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    assert!(partials(&tmp.0).is_empty());
}

/// track: the truth into the CC state, as the demo tracked it.
fn check_track(out: &Path, states: &[serde_json::Value], site: &str) {
    let cc_state = out.join("cc-state.json");
    let r = mamma(&["track", s(&cc_state), "--point", &site]);
    r.success();
    let t: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    let tracked = Vector3::from(vec3(&t[0]["deformed"]));
    let in_cc = deformed_of(&states[0], "tumour (truth)");
    assert!((tracked - in_cc).norm() < 1e-9, "{tracked:?} vs {in_cc:?}");
}

/// mammogram: the tool reproduces the demo's ML image pixel for pixel.
fn check_mammogram(tmp: &Scratch, out: &Path, site: &str) {
    let ml_state = out.join("ml-state.json");
    let png = tmp.join("ml.png");
    mamma(&[
        "mammogram",
        s(&ml_state),
        "--view",
        "ml",
        "--tumour",
        &site,
        "--out",
        s(&png),
    ])
    .success();
    let a = image::open(&png).unwrap().into_luma16();
    let b = image::open(out.join("mammogram-ml.png"))
        .unwrap()
        .into_luma16();
    assert_eq!(a.dimensions(), b.dimensions());
    assert!(a.as_raw() == b.as_raw(), "same pixels as the demo's image");
    let side = json(&tmp.join("ml.json"));
    assert_eq!(side["inclusions"].as_array().unwrap().len(), 1);
}

/// locate: 6 mm square ROIs around the tumour's projection in each view, given in detector mm
/// (`--view`) and as the same squares marked in pixels on the demo's PNGs (`--marked`).
fn check_locate(out: &Path, states: &[serde_json::Value], truth: Vector3<f64>) {
    let cc_state = out.join("cc-state.json");
    let ml_state = out.join("ml-state.json");
    let (mut views, mut marked) = (Vec::new(), Vec::new());
    for (state, view, name, k) in [
        (&cc_state, "cc", "mammogram-cc", 0),
        (&ml_state, "ml", "mammogram-ml", 1),
    ] {
        let sidecar = out.join(format!("{name}.json"));
        let (o, u, v) = frame(&sidecar);
        let c = deformed_of(&states[k], "tumour (truth)") - o;
        let (cu, cv) = (c.dot(&u) * 1e3, c.dot(&v) * 1e3);
        views.push(format!(
            "{}:{view}:{},{},{},{}",
            state.display(),
            cu - 3.0,
            cv - 3.0,
            cu + 3.0,
            cv + 3.0
        ));
        // the pixels whose centres lie in the square: columns ceil(u0/p - 1/2) to
        // floor(u1/p - 1/2), the end one past the last
        let p = json(&sidecar)["detector"]["pixel_size"].as_f64().unwrap() * 1e3;
        let lo = |mm: f64| (mm / p - 0.5).ceil() as usize;
        let hi = |mm: f64| (mm / p - 0.5).floor() as usize + 1;
        marked.push(format!(
            "{}:{view}:{}:{},{},{},{}",
            state.display(),
            out.join(format!("{name}.png")).display(),
            lo(cu - 3.0),
            lo(cv - 3.0),
            hi(cu + 3.0),
            hi(cv + 3.0)
        ));
    }
    let located = |args: &[&str]| {
        let r = mamma(args);
        r.success();
        let l: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
        (
            Vector3::from(vec3(&l["centroid"])),
            l["volume"].as_f64().unwrap(),
        )
    };
    let (centroid, volume) = located(&["locate", "--view", &views[0], "--view", &views[1]]);
    let d = (centroid - truth).norm();
    println!(
        "locate with 6 mm ROIs: centroid ({:.2}, {:.2}, {:.2}) mm, {:.3} mm from the truth, {:.1} mm^3",
        centroid.x * 1e3,
        centroid.y * 1e3,
        centroid.z * 1e3,
        d * 1e3,
        volume * 1e9
    );
    assert!(d < 1.5e-3);
    let (on_png, png_volume) = located(&["locate", "--marked", &marked[0], "--marked", &marked[1]]);
    println!(
        "locate with the squares marked on the PNGs: {:.3} mm from the mm ROIs, {:.1} mm^3",
        (on_png - centroid).norm() * 1e3,
        png_volume * 1e9
    );
    // the same pixels: the same candidate sets
    assert!((on_png - centroid).norm() < 1e-12, "{on_png} {centroid}");
    assert_eq!(png_volume, volume);
}

/// locate --contrast: the ROI of the `tumour` region by its contrast in each saved state gives
/// the demo's own localisation (the same renders, threshold, pixel and spacing).
fn check_locate_contrast(out: &Path, estimate: Vector3<f64>) {
    let arg = |view: &str| {
        format!(
            "{}:{view}:tumour",
            out.join(format!("{view}-state.json")).display()
        )
    };
    let r = mamma(&["locate", "--contrast", &arg("cc"), "--contrast", &arg("ml")]);
    r.success();
    let l: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    let centroid = Vector3::from(vec3(&l["centroid"]));
    println!(
        "locate --contrast: {:.3e} m from the demo's estimate",
        (centroid - estimate).norm()
    );
    assert!(
        (centroid - estimate).norm() < 1e-9,
        "{centroid} vs {estimate}"
    );
    let r = mamma(&[
        "locate",
        "--contrast",
        &arg("cc"),
        "--contrast",
        &arg("ml").replace("tumour", "gland"),
    ]);
    assert_eq!(
        r.code,
        Some(2),
        "an unknown material is bad input: {}",
        r.stderr
    );
}

/// compare: points on the deformed skin of the CC state (and their mirror images) are on the
/// skin; the same points 1 mm out along the normal are 1 mm away.
fn check_compare(tmp: &Scratch, out: &Path) {
    let cc_state = out.join("cc-state.json");
    let loaded = load_state(&cc_state).unwrap();
    let problem = &loaded.prepared.problem;
    let mesh = &problem.mesh;
    let x = loaded.state.geometry(problem);
    let mut on = String::from("x,y,z\n");
    let mut off = String::from("x,y,z\n");
    let mut n = 0;
    for bf in mesh.face_set("skin").unwrap() {
        let [b, c] = bf.face.tangent_axes();
        for st in [[0.25, 0.25], [0.5, 0.5], [0.75, 0.3]] {
            let mut xi = [0.0; 3];
            xi[bf.face.axis] = bf.face.side as f64;
            xi[b] = st[0];
            xi[c] = st[1];
            let p = loaded.state.deformed_point(problem, bf.element, xi);
            let (normal, _) = mesh.face_normal(&x, bf.element, bf.face, st);
            let q = p + normal * 1e-3;
            for m in [Vector3::new(1.0, 1.0, 1.0), Vector3::new(-1.0, 1.0, -1.0)] {
                on.push_str(&format!("{},{},{}\n", m.x * p.x, m.y * p.y, m.z * p.z));
                off.push_str(&format!("{},{},{}\n", m.x * q.x, m.y * q.y, m.z * q.z));
                n += 1;
            }
        }
    }
    let mut rms = Vec::new();
    for (name, text) in [("on.csv", on), ("off.csv", off)] {
        let path = tmp.join(name);
        fs::write(&path, text).unwrap();
        let r = mamma(&["compare", s(&cc_state), "--points", s(&path)]);
        r.success();
        let c: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
        assert_eq!(c["points"].as_u64().unwrap(), n as u64);
        println!(
            "compare {name}: {n} points, RMS {:.3e} m, max {:.3e} m",
            c["rms"].as_f64().unwrap(),
            c["max"].as_f64().unwrap()
        );
        rms.push((c["rms"].as_f64().unwrap(), c["max"].as_f64().unwrap()));
    }
    assert!(rms[0].1 < 1e-7, "on the skin: max {} m", rms[0].1);
    assert!(
        (rms[1].0 / 1e-3 - 1.0).abs() < 0.02,
        "1 mm out: RMS {} m",
        rms[1].0
    );
}

#[test]
fn demo_localises_a_tumour_and_the_tools_agree() {
    let tmp = Scratch::new("demo");
    let out = tmp.join("demo");
    let site = format!("{},{},{}", TUMOUR[0], TUMOUR[1], TUMOUR[2]);
    let t0 = std::time::Instant::now();
    let r = mamma(&["demo", "--out", s(&out), "--tumour", &site, "-q"]);
    r.success();
    let wall = t0.elapsed().as_secs_f64();
    print!("{}", r.stdout);
    let sum = check_summary(&out, printed_error(&r.stdout), wall);
    let error = sum["localisation"]["error"].as_f64().unwrap();
    let truth = Vector3::from(vec3(&sum["localisation"]["truth"]));
    let states = sum["states"].as_array().unwrap();
    check_files(&tmp, &out, error);
    check_track(&out, states, &site);
    check_mammogram(&tmp, &out, &site);
    check_locate(&out, states, truth);
    check_locate_contrast(&out, Vector3::from(vec3(&sum["localisation"]["estimate"])));
    check_compare(&tmp, &out);
}
