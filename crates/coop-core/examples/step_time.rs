//! Times the steps of one search variant, apart from its set-up: for the
//! scaling table of docs/performance.md (`scripts/scaling.py`), where a
//! large map's set-up varies by more than a small team's whole run.
//!
//! `cargo run --release -p coop-core --example step_time -- SCENARIO VARIANT STEPS`
//! prints `setup_s ms_per_step` (wall time; a measurement, not a test).
//! Vehicle decisions use rayon's global pool: `RAYON_NUM_THREADS=1` for one
//! thread.

use std::process::ExitCode;

use coop_core::search::SearchSim;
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
    let t = std::time::Instant::now();
    let mut sim = SearchSim::new(&o, variant, o.seed);
    let setup = t.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    for _ in 0..steps {
        sim.step();
    }
    let per_step = t.elapsed().as_secs_f64() / steps.max(1) as f64;
    println!("{setup:.3} {:.4}", per_step * 1e3);
    ExitCode::SUCCESS
}
