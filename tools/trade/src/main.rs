//! `mamma-trade`: measure the speed/accuracy trade of mamma and write docs/trade.md.
//!
//! A development tool, not a user command: it solves a set of configurations of the block and
//! the phantom scenes, each as a child `mamma run` of the release binary, and writes a markdown
//! report and an SVG plot. Build the binary first:
//!
//! ```sh
//! cargo build --release -p mamma-cli && cargo run --release -p mamma-trade -- --quick
//! ```

use clap::Parser;
use mamma_trade::{TradeOptions, trade};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Measure the speed/accuracy trade: solve a set of configurations of the block and the phantom
/// scenes (each as a child `mamma run`), write a markdown report and an SVG plot.
///
/// The full study (mesh levels up to --max-level, default 3) takes about 30-40 minutes on two
/// cores; --quick runs a small subset in under a minute. With --cache DIR every run is kept and
/// reused while its generated scene is unchanged. Errors are in metres (SI).
#[derive(Parser, Debug)]
#[command(name = "mamma-trade", version, about, long_about)]
struct Args {
    /// The report (markdown); the plot goes next to it as .svg unless --plot is given.
    #[arg(long, short, default_value = "docs/trade.md")]
    out: PathBuf,
    /// The plot (SVG).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Keep and reuse the runs here (default: a temporary directory, removed afterwards).
    #[arg(long)]
    cache: Option<PathBuf>,
    /// A small subset: a few block configurations and the phantom at level 1.
    #[arg(long)]
    quick: bool,
    /// Finest Hermite phantom level (the reference solution). Default 2: since stop 29 level 2
    /// (816 elements) is within 0.02 % of the independent plate forces, and level 3 has 2754.
    #[arg(long, default_value_t = 2)]
    max_level: usize,
    /// Targets of the accuracy-mode demonstration [m] (comma separated; e.g. 1e-3,2e-4).
    #[arg(long, value_delimiter = ',', default_values_t = [1e-3, 5e-4, 2e-4])]
    targets: Vec<f64>,
    /// Rerun every configuration even when the cache holds it.
    #[arg(long)]
    fresh: bool,
    /// The `mamma` binary (default: `mamma` next to this executable, i.e. target/release/mamma).
    #[arg(long)]
    mamma: Option<PathBuf>,
    /// Worker threads of every run (default: all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// No progress lines.
    #[arg(long, short)]
    quiet: bool,
}

fn main() -> ExitCode {
    let args = Args::parse();
    let exe = match args.mamma {
        Some(p) => p,
        None => match std::env::current_exe() {
            Ok(p) => p.with_file_name("mamma"),
            Err(e) => {
                eprintln!("mamma-trade: cannot locate the mamma binary: {e}; give --mamma");
                return ExitCode::FAILURE;
            }
        },
    };
    let interrupt = Arc::new(AtomicBool::new(false));
    let flag = interrupt.clone();
    let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    let opts = TradeOptions {
        plot: args.plot.unwrap_or_else(|| args.out.with_extension("svg")),
        out: args.out.clone(),
        cache: args.cache,
        quick: args.quick,
        max_level: args.max_level,
        targets: args.targets,
        fresh: args.fresh,
        exe,
        threads: args.threads,
        quiet: args.quiet,
        command: std::env::args().skip(1).collect::<Vec<_>>().join(" "),
        interrupt: Some(interrupt),
    };
    match trade(&opts) {
        Ok(t) => {
            println!(
                "mamma-trade: {} runs ({} from the cache) in {:.1} min; wrote {} and {}",
                t.runs,
                t.cached,
                t.wall_time_s / 60.0,
                args.out.display(),
                t.plot.display()
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("mamma-trade: {e}");
            ExitCode::FAILURE
        }
    }
}
