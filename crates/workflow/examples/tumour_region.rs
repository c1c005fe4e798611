//! The demo's tumour as a material region (docs/tracking.md, docs/regions.md):
//!
//! ```sh
//! cargo run --release -p mamma-workflow --example tumour_region | tee /tmp/tumour-region.log
//! cargo run --release -p mamma-workflow --example tumour_region -- render | tee /tmp/tumour-render.log
//! cargo run --release -p mamma-workflow --example tumour_region -- quadratures -0.010,0.080,-0.020
//! ```
//!
//! * default: the CC and ML compressions of the level-1 quarter phantom solved with the 5 mm
//!   tumour 5x stiffer at the demo's site and without it; the tumour centre's displacement
//!   against the homogeneous model; the localisation by contrast (region model) against the
//!   channel model's; wall times of each stage.
//! * `quadratures X,Y,Z`: the tumour's Gauss points and Gauss-point volume at a site for each
//!   quadrature order.
//! * `render`: one ML view of the region-solved state at the demo's detector rendered by
//!   attenuation with bounded sampling and with every body segment sampled whole (the render
//!   before bounded sampling), timed in the same run, and their largest difference.
use mamma_scene::Preset;
use mamma_tracking::{Configuration, InverseMap, RegionClipping, RenderOptions};
use mamma_workflow::Silent;
use mamma_workflow::demo::{
    DEFAULT_PIXEL, DEFAULT_TUMOUR, DEFAULT_TUMOUR_SIZE, DemoState, PHANTOM_SEMI_AXES, TumourModel,
    locate_tumour, locate_tumour_as, solve_state, solve_tumour_state,
};
use mamma_workflow::imaging::{
    StateView, TUMOUR_QUADRATURES, ViewKind, tumour, tumour_points, with_tumour_region,
};
use mamma_workflow::track::{mirrored, track};
use nalgebra::Vector3;
use std::time::Instant;

type Result<T> = std::result::Result<T, mamma_workflow::WorkflowError>;

fn timed<T>(what: &str, f: impl FnOnce() -> Result<T>) -> Result<T> {
    let t = Instant::now();
    let r = f()?;
    println!("{what}: {:.2} s", t.elapsed().as_secs_f64());
    Ok(r)
}

fn solve_pair(region: bool) -> Result<Vec<DemoState>> {
    let site = Vector3::from(DEFAULT_TUMOUR);
    [Preset::PhantomCc, Preset::PhantomMl]
        .into_iter()
        .map(|p| {
            let name = format!("solve {} ({})", p.short_name(), ["homogeneous", "tumour region"][usize::from(region)]);
            timed(&name, || match region {
                false => solve_state(p, PHANTOM_SEMI_AXES, 1, &Silent),
                true => {
                    let (s, r) = solve_tumour_state(p, PHANTOM_SEMI_AXES, 1, site, DEFAULT_TUMOUR_SIZE, &Silent)?;
                    println!(
                        "  tumour region: {}^3 Gauss points per element, {} in the tumour, Gauss-point volume {:.2} mm^3 (sphere {:.2} mm^3)",
                        r.quadrature,
                        r.points,
                        r.volume * 1e9,
                        r.sphere_volume * 1e9
                    );
                    Ok(s)
                }
            })
        })
        .collect()
}

/// The tumour's Gauss points and volume at `site` for each order of `TUMOUR_QUADRATURES` and
/// more (ML scene).
fn quadratures(site: Vector3<f64>) -> Result<()> {
    let path = std::path::Path::new("<phantom-ml with a tumour region>");
    let scene = Preset::PhantomMl.phantom(PHANTOM_SEMI_AXES, 1);
    let (mut scene, _) = with_tumour_region(scene, site, DEFAULT_TUMOUR_SIZE, path)?;
    for q in TUMOUR_QUADRATURES {
        scene.solver.quadrature = Some(q);
        let text = toml::to_string(&scene)?;
        match scene.clone().prepare(&text, path) {
            Ok(p) => {
                let (n, v) = tumour_points(&p.problem);
                println!(
                    "quadrature {q}^3: {n} Gauss points in the tumour, {:.2} mm^3",
                    v * 1e9
                );
            }
            Err(e) => println!("quadrature {q}^3: {e}"),
        }
    }
    Ok(())
}

