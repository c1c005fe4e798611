//! The demo stage by stage, without writing anything: solve the CC and ML compressions, render
//! both mammograms with a 5 mm tumour, localise it, track it into the prone state.
//! `cargo run --release -p mamma-workflow --example demo_stages`
use mamma_scene::Preset;
use mamma_tracking::{Configuration, InverseMap};
use mamma_workflow::Silent;
use mamma_workflow::demo::{
    DEFAULT_PIXEL, PHANTOM_SEMI_AXES, localise_views, render_view, solve_state, track_forward,
};
use mamma_workflow::imaging::tumour;
use mamma_workflow::track::mirrored;
use nalgebra::Vector3;

fn main() -> Result<(), mamma_workflow::WorkflowError> {
    let truth = [0.012, 0.060, 0.025];
    let [cc, ml, mut prone] = [Preset::PhantomCc, Preset::PhantomMl, Preset::PhantomProne]
        .map(|p| solve_state(p, PHANTOM_SEMI_AXES, 1, &Silent))
        .map(|r| r.expect("the phantom solves"));
    let mesh = &cc.prepared.problem.mesh;
    let reference = mirrored(Configuration::reference(mesh))?;
    let map = InverseMap::new(reference.clone())?;
    let inclusion = [tumour(Vector3::from(truth), 0.005)];
    let views = [
        render_view(&cc, &map, &inclusion, DEFAULT_PIXEL)?,
        render_view(&ml, &map, &inclusion, DEFAULT_PIXEL)?,
    ];
    let located = localise_views(&views, &reference, Vector3::from(truth), 0.005)?;
    let l = &located.localisation;
    println!(
        "located at {:?} m, error {:.3} mm",
        l.estimate,
        l.error * 1e3
    );
    track_forward(std::slice::from_mut(&mut prone), truth, l.estimate)?;
    for p in &prone.summary.points {
        println!("prone: {} -> {:?} m", p.name, p.deformed);
    }
    Ok(())
}
