//! Times the steps of one search variant, apart from its set-up: for the
//! scaling table of docs/performance.md (`scripts/scaling.py`), where a
//! large map's set-up varies by more than a small team's whole run.
//!
//! `cargo run --release -p coop-core --example step_time -- SCENARIO VARIANT STEPS`
//! prints `setup_s ms_per_step` (wall time; a measurement, not a test).
//! One thread unless `COOP_THREADS` says otherwise.

use std::process::ExitCode;

use coop_core::map::{Grid, LearningMap, MapKind, RbfMap};
use coop_core::search::{SearchOptions, Setup};
use coop_core::Scenario;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [path, variant, steps] = &args[..] else {
        eprintln!("usage: step_time SCENARIO VARIANT STEPS");
        return ExitCode::from(2);
    };
    let Ok(steps) = steps.parse::<u64>() else {
        eprintln!("error: STEPS must be a whole number");
        return ExitCode::from(2);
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
            eprintln!("error: {path} is a swarm scenario");
            return ExitCode::from(2);
        }
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    if !o.variants.contains_key(variant.as_str()) {
        eprintln!("error: {path} has no variant `{variant}`");
        return ExitCode::from(2);
    }
    // On a pool of its own and monomorphic on the map kind, as `coop run`
    // runs a variant (called from outside a pool, each parallel step would
    // hand its work to the pool's threads and wait).
    let threads = std::env::var("COOP_THREADS")
        .ok()
        .and_then(|t| t.parse().ok())
        .unwrap_or(1);
    let pool = match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let (setup, per_step) = pool.install(|| match o.map.kind {
        MapKind::Grid => time::<Grid>(&o, variant, steps),
        MapKind::Rbf => time::<RbfMap>(&o, variant, steps),
    });
    println!("{setup:.3} {:.4}", per_step * 1e3);
    ExitCode::SUCCESS
}

/// Set-up seconds, and seconds per step over `steps` steps.
fn time<M: LearningMap>(o: &SearchOptions, variant: &str, steps: u64) -> (f64, f64) {
    let t = std::time::Instant::now();
    let mut sim = Setup::<M>::new(o, variant, o.seed).build();
    let setup = t.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    for _ in 0..steps {
        sim.step();
    }
    (setup, t.elapsed().as_secs_f64() / steps.max(1) as f64)
}
