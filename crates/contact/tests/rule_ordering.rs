//! The contact rules against the ordering their constraint sets prove, on the fitted phantom's
//! CC compression on the former level-1 counts `core = [1, 3, 2]` (the case where the control-net force came out below the Gauss
//! one, docs/contact.md "Why the control-net CC force is below the Gauss one").
//!
//! With a flat plate the control-net set `{g(P_ij) >= 0}` lies inside the exact set `{g >= 0}`
//! (convex hull), which lies inside the Gauss set `{g(gauss) >= 0}`, and a subdivided net's set
//! contains the coarse one's. The minimum strain energy at the same plate position is therefore
//! ordered `E_net(1) >= E_net(2) >= E_gauss` (up to the work of the force over the penetration
//! tolerance). The *forces* are not: the exact constraint on a polynomial face admits contact on
//! whole faces or on lines only, so on the coarse CC patch the control-net skin touches the plate
//! along face edges and lifts off as `s^3` in between, while the Gauss skin dips through the
//! plate between its points; this test pins both.
use crate::common;

use mamma_contact::*;
use mamma_mechanics::*;

/// A converged solve with one rule: its state, plate force and the reaction on `z = 0`.
struct Solved {
    state: State,
    force: f64,
    reaction: f64,
    surface_penetration: f64,
}

fn solve(p: &Problem, settings: &ContactSettings) -> Solved {
    let c = ContactSet::new(p, &[common::phantom::plate("cc")], settings).unwrap();
    let mut solver = Solver::new(p, vec![Box::new(c)]).unwrap();
    let sol = match solver.solve(&mut |_| {}) {
        Ok(s) => s,
        Err(f) => panic!("{:?}: {}", settings.rule, f.error),
    };
    let residual = solver.residual_at(&sol.state).unwrap().residual;
    // boundary conditions in problem order: chest wall, x = 0, z = 0
    let reaction = solver.reactions(&residual)[2].z;
    let rep = solver.reports_at(&sol.state).swap_remove(0);
    Solved {
        force: rep.obstacles[0].normal_force,
        surface_penetration: rep.obstacles[0].max_penetration,
        state: sol.state,
        reaction,
    }
}

/// Strain energy of a state (no contact terms) \[J\].
fn strain_energy(p: &Problem, state: &State) -> f64 {
    Solver::new(p, vec![])
        .unwrap()
        .residual_at(state)
        .unwrap()
        .energy
}

/// Per contact face touched by the plate: (points, points within 2 um of the plate) of the
/// face's own control net at `state`.
fn faces_touching(p: &Problem, state: &State) -> Vec<(usize, usize)> {
    let c = ContactSet::new(
        p,
        &[common::phantom::plate("cc")],
        &ContactSettings::default(),
    )
    .unwrap();
    let layout = DofLayout::new(p).unwrap();
    let x = state.geometry(p);
    let ctx = ContributionContext {
        problem: p,
        layout: &layout,
        displacement: &state.displacement,
        geometry: &x,
        load_factor: state.load_factor,
        tangent: false,
    };
    let mut faces = std::collections::BTreeMap::<(usize, usize), (usize, usize)>::new();
    for s in c.point_samples(&ctx) {
        let f = faces.entry((s.element, s.face.index())).or_default();
        f.0 += 1;
        f.1 += usize::from(s.gap.abs() < 2e-6);
    }
    faces.into_values().filter(|f| f.1 > 0).collect()
}

#[test]
fn control_net_and_gauss_energies_follow_their_constraint_sets_on_the_cc_phantom() {
    // the coarse faces (one element across x) on which the mechanism below was found; on finer
    // faces one can lie flat on the plate (`core = [4, 3, 2]`: one of the eight does)
    let p = common::phantom::quarter_problem_of(common::phantom::coarse_quarter());
    let rule = |rule, subdivisions| ContactSettings {
        rule,
        subdivisions,
        ..Default::default()
    };
    let net1 = solve(&p, &rule(ContactRule::ControlNet, 1));
    let net2 = solve(&p, &rule(ContactRule::ControlNet, 2));
    let gauss = solve(&p, &rule(ContactRule::Gauss, 1));
    let tol = ContactSettings::default().tolerance;
    for (name, s) in [("net 1", &net1), ("net 2", &net2), ("gauss", &gauss)] {
        let e = strain_energy(&p, &s.state);
        println!(
            "{name}: plate force {:.5} N, reaction on z = 0 {:.5} N, strain energy {e:.6e} J, surface penetration {:.2e} m",
            s.force, s.reaction, s.surface_penetration
        );
        // the reported force is the equilibrium's: the reaction of the opposite symmetry plane
        assert!(
            (s.force - s.reaction).abs() < 1e-6 * s.force,
            "{name}: {} against {}",
            s.force,
            s.reaction
        );
    }
    // energies follow the sets, up to the work of the force over the tolerance
    let slack = 2.0 * net1.force * tol;
    let (e1, e2, eg) = (
        strain_energy(&p, &net1.state),
        strain_energy(&p, &net2.state),
        strain_energy(&p, &gauss.state),
    );
    assert!(e2 <= e1 + slack, "net 2 {e2} above net 1 {e1}");
    assert!(eg <= e2 + slack, "gauss {eg} above net 2 {e2}");
    // the mechanism: no contact face of the control-net solution lies flat on the plate (the
    // faces touch along lines: some of their control points on the plate, the rest lifted)...
    let touching = faces_touching(&p, &net1.state);
    println!("net 1: faces touching (points, on the plate): {touching:?}");
    assert!(!touching.is_empty() && touching.iter().all(|(n, on)| on < n));
    // ...while the Gauss skin passes through the plate between its points by far more than the
    // tolerance (0.78 mm measured), and carries the larger force in spite of the lower energy
    assert!(gauss.surface_penetration > 100.0 * tol);
    assert!(gauss.force > net1.force);
}
