//! Two-view tumour localisation on the synthetic phantom, with timings.
//!
//! `cargo run --release -p mamma-tracking --example two_view_demo [OUTPUT_DIR]`
//!
//! Builds the level-2 quarter phantom (mirrored to the full body), deforms it with the smooth
//! ML (along x) and CC (along z) compressions of `mamma_tracking::synthetic`, puts a 5 mm tumour
//! at a material point, renders both 0.5 mm-pixel mammograms (PNG + JSON sidecar written to
//! OUTPUT_DIR, default the system temp dir), detects the ROIs, back-projects them and intersects
//! the candidate sets. Prints the localisation error and the time of each step, and the
//! throughput of `InverseMap::locate_many`.

use mamma_hermite::{ElementKind, PhantomPart, PhantomSpec};
use mamma_tracking::synthetic::SmoothCompression;
use mamma_tracking::{
    CandidateSet, Configuration, Inclusion, InverseMap, Mirror, RenderOptions, Shape, View,
    detect_roi, localise,
};
use nalgebra::Vector3;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .map(std::path::PathBuf::from)
        .unwrap_or_else(std::env::temp_dir);
    std::fs::create_dir_all(&out)?;
    let t = Instant::now();
    let mesh = PhantomSpec::level(PhantomPart::Quarter, 2).build(ElementKind::Hermite)?;
    println!(
        "mesh: level-2 quarter phantom, {} elements, {} dofs ({:.0} ms)",
        mesh.n_elements(),
        mesh.n_dofs(),
        t.elapsed().as_secs_f64() * 1e3
    );
    let mirrors = Mirror::quarter_phantom();
    let reference = Configuration::reference(&mesh).with_mirrors(mirrors.clone())?;
    let ref_map = InverseMap::new(reference.clone())?;
    let fields: Vec<Vec<Vector3<f64>>> = [0usize, 2]
        .iter()
        .map(|&axis| {
            SmoothCompression {
                axis,
                lambda: 0.7,
                semi_axes: [0.040, 0.120, 0.080],
            }
            .field(&mesh)
        })
        .collect();
    let t = Instant::now();
    let views: Vec<View<'_>> = fields
        .iter()
        .map(|x| {
            View::new(
                Configuration::new(&mesh, x)?.with_mirrors(mirrors.clone())?,
                8,
            )
        })
        .collect::<Result<_, _>>()?;
    println!("prepare 2 views: {:.0} ms", t.elapsed().as_secs_f64() * 1e3);

    // locate_many throughput: material points of the ML state
    let n = 200_000;
    let mut s = 1u64;
    let mut rnd = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let pts: Vec<Vector3<f64>> = (0..n)
        .map(|_| {
            let e = ((rnd() * mesh.n_elements() as f64) as usize).min(mesh.n_elements() - 1);
            mesh.eval(&fields[0], e, [rnd(), rnd(), rnd()])
        })
        .collect();
    for threads in [1, rayon::current_num_threads()] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()?;
        let t = Instant::now();
        let found = pool.install(|| views[0].inverse_map().locate_many(&pts));
        let dt = t.elapsed().as_secs_f64();
        println!(
            "locate_many ({threads} thread(s)): {n} interior points, {} found, {:.3} s = {:.3e} points/s",
            found.iter().filter(|l| l.is_some()).count(),
            dt,
            n as f64 / dt
        );
    }

    let x0 = Vector3::new(0.010, 0.050, 0.020);
    let inc = [Inclusion {
        shape: Shape::Sphere {
            centre: x0,
            radius: 0.0025,
        },
        mu: 85.0,
    }];
    let mut sets = Vec::new();
    for (name, (view, (normal, u))) in ["ml", "cc"].iter().zip(
        views
            .iter()
            .zip([(Vector3::x(), Vector3::y()), (Vector3::z(), Vector3::x())]),
    ) {
        let det = view.fit_detector(normal, u, 0.0005, 0.002)?;
        let t = Instant::now();
        let img = view.render(&det, &ref_map, &inc, &RenderOptions::default())?;
        let dt = t.elapsed().as_secs_f64();
        let png = out.join(format!("mamma-{name}.png"));
        let json = img.write_png(&png)?;
        let t = Instant::now();
        let roi = detect_roi(&img, 0.5e-3)?;
        let set = CandidateSet::from_roi(view, &reference, &det, &roi, 0.0005)?;
        println!(
            "{name}: {} x {} pixels of 0.5 mm rendered in {:.3} s; ROI {} pixels; candidate set {} points, {} voxels in {:.3} s; wrote {} and {}",
            det.extent[0],
            det.extent[1],
            dt,
            roi.pixels(&det)?.len(),
            set.points.len(),
            set.grid.len(),
            t.elapsed().as_secs_f64(),
            png.display(),
            json.display()
        );
        sets.push(set);
    }
    let loc = localise(&[&sets[0], &sets[1]], Some(x0))?;
    println!(
        "localisation: centroid {:?} (truth {:?}), error {:.3} mm, {} voxels, volume {:.1} mm^3 (tumour {:.1}), box {:?} .. {:?}",
        loc.centroid.as_slice(),
        x0.as_slice(),
        loc.truth_distance.unwrap_or(f64::NAN) * 1e3,
        loc.n_voxels,
        loc.volume * 1e9,
        inc[0].shape.volume() * 1e9,
        loc.bbox_min.as_slice(),
        loc.bbox_max.as_slice()
    );
    Ok(())
}
