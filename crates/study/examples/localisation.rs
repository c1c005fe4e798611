//! The localisation study of `docs/tracking.md` ("The study"): every number there comes from
//!
//! ```sh
//! cargo run --release -p mamma-study --example localisation -- OUT_DIR SECTION [FINE_LEVEL]
//! ```
//!
//! with `SECTION` one of `coarse` (the level-1 mismatches, the stiff tumour, the c1 invariance,
//! the level-1 timing), `fine` (the finer-mesh mismatches and the level-2 timing), `combined`
//! (all mismatches together at the finer level), `detection` (detection
//! against the noise level, `OUT_DIR/detection.svg`), `oblique` (CC + MLO and three views) or
//! `all` (default). Each section writes `OUT_DIR/SECTION.md` (its tables) and
//! `OUT_DIR/SECTION.json` (its cases), so the sections can run as separate processes;
//! `coarse=NAME;NAME K` runs only the named mismatches (and `c1-invariance`, `timing`) into
//! `coarse-K.md`, `combined=NAME K` likewise (`all combined (level 1)`, `all combined (level
//! 2)`).
use mamma_hermite::PhantomPart;
use mamma_study::svg::{Panel, Series, chart};
use mamma_study::{
    Mismatch, ModelSpec, NoisePoint, Pair, PipelineOptions, RoiSource, Row, SolvedView, Tumour,
    ViewKind, depths, mismatch_rows, noise_study, solve_views,
    study::{ALL_COMBINED, STIFF_TUMOUR_QUADRATURE},
};
use mamma_tracking::{ImagingModel, LesionDetector, Noise};
use nalgebra::Vector3;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

const CC_ML: [ViewKind; 2] = [ViewKind::Cc, ViewKind::Ml];

/// The estimate views, the sites and their depths.
type Cases<'a> = (&'a [SolvedView], &'a [Vector3<f64>], &'a [f64]);

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let out = PathBuf::from(args.get(1).map(|s| s.as_str()).unwrap_or("study-out"));
    let section = args.get(2).map(|s| s.as_str()).unwrap_or("all");
    let fine: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(2);
    std::fs::create_dir_all(&out).expect("output directory");
    let sites: Vec<Vector3<f64>> = mamma_study::study::SITES
        .iter()
        .map(|s| Vector3::from(*s))
        .collect();
    let base = ModelSpec::default();
    let all = section == "all";
    // `coarse=NAME;NAME;...` runs only the named level-1 mismatches (and `c1-invariance`,
    // `timing`), to split the section over processes; its files are `coarse-K.md` with K the
    // fourth argument
    let (section, only) = match section.split_once('=') {
        Some((s, list)) => (
            s,
            Some(list.split(';').map(String::from).collect::<Vec<_>>()),
        ),
        None => (section, None),
    };
    for name in ["coarse", "fine", "combined", "detection", "oblique"] {
        if !(all || section == name) {
            continue;
        }
        let mut md = String::new();
        if name == "oblique" {
            let rows = oblique(&sites, &mut md);
            write_section(&out, name, &md, &rows);
            continue;
        }
        let estimate = timed_solve(&base, &CC_ML, &mut md);
        let depth = depths(&estimate[0], &sites).expect("depths");
        let rows = match name {
            "coarse" => coarse(&base, &estimate, &sites, &depth, only.as_deref(), &mut md),
            "fine" => fine_mesh(&base, fine, &estimate, &sites, &depth, &mut md),
            "combined" => combined(
                &base,
                fine,
                (&estimate, &sites, &depth),
                only.as_deref(),
                &mut md,
            ),
            _ => {
                let noise = detection(&estimate, &sites, &mut md);
                std::fs::write(out.join("detection.svg"), noise_chart(&noise)).expect("svg");
                Vec::new()
            }
        };
        let file = match (&only, args.get(4)) {
            (Some(_), Some(k)) => format!("{name}-{k}"),
            _ => name.to_string(),
        };
        write_section(&out, &file, &md, &rows);
    }
}

