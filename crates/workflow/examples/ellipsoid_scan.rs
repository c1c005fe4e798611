//! A synthetic "scan" of the exact phantom surface as a point cloud file for `mamma compare` and
//! `mamma render --points` (the paper's Figure 1 without a scanner): points uniform by area on
//! the half-ellipsoid `(x/a)^2 + (y/b)^2 + (z/c)^2 = 1, y >= 0`
//! (`mamma_hermite::shapes::sample_surface`, seeded), moved along the normal by Gaussian noise.
//!
//! `cargo run --release -p mamma-workflow --example ellipsoid_scan -- OUT.csv [POINTS] [NOISE_M]`
//! (defaults 2000 points, 0.5 mm noise; the demo's semi-axes 40, 120, 80 mm; seed 1). Prints
//! the RMS of the noise actually drawn.

use mamma_hermite::shapes::{Ellipsoid, SampleSettings, sample_surface};
use mamma_workflow::demo::PHANTOM_SEMI_AXES;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Default number of points.
const POINTS: usize = 2000;
/// Default standard deviation of the noise along the normal \[m\].
const NOISE: f64 = 0.5e-3;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(
        args.next()
            .ok_or("usage: ellipsoid_scan OUT.csv [POINTS] [NOISE_M]")?,
    );
    let points = args
        .next()
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(POINTS);
    let noise = args.next().map(|s| s.parse()).transpose()?.unwrap_or(NOISE);
    let surface = Ellipsoid {
        semi_axes: PHANTOM_SEMI_AXES,
    };
    let settings = SampleSettings {
        points,
        noise,
        ..SampleSettings::default()
    };
    let cloud = sample_surface(&surface, &settings);
    let mut csv = String::from("x,y,z\n");
    for p in &cloud.points {
        writeln!(csv, "{},{},{}", p.x, p.y, p.z)?;
    }
    mamma_io::write_atomic(&out, csv.as_bytes())?;
    let rms = (cloud
        .points
        .iter()
        .zip(&cloud.clean)
        .map(|(p, c)| (p - c).norm_squared())
        .sum::<f64>()
        / points as f64)
        .sqrt();
    println!(
        "{}: {points} points on the exact ellipsoid, noise RMS {:.3} mm",
        out.display(),
        rms * 1e3
    );
    Ok(())
}
