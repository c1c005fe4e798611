//! The output files of a solved state: `summary.json`, `state.json` and the VTU files with the
//! state's fields sampled on the linear sub-cells of every element.

use crate::error::WorkflowError;
use crate::summary::Summary;
use mamma_hermite::LocalFace;
use mamma_io::vtu::{SampledMesh, sample_mesh, write_pvd, write_vtu};
use mamma_io::{SavedState, write_json_atomic};
use mamma_mechanics::{Contribution, ContributionContext, DofLayout, State};
use mamma_scene::{Prepared, Scene};
use std::path::Path;

/// Distance in reference coordinates within which a sample point lies on an element face.
const ON_FACE: f64 = 1e-12;

/// The point fields of a sampled state (one entry, or 3 or 9, per sample point).
struct PointFields {
    displacement: Vec<f64>,
    j: Vec<f64>,
    cauchy: Vec<f64>,
    pressure: Vec<f64>,
}

/// Displacement \[m\], `J`, Cauchy stress \[Pa\] (row-major) and pressure \[Pa\] at the sample
/// points `(element, xi)`; where a point cannot be evaluated (an inverted element of a failed
/// state) the displacement is kept and the rest is `NaN`.
fn point_fields(prepared: &Prepared, state: &State, sources: &[(usize, [f64; 3])]) -> PointFields {
    let problem = &prepared.problem;
    let n = sources.len();
    let mut f = PointFields {
        displacement: Vec::with_capacity(3 * n),
        j: Vec::with_capacity(n),
        cauchy: Vec::with_capacity(9 * n),
        pressure: Vec::with_capacity(n),
    };
    for &(e, xi) in sources {
        match state.evaluate(problem, e, xi) {
            Ok(pv) => {
                let u = pv.deformed - pv.reference;
                f.displacement.extend_from_slice(&[u.x, u.y, u.z]);
                f.j.push(pv.j);
                for i in 0..3 {
                    for j in 0..3 {
                        f.cauchy.push(pv.cauchy[(i, j)]);
                    }
                }
                f.pressure.push(pv.pressure);
            }
            Err(_) => {
                let u = state.deformed_point(problem, e, xi) - problem.mesh.point(e, xi);
                f.displacement.extend_from_slice(&[u.x, u.y, u.z]);
                f.j.push(f64::NAN);
                f.cauchy.extend_from_slice(&[f64::NAN; 9]);
                f.pressure.push(f64::NAN);
            }
        }
    }
    f
}

/// The contact pressure \[Pa\] of the contributions' contact sets at the sample points on element
/// faces (0 elsewhere; the largest where a point lies on several faces).
fn contact_pressure(
    prepared: &Prepared,
    state: &State,
    contributions: &[Box<dyn Contribution>],
    sources: &[(usize, [f64; 3])],
) -> Result<Vec<f64>, WorkflowError> {
    let problem = &prepared.problem;
    let mut contact = vec![0.0f64; sources.len()];
    let layout = DofLayout::new(problem)?;
    let x = state.geometry(problem);
    let ctx = ContributionContext {
        problem,
        layout: &layout,
        displacement: &state.displacement,
        geometry: &x,
        load_factor: state.load_factor,
        tangent: false,
    };
    for c in contributions {
        for (i, &(e, xi)) in sources.iter().enumerate() {
            for face in LocalFace::ALL {
                if (xi[face.axis] - face.side as f64).abs() < ON_FACE {
                    let [b, cc] = face.tangent_axes();
                    if let Some(p) = c.surface_pressure(&ctx, e, face, [xi[b], xi[cc]]) {
                        contact[i] = contact[i].max(p);
                    }
                }
            }
        }
    }
    Ok(contact)
}