fn write_section(out: &Path, name: &str, md: &str, rows: &[Row]) {
    std::fs::write(out.join(format!("{name}.md")), md).expect("markdown");
    let json = serde_json::to_string_pretty(rows).expect("json");
    std::fs::write(out.join(format!("{name}.json")), json).expect("json");
    println!("{md}");
}

/// The level-1 mismatches (all but the finer meshes), the c1 invariance, the level-1 timing.
fn coarse(
    base: &ModelSpec,
    estimate: &[SolvedView],
    sites: &[Vector3<f64>],
    depth: &[f64],
    only: Option<&[String]>,
    md: &mut String,
) -> Vec<Row> {
    let wanted = |n: &str| only.is_none_or(|o| o.iter().any(|w| w == n));
    let mut rows = Vec::new();
    for m in Mismatch::standard(base, 2, sites) {
        if m.truth.level == base.level && !m.name.starts_with(ALL_COMBINED) && wanted(&m.name) {
            rows.extend(run_mismatch(&m, estimate, &CC_ML, sites, depth, md));
        }
    }
    if wanted("c1-invariance") {
        c1_invariance(base, estimate, md);
    }
    write_tables(&rows, "CC + ML, quarter phantom level 1", md);
    if wanted("timing") {
        timing(estimate, md);
    }
    rows
}

/// The finer-mesh mismatches and the timing at the finer level (its views solved once).
fn fine_mesh(
    base: &ModelSpec,
    fine: usize,
    estimate: &[SolvedView],
    sites: &[Vector3<f64>],
    depth: &[f64],
    md: &mut String,
) -> Vec<Row> {
    let views = timed_solve(&ModelSpec::level(fine), &CC_ML, md);
    let options = PipelineOptions::default();
    let name = format!("mesh level {fine}");
    let mut rows = mismatch_rows(&name, &views, estimate, sites, depth, options).expect("views");
    for m in Mismatch::standard(base, fine, sites) {
        if m.truth.level == fine && m.name != name && !m.name.starts_with(ALL_COMBINED) {
            rows.extend(run_mismatch(&m, estimate, &CC_ML, sites, depth, md));
        }
    }
    write_tables(&rows, &format!("CC + ML, truth level {fine}"), md);
    timing(&views, md);
    rows
}

/// All mismatches combined (friction, plates, the stiff tumours; at the base and the finer
/// level), or those of `only`.
fn combined(
    base: &ModelSpec,
    fine: usize,
    cases: Cases<'_>,
    only: Option<&[String]>,
    md: &mut String,
) -> Vec<Row> {
    let (estimate, sites, depth) = cases;
    let mut rows = Vec::new();
    for m in Mismatch::standard(base, fine, sites) {
        if m.name.starts_with(ALL_COMBINED) && only.is_none_or(|o| o.contains(&m.name)) {
            rows.extend(run_mismatch(&m, estimate, &CC_ML, sites, depth, md));
        }
    }
    write_tables(&rows, "CC + ML, all combined", md);
    rows
}

/// Solve the views of a model, with a line per view in the report.
fn timed_solve(spec: &ModelSpec, kinds: &[ViewKind], md: &mut String) -> Vec<SolvedView> {
    let t = Instant::now();
    let views = solve_views(spec, kinds).expect("the estimate model converges");
    let _ = writeln!(
        md,
        "- model {:?} level {}: {} solved in {:.1} s ({} Newton iterations)",
        spec.part,
        spec.level,
        kinds
            .iter()
            .map(|k| k.name())
            .collect::<Vec<_>>()
            .join(" + "),
        t.elapsed().as_secs_f64(),
        views
            .iter()
            .map(|v| v.report.newton_iterations)
            .sum::<usize>()
    );
    eprintln!("{}", md.lines().last().unwrap_or(""));
    views
}

