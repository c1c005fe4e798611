//! Run a scene file from Rust: `cargo run --release -p mamma-workflow --example run_scene --
//! examples/scenes/block.toml out/block`.
use mamma_workflow::{RunOptions, Silent, run_scene};

fn main() -> Result<(), mamma_workflow::WorkflowError> {
    let mut args = std::env::args().skip(1);
    let scene = args.next().unwrap_or("examples/scenes/block.toml".into());
    let out = args.next().unwrap_or("out/block".into());
    let opts = RunOptions {
        force: true,
        ..RunOptions::new(out)
    };
    let s = run_scene(scene.as_ref(), &opts, &Silent)?.summary;
    println!(
        "{}: {} load steps, {} Newton iterations",
        scene, s.load_steps, s.newton_iterations
    );
    for p in &s.plates {
        println!("plate {}: {:.6} N", p.name, p.normal_force);
    }
    Ok(())
}