fn study() -> Result<()> {
    quadratures(Vector3::from(DEFAULT_TUMOUR))?;
    let site = Vector3::from(DEFAULT_TUMOUR);
    let homogeneous = solve_pair(false)?;
    let region = solve_pair(true)?;
    for (h, r) in homogeneous.iter().zip(&region) {
        let th = track(&h.prepared.problem.mesh, &h.x, &[DEFAULT_TUMOUR])?[0].expect("inside");
        let tr = track(&r.prepared.problem.mesh, &r.x, &[DEFAULT_TUMOUR])?[0].expect("inside");
        let force = |s: &DemoState| {
            s.summary
                .plates
                .first()
                .map_or(f64::NAN, |p| p.normal_force)
        };
        println!(
            "{}: tumour centre at {:.3?} mm (homogeneous {:.3?} mm): moved {:.4} mm by the stiffness, its displacement {:.3} mm; plate force {:.4} N (homogeneous {:.4} N); Newton {} ({})",
            r.summary.name,
            (tr * 1e3).as_slice(),
            (th * 1e3).as_slice(),
            (tr - th).norm() * 1e3,
            (tr - site).norm() * 1e3,
            force(r),
            force(h),
            r.summary.newton_iterations,
            h.summary.newton_iterations,
        );
    }
    let hs: Vec<&DemoState> = homogeneous.iter().collect();
    let rs: Vec<&DemoState> = region.iter().collect();
    let p = DEFAULT_PIXEL;
    let d = DEFAULT_TUMOUR_SIZE;
    let ch = timed("locate (channel, homogeneous states)", || {
        locate_tumour(&hs, site, d, p, None)
    })?;
    let rg = timed("locate (region, by contrast)", || {
        locate_tumour_as(TumourModel::Region, &rs, site, d, p, None)
    })?;
    for (name, l) in [("channel", &ch), ("region", &rg)] {
        let e = &l.localisation;
        println!(
            "{name}: estimate {:.3?} mm, error {:.3} mm, common volume {:.1} mm^3; {}",
            Vector3::from(e.estimate).scale(1e3).as_slice(),
            e.error * 1e3,
            e.volume * 1e9,
            l.notes.join("; ")
        );
    }
    Ok(())
}

fn render() -> Result<()> {
    let site = Vector3::from(DEFAULT_TUMOUR);
    let (ml, _) = solve_tumour_state(
        Preset::PhantomMl,
        PHANTOM_SEMI_AXES,
        1,
        site,
        DEFAULT_TUMOUR_SIZE,
        &Silent,
    )?;
    let problem = &ml.prepared.problem;
    let mesh = &problem.mesh;
    let ref_map = InverseMap::new(mirrored(Configuration::reference(mesh))?)?;
    let v = StateView::new(mesh, &ml.x, ViewKind::Ml, DEFAULT_PIXEL)?;
    let map = ml.scene.attenuation_map(problem)?;
    let inclusion = [tumour(site, DEFAULT_TUMOUR_SIZE)];
    let opts = RenderOptions::default();
    let det = &v.detector;
    println!(
        "ML detector {} x {} pixels of {} mm",
        det.extent[0],
        det.extent[1],
        det.pixel_size * 1e3
    );
    let render = |m: &mamma_tracking::AttenuationMap| {
        v.view.render_regions(det, &ref_map, m, &inclusion, &opts)
    };
    let homogeneous = timed("homogeneous render (View::render)", || {
        Ok(v.view.render(det, &ref_map, &inclusion, &opts)?)
    })?;
    let bounded = timed("region render, bounded sampling", || Ok(render(&map)?))?;
    let whole = map.clone().with_clipping(RegionClipping::Off);
    let whole = timed("region render, every segment sampled whole", || {
        Ok(render(&whole)?)
    })?;
    let scale = whole.attenuation.iter().cloned().fold(0.0, f64::max);
    let diff = bounded
        .attenuation
        .iter()
        .zip(&whole.attenuation)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    // pixels whose tumour path differs by more than the bisection tolerance: a chord shorter
    // than the ray spacing that one sampling phase catches and the other misses
    let tol = 2.0 * mamma_tracking::attenuation::DEFAULT_REGION_BISECTION;
    let t = &bounded.tissue_paths;
    let w = &whole.tissue_paths;
    let differ: Vec<usize> = (0..t[1].len())
        .filter(|&k| (t[1][k] - w[1][k]).abs() > tol)
        .collect();
    let chord = differ
        .iter()
        .map(|&k| t[1][k].max(w[1][k]))
        .fold(0.0, f64::max);
    let agree = (0..t[1].len())
        .filter(|k| !differ.contains(k))
        .map(|k| (bounded.attenuation[k] - whole.attenuation[k]).abs())
        .fold(0.0, f64::max);
    println!(
        "{} of {} pixels differ in tumour path by more than {tol:.0e} m (longest such chord {:.3} mm, ray spacing {} mm); elsewhere max |A_bounded - A_whole| / max A = {:.2e}",
        differ.len(),
        t[1].len(),
        chord * 1e3,
        mamma_tracking::attenuation::DEFAULT_REGION_SPACING * 1e3,
        agree / scale
    );
    let tumour_pixels = bounded.tissue_paths[1].iter().filter(|&&l| l > 0.0).count();
    println!(
        "max |A_bounded - A_whole| / max A = {:.2e}; pixels crossing the tumour region {tumour_pixels}; homogeneous max A {:.4}",
        diff / scale,
        homogeneous.attenuation_scale()
    );
    Ok(())
}

fn main() -> Result<()> {
    match std::env::args().nth(1).as_deref() {
        Some("render") => render(),
        Some("quadratures") => {
            let p = std::env::args().nth(2).unwrap_or_default();
            let site = mamma_workflow::tools::parse_vec3(&p).expect("X,Y,Z [m]");
            quadratures(Vector3::from(site))
        }
        _ => study(),
    }
}