/// Solve one mismatch's truth views and localise every site (a failed solve is one row per site
/// saying so); a site-dependent truth (a stiff tumour) is solved once per site.
fn run_mismatch(
    m: &Mismatch,
    estimate: &[SolvedView],
    kinds: &[ViewKind],
    sites: &[Vector3<f64>],
    depth: &[f64],
    md: &mut String,
) -> Vec<Row> {
    if !m.per_site() {
        return run_truth(&m.name, &m.truth, estimate, kinds, sites, depth, md);
    }
    let mut rows = Vec::new();
    for (site, d) in sites.iter().zip(depth) {
        let truth = m.truth_at(site);
        let line = format!(
            "{} at ({:.0}, {:.0}, {:.0}) mm",
            m.name,
            site.x * 1e3,
            site.y * 1e3,
            site.z * 1e3
        );
        let mut one = run_truth(&line, &truth, estimate, kinds, &[*site], &[*d], md);
        one.iter_mut().for_each(|r| r.mismatch = m.name.clone());
        rows.extend(one);
    }
    rows
}

/// Solve one truth model's views and localise the sites.
fn run_truth(
    name: &str,
    spec: &ModelSpec,
    estimate: &[SolvedView],
    kinds: &[ViewKind],
    sites: &[Vector3<f64>],
    depth: &[f64],
    md: &mut String,
) -> Vec<Row> {
    let t = Instant::now();
    let truth = match solve_views(spec, kinds) {
        Ok(t) => t,
        Err(e) => {
            let _ = writeln!(md, "- truth `{name}`: **did not converge**: {e}");
            eprintln!("{}", md.lines().last().unwrap_or(""));
            return sites
                .iter()
                .zip(depth)
                .map(|(s, d)| Row {
                    mismatch: name.into(),
                    site: *s,
                    depth: *d,
                    result: Err(format!("truth did not converge: {e}")),
                })
                .collect();
        }
    };
    let solve = t.elapsed().as_secs_f64();
    let rows = mismatch_rows(
        name,
        &truth,
        estimate,
        sites,
        depth,
        PipelineOptions::default(),
    )
    .expect("views");
    let tumour = truth[0]
        .tumour_volume()
        .map(|v| {
            format!(
                " (stiff tumour: {:.1} mm^3 of Gauss-point volume in the part)",
                mm3(v)
            )
        })
        .unwrap_or_default();
    let _ = writeln!(
        md,
        "- truth `{name}`: solved in {solve:.1} s ({} Newton iterations){tumour}, {} sites localised in {:.1} s",
        truth
            .iter()
            .map(|v| v.report.newton_iterations)
            .sum::<usize>(),
        sites.len(),
        t.elapsed().as_secs_f64() - solve
    );
    eprintln!("{}", md.lines().last().unwrap_or(""));
    rows
}

/// For a homogeneous incompressible neo-Hookean body driven by displacements (plates, no
/// gravity), the equilibrium equations scale with c1: the same displacement solves them. Measure
/// the largest geometry difference between c1 = 426 Pa and 1.3 x 426 Pa.
fn c1_invariance(base: &ModelSpec, estimate: &[SolvedView], md: &mut String) {
    let stiff = ModelSpec {
        c1: base.c1 * 1.3,
        ..base.clone()
    };
    for v in estimate {
        let s = stiff.solve(v.kind).expect("c1 + 30 % converges");
        let d =
            v.x.iter()
                .zip(&s.x)
                .map(|(a, b)| (a - b).norm())
                .fold(0.0, f64::max);
        let p = v
            .state
            .pressure
            .iter()
            .zip(&s.state.pressure)
            .map(|(a, b)| (1.3 * a - b).abs())
            .fold(0.0, f64::max);
        let pmax = s.state.pressure.iter().fold(0.0f64, |m, p| m.max(p.abs()));
        let _ = writeln!(
            md,
            "- c1 invariance, {}: max |x(1.3 c1) - x(c1)| = {d:.2e} m over all dofs; max |p(1.3 c1) - 1.3 p(c1)| = {p:.2e} Pa (max |p| {pmax:.1} Pa)",
            v.kind.name()
        );
    }
}

