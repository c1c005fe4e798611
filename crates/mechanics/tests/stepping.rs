//! Load stepping: the extrapolating predictor, must-points and a looser tolerance of the
//! intermediate steps reach the solution of the default stepping; invalid stepping settings are
//! typed errors; the METIS ordering needs fewer flops than AMD on the level-3 phantom.
use mamma_hermite::{ElementKind, PhantomPart, PhantomSpec};
use mamma_mechanics::*;

use crate::common;

fn field_distance(a: &State, b: &State) -> f64 {
    common::field_distance(1, a, b)
}

fn solve(settings: SolverSettings) -> Solution {
    let p = common::gravity_phantom(1, 9.81, Incompressibility::Mixed, settings);
    Solver::new(&p, vec![]).unwrap().solve(&mut |_| {}).unwrap()
}

#[test]
fn extrapolating_predictor_reaches_the_linearised_predictor_solution() {
    let linearised = solve(SolverSettings::default());
    let extrapolated = solve(SolverSettings {
        predictor: Predictor::Extrapolate,
        ..Default::default()
    });
    let d = field_distance(&linearised.state, &extrapolated.state);
    println!(
        "linearised {} iterations, extrapolated {} iterations, field distance {d:.2e} m",
        linearised.report.newton_iterations, extrapolated.report.newton_iterations
    );
    assert!(d < 1e-8, "{d}");
}

#[test]
fn must_points_are_landed_on_and_returned() {
    let plain = solve(SolverSettings {
        load_steps: 1,
        ..Default::default()
    });
    let marked = solve(SolverSettings {
        load_steps: 1,
        must_points: vec![0.3, 0.7],
        ..Default::default()
    });
    let loads: Vec<f64> = marked.report.steps.iter().map(|s| s.load_factor).collect();
    assert!(loads.contains(&0.3) && loads.contains(&0.7), "{loads:?}");
    let at: Vec<f64> = marked.checkpoints.iter().map(|s| s.load_factor).collect();
    assert_eq!(at, vec![0.3, 0.7]);
    assert!(plain.checkpoints.is_empty());
    assert!(field_distance(&plain.state, &marked.state) < 1e-8);
    // the largest step is reported for the next solve's `initial_step`
    assert!((marked.report.largest_step - 0.4).abs() < 1e-12);
}

/// The largest residual of the last iteration of each accepted step, over the force scale.
fn last_residuals(s: &Solution) -> Vec<f64> {
    s.report
        .steps
        .iter()
        .map(|st| {
            s.report
                .iterations
                .iter()
                .rfind(|it| it.step == st.step && it.load_factor == st.load_factor)
                .map_or(f64::NAN, |it| it.residual_displacement)
        })
        .collect()
}

/// `step_tolerance` loosens the steps before the final load only: fewer Newton iterations, the
/// final load (and a must-point) converged to `tolerance`, the same answer.
#[test]
fn a_loose_step_tolerance_reaches_the_same_final_state_in_fewer_iterations() {
    let tight = solve(SolverSettings {
        load_steps: 4,
        must_points: vec![0.5],
        ..Default::default()
    });
    let loose = solve(SolverSettings {
        load_steps: 4,
        must_points: vec![0.5],
        step_tolerance: Some(1e-4),
        ..Default::default()
    });
    let (a, b) = (&tight.report, &loose.report);
    println!(
        "tight {} iterations {:?}, loose {} iterations {:?}",
        a.newton_iterations,
        last_residuals(&tight),
        b.newton_iterations,
        last_residuals(&loose)
    );
    assert!(b.newton_iterations < a.newton_iterations);
    let d = field_distance(&tight.state, &loose.state);
    assert!(d < 1e-10, "final states {d:.2e} m apart");
    let d = field_distance(&tight.checkpoints[0], &loose.checkpoints[0]);
    assert!(d < 1e-10, "must-point states {d:.2e} m apart");
    // the final and the must-point residuals meet `tolerance`, some other step only the looser one
    let r = last_residuals(&loose);
    let tight_r = last_residuals(&tight);
    let full = *tight_r.iter().fold(&0.0, |m, r| if r > m { r } else { m });
    for (st, r) in b.steps.iter().zip(&r) {
        if st.load_factor == 1.0 || st.load_factor == 0.5 {
            assert!(*r <= full * 10.0, "step at {}: {r:.2e}", st.load_factor);
        }
    }
    assert!(r.iter().any(|r| *r > 10.0 * full), "{r:?}");
}

