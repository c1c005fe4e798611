//! `parallel_factorization`: how a scene spells it, and what `auto` chooses. Below
//! [`PARALLEL_FACTOR_FLOPS`] (the level-1 phantom, 1.9 GFLOP) `auto` factorises sequentially, so
//! 1 and 2 threads give the same solution bit for bit; `true` factorises on both threads, whose
//! answer then differs only in the last bits.
use mamma_mechanics::*;

use crate::common;

/// The `[solver]` table of a scene with only this key.
fn parsed(value: &str) -> Result<SolverSettings, toml::de::Error> {
    toml::from_str(&format!("parallel_factorization = {value}"))
}

#[test]
fn parallel_factorization_reads_true_false_and_auto_and_defaults_to_auto() {
    assert_eq!(
        parsed("true").unwrap().parallel_factorization,
        FactorParallelism::On
    );
    assert_eq!(
        parsed("false").unwrap().parallel_factorization,
        FactorParallelism::Off
    );
    assert_eq!(
        parsed("\"auto\"").unwrap().parallel_factorization,
        FactorParallelism::Auto
    );
    assert_eq!(
        SolverSettings::default().parallel_factorization,
        FactorParallelism::Auto
    );
    assert!(parsed("\"always\"").is_err());
    assert!(parsed("1").is_err());
    // and it writes back as it was read
    for value in ["true", "false", "\"auto\""] {
        let s = parsed(value).unwrap();
        let back: SolverSettings = toml::from_str(&toml::to_string(&s).unwrap()).unwrap();
        assert_eq!(back, s, "{value}");
    }
}

#[test]
fn auto_parallelises_from_the_flop_threshold_up() {
    let auto = FactorParallelism::Auto;
    assert!(!auto.parallel_for(0.999 * PARALLEL_FACTOR_FLOPS));
    assert!(auto.parallel_for(PARALLEL_FACTOR_FLOPS));
    assert!(FactorParallelism::On.parallel_for(0.0));
    assert!(!FactorParallelism::Off.parallel_for(f64::INFINITY));
}

/// The level-1 gravity phantom solved with `threads` and `parallel`: the solution's bits and the
/// factorisation's thread count.
fn gravity_solve(threads: usize, parallel: FactorParallelism) -> (Vec<u64>, usize, f64) {
    let p = common::gravity_phantom(
        1,
        -9.81,
        Incompressibility::Mixed,
        SolverSettings {
            threads,
            parallel_factorization: parallel,
            ..Default::default()
        },
    );
    let sol = Solver::new(&p, vec![]).unwrap().solve(&mut |_| {}).unwrap();
    let bits = sol
        .state
        .displacement
        .iter()
        .flat_map(|u| u.iter().map(|v| v.to_bits()).collect::<Vec<_>>())
        .chain(sol.state.pressure.iter().map(|p| p.to_bits()))
        .collect();
    (
        bits,
        sol.report.stages.factor_threads,
        sol.report.stages.factor_flops,
    )
}

#[test]
fn auto_factorises_the_level_1_phantom_sequentially_so_two_threads_repeat_one_bit_for_bit() {
    let (one, threads_one, flops) = gravity_solve(1, FactorParallelism::Auto);
    let (two, threads_two, _) = gravity_solve(2, FactorParallelism::Auto);
    println!("level 1: {:.2} GFLOP per factorisation", flops * 1e-9);
    assert!(flops < PARALLEL_FACTOR_FLOPS);
    assert_eq!((threads_one, threads_two), (1, 1));
    assert!(one == two, "1 and 2 threads differ under auto at level 1");
    let (forced, threads_forced, _) = gravity_solve(2, FactorParallelism::On);
    assert_eq!(threads_forced, 2);
    let differing = one.iter().zip(&forced).filter(|(a, b)| a != b).count();
    println!(
        "parallel_factorization = true on 2 threads: {differing} of {} values differ in their bits",
        one.len()
    );
}