/// Sample a solved state into a VTU grid (`n` sub-cells per element edge) with its fields:
/// `displacement`, `J`, `cauchy_stress`, `pressure`, `contact_pressure`; with tissue regions the
/// cell arrays `tissue` and `element_tissue` ([`mamma_io::regions`]).
pub fn state_grid(
    prepared: &Prepared,
    state: &State,
    contributions: &[Box<dyn Contribution>],
    n: usize,
) -> Result<SampledMesh, WorkflowError> {
    sampled_grid(prepared, state, Some(contributions), n)
}

/// [`state_grid`], with the `contact_pressure` array only when the contributions that hold the
/// state's contact tractions are given.
fn sampled_grid(
    prepared: &Prepared,
    state: &State,
    contributions: Option<&[Box<dyn Contribution>]>,
    n: usize,
) -> Result<SampledMesh, WorkflowError> {
    let x = state.geometry(&prepared.problem);
    let (mut grid, sources) = sample_mesh(&prepared.problem.mesh, &x, n)?;
    let f = point_fields(prepared, state, &sources);
    grid.add_point_data("displacement", 3, f.displacement)?;
    grid.add_point_data("J", 1, f.j)?;
    grid.add_point_data("cauchy_stress", 9, f.cauchy)?;
    grid.add_point_data("pressure", 1, f.pressure)?;
    if let Some(contributions) = contributions {
        let contact = contact_pressure(prepared, state, contributions, &sources)?;
        grid.add_point_data("contact_pressure", 1, contact)?;
    }
    mamma_io::regions::add_tissue_data(&mut grid, &prepared.problem, n)?;
    Ok(grid)
}

/// A solved state with what its output needs besides the scene.
pub struct SolvedState<'a> {
    /// The solution (or the last converged state of a failed solve).
    pub state: &'a State,
    /// The solver's contributions, holding the contact state of `state`.
    pub contributions: &'a [Box<dyn Contribution>],
    /// The converged states at the scene's `must_points`, in load order.
    pub checkpoints: &'a [State],
}

/// File name of the VTU file of the `k`-th must point (from 1) of a solve.
pub fn checkpoint_vtu_name(k: usize) -> String {
    format!("step_{k:03}.vtu")
}

/// Write `summary.json`, `state.json` (with `scene`) and, when the scene asks for them, the VTU
/// files of a solved state into `dir`: `result.vtu`, `reference.vtu` (the undeformed body), one
/// `step_NNN.vtu` per must point of `[solver] must_points` ([`checkpoint_vtu_name`]; without
/// `contact_pressure`: the plates' multipliers of earlier load steps are not kept) and
/// `result.pvd`, the series of them all with the load factor as time.
pub fn write_result(
    dir: &Path,
    prepared: &Prepared,
    scene: &Scene,
    solved: &SolvedState<'_>,
    summary: &Summary,
) -> Result<(), WorkflowError> {
    let state = solved.state;
    write_json_atomic(&dir.join("summary.json"), summary)?;
    SavedState {
        scene: scene.clone(),
        state: state.clone(),
    }
    .save(&dir.join("state.json"))?;
    let output = &prepared.scene.output;
    if output.vtu {
        let n = output.vtu_subdivisions;
        let undeformed = State::zero(&prepared.problem, state.pressure.len());
        let grid0 = sampled_grid(prepared, &undeformed, Some(&[]), n)?;
        write_vtu(dir.join("reference.vtu"), &grid0)?;
        let mut series = vec![(0.0, "reference.vtu".to_string())];
        let earlier = solved.checkpoints.iter();
        for (k, checkpoint) in earlier
            .filter(|c| c.load_factor < state.load_factor)
            .enumerate()
        {
            let name = checkpoint_vtu_name(k + 1);
            let grid = sampled_grid(prepared, checkpoint, None, n)?;
            write_vtu(dir.join(&name), &grid)?;
            series.push((checkpoint.load_factor, name));
        }
        let grid = state_grid(prepared, state, solved.contributions, n)?;
        write_vtu(dir.join("result.vtu"), &grid)?;
        series.push((state.load_factor, "result.vtu".to_string()));
        write_pvd(dir.join("result.pvd"), &series)?;
    }
    Ok(())
}
