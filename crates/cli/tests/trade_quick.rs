//! `mamma-trade --quick` (the development tool in tools/trade, driven through its library): the
//! small subset of the trade study runs as child processes of this crate's `mamma` binary and
//! writes the report's tables and the plot; a second run reads every configuration from the
//! cache and keeps the hand-written notes of the report. (The test lives here because only this
//! crate's tests know where cargo built `mamma`.)

use mamma_trade::{TradeOptions, TradeSummary, trade as run_trade};
use std::path::PathBuf;

fn scratch() -> PathBuf {
    let d = std::env::temp_dir().join(format!("mamma-trade-quick-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const COMMAND: &str = "--quiet --quick";

fn trade(dir: &std::path::Path) -> TradeSummary {
    let out = dir.join("report/trade.md");
    run_trade(&TradeOptions {
        plot: out.with_extension("svg"),
        out,
        cache: Some(dir.join("cache")),
        quick: true,
        max_level: 3,
        targets: vec![1e-3, 5e-4, 2e-4],
        fresh: false,
        exe: PathBuf::from(env!("CARGO_BIN_EXE_mamma")),
        threads: 0,
        quiet: true,
        command: COMMAND.into(),
        interrupt: None,
    })
    .unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn quick_trade_writes_the_tables_and_the_plot() {
    let dir = scratch();
    let t0 = std::time::Instant::now();
    let t = trade(&dir);
    let first = t0.elapsed().as_secs_f64();
    assert_eq!(t.cached, 0, "{t:?}");
    let runs = t.runs;
    assert!(runs >= 10, "{t:?}");
    let md = std::fs::read_to_string(dir.join("report/trade.md")).unwrap();
    for heading in [
        "# Speed against accuracy",
        "## Block (analytic)",
        "## phantom-ml",
        "## phantom-cc",
        "## Pareto fronts",
        "## Plot",
        "cargo run --release -p mamma-trade -- --quiet --quick",
        "**Machine:**",
        "**Load average**",
    ] {
        assert!(md.contains(heading), "missing `{heading}` in\n{md}");
    }
    // the block rows: the baseline reaches the exact force to the contact tolerance
    let base = md
        .lines()
        .find(|l| l.starts_with("| Hermite 1x1x1"))
        .unwrap_or_else(|| panic!("no block baseline row in\n{md}"));
    let cols: Vec<&str> = base.split('|').map(|c| c.trim()).collect();
    let force: f64 = cols[9].parse().unwrap();
    assert!((force - 31.6535).abs() < 1e-3, "{base}");
    let rel: f64 = cols[10].parse().unwrap();
    assert!(rel < 1e-6, "{base}");
    // every phantom table has its runs with dofs, iterations, times and memory
    let rows: Vec<&str> = md
        .lines()
        .filter(|l| l.starts_with("| trilinear L") || l.starts_with("| Hermite L1"))
        .collect();
    assert!(rows.len() >= 6, "{rows:?}");
    for r in &rows {
        let c: Vec<&str> = r.split('|').map(|c| c.trim()).collect();
        assert!(c[3].parse::<usize>().unwrap() > 0, "dofs in {r}");
        assert!(c[4].parse::<usize>().unwrap() > 0, "iterations in {r}");
        assert!(c[6].parse::<f64>().unwrap() > 0.0, "wall time in {r}");
        assert!(c[8].parse::<f64>().unwrap() > 0.0, "peak memory in {r}");
    }
    assert!(
        !md.contains("NOT CONVERGED") && !md.contains("**failed**"),
        "{md}"
    );
    assert!(md.contains("Accuracy-targeted mode on the block"), "{md}");
    // the plot
    let svg = std::fs::read_to_string(dir.join("report/trade.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert!(svg.matches("<circle").count() >= 3, "phantom-ml markers");
    // how quick the quick subset is: printed, not asserted (the project measures speed with
    // benches and timings, never with timing assertions; this one failed at 187 s on the shared
    // machine while two clean builds ran)
    println!("quick trade study: {first:.1} s");

    // notes after the marker survive a regeneration, which reads every run from the cache
    let notes = "\nA hand-written note.\n";
    std::fs::write(dir.join("report/trade.md"), format!("{md}{notes}")).unwrap();
    let t = trade(&dir);
    assert_eq!((t.runs, t.cached), (runs, runs), "{t:?}");
    let md2 = std::fs::read_to_string(dir.join("report/trade.md")).unwrap();
    assert!(md2.ends_with(notes), "{md2}");
    let _ = std::fs::remove_dir_all(&dir);
}