fn mm3(v: f64) -> f64 {
    v * 1e9
}

/// The per-mismatch summary and the per-site table.
fn write_tables(rows: &[Row], title: &str, md: &mut String) {
    let _ = writeln!(md, "\n### {title}: summary per mismatch\n");
    let _ = writeln!(
        md,
        "| mismatch | sites | model error mean / max [mm] | baseline error mean / max [mm] | volume mean [mm^3] | truth inside |\n|---|---|---|---|---|---|"
    );
    let mut names: Vec<&str> = rows.iter().map(|r| r.mismatch.as_str()).collect();
    names.dedup();
    for name in names {
        let ok: Vec<_> = rows
            .iter()
            .filter(|r| r.mismatch == name)
            .filter_map(|r| r.result.as_ref().ok())
            .collect();
        let n = rows.iter().filter(|r| r.mismatch == name).count();
        if ok.is_empty() {
            let _ = writeln!(md, "| {name} | 0 / {n} | - | - | - | - |");
            continue;
        }
        let stat = |f: &dyn Fn(&&mamma_study::CaseResult) -> f64| {
            let v: Vec<f64> = ok.iter().map(f).collect();
            (
                v.iter().sum::<f64>() / v.len() as f64,
                v.iter().cloned().fold(0.0, f64::max),
            )
        };
        let (e, emax) = stat(&|r| r.error * 1e3);
        let (b, bmax) = stat(&|r| r.baseline_error * 1e3);
        let (vol, _) = stat(&|r| mm3(r.volume));
        let inside = ok.iter().filter(|r| r.truth_inside).count();
        let _ = writeln!(
            md,
            "| {name} | {} / {n} | {e:.2} / {emax:.2} | {b:.2} / {bmax:.2} | {vol:.0} | {inside} / {} |",
            ok.len(),
            ok.len()
        );
    }
    site_table(rows, title, md);
}

fn site_table(rows: &[Row], title: &str, md: &mut String) {
    let _ = writeln!(md, "\n### {title}: per site\n");
    let _ = writeln!(
        md,
        "| mismatch | site [mm] | depth [mm] | model error [mm] | baseline error [mm] | volume [mm^3] | extents [mm] | truth in extents | inside |\n|---|---|---|---|---|---|---|---|---|"
    );
    for r in rows {
        let site = format!(
            "({:.0}, {:.0}, {:.0})",
            r.site.x * 1e3,
            r.site.y * 1e3,
            r.site.z * 1e3
        );
        match &r.result {
            Ok(c) => {
                let _ = writeln!(
                    md,
                    "| {} | {site} | {:.1} | {:.2} | {:.2} | {:.0} | {:.1} x {:.1} x {:.1} | {:.2} | {} |",
                    r.mismatch,
                    r.depth * 1e3,
                    c.error * 1e3,
                    c.baseline_error * 1e3,
                    mm3(c.volume),
                    c.region.extent[0] * 1e3,
                    c.region.extent[1] * 1e3,
                    c.region.extent[2] * 1e3,
                    c.truth_position.box_norm,
                    if c.truth_inside { "yes" } else { "**no**" }
                );
            }
            Err(e) => {
                let _ = writeln!(
                    md,
                    "| {} | {site} | {:.1} | failed: {e} | | | | | |",
                    r.mismatch,
                    r.depth * 1e3
                );
            }
        }
    }
}

