//! The breast-like test shape as a point cloud file for `mamma fit` (issue 13, "must show"): the
//! ptotic breast (`mamma_hermite::PtoticBreast::default()`, 80 x 110 x 160 mm, nipple 20 mm low)
//! sampled with 5000 points, 0.5 mm Gaussian noise along the normal and 2 % outliers 5-30 mm off
//! the surface (seed 1), written as CSV in metres; and the noise-free points beside it
//! (`*-clean.csv`), to measure a fit against the true surface with `mamma compare`.
//!
//! `cargo run --release -p mamma-workflow --example ptotic_cloud -- out/ptotic/cloud.csv`
use mamma_hermite::{PtoticBreast, SampleSettings, sample_surface};
use nalgebra::Vector3;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Points, noise \[m\] and outlier fraction of the test.
const POINTS: usize = 5000;
const NOISE_M: f64 = 0.5e-3;
const OUTLIERS: f64 = 0.02;

fn csv(points: &[Vector3<f64>]) -> String {
    let mut s = String::from("x,y,z\n");
    for p in points {
        let _ = writeln!(s, "{},{},{}", p.x, p.y, p.z);
    }
    s
}

fn main() -> std::io::Result<()> {
    let out = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "out/ptotic/cloud.csv".into()),
    );
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let cloud = sample_surface(
        &PtoticBreast::default(),
        &SampleSettings {
            points: POINTS,
            noise: NOISE_M,
            outlier_fraction: OUTLIERS,
            ..SampleSettings::default()
        },
    );
    std::fs::write(&out, csv(&cloud.points))?;
    let clean = out.with_file_name(format!(
        "{}-clean.csv",
        out.file_stem().and_then(|s| s.to_str()).unwrap_or("cloud")
    ));
    std::fs::write(&clean, csv(&cloud.clean))?;
    let n_out = cloud.outlier.iter().filter(|&&o| o).count();
    println!(
        "wrote {} ({} points, {n_out} outliers) and {}",
        out.display(),
        cloud.points.len(),
        clean.display()
    );
    Ok(())
}
