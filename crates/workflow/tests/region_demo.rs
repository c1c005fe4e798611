//! The demo's tumour as a material region (issue 14 item 4): the level-1 CC and ML compressions
//! solved with a 5 mm tumour 5x stiffer at the demo's site, the mammograms rendered by
//! attenuation per tissue, the ROI detected by contrast alone and the tumour localised; against
//! the channel model on the homogeneous states (the self-consistent demo).
//!
//! The bound: both models back-project their ROIs through the body they were rendered from, so
//! each localisation is self-consistent; they differ in the mechanics (the stiff tumour moves
//! and deforms differently) and in which pixels cross the threshold, by at most about a pixel
//! of the back-projected ROI. The region model's error must therefore stay within the channel
//! model's plus one pixel (0.5 mm).
use mamma_scene::Preset;
use mamma_workflow::Silent;
use mamma_workflow::demo::{
    DEFAULT_PIXEL, DEFAULT_TUMOUR, DEFAULT_TUMOUR_SIZE, DemoState, PHANTOM_SEMI_AXES, TumourModel,
    locate_tumour, locate_tumour_as, solve_state, solve_tumour_state,
};
use mamma_workflow::imaging::{TUMOUR_MIN_POINTS, TUMOUR_QUADRATURES};
use mamma_workflow::track::track;
use nalgebra::Vector3;

fn tracked(s: &DemoState) -> Vector3<f64> {
    track(&s.prepared.problem.mesh, &s.x, &[DEFAULT_TUMOUR]).unwrap()[0].expect("inside")
}

#[test]
fn region_demo_locates_the_stiff_tumour_by_contrast() {
    let site = Vector3::from(DEFAULT_TUMOUR);
    let presets = [Preset::PhantomCc, Preset::PhantomMl];
    let homogeneous: Vec<DemoState> = presets
        .iter()
        .map(|&p| solve_state(p, PHANTOM_SEMI_AXES, 1, &Silent).unwrap())
        .collect();
    let region: Vec<DemoState> = presets
        .iter()
        .map(|&p| {
            let (s, r) =
                solve_tumour_state(p, PHANTOM_SEMI_AXES, 1, site, DEFAULT_TUMOUR_SIZE, &Silent)
                    .unwrap();
            // resolved: enough points holding the sphere's volume, or the highest order
            let resolved =
                r.points >= TUMOUR_MIN_POINTS && (r.volume / r.sphere_volume - 1.0).abs() <= 0.5;
            assert!(
                resolved || r.quadrature == *TUMOUR_QUADRATURES.last().unwrap(),
                "{r:?}"
            );
            assert!(r.points > 0);
            s
        })
        .collect();
    for (h, r) in homogeneous.iter().zip(&region) {
        let moved = (tracked(r) - tracked(h)).norm();
        println!(
            "{}: the stiffness moves the tumour centre by {:.4} mm",
            r.summary.name,
            moved * 1e3
        );
        // the solve sees the tumour (far above the tracking's 1e-9 m), and moves its centre by
        // less than its radius
        assert!(moved > 1e-5 && moved < 0.5 * DEFAULT_TUMOUR_SIZE, "{moved}");
    }
    let (p, d) = (DEFAULT_PIXEL, DEFAULT_TUMOUR_SIZE);
    let hs: Vec<&DemoState> = homogeneous.iter().collect();
    let rs: Vec<&DemoState> = region.iter().collect();
    let channel = locate_tumour(&hs, site, d, p, None)
        .unwrap()
        .localisation
        .error;
    let located = locate_tumour_as(TumourModel::Region, &rs, site, d, p, None).unwrap();
    let error = located.localisation.error;
    println!(
        "localisation error: region by contrast {:.3} mm, channel {:.3} mm",
        error * 1e3,
        channel * 1e3
    );
    assert!(error <= channel + p, "{error} vs {channel}");
    assert!(located.localisation.volume > 0.0);
}

/// The demo solves its four states concurrently (`solve_demo_states`); each must be the state a
/// sequential solve gives, bit for bit (the solves share nothing but the rayon pool).
#[test]
fn concurrent_demo_states_equal_the_sequential_solves() {
    let opts = mamma_workflow::demo::DemoOptions::default();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let concurrent = pool
        .install(|| mamma_workflow::demo::solve_demo_states(&opts, &Silent))
        .unwrap();
    assert_eq!(concurrent.len(), Preset::PHANTOM_STATES.len());
    let site = Vector3::from(opts.tumour);
    for (preset, (state, region)) in Preset::PHANTOM_STATES.iter().zip(&concurrent).take(2) {
        assert_eq!(state.preset, *preset);
        let (alone, alone_region) = solve_tumour_state(
            *preset,
            opts.phantom,
            opts.level,
            site,
            opts.tumour_size,
            &Silent,
        )
        .unwrap();
        assert_eq!(state.x, alone.x, "{}", state.summary.name);
        assert_eq!(region.as_ref().map(|r| r.points), Some(alone_region.points));
    }
}