/// Detection from noisy images of the estimate model's own views (the inverse crime isolates
/// the detection), blur 0.3 mm, 3 seeds per site and noise level.
fn detection(estimate: &[SolvedView], sites: &[Vector3<f64>], md: &mut String) -> Vec<NoisePoint> {
    let pair = Pair::new(estimate, estimate, PipelineOptions::default()).expect("views");
    let sigmas = [0.0, 0.005, 0.01, 0.02, 0.04, 0.08, 0.16];
    let pts = noise_study(&pair, sites, &sigmas, 3, 0.3e-3).expect("noise study");
    noise_free_detections(&pair, sites, md);
    let _ = writeln!(
        md,
        "\n### Detection against the noise level (Gaussian on A, blur 0.3 mm, {} sites x 3 seeds x 2 views)\n",
        sites.len()
    );
    let _ = writeln!(
        md,
        "| noise sigma | detected | wrong | missed | centre error mean / max [mm] | localised | localisation error mean / max [mm] |\n|---|---|---|---|---|---|---|"
    );
    for p in &pts {
        let _ = writeln!(
            md,
            "| {} | {} / {} | {} | {} | {:.3} / {:.3} | {} / {} | {:.3} / {:.3} |",
            p.sigma,
            p.detected,
            p.images,
            p.wrong,
            p.missed,
            p.centre_error[0] * 1e3,
            p.centre_error[1] * 1e3,
            p.localised,
            p.images / 2,
            p.localisation_error[0] * 1e3,
            p.localisation_error[1] * 1e3
        );
    }
    pts
}

/// Per site and view, the noise-free detection (blur 0.3 mm) against the true projected centre:
/// where the failures of the noise study come from.
fn noise_free_detections(pair: &Pair<'_>, sites: &[Vector3<f64>], md: &mut String) {
    let source = RoiSource::Detected {
        imaging: ImagingModel {
            blur: 0.3e-3,
            ..Default::default()
        },
        detector: LesionDetector {
            body_level: mamma_tracking::PLATEAU_LEVEL,
            ..LesionDetector::default()
        },
    };
    let _ = writeln!(
        md,
        "\n### Noise-free detection per site and view (blur 0.3 mm)\n\n| site [mm] | view | true centre [px] | detected centre [px] | distance [mm] | SNR |\n|---|---|---|---|---|---|"
    );
    for site in sites {
        let t = Tumour {
            centre: *site,
            radius: mamma_study::study::TUMOUR_RADIUS,
        };
        let images = pair.render_all(&t).expect("rendered");
        for (kind, img) in pair.kinds().into_iter().zip(&images) {
            let truth = mamma_tracking::inclusion_centre(img).unwrap_or([f64::NAN; 2]);
            let found = match mamma_study::find_roi(&source, kind, img) {
                Ok((_, c, snr)) => {
                    let d = (c[0] - truth[0]).hypot(c[1] - truth[1]) * img.detector.pixel_size;
                    format!(
                        "({:.1}, {:.1}) | {:.2} | {:.1}",
                        c[0],
                        c[1],
                        d * 1e3,
                        snr.unwrap_or(f64::NAN)
                    )
                }
                Err(e) => format!("missed: {e} | | "),
            };
            let _ = writeln!(
                md,
                "| ({:.0}, {:.0}, {:.0}) | {} | ({:.1}, {:.1}) | {found} |",
                site.x * 1e3,
                site.y * 1e3,
                site.z * 1e3,
                kind.name(),
                truth[0],
                truth[1]
            );
        }
    }
}

fn noise_chart(pts: &[NoisePoint]) -> String {
    let series = |name: &str, f: &dyn Fn(&NoisePoint) -> f64| Series {
        name: name.into(),
        points: pts.iter().map(|p| (p.sigma, f(p))).collect(),
    };
    chart(&[
        Panel {
            title: "lesion detected (fraction of images)".into(),
            x_label: "noise sigma (line integral A)".into(),
            y_label: "fraction".into(),
            y_max: 1.0,
            series: vec![
                series("detected", &|p| p.detected as f64 / p.images as f64),
                series("missed", &|p| p.missed as f64 / p.images as f64),
                series("wrong component", &|p| p.wrong as f64 / p.images as f64),
            ],
        },
        Panel {
            title: "error of the detected centre and of the location".into(),
            x_label: "noise sigma (line integral A)".into(),
            y_label: "mm".into(),
            y_max: pts
                .iter()
                .map(|p| p.centre_error[1].max(p.localisation_error[1]) * 1e3)
                .fold(0.5, f64::max),
            series: vec![
                series("centre, mean", &|p| p.centre_error[0] * 1e3),
                series("centre, max", &|p| p.centre_error[1] * 1e3),
                series("3D location, mean", &|p| p.localisation_error[0] * 1e3),
            ],
        },
    ])
}

