//! The demo's localisation with any views: solve the phantom in each view (truth and estimate
//! models), render the truth mammograms with a 5 mm tumour, back-project, intersect.
//!
//! `cargo run --release -p mamma-study --example pipeline -- [VIEWS] [TRUTH_LEVEL] [X,Y,Z mm]`
//! e.g. `-- cc,mlo 1 12,60,25`. Views with `mlo` use the full phantom (chest wall fixed); the
//! estimate model is always level 1.
use mamma_hermite::PhantomPart;
use mamma_study::{ModelSpec, Pair, PipelineOptions, Tumour, ViewKind};
use nalgebra::Vector3;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let views: Vec<ViewKind> = args
        .get(1)
        .map(|s| s.as_str())
        .unwrap_or("cc,mlo")
        .split(',')
        .map(|v| ViewKind::parse(v).expect("views: cc, ml or mlo"))
        .collect();
    let level: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let site: Vec<f64> = args
        .get(3)
        .map(|s| s.as_str())
        .unwrap_or("12,60,25")
        .split(',')
        .map(|v| v.parse::<f64>().expect("site in mm") * 1e-3)
        .collect();
    let part = if views.contains(&ViewKind::Mlo) {
        PhantomPart::Full
    } else {
        PhantomPart::Quarter
    };
    let solve = |spec: &ModelSpec| -> Vec<_> {
        views
            .iter()
            .map(|&k| {
                let t = Instant::now();
                let s = spec.solve(k).expect("solve");
                println!(
                    "{:>4} level {} {:?}: {} unknowns, {} steps, {} Newton iterations, {:.1} s; plate separation {:.1} mm",
                    k.name(),
                    spec.level,
                    spec.part,
                    s.report.free_unknowns,
                    s.report.steps.len(),
                    s.report.newton_iterations,
                    t.elapsed().as_secs_f64(),
                    spec.plate_separation(k) * 1e3
                );
                s
            })
            .collect()
    };
    let estimate_spec = ModelSpec {
        part,
        ..ModelSpec::default()
    };
    let estimate = solve(&estimate_spec);
    let truth = if level == 1 {
        None
    } else {
        Some(solve(&ModelSpec {
            level,
            ..estimate_spec.clone()
        }))
    };
    let t = Instant::now();
    let pair = Pair::new(
        truth.as_deref().unwrap_or(&estimate),
        &estimate,
        PipelineOptions::default(),
    )
    .expect("views");
    let tumour = Tumour {
        centre: Vector3::new(site[0], site[1], site[2]),
        radius: 2.5e-3,
    };
    let r = pair.localise(&tumour).expect("localise");
    println!(
        "site {:?} mm: estimate {:.2?} mm, error {:.3} mm, intersection {:.1} mm^3, truth inside: {} ({:.2} s)",
        site.iter().map(|v| v * 1e3).collect::<Vec<_>>(),
        (r.estimate * 1e3).as_slice(),
        r.error * 1e3,
        r.volume * 1e9,
        r.truth_inside,
        t.elapsed().as_secs_f64()
    );
    println!(
        "confidence region: extents {:.1?} mm, sigma {:.2?} mm; truth at {:.2?} half-extents (Mahalanobis {:.2})",
        r.region.extent.map(|e| e * 1e3),
        r.region.sigma.map(|e| e * 1e3),
        r.truth_position.in_extents,
        r.truth_position.mahalanobis
    );
    println!(
        "clinical baseline: estimate {:.2?} mm, error {:.2} mm",
        (r.baseline * 1e3).as_slice(),
        r.baseline_error * 1e3
    );
}
