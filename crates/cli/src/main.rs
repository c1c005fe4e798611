//! `mamma`: the command-line interface of the mamma breast-biomechanics toolkit.
//!
//! A thin layer that composes the library crates. Each subcommand documents itself (`--help`).

use clap::{Parser, Subcommand};
use mamma_hermite::{ElementKind, PhantomPart, PhantomSpec, VolumeQuadrature};
use std::process::ExitCode;

/// Breast biomechanics: mammographic compression and tumour tracking with tricubic Hermite
/// finite elasticity.
#[derive(Parser, Debug)]
#[command(name = "mamma", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run the demonstration on the built-in phantom (80 x 120 x 160 mm half-ellipsoid).
    ///
    /// Today this meshes the phantom at four levels and reports volume error, skin accuracy and
    /// element quality; compression, mammograms and localisation join as their layers land.
    Demo,
}

fn demo() -> Result<(), String> {
    let q = VolumeQuadrature::gauss(5).map_err(|e| e.to_string())?;
    println!("mamma demo: the built-in phantom (quarter model, tricubic Hermite)");
    println!("level  elements   dofs  volume error  min det J    min scaled J");
    for level in 1..=4 {
        let spec = PhantomSpec::level(PhantomPart::Quarter, level);
        let mesh = spec
            .build(ElementKind::Hermite)
            .map_err(|e| e.to_string())?;
        let v = mesh.volume(&q);
        let exact = spec.exact_volume();
        let r = mesh.check_orientation(&q).map_err(|e| e.to_string())?;
        println!(
            "{level:5} {:9} {:6}  {:+.3e}   {:.3e}   {:.3}",
            mesh.n_elements(),
            mesh.n_dofs(),
            (v - exact) / exact,
            r.min_det,
            r.min_scaled
        );
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let r = match cli.command {
        Command::Demo => demo(),
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("mamma: {e}");
            ExitCode::FAILURE
        }
    }
}