/// CC + MLO (and CC + ML + MLO) on the full phantom: the inverse crime, plates +1 mm, friction
/// 0.2 and the seven stiff tumours in one truth (a solve per site at order 8 is too slow on the
/// full phantom) as truths.
fn oblique(sites: &[Vector3<f64>], md: &mut String) -> Vec<Row> {
    let full = &ModelSpec {
        part: PhantomPart::Full,
        ..ModelSpec::default()
    };
    let kinds = [ViewKind::Cc, ViewKind::Mlo];
    let estimate = timed_solve(full, &kinds, md);
    let depth = &depths(&estimate[0], sites).expect("depths");
    let mut rows = Vec::new();
    let mismatches = [
        Mismatch::new("CC+MLO, none", full, |_| {}),
        Mismatch::new("CC+MLO, plates +1 mm", full, |m| m.plate_offset = 1e-3),
        Mismatch::new("CC+MLO, friction 0.2", full, |m| m.friction = 0.2),
        Mismatch::new("CC+MLO, stiff tumours 5x (quadrature 8)", full, |m| {
            m.solver.quadrature = Some(STIFF_TUMOUR_QUADRATURE);
            m.stiff_tumours = Mismatch::stiff_tumours(sites);
        }),
    ];
    for m in &mismatches {
        rows.extend(run_mismatch(m, &estimate, &kinds, sites, depth, md));
    }
    let three = [ViewKind::Cc, ViewKind::Ml, ViewKind::Mlo];
    let mut views = estimate;
    views.push(full.solve(ViewKind::Ml).expect("full ML converges"));
    let order = [0usize, 2, 1]; // cc, ml, mlo
    let views: Vec<SolvedView> = {
        let mut v: Vec<Option<SolvedView>> = views.into_iter().map(Some).collect();
        order
            .iter()
            .map(|&i| v[i].take().expect("each once"))
            .collect()
    };
    debug_assert!(views.iter().map(|v| v.kind).eq(three));
    rows.extend(
        mismatch_rows(
            "CC+ML+MLO, none",
            &views,
            &views,
            sites,
            depth,
            PipelineOptions::default(),
        )
        .expect("views"),
    );
    write_tables(&rows, "CC + MLO, full phantom level 1", md);
    rows
}

/// Whole-localisation timing with `views` as truth and estimate (the inverse crime, demo site,
/// detection at noise 0.01): prepare the views, then render two views, detect, back-project,
/// intersect (min of 3 runs).
fn timing(views: &[SolvedView], md: &mut String) {
    let options = PipelineOptions {
        roi: RoiSource::Detected {
            imaging: ImagingModel {
                noise: Noise::Gaussian { sigma: 0.01 },
                blur: 0.3e-3,
                ..Default::default()
            },
            detector: LesionDetector::default(),
        },
        ..Default::default()
    };
    let t = Instant::now();
    let pair = Pair::new(views, views, options).expect("views");
    let prepare = t.elapsed().as_secs_f64();
    let tumour = Tumour {
        centre: Vector3::from(mamma_study::study::SITES[0]),
        radius: mamma_study::study::TUMOUR_RADIUS,
    };
    let best = (0..3)
        .map(|_| {
            let t = Instant::now();
            pair.localise(&tumour).expect("localised");
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min);
    let _ = writeln!(
        md,
        "\n- timing, level {} CC + ML (detection at noise 0.01): prepare the views {prepare:.3} s; render two views + detect + back-project + intersect {best:.3} s (min of 3)",
        views[0].spec.level
    );
}