/// A contribution that adds nothing but declares history between steps (as frictional
/// contact does); with `fail_at`, its augmentation fails the first attempt at the step of that
/// number (counted by `begin_step`), as a frictional step that does not converge from the last
/// converged state.
#[derive(Default)]
struct History {
    fail_at: Option<usize>,
    begun: usize,
}
impl Contribution for History {
    fn name(&self) -> String {
        "history".into()
    }
    fn assemble(
        &self,
        _ctx: &ContributionContext<'_>,
        _sink: &mut ElementSink,
    ) -> Result<f64, MechanicsError> {
        Ok(0.0)
    }
    fn begin_step(&mut self, _ctx: &ContributionContext<'_>) -> Result<(), MechanicsError> {
        self.begun += 1;
        Ok(())
    }
    fn augment(&mut self, ctx: &ContributionContext<'_>) -> Result<bool, MechanicsError> {
        if self.fail_at == Some(self.begun) {
            return Err(MechanicsError::Diverged {
                load_factor: ctx.load_factor,
                iterations: 0,
                reason: "the test's failing attempt".into(),
            });
        }
        Ok(false)
    }
    fn path_dependent(&self) -> bool {
        true
    }
}

/// A contribution with history between steps (as frictional contact) keeps `tolerance` at
/// every step, whatever `step_tolerance` says.
#[test]
fn a_path_dependent_contribution_keeps_the_full_tolerance_at_every_step() {
    let settings = SolverSettings {
        step_tolerance: Some(1e-4),
        must_points: vec![0.5],
        ..Default::default()
    };
    let p = common::gravity_phantom(1, 9.81, Incompressibility::Mixed, settings);
    let tol = p.settings.tolerance;
    let plain = Solver::new(&p, vec![]).unwrap();
    assert_eq!(plain.step_tolerance(0.25), 1e-4);
    assert_eq!(plain.step_tolerance(0.5), tol);
    assert_eq!(plain.step_tolerance(1.0), tol);
    let with_history = Solver::new(&p, vec![Box::<History>::default()]).unwrap();
    assert_eq!(with_history.step_tolerance(0.25), tol);
}

/// The extrapolating predictor is skipped under a path-dependent contribution (frictional
/// contact: docs/contact.md, "No extrapolating predictor under friction"): every step then
/// starts from the last converged state, iteration for iteration the linearised predictor's
/// solve, while without history the extrapolation changes the iterates.
#[test]
fn a_path_dependent_contribution_starts_every_step_from_the_last_converged_state() {
    let residuals = |predictor, history: bool| {
        let settings = SolverSettings {
            predictor,
            ..Default::default()
        };
        let p = common::gravity_phantom(1, 9.81, Incompressibility::Mixed, settings);
        let contributions: Vec<Box<dyn Contribution>> = if history {
            vec![Box::<History>::default()]
        } else {
            vec![]
        };
        let sol = Solver::new(&p, contributions)
            .unwrap()
            .solve(&mut |_| {})
            .unwrap();
        let r = sol.report.iterations.iter();
        r.map(|i| i.residual_displacement).collect::<Vec<f64>>()
    };
    let linearised = residuals(Predictor::Linearised, false);
    assert_ne!(residuals(Predictor::Extrapolate, false), linearised);
    assert_eq!(residuals(Predictor::Linearised, true), linearised);
    assert_eq!(residuals(Predictor::Extrapolate, true), linearised);
}

/// Under a path-dependent contribution, a step that fails from the last converged state is
/// retried once at the same size from the extrapolation (its iterates are those of the
/// extrapolated step without history), and halved only when the predictor is the linearised
/// one (docs/contact.md, "A failed frictional step retries from the extrapolation").
#[test]
fn a_failed_path_dependent_step_retries_from_the_extrapolation_before_halving() {
    let run = |predictor, contribution: Option<History>| {
        let settings = SolverSettings {
            predictor,
            ..Default::default()
        };
        let p = common::gravity_phantom(1, 9.81, Incompressibility::Mixed, settings);
        let contributions: Vec<Box<dyn Contribution>> = match contribution {
            Some(c) => vec![Box::new(c)],
            None => vec![],
        };
        let mut started = Vec::new();
        let sol = Solver::new(&p, contributions)
            .unwrap()
            .solve(&mut |event| {
                if let SolverEvent::StepStarted { load_factor, .. } = event {
                    started.push(*load_factor);
                }
            })
            .unwrap();
        (sol, started)
    };
    let fails = || {
        Some(History {
            fail_at: Some(2),
            begun: 0,
        })
    };
    let (plain, plain_started) = run(Predictor::Extrapolate, None);
    let (retried, started) = run(Predictor::Extrapolate, fails());
    assert!(plain_started.len() >= 2, "{plain_started:?}");
    assert_eq!(
        started[1], started[2],
        "retried at the same size: {started:?}"
    );
    assert_eq!(started[2], plain_started[1]);
    assert_eq!(retried.report.cutbacks, 1);
    // the retried attempt is the extrapolated solve's second step, iteration for iteration (the
    // later steps start from the last converged state again)
    let step_2 = |s: &Solution| {
        let r = s.report.iterations.iter().filter(|i| i.step == 2);
        r.map(|i| i.residual_displacement).collect::<Vec<f64>>()
    };
    let retried_tail = step_2(&retried);
    let plain_tail = step_2(&plain);
    assert!(retried_tail.len() > plain_tail.len());
    assert_eq!(
        retried_tail[retried_tail.len() - plain_tail.len()..],
        plain_tail[..]
    );
    let (_, halved) = run(Predictor::Linearised, fails());
    assert!(halved[2] < halved[1], "halved: {halved:?}");
}

