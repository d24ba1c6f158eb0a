//! Runs one variant of a search scenario, without a log, for a profiler.
//!
//! `cargo run --release -p coop-core --example profile_variant -- [SCENARIO] [VARIANT] [RUNS]`
//! (defaults: scenarios/high_uncertainty_5.toml, cooperative, 1). Under
//! `valgrind --tool=cachegrind` or `perf record` it gives the instruction
//! counts and time shares of docs/performance.md; it prints the wall time
//! per run, which is not a benchmark (use `cargo bench` for timings).

use std::process::ExitCode;

use coop_core::{Control, Scenario};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args
        .first()
        .map_or("scenarios/high_uncertainty_5.toml", String::as_str);
    let variant = args.get(1).map_or("cooperative", String::as_str);
    let runs: u32 = match args.get(2).map(|r| r.parse()) {
        None => 1,
        Some(Ok(r)) if r > 0 => r,
        Some(_) => {
            eprintln!("error: RUNS must be a positive integer");
            return ExitCode::from(2);
        }
    };
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: cannot read {path}: {e}");
            return ExitCode::from(2);
        }
    };
    let o = match Scenario::load(&text, &[]) {
        Ok(Scenario::Search(o)) => o,
        Ok(Scenario::Swarm(_)) => {
            eprintln!("error: {path} is a swarm scenario; this profiles search variants");
            return ExitCode::from(2);
        }
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    if !o.variants.contains_key(variant) {
        let known: Vec<&str> = o.variants.keys().map(String::as_str).collect();
        eprintln!(
            "error: {path} has no variant `{variant}`; it has {}",
            known.join(", ")
        );
        return ExitCode::from(2);
    }
    let (seed, steps) = (o.seed, o.steps);
    let start = std::time::Instant::now();
    for _ in 0..runs {
        if let Err(e) =
            coop_core::run::search::run_variant(&o, variant, seed, steps, &Control::quiet(false))
        {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    }
    let ms = start.elapsed().as_secs_f64() * 1e3 / f64::from(runs);
    println!("{path} {variant}: {runs} run(s), {ms:.2} ms per run");
    ExitCode::SUCCESS
}
