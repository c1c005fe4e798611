//! Determinism: rendering, candidate sets and batch location give identical results with 1 and 2
//! rayon threads.

use crate::common::*;
use mamma_tracking::synthetic::SmoothCompression;
use mamma_tracking::{
    CandidateSet, Configuration, Inclusion, InverseMap, Mirror, RenderOptions, Shape, View,
    detect_roi, localise,
};
use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

#[test]
fn identical_results_with_1_and_2_threads() -> Result<(), Box<dyn std::error::Error>> {
    let mesh = quarter(2);
    let m = Mirror::quarter_phantom();
    let reference = Configuration::reference(&mesh).with_mirrors(m.clone())?;
    let ref_map = InverseMap::new(reference.clone())?;
    let phi = SmoothCompression {
        axis: 2,
        lambda: 0.7,
        semi_axes: SEMI_AXES,
    };
    let x = phi.field(&mesh);
    let view = View::new(Configuration::new(&mesh, &x)?.with_mirrors(m)?, 8)?;
    let det = view.fit_detector(Vector3::z(), Vector3::x(), 0.001, 0.002)?;
    let x0 = Vector3::new(-0.012, 0.045, 0.015);
    let inc = [Inclusion {
        shape: Shape::Cube {
            centre: x0,
            half_size: 0.002,
        },
        mu: 85.0,
    }];
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let pts: Vec<Vector3<f64>> = random_material_points(&mesh, 20_000, &mut rng)
        .iter()
        .map(|(e, xi, _)| random_copy(&mesh.eval(&x, *e, *xi), &mut rng))
        .collect();
    let run = |threads: usize| -> Result<_, Box<dyn std::error::Error + Send + Sync>> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()?;
        pool.install(|| {
            let img = view.render(&det, &ref_map, &inc, &RenderOptions::default())?;
            let roi = detect_roi(&img, 0.5e-3)?;
            let set = CandidateSet::from_roi(&view, &reference, &det, &roi, 0.0005)?;
            let loc = view.inverse_map().locate_many(&pts);
            Ok((img, set, loc))
        })
    };
    let (img1, set1, loc1) = run(1).map_err(|e| e.to_string())?;
    let (img2, set2, loc2) = run(2).map_err(|e| e.to_string())?;
    println!(
        "1 vs 2 threads: {} pixels, {} candidate points, {} voxels, {} located points: identical = {}, {}, {}",
        img1.detector.n_pixels(),
        set1.points.len(),
        set1.grid.len(),
        loc1.len(),
        img1 == img2,
        set1 == set2,
        loc1 == loc2
    );
    assert!(img1 == img2);
    assert!(set1 == set2);
    assert!(loc1 == loc2);
    // a cube tumour in one view: the candidate region contains its centre
    let l = localise(&[&set1], Some(x0))?;
    assert!(l.grid.contains(&x0));
    Ok(())
}
