//! Vehicle-steps per second of a learning-environment batch: `envs` copies
//! of a search scenario's `cooperative` variant with random feasible
//! actions (those of the `env` bench), observations included, the best of
//! `reps` timed runs of `steps` batch steps each (the machine's noise only
//! ever slows a run). A measurement for docs/performance.md, not a test.
//!
//! `cargo run --release -p coop-benches --example env_rate -- SCENARIO ENVS THREADS [STEPS REPS PATCH OBSERVE]`
//! (OBSERVE: `all`, the default, or `lean`: map, pose and others)

use std::process::ExitCode;

use coop_core::run::env::{Buffers, Observe, VecEnv};
use coop_core::Scenario;

mod env_common;
use env_common::{batch, random_actions};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 3 {
        eprintln!("usage: env_rate SCENARIO ENVS THREADS [STEPS REPS PATCH OBSERVE]");
        return ExitCode::from(2);
    }
    let num = |i: usize, default: usize| -> Option<usize> {
        args.get(i).map_or(Some(default), |a| a.parse().ok())
    };
    let (Some(envs), Some(threads), Some(steps), Some(reps), Some(patch)) =
        (num(1, 0), num(2, 0), num(3, 200), num(4, 5), num(5, 11))
    else {
        eprintln!("error: ENVS, THREADS, STEPS, REPS and PATCH are whole numbers");
        return ExitCode::from(2);
    };
    let sc = match std::fs::read_to_string(&args[0])
        .map_err(|e| e.to_string())
        .and_then(|t| Scenario::load(&t, &[]).map_err(|e| e.to_string()))
    {
        Ok(sc) => sc,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let observe = match args.get(6).map(String::as_str) {
        None | Some("all") => Observe::ALL,
        Some("lean") => Observe::from_names(env_common::LEAN.iter().copied()).expect("parts"),
        Some(other) => {
            eprintln!("error: OBSERVE is `all` or `lean` (got {other:?})");
            return ExitCode::from(2);
        }
    };
    let (mut v, mut buf) = match batch(&sc, envs, patch, threads, observe) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let (n, m) = (v.layout().n, v.layout().m);
    let (mut state, mut actions) = (1u64, Vec::with_capacity(envs * n));
    let mut step = |v: &mut VecEnv, buf: &mut Buffers| {
        random_actions(buf, m, &mut state, &mut actions);
        v.step(&actions, buf.out()).expect("a step");
    };
    for _ in 0..steps {
        step(&mut v, &mut buf);
    }
    let mut best = 0.0f64;
    for _ in 0..reps {
        let t = std::time::Instant::now();
        for _ in 0..steps {
            step(&mut v, &mut buf);
        }
        let rate = (steps * envs * n) as f64 / t.elapsed().as_secs_f64();
        best = best.max(rate);
    }
    println!("{:.0}", best);
    ExitCode::SUCCESS
}
