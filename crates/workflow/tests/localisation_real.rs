//! Tracking on real solved states (issue: mamma-tracking): the round trip X -> x -> X on the
//! compressed phantom, and tumour localisation from the simulated CC and ML mammograms for several
//! sites at least 8 mm inside the skin, including mirrored quadrants.
use mamma_scene::Preset;
use mamma_tracking::{Configuration, InverseMap, map_point};
use mamma_workflow::Silent;
use mamma_workflow::demo::{locate_tumour, solve_state};
use mamma_workflow::track::mirrors_of;
use nalgebra::Vector3;

const PHANTOM: [f64; 3] = [0.040, 0.120, 0.080];

fn depth_below_skin(p: &Vector3<f64>) -> f64 {
    // distance to the half-ellipsoid's curved surface by dense sampling
    let mut best = f64::INFINITY;
    let n = 400;
    for i in 0..=n {
        let th = std::f64::consts::PI * i as f64 / n as f64;
        for j in 0..=n {
            let ph = std::f64::consts::PI * j as f64 / n as f64; // y >= 0 half
            let q = Vector3::new(
                PHANTOM[0] * th.cos(),
                PHANTOM[1] * th.sin() * ph.sin(),
                PHANTOM[2] * th.sin() * ph.cos(),
            );
            best = best.min((q - p).norm());
        }
    }
    best
}

#[test]
fn round_trip_on_the_compressed_phantom_and_localisation_at_several_sites() {
    let cc_solved = solve_state(Preset::PhantomCc, PHANTOM, 1, &Silent).unwrap();
    let ml_solved = solve_state(Preset::PhantomMl, PHANTOM, 1, &Silent).unwrap();
    let (cc, cc_state) = (&cc_solved.prepared, &cc_solved.state);

    // round trip X -> x -> X on the CC state, random material points and points on element
    // faces, edges and nodes, in every mirror copy
    let mesh = &cc.problem.mesh;
    let x = cc_state.geometry(&cc.problem);
    let mirrors = mirrors_of(mesh);
    let reference = Configuration::reference(mesh)
        .with_mirrors(mirrors.clone())
        .unwrap();
    let deformed = Configuration::new(mesh, &x)
        .unwrap()
        .with_mirrors(mirrors)
        .unwrap();
    let ref_map = InverseMap::new(reference.clone()).unwrap();
    let def_map = InverseMap::new(deformed.clone()).unwrap();
    let mut s = 12345u64;
    let mut rnd = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut worst: f64 = 0.0;
    let mut n = 0;
    for k in 0..2000 {
        let e = ((rnd() * mesh.n_elements() as f64) as usize).min(mesh.n_elements() - 1);
        let mut xi = [rnd(), rnd(), rnd()];
        // a quarter on faces, an eighth on edges, some on nodes
        for a in 0..3 {
            if k % (2 + a) == 0 {
                xi[a] = (rnd() > 0.5) as u8 as f64;
            }
        }
        let mut p = mesh.point(e, xi);
        if k % 3 == 1 {
            p.x = -p.x;
        }
        if k % 5 == 2 {
            p.z = -p.z;
        }
        let q = map_point(&ref_map, &deformed, &p)
            .unwrap()
            .expect("material point inside");
        let back = map_point(&def_map, &reference, &q)
            .unwrap()
            .expect("deformed point inside");
        worst = worst.max((back - p).norm());
        n += 1;
    }
    println!("round trip X -> x -> X on the CC state: {n} points, max error {worst:.2e} m");
    assert!(worst < 1e-9);

    // localisation at several sites
    let sites = [
        [0.012, 0.060, 0.025],
        [0.005, 0.030, 0.010],
        [0.020, 0.040, 0.040],
        [-0.015, 0.070, 0.020],
        [0.010, 0.090, -0.030],
        [0.0, 0.100, 0.0],
        [-0.020, 0.025, -0.045],
    ];
    let views = [&cc_solved, &ml_solved];
    let mut worst: f64 = 0.0;
    for site in sites {
        let p = Vector3::from(site);
        let d = depth_below_skin(&p);
        assert!(d >= 0.008, "site {site:?} is only {d} m deep");
        let l = locate_tumour(&views, p, 0.005, 0.5e-3, None)
            .unwrap()
            .localisation;
        println!(
            "tumour at ({:6.1}, {:6.1}, {:6.1}) mm, {:4.1} mm deep: located at ({:6.2}, {:6.2}, {:6.2}) mm, error {:.3} mm, intersection {:.0} mm^3",
            site[0] * 1e3,
            site[1] * 1e3,
            site[2] * 1e3,
            d * 1e3,
            l.estimate[0] * 1e3,
            l.estimate[1] * 1e3,
            l.estimate[2] * 1e3,
            l.error * 1e3,
            l.volume * 1e9
        );
        worst = worst.max(l.error);
    }
    println!("worst localisation error {:.3} mm", worst * 1e3);
    assert!(worst < 1e-3);
}