/// Which accepted steps the fold check applies to: none with `Off`, the loosely converged ones
/// with the default `LooseSteps` (so a scene without `step_tolerance` is not checked), all with
/// `EveryStep`. (Its effect is pinned on the 60 % CC compression, `mamma-workflow`
/// `tests/fold_warning.rs`.)
#[test]
fn the_fold_check_applies_to_the_steps_its_setting_names() {
    let solver_with = |step_tolerance, fold_check| {
        let settings = SolverSettings {
            step_tolerance,
            fold_check,
            must_points: vec![0.5],
            ..Default::default()
        };
        common::gravity_phantom(1, 9.81, Incompressibility::Mixed, settings)
    };
    let checked = |p: &Problem| {
        let s = Solver::new(p, vec![]).unwrap();
        [0.25, 0.5, 1.0].map(|lambda| s.checks_fold(lambda))
    };
    assert_eq!(SolverSettings::default().fold_check, FoldCheck::LooseSteps);
    let loose = solver_with(Some(1e-4), FoldCheck::LooseSteps);
    assert_eq!(checked(&loose), [true, false, false]);
    let tight = solver_with(None, FoldCheck::LooseSteps);
    assert_eq!(checked(&tight), [false, false, false]);
    let every = solver_with(None, FoldCheck::EveryStep);
    assert_eq!(checked(&every), [true, true, true]);
    let off = solver_with(Some(1e-4), FoldCheck::Off);
    assert_eq!(checked(&off), [false, false, false]);
}

#[test]
fn invalid_stepping_settings_are_typed_errors() {
    for (settings, field) in [
        (
            SolverSettings {
                initial_step: Some(0.0),
                ..Default::default()
            },
            "initial_step",
        ),
        (
            SolverSettings {
                must_points: vec![0.5, 1.5],
                ..Default::default()
            },
            "must_points",
        ),
        (
            SolverSettings {
                step_tolerance: Some(1.0),
                ..Default::default()
            },
            "step_tolerance",
        ),
    ] {
        let mesh = PhantomSpec::level(PhantomPart::Quarter, 1)
            .build(ElementKind::Hermite)
            .unwrap();
        let err = Problem::new(
            mesh,
            Box::new(mamma_material::NeoHookean::new(426.0).unwrap()),
            Incompressibility::Mixed,
            vec![],
            None,
            vec![],
            settings,
        )
        .unwrap_err();
        match err {
            MechanicsError::InvalidField {
                field: ProblemField::Solver(name),
                ..
            } => assert_eq!(name, field),
            other => panic!("{field}: {other:?}"),
        }
    }
}

/// Nested dissection needs asymptotically fewer flops than minimum degree on 3D meshes
/// (George 1973; the separator of an `n^3` grid is `n^2`); at level 3 (988 nodes) the METIS
/// ordering must already beat AMD clearly (measured 0.53x, docs/performance.md).
#[test]
fn multilevel_nested_dissection_beats_amd_at_level_3() {
    let p = common::gravity_phantom(3, 9.81, Incompressibility::Mixed, SolverSettings::default());
    let a = assembly::Assembler::new(&p).unwrap();
    let flops = |o: Ordering| {
        let ord = solver::node_block_ordering_with(&p, &a.layout, o).unwrap();
        linsolve::symbolic_statistics(&a.matrix, &ord)
            .unwrap()
            .flops
    };
    let (amd, metis) = (
        flops(Ordering::Amd),
        flops(Ordering::MultilevelNestedDissection),
    );
    println!(
        "level 3: AMD {:.1} GFLOP, METIS nested dissection {:.1} GFLOP",
        amd * 1e-9,
        metis * 1e-9
    );
    assert!(metis < 0.75 * amd, "{metis} vs {amd}");
}
